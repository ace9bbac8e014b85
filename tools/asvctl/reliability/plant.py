"""The fault matrix with the physical plant (./asv reliability --plant mujoco; docs/reliability.md "The physical
plant", docs/dynamics.md): the in-process matrix's faults that hold a leg, run through
``asv_sim --plant mujoco --log``, and from each log's PLANT_STATE which foot actually slides when the held leg
conflicts with the moving body, how far, and whether the vehicle tips while the other feet are placed.

Per run, over the window from the fault's tick to the supervisor's KIND_WALKING_RESUMED (or the run's end):

- the held foot's slip: the largest ``PLANT_STATE.slip`` of the failed leg's foot (its ground distance from where
  its contact began; a foot dragged by the body while the leg is locked slides by the drag);
- the other feet's slip: the largest of the five others, and which foot;
- the slider: the foot with the largest slip in the window;
- tilt: the largest angle between the body's z axis and the vertical, and ``tipped`` (beyond the plant's limit);
- the pose's drift: the true pose's distance from the supervisor's at the window's end less at the fault.

The same figures of a fault-free run per gait (the plant's own slip when nothing fails) are the baseline.
"""

import concurrent.futures
import json
import math
import os
import subprocess
import sys

from .. import paths, ui
from ..errors import Failure
from .matrix import (
    DT,
    GAITS,
    KINDS,
    PHASE_FROM_S,
    PHASES,
    base_scenario,
    fault_scenario,
    injection_times,
    read_states,
    write_json,
)

HEADING = "## The physical plant (`--plant mujoco`)"
# the last run's figures, so that a full ./asv reliability keeps this section (report.write_report appends it)
PERSIST = os.path.join(paths.ROOT, "docs", "reliability_plant.json")
# the kinds that hold a leg (the below-threshold delay 5 ms and drop 0.02 declare no fault and hold nothing)
# (freeze holds the leg as a kill does until its thaw; kill05 as kill, restarted sooner)
PLANT_KINDS = ("kill", "delay30", "drop50", "garble")
KIND_WALKING_RESUMED = 14
KIND_LEG_FAULT = 8


def read_log(path):
    """(plant states by tick, [(tick, event kind)], the kinematic plant's VEHICLE_STATE (slips, joints) by tick) of a
    log."""
    import asv  # noqa: PLC0415  (the generated types, build/lcmgen)
    import lcm  # noqa: PLC0415

    plant, events, kinematic = {}, [], {}
    log = lcm.EventLog(os.fspath(path), "r")
    try:
        for ev in log:
            if ev.channel == "PLANT_STATE":
                m = asv.plant_state_t.decode(ev.data)
                plant[m.tick] = m
            elif ev.channel == "VEHICLE_STATE":
                v = asv.vehicle_state_t.decode(ev.data)
                kinematic[v.tick] = (list(v.slip), [list(j) for j in v.joints])
            elif ev.channel == "EVENT":
                e = asv.event_t.decode(ev.data)
                events.append((e.tick, e.kind))
    finally:
        log.close()
    return plant, events, kinematic


def window_figures(plant, first, last, held=None, kinematic=None):
    """The figures over ticks first..last (held: the failed leg 1..6, or None; kinematic: VEHICLE_STATE slips by
    tick, for the kinematic plant's drag of the held foot beside the physical one)."""
    slip, travel, in_contact, fz = [0.0] * 6, [0.0] * 6, [0] * 6, [0.0] * 6
    drag = 0.0
    prev = None
    tilt, tipped = 0.0, False
    for k in range(first, last + 1):
        p = plant.get(k)
        if p is None:
            continue
        for i in range(6):
            slip[i] = max(slip[i], p.slip[i])
            if p.contact[i]:
                in_contact[i] += 1
                fz[i] = max(fz[i], p.foot_force[i][2])
                if prev is not None and prev.contact[i]:  # the ground distance covered in contact
                    travel[i] += math.hypot(
                        p.foot_earth[i][0] - prev.foot_earth[i][0], p.foot_earth[i][1] - prev.foot_earth[i][1]
                    )
        prev = p
        if held and kinematic and k in kinematic:
            drag = max(drag, kinematic[k][0][held - 1])
        tilt = max(tilt, p.tilt)
        tipped = tipped or bool(p.tipped)
    others = [i for i in range(6) if held is None or i != held - 1]
    other = max(others, key=lambda i: slip[i])
    slider = max(range(6), key=lambda i: slip[i])
    p0, p1 = plant.get(first), plant.get(last)
    # the held leg's servos back-driven (at their force limits): the difference between the plant's measured joints
    # and the joints the kinematic plant holds (the setpoints), at the foot: 5 d2 along the body, 4 d1 along the leg
    # (docs/dynamics.md, the model's foot map)
    give = 0.0
    if held and kinematic:
        for k in range(first, last + 1):
            if k in plant and k in kinematic:
                j, q = plant[k].joints[held - 1], kinematic[k][1][held - 1]
                give = max(give, math.hypot(5.0 * (j[1] - q[1]), 4.0 * (j[0] - q[0])))
    return {
        "slip": slip,
        "held_slip_m": slip[held - 1] if held else None,
        "kinematic_drag_m": drag if held else None,
        "held_travel_m": travel[held - 1] if held else None,
        "held_contact_share": in_contact[held - 1] / max(1, last - first + 1) if held else None,
        "held_max_fz_n": fz[held - 1] if held else None,
        "held_give_m": give if held else None,
        "travel": travel,
        "other_slip_m": slip[other],
        "other_leg": other + 1,
        "slider": slider + 1,
        "slider_slip_m": slip[slider],
        "tilt_deg": tilt * 57.29577951308232,
        "tipped": tipped,
        "drift_m": (p1.position_error - p0.position_error) if p0 and p1 else None,
        "ticks": (first, last),
    }


def run_figures(log, leg, t_fault):
    plant, events, kinematic = read_log(log)
    if not plant:
        raise Failure(f"{paths.rel(log)}: no PLANT_STATE (was asv_sim run with --plant mujoco?)")
    k0 = int(round(t_fault / DT)) + 1
    fault = [k for k, kind in events if kind == KIND_LEG_FAULT and k >= k0 - 1]
    resumed = [k for k, kind in events if kind == KIND_WALKING_RESUMED and k >= k0]
    k1 = resumed[0] if resumed else max(plant)
    out = window_figures(plant, k0, k1, leg, kinematic)
    out["detected_tick"] = fault[0] if fault else None
    out["resumed_tick"] = resumed[0] if resumed else None
    return out


def _sim(cmd, env, what):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    if r.returncode not in (0, 1):
        raise Failure(f"{what}: asv_sim exit {r.returncode}: {r.stderr.strip()[-400:]}")
    return r


def run_matrix(args, env, work):
    """Every (gait, kind, leg, phase) of PLANT_KINDS with the physical plant; the fault-free baselines."""
    sim = paths.binary("asv_sim")
    if not os.access(sim, os.X_OK):
        raise Failure(f"{paths.rel(sim)} was not built")
    legs = (1, 3) if args.quick else (1, 2, 3, 4, 5, 6)
    os.makedirs(work, exist_ok=True)
    times, baseline = {}, {}
    for gait in GAITS:
        base = base_scenario(gait, PHASE_FROM_S + 8.0, name=f"plant_{gait}_base")
        bp = os.path.join(work, base["name"] + ".json")
        write_json(bp, base)
        tr, lg = os.path.join(work, base["name"] + ".csv"), os.path.join(work, base["name"] + ".lcmlog")
        _sim([sim, bp, "--plant", "mujoco", "--trace", tr, "--log", lg, "--quiet"], env, f"fault-free {gait}")
        states = read_states(tr)
        plant, _, _ = read_log(lg)
        baseline[gait] = window_figures(plant, int(round(PHASE_FROM_S / DT)), max(plant))
        os.remove(lg)
        for leg in legs:
            for ph in PHASES:
                times[(gait, leg, ph)] = injection_times(states, leg, ph)[0][0]
    cells = [(g, k, leg, ph) for g in GAITS for k in PLANT_KINDS for leg in legs for ph in PHASES]
    ui.info(
        f"physical plant fault matrix: {len(cells)} runs of asv_sim --plant mujoco; scenarios in {paths.rel(work)}/"
    )

    def one(cell):
        gait, kind, leg, ph = cell
        t = times[(gait, leg, ph)]
        name = f"plant_{gait}_{kind}_leg{leg}_{ph}"
        sp, lg = os.path.join(work, name + ".json"), os.path.join(work, name + ".lcmlog")
        write_json(sp, fault_scenario(gait, kind, leg, t, name=name))
        _sim([sim, sp, "--plant", "mujoco", "--log", lg, "--quiet"], env, name)
        fig = run_figures(lg, leg, t)
        os.remove(lg)
        fig.update({"gait": gait, "kind": kind, "leg": leg, "phase": ph, "t": t})
        return fig

    results = []
    jobs = getattr(args, "jobs", None) or os.cpu_count() or 1
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:  # each run is its own asv_sim process
        for i, fig in enumerate(pool.map(one, cells), 1):
            results.append(fig)
            print(
                f"[{i}/{len(cells)}] {fig['gait']:<4} {fig['kind']:<7} leg {fig['leg']} {fig['phase']:<8}: held foot "
                f"{fig['held_slip_m']:.4f} m, others {fig['other_slip_m']:.4f} m (leg {fig['other_leg']}), tilt "
                f"{fig['tilt_deg']:.2f} deg" + (" TIPPED" if fig["tipped"] else ""),
                file=sys.stderr,
                flush=True,
            )
    return {"baseline": baseline, "runs": results, "legs": list(legs)}


def _m(x, n=4):
    return "-" if x is None else f"{x:.{n}f}"


def section(data, argv, date):
    """The report's section (markdown lines)."""
    runs, base = data["runs"], data["baseline"]
    L = [
        HEADING,
        "",
        f"Measured by `{argv}` on {date}: every fault that holds a leg ({'; '.join(KINDS[k][0] for k in PLANT_KINDS)}), legs "
        f"{', '.join(str(x) for x in data['legs'])}, in the middle of a support and of a transfer phase, both gaits "
        "(the in-process matrix's scenarios), through `asv_sim --plant mujoco` (docs/dynamics.md); figures from each "
        "log's `PLANT_STATE` over the window from the fault to `KIND_WALKING_RESUMED`. *Held foot*: the largest slip "
        "of the failed leg's foot in contact, from where its contact began; *travel*: the ground distance it covers in "
        "contact (a contact that ends starts a new slip, not a new travel); *give*: how far the held leg's servos are "
        "back-driven at their force limits, at the foot (5 d2, 4 d1: the measured joints against the held setpoints); *kinematic "
        "plant's drag*: the same run's VEHICLE_STATE slip of that foot; *other feet*: the largest "
        "slip of the five others, and whose; *tilt*: the largest angle of the body's z axis from the vertical "
        "(tipped beyond 5 deg); *drift*: the growth of the true pose's distance from the supervisor's over the "
        "window. Baseline: the plant's own slip in the fault-free run (from 3 s).",
        "",
        "| baseline (no fault) | max slip (m) | foot | max tilt (deg) | tipped |",
        "|---|---|---|---|---|",
    ]
    for g in GAITS:
        b = base[g]
        L.append(
            f"| {g} | {_m(b['slider_slip_m'])} | {b['slider']} | {b['tilt_deg']:.2f} | {'yes' if b['tipped'] else 'no'} |"
        )
    L += [
        "",
        "| fault | gait, phase | runs | held foot slides most (runs) | held foot: slip max (m) | held foot: travel on "
        "the ground max (m) | held leg's servos give max (m) | kinematic plant's drag max (m) | other feet: slip max "
        "(m) | other foot that slides most | max tilt (deg) | tipped | drift max (m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def mx(rs, key):
        vals = [r.get(key) for r in rs if r.get(key) is not None]
        return max(vals) if vals else None

    for kind in PLANT_KINDS:
        for g in GAITS:
            for ph in PHASES:
                rs = [r for r in runs if r["kind"] == kind and r["gait"] == g and r["phase"] == ph]
                if not rs:
                    continue
                held_first = sum(1 for r in rs if r["slider"] == r["leg"])
                worst = max(rs, key=lambda r: r["other_slip_m"])
                L.append(
                    f"| {KINDS[kind][0]} | {g}, {ph} | {len(rs)} | {held_first} of {len(rs)} "
                    f"| {_m(mx(rs, 'held_slip_m'))} | {_m(mx(rs, 'held_travel_m'))} | {_m(mx(rs, 'held_give_m'))} "
                    f"| {_m(mx(rs, 'kinematic_drag_m'))} | {_m(worst['other_slip_m'])} "
                    f"| leg {worst['other_leg']} (held leg {worst['leg']}) | {mx(rs, 'tilt_deg'):.2f} "
                    f"| {sum(1 for r in rs if r['tipped'])} | {_m(mx(rs, 'drift_m'))} |"
                )
    sup = [r for r in runs if r["phase"] == "support"]
    tra = [r for r in runs if r["phase"] == "transfer"]
    if sup:
        most = sum(1 for r in sup if r["slider"] == r["leg"])
        L += [
            "",
            f"Held in support ({len(sup)} runs): the held foot is the one that slides most in {most} of them, by "
            f"{min(r['held_slip_m'] for r in sup):.4f} .. {max(r['held_slip_m'] for r in sup):.4f} m; the other feet "
            f"slide up to {max(r['other_slip_m'] for r in sup):.4f} m (the fault-free runs' own slip: up to "
            f"{max(b['slider_slip_m'] for b in base.values()):.4f} m). Held in transfer ({len(tra)} runs): the other "
            f"feet slide up to {max((r['other_slip_m'] for r in tra), default=0.0):.4f} m. Largest tilt "
            f"{max(r['tilt_deg'] for r in runs):.2f} deg; {sum(1 for r in runs if r['tipped'])} of {len(runs)} runs "
            "tipped.",
        ]
    return L


def persist(data, argv, date, path=PERSIST):
    """The figures the section reads (without the per-foot lists), with the command and its date."""

    def brief(r):
        return {k: v for k, v in r.items() if k not in ("slip", "travel")}

    d = {
        "argv": argv,
        "date": date,
        "legs": data["legs"],
        "baseline": {g: brief(b) for g, b in data["baseline"].items()},
        "runs": [brief(r) for r in data["runs"]],
    }
    with open(path, "w") as f:
        json.dump(d, f, indent=None, separators=(",", ":"))
        f.write("\n")


def persisted_section(path=PERSIST):
    """The section from docs/reliability_plant.json, or []."""
    try:
        with open(path) as f:
            d = json.load(f)
        return [""] + section(d, d["argv"], d["date"])
    except (OSError, ValueError, KeyError):
        return []


def splice(path, lines):
    """Replace this section in `path`, or append it (trust.splice with this section's heading)."""
    from .trust import splice as splice_section  # noqa: PLC0415

    splice_section(path, lines, HEADING)
