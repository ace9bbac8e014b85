"""Walking-core properties on ./asv sim traces of every shipped scenario."""

import json
import math

import pytest
from asvctl.lcm_tools.asvtypes import text
from asvctl.trace_properties import (
    Trace,
    filter_prediction,
    ftl_follow_error,
    grounded_support_error,
    reset_rows,
    support_slip,
    ticks_without_tripod,
)
from conftest import SCENARIOS, run_sim

NAMES = [s.stem for s in SCENARIOS]


def test_shipped_scenarios_present():
    required = {
        "wave_straight",
        "wave_sideways",
        "wave_turn_in_place",
        "wave_combined",
        "ftl_straight",
        "ftl_gentle_turn",
        "mission",
    }
    assert required <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_trace_format(shipped_traces, name):
    sc, tr, path, _ = shipped_traces[name]
    fixed = "t,gait,x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,period,warn_cwv,warn_decel".split(",")
    for i in range(1, 7):
        fixed += [f"leg{i}_{c}" for c in ("state", "ex", "ey", "ez", "bx", "by", "bz", "d1", "d2", "theta")]
    assert tr.header[: len(fixed)] == fixed
    ticks = round(sc["duration"] / sc["dt"])
    assert tr.rows == ticks
    # t = k * dt computed as that product, in shortest round-trip form
    for k in (1, 2, 3, ticks // 2, ticks):
        assert tr["t"][k - 1] == k * sc["dt"]
    assert set(tr["gait"]) <= {"wave", "ftl"}
    assert all(int(s) in (0, 1, 2, 3) for i in range(1, 7) for s in tr[f"leg{i}_state"])
    meta = json.loads(path.with_name(path.name + ".json").read_text())
    assert meta["scenario"]["sha256"] and len(meta["scenario"]["sha256"]) == 64
    assert meta["scenario"]["ticks"] == ticks and meta["version"]
    assert meta["options"]["trace"] == str(path)


@pytest.mark.parametrize("name", NAMES)
def test_supporting_feet_fixed_in_earth_frame(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    worst = support_slip(tr, reset_rows(sc, tr.rows))
    assert worst < 1e-9, f"a supporting foot moved {worst} m in the earth frame"


@pytest.mark.parametrize("name", NAMES)
def test_a_full_tripod_always_supports(shipped_traces, name):
    _, tr, _, _ = shipped_traces[name]
    missing = ticks_without_tripod(tr)
    assert not missing, f"ticks without a full tripod in support: {missing[:10]}"
    # and a supporting tripod stands on the ground
    assert grounded_support_error(tr) < 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_stability_margin_positive(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    assert sc.get("working_volume", "constrained") == "constrained"
    m = min(tr["margin"])
    assert m > 0.0, f"minimum static stability margin {m} m"


@pytest.mark.parametrize("name", [n for n in NAMES if n.startswith("ftl") or n == "mission"])
def test_ftl_following_feet_step_into_leading_footholds(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    checked, worst = ftl_follow_error(tr, reset_rows(sc, tr.rows))
    assert checked >= 8, f"only {checked} following touchdowns checked"
    assert worst < 1e-3, f"a following foot landed {worst} m from the leading foot's foothold"


@pytest.mark.parametrize("name", ["wave_straight", "wave_sideways", "ftl_straight", "wave_turn_in_place"])
def test_distance_and_yaw_follow_the_filters(shipped_traces, name):
    """distance within 3 % of speed x (duration - tau), tau 0.25 s forward, 0.5 s sideways; the yaw
    of turn in place within 3 % of rate x (duration - 0.5 s)"""
    sc, tr, _, _ = shipped_traces[name]
    what, measured, predicted = filter_prediction(sc, tr)
    assert abs(measured - predicted) <= 0.03 * abs(predicted), f"{what}: {measured}, expected {predicted}"
    if name == "wave_turn_in_place":
        assert math.hypot(tr["x"][-1], tr["y"][-1]) < 1e-6  # in place


def test_deterministic_byte_identical(sim_built, tmp_path):
    sc = next(s for s in SCENARIOS if s.stem == "mission")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run_sim(sc, a).returncode == 0
    assert run_sim(sc, b).returncode == 0
    assert a.read_bytes() == b.read_bytes()


def test_summary_reports_the_run(shipped_traces):
    _, tr, _, out = shipped_traces["wave_straight"]
    assert "distance" in out and "mean speed" in out and "yaw change" in out
    assert "stability margin" in out and "clamped" in out
    d = float(out.split("distance ")[1].split(" m")[0])
    assert abs(d - math.hypot(tr["x"][-1], tr["y"][-1])) < 1e-3


def test_period_inf_when_standing(sim_built, tmp_path):
    sc = tmp_path / "stand.json"
    sc.write_text(json.dumps({"gait": "wave", "dt": 0.01, "duration": 1.0, "commands": [{"t": 0, "stop": True}]}))
    tr_path = tmp_path / "stand.csv"
    assert run_sim(sc, tr_path).returncode == 0
    text = tr_path.read_text().splitlines()
    assert all(line.split(",")[14] == "inf" for line in text[1:])
    tr = Trace(tr_path)
    assert max(abs(v) for v in tr["x"]) == 0.0 and tr["z"][-1] == 1.6


def test_clamped_command_counted_with_event(sim_built, tmp_path):
    sc = tmp_path / "fast.json"
    sc.write_text(
        json.dumps({"gait": "wave", "dt": 0.01, "duration": 2.0, "commands": [{"t": 0, "vx": 3.0, "vy": 0, "wz": 0}]})
    )
    log = tmp_path / "fast.lcmlog"
    r = run_sim(sc, tmp_path / "fast.csv", log=log)
    assert r.returncode == 0, r.stderr
    assert "commands clamped 1" in r.stdout
    import lcm
    from asv import event_t

    texts = [event_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == "EVENT"]
    clamp = [e for e in texts if e.kind == event_t.KIND_COMMAND_CLAMPED]
    assert len(clamp) == 1
    assert "vx 3 m/s clamped to 2" in text(clamp[0].text)
    tr = Trace(tmp_path / "fast.csv")
    assert max(tr["vx"]) <= 2.0 + 1e-12


@pytest.mark.parametrize("name", NAMES)
def test_vehicle_measures_no_slip(shipped_traces, name):
    """the simulated vehicle (an observer in asv_sim): in a healthy run every foot in contact stays
    where it touched down (slip <= 1e-6 m) and no controller is ever silent"""
    _, _, path, out = shipped_traces[name]
    meta = json.loads(path.with_name(path.name + ".json").read_text())
    assert meta["vehicle"]["max_slip_m"] <= 1e-6
    assert meta["vehicle"]["silent_leg_ticks"] == 0
    assert "vehicle: max foot slip" in out
