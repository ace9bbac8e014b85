"""Fault tolerance in asv_sim, deterministic (docs/fault_tolerance.md).

Scenario `faults` are simulated in process: a killed leg node is destroyed and restarted as a fresh
node after `restart_backoff`; delay and drop act on the leg's states in simulated time. Every run is
measured from its LCM log by asvctl.fault_metrics (the figures of ./asv reliability):

- kill of a front leg (1) and a middle leg (3), wave and FTL gait, in the middle of a support phase
  and in the middle of a transfer phase of that leg (read from a fault-free run's trace): LEG_FAULT
  within 3 ticks of the injection, standstill (SAFE_STOP), zero slip of every healthy foot, a dragged
  failed foot (> 1 mm, no more than the body's stopping distance from the fault) only where it was
  supporting (else < 1e-6 m), restart, LEG_RECOVERED, WALKING_RESUMED, and in FTL after the resume
  every following foot lands on the leading foot's foothold (< 1 mm);
- delay 5 ms / 30 ms and drop 0.02 / 0.5 (dt 10 ms, miss limit 2): below no fault, above a fault;
- with containment disabled (asv_sim --no-containment, no restart) a killed supporting leg's foot is
  dragged along with the distance walked: more than the contained stopping distance, growing;
- two identical fault runs give byte-identical traces.
"""

import json
import subprocess

import asvctl.fault_metrics as fm
import pytest
from asvctl.reliability import matrix as rel  # the scenarios of the fault matrix
from conftest import SIM  # noqa: F401

SLIP_ZERO = 1e-6
DETECT_TICKS = 3


def sim(scenario, tmp, name, *extra, trace=False):
    """Run asv_sim on a scenario dict; returns (CompletedProcess, log path, trace path or None)."""
    sp = tmp / f"{name}.json"
    sp.write_text(json.dumps(scenario, indent=1))
    log = tmp / f"{name}.lcmlog"
    cmd = [str(SIM), str(sp), "--log", str(log), "--quiet", *extra]
    tr = None
    if trace:
        tr = tmp / f"{name}.csv"
        cmd += ["--trace", str(tr)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    return r, log, tr, sp


def measure(scenario, tmp, name, *extra, trace=False, status=0):
    r, log, tr, sp = sim(scenario, tmp, name, *extra, trace=trace)
    assert r.returncode == status, f"asv_sim exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return fm.analyse(str(log), str(sp)), log, tr


def only_fault(res):
    assert not res["false_faults"], f"LEG_FAULT without an injection: {res['false_faults']}"
    faults = res["faults"]
    assert len(faults) == 1, f"expected one injected fault, got {faults}"
    return faults[0]


@pytest.fixture(scope="module")
def phases(sim_built, tmp_path_factory):
    """(gait, leg, 'support'|'transfer') -> injection time t in the middle of that phase."""
    d = tmp_path_factory.mktemp("phases")
    out = {}
    for gait in rel.GAITS:
        base = rel.base_scenario(gait, rel.PHASE_FROM_S + 8.0)
        r, _, tr, _ = sim(base, d, f"base_{gait}", trace=True)
        assert r.returncode == 0, r.stderr
        states = rel.read_states(tr)
        for leg in (1, 3):
            for ph in rel.PHASES:
                ts, _ = rel.injection_times(states, leg, ph, 1)
                out[(gait, leg, ph)] = ts[0]
    return out


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("faults")


KILLS = [(g, leg, ph) for g in ("wave", "ftl") for leg in (1, 3) for ph in ("support", "transfer")]


@pytest.mark.parametrize("gait,leg,phase", KILLS, ids=[f"{g}-leg{l}-{p}" for g, l, p in KILLS])
def test_kill_detected_contained_recovered_resumed(phases, work, gait, leg, phase):
    t = phases[(gait, leg, phase)]
    sc = rel.fault_scenario(gait, "kill", leg, t)
    res, log, _ = measure(sc, work, f"kill_{gait}_{leg}_{phase}")
    f = only_fault(res)
    where = f"{gait} kill leg {leg} {phase} at t {t} (tick {f['acts_tick']})"
    assert f["kind"] == "kill", f
    # the fault acts before tick round(t/dt)+1; the injection event is stamped with the tick before
    assert f["acts_tick"] == f["scenario_acts_tick"] == round(t / sc["dt"]) + 1, (f["injection"], f["acts_tick"])
    # the phase the fault met (the trace's sub-phase was picked from a fault-free run)
    assert f["supporting"] == (phase == "support"), (where, f["sub_phase_at_fault"], f["supporting"])
    # detection: LEG_FAULT within 3 ticks of the injection
    assert f["detected"], f"{where}: no LEG_FAULT\n{json.dumps(res['event_counts'])}"
    assert 0 < f["latency_ticks"] <= DETECT_TICKS, (where, f["fault"])
    assert 0 < f["latency_ticks_own"] <= DETECT_TICKS, (where, f["injection"], f["fault"])
    assert f["latency_s"] == pytest.approx(f["latency_ticks"] * sc["dt"]), f["fault"]
    assert f["faulty_bit_seen"], "BODY_STATE.faulty_legs never showed the leg"
    # containment: the body stops (SAFE_STOP, rates < 1e-3 from then on until the resume)
    assert f["safe_stop"] is not None, f"{where}: no SAFE_STOP"
    assert f["standstill_tick"] is not None and f["standstill_holds"], (where, f["standstill_tick"])
    # SAFE_STOP once every body rate is below 1e-3 (fault_metrics.STILL) and every healthy leg supports
    assert f["safe_stop"]["tick"] >= f["standstill_tick"], (
        f"{where}: SAFE_STOP at tick {f['safe_stop']['tick']}, rates below {fm.STILL} only from tick "
        f"{f['standstill_tick']}"
    )
    assert set(f["modes_while_stopped"]) <= {2, 3} and 3 in f["modes_while_stopped"], f["modes_while_stopped"]
    # no healthy foot slips; the failed foot is dragged only where it was supporting
    assert res["healthy_slip_max_m"] < SLIP_ZERO, (where, res["healthy_slip_where"])
    if phase == "support":
        assert f["drag_m"] > 1e-3, (where, f["drag_m"])
        # no more than the body's stopping distance from the fault at that foot (the body point where it
        # stood: a foot locked in the body moves with it)
        assert f["drag_m"] <= f["stop_distance_at_foot_m"] + SLIP_ZERO, (
            where,
            f["drag_m"],
            f["stop_distance_at_foot_m"],
            f["stop_distance_from_acting_m"],
        )
        # the restarted leg takes the foot where it stands (the echo): no jump on the ground
        assert f["failed_foot_jump_m"] < SLIP_ZERO, (
            f"{where}: the failed leg's supporting foot jumped {f['failed_foot_jump_m']} m at tick "
            f"{f['failed_foot_jump_tick']} (restart at {f['restarted'] and f['restarted']['tick']})"
        )
    else:
        assert f["drag_m"] < SLIP_ZERO, (where, f["drag_m"])
    # recovery: restarted (after the back-off), recovered, walking resumed
    assert f["restarted"] is not None, f"{where}: no PROCESS_RESTARTED"
    assert f["restarted"]["tick"] - f["injection"]["tick"] == pytest.approx(sc["restart_backoff"] / sc["dt"], abs=1), (
        f["restarted"],
        f["injection"],
    )
    assert f["recovered"] is not None, f"{where}: no LEG_RECOVERED"
    assert f["recovery_from_restart_s"] <= rel.RECOVERY_S, (where, f["recovery_from_restart_s"])
    assert f["walking_resumed"], f"{where}: no WALKING_RESUMED / mode not WALKING after it: {f['resumed']}"
    assert f["resumed"]["tick"] >= f["recovered"]["tick"]
    if gait == "ftl":
        fol = f["ftl_follow"]
        assert fol and fol["count"] >= 4, (where, fol)
        assert fol["max_m"] < 1e-3, (where, fol["worst"])


@pytest.mark.parametrize("kind,fault", [("delay5", False), ("delay30", True), ("drop2", False), ("drop50", True)])
def test_delay_and_drop_below_and_above_the_threshold(phases, work, kind, fault):
    t = phases[("wave", 3, "support")]
    seed = {"drop2": 3, "drop50": 1}.get(kind)
    sc = rel.fault_scenario("wave", kind, 3, t, seed=seed)
    res, _, _ = measure(sc, work, f"thr_{kind}")
    assert not res["false_faults"], res["false_faults"]
    f = res["faults"][0]
    assert f["kind"] == sc["faults"][0]["fault"]
    if kind.startswith("drop"):
        # the seed decides which states are lost; the log shows them: the rule is 2 consecutive misses
        assert f["missed_states"] >= 1, "drop dropped nothing"
        assert f["rule_expects_fault"] == fault, (
            f"seed {seed}: first run of 2 missed states at {f['miss_streak_tick']}; pick another seed"
        )
    if fault:
        assert f["detected"], f"{kind}: no LEG_FAULT"
        lat = f["latency_from_streak_ticks"] if kind.startswith("drop") else f["latency_ticks"]
        assert 0 < lat <= DETECT_TICKS, (kind, lat, f["fault"])
        assert f["recovered"] is not None and f["walking_resumed"], (kind, f["recovered"], f["resumed"])
    else:
        assert not f["detected"], f"{kind}: LEG_FAULT below the threshold: {f.get('fault')}"
        assert res["event_counts"].get("leg_fault", 0) == 0
        assert res["event_counts"].get("safe_stop", 0) == 0
    # every other foot (and the injected leg's once it is faulty and locked: its drag) stays put; a
    # dropped state below the threshold is one tick without a setpoint for asv_vehicle, reported apart
    assert res["healthy_slip_max_m"] < SLIP_ZERO, res["healthy_slip_where"]
    if not fault:
        print(
            f"{kind}: slip of the injected leg's foot {f['affected_slip_m']:.3g} m "
            f"({f['missed_states']} states not sent)"
        )


def test_without_containment_the_dead_supporting_foot_is_dragged_along(phases, work):
    """--no-containment keeps walking: the locked supporting foot of a killed leg (no restart) is
    dragged with the distance walked, beyond the contained stopping distance and growing."""
    t = phases[("wave", 3, "support")]
    contained = rel.fault_scenario("wave", "kill", 3, t)
    rc, _, _ = measure(contained, work, "contained_kill")
    stop = only_fault(rc)["stop_distance_from_acting_m"]
    drags = []
    for after in (2.0, 4.0):
        sc = rel.fault_scenario("wave", "kill", 3, t, after_s=after, auto_restart=False)
        # a leg still faulty at the end: exit 1 (docs/fault_tolerance.md: a run that recovers exits 0)
        res, log, _ = measure(sc, work, f"nocontain_{after:g}", "--no-containment", status=1)
        f = only_fault(res)
        assert f["detected"] and f["supporting"], f
        assert f["restarted"] is None and f["standstill_tick"] is None
        assert res["healthy_slip_max_m"] < SLIP_ZERO, res["healthy_slip_where"]
        series = fm.drag_series(str(log), 3, f["acts_tick"])
        # the foot moves with the body: drag == body travel since the fault, at every tick
        assert all(c for _, _, _, c in series), "the dead foot left the ground"
        worst = max(abs(s - d) for _, s, d, _ in series)
        assert worst < 1e-6, f"drag differs from the body travel by {worst} m"
        samples = [s for _, s, _, _ in series[::50]]
        assert all(b > a + 1e-3 for a, b in zip(samples, samples[1:])), samples
        drags.append(f["drag_m"])
    assert drags[0] > stop + 0.1, (drags, stop)
    assert drags[1] > drags[0] + 0.5, drags


def test_fault_runs_are_deterministic(phases, work):
    t = phases[("ftl", 3, "transfer")]
    sc = rel.fault_scenario("ftl", "kill", 3, t)
    (ra, _, a, _), (rb, _, b, _) = (sim(sc, work, f"det_{x}", trace=True) for x in "ab")
    assert ra.returncode == 0 and rb.returncode == 0, ra.stderr + rb.stderr
    assert a.read_bytes() == b.read_bytes()
