"""Walking-core properties on ./asv sim traces of every shipped scenario (issue: walking core)."""
import json
import math

import pytest

from conftest import SCENARIOS, Trace, reset_rows, run_sim

TRIPODS = ((1, 4, 5), (2, 3, 6))
NAMES = [s.stem for s in SCENARIOS]


def dist(a, b):
    return math.dist(a, b)


def test_shipped_scenarios_present():
    required = {"wave_straight", "wave_sideways", "wave_turn_in_place", "wave_combined", "ftl_straight",
                "ftl_gentle_turn", "mission"}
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
    resets = reset_rows(sc, tr.rows, sc["dt"])
    worst = 0.0
    for leg in range(1, 7):
        for k in range(1, tr.rows):
            if k in resets:
                continue
            if tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 0:
                worst = max(worst, dist(tr.foot(leg, "e", k), tr.foot(leg, "e", k - 1)))
    assert worst < 1e-9, f"a supporting foot moved {worst} m in the earth frame"


@pytest.mark.parametrize("name", NAMES)
def test_a_full_tripod_always_supports(shipped_traces, name):
    _, tr, _, _ = shipped_traces[name]
    for k in range(tr.rows):
        ok = any(all(tr.state(l, k) == 0 for l in tri) for tri in TRIPODS)
        assert ok, f"tick {k + 1}: no full tripod in support (states {[tr.state(l, k) for l in range(1, 7)]})"
    # and a supporting tripod stands on the ground
    for k in range(0, tr.rows, 7):
        for tri in TRIPODS:
            if all(tr.state(l, k) == 0 for l in tri):
                for l in tri:
                    assert abs(tr.foot(l, "e", k)[2]) < 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_stability_margin_positive(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    assert sc.get("working_volume", "constrained") == "constrained"
    m = min(tr["margin"])
    assert m > 0.0, f"minimum static stability margin {m} m"


def touchdowns(tr, leg):
    """(tick index, transfer-start index, position) of every touchdown of `leg`."""
    out, start = [], None
    for k in range(1, tr.rows):
        if tr.state(leg, k) == 2 and tr.state(leg, k - 1) != 2:
            start = k
        if tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 3:
            out.append((k, start, tr.foot(leg, "e", k)))
    return out


def liftoffs(tr, leg):
    """(tick index, position it stood on) of every lift-off of `leg`."""
    return [(k, tr.foot(leg, "e", k - 1)) for k in range(1, tr.rows)
            if tr.state(leg, k) != 0 and tr.state(leg, k - 1) == 0]


@pytest.mark.parametrize("name", [n for n in NAMES if n.startswith("ftl") or n == "mission"])
def test_ftl_following_feet_step_into_leading_footholds(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    resets = sorted(reset_rows(sc, tr.rows, sc["dt"]))
    checked, worst = 0, 0.0
    for leg in (3, 4, 5, 6):
        lead = liftoffs(tr, leg - 2)
        for k, start, pos in touchdowns(tr, leg):
            if tr["gait"][k] != "ftl" or start is None:
                continue
            since = max([r for r in resets if r <= start], default=-1)
            prior = [p for (lk, p) in lead if since < lk <= start]
            if not prior:
                continue  # the first following step uses init.c's old foothold, where nobody stood
            worst = max(worst, dist(pos, prior[-1]))
            checked += 1
    assert checked >= 8, f"only {checked} following touchdowns checked"
    assert worst < 1e-3, f"a following foot landed {worst} m from the leading foot's foothold"


STRAIGHT = {"wave_straight": ("vx", 0.25), "wave_sideways": ("vy", 0.5), "ftl_straight": ("speed", 0.25)}


@pytest.mark.parametrize("name", sorted(STRAIGHT))
def test_straight_distance(shipped_traces, name):
    sc, tr, _, _ = shipped_traces[name]
    key, tau = STRAIGHT[name]
    speed = sc["commands"][0][key]
    assert len(sc["commands"]) == 1
    expected = abs(speed) * (sc["duration"] - tau)
    d = math.hypot(tr["x"][-1], tr["y"][-1])
    assert abs(d - expected) <= 0.03 * expected, f"distance {d} m, expected {expected} m"


def test_turn_in_place_yaw(shipped_traces):
    sc, tr, _, _ = shipped_traces["wave_turn_in_place"]
    wz = sc["commands"][0]["wz"]
    expected = wz * (sc["duration"] - 0.5)
    assert abs(tr["yaw"][-1] - expected) <= 0.03 * abs(expected)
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
    sc.write_text(json.dumps({"gait": "wave", "dt": 0.01, "duration": 2.0,
                              "commands": [{"t": 0, "vx": 3.0, "vy": 0, "wz": 0}]}))
    log = tmp_path / "fast.lcmlog"
    r = run_sim(sc, tmp_path / "fast.csv", log=log)
    assert r.returncode == 0, r.stderr
    assert "commands clamped 1" in r.stdout
    import lcm
    from asv import event_t
    texts = [event_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == "EVENT"]
    clamp = [e for e in texts if e.kind == event_t.KIND_COMMAND_CLAMPED]
    assert len(clamp) == 1
    text = bytes(b & 0xFF for b in clamp[0].text).split(b"\0")[0].decode()
    assert "vx 3 m/s clamped to 2" in text
    tr = Trace(tmp_path / "fast.csv")
    assert max(tr["vx"]) <= 2.0 + 1e-12
