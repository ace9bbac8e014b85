"""A supervisor that can be restarted (docs/fault_tolerance.md "Supervisor restart").

In process (asv_sim, deterministic): a scenario's {"fault": "kill", "target": "supervisor"} destroys
the supervisor node; the legs hold on the simulated clock for restart_backoff; a fresh node asks the
recorder for the held BODY_STATE / LEG_COMMAND, takes the holding legs' states, holds until every foot
stands and walks on. Both gaits, killed while a tripod is in the air: no foot jumps at the restart
(a supporting foot does not move at all, a foot still being put down moves no more than its hold
step), the tick numbers go on without a hole, the body walks on, and in FTL every follower lands on
its leader's foothold. The same run twice gives the same trace. Bad uses are refused (exit 2).
"""

import json
import subprocess

import pytest
from asvctl import restart_metrics
from asvctl.reliability import matrix as rel
from conftest import SIM  # noqa: F401

KILL_T = 3.03  # a tripod is in the air then (straight at 0.5 m/s, dt 10 ms)


def scenario(gait, duration=7.0, faults=None, backoff=0.5, **extra):
    s = rel.base_scenario(gait, duration, name=f"restart_{gait}")
    s["faults"] = faults if faults is not None else [{"t": KILL_T, "fault": "kill", "target": "supervisor"}]
    s.update({"auto_restart": True, "restart_backoff": backoff, **extra})
    return s


def run(tmp, name, sc, *extra):
    sp = tmp / f"{name}.json"
    sp.write_text(json.dumps(sc))
    log, tr = tmp / f"{name}.lcmlog", tmp / f"{name}.csv"
    r = subprocess.run(
        [str(SIM), str(sp), "--log", str(log), "--trace", str(tr), "--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return r, log, tr


def rows(tr):
    lines = tr.read_text().splitlines()
    head = lines[0].split(",")
    return head, [ln.split(",") for ln in lines[1:]]


# the legs hold after 250 ms without LEG_COMMAND: a 0.5 s back-off finds every foot put down (wave), a
# 0.3 s one finds a tripod still going down (FTL: it goes on down, then the planned resume)
@pytest.mark.parametrize("gait,backoff", [("wave", 0.5), ("ftl", 0.3)])
def test_killed_supervisor_is_rebuilt_and_walks_on(sim_built, tmp_path, gait, backoff):
    r, log, tr = run(tmp_path, gait, scenario(gait, backoff=backoff))
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"supervisor killed (simulated), restarted {backoff:.2f} s later, rebuilt at tick 303" in r.stderr, r.stderr
    res = restart_metrics.analyse(str(log))
    (one,) = res["restarts"]
    assert one["rebuilt"] and "rebuilt at tick 303" in one["rebuilt"], one
    assert (one["last_tick_before"], one["first_tick_after"]) == (303, 304)
    # no foot jump: a foot that stood stays to the micrometre; one still going down moves one hold step
    for leg in range(1, 7):
        jump, step = one["foot_jump_m"][leg], one["hold_step_m"][leg]
        if one["supporting"][leg]:
            assert jump < 1e-6, (leg, one)
        else:
            assert jump <= step + 1e-9, (leg, one)
    assert one["death_to_walking_s"] is not None and backoff < one["death_to_walking_s"] < 2.0, one
    if gait == "ftl":
        assert not all(one["supporting"].values()), one  # a tripod was still in the air at the restart
    # the trace: ticks go on without a hole, the body stands at the restart and then walks on
    head, rs = rows(tr)
    tick, x, vx = head.index("tick"), head.index("x"), head.index("vx")
    ticks = [int(row[tick]) for row in rs]
    assert ticks == list(range(1, len(ticks) + 1))
    assert float(rs[303][vx]) == 0.0  # row of tick 304: the rebuilt body starts from rest
    assert float(rs[-1][x]) - float(rs[303][x]) > 1.0  # walks on (about 3 s at 0.5 m/s, after the hold)
    if gait == "ftl":
        follow = one["ftl_follow"]
        assert follow["touchdowns"] >= 4 and follow["worst_m"] < 1e-3, follow


def test_restart_is_deterministic(sim_built, tmp_path):
    a = run(tmp_path, "a", scenario("ftl", 5.0))
    b = run(tmp_path, "b", scenario("ftl", 5.0))
    assert a[0].returncode == 0 and b[0].returncode == 0
    assert a[2].read_bytes() == b[2].read_bytes()


@pytest.mark.parametrize(
    "extra,args,needle",
    [
        ({"auto_restart": False}, [], 'needs "auto_restart": true in process'),
        ({}, ["--leg-bus"], "not simulated with the leg bus"),
    ],
)
def test_refused_uses(sim_built, tmp_path, extra, args, needle):
    r, _, _ = run(tmp_path, "bad", scenario("wave", 4.0, **extra), *args)
    assert r.returncode == 2 and needle in r.stderr, r.stderr
