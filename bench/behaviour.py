"""Behaviour snapshot of the simulator: what a refactoring must not change.

For every scenarios/*.json and scenarios/faults/*.json this runs build/bin/asv_sim with a trace and
an LCM log and records the trace's SHA-256, the run summary (STEM.csv.json without its version and
path fields), the exit code and the EVENT kinds in the order they were published. `snapshot` writes
that as JSON; `compare` lists every difference between two snapshots and exits 1 if there is one.

    .venv/bin/python bench/behaviour.py snapshot OUT.json [--bin build/bin/asv_sim]
    .venv/bin/python bench/behaviour.py compare BEFORE.json AFTER.json
"""

import argparse
import glob
import hashlib
import json
import os
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Fields of the run metadata that name the build or the machine, not the behaviour.
VOLATILE = {"version", "git", "scenario_path", "trace", "log", "path", "trace_path", "log_path", "binary"}


def event_kinds(log_path):
    import lcm  # noqa: PLC0415 (the venv's lcm; only needed here)
    from asv import event_t  # noqa: PLC0415 (build/lcmgen, through the build's .pth in the venv)

    kinds = []
    for ev in lcm.EventLog(log_path, "r"):
        if ev.channel == "EVENT":
            kinds.append(event_t.decode(ev.data).kind)
    return kinds


def scrub(meta):
    if isinstance(meta, dict):
        return {k: scrub(v) for k, v in meta.items() if k not in VOLATILE}
    if isinstance(meta, list):
        return [scrub(v) for v in meta]
    if isinstance(meta, str) and meta.startswith(REPO + os.sep):
        return "<repo>/" + os.path.relpath(meta, REPO)  # a clone elsewhere gives the same snapshot
    return meta


def snapshot(binary, out):
    scenarios = sorted(glob.glob(os.path.join(REPO, "scenarios", "*.json")))
    scenarios += sorted(glob.glob(os.path.join(REPO, "scenarios", "faults", "*.json")))
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in scenarios:
            name = os.path.relpath(path, REPO)
            stem = os.path.join(tmp, os.path.basename(path)[:-5])
            proc = subprocess.run(
                [binary, path, "--trace", stem + ".csv", "--log", stem + ".lcmlog", "--quiet"],
                capture_output=True,
                text=True,
            )
            entry = {"exit": proc.returncode}
            if os.path.exists(stem + ".csv"):
                with open(stem + ".csv", "rb") as f:
                    entry["trace_sha256"] = hashlib.sha256(f.read()).hexdigest()
            if os.path.exists(stem + ".csv.json"):
                with open(stem + ".csv.json") as f:
                    entry["summary"] = scrub(json.load(f))
            if os.path.exists(stem + ".lcmlog"):
                entry["event_kinds"] = event_kinds(stem + ".lcmlog")
            result[name] = entry
            print(f"{name}: exit {proc.returncode}, trace {entry.get('trace_sha256', '-')[:16]}", file=sys.stderr)
    with open(out, "w") as f:
        json.dump(result, f, indent=1, sort_keys=True)
    print(f"behaviour: {len(result)} scenarios -> {out}", file=sys.stderr)


def diff(a, b, where, found):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                found.append(f"{where}/{k}: only in {'after' if k not in a else 'before'}")
            else:
                diff(a[k], b[k], f"{where}/{k}", found)
    elif a != b:
        found.append(f"{where}: {json.dumps(a)[:120]} -> {json.dumps(b)[:120]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("snapshot")
    s.add_argument("out")
    s.add_argument("--bin", default=os.path.join(REPO, "build", "bin", "asv_sim"))
    c = sub.add_parser("compare")
    c.add_argument("before")
    c.add_argument("after")
    args = ap.parse_args()
    if args.cmd == "snapshot":
        snapshot(args.bin, args.out)
        return 0
    with open(args.before) as f:
        before = json.load(f)
    with open(args.after) as f:
        after = json.load(f)
    found = []
    diff(before, after, "", found)
    for line in found:
        print(line)
    print(f"behaviour: {len(before)} scenarios compared, {len(found)} difference(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
