"""The experiments' pure parts (tools/asvctl/experiments): the cells and their scenarios, the cache key, the
cache, rows from metrics, the bisection on a made-up envelope, the tightest radii. No binaries."""

import json
import math

import pandas as pd
import pytest
from asvctl.errors import UsageError
from asvctl.experiments import experiments, runner
from asvctl.experiments import turning as tr


def test_grid_is_the_issues():
    assert tr.SPEEDS == (0.1, 0.2, 0.3, 0.5, 0.75, 1.0)
    assert len(tr.MAGNITUDES) >= 20
    assert tr.MAGNITUDES[0] == 0.005 and tr.MAGNITUDES[-1] == 0.375
    assert list(tr.MAGNITUDES) == sorted(tr.MAGNITUDES)
    cells = tr.cells(("constrained",), (0.5,), (0.01, 0.1))
    assert [c["heading"] for c in cells] == [0.01, -0.01, 0.1, -0.1]  # both sides


@pytest.mark.parametrize(("speed", "t0"), [(0.1, 60.0), (0.2, 30.0), (0.3, 20.0), (1.0, 20.0)])
def test_scenario_of_a_cell(speed, t0):
    sc = tr.scenario("full", speed, -0.05, dt=0.005)
    assert sc["gait"] == "ftl" and sc["dt"] == 0.005 and sc["working_volume"] == "full"
    assert sc["steering_law"] == "centroid" and sc["period_law"] == "listing"
    # straight for max(20 s, 6 m / speed), then the heading; 600 s of turn at most
    assert sc["commands"] == [{"t": 0, "speed": speed, "heading": 0}, {"t": t0, "speed": speed, "heading": -0.05}]
    assert sc["duration"] == pytest.approx(t0 + 600.0 + 0.01)


def test_scenario_key_is_canonical():
    a = {"gait": "ftl", "dt": 0.01, "duration": 1, "commands": [{"t": 0, "speed": 0.5, "heading": 0}]}
    b = json.loads(json.dumps(dict(reversed(list(a.items())))))
    assert runner.scenario_key(a) == runner.scenario_key(b)
    assert runner.scenario_key(a) != runner.scenario_key({**a, "dt": 0.005})
    assert runner.canonical(a) == '{"commands":[{"heading":0,"speed":0.5,"t":0}],"dt":0.01,"duration":1,"gait":"ftl"}'


def test_cache_round_trip_per_engine(tmp_path):
    c = runner.Cache(str(tmp_path / "c.sqlite"))
    c.put("v1/abc", "k", {"outcome": "clean", "radius_L": 3.5})
    assert c.get("v1/abc", "k") == {"outcome": "clean", "radius_L": 3.5}
    assert c.get("v2/def", "k") is None  # another engine: a miss
    c.close()
    assert runner.Cache(str(tmp_path / "c.sqlite")).get("v1/abc", "k")["radius_L"] == 3.5  # kept on disk


def metrics(outcome="clean", radius=10.0, kind=None, leg=None, deg=None, thesis="stable"):
    fail = None if kind is None else {"kind": kind, "leg": leg, "deg": deg, "face": "y_min"}
    return {
        "outcome": outcome,
        "thesis_outcome": thesis,
        "radius_L": radius,
        "radius_infinite": False,
        "decel_duty": 0.0,
        "fail_kind": kind,
        "fail_leg": leg,
        "fail_deg": deg,
        "failures": {"cwv": fail if kind == "cwv" else None, "decel_lock": None, "planning": None},
    }


def test_row_from_metrics():
    cell = tr.cells(("constrained",), (0.3,), (0.2,))[1]
    r = tr.row(cell, metrics("fail", None, "cwv", 4, 10.8))
    assert r["side"] == "right" and r["outcome"] == "fail" and r["fail_leg"] == 4 and r["fail_deg"] == 10.8
    assert math.isnan(r["radius_L"]) and r["first_cwv_face"] == "y_min"
    assert set(tr.COLUMNS) <= set(r) | {"key"}


class FakeRunner:
    """Stable below 0.1234 rad on the left and 0.05 on the right; counts the runs."""

    def __init__(self):
        self.runs = 0

    def run(self, scenarios, what=""):
        out = []
        for s in scenarios:
            self.runs += 1
            h = s["commands"][1]["heading"]
            ok = abs(h) < (0.1234 if h > 0 else 0.05)
            out.append(metrics("clean" if ok else "fail", 1.0 / abs(h) if ok else None, None if ok else "cwv", 3, 2.0))
        return out


def test_bisect_finds_each_sides_limit_to_0_002_rad():
    fake = FakeRunner()
    grid = tr.run_cells(fake, tr.cells(("constrained",), (0.5,), tr.MAGNITUDES))
    assert fake.runs == 40
    limits, runs = tr.bisect(fake, grid)
    lim = limits.set_index("side").limit
    assert 0.1234 - 0.002 <= lim["left"] < 0.1234
    assert 0.05 - 0.002 <= lim["right"] < 0.05
    assert fake.runs - 40 == len(runs) <= 2 * 8  # a handful of runs per side: the grid brackets the limit
    assert limits.limit_reached.all()


def test_tightest_radius_per_side():
    grid = tr.run_cells(FakeRunner(), tr.cells(("constrained",), (0.5,), (0.01, 0.04, 0.1)))
    t = tr.tightest(grid).set_index("side")
    assert t.loc["left", "stable_radius_L"] == pytest.approx(10.0)
    assert t.loc["right", "stable_radius_L"] == pytest.approx(25.0)


def test_bad_options_are_usage_errors():
    with pytest.raises(UsageError, match="steering-law"):
        experiments.turning(steering_law="min_excursion")
    with pytest.raises(UsageError, match="speeds"):
        experiments.turning(speeds=[0.5, 2.0])
    with pytest.raises(UsageError, match="working-volume"):
        experiments.turning(working_volume="partial")
    with pytest.raises(UsageError, match="dt"):
        experiments.turning(dt=0.5)


def test_failure_summary_counts_within_four_degrees():
    df = pd.DataFrame(
        [
            {**tr.row(c, metrics("fail", None, "cwv", 3, d)), "key": ""}
            for c, d in zip(tr.cells(("constrained",), (0.5,), (0.1, 0.2)), (3.0, 5.0, 2.0, 12.0), strict=True)
        ]
    )
    s = tr.failure_summary(df).set_index("side")
    assert s.loc["left", "runs"] == 2 and s.loc["left", "within_4_deg"] == 2
    assert s.loc["right", "within_4_deg"] == 0


def test_an_interrupted_engine_is_a_failure_not_a_result(tmp_path):
    """asv_sim stopped by SIGINT writes the metrics of a cut run and exits 130: the runner must not take (and so never
    cache) them."""
    from asvctl.errors import Failure

    fake = tmp_path / "asv_sim"
    fake.write_text(
        "#!/bin/sh\n"
        'while [ "$1" != "--metrics" ]; do shift; done\n'
        """echo '{"outcome": "incomplete"}' > "$2"\n"""
        "exit 130\n"
    )
    fake.chmod(0o755)
    with pytest.raises(Failure, match="interrupted"):
        runner.run_scenario({"name": "cut"}, binary=str(fake))
    fake.write_text(fake.read_text().replace("exit 130", "exit 0"))
    assert runner.run_scenario({"name": "whole"}, binary=str(fake))["outcome"] == "incomplete"
