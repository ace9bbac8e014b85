"""./asv demo: every scenarios/*.json through asv_sim, a trace CSV and a plot per scenario in out/."""

import contextlib
import glob
import json
import os
import shutil
import subprocess
import sys
import time

from .. import paths, plant_summary, proc, setup_env, terrain_goals, ui
from ..errors import Failure
from . import sim

NAME = "demo"
ORDER = 30
HELP = "run every shipped scenario in the simulator, then the mission on the full process set -> out/"
DESCRIPTION = """\
Set up and build, then
1. for every scenarios/*.json (sorted): run asv_sim (all nodes in one process, lockstep) with
   --trace out/STEM.csv, and plot it with tools/plot_trace.py to out/STEM.png; one line per scenario;
   asv_sim's stderr and the plot's foothold listing are kept in out/STEM.log;
   then the mission once more with the CAN leg bus on (asv_sim --leg-bus --log, docs/legbus.md): its
   frames exported to out/legbus_mission.blf (./asv log export) and one tick decoded by cantools in
   out/legbus_mission_excerpt.txt (NMT, SYNC and heartbeats named); a few seconds;
   and every scenarios/terrain/*.json likewise to out/terrain/, its line with the terrain goals (feet on the
   true ground, slip, static and energy margins, probes; docs/scenarios.md "Terrain scenarios");
   and scenarios/ftl_gentle_turn.json on the physical plant (asv_sim --plant mujoco, docs/dynamics.md) twice, with the
   listing's controller and with --swing-profile smooth --steering-centroid feet: one line with each run's true pose
   against the supervisor's, slip and ground load, and the goals (2 cm, 1 deg, 5 mm, no tipping); out/plant_*.log;
2. start the full process set with the display (./asv up --display: supervisor, six leg controllers,
   terrain model, recorder, display, each a process, realtime) on scenarios/mission.json (wave walk,
   sidestep, turn in place, stop, reset to FTL, FTL walk and a gentle turn): out/live_mission.csv
   (trace), out/live_mission.lcmlog (every message), out/live_mission.png (plot); about 90 s;
3. render out/demo.mp4 from that log (asv_display --from-log: H.264, 1280x720, 30 fps of simulation
   time) and a still every 10 s of simulation time into out/demo_stills/;
4. every scenarios/faults/*.json in the simulator (kills, freezes, delays, drops, garbled states of
   single leg controllers): one line per fault with its detection latency, time to the safe stop,
   drag of the failed foot, healthy-foot slip, recovery and resume (asvctl.fault_metrics), the
   logs in out/faults/, and out/fault_kill_leg3.mp4 rendered from the wave_kill_leg3 run.
--no-live skips 2 and 3; --no-faults skips 4; --no-leg-bus skips the leg-bus run; --no-plant the physical plant.
Exit status 1 when any part failed (the others still run)."""
LIVE_SCENARIO = "mission.json"


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default=paths.OUT, help="output directory (default: out/)")
    p.add_argument("--no-live", action="store_true", help="skip the run of the full process set")
    p.add_argument("--no-faults", action="store_true", help="skip the fault scenarios")
    p.add_argument("--no-leg-bus", action="store_true", help="skip the mission with the leg bus")
    p.add_argument("--no-plant", action="store_true", help="skip the FTL turn on the physical plant")


def _title(path, stem):
    try:
        with open(path) as f:
            name = json.load(f).get("name")
        if isinstance(name, str) and name.strip():
            return name.strip()
    except (OSError, ValueError, AttributeError):
        pass
    return stem


def run(args):
    scenarios = sorted(glob.glob(os.path.join(paths.SCENARIOS, "*.json")))
    if not scenarios:
        raise Failure(f"no scenarios found ({paths.rel(paths.SCENARIOS)}/*.json)")
    env = setup_env.ensure()
    child_env = env.child_env()
    out_dir = os.path.abspath(args.out)
    os.makedirs(out_dir, exist_ok=True)
    shown_out = paths.rel(out_dir)
    failed = []
    t_start = time.monotonic()
    for scen in scenarios:
        stem = os.path.splitext(os.path.basename(scen))[0]
        csv_path = os.path.join(out_dir, stem + ".csv")
        png_path = os.path.join(out_dir, stem + ".png")
        log_path = os.path.join(out_dir, stem + ".log")
        for stale in (csv_path, csv_path + ".json", png_path):
            with contextlib.suppress(OSError):
                os.remove(stale)
        ok, line = _one(scen, stem, csv_path, png_path, log_path, child_env)
        print(f"{stem}: {line}", flush=True)
        if not ok:
            failed.append(stem)
    n = len(scenarios)
    # the shipped terrain scenarios (docs/scenarios.md "Terrain scenarios"): a line each with its goals
    for scen in sorted(glob.glob(os.path.join(paths.SCENARIOS, "terrain", "*.json"))):
        ok, line, stem = terrain_goals.demo_run(scen, out_dir, lambda *a: _one(*a, child_env))
        print(f"{stem}: {line}", flush=True)
        failed += [] if ok else [stem]
        n += 1
    # the parts after the scenarios: (skipped, name, what its line says it is, run -> (ok, line, note for the summary))
    parts = [
        (args.no_plant, "physical plant", PLANT_SCENARIO, lambda: (*_plant(out_dir, child_env), "")),
        (args.no_leg_bus, "leg bus mission", "asv_sim --leg-bus", lambda: _leg_bus(out_dir, child_env)),
        (args.no_live, "live mission", "process set", lambda: (*_live(out_dir, child_env), "")),
    ]
    bus_note = ""
    for skipped, name, what, part in parts:
        if skipped:
            continue
        ok, line, note = part()
        print(f"{name} ({what}): {line}", flush=True)
        bus_note += note
        failed += [] if ok else [name]
        n += 1
    if not args.no_faults:
        for scen in sorted(glob.glob(os.path.join(paths.SCENARIOS, "faults", "*.json"))):
            ok = _fault_run(scen, out_dir, child_env)
            n += 1
            if not ok:
                failed.append("faults/" + os.path.basename(scen))
    took = time.monotonic() - t_start
    if failed:
        print(
            f"demo: {n - len(failed)} of {n} scenarios ok, {len(failed)} failed "
            f"({', '.join(failed)}); outputs in {shown_out}/ ({took:.0f} s)",
            flush=True,
        )
        return 1
    print(
        f"demo: {n} scenario{'s' if n != 1 else ''} ok; traces, plots and logs in {shown_out}/{bus_note} "
        f"({took:.0f} s)",
        flush=True,
    )
    return 0


def _one(scen, stem, csv_path, png_path, log_path, child_env):
    """Run one scenario and plot it; return (ok, text for its line)."""
    quiet = not ui.VERBOSE
    cmd = sim.sim_command(scen, trace=csv_path, quiet=quiet)
    with open(log_path, "w") as log:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        status, out = proc.run(
            cmd, env=child_env, capture_stdout=True, stderr=None if ui.VERBOSE else log, stdin=subprocess.DEVNULL
        )
        log.write(out)
        # asv_sim's stdout is its summary; all of it goes to the log, and onto the scenario's line
        # joined with "; " except the lines naming the output files (printed by us anyway).
        summary = _summary_line(out, stem, scen)
        if status != 0:
            log.close()
            _show_tail(log_path)
            return False, (f"FAILED ({proc.describe_status(status)}) {summary} -- see {paths.rel(log_path)}")
        if not os.path.exists(csv_path):
            return False, f"FAILED: asv_sim wrote no trace {paths.rel(csv_path)} -- {summary}"
        plot = paths.module_cmd("plot_trace", csv_path, png_path, "--title", _title(scen, stem))
        log.write("$ " + " ".join(plot) + "\n")
        log.flush()
        pstatus = proc.run(plot, env=child_env, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
        if pstatus != 0:
            return False, (
                f"{summary} -> {paths.rel(csv_path)}; plot FAILED "
                f"({proc.describe_status(pstatus)}) -- see {paths.rel(log_path)}"
            )
    return True, f"{_compact(csv_path) or summary} -> {paths.rel(csv_path)}, {paths.rel(png_path)}"


PLANT_SCENARIO = "ftl_gentle_turn.json"
PLANT_RUNS = [
    ("the listing's controller", "plant_listing", []),
    ("smooth swing, feet centroid", "plant_options", ["--swing-profile", "smooth", "--steering-centroid", "feet"]),
]


def _plant(out_dir, child_env):
    """The FTL turn on the physical plant with the listing's controller and with the two controller options: the
    summary's plant figures of each run against the goals. Returns (ok, text for its line); ok means both runs ran
    (missed goals are a finding, not a failure)."""
    t0 = time.monotonic()
    scen = os.path.join(paths.SCENARIOS, PLANT_SCENARIO)
    parts = []
    for label, stem, extra in PLANT_RUNS:
        log_path = os.path.join(out_dir, stem + ".log")
        cmd = sim.sim_command(scen, quiet=True) + ["--plant", "mujoco", *extra]
        with open(log_path, "w") as log:
            log.write("$ " + " ".join(cmd) + "\n")
            log.flush()
            status, out = proc.run(cmd, env=child_env, capture_stdout=True, stderr=log, stdin=subprocess.DEVNULL)
            log.write(out)
        f = plant_summary.parse(out)
        if status != 0 or not f:
            return False, f"FAILED ({proc.describe_status(status)}) -- see {paths.rel(log_path)}"
        missed = plant_summary.missed(f)
        verdict = "goals met" if not missed else "missed: " + ", ".join(missed)
        parts.append(
            f"{label}: pose {f['position_m'] * 100:.1f} cm, {f['attitude_deg']:.2f} deg, slip {f['slip_m'] * 1000:.1f} "
            f"mm, ground load {f['load_min']:.2f}-{f['load_max']:.2f} ({verdict})"
        )
    return True, "; ".join(parts) + f"; logs {paths.rel(out_dir)}/plant_*.log ({time.monotonic() - t0:.1f} s)"


LEG_BUS_STEM = "legbus_mission"


def _leg_bus(out_dir, child_env):
    """The mission in asv_sim with the leg bus and its frame log, exported to .blf with a decoded excerpt of one
    tick. Returns (ok, text for its line, note for the summary line)."""
    from ..lcm_tools import can_export

    t0 = time.monotonic()
    scen = os.path.join(paths.SCENARIOS, LIVE_SCENARIO)
    lcm_log = os.path.join(out_dir, LEG_BUS_STEM + ".lcmlog")
    blf = os.path.join(out_dir, LEG_BUS_STEM + ".blf")
    excerpt = os.path.join(out_dir, LEG_BUS_STEM + "_excerpt.txt")
    log_path = os.path.join(out_dir, LEG_BUS_STEM + ".log")
    for stale in (lcm_log, blf, excerpt):
        with contextlib.suppress(OSError):
            os.remove(stale)
    cmd = sim.sim_command(scen, quiet=True) + ["--leg-bus", "--log", lcm_log]
    with open(log_path, "w") as log:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        status, out = proc.run(cmd, env=child_env, capture_stdout=True, stderr=log, stdin=subprocess.DEVNULL)
        log.write(out)
    if status != 0:
        return False, f"FAILED ({proc.describe_status(status)}) -- see {paths.rel(log_path)}", ""
    try:
        frames = can_export.read_frames(lcm_log)
        counts = can_export.export(lcm_log, blf, frames)
        lines = can_export.excerpt(lcm_log, os.path.join(paths.ROOT, "legbus", "asv_legbus.dbc"), frames=frames)
    except can_export.ExportError as e:
        return False, f"export FAILED: {e}", ""
    with open(excerpt, "w") as f:
        f.write("\n".join(lines) + "\n")
    frames = sum(counts.values())
    buses = ", ".join(f"{b} {n}" for b, n in sorted(counts.items()))
    return (
        True,
        f"{frames} frames ({buses}) -> {paths.rel(blf)}, the power-up and one tick decoded in "
        f"{paths.rel(excerpt)}, log {paths.rel(lcm_log)} ({time.monotonic() - t0:.1f} s)",
        f", leg bus frames in {paths.rel(blf)} (decoded: {paths.rel(excerpt)})",
    )


def _live(out_dir, child_env):
    """The mission on the full process set (./asv up, realtime); return (ok, text for its line)."""
    scen = os.path.join(paths.SCENARIOS, LIVE_SCENARIO)
    stem = "live_mission"
    csv_path, png_path = os.path.join(out_dir, stem + ".csv"), os.path.join(out_dir, stem + ".png")
    log_path, lcm_log = os.path.join(out_dir, stem + ".log"), os.path.join(out_dir, stem + ".lcmlog")
    for stale in (csv_path, csv_path + ".json", png_path, lcm_log):
        with contextlib.suppress(OSError):
            os.remove(stale)
    print(f"live mission: starting the process set on {paths.rel(scen)} (realtime, about 90 s) ...", flush=True)
    cmd = [
        sys.executable,
        "-m",
        "asvctl",
        "up",
        "--display",
        "--scenario",
        scen,
        "--trace",
        csv_path,
        "--log",
        lcm_log,
    ]
    status = proc.run(cmd, env=child_env, stdin=subprocess.DEVNULL)
    if status != 0 or not os.path.exists(csv_path):
        return False, f"FAILED (./asv up: {proc.describe_status(status)})"
    plot = paths.module_cmd("plot_trace", csv_path, png_path, "--title", "mission (process set, realtime)")
    with open(log_path, "w") as log:
        pstatus = proc.run(plot, env=child_env, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
    if pstatus != 0:
        return False, f"plot FAILED -- see {paths.rel(log_path)}"
    # the video and stills, rendered losslessly from the recorded log
    mp4, stills = os.path.join(out_dir, "demo.mp4"), os.path.join(out_dir, "demo_stills")
    shutil.rmtree(stills, ignore_errors=True)
    with contextlib.suppress(OSError):
        os.remove(mp4)
    display = paths.binary("asv_display")
    print(f"live mission: rendering {paths.rel(mp4)} from {paths.rel(lcm_log)} ...", flush=True)
    rstatus = proc.run(
        [display, "--from-log", lcm_log, "--mp4", mp4, "--footholds"], env=child_env, stdin=subprocess.DEVNULL
    )
    if rstatus == 0:
        os.makedirs(stills, exist_ok=True)
        with open(log_path, "a") as log:
            rstatus = proc.run(
                [
                    display,
                    "--from-log",
                    lcm_log,
                    "--png-dir",
                    stills,
                    "--fps",
                    "0.1",
                    "--quiet",
                    "--footholds",
                    "--support",
                ],
                env=child_env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=log,
            )
    if rstatus != 0:
        return False, f"rendering FAILED ({proc.describe_status(rstatus)}) -- see {paths.rel(log_path)}"
    n = len([f for f in os.listdir(stills) if f.endswith(".png")])
    return True, (
        f"{_compact(csv_path) or 'complete'} -> {paths.rel(csv_path)}, {paths.rel(lcm_log)}, "
        f"{paths.rel(png_path)}, video {paths.rel(mp4)}, {n} stills in {paths.rel(stills)}/"
    )


FAULT_VIDEO = "wave_kill_leg3"


def _fault_run(scen, out_dir, child_env):
    """One fault scenario in asv_sim, its fault figures on one line per fault; returns ok."""
    stem = os.path.splitext(os.path.basename(scen))[0]
    fdir = os.path.join(out_dir, "faults")
    os.makedirs(fdir, exist_ok=True)
    csv_path, lcm_log = os.path.join(fdir, stem + ".csv"), os.path.join(fdir, stem + ".lcmlog")
    log_path = os.path.join(fdir, stem + ".log")
    with open(log_path, "w") as log:
        cmd = sim.sim_command(scen, trace=csv_path, quiet=True) + ["--log", lcm_log]
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        status, out = proc.run(cmd, env=child_env, capture_stdout=True, stderr=log, stdin=subprocess.DEVNULL)
        log.write(out)
        if status != 0:
            print(f"faults/{stem}: FAILED ({proc.describe_status(status)}) -- see {paths.rel(log_path)}", flush=True)
            return False
        mcmd = paths.module_cmd("fault_metrics", lcm_log, "--scenario", scen, "--trace", csv_path)
        mstatus, mout = proc.run(mcmd, env=child_env, capture_stdout=True, stderr=log, stdin=subprocess.DEVNULL)
    try:
        res = json.loads(mout) if mstatus == 0 else None
    except ValueError:
        res = None
    if res is None:
        print(f"faults/{stem}: metrics FAILED -- see {paths.rel(log_path)}", flush=True)
        return False
    ok = not res.get("false_faults") and (res.get("healthy_slip_max_m") or 0.0) < 1e-6
    print(
        f"faults/{stem}: {len(res.get('faults', []))} faults, healthy-foot slip max "
        f"{res.get('healthy_slip_max_m', 0):.1e} m, false faults {len(res.get('false_faults') or [])} "
        f"-> {paths.rel(lcm_log)}",
        flush=True,
    )
    for f in res.get("faults", []):
        if not f.get("detected"):
            print(
                f"    {f['kind']} leg {f['leg']}: no fault (below the threshold; {f.get('missed_states', 0)} "
                "states missed)",
                flush=True,
            )
            continue
        where = "supporting" if f.get("supporting") else "in the air"
        parts = [f"{f['kind']} leg {f['leg']} ({where}): LEG_FAULT +{f.get('latency_ticks')} ticks"]
        if f.get("time_to_safe_stop_s") is not None:
            parts.append(
                f"safe stop after {f['time_to_safe_stop_s']:.2f} s (margin {f.get('safe_stop_margin_m', 0):.2f} m)"
            )
        parts.append(
            f"failed foot dragged {f.get('drag_m', 0):.3f} m (body stopped in "
            f"{f.get('stop_distance_from_acting_m') or 0:.3f} m)"
        )
        if f.get("recovery_s") is not None:
            parts.append(
                f"ready {f['recovery_s']:.2f} s after its {'restart' if f.get('recovery_started_by') == 'process_restarted' else f.get('recovery_started_by') or 'end'}"
            )
        parts.append("walking resumed" if f.get("walking_resumed") else "NOT resumed")
        ok = ok and bool(f.get("walking_resumed"))
        print("    " + ", ".join(parts), flush=True)
    if stem == FAULT_VIDEO:
        mp4 = os.path.join(out_dir, "fault_kill_leg3.mp4")
        with contextlib.suppress(OSError):
            os.remove(mp4)
        with open(log_path, "a") as log:
            r = proc.run(
                [
                    paths.binary("asv_display"),
                    "--from-log",
                    lcm_log,
                    "--mp4",
                    mp4,
                    "--footholds",
                    "--support",
                    "--quiet",
                ],
                env=child_env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=log,
            )
        print(f"    video {paths.rel(mp4)}" if r == 0 else f"    video FAILED -- see {paths.rel(log_path)}", flush=True)
        ok = ok and r == 0
    return ok


def _compact(csv_path):
    """The run's figures from asv_sim's metadata (TRACE.json), on one short line; None if absent."""
    try:
        with open(csv_path + ".json") as f:
            meta = json.load(f)
        s, sc = meta["summary"], meta["scenario"]
    except (OSError, ValueError, KeyError):
        return None
    return (
        f"{sc['gait']}, {s['sim_time_s']:.0f} s: distance {s['distance_m']:.2f} m, "
        f"mean {s['mean_speed_mps']:.3f} m/s, yaw {s['yaw_change_rad']:+.3f} rad, "
        f"min margin {s['min_stability_margin_m']:.3f} m, "
        f"warnings cwv {s['outside_cwv_ticks']}/decel {s['deceleration_ticks']} ticks, "
        f"clamped {s['clamped_commands']}"
    )


def _summary_line(out, stem, scen):
    """asv_sim's stdout as one line: lines joined with "; ", without the lines naming output files
    and without a leading "NAME: SCENARIO-PATH" (the demo line starts with the scenario already)."""
    lines = [
        " ".join(l.split()) for l in out.splitlines() if l.strip() and not l.strip().startswith(("trace:", "log:"))
    ]
    if not lines:
        return "(no summary)"
    first = lines[0]
    for name in (_title(scen, stem), stem):
        if first.startswith(name + ": "):
            first = first[len(name) + 2 :]
            break
    words = first.split(" ", 1)
    if words and words[0].endswith(".json"):
        first = words[1] if len(words) > 1 else ""
    lines[0] = first
    return "; ".join(l for l in lines if l) or "(no summary)"


def _show_tail(log_path, n=15):
    try:
        with open(log_path, errors="replace") as f:
            lines = f.readlines()[-n:]
    except OSError:
        return
    for l in lines:
        sys.stderr.write("    " + l)
    if lines and not lines[-1].endswith("\n"):
        sys.stderr.write("\n")
