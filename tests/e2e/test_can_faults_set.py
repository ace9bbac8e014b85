"""The leg bus's faults in the process set (docs/legbus.md "Faults", docs/reliability.md "Leg-bus faults in the
process set"): `./asv up --lockstep --leg-bus --scenario S` with a CAN fault in the scenario's `faults` (the
launcher publishes CAN_FAULT_INJECT, asv_vehicle carries it out at the next tick's start and logs that tick), for
can-silence and can-babble: detection within 3 ticks of the observable tick, the supervisor's containment, recovery
after the can-clear (NMT restart by the leg controller), walking resumed, no leg faulty after the flood; the same
figures as asv_sim --leg-bus on the same scenario. Live injection with `./asv fault` into a running set, and the
refusals (a CAN fault for a set without a leg bus). Nothing is left running (test_processes.assert_clean)."""

import os
import re

import pytest
from asvctl.reliability import can_faults as cf
from asvctl.reliability import can_faults_set as cfs
from test_processes import ASV, BIN, REPO, SCEN, Background, up

SIM = BIN / "asv_sim"
pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")


def vehicle_log(run_id):
    return (REPO / "out" / f"up-{run_id}" / "vehicle.log").read_text()


def run_lockstep(tmp_path, kind, leg=3, hold=None):
    """The scenario through ./asv up --lockstep --leg-bus and through asv_sim --leg-bus: (set figures, sim
    figures, ./asv up's stderr)."""
    sc = cfs.scenario(kind, leg, hold=hold)
    path = cfs.write(sc, str(tmp_path))
    log = tmp_path / "set.lcmlog"
    r, rid = up("--lockstep", "--leg-bus", "--scenario", path, "--log", log, timeout=200)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "CAN_FAULT_INJECT published" in r.stderr, r.stderr[-3000:]
    s = cfs.analyse_set(str(log), vehicle_log(rid), kind, leg, sc)
    s["arbiter"] = cfs.arbiter_counters(str(REPO / "out" / f"up-{rid}"))
    assert "error" not in s, (s, vehicle_log(rid)[-2000:])
    m = cfs.run_sim_same(str(SIM), sc, str(tmp_path), kind, leg)
    assert "error" not in m, m
    return s, m, r.stderr


def test_silence_in_a_lockstep_set_is_detected_contained_and_recovered(leg_bus_set_built, tmp_path):
    s, m, err = run_lockstep(tmp_path, "can-silence", hold=0.5)  # 50 ticks of 125 ms (the legs' feedback wait)
    # the launcher publishes the entry when BODY_STATE reaches t = 3 s: the set does not wait for it, so the fault
    # starts a few ticks after the sim's tick 301
    assert m["injected"] == 301 and 0 <= s["injected"] - m["injected"] <= 30, (s["injected"], m["injected"])
    for r in (s, m):
        assert r["observable"] == r["injected"], r  # the first feedback of that tick is missing
        assert 1 <= r["latency_ticks"] <= 3, r
        assert r["per_leg"][3]["supervisor_fault_tick"] == r["detected"], r
        assert r["safe_stop_tick"] is not None, r  # the body stops (then resumes: "auto_resume")
        assert r["healthy_legs"] == [1, 2, 4, 5, 6], r
        assert r["recovered"] is not None and r["recovered"] >= r["end_tick"], r
        assert r["recovery_s"] <= 0.5, r
        assert r["walking_resumed_tick"] is not None, r
        assert r["faulty_at_end"] == [], r
    # the same detection as in process, counted from the fault's first tick; the same events up to the clear
    assert s["latency_ticks"] == m["latency_ticks"] and s["detected"] - s["injected"] == m["detected"] - m["injected"]
    before_clear = [e for e in cfs.relative(s["events"], s["injected"]) if e[0] < s["end_tick"] - s["injected"]]
    sim_before = [e for e in cfs.relative(m["events"], m["injected"]) if e[0] < s["end_tick"] - s["injected"]]
    assert before_clear == sim_before, (before_clear, sim_before)
    assert re.search(r"leg 3 faulty", err), err[-3000:]


def test_babble_in_a_lockstep_set_fails_legs_only_while_the_flood_lasts(leg_bus_set_built, tmp_path):
    s, m, err = run_lockstep(tmp_path, "can-babble")
    on, off = s["flood_ticks"]
    assert on == s["injected"] and off == s["end_tick"], (s["flood_ticks"], s["injected"], s["end_tick"])
    faulty = {n: p for n, p in s["per_leg"].items() if p["detected"] is not None}
    sim_faulty = {n for n, p in m["per_leg"].items() if p["detected"] is not None}
    # at id 0x001 on the shared bus the flood starves SYNC and every setpoint: in process every leg's feedback
    # misses its tick from the first; in the lockstep set a feedback is missing only when it has not come within
    # the legs' 125 ms wait, and the flood, refilled whenever asv_vehicle runs, lets a few frames through: a
    # leg's feedback may be missing on one tick and there on the next
    assert sim_faulty == {1, 2, 3, 4, 5, 6}, m["per_leg"]
    assert faulty and set(faulty) <= sim_faulty, s["per_leg"]
    for n, p in faulty.items():
        assert on <= p["observable"] <= p["run_start"] < off, (n, p)
        assert 1 <= p["latency_run_ticks"] <= 3, (n, p)  # from the first tick of the missing run that made it
        assert p["detected"] < off, (n, p)
        # recovered within 0.5 s of the flood's end (under load a leg whose feedback passes for 100 ms recovers
        # during the flood, and may fail again)
        last = max((t for t, k, leg in s["events"] if k == "LEG_RECOVERED" and leg == n), default=None)
        assert last is not None and last >= p["detected"] and (last - off) * cf.DT <= 0.5, (n, p, s["events"])
    assert not [e for e in s["events"] if e[1] == "LEG_FAULT" and e[0] >= off], s["events"]
    for n, p in m["per_leg"].items():
        assert p["observable"] == m["injected"] and 1 <= p["latency_ticks"] <= 3, (n, p)
    assert s["faulty_at_end"] == [] and m["faulty_at_end"] == [], (s, m)  # no leg faulty after the flood
    assert s["walking_resumed_tick"] is not None and m["walking_resumed_tick"] is not None
    # the flood on the udp bus: its frames in the frame log, the arbiter's queue (15 frames at most in a run
    # without it), the leg-ticks whose feedback came during the flood against those after it
    assert s["babble_frames"] > 100, s["babble_frames"]
    assert s["arbiter"]["max_queue"] > 100 and s["arbiter"]["dropped_full"] == 0, s["arbiter"]
    share = s["feedback_share"]
    assert share["flood"] < 0.9 and share["after"] == 1.0, share


def test_a_can_fault_needs_a_set_with_a_leg_bus(leg_bus_set_built, tmp_path):
    # a scenario with a CAN fault and no leg bus: refused before anything starts, naming the entry
    sc = cfs.scenario("can-silence")
    sc["name"] = "no_bus"
    r, _ = up("--lockstep", "--scenario", cfs.write(sc, str(tmp_path)), timeout=60)
    assert r.returncode == 2, r.stderr
    assert "faults[0]: can-silence acts on the leg bus, and this set has none" in r.stderr, r.stderr


@pytest.mark.heavy
def test_live_can_faults_with_asv_fault(leg_bus_set_built, tmp_path):
    """A lockstep set walking with the bus (lockstep, because a realtime set with the bus on a loaded 2-core
    machine can miss feedback by itself, which would blur the figures): ./asv fault can-silence 2 makes leg 2 faulty within 3 ticks of the tick
    asv_vehicle carried it out on, can-clear recovers it and walking resumes; a set without the bus refuses
    ./asv fault can-silence with exit 2."""
    import subprocess
    import time

    def fault(run_id, *a):
        return subprocess.run(
            [str(ASV), "fault", "--run", run_id, *a],
            capture_output=True,
            text=True,
            timeout=60,
            stdin=subprocess.DEVNULL,
        )

    def wait_for(bg, text, timeout=10):
        deadline = time.monotonic() + timeout
        while text not in bg.stderr() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert text in bg.stderr(), bg.stderr()[-3000:]

    log = tmp_path / "live.lcmlog"
    args = ("--lockstep", "--scenario", SCEN / "wave_straight.json", "--duration", 30, "--auto-resume")
    bg = Background(tmp_path, *args, "--leg-bus", "--allow-fault-injection", "--log", log)
    try:
        bg.wait_up(60)
        time.sleep(2.0)  # walking
        r = fault(bg.id, "can-silence", "2")
        assert r.returncode == 0 and "CAN_FAULT_INJECT published" in r.stdout, r.stderr + r.stdout
        wait_for(bg, "leg 2 faulty")
        time.sleep(1.0)
        r = fault(bg.id, "can-clear", "2")
        assert r.returncode == 0, r.stderr
        assert bg.p.wait(120) == 0, bg.stderr()[-3000:]
        vtext = vehicle_log(bg.id)
    finally:
        bg.close()
    ticks = cfs.fault_ticks(vtext)
    assert len(ticks) == 2 and ticks[0] < ticks[1], vtext[-2000:]
    sc = {"faults": [{"t": 0, "fault": "can-silence", "leg": 2}]}
    res = cfs.analyse_set(str(log), vtext, "can-silence", 2, sc)
    assert res["observable"] == res["injected"] == ticks[0] and 1 <= res["latency_ticks"] <= 3, res
    assert res["recovered"] is not None and 0 <= res["recovery_s"] <= 0.5, res
    assert res["walking_resumed_tick"] is not None and res["faulty_at_end"] == [], res

    plain = Background(tmp_path, "--realtime", "--allow-fault-injection", "--duration", 30)
    try:
        plain.wait_up(60)
        r = fault(plain.id, "can-silence", "2")
        assert r.returncode == 2, r.stderr + r.stdout
        assert "has no leg bus" in r.stderr, r.stderr
    finally:
        plain.close()
