"""The Python API for notebooks (tools/asvctl/api.py): asvctl.sim, asvctl.read_log, asvctl.experiment."""

import math

import asvctl
import pytest
from asvctl.errors import UsageError
from conftest import REPO

GENTLE = {
    "name": "api gentle turn",
    "gait": "ftl",
    "dt": 0.01,
    "duration": 12.0,
    "commands": [{"t": 0, "speed": 0.5, "heading": 0}, {"t": 6, "speed": 0.5, "heading": 0.05}],
}


@pytest.fixture(scope="module")
def gentle(sim_built, tmp_path_factory):
    log = tmp_path_factory.mktemp("api") / "gentle.lcmlog"
    trace, summary = asvctl.sim(GENTLE, log=log, metrics=True)
    return trace, summary, log


def test_sim_returns_the_trace_and_the_summary(gentle):
    trace, summary, _ = gentle
    assert len(trace) == 1200 and list(trace.columns[:3]) == ["t", "gait", "x"]
    assert trace.t.iloc[-1] == pytest.approx(12.0)
    assert (trace.gait == "ftl").all()
    assert summary["complete"] and summary["exit"] == 0
    assert summary["ticks"] == 1200
    # the summary's figures are the trace's
    assert summary["yaw_change_rad"] == pytest.approx(trace.yaw.iloc[-1], abs=2e-3)  # from yaw 0 at the start
    assert summary["yaw_change_rad"] > 0.05  # it turned left
    assert summary["min_stability_margin_m"] == pytest.approx(trace.margin.min(), abs=1e-12)
    m = summary["metrics"]
    assert m["turn_start_t"] == pytest.approx(6.0) and m["heading_cmd"] == 0.05
    assert m["outcome"] == "incomplete"  # the scenario ends long before 2 pi


def test_sim_with_a_changed_key_and_a_file(sim_built):
    trace, summary = asvctl.sim(REPO / "scenarios" / "ftl_straight.json", duration=2.0)
    assert len(trace) == 200 and summary["scenario"]["duration"] == 2.0
    with pytest.raises(UsageError, match="working_volume"):
        asvctl.sim(GENTLE, working_volume="partial")
    with pytest.raises(UsageError, match="scenario not found"):
        asvctl.sim("/nonexistent.json")


def test_read_log_by_channel(gentle):
    trace, _, log = gentle
    msgs = asvctl.read_log(log)
    assert {"BODY_STATE", "LEG_COMMAND", "LEG_STATE_1", "EVENT"} <= set(msgs)
    body = msgs["BODY_STATE"]
    assert len(body) == 1200 and list(body.tick) == list(range(1, 1201))  # one per tick
    last = body[body.tick == 1200].iloc[0]
    assert last.position_0 == pytest.approx(trace.x.iloc[-1], abs=1e-12)
    assert last.euler_2 == pytest.approx(trace.yaw.iloc[-1], abs=1e-12)
    assert set(msgs["LEG_STATE_3"].leg) == {3}
    assert "text" in msgs["EVENT"].columns and msgs["EVENT"].text.map(type).eq(str).all()


def test_experiment_turning_returns_the_table(sim_built, tmp_path):
    table = asvctl.experiment.turning(
        working_volume="full", speeds=[1.0], headings=[0.375], cache=str(tmp_path / "c.sqlite"), stills=False
    )
    assert len(table) == 2 and set(table.side) == {"left", "right"}
    assert (table.outcome == "fail").all() and (table.fail_kind == "cwv").all()
    assert all(math.isnan(r) for r in table.radius_L)
    assert table.attrs["executed"] == 2
