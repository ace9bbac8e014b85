"""The leg bus's faults in the process set (docs/legbus.md "Faults", docs/reliability.md "Leg-bus faults in the
process set").

    .venv/bin/python -m asvctl.reliability.can_faults_set [--kinds K,..] [--leg N] [--clock lockstep|realtime]
                                                          [--no-sim] [--json F] [--markdown F]

One `./asv up --leg-bus --scenario S --log L` per CAN fault kind (wave gait straight at 0.5 m/s, dt 10 ms, the fault
on one leg at t = 3 s, auto resume) and, for comparison, `asv_sim --leg-bus` on the same scenario. A fault's
duration counts on the actuator board's clock, which in a set is the wall clock and in a lockstep set runs at no
fixed pace against the ticks (a tick whose feedback is missing lasts the controllers' 125 ms wait): so here every
fault but bus-off (its rejoin time is the fault) is given without an end and ended by a `can-clear` entry at
t + HOLD in simulated time (the babble with a duration longer than the run). asv_vehicle carries out each fault at
the start of the tick of the next LEG_COMMAND and logs that tick (`tick K: N CAN fault(s) carried out`); the
launcher publishes the entries when the set's BODY_STATE reaches their t, so in a lockstep set, which does not
wait for the launcher, a fault starts a few ticks after round(t/dt) + 1 (the sim's tick). The figures
(asvctl.reliability.can_faults.analyse) are counted from the tick the vehicle logged: observable, detected,
latency = detected - observable + 1, safe stop, recovery after the clear, walking resumed, legs faulty at the end;
for the babble also the setpoint -> feedback round trip (LEG_ACTUATORS_n.latency_us, wall clock) during the flood
against the rest of the run, the flood's frames in the recorder's frame log (CAN_FRAME) and the arbiter's counters.
"""

import argparse
import json
import os
import re
import subprocess
import sys

from .. import paths
from . import can_faults as cf

HOLD = {  # simulated seconds from the fault to its can-clear; bus-off ends by its own rejoin time
    "can-silence": 1.0,
    "can-stuck": 1.0,
    "can-corrupt": 1.0,
    "can-stale": 1.0,
    "can-babble": cf.BABBLE_S,
}
AFTER_S = 3.0  # simulated time after the fault's end
LONG_BABBLE_S = 600.0  # longer than any run here: the can-clear ends the flood
BABBLE_ID = 0x001


def scenario(kind, leg=3, hold=None, t=cf.INJECT_S, after=AFTER_S, name=None, gait="wave"):
    """A scenario dict for the set and the sim: the fault on `leg` at t, ended by can-clear at t + hold (bus-off:
    by its rejoin time)."""
    p = dict(cf.KINDS[kind])
    if kind == "can-busoff":
        end = float(p["duration"])
        faults = [{"t": t, "fault": kind, "leg": leg, **p}]
    else:
        end = float(HOLD[kind] if hold is None else hold)
        p["duration"] = LONG_BABBLE_S if kind == "can-babble" else 0
        faults = [{"t": t, "fault": kind, "leg": leg, **p}, {"t": round(t + end, 6), "fault": "can-clear", "leg": leg}]
    sc = cf.scenario(kind, gait, leg, params=p, t=t, name=name or f"set_{kind}_leg{leg}")
    sc["faults"] = faults
    sc["duration"] = round(t + end + after, 6)
    sc["description"] = f"{kind} on leg {leg} at {t} s for {end} s, {gait} gait straight at {cf.SPEED} m/s"
    return sc


def write(sc, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, sc["name"] + ".json")
    with open(path, "w") as f:
        json.dump(sc, f, indent=1)
    return path


def run_set(asv, sc, out_dir, run_id, clock="lockstep", extra=(), timeout=300, env=None):
    """./asv up --CLOCK --leg-bus --scenario S --log L --run-id ID to its end; (CompletedProcess, log path)."""
    path = write(sc, out_dir)
    log = os.path.join(out_dir, sc["name"] + ".lcmlog")
    if os.path.exists(log):
        os.remove(log)
    cmd = [asv, "up", f"--{clock}", "--leg-bus", "--scenario", path, "--log", log, "--run-id", run_id, *extra]
    r = subprocess.run(
        cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL, env=env or os.environ.copy()
    )
    return r, log


def fault_ticks(vehicle_log_text):
    """The ticks at which asv_vehicle carried out CAN faults (its log's 'tick K: N CAN fault(s) carried out')."""
    return [int(k) for k in re.findall(r"tick (\d+): \d+ CAN fault\(s\) carried out", vehicle_log_text)]


def babble_ticks(vehicle_log_text, leg):
    """(first tick of the flood, first tick after it) from asv_vehicle's log, None where absent."""
    on = re.search(rf"tick (\d+): the babble of actuator {leg} floods its bus", vehicle_log_text)
    off = re.search(rf"tick (\d+): the babble of actuator {leg} has ended", vehicle_log_text)
    return (int(on.group(1)) if on else None, int(off.group(1)) if off else None)


def event_sequence(log, since_tick=0):
    """[(tick, kind name, leg)], sorted, of the supervisor's and the legs' EVENTs from `since_tick` on (who injected
    the fault, and the texts, differ between the set and the sim; these do not)."""
    from asv import event_t

    names = {getattr(event_t, n): n[5:] for n in dir(event_t) if n.startswith("KIND_")}
    keep = {"LEG_FAULT", "ACTUATOR_FAULT", "SAFE_STOP", "LEG_RECOVERED", "WALKING_RESUMED"}
    out = []
    for e in log["events"]:
        name = names.get(e.kind, str(e.kind))
        if name in keep and e.tick >= since_tick:
            out.append((e.tick, name, e.leg))
    return sorted(out)  # within a tick the processes' events come in any order


def frames_of(log_path, ids):
    """Delivery times [s] per identifier in the recorder's CAN_FRAME records."""
    import lcm
    from asv import can_frame_t

    out = {i: [] for i in ids}
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == "CAN_FRAME":
            m = can_frame_t.decode(ev.data)
            if m.id in out:
                out[m.id].append(m.utime * 1e-6)
    return out


def round_trips(log, first, last):
    """LEG_ACTUATORS_n.latency_us (setpoint sent -> feedback taken, wall clock) of every leg: (inside the ticks
    first..last, the rest), each a list [us] of the ticks that had feedback."""
    inside, rest = [], []
    for n in range(1, 7):
        for a in log["act"][n]:
            if a.latency_us < 0 or not a.feedback_valid:
                continue
            (inside if first <= a.tick <= last else rest).append(a.latency_us)
    return inside, rest


def pct(values, p):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]


def analyse_set(log_path, vehicle_text, kind, leg, sc, dt=cf.DT):
    """The figures of one set run (analyse()'s, counted from the ticks asv_vehicle logged)."""
    log = cf.read_log(log_path)
    ticks = fault_ticks(vehicle_text)
    if not ticks:
        return {"error": "asv_vehicle carried out no CAN fault (its log has no 'CAN fault(s) carried out')"}
    injected = ticks[0]
    if kind == "can-busoff":  # rejoins by itself after its duration on the board's (wall) clock: the first
        end = None  # tick with feedback again is where it ended as the controller sees it
        for a in log["act"][leg]:
            if a.tick > injected and a.feedback_valid:
                end = a.tick
                break
    else:
        end = ticks[1] if len(ticks) > 1 else None
    r = cf.analyse(log, kind, leg, sc["faults"][0], dt=dt, injected=injected, end_tick=end)
    if "error" in r:
        return r
    r["scheduled"] = round(sc["faults"][0]["t"] / dt) + 1  # the tick asv_sim starts it on
    r["events"] = event_sequence(log, injected)
    r["wall_ticks"] = None
    if kind == "can-babble":
        # the flood lets a frame through now and then (asv_vehicle refills it only when it runs): a leg's feedback
        # may be missing on a tick and there on the next, so the detection is counted from the first tick of the
        # run of missing feedback that made the fault (as for drop's runs of missed states)
        for n, p in r["per_leg"].items():
            p["run_start"], p["latency_run_ticks"] = None, None
            if p["detected"] is None:
                continue
            valid = {a.tick: a.feedback_valid for a in log["act"][n]}
            k = p["detected"]
            while valid.get(k - 1) is False:
                k -= 1
            p["run_start"], p["latency_run_ticks"] = k, p["detected"] - k + 1
        r["latency_first_missing_ticks"] = r["latency_ticks"]
        r["latency_ticks"] = r["per_leg"][leg]["latency_run_ticks"]
        on, off = babble_ticks(vehicle_text, leg)
        r["flood_ticks"] = (on, off)
        if on is not None and off is not None:
            inside, rest = round_trips(log, on, off + 10)
            r["round_trip_us"] = {
                "flood": {"n": len(inside), "p50": pct(inside, 0.5), "max": max(inside, default=None)},
                "rest": {"n": len(rest), "p50": pct(rest, 0.5), "p99": pct(rest, 0.99), "max": max(rest, default=None)},
            }
            # leg-ticks with feedback during the flood, and from 20 ticks after it to the end
            during = [a.feedback_valid for n in range(1, 7) for a in log["act"][n] if on <= a.tick < off]
            after = [a.feedback_valid for n in range(1, 7) for a in log["act"][n] if a.tick >= off + 20]
            r["feedback_share"] = {
                "flood": sum(during) / len(during) if during else None,
                "after": sum(after) / len(after) if after else None,
                "flood_leg_ticks": len(during),
            }
            fr = frames_of(log_path, [BABBLE_ID])[BABBLE_ID]
            r["babble_frames"] = len(fr)
            r["babble_span_s"] = (fr[-1] - fr[0]) if len(fr) > 1 else None
    return r


def arbiter_counters(out_dir_of_run, name="arbiter"):
    """The arbiter's last JSON counters (out/up-ID/arbiter.log, printed at SIGTERM), the fields of interest."""
    path = os.path.join(out_dir_of_run, f"{name}.log")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        lines = [ln for ln in f.read().splitlines() if ln.startswith("{")]
    if not lines:
        return None
    d = json.loads(lines[-1])
    keep = ("arrived", "forwarded", "dropped_full", "kernel_drops", "max_queue", "busy_time", "max_late", "mean_late")
    return {**{k: d.get(k) for k in keep}, "sync": d.get("sync")}


def run_sim_same(sim, sc, out_dir, kind, leg):
    """asv_sim --leg-bus on the same scenario: analyse()'s figures with the clear's tick as the end."""
    rc, _out, err, log_path = cf.run_sim(sim, dict(sc, name=sc["name"] + "_sim"), out_dir)
    if rc != 0:
        return {"error": f"asv_sim exit {rc}: {err.strip()[-500:]}"}
    log = cf.read_log(log_path)
    injected = round(sc["faults"][0]["t"] / cf.DT) + 1
    end = round(sc["faults"][1]["t"] / cf.DT) + 1 if len(sc["faults"]) > 1 else None
    r = cf.analyse(log, kind, leg, sc["faults"][0], injected=injected, end_tick=end)
    if "error" not in r:
        r["events"] = event_sequence(log, injected)
    return r


def relative(events, injected):
    """The event sequence with ticks counted from the fault's first tick."""
    return [(t - injected, k, n) for t, k, n in events]


def table(rows):
    """docs/reliability.md's table: per kind, the set against asv_sim on the same scenario."""
    lines = [
        "| kind | run | fault from tick | observable (ticks after) | detected | latency (ticks) | safe stop | "
        "fault ends (tick) | recovered (s after the end) | walking resumed | faulty at the end |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in rows:
        if "error" in r:
            lines.append(f"| {r.get('kind', '?')} | {name} | {r['error'][:80]} |" + " |" * 8)
            continue
        lines.append(
            f"| {r['kind']} | {name} | {r['injected']} | "
            f"{cf._f(r['observable'] - r['injected'] if r['observable'] is not None else None, '{}')} | "
            f"{cf._f(r['detected'], '{}')} | {cf._f(r['latency_ticks'], '{}')} | "
            f"{cf._f(r['safe_stop_tick'], '{}')} | {cf._f(r['end_tick'], '{}')} | "
            f"{cf._f(r['recovery_s'], '{:.2f}')} | {cf._f(r['walking_resumed_tick'], '{}')} | "
            f"{', '.join(map(str, r['faulty_at_end'])) or 'none'} |"
        )
    return "\n".join(lines) + "\n"


def misses(r):
    """The goals of docs/legbus.md "Faults" a set run missed (texts; empty: none)."""
    if "error" in r:
        return [r["error"]]
    out = []
    legs = r["per_leg"].items() if r["kind"] == "can-babble" else [(r["leg"], r["per_leg"][r["leg"]])]
    for n, p in legs:
        if p["detected"] is None:
            if r["kind"] != "can-babble":
                out.append(f"leg {n}: not detected")
            continue
        limit = cf.CORRUPT_N if r["kind"] == "can-corrupt" else 3
        lat = p.get("latency_run_ticks") or p["latency_ticks"]  # babble: from the run of missing feedback
        if lat > limit:
            out.append(f"leg {n}: detection latency {lat} ticks > {limit}")
        if p["recovered"] is None:
            out.append(f"leg {n}: not recovered")
    if r["kind"] == "can-babble" and not any(p["detected"] for p in r["per_leg"].values()):
        out.append("no leg faulty during the flood")
    if r["walking_resumed_tick"] is None:
        out.append("walking not resumed")
    if r["faulty_at_end"]:
        out.append(f"legs faulty at the end: {r['faulty_at_end']}")
    return out


def run_kind(asv, out_dir, kind, leg, clock, run_id, gait="wave", env=None):
    """One set run of `kind` on `leg`: (scenario, figures) with "kind", "clock", "leg", "gait" and the arbiter's
    counters; an "error" instead of the figures when ./asv up failed or timed out."""
    sc = scenario(kind, leg, gait=gait)
    try:
        r, log = run_set(asv, sc, out_dir, run_id, clock, env=env)
        rc, err = r.returncode, r.stderr
    except subprocess.TimeoutExpired:
        rc, err, log = "timeout", "", ""
    run_dir = os.path.join(paths.OUT, f"up-{run_id}")
    vpath = os.path.join(run_dir, "vehicle.log")
    vtext = open(vpath).read() if os.path.exists(vpath) else ""
    if rc == 0 and os.path.exists(log):
        res = analyse_set(log, vtext, kind, leg, sc)
    else:
        res = {"error": f"./asv up exit {rc}: {err.strip()[-300:]}"}
    res.update(kind=kind, clock=clock, leg=leg, gait=gait, arbiter=arbiter_counters(run_dir))
    return sc, res


def run_matrix(asv, out_dir, kinds=tuple(cf.KINDS), leg=3, clock="lockstep", progress=None, env=None):
    """One set run per kind on `leg` (./asv reliability's set part): [{"kind", "clock", "leg", ..., "miss"}]."""
    env = dict(env or os.environ, ASV_UP_NO_BUILD="1")
    results = []
    for i, kind in enumerate(kinds):
        _, res = run_kind(asv, out_dir, kind, leg, clock, f"cfs{os.getpid() % 10000}{leg}{i}", env=env)
        res["miss"] = misses(res)
        results.append(res)
        if progress:
            progress(res)
    return results


def goal_rows(results):
    """(goal, ok, measured) for ./asv reliability's goal table."""
    ok = [r for r in results if "error" not in r]
    lat = [
        (r["kind"], p.get("latency_run_ticks") or p["latency_ticks"])
        for r in ok
        for n, p in r["per_leg"].items()
        if p["latency_ticks"] is not None and (r["kind"] == "can-babble" or n == r["leg"])
    ]
    other = [x for k, x in lat if k != "can-corrupt"]
    corrupt = [x for k, x in lat if k == "can-corrupt"]
    bad = [r for r in results if r["miss"]]
    return [
        (
            "process set, leg bus: detection within 3 ticks of the observable tick (can-corrupt: N = 8), recovered, "
            "walking resumed, no leg faulty at the end",
            bool(ok) and not bad,
            f"max {max(other, default=0)} ticks over {len(other)} faults, can-corrupt {max(corrupt, default=0)}; "
            f"{len(bad)} of {len(results)} runs missed a goal",
        )
    ]


def section(results):
    """docs/reliability.md's lines for ./asv reliability's set runs."""
    clock = results[0]["clock"] if results else "lockstep"
    lines = [
        f"## Leg-bus faults in the process set (`./asv up --{clock} --leg-bus`, one leg per kind)",
        "",
        "By asvctl.reliability.can_faults_set (docs/legbus.md \"Faults\", \"In the process set\"): wave gait "
        f"straight at {cf.SPEED} m/s, dt 10 ms, the fault at t = {cf.INJECT_S:g} s, ended by `can-clear` after "
        f"{HOLD['can-silence']:g} s (babble {HOLD['can-babble']:g} s, id 0x001; bus-off by its "
        f"{cf.BUSOFF_S:g} s rejoin), `\"auto_resume\": true`; ticks counted from the tick asv_vehicle logged for "
        "the fault; the columns as in the section above.",
        "",
        table([(f"set ({clock})", r) for r in results]),
    ]
    bad = [r for r in results if r["miss"]]
    if bad:
        lines += ["Missed goals:", ""] + [f"- {r['kind']} leg {r['leg']}: {'; '.join(r['miss'])}" for r in bad]
        lines.append("")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--asv", default=os.path.join(paths.ROOT, "asv"))
    ap.add_argument("--sim", default=os.path.join(paths.ROOT, "build", "bin", "asv_sim"))
    ap.add_argument("--out", default=os.path.join(paths.OUT, "can_faults_set"))
    ap.add_argument("--kinds", default=",".join(cf.KINDS))
    ap.add_argument("--leg", type=int, default=3)
    ap.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--gait", choices=("wave", "ftl"), default="wave", help="the gait walked (straight at 0.5 m/s)")
    ap.add_argument("--no-sim", action="store_true", help="no asv_sim comparison")
    ap.add_argument("--json", help="write the figures to this file")
    ap.add_argument("--markdown", help="write the table to this file")
    a = ap.parse_args(argv)
    env = dict(os.environ, ASV_UP_NO_BUILD="1")
    rows, results = [], []
    for i, kind in enumerate(k for k in a.kinds.split(",") if k):
        if kind not in cf.KINDS:
            print(f"--kinds: {kind!r} is not one of {', '.join(cf.KINDS)}", file=sys.stderr)
            return 2
        sc, res = run_kind(a.asv, a.out, kind, a.leg, a.clock, f"cfs{os.getpid() % 10000}{i}", a.gait, env)
        rows.append((f"set ({a.clock}, {a.gait})", res))
        results.append({"kind": kind, "set": res})
        if not a.no_sim:
            s = run_sim_same(a.sim, sc, a.out, kind, a.leg)
            s.setdefault("kind", kind)
            rows.append((f"asv_sim ({a.gait})", s))
            results[-1]["sim"] = s
        print(
            f"{kind}: set {json.dumps({k: res.get(k) for k in ('injected', 'observable', 'detected', 'latency_ticks', 'end_tick', 'recovered', 'recovery_s', 'walking_resumed_tick', 'faulty_at_end', 'round_trip_us', 'babble_frames', 'error')})}",
            file=sys.stderr,
            flush=True,
        )
    md = table(rows)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1, default=str)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
