"""The end of a ./asv up run: the recorder's summary on stdout, one line of the supervisor's
statistics, and the run metadata next to the trace (TRACE.json: docs/processes.md)."""

import json
import os
import sys

from . import paths, proc, ui


def load_json(p):
    try:
        with open(p) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def stats_line(stats):
    """'N ticks, late leg states N, late ticks N, tick-to-sixth-reply latency ...' of supervisor_stats.json."""
    lat = stats.get("reply_latency_us") or {}
    parts = [
        f"{stats.get('ticks')} ticks",
        f"late leg states {stats.get('late_leg_states')}",
        f"late ticks {stats.get('late_ticks')}",
    ]
    if lat.get("samples"):
        parts.append(
            f"tick-to-sixth-reply latency p50 {lat.get('p50')} us, p99 {lat.get('p99')} us, max {lat.get('max')} us"
        )
    if stats.get("failure"):
        parts.append(f"failure: {stats['failure']}")
    return ", ".join(parts)


def run_info(args, run, options, status, stats, launcher_events):
    """What only the launcher knows of a run: asv_recorder --run-metadata writes TRACE.json from it (the one
    writer of run metadata, shared with asv_sim), adding the version and the recorder's summary."""
    meta = {
        "program": "asv up",
        "transport": run.lcm_url,
        "clock": run.clock,
        "scenario": options,
        "options": {
            "trace": args.trace,
            "log": args.log,
            "rate": args.rate,
            "duration": args.duration,
            "boards": args.boards,
            "namespace": run.mode,
            "run_id": run.id,
            "allow_fault_injection": args.allow_fault_injection,
            "auto_resume": args.auto_resume,
            "no_restart": args.no_restart,
            "restart_tries": args.restart_tries,
            "no_containment": args.no_containment,
        },
        "complete": status == 0,
    }
    if getattr(run, "leg_buses", None):  # the leg buses, each by its full spec (docs/legbus.md "In the process set")
        meta["options"]["leg_buses"] = dict(run.leg_buses)
    if stats is not None:
        meta["supervisor_stats"] = stats
    if launcher_events:
        meta["launcher_faults"] = launcher_events
    return meta


def finish(args, run, options, status, launcher_events):
    """Recorder summary to stdout, supervisor statistics, TRACE.json."""
    out = os.path.join(run.out_dir, "recorder.out")
    try:
        with open(out, errors="replace") as f:
            text = f.read()
    except OSError:
        text = ""
    if text:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
        sys.stdout.flush()
    stats = load_json(os.path.join(run.out_dir, "supervisor_stats.json"))
    if stats:
        ui.info("supervisor: " + stats_line(stats))
    if args.trace:
        write_trace_metadata(args, run, options, status, stats, launcher_events)
    ui.info(f"set {run.id} stopped; logs in {paths.rel(run.out_dir)}/")


def write_trace_metadata(args, run, options, status, stats, launcher_events):
    """TRACE.json through asv_recorder --run-metadata (a warning, not a failure of the run, when it cannot)."""
    info_path = os.path.join(run.out_dir, "run_info.json")
    with open(info_path, "w") as f:
        json.dump(run_info(args, run, options, status, stats, launcher_events), f, indent=2)
        f.write("\n")
    cmd = [paths.binary("asv_recorder"), "--run-metadata", args.trace, "--run-info", info_path]
    summary = os.path.join(run.out_dir, "recorder_summary.json")
    if load_json(summary) is not None:  # without it the summary is null
        cmd += ["--summary-from", summary]
    r = proc.capture(cmd, what="asv_recorder --run-metadata")
    if r.returncode != 0:
        ui.warn(f"cannot write {args.trace}.json: " + (r.stderr.strip() or f"exit status {r.returncode}"))
