"""Restarts in the process set (docs/fault_tolerance.md "Supervisor restart", docs/reliability.md
"Recordings that survive"), lockstep, each run bounded (well under a minute):

- the scenario kills the supervisor (SIGKILL) while walking: every leg holds, the launcher restarts it
  with --rebuild after its back-off, it rebuilds from the recorder's held BODY_STATE / LEG_COMMAND and
  the holding legs' states and walks on: exit 0, no foot jump, in FTL the followers land on their
  leaders' footholds; the trace has every tick but, when the supervisor died between a tick's
  LEG_COMMAND and its BODY_STATE, that one (ftl: heavy);
- SIGKILL of the recorder mid-run: the supervisor waits for the restarted recorder, goes on without the
  acknowledgement of the tick it missed and says so (EVENT KIND_TIMEOUT); the first part's trace and
  log end at a complete row / event at most 1 s before the kill (the flush policy: every 0.5 s); the
  new recorder writes F.part002; `./asv log export --join` reads the parts as one log (heavy: a
  2,000-tick run).
The same supervisor restart in the realtime set (wave; ftl: heavy).
Every test checks afterwards, by PID and namespace, that nothing it started is left.
"""

import json
import os
import re
import subprocess
import time

import pytest
from asvctl import restart_metrics
from asvctl.reliability import matrix as rel
from test_faults_realtime import KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED, events, first, show
from test_processes import ASV, BIN, Background, up

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")
KIND_TIMEOUT = 7  # event_t.KIND_TIMEOUT (checked below against the generated type)


@pytest.fixture(scope="module")
def built():
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")


def scenario(tmp, gait, duration, faults):
    s = rel.base_scenario(gait, duration, name=f"restart_set_{gait}")
    s["faults"] = faults
    p = tmp / f"{s['name']}.json"
    p.write_text(json.dumps(s))
    return p


@pytest.mark.parametrize("gait", ["wave", pytest.param("ftl", marks=pytest.mark.heavy)])
def test_supervisor_restart_lockstep(built, tmp_path, gait):
    sc = scenario(tmp_path, gait, 6.0, [{"t": 2.5, "fault": "kill", "target": "supervisor"}])
    log, trace = tmp_path / "sup.lcmlog", tmp_path / "sup.csv"
    r, _ = up("--lockstep", "--scenario", sc, "--log", log, "--trace", trace, timeout=120)
    ctx = f"\nstderr:\n{r.stderr[-6000:]}"
    assert r.returncode == 0, ctx
    assert re.search(r"supervisor restarted: pid \d+ \(try 1 of 3\)", r.stderr), ctx
    evs = events(log)
    d = first(evs, KIND_PROCESS_DIED, 0, process="launcher")
    assert d is not None and first(evs, KIND_PROCESS_RESTARTED, 0, after=d) is not None, show(evs)
    res = restart_metrics.analyse(str(log))
    (one,) = res["restarts"]
    assert one["rebuilt"] and "rebuilt at tick" in one["rebuilt"], one
    assert one["first_tick_after"] == one["last_tick_before"] + 1, one
    for leg in range(1, 7):
        jump, step = one["foot_jump_m"][leg], one["hold_step_m"][leg]
        assert jump is not None, one
        assert jump < (1e-6 if one["supporting"][leg] else step + 1e-9), (leg, one)
    assert one["death_to_walking_s"] is not None and one["death_to_walking_s"] < 5.0, one
    if gait == "ftl":
        assert one["ftl_follow"]["touchdowns"] >= 4 and one["ftl_follow"]["worst_m"] < 1e-3, one
    # the trace: every tick but, when the supervisor died between a LEG_COMMAND and its BODY_STATE, that
    # tick (its body state was never published; the rebuilt supervisor goes on from its LEG_COMMAND)
    ticks = [int(ln.split(",")[77]) for ln in trace.read_text().splitlines()[1:]]
    missing = sorted(set(range(1, 601)) - set(ticks))
    assert ticks == sorted(ticks) and ticks[-1] == 600, (ticks[:3], ticks[-3:])
    assert missing in ([], [one["last_tick_before"]]), (missing, one["rebuilt"])
    assert ("LEG_COMMAND" in one["rebuilt"]) == bool(missing), (missing, one["rebuilt"])


@pytest.mark.parametrize("gait", ["wave", pytest.param("ftl", marks=pytest.mark.heavy)])
def test_supervisor_restart_realtime(built, tmp_path, gait):
    """The same restart in the realtime set (no --lockstep): the legs hold on silence while it is gone,
    the rebuilt supervisor goes on from the next tick; supporting feet do not move, a foot in the air
    moves at most its hold step, FTL followers still land on their leaders' footholds."""
    sc = scenario(tmp_path, gait, 6.0, [{"t": 2.5, "fault": "kill", "target": "supervisor"}])
    log = tmp_path / "sup_rt.lcmlog"
    r, _ = up("--scenario", sc, "--log", log, timeout=120)
    ctx = f"\nstderr:\n{r.stderr[-6000:]}"
    assert r.returncode == 0, ctx
    assert re.search(r"supervisor restarted: pid \d+ \(try 1 of 3\)", r.stderr), ctx
    (one,) = restart_metrics.analyse(str(log))["restarts"]
    assert one["rebuilt"] and one["first_tick_after"] == one["last_tick_before"] + 1, one
    for leg in range(1, 7):
        jump, step = one["foot_jump_m"][leg], one["hold_step_m"][leg]
        assert jump is not None and jump < (1e-6 if one["supporting"][leg] else step + 1e-9), (leg, one)
    assert one["death_to_walking_s"] is not None and one["death_to_walking_s"] < 5.0, one
    if gait == "ftl":
        assert one["ftl_follow"]["touchdowns"] >= 4 and one["ftl_follow"]["worst_m"] < 1e-3, one


@pytest.mark.heavy
def test_recorder_kill_resume_parts(built, tmp_path):
    from asv import event_t

    assert event_t.KIND_TIMEOUT == KIND_TIMEOUT
    sc = scenario(tmp_path, "wave", 20.0, [])
    log, trace = tmp_path / "rec.lcmlog", tmp_path / "rec.csv"
    bg = Background(tmp_path, "--lockstep", "--scenario", sc, "--log", log, "--trace", trace)
    try:
        pids = bg.wait_up()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not trace.exists() or trace.stat().st_size < 300_000):
            time.sleep(0.05)  # a few hundred rows flushed: well into the run
        t_kill = time.time()
        os.killpg(pids["recorder"], 9)
        status = bg.p.wait(timeout=120)
    finally:
        bg.close()
    err = bg.stderr()
    assert status == 0, err[-6000:]
    assert re.search(r"recorder restarted: pid \d+ \(try 1 of 3\).*part 2", err), err[-4000:]
    part2_log, part2_trace = tmp_path / "rec.lcmlog.part002", tmp_path / "rec.csv.part002"
    assert part2_log.exists() and part2_trace.exists(), sorted(os.listdir(tmp_path))
    # part 1 ends at a complete row, written at most 1 s before the kill (the flush every 0.5 s)
    text1 = trace.read_text()
    assert text1.endswith("\n")
    rows1 = text1.splitlines()[1:]
    n = len(rows1[0].split(","))
    assert all(len(r.split(",")) == n for r in rows1)
    last1 = int(rows1[-1].split(",")[77])
    rows2 = part2_trace.read_text().splitlines()
    first2 = int(rows2[1].split(",")[77])
    assert rows2[0] == text1.splitlines()[0]  # each part has the header
    assert first2 > last1 and int(rows2[-1].split(",")[77]) == 2000
    # the last row of part 1 and the last event of its log: at most 1 s of wall clock before the kill
    exp = subprocess.run(
        [str(ASV), "log", "export", str(log), "--join", "--csv", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert exp.returncode == 0, exp.stderr
    assert f"read as one log: {log}, {part2_log}" in exp.stdout, exp.stdout
    import lcm

    utimes = [ev.timestamp for ev in lcm.EventLog(str(log), "r")]
    assert t_kill * 1e6 - utimes[-1] < 1.0e6, (t_kill * 1e6 - utimes[-1]) / 1e6
    # the gap is reported: the supervisor went on without the dead recorder's acknowledgement
    evs = events(part2_log)
    gaps = [e for e in evs if e["kind"] == KIND_TIMEOUT and "no TICK_ACK from recorder" in e["text"]]
    assert gaps and "restarted (pid" in gaps[0]["text"], show(evs)
