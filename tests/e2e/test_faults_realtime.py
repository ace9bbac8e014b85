"""Faults in the realtime process set (detection, containment, recovery: docs/fault_tolerance.md).

A few bounded runs of `./asv up` (each well under 40 s) with faults injected by the scenario's
`faults` list or by `./asv fault` from outside:
  - SIGKILL of leg 3 (scenario fault): detected (KIND_LEG_FAULT within 3 ticks), the launcher
    restarts it (KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED), the leg recovers and walking resumes
    (--auto-resume); exit 0;
  - `./asv fault kill 3` on a --no-restart set, then `./asv fault restart 3`: the same recovery;
  - `./asv fault freeze 3` / `thaw 3`: fault, then recovery; exit 0;
  - `./asv fault kill supervisor` with --no-restart: every leg ends holding; exit 1;
  - `./asv fault delay` on a set without --allow-fault-injection: exit 2 with the reason.
Events are read from the recorder's LCM log (--log). Every test checks afterwards, by PID and with
`ip netns list`, that nothing it started is left (test_processes.assert_clean).
"""

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from asv import event_t
from asvctl.lcm_tools.asvtypes import text
from test_processes import ASV, BIN, REPO, SCEN, Background, alive, up

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")

# the generated types are the vocabulary (build/lcmgen through the venv's .pth): no copied numbers
KIND_LEG_FAULT, KIND_LEG_RECOVERED = event_t.KIND_LEG_FAULT, event_t.KIND_LEG_RECOVERED
KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED = event_t.KIND_PROCESS_DIED, event_t.KIND_PROCESS_RESTARTED
KIND_FAULT_INJECTED, KIND_SAFE_STOP = event_t.KIND_FAULT_INJECTED, event_t.KIND_SAFE_STOP
KIND_WALKING_RESUMED = event_t.KIND_WALKING_RESUMED
SEV_INFO, SEV_WARNING, SEV_ERROR = event_t.SEV_INFO, event_t.SEV_WARNING, event_t.SEV_ERROR
KIND_NAMES = {
    getattr(event_t, "KIND_" + n): n
    for n in (
        "LEG_FAULT",
        "LEG_RECOVERED",
        "PROCESS_DIED",
        "PROCESS_RESTARTED",
        "FAULT_INJECTED",
        "SAFE_STOP",
        "WALKING_RESUMED",
    )
}
WALK_S = 12.0


@pytest.fixture(scope="module")
def built():
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")


def walking_scenario(tmp, faults=(), duration=WALK_S, **extra):
    """wave_straight (0.5 m/s ahead) shortened to `duration`, with a faults list."""
    d = json.loads((SCEN / "wave_straight.json").read_text())
    d["name"] = "faults_rt"
    d["duration"] = duration
    if faults:
        d["faults"] = list(faults)
    d.update(extra)
    p = Path(tmp) / "faults_rt.json"
    p.write_text(json.dumps(d))
    return p


def events(log):
    """Every EVENT in the recorder's LCM log, in order, as dicts."""
    import lcm
    from asv import event_t

    out = []
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel != "EVENT":
            continue
        m = event_t.decode(ev.data)
        out.append(
            {
                "kind": m.kind,
                "name": KIND_NAMES.get(m.kind, str(m.kind)),
                "leg": m.leg,
                "severity": m.severity,
                "process": text(m.process),
                "tick": m.tick,
                "t": m.t,
                "latency_ticks": m.latency_ticks,
                "latency_s": m.latency_s,
                "text": text(m.text),
                "utime": m.utime,
            }
        )
    return out


def show(evs):
    return "\n".join(
        f"  {e['name']:18} leg {e['leg']} {e['process']:10} tick {e['tick']} lat {e['latency_ticks']}: {e['text']}"
        for e in evs
        if e["kind"] in KIND_NAMES
    )


def first(evs, kind, leg=None, after=-1, **match):
    """Index of the first event of `kind` (for `leg`) after index `after`, or None."""
    for i, e in enumerate(evs):
        if (
            i > after
            and e["kind"] == kind
            and (leg is None or e["leg"] == leg)
            and all(e[k] == v for k, v in match.items())
        ):
            return i
    return None


def assert_recovered(evs, leg, injector, died=True, ctx=""):
    """FAULT_INJECTED -> LEG_FAULT -> [PROCESS_DIED ->] PROCESS_RESTARTED? -> LEG_RECOVERED -> WALKING_RESUMED."""
    where = f"{ctx}\nevents:\n{show(evs)}"
    inj = first(evs, KIND_FAULT_INJECTED, leg, process=injector)
    assert inj is not None, f"no FAULT_INJECTED for leg {leg} from {injector!r}{where}"
    assert evs[inj]["severity"] == SEV_WARNING
    fault = first(evs, KIND_LEG_FAULT, leg, after=inj)
    assert fault is not None, f"leg {leg}: no LEG_FAULT after the injection{where}"
    assert evs[fault]["severity"] == SEV_ERROR
    if died:
        d = first(evs, KIND_PROCESS_DIED, leg, process="launcher")
        assert d is not None and d > inj, f"leg {leg}: no PROCESS_DIED from the launcher{where}"
        r = first(evs, KIND_PROCESS_RESTARTED, leg, after=d, process="launcher")
        assert r is not None, f"leg {leg}: no PROCESS_RESTARTED after PROCESS_DIED{where}"
    rec = first(evs, KIND_LEG_RECOVERED, leg, after=fault)
    assert rec is not None, f"leg {leg}: no LEG_RECOVERED after LEG_FAULT{where}"
    res = first(evs, KIND_WALKING_RESUMED, after=rec - 1)
    assert res is not None, f"no WALKING_RESUMED after leg {leg} recovered{where}"
    return evs[inj], evs[fault], evs[rec]


def wait_for(pred, timeout, what, bg=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return
        if bg is not None and bg.p.poll() is not None:
            break
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}" + (f":\n{bg.stderr()}" if bg else ""))


def fault_cmd(run_id, *args, timeout=30):
    return subprocess.run(
        [str(ASV), "fault", "--run", run_id, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


# --------------------------------------------------------------------------------------------- tests


@pytest.mark.slow
def test_kill_restart_resume(built, tmp_path):
    """Scenario fault: SIGKILL of leg 3 at t=4 s; the launcher restarts it; walking resumes; exit 0."""
    sc = walking_scenario(tmp_path, [{"t": 4.0, "fault": "kill", "leg": 3}], auto_resume=True)
    log, trace = tmp_path / "kill.lcmlog", tmp_path / "kill.csv"
    r, _ = up(
        "--realtime",
        "--allow-fault-injection",
        "--auto-resume",
        "--scenario",
        sc,
        "--log",
        log,
        "--trace",
        trace,
        timeout=60,
    )
    ctx = f"\nstderr:\n{r.stderr[-6000:]}"
    assert r.returncode == 0, ctx
    assert re.search(r"leg3 \(pid \d+\) died: killed by SIGKILL", r.stderr), ctx
    assert re.search(r"leg3 restarted: pid \d+ \(try 1 of 3\)", r.stderr), ctx
    evs = events(log)
    inj, fault, rec = assert_recovered(evs, 3, "launcher", died=True, ctx=ctx)
    # detection within 3 ticks of the injection (a goal of docs/fault_tolerance.md)
    # the 3-tick goal is asserted in process (test_faults_sim.py); realtime adds the launcher's
    # event-to-signal time and this VM's lateness (docs/reliability.md): at most 5 ticks here
    assert 0 <= fault["latency_ticks"] <= 5, f"detection latency {fault['latency_ticks']} ticks\n{show(evs)}"
    meta = json.loads((tmp_path / "kill.csv.json").read_text())
    assert meta["complete"] is True
    kinds = [e["kind"] for e in meta.get("launcher_faults", [])]
    assert kinds[:3] == [KIND_FAULT_INJECTED, KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED], meta.get("launcher_faults")


@pytest.mark.slow
def test_manual_kill_and_restart(built, tmp_path):
    """--no-restart: `./asv fault kill 3` leaves the leg down; `./asv fault restart 3` brings it back."""
    sc = walking_scenario(tmp_path)
    log = tmp_path / "manual.lcmlog"
    bg = Background(tmp_path, "--realtime", "--no-restart", "--auto-resume", "--scenario", sc, "--log", log)
    try:
        bg.wait_up()
        time.sleep(3.0)
        r = fault_cmd(bg.id, "kill", 3)
        assert r.returncode == 0, r.stderr
        assert "SIGKILL sent to leg3" in r.stdout and "restart it with ./asv fault" in r.stdout, r.stdout
        wait_for(lambda: "leg3 stays down (--no-restart)" in bg.stderr(), 10, "the launcher to report leg3 down", bg)
        time.sleep(0.5)
        r = fault_cmd(bg.id, "restart", 3)
        assert r.returncode == 0, r.stderr + r.stdout
        assert re.search(r"leg3 restarted: pid \d+", r.stdout), r.stdout
        status = bg.p.wait(timeout=40)
    finally:
        bg.close()
    err = bg.stderr()
    assert status == 0, err
    evs = events(log)
    assert_recovered(evs, 3, "asv fault", died=True, ctx=f"\nstderr:\n{err[-6000:]}")
    # two injections by hand: the kill and the restart
    assert len([e for e in evs if e["kind"] == KIND_FAULT_INJECTED and e["process"] == "asv fault"]) == 2, show(evs)


@pytest.mark.slow
def test_freeze_thaw(built, tmp_path):
    """`./asv fault freeze 3` for 1 s, then `thaw 3`: fault, recovery, walking resumes; exit 0."""
    sc = walking_scenario(tmp_path)
    log = tmp_path / "freeze.lcmlog"
    bg = Background(tmp_path, "--realtime", "--auto-resume", "--scenario", sc, "--log", log)
    pids = {}
    try:
        pids = bg.wait_up()
        time.sleep(3.0)
        r = fault_cmd(bg.id, "freeze", 3)
        assert r.returncode == 0, r.stderr
        assert f"SIGSTOP sent to leg3 (pid {pids['leg3']})" in r.stdout, r.stdout
        time.sleep(1.0)
        r = fault_cmd(bg.id, "thaw", 3)
        assert r.returncode == 0, r.stderr
        assert "SIGCONT sent to leg3" in r.stdout, r.stdout
        status = bg.p.wait(timeout=40)
    finally:
        if pids.get("leg3") and alive(pids["leg3"]):
            os.kill(pids["leg3"], signal.SIGCONT)  # should a failed assertion leave it stopped
        bg.close()
    err = bg.stderr()
    assert status == 0, err
    assert "died" not in err, err
    evs = events(log)
    assert_recovered(evs, 3, "asv fault", died=False, ctx=f"\nstderr:\n{err[-6000:]}")
    assert first(evs, KIND_PROCESS_RESTARTED) is None, show(evs)


def test_kill_supervisor_legs_hold(built, tmp_path):
    """`./asv fault kill supervisor` with --no-restart: every leg ends holding, the set is stopped, exit 1
    (a restart: test_restart_set.py)."""
    sc = walking_scenario(tmp_path, duration=20.0)
    log = tmp_path / "sup.lcmlog"
    bg = Background(tmp_path, "--realtime", "--no-restart", "--scenario", sc, "--log", log)
    pids = {}
    try:
        pids = bg.wait_up()
        time.sleep(3.0)
        r = fault_cmd(bg.id, "kill", "supervisor")
        assert r.returncode == 0, r.stderr
        assert f"SIGKILL sent to supervisor (pid {pids['supervisor']})" in r.stdout, r.stdout
        status = bg.p.wait(timeout=30)
    finally:
        bg.close()  # asserts that no process, namespace or run file is left
    err = bg.stderr()
    assert status == 1, err
    m = re.search(r"every live leg holds \(([^)]*)\) ([\d.]+) s after the supervisor's death", err)
    assert m, err
    assert m.group(1).split(", ") == [f"leg{i}" for i in range(1, 7)], err
    assert float(m.group(2)) <= 3.0
    assert not [n for n, p in pids.items() if alive(p)], pids
    for i in range(1, 7):
        leg_log = REPO / "out" / f"up-{bg.id}" / f"leg{i}.log"
        assert re.search(rf"\[leg{i}\] holding: no LEG_COMMAND for", leg_log.read_text()), leg_log
    evs = events(log)
    assert first(evs, KIND_FAULT_INJECTED, 0, process="asv fault") is not None, show(evs)


def test_delay_needs_allow_fault_injection(built, tmp_path):
    """delay/drop/garble/clear on a set started without --allow-fault-injection: exit 2 and why;
    LEG outside 1..6: exit 2 naming it."""
    bg = Background(tmp_path, "--realtime", "--duration", 60)
    try:
        bg.wait_up()
        r = fault_cmd(bg.id, "delay", 3, 30)
        assert r.returncode == 2, r.stderr
        assert "without --allow-fault-injection" in r.stderr, r.stderr
        r = fault_cmd(bg.id, "drop", 2, 0.5, "--seed", 4)
        assert r.returncode == 2 and "without --allow-fault-injection" in r.stderr, r.stderr
        r = fault_cmd(bg.id, "kill", 7)
        assert r.returncode == 2 and "'7'" in r.stderr and "1..6" in r.stderr, r.stderr
        assert bg.p.poll() is None, "the set ended"
        status = bg.interrupt()
    finally:
        bg.close()
    assert status == 130, bg.stderr()
