#!/usr/bin/env python3
"""In-process speed of ./asv sim: ticks per second with and without --trace (and with --log).

usage: bench/sim_speed.py [--repeat N] [--scenario F]   (run via: ./asv bench sim, or directly
with the venv's python after ./asv build). Prints a Markdown table for docs/benchmarks.md.
"""

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIM = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin" / "asv_sim"


def run(scenario, extra):
    t0 = time.perf_counter()
    r = subprocess.run([str(SIM), str(scenario), "--quiet", *extra], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"asv_sim failed ({r.returncode}): {r.stderr}")
    ticks = int(re.search(r"summary: (\d+) ticks", r.stdout).group(1))
    inner = float(re.search(r"in ([\d.]+) s wall", r.stdout).group(1))
    return ticks, wall, inner


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "mission.json"))
    a = ap.parse_args()
    if not SIM.exists():
        sys.exit(f"{SIM} missing: run ./asv build first")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {cpu}, {platform.system()} {platform.release()}")
    print(f"scenario: {a.scenario}; {a.repeat} runs each; figures are ticks / (process wall time)\n")
    print("| variant | ticks | median ticks/s | min | max |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        variants = {
            "no trace": [],
            "--trace": ["--trace", f"{d}/t.csv"],
            "--trace --log": ["--trace", f"{d}/t.csv", "--log", f"{d}/t.lcmlog"],
        }
        for name, extra in variants.items():
            rates = []
            for _ in range(a.repeat):
                ticks, wall, _ = run(a.scenario, extra)
                rates.append(ticks / wall)
            print(f"| {name} | {ticks} | {statistics.median(rates):,.0f} | {min(rates):,.0f} | {max(rates):,.0f} |")


if __name__ == "__main__":
    main()
