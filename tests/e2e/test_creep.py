"""The creep gait (docs/creep.md) through asv_sim: epsilon = 0 is the FTL trace byte for byte, a small epsilon
differs by O(epsilon), a hand-computed margin, the FTL chain kept, and the scenario keys' errors."""

import json
import math

import pytest
from asvctl.trace_properties import Trace, ftl_follow_error
from conftest import run_sim

DURATION = 20.0  # [s] 5 s straight, then a gentle left turn
FTL = {
    "gait": "ftl",
    "dt": 0.01,
    "duration": DURATION,
    "commands": [{"t": 0, "speed": 0.5, "heading": 0}, {"t": 5, "speed": 0.5, "heading": 0.05}],
}


def creep(sequence, eps, **extra):
    return {**FTL, "gait": "creep", "sequence": sequence, "placing_offset": eps, **extra}


def run(tmp_path, name, scenario):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(scenario))
    trace = tmp_path / f"{name}.csv"
    r = run_sim(path, trace)
    assert r.returncode == 0, r.stderr
    return trace


@pytest.fixture(scope="module")
def ftl_trace(sim_built, tmp_path_factory):
    return run(tmp_path_factory.mktemp("creep"), "ftl", FTL)


@pytest.mark.parametrize("sequence", [1, 29])
def test_zero_offset_is_the_ftl_trace_byte_for_byte(ftl_trace, tmp_path, sequence):
    trace = run(tmp_path, f"creep{sequence}", creep(sequence, 0.0))
    ftl = ftl_trace.read_bytes()
    got = trace.read_bytes()
    # every byte but the gait's name: the creep code path with eps = 0 is the FTL gait
    assert got.count(b",creep,") == round(DURATION / 0.01)
    assert got.replace(b",creep,", b",ftl,") == ftl
    meta = json.loads(trace.with_suffix(".csv.json").read_text())
    assert meta["scenario"]["sequence"] == sequence and meta["scenario"]["placing_offset"] == 0.0
    assert "sequence" not in json.loads(ftl_trace.with_suffix(".csv.json").read_text())["scenario"]


def _touchdowns(tr):
    """(tick, leg) of every touchdown (placement -> support), in time order."""
    ev = [
        (k, leg)
        for leg in range(1, 7)
        for k in range(1, tr.rows)
        if tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 3
    ]
    return sorted(ev)


def test_small_offset_differs_by_order_epsilon(ftl_trace, tmp_path):
    # Sequence 25 (145236): groups (1 4 5) and (2 3 6). The leg phases differ from the FTL gait's by k eps - eps,
    # so within a group the touchdowns are 2 eps of body phase apart (about 2 eps T, T the cycle period): O(eps),
    # to a tick.
    ftl = Trace(ftl_trace)
    dt = 0.01
    for eps in (0.01, 0.02, 0.04):
        tr = Trace(run(tmp_path, f"e{eps}", creep(25, eps)))
        ev = _touchdowns(tr)[1:]  # the first is leg 5's placement at the start (it stood on the ground already)
        groups = [ev[i : i + 3] for i in range(0, len(ev) - 2, 3)]
        assert len(groups) >= 8
        for g in groups[:8]:
            assert tuple(leg for _, leg in g) in ((2, 3, 6), (1, 4, 5)), g
            # the body phase advanced from the first to the last touchdown: sum of dt / period over those ticks
            periods = [abs(tr["period"][j]) for j in range(g[0][0] + 1, g[-1][0] + 1)]
            advance = sum(dt / p for p in periods)
            assert advance == pytest.approx(2 * eps, abs=1.5 * dt / min(periods)), (eps, g, periods)
        # the body's path: the listing's period law stalls the FTL gait at every tripod swap (all three supporting
        # legs end their support together: docs/creep.md), the creep gait with eps > 0 does not, so the paths do
        # not converge as eps -> 0; measured over these 20 s: 0.093 m (eps 0.01), 0.064 m (0.02). With the period
        # held they do, by O(eps): tests/core/test_creep_walk.cpp
        body = max(math.hypot(tr["x"][k] - ftl["x"][k], tr["y"][k] - ftl["y"][k]) for k in range(tr.rows))
        if eps <= 0.02:
            assert 0.0 < body < 0.1, (eps, body)
    # eps = 0 has no such stall-free swap: the FTL's swap ticks have periods above 20 s
    assert max(ftl["period"][150:]) > 20.0


def test_margin_at_the_start_by_hand(sim_built, tmp_path):
    # Sequence 1 (123645): groups (4 5 1) and (2 3 6). At body phase 0 with eps = 0.05 leg 1 is in placement
    # (phase 1 - eps, on the ground), legs 2 and 3 in lift-off (0.5 + eps, 0.5), legs 4, 5, 6 in support
    # (eps, 0, 0.5 - eps). Their feet stand on init.c's footholds: leg 4 (L/12, -0.95), leg 5 (-1.55 + L/12, 0.95),
    # leg 6 (-1.55 - L/12, -0.95), L = 3.10 m; the body centre is at the origin. The centre lies outside the
    # triangle, nearest to the edge 4-5: its distance |d x p| / |d| with d = (-1.55, 1.9), p = (-L/12, 0.95).
    sc = creep(1, 0.05, duration=0.05, commands=[{"t": 0, "speed": 0.0, "heading": 0}])
    tr = Trace(run(tmp_path, "start", sc))
    L = 3.10
    dx, dy, px, py = -1.55, 1.9, -L / 12, 0.95
    by_hand = -abs(dx * py - dy * px) / math.hypot(dx, dy)
    assert by_hand == pytest.approx(-0.40035, abs=1e-5)
    assert [tr.state(leg, 0) for leg in range(1, 7)] == [3, 1, 1, 0, 0, 0]
    assert tr["margin"][0] == pytest.approx(by_hand, abs=1e-9)


def test_creep_keeps_the_ftl_chain(sim_built, tmp_path):
    sc = creep(
        13,
        0.05,
        duration=40.0,
        commands=[{"t": 0, "speed": 0.5, "heading": 0}, {"t": 15, "speed": 0.5, "heading": 0.05}],
    )
    tr = Trace(run(tmp_path, "chain", sc))
    n, worst = ftl_follow_error(tr, [0])
    assert n >= 40, n  # about 10 steps of each of legs 3..6
    assert worst < 1e-3, worst  # followers within 1 mm of their leaders' footholds
    # no foot is carried along the ground: in transfer every foot is up (lift height 0.40 m), also the legs that
    # start in mid-lift
    for leg in range(1, 7):
        up = [tr.foot(leg, "e", k)[2] for k in range(tr.rows) if tr.state(leg, k) == 2]
        assert min(up) > 0.3, (leg, min(up))
    # the placements within a tripod come eps apart: legs never touch down together
    downs = {}
    for leg in range(1, 7):
        downs[leg] = [k for k in range(1, tr.rows) if tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 3]
    every = sorted(k for ks in downs.values() for k in ks)
    assert len(every) == len(set(every))


@pytest.mark.parametrize(
    "change, field, words",
    [
        ({"sequence": 37}, "sequence", "not a placing sequence"),
        ({"sequence": 2.5}, "sequence", "not a placing sequence"),
        ({"placing_offset": 0.1}, "placing_offset", "is not less than 0.1"),
        ({"placing_offset": -0.01}, "placing_offset", "is negative"),
        ({"commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]}, "vx", "the gait at this command is creep"),
    ],
)
def test_creep_keys_refused(sim_built, tmp_path, change, field, words):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**creep(1, 0.02), **change}))
    r = run_sim(path, tmp_path / "bad.csv")
    assert r.returncode == 2, r.stderr
    assert field in r.stderr and words in r.stderr, r.stderr


def test_creep_keys_need_creep(sim_built, tmp_path):
    path = tmp_path / "missing.json"
    path.write_text(json.dumps({k: v for k, v in creep(1, 0.02).items() if k != "sequence"}))
    r = run_sim(path, tmp_path / "m.csv")
    assert r.returncode == 2 and "sequence: missing" in r.stderr, r.stderr
    path.write_text(json.dumps({**FTL, "sequence": 3}))
    r = run_sim(path, tmp_path / "m.csv")
    assert r.returncode == 2 and "accepted only with \"gait\": \"creep\"" in r.stderr, r.stderr


def test_chain_holds_where_eps_t_is_one_tick(sim_built, tmp_path):
    # eps 0.01 at the driver's full 1.0 m/s: eps T is about one tick, and before the creep gait kept its legs from
    # jumping the end of a sub-phase (docs/creep.md "Sub-phases cut short") legs 3 and 4 of sequence 25
    # "supported" above the ground (0.43 m after 25 s) and their followers stepped onto those heights
    sc = creep(25, 0.01, duration=25.0, commands=[{"t": 0, "speed": 1.0, "heading": 0}])
    tr = Trace(run(tmp_path, "onetick", sc))
    n, worst = ftl_follow_error(tr, [0])
    assert n >= 60, n
    assert worst < 1e-3, worst
    for leg in range(1, 7):
        on_ground = [abs(tr.foot(leg, "e", k)[2]) for k in range(tr.rows) if tr.state(leg, k) == 0]
        assert max(on_ground) < 1e-9, (leg, max(on_ground))
    assert max(tr["warn_cwv"]) == 0
