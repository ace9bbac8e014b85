#!/usr/bin/env python3
"""Speed of asv_sim: ticks per second of the whole process (start-up included), bare, with --trace
and with --trace --log; optionally against a baseline revision built in the same run.

usage: .venv/bin/python bench/sim_speed.py [--repeat N] [--scenario F] [--baseline REV] [--no-log]
(after ./asv build). --baseline REV builds asv_sim of REV in a git worktree under
build/sim_speed_baseline/ (reused while REV is the same commit; CMake + Ninja with ccache, the LCM of
this .venv) and runs both binaries alternately, so that both see the same machine load. Prints a
Markdown table for docs/benchmarks.md: wall-clock ticks/s (the figure the targets are stated in)
and, because a shared machine stretches wall time, ticks per second of CPU time (user + sys).
"""

import argparse
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
SIM = BUILD / "bin" / "asv_sim"
DEFAULT_SCENARIO = REPO / "bench" / "scenarios" / "wave_600s.json"


def git(*args, cwd=REPO):
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def cmake_prefix():
    """The CMAKE_PREFIX_PATH (the .venv's LCM) that ./asv build configured build/ with."""
    try:
        for line in (BUILD / "CMakeCache.txt").read_text(errors="replace").splitlines():
            if line.startswith("CMAKE_PREFIX_PATH:"):
                return line.split("=", 1)[1]
    except OSError:
        pass
    sys.exit(f"{BUILD}/CMakeCache.txt has no CMAKE_PREFIX_PATH: run ./asv build first")


def build_baseline(rev):
    """asv_sim of `rev`, built in a detached git worktree; returns (path of the binary, commit)."""
    try:
        commit = git("rev-parse", "--verify", f"{rev}^{{commit}}")
    except subprocess.CalledProcessError:
        sys.exit(f"--baseline {rev}: not a commit of this repository")
    tree = BUILD / "sim_speed_baseline" / commit[:12]
    if not (tree / ".git").exists():
        tree.parent.mkdir(parents=True, exist_ok=True)
        if tree.exists():
            shutil.rmtree(tree)
        git("worktree", "prune")
        print(f"sim_speed: git worktree {tree} at {commit[:12]} ...", file=sys.stderr)
        git("worktree", "add", "--detach", str(tree), commit)
    build = tree / "build"
    env = dict(os.environ)
    env.setdefault("CCACHE_BASEDIR", str(REPO.parent))
    if not (build / "build.ninja").exists():
        subprocess.run(
            [
                "cmake",
                "-S",
                str(tree),
                "-B",
                str(build),
                "-G",
                "Ninja",
                f"-DCMAKE_PREFIX_PATH={cmake_prefix()}",
                "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache",
            ],
            check=True,
            env=env,
            stdout=subprocess.DEVNULL,
        )
    print(f"sim_speed: building asv_sim of {commit[:12]} (ccache) ...", file=sys.stderr)
    t0 = time.monotonic()
    r = subprocess.run(["cmake", "--build", str(build), "--target", "asv_sim"], env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"building the baseline failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    print(f"sim_speed: baseline built ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    return build / "bin" / "asv_sim", commit


def run(binary, scenario, extra):
    """One run: (ticks, wall seconds of the whole process, CPU seconds user + sys)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([str(binary), str(scenario), "--quiet", *extra], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{binary} failed ({r.returncode}): {r.stderr}")
    ticks = int(re.search(r"summary: (\d+) ticks", r.stdout).group(1))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return ticks, wall, cpu


def fmt(rates):
    return f"{statistics.median(rates):,.0f} ({min(rates):,.0f} - {max(rates):,.0f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs of each variant and binary (default 5)")
    ap.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="default: bench/scenarios/wave_600s.json")
    ap.add_argument("--baseline", metavar="REV", help="also time asv_sim of this revision (e.g. main)")
    ap.add_argument("--no-log", action="store_true", help="skip the --trace --log variant")
    a = ap.parse_args()
    if a.repeat < 1:
        sys.exit(f"--repeat {a.repeat}: expected an integer >= 1")
    if not SIM.exists():
        sys.exit(f"{SIM} missing: run ./asv build first")
    if not Path(a.scenario).is_file():
        sys.exit(f"--scenario {a.scenario}: no such file")
    engines = []
    if a.baseline:
        binary, commit = build_baseline(a.baseline)
        engines.append((f"baseline {a.baseline} ({commit[:12]})", binary))
    head = git("describe", "--always", "--dirty", "--abbrev=12")
    engines.append((f"this tree ({head})", SIM))

    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {cpu}, {platform.system()} {platform.release()}")
    print(f"command: .venv/bin/python bench/sim_speed.py {' '.join(sys.argv[1:])}".rstrip())
    print(f"date: {time.strftime('%Y-%m-%d %H:%M')}; load average before: {load}")
    print(f"scenario: {os.path.relpath(a.scenario, REPO)}; {a.repeat} runs of each, alternating the binaries")
    print("figures: ticks / wall time of the whole process (median, min - max); in brackets ticks / CPU time\n")
    with tempfile.TemporaryDirectory() as d:
        variants = {"no trace": [], "--trace": ["--trace", f"{d}/t.csv"]}
        if not a.no_log:
            variants["--trace --log"] = ["--trace", f"{d}/t.csv", "--log", f"{d}/t.lcmlog"]
        results = {(e, v): ([], []) for e, _ in engines for v in variants}
        ticks = 0
        for _ in range(a.repeat):
            for v, extra in variants.items():
                for e, binary in engines:
                    ticks, wall, cpu_s = run(binary, a.scenario, extra)
                    results[(e, v)][0].append(ticks / wall)
                    results[(e, v)][1].append(ticks / max(cpu_s, 1e-9))
        print(f"| variant ({ticks} ticks) | " + " | ".join(e for e, _ in engines) + " |")
        print("|---|" + "---|" * len(engines))
        for v in variants:
            cells = []
            for e, _ in engines:
                wall_rates, cpu_rates = results[(e, v)]
                cells.append(f"{fmt(wall_rates)} [{statistics.median(cpu_rates):,.0f}]")
            print(f"| {v} | " + " | ".join(cells) + " |")
        if len(engines) == 2:
            print()
            for v in variants:
                base = statistics.median(results[(engines[0][0], v)][0])
                new = statistics.median(results[(engines[1][0], v)][0])
                print(f"- {v}: {new / base:.1f}x the baseline (wall-clock medians)")
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
