#!/usr/bin/env python3
"""Frames per second of asv_display: rendering alone and with MP4 encoding, 1280x720 and 800x600.

usage: bench/display_fps.py [--scenario F] [--fps 30] [--repeat N]   (after ./asv build; uses
build/bin/asv_sim to make a log, then build/bin/asv_display --from-log). Prints a Markdown table
for docs/benchmarks.md: "render" is the time inside the renderer (OSMesa draw + read-back), "overall"
counts everything from reading the log to the last frame written (for MP4: ffmpeg libx264, veryfast,
running in parallel on the other core).
"""

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
SIM = BUILD / "bin" / "asv_sim"
DISPLAY = BUILD / "bin" / "asv_display"
STATS = re.compile(r"(\d+) frames .* render ([\d.]+) fps, overall ([\d.]+) fps")


def run_display(log, size, mp4=None):
    cmd = [str(DISPLAY), "--from-log", str(log), "--size", size, "--fps", str(ARGS.fps)]
    if mp4:
        cmd += ["--mp4", str(mp4)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"asv_display failed ({r.returncode}): {r.stderr}")
    m = STATS.search(r.stderr)
    return int(m.group(1)), float(m.group(2)), float(m.group(3))


def main():
    global ARGS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "ftl_straight.json"))
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--repeat", type=int, default=2)
    ARGS = ap.parse_args()
    for b in (SIM, DISPLAY):
        if not b.exists():
            sys.exit(f"{b} missing: run ./asv build first")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "run.lcmlog"
        subprocess.run([str(SIM), ARGS.scenario, "--log", str(log), "--quiet"], check=True, capture_output=True)
        rows = []
        for size in ("1280x720", "800x600"):
            alone = [run_display(log, size) for _ in range(ARGS.repeat)]
            enc = [run_display(log, size, Path(d) / "out.mp4") for _ in range(ARGS.repeat)]
            rows.append(
                (
                    size,
                    alone[0][0],
                    statistics.median(a[1] for a in alone),
                    statistics.median(a[2] for a in alone),
                    statistics.median(e[2] for e in enc),
                )
            )
    print(
        f"asv_display on {os.cpu_count()} cores ({cpu}), {platform.system()} {platform.release()}, "
        f"OSMesa llvmpipe; {Path(ARGS.scenario).name} at {ARGS.fps:g} fps, median of {ARGS.repeat}; "
        f"load average at the end {os.getloadavg()[0]:.1f}"
    )
    print()
    print("| size | frames | render only: renderer fps | render only: overall fps | with MP4 encoding: overall fps |")
    print("|---|---|---|---|---|")
    for size, n, rf, ov, enc in rows:
        print(f"| {size} | {n} | {rf:.0f} | {ov:.0f} | {enc:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
