"""The report of ./asv reliability (docs/reliability.md): aggregates per kind and gait, the goal
table, the machine, and the Markdown text."""

import os
import platform
import re
import statistics
import subprocess

from .. import paths
from .evaluation import expected_fault, recovery_s, stop_distance
from .matrix import (
    AFTER_S,
    DETECT_TICKS,
    DT,
    FOLLOW_MAX,
    GAITS,
    HOLD_S,
    KINDS,
    NO_STANDSTILL,
    PHASE_FROM_S,
    PHASES,
    RECOVERY_S,
    SLIP_ZERO,
    SPEED,
)

HOSTILE_DOC = os.path.join(paths.ROOT, "docs", "hostile_input.md")


def fmt(v, nd=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def pct(vals, q):
    vals = sorted(v for v in vals if v is not None)
    if not vals:
        return None
    if q == 50:
        return statistics.median(vals)
    return vals[-1]


def p50max(vals, nd=1, scale=1.0):
    vals = [v * scale for v in vals if v is not None]
    if not vals:
        return "-"
    return f"{fmt(float(pct(vals, 50)), nd)} / {fmt(float(max(vals)), nd)}"


def aggregate(rows, kind):
    det = [r["fault"] for r in rows if r["fault"] and r["fault"]["detected"]]
    frs = [r["fault"] for r in rows if r["fault"]]
    exp = sum(1 for r in rows if r["fault"] and expected_fault(kind, r["fault"]))
    sup = [f for f in det if f["supporting"]]
    air = [f for f in det if not f["supporting"]]
    ftl = [f["ftl_follow"] for f in det if f.get("ftl_follow") and f["ftl_follow"]["count"]]
    lat_ms = [f["latency_s"] * 1000 if f.get("latency_s") is not None else None for f in det]
    margins = [f["min_margin_stopped_m"] for f in det if f.get("min_margin_stopped_m") is not None]
    neg = sum(1 for f in det if f.get("margin_negative"))
    a = {
        "runs": len(rows),
        "faults": f"{len(det)} / {exp}",
        "lat_ticks": p50max([f["latency_ticks"] for f in det], 0),
        "lat_own": p50max([f["latency_ticks_own"] for f in det], 0),
        "lat_ms": p50max(lat_ms, 1),
        "standstill": p50max([f.get("time_to_standstill_s") for f in det], 2),
        "drag_sup": fmt(max((f["drag_m"] for f in sup), default=None), 4),
        "stop_sup": (f"{fmt(min(stop_distance(f) for f in sup), 4)} .. {fmt(max(stop_distance(f) for f in sup), 4)}")
        if sup
        else "-",
        "stop_centre": p50max([f["stop_distance_from_acting_m"] for f in det], 4),
        "drag_excess": (f"{max(f['drag_m'] - stop_distance(f) for f in sup):.1e}") if sup else "-",
        "jump": fmt(max((f.get("failed_foot_jump_m", 0) for f in det), default=None), 4),
        "drag_air": fmt(max((f["drag_m"] for f in air), default=None), 6) if air else "-",
        "slip": f"{max((r['result'].get('healthy_slip_max_m', 0) for r in rows if r['result']), default=0):.1e}",
        "margin": (fmt(min(margins), 3) + (f" ({neg} negative)" if neg else "")) if margins else "-",
        "margin_ss": fmt(
            min((f["safe_stop_margin_m"] for f in det if f.get("safe_stop_margin_m") is not None), default=None), 3
        )
        + (
            f" ({sum(1 for f in det if f.get('safe_stop_negative'))} NEGATIVE)"
            if any(f.get("safe_stop_negative") for f in det)
            else ""
        ),
        "cwv": (
            f"{sum(f['cwv_leg_states_after_fault'] for f in det)} / {sum(f['cwv_body_ticks_after_fault'] for f in det)}"
        )
        if det
        else "-",
        "recovery": p50max([recovery_s(kind, f) for f in det], 2),
        "resumed": f"{sum(1 for f in det if f['walking_resumed'])} / {len(det)}" if det else "-",
        "follow": (f"{fmt(max(x['max_m'] for x in ftl) * 1000, 3)} (n {sum(x['count'] for x in ftl)})") if ftl else "-",
        "missed": sum(1 for r in rows if r["miss"]),
        "no_fault_missed_states": p50max([f["missed_states"] for f in frs if not f["detected"]], 0),
        "affected_slip": fmt(max((f.get("affected_slip_m") or 0.0 for f in frs if not f["detected"]), default=None), 4),
    }
    return a


COLS_STOP = [
    ("runs", "runs"),
    ("faults", "faults / expected"),
    ("lat_ticks", "detection ticks p50 / max"),
    ("lat_ms", "detection ms p50 / max"),
    ("standstill", "time to standstill s p50 / max"),
    ("stop_centre", "body stopping distance m p50 / max"),
    ("margin", "min stability margin while stopping (m)"),
    ("margin_ss", "margin at SAFE_STOP min (m)"),
    ("cwv", "outside CWV after the fault: leg states / body ticks"),
]


COLS_FEET = [
    ("drag_sup", "drag of a failed supporting foot max (m)"),
    ("stop_sup", "stopping distance at that foot (m)"),
    ("drag_excess", "drag - stopping distance max (m)"),
    ("jump", "failed foot jump on the ground max (m)"),
    ("drag_air", "slip of a failed foot in the air at the fault max (m)"),
    ("slip", "healthy-foot slip max (m)"),
    ("recovery", "recovery s p50 / max"),
    ("resumed", "walking resumed"),
    ("follow", "FTL follow after resume max (mm)"),
    ("missed", "runs missing a goal"),
]


COLS = COLS_STOP + COLS_FEET


def table(header_cells, rows):
    out = ["| " + " | ".join(header_cells) + " |", "|" + "---|" * len(header_cells)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def goal_rows(results):
    """[(goal, PASS/MISS, figures)]"""
    det = [(r["cell"]["kind"], r["fault"], r) for r in results if r["fault"] and r["fault"]["detected"]]
    rows = []
    lat = [(k, f["latency_from_streak_ticks"] if k.startswith("drop") else f["latency_ticks"], f) for k, f, _ in det]
    bad = [x for x in lat if x[1] is None or x[1] > DETECT_TICKS or x[1] < 0]
    own = [f["latency_ticks_own"] for k, f, _ in det if not k.startswith("drop")]
    rows.append(
        (
            "detection within 3 ticks at 100 Hz (drop: from the first of the consecutive missed states)",
            not bad,
            f"max {max((x[1] for x in lat if x[1] is not None), default='-')} ticks over {len(lat)} "
            f"faults (own count from the injection event: max {max(own, default='-')}); {len(bad)} beyond",
        )
    )
    undetected = [
        r
        for r in results
        if r["fault"] and expected_fault(r["cell"]["kind"], r["fault"]) and not r["fault"]["detected"]
    ]
    rows.append(("every fault above the threshold detected", not undetected, f"{len(undetected)} undetected"))
    below = [r for r in results if r["fault"] and not expected_fault(r["cell"]["kind"], r["fault"])]
    below_bad = [r for r in below if r["fault"]["detected"]]
    rows.append(
        (
            "below the threshold no fault (delay 5 ms; drop 0.02 without 2 consecutive missed states)",
            not below_bad,
            f"{len(below) - len(below_bad)} of {len(below)} runs without a fault",
        )
    )
    false = [r for r in results if r["result"] and r["result"].get("false_faults")]
    rows.append(("no false fault (LEG_FAULT without an injection)", not false, f"{len(false)} runs with one"))
    slip = max((r["result"].get("healthy_slip_max_m", 0) for r in results if r["result"]), default=0)
    rows.append(("zero healthy-foot slip (< 1e-6 m)", slip <= SLIP_ZERO, f"max {slip:.2e} m"))
    sup = [f for _, f, _ in det if f["supporting"]]
    ex = max((f["drag_m"] - stop_distance(f) for f in sup), default=None)
    air = max((f["drag_m"] for _, f, _ in det if not f["supporting"]), default=0.0)
    rows.append(
        (
            "drag of a failed supporting foot <= the body's stopping distance from the fault",
            ex is None or ex <= SLIP_ZERO,
            f"{len(sup)} supporting: max drag - distance "
            + (f"{ex:.1e}" if ex is not None else "-")
            + f" m; failed feet in the air at the fault: max slip later {air:.1e} m",
        )
    )
    jumps = [(f.get("failed_foot_jump_m") or 0.0) for k, f, _ in det if not k.startswith(("delay", "drop"))]
    lag = [(f.get("failed_foot_jump_m") or 0.0) for k, f, _ in det if k.startswith(("delay", "drop"))]
    njump = sum(1 for j in jumps if j > SLIP_ZERO)
    rows.append(
        (
            "a silent failed leg's foot in contact never jumps (kill, freeze, garble: it stays in the earth "
            "frame or, locked, moves with the body; a restarted leg takes it where it stands)",
            not njump,
            f"max {max(jumps, default=0):.2e} m; {njump} runs with a jump; delay/drop legs (late or lost "
            f"setpoints, not a goal): largest step {max(lag, default=0):.2e} m",
        )
    )
    recs = [(k, recovery_s(k, f)) for k, f, _ in det]
    badrec = [x for x in recs if x[1] is None or x[1] > RECOVERY_S]
    rows.append(
        (
            "recovery within 2 s of the restarted process starting (thaw / clear for the other kinds)",
            not badrec,
            f"max {fmt(max((x[1] for x in recs if x[1] is not None), default=None), 2)} s; "
            f"{len(badrec)} late or not recovered",
        )
    )
    nores = [f for _, f, _ in det if not f["walking_resumed"]]
    rows.append(("walking resumed after every recovery", not nores, f"{len(det) - len(nores)} of {len(det)}"))
    fol = [f["ftl_follow"] for _, f, r in det if r["result"].get("gait") == "ftl" and f["walking_resumed"]]
    fol_bad = [x for x in fol if not x or not x["count"] or x["max_m"] > FOLLOW_MAX]
    fmax = max((x["max_m"] for x in fol if x and x["count"]), default=None)
    rows.append(
        (
            "FTL: after the resume the following feet land on the leading feet's footholds (< 1 mm)",
            not fol_bad,
            f"max {fmt(fmax and fmax * 1000, 3)} mm over {sum(x['count'] for x in fol if x)} "
            f"touchdowns; {len(fol_bad)} runs missing",
        )
    )
    st = [f for k, f, r in det if k not in NO_STANDSTILL and not (r.get("clock") == "realtime" and k == "kill")]
    stand = [f for f in st if f.get("standstill_tick") is None or not f.get("safe_stop")]
    early = [
        f
        for f in st
        if f.get("safe_stop") and f.get("standstill_tick") is not None and f["safe_stop"]["tick"] < f["standstill_tick"]
    ]
    rows.append(
        (
            "standstill (SAFE_STOP) after every fault that lasts longer than the stop (all but "
            + ", ".join(NO_STANDSTILL)
            + "), SAFE_STOP once every body rate is below 1e-3",
            not stand and not early,
            f"{len(st) - len(stand)} of {len(st)}; SAFE_STOP before the rates were below 1e-3 in {len(early)}"
            + (
                f" (by up to {max(f['standstill_tick'] - f['safe_stop']['tick'] for f in early)} ticks)"
                if early
                else ""
            ),
        )
    )
    return rows


def machine():
    model = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if ln.startswith("model name"):
                    model = ln.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "?"
    return {"nproc": os.cpu_count(), "cpu": model, "kernel": f"{platform.system()} {platform.release()}", "load": load}


def git_version():
    try:
        r = subprocess.run(
            ["git", "-C", paths.ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10
        )
        return r.stdout.strip() or "?"
    except OSError:
        return "?"


def cited_fuzz():
    """The last figures of docs/hostile_input.md (the test's run), quoted when no fuzz run was made."""
    try:
        with open(HOSTILE_DOC) as f:
            text = f.read()
    except OSError:
        return None
    m = re.search(r"## Update: LCM's per-subscription queue\n(.*?)(\n## |\Z)", text, re.S)
    return m.group(1).strip() if m else None


def write_report(
    path, args, argv, started, results_sim, results_rt, fuzz, goals, wall, results_can=None, results_can_set=None
):
    mc = machine()
    L = [
        "# Reliability report",
        "",
        "Generated by `./asv reliability` (tools/asvctl/reliability/; figures by "
        "asvctl.fault_metrics from each run's LCM log). The contract and its goals are docs/fault_tolerance.md.",
        "",
        "| | |",
        "|---|---|",
        f"| command | `{argv}` |",
        f"| date | {started} |",
        f"| git version | {git_version()} |",
        f"| machine | {mc['nproc']} CPUs, {mc['cpu']}, {mc['kernel']}, load average {mc['load']} at the end |",
        f"| runs | {len(results_sim)} in-process (asv_sim)"
        + (f", {len(results_can)} in-process with the leg bus" if results_can is not None else "")
        + ", "
        f"{len(results_rt) if results_rt is not None else 'no'} realtime; {wall:.0f} s wall |",
        "",
        "## Goals",
        "",
        table(["goal", "result", "measured"], [(g, "PASS" if ok else "**MISS**", m) for g, ok, m in goals]),
        "",
        "In process every tick ends when nothing more can arrive, so a state is missed only when the "
        "fault withholds it: these goals measure the design. Realtime runs measure the design on this "
        "machine's timing: a 2-vCPU VM whose host takes its CPUs away (docs/benchmarks.md: a bare "
        "process sleeping to 10 ms deadlines misses 1.6-5 % of them, worst case 60-75 ms). A leg state "
        "that comes after the next tick has begun is, for the simulated vehicle, a setpoint that did "
        "not come: the actuators hold for that tick and the foot slips by one tick of body motion "
        "(5 mm at 0.5 m/s) until the late setpoint arrives, which is the realtime healthy-foot slip "
        "and the jumps; a leg process descheduled for two ticks is, by the N = 2 rule, faulty (the "
        "realtime false faults, and a 5 ms delay or 2 % drop that, with the platform's own lateness, "
        "makes two misses in a row). The supervisor already excuses lateness common to two or more "
        "legs and ticks whose LEG_COMMAND went out late (docs/fault_tolerance.md); what is left needs "
        "cores that are not shared, as for the realtime targets of docs/benchmarks.md.",
        "",
        "## What was run",
        "",
        f"In-process: every fault kind on legs {'1 and 3' if args.quick else '1 .. 6'}, injected in the middle of a "
        f"support phase and in the middle of a transfer phase of that leg (read from a fault-free run's trace, "
        f"the first such phase after {PHASE_FROM_S:g} s), in both gaits: wave gait straight at vx {SPEED} m/s and "
        f"FTL at speed {SPEED} m/s, dt {DT * 1000:g} ms (100 Hz), `\"auto_restart\": true, \"auto_resume\": true`; "
        "a killed leg is restarted after 4 s (`restart_backoff`, so that the body has stopped first) and, "
        "as a kind of its own, after the default 0.5 s (then it recovers while the body is still stopping, "
        f"and walking resumes before any standstill). Freeze, delay, drop and garble end after {HOLD_S:g} s "
        f"(thaw / clear); each run lasts {AFTER_S:g} s after the injection. Scenario files: out/reliability/; "
        "per-run figures: out/reliability/results.json.",
        "",
        "Definitions: *detection* is the LEG_FAULT event's `latency_ticks` / `latency_s` (from the injection "
        "the supervisor heard); for drop, the goal is taken from the first of the consecutive missed states "
        "that made the fault (the log shows which states were not sent). *Time to standstill*: from the "
        "fault event to the first BODY_STATE with every rate below 1e-4. *Stopping distance*: body travel "
        "from the last state before the fault acted until walking resumed (the centre; *at the foot*: "
        "of the body point where the failed foot stood, which is what a foot locked in the body is dragged "
        "by: more than the centre's when the body turns, as in FTL). *Drag*: largest VEHICLE_STATE slip of "
        "the failed leg's foot while it stays in contact (a foot in the air at the fault: slip after it). "
        "*Healthy-foot slip*: every other foot over the whole run. *Min stability margin*: BODY_STATE, "
        "from the fault to the resume (the faulty leg does not count as support: while the feet that were in "
        "the air are placed, it can be negative); *at SAFE_STOP*: the margin the SAFE_STOP event reports "
        "over the remaining support. *Outside CWV*: LEG_STATE messages / BODY_STATE ticks with "
        "WARN_OUTSIDE_CWV after the fault. *Jump*: the largest step of the failed leg's foot on the ground that "
        "neither stays in the earth frame nor moves with the body (a restarted or thawed leg moving the foot "
        "to where it believes it is). *Recovery*: PROCESS_RESTARTED -> LEG_RECOVERED for a kill, "
        "thaw / clear -> LEG_RECOVERED for the others. *FTL follow*: touchdowns of legs 3..6 whose transfer "
        "began after the resume, against where the leg two ahead last lifted off.",
        "",
    ]
    L += ["## In-process (asv_sim), per fault kind", ""]

    def kind_tables(results, label_rows):
        out = []
        for cols, title in ((COLS_STOP, "Detection and stop"), (COLS_FEET, "Feet and recovery")):
            rows = []
            for label, rr, kind in label_rows(results):
                a = aggregate(rr, kind)
                rows.append([label] + [a[c[0]] for c in cols])
            out += [f"{title}:", "", table(["fault"] + [c[1] for c in cols], rows), ""]
        return out

    def by_kind(results):
        for kind in KINDS:
            rr = [r for r in results if r["cell"]["kind"] == kind]
            if rr:
                yield KINDS[kind][0], rr, kind

    L += kind_tables(results_sim, by_kind)
    for kind in KINDS:
        rr = [r for r in results_sim if r["cell"]["kind"] == kind]
        if not rr:
            continue
        L += [f"### {KINDS[kind][0]}", ""]

        def by_cell(results, kind=kind):
            for gait in GAITS:
                for ph in PHASES:
                    x = [r for r in results if r["cell"]["gait"] == gait and r["cell"]["phase"] == ph]
                    if x:
                        yield f"{gait}, {ph}", x, kind

        L += kind_tables(rr, by_cell)
        if not KINDS[kind][3] or KINDS[kind][3] == "rule":
            nf = [r for r in rr if r["fault"] and not r["fault"]["detected"]]
            L += [
                f"Runs without a fault: {len(nf)} of {len(rr)}; states not sent in time per such run p50 / max "
                f"{p50max([r['fault']['missed_states'] for r in nf], 0)}; slip of the injected leg's foot "
                f"meanwhile (a state not sent is a tick without a setpoint for asv_vehicle; not counted as "
                f"healthy) max {fmt(max((r['fault'].get('affected_slip_m') or 0.0 for r in nf), default=None), 4)} m.",
                "",
            ]
        misses = [r for r in rr if r["miss"]]
        if misses:
            L += ["Missed goals:", ""]
            L += [
                f"- {r['cell']['gait']} leg {r['cell']['leg']} {r['cell']['phase']} (t {r['cell']['t']}, "
                f"{r['scenario']}): {'; '.join(r['miss'])}"
                for r in misses[:30]
            ]
            if len(misses) > 30:
                L.append(f"- ... {len(misses) - 30} more in out/reliability/results.json")
            L.append("")
    neg = [r for r in results_sim if r["fault"] and r["fault"].get("margin_negative")]
    if neg:
        L += [
            "**Negative stability margin** (the remaining feet leave no stable triangle) after: "
            + ", ".join(
                f"{r['cell']['gait']} {r['cell']['kind']} leg {r['cell']['leg']} {r['cell']['phase']} "
                f"({r['fault']['min_margin_stopped_m']:.3f} m)"
                for r in neg[:20]
            )
            + (f" and {len(neg) - 20} more" if len(neg) > 20 else "")
            + ".",
            "",
        ]
    else:
        L += ["The stability margin stayed positive after every fault.", ""]
    if results_can is not None:  # the leg bus's faults (docs/legbus.md "Faults")
        from .can_faults import section

        L += section(results_can)
        misses = [r for r in results_can if r["miss"]]
        if misses:
            L += ["Missed goals:", ""]
            L += [f"- {r['kind']} {r['gait']} leg {r.get('leg')}: {'; '.join(r['miss'])}" for r in misses[:30]]
            L.append("")
    if results_can_set is not None:  # the leg bus's faults in the process set
        from .can_faults_set import section as set_section

        L += set_section(results_can_set)
    L += ["## Realtime (`./asv up --allow-fault-injection`)", ""]
    if results_rt is None:
        L += [
            "Not run"
            + (
                " (--no-realtime)."
                if args.no_realtime
                else ": `./asv up` had no `--allow-fault-injection` when this report was made."
            ),
            "",
        ]
    else:
        L += ["Wave gait, legs 1 and 3 in turn; detection in ms is wall clock.", ""]
        L += kind_tables(results_rt, by_kind)
        misses = [r for r in results_rt if r["miss"]]
        if misses:
            L += (
                ["Missed goals:", ""]
                + [
                    f"- {r['cell']['kind']} leg {r['cell']['leg']} {r['cell']['phase']}: {'; '.join(r['miss'])}"
                    for r in misses
                ]
                + [""]
            )
    L += ["## Fuzzing (hostile input)", ""]
    if fuzz and "figures" in fuzz:
        rep = fuzz.get("fuzz", {})
        L += [
            f"asvctl.lcm_tools.fuzz against a standing realtime set (`./asv up --realtime`): "
            f"{rep.get('count')} malformed messages at {rep.get('rate')}/s (limit {fuzz['rate']}), max 1,024 "
            f"random bytes, seed 7, {rep.get('seconds')} s; round-robin over {len(rep.get('sent_per_channel', {}))} "
            "channels.",
            "",
            "Sent per channel: "
            + ", ".join(f"{c} {n}" for c, n in sorted(rep.get("sent_per_channel", {}).items()))
            + ".",
            "",
            table(
                [
                    "process",
                    "received",
                    "malformed (counted)",
                    "expected (fuzz on its channels)",
                    "missing",
                    "kernel drops (any channel)",
                    "rejected",
                ],
                [
                    (
                        n,
                        d["received"],
                        d["malformed"],
                        d["expected_malformed"],
                        d["expected_malformed"] - d["malformed"],
                        fmt(d.get("kernel_drops")),
                        d["rejected"],
                    )
                    for n, d in fuzz["figures"].items()
                ],
            ),
            "",
            f"Crashes: {len(fuzz['crashes'])}{' (' + ', '.join(fuzz['crashes']) + ')' if fuzz['crashes'] else ''}; "
            f"the set {'kept running' if fuzz.get('set_running') else 'had ended'} (./asv up exit "
            f"{fuzz.get('up_exit')} after Ctrl-C). A shortfall of `malformed` against `expected` is datagrams "
            "the kernel dropped (docs/hostile_input.md).",
            "",
        ]
    else:
        if fuzz and fuzz.get("error"):
            L += [f"The fuzz run failed: {fuzz['error']}.", ""]
        cited = cited_fuzz()
        L += [
            "**Not measured by this run** ("
            + ("--no-realtime" if args.no_realtime else "no realtime fuzz run")
            + "). Reported from tests/e2e/test_hostile_input.py (its last figures, docs/hostile_input.md, "
            "100,000 malformed messages at 3,000/s over the 15 channels, max 1,024 random bytes, seed 7; measured "
            "before the fault-tolerance changes, when the legs did not subscribe FAULT_INJECT nor the "
            "supervisor EVENT):",
            "",
        ]
        if cited:
            L += ["> " + cited.replace("\n", "\n> "), ""]
    L += [HOSTILE_SECTION, ""]
    from .trust import persisted_section  # the last --soak run's section (docs/reliability_trust.json)

    L += persisted_section()
    from .plant import persisted_section as plant_section  # the last --plant mujoco run's (reliability_plant.json)

    L += plant_section()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        f.write("\n".join(L).rstrip() + "\n")


HOSTILE_SECTION = """## Well-formed hostile input (the strong check)

`./asv reliability` also runs `asvctl.reliability.hostile`: the set in lockstep walks a scenario while
`asvctl.lcm_tools.fuzz --hostile` sends 1,000,000 well-formed hostile messages (`--quick`: 100,000),
25 per tick, on every channel but `DRIVER_COMMAND`; the goal "hostile well-formed fuzz: lockstep
trace identical, no leg fault" (above) compares the set's trace with asv_sim's byte for byte and lists
the supervisor's refusals per reason; the per-process figures are in results.json (`hostile`). What
each receiver refuses, the figures measured so far and why a long run on a loaded machine can end on
the lockstep reply timeout: [security.md](security.md)."""
