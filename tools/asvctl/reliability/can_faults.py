"""The leg bus's faults in process (docs/legbus.md "Faults", docs/reliability.md "Leg-bus faults in process").

    .venv/bin/python -m asvctl.reliability.can_faults [--out DIR] [--kinds K,..] [--gaits wave,ftl] [--legs 1,..]
                                                      [--json F] [--markdown F]

One run of `asv_sim --leg-bus` per CAN fault kind and gait (straight walking at 0.5 m/s, dt 10 ms, the fault on
one leg in the middle of a run, auto resume), and from each run's LCM log:

  injected     the first tick the fault acts on (the tick after the sim's FAULT_INJECTED event)
  observable   the first tick at which the leg controller can see it (LEG_ACTUATORS_n): feedback missing
               (silence, bus-off, babble), a bad CRC counted (corrupt), a repeated counter counted (stale), the
               setpoint of the stuck joint more than the tracking tolerance (1 mm / 1 mrad) from its measured value
  detected     the first LEG_STATE_n in MODE_FAULTY from the observable tick on; latency = detected - observable + 1
               (a fault caught on the observable tick itself has latency 1)
  safe stop    the SAFE_STOP event after it; the healthy feet's largest VEHICLE_STATE slip over the run
  held         the failed leg's largest joint motion (VEHICLE_STATE joints) from 2 ticks after the detection (the
               controller's NMT reset) to the fault's end
  recovery     LEG_RECOVERED of that leg after the fault's end (tick and seconds from the end); walking resumed
               (WALKING_RESUMED after the recovery); legs still faulty at the end of the run
  babble       every leg's fault and recovery, and asv_sim's per-frame latency during the flood

Nothing here decides a goal: the test (tests/e2e/test_can_faults.py) asserts on these figures, and the report
prints them.
"""

import argparse
import json
import math
import os
import subprocess
import sys

from .matrix import DT, SPEED, base_scenario

INJECT_S = 3.0
HOLD_S = 3.0  # every fault but bus-off and babble lasts this long (stop, safe stop, then the end)
BUSOFF_S = 0.5  # the rejoin time (the kind's default)
BABBLE_S = 0.3
AFTER_S = 6.0  # simulated time after the fault's end (recovery, resume)
TOLERANCE = (1e-3, 1e-3, 1e-3)  # the leg controller's tracking tolerance (docs/legbus.md "The loop")
JOINTS = ("d1", "d2", "theta")
MODE_FAULTY = 3
SUB_SUPPORT = 0

# kind -> the scenario fault entry's parameters (leg and t added)
KINDS = {
    "can-silence": {"duration": HOLD_S},
    "can-stuck": {"joint": "d2", "duration": HOLD_S},
    "can-corrupt": {"fraction": 1.0, "seed": 1, "duration": HOLD_S},
    "can-stale": {"duration": HOLD_S},
    "can-babble": {"duration": BABBLE_S},
    "can-busoff": {"duration": BUSOFF_S},
}
GAITS = ("wave", "ftl")


def scenario(kind, gait, leg=3, params=None, t=INJECT_S, name=None):
    """A scenario dict: straight walking (the process faults' base scenario), one CAN fault on `leg` at t."""
    p = dict(KINDS[kind] if params is None else params)
    duration = float(p.get("duration") or 0.0)
    sc = base_scenario(gait, round(t + duration + AFTER_S, 6), name or f"{kind}_{gait}_leg{leg}")
    sc["description"] = f"{kind} on leg {leg} at {t} s, {gait} gait straight at {SPEED} m/s"
    sc["faults"] = [{"t": t, "fault": kind, "leg": leg, **p}]
    sc["auto_resume"] = True
    return sc


def run_sim(sim, scenario_dict, out_dir, extra=()):
    """Writes the scenario, runs asv_sim --leg-bus with a log; (returncode, stdout, stderr, log path)."""
    os.makedirs(out_dir, exist_ok=True)
    stem = os.path.join(out_dir, scenario_dict["name"])
    with open(stem + ".json", "w") as f:
        json.dump(scenario_dict, f, indent=1)
    cmd = [sim, stem + ".json", "--leg-bus", "--log", stem + ".lcmlog", "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    return r.returncode, r.stdout, r.stderr, stem + ".lcmlog"


def read_log(path):
    """The channels this analysis needs, decoded: events, leg states and actuators by leg, vehicle states."""
    import lcm
    from asv import event_t, leg_actuators_t, leg_state_t, vehicle_state_t

    out = {"events": [], "states": {n: [] for n in range(1, 7)}, "act": {n: [] for n in range(1, 7)}, "veh": []}
    for ev in lcm.EventLog(path, "r"):
        ch = ev.channel
        if ch == "EVENT":
            out["events"].append(event_t.decode(ev.data))
        elif ch.startswith("LEG_STATE_"):
            m = leg_state_t.decode(ev.data)
            out["states"][m.leg].append(m)
        elif ch.startswith("LEG_ACTUATORS_"):
            m = leg_actuators_t.decode(ev.data)
            out["act"][m.leg].append(m)
        elif ch == "VEHICLE_STATE":
            out["veh"].append(vehicle_state_t.decode(ev.data))
    return out


def _text(arr):
    b = bytes((x + 256) % 256 for x in arr)
    return b.split(b"\0", 1)[0].decode("utf-8", "replace")


def observable_tick(kind, act, start, joint=None):
    """The first tick >= start at which the leg controller can see the fault (None: never)."""
    prev = None
    for a in act:
        if a.tick < start:
            prev = a
            continue
        if kind in ("can-silence", "can-busoff", "can-babble"):
            if not a.feedback_valid:
                return a.tick
        elif kind == "can-corrupt":
            if prev is not None and a.e2e_bad_crc > prev.e2e_bad_crc:
                return a.tick
        elif kind == "can-stale":
            if prev is not None and a.e2e_repeated > prev.e2e_repeated:
                return a.tick
        elif kind == "can-stuck":
            j = JOINTS.index(joint)
            if abs(a.setpoint[j] - a.measured[j]) > TOLERANCE[j]:
                return a.tick
        prev = a
    return None


def first_faulty(states, start):
    for s in states:
        if s.tick >= start and s.mode == MODE_FAULTY:
            return s.tick
    return None


def analyse(log, kind, leg, params, dt=DT, injected=None, end_tick=None):
    """The figures of one run (see the module's doc). `injected`, `end_tick`: the fault's first and last tick when
    known otherwise (the process set: asv_vehicle's log, fault_ticks()); by default from the sim's FAULT_INJECTED
    event and the fault's duration."""
    from asv import event_t

    ev = log["events"]
    if injected is None:
        inj = next(
            (e for e in ev if e.kind == event_t.KIND_FAULT_INJECTED and e.leg == leg and _text(e.process) == "sim"),
            None,
        )
        if inj is None:
            return {"error": "no FAULT_INJECTED event of the sim"}
        injected = inj.tick + 1
    if end_tick is None:
        end_tick = injected + round(float(params.get("duration") or 0.0) / dt)
    legs = range(1, 7) if kind == "can-babble" else [leg]
    per_leg = {}
    for n in legs:
        obs = observable_tick(kind, log["act"][n], injected, params.get("joint"))
        det = first_faulty(log["states"][n], obs) if obs is not None else None
        rec = next(
            (e.tick for e in ev if e.kind == event_t.KIND_LEG_RECOVERED and e.leg == n and e.tick >= (det or 0)),
            None,
        )
        sup = next((e for e in ev if e.kind == event_t.KIND_LEG_FAULT and e.leg == n and e.tick >= injected), None)
        per_leg[n] = {
            "observable": obs,
            "detected": det,
            "latency_ticks": det - obs + 1 if det is not None else None,
            "supervisor_fault_tick": sup.tick if sup else None,
            "recovered": rec,
            "faulty_at_end": _faulty_at_end(log["states"][n]),
        }
    me = per_leg.get(leg) or next(iter(per_leg.values()))
    det = me["detected"]
    safe = next((e for e in ev if e.kind == event_t.KIND_SAFE_STOP and det is not None and e.tick >= det), None)
    recovered = [p["recovered"] for p in per_leg.values() if p["recovered"] is not None]
    last_rec = max(recovered) if len(recovered) == len(per_leg) else None
    resumed = next(
        (e for e in ev if e.kind == event_t.KIND_WALKING_RESUMED and last_rec is not None and e.tick >= last_rec),
        None,
    )
    faulty = [n for n, p in per_leg.items() if p["detected"] is not None]
    healthy = [n for n in range(1, 7) if n not in faulty]
    slip = max((v.slip[n - 1] for v in log["veh"] for n in healthy), default=0.0)
    # the failed leg's joints while it is held: from 2 ticks after the detection to the fault's end
    held = None
    if det is not None:
        rows = [v for v in log["veh"] if det + 2 <= v.tick <= max(det + 2, end_tick - 1)]
        if rows:
            q0 = rows[0].joints[leg - 1]
            held = max(max(abs(v.joints[leg - 1][j] - q0[j]) for j in range(3)) for v in rows)
    return {
        "kind": kind,
        "leg": leg,
        "params": params,
        "injected": injected,
        "end_tick": end_tick,
        "observable": me["observable"],
        "detected": det,
        "latency_ticks": me["latency_ticks"],
        "safe_stop_tick": safe.tick if safe else None,
        "healthy_legs": healthy,
        "healthy_slip_m": slip,
        "all_slip_m": max((max(v.slip) for v in log["veh"]), default=0.0),  # every foot, the failed ones too
        "held_joint_motion": held,
        "recovered": me["recovered"],
        "recovery_s": (last_rec - end_tick) * dt if last_rec is not None else None,
        "walking_resumed_tick": resumed.tick if resumed else None,
        "faulty_at_end": [n for n, p in per_leg.items() if p["faulty_at_end"]],
        "per_leg": per_leg,
        "actuator_fault_events": sum(1 for e in ev if e.kind == event_t.KIND_ACTUATOR_FAULT),
    }


def _faulty_at_end(states):
    return bool(states) and states[-1].mode == MODE_FAULTY


def babble_latencies(stdout):
    """asv_sim's per-frame latency lines of a watched babble window: [(bus, id, frames, during_us, rest_us)]."""
    rows = []
    inside = False
    for line in stdout.splitlines():
        if "babble of actuator" in line:
            inside = True
            continue
        if inside:
            parts = line.split()
            if len(parts) >= 9 and parts[1].startswith("0x"):
                rows.append((parts[0], int(parts[1], 16), int(parts[2]), float(parts[6]), float(parts[9])))
            else:
                inside = False
    return rows


def fault_free_slip(sim, out_dir, gaits=GAITS):
    """The largest foot slip of the same walk with the bus on and no fault, per gait (the joints' quantisation)."""
    out = {}
    for gait in gaits:
        sc = scenario("can-silence", gait, name=f"fault_free_{gait}")
        sc["faults"] = []
        rc, _, err, log_path = run_sim(sim, sc, out_dir)
        if rc != 0:
            raise RuntimeError(f"the fault-free leg-bus run failed: {err.strip()[-500:]}")
        out[gait] = max(max(v.slip) for v in read_log(log_path)["veh"])
    return out


def run_matrix(sim, out_dir, kinds=KINDS, gaits=GAITS, legs=(3,), progress=None):
    """Every kind x gait x leg; each result with "gait", "exit" and analyse()'s figures, plus "fault_free_slip_m"
    (the same walk without the fault) and "miss" (the goals it missed, see goal_rows())."""
    free = fault_free_slip(sim, out_dir, gaits)
    results = []
    for kind in kinds:
        for gait in gaits:
            for leg in legs:
                sc = scenario(kind, gait, leg)
                rc, out, err, log_path = run_sim(sim, sc, out_dir)
                r = {"gait": gait, "exit": rc, "fault_free_slip_m": free[gait]}
                if rc == 0 or os.path.exists(log_path):
                    r.update(analyse(read_log(log_path), kind, leg, KINDS[kind]))
                if kind == "can-babble":
                    r["babble_latency"] = babble_latencies(out)
                if rc != 0:
                    r["stderr"] = err.strip()[-2000:]
                r["miss"] = misses(r)
                results.append(r)
                if progress:
                    progress(r)
    return results


def misses(r):
    """The goals of docs/legbus.md "Faults" this run missed (texts; empty: none)."""
    if r.get("exit") != 0 or "error" in r:
        return [f"run failed (exit {r.get('exit')}): {r.get('error') or r.get('stderr', '')[-200:]}"]
    out = []
    legs = r["per_leg"].items() if r["kind"] == "can-babble" else [(r["leg"], r["per_leg"][r["leg"]])]
    for n, p in legs:
        if p["detected"] is None:
            if r["kind"] != "can-babble":
                out.append(f"leg {n}: not detected")
            continue
        limit = CORRUPT_N if r["kind"] == "can-corrupt" else 3
        if p["latency_ticks"] > limit:
            out.append(f"leg {n}: detection latency {p['latency_ticks']} ticks > {limit}")
        if p["recovered"] is None:
            out.append(f"leg {n}: not recovered")
    if r["kind"] == "can-babble" and not any(p["detected"] for p in r["per_leg"].values()):
        out.append("no leg faulty during the flood")
    if r["healthy_slip_m"] > r["fault_free_slip_m"] + 1e-12:
        out.append(
            f"healthy-foot slip {r['healthy_slip_m']:.3g} m > the fault-free run's {r['fault_free_slip_m']:.3g} m"
        )
    if r["walking_resumed_tick"] is None:
        out.append("walking not resumed")
    if r["faulty_at_end"]:
        out.append(f"legs faulty at the end: {r['faulty_at_end']}")
    return out


CORRUPT_N = 8  # the corrupt rule's N at 100 Hz (docs/legbus.md "Faults")


def goal_rows(results):
    """(goal, ok, measured) for ./asv reliability's goal table."""
    ok = [r for r in results if r.get("exit") == 0 and "error" not in r]
    lat = [
        (r["kind"], p["latency_ticks"])
        for r in ok
        for n, p in r["per_leg"].items()
        if p["latency_ticks"] is not None and (r["kind"] == "can-babble" or n == r["leg"])
    ]
    other = [x for k, x in lat if k != "can-corrupt"]
    corrupt = [x for k, x in lat if k == "can-corrupt"]
    undetected = [r for r in ok if r["kind"] != "can-babble" and r["detected"] is None]
    slip = [r for r in ok if r["healthy_slip_m"] > r["fault_free_slip_m"] + 1e-12]
    rec = [r for r in ok if r["faulty_at_end"] or r["walking_resumed_tick"] is None]
    return [
        (
            "in-process leg bus: detection within 3 ticks of the observable tick (can-corrupt: N = 8)",
            bool(lat) and max(other, default=0) <= 3 and max(corrupt, default=0) <= CORRUPT_N and not undetected,
            f"max {max(other, default=0)} ticks over {len(other)} faults, can-corrupt {max(corrupt, default=0)}; "
            f"{len(undetected)} undetected; {len(results) - len(ok)} runs failed",
        ),
        (
            "in-process leg bus: healthy-foot slip as in the fault-free run with the bus on (the quantisation)",
            not slip and bool(ok),
            f"max {max((r['healthy_slip_m'] for r in ok), default=0):.2e} m; {len(slip)} runs above",
        ),
        (
            "in-process leg bus: recovered and walking resumed, no leg faulty at the end (babble: after the flood)",
            not rec and bool(ok),
            f"{len(ok) - len(rec)} of {len(ok)} runs; recovery max "
            f"{max((r['recovery_s'] or 0 for r in ok), default=0):.2f} s after the fault's end",
        ),
    ]


SECTION_INTRO = (
    "The leg bus's faults (docs/legbus.md \"Faults\"), in process: `asv_sim --leg-bus` (shared bus, 1 Mbit/s, "
    "inproc), wave gait straight at vx 0.5 m/s and FTL at speed 0.5 m/s, dt 10 ms (100 Hz), the fault on the leg "
    f"named at t = {INJECT_S:g} s, `\"auto_resume\": true`; silence, stuck (d2), corrupt (fraction 1), stale last "
    f"{HOLD_S:g} s, bus-off {BUSOFF_S:g} s (its rejoin time), babble {BABBLE_S:g} s (id 0x001). Figures by "
    "asvctl.reliability.can_faults from each run's LCM log: *observable* is the first tick at which the leg "
    "controller can see the fault (LEG_ACTUATORS_n: feedback missing; a bad CRC or a repeated counter counted; the "
    "stuck joint's setpoint more than 1 mm from its measured value), *detected* the first LEG_STATE_n in "
    "MODE_FAULTY (the supervisor declares the leg faulty on the same tick), latency = detected - observable + 1; "
    "*healthy-foot slip* the largest VEHICLE_STATE slip of the other feet, with the bus on the same as in the "
    "fault-free run (the joints' quantisation, docs/legbus.md \"In the simulator\"); *joints while held* the failed "
    "leg's largest joint motion from 2 ticks after the detection (the NMT reset) to the fault's end (0: locked; "
    "otherwise the node, started again, follows the held setpoints: a foot in the air is put down); *recovery* "
    "LEG_RECOVERED after the fault's end. Bus-off and babble end before the body stands (about 1.5 s), so walking "
    "resumes at the safe stop that follows."
)


def summary(results):
    """Per kind and gait over its legs: the figures' ranges (markdown)."""
    lines = [
        "| kind | gait | runs | observable - injected (ticks) max | latency (ticks) min / max | safe stops | "
        "healthy-foot slip max (m) | failed leg's joints while held max (m, rad) | recovery (s from the end) max | "
        "walking resumed | faulty at the end |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups = {}
    for r in results:
        groups.setdefault((r.get("kind"), r["gait"]), []).append(r)
    for (kind, gait), rs in groups.items():
        ok = [r for r in rs if r.get("latency_ticks") is not None]
        lat = [r["latency_ticks"] for r in ok]
        lag = [r["observable"] - r["injected"] for r in ok]

        def mx(key, rs=rs):
            v = [r[key] for r in rs if r.get(key) is not None]
            return max(v) if v else None

        lines.append(
            f"| {kind} | {gait} | {len(rs)} | {_f(max(lag) if lag else None, '{}')} | "
            f"{_f(min(lat) if lat else None, '{}')} / {_f(max(lat) if lat else None, '{}')} | "
            f"{sum(1 for r in rs if r.get('safe_stop_tick') is not None)} | {_f(mx('healthy_slip_m'), '{:.1e}')} | "
            f"{_f(mx('held_joint_motion'), '{:.1e}')} | {_f(mx('recovery_s'), '{:.2f}')} | "
            f"{sum(1 for r in rs if r.get('walking_resumed_tick') is not None)} of {len(rs)} | "
            f"{sum(1 for r in rs if r.get('faulty_at_end'))} |"
        )
    return "\n".join(lines) + "\n"


def section(results):
    """docs/reliability.md's section (markdown lines)."""
    return [
        "## Leg-bus faults in process (asv_sim --leg-bus)",
        "",
        SECTION_INTRO,
        "",
        summary(results),
        "Per run:",
        "",
        markdown(results),
    ]


def _f(v, fmt="{:.3g}"):
    return "-" if v is None else fmt.format(v)


def markdown(results):
    """The table of docs/reliability.md's section."""
    lines = [
        "| kind | gait | leg | injected tick | observable tick | detected tick | latency (ticks) | safe stop tick | "
        "healthy-foot slip max (m) | failed leg's joints while held (m, rad) | fault ends (tick) | recovered (tick) | "
        "recovery (s from the end) | walking resumed (tick) | faulty at the end |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        label = r["kind"] + "".join(
            f" {k} {v}" for k, v in r.get("params", {}).items() if k in ("joint", "fraction", "duration")
        )
        lines.append(
            f"| {label} | {r['gait']} | {r.get('leg', '-')} | {_f(r.get('injected'), '{}')} | {_f(r.get('observable'), '{}')} | "
            f"{_f(r.get('detected'), '{}')} | {_f(r.get('latency_ticks'), '{}')} | {_f(r.get('safe_stop_tick'), '{}')} | "
            f"{_f(r.get('healthy_slip_m'), '{:.1e}')} | {_f(r.get('held_joint_motion'), '{:.1e}')} | "
            f"{_f(r.get('end_tick'), '{}')} | {_f(r.get('recovered'), '{}')} | {_f(r.get('recovery_s'), '{:.2f}')} | "
            f"{_f(r.get('walking_resumed_tick'), '{}')} | {', '.join(map(str, r.get('faulty_at_end') or [])) or 'none'} |"
        )
    babble, seen = [], set()
    for r in results:  # the flood's detail: the first babbling leg of each gait
        if r.get("babble_latency") and r["gait"] not in seen:
            seen.add(r["gait"])
            babble.append(r)
    if babble:
        lines += [
            "",
            "Babble (the board of the leg named floods identifier 0x001 on the shared bus at 1 Mbit/s): SYNC and every "
            "setpoint wait behind the flood, so no board latches or answers and every leg on the bus is faulty from "
            "the second tick of the flood until shortly after it ends; there is no healthy foot, and the feet, "
            "their boards holding the last latched joints while the body decelerates, slip by up to "
            + ", ".join(f"{r['all_slip_m']:.3f} m ({r['gait']})" for r in babble)
            + " during the flood. Per leg, the first tick without feedback, the tick it was declared faulty and "
            "the tick it recovered; then the mean latency per frame of the deliveries during the flood (and 0.1 s "
            "after) against the rest of the run.",
            "",
            "| gait | leg | observable | detected | latency | recovered |",
            "|---|---|---|---|---|---|",
        ]
        for r in babble:
            for n, p in sorted(r["per_leg"].items()):
                lines.append(
                    f"| {r['gait']} | {n} | {_f(p['observable'], '{}')} | {_f(p['detected'], '{}')} | "
                    f"{_f(p['latency_ticks'], '{}')} | {_f(p['recovered'], '{}')} |"
                )
        lines += [
            "",
            "| gait | frame | frames in the window | mean latency then (us) | in the rest of the run (us) |",
            "|---|---|---|---|---|",
        ]
        for r in babble:
            for _bus, fid, n, during, rest in r["babble_latency"]:
                lines.append(f"| {r['gait']} | 0x{fid:03x} | {n} | {during:.0f} | {rest:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    here = os.path.dirname(os.path.abspath(__file__))
    repo = os.path.dirname(os.path.dirname(os.path.dirname(here)))
    ap.add_argument("--sim", default=os.path.join(repo, "build", "bin", "asv_sim"))
    ap.add_argument("--out", default=os.path.join(repo, "out", "can_faults"))
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--gaits", default=",".join(GAITS))
    ap.add_argument("--legs", default="3", help="comma-separated legs (default 3)")
    ap.add_argument("--json", help="write the figures to this file")
    ap.add_argument("--markdown", help="write docs/reliability.md's section (goals, text, tables) to this file")
    a = ap.parse_args(argv)
    kinds = [k for k in a.kinds.split(",") if k]
    for k in kinds:
        if k not in KINDS:
            print(f"--kinds: {k!r} is not one of {', '.join(KINDS)}", file=sys.stderr)
            return 2
    legs = tuple(int(x) for x in a.legs.split(",") if x)
    results = run_matrix(a.sim, a.out, kinds, a.gaits.split(","), legs)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1, default=lambda x: None if isinstance(x, float) and math.isnan(x) else x)
    goals = goal_rows(results)
    lines = ["| goal | result | measured |", "|---|---|---|"]
    lines += [f"| {g} | {'PASS' if ok else '**MISS**'} | {m} |" for g, ok, m in goals]
    md = "\n".join(section(results) + ["Over these runs:", "", *lines, ""])
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(md)
    print(md)
    return 0 if all(ok for _, ok, _ in goals) else 1


if __name__ == "__main__":
    sys.exit(main())
