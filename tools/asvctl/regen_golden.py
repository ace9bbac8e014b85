#!/usr/bin/env python3
"""Regenerate the display's golden images (tests/e2e/golden/*.png) on purpose.

usage: .venv/bin/python -m asvctl.regen_golden [--build-dir build] [--out tests/e2e/golden]

Runs build/bin/asv_sim on a few scenarios (with --log), renders chosen instants with
build/bin/asv_display --from-log at 320x180, and copies those frames to the golden directory.
tests/e2e/test_display.py renders the same frames (with the functions below) and compares them
with a tolerance. Run this after an intended visual change, look at the new images, commit them.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
GOLDEN_DIR = REPO / "tests" / "e2e" / "golden"
SIZE = "320x180"

# FTL at 0.5 m/s with heading 0.2 for 10 s: DECELERATION from tick 192, OUTSIDE CWV at ticks 910-1000.
DECEL_SCENARIO = {
    "name": "display_decel",
    "description": "FTL at 0.5 m/s, heading 0.2, 10 s: DECELERATION and OUTSIDE CWV (display tests)",
    "gait": "ftl",
    "dt": 0.01,
    "duration": 10.0,
    "commands": [{"t": 0, "speed": 0.5, "heading": 0.2}],
}

# name: (scenario: a shipped name or "decel", view, frame time [s] at --fps 10, extra options)
GOLDEN = {
    "wave_chase": ("wave_straight", "chase", 6.0, []),
    "ftl_warnings_chase": ("decel", "chase", 9.5, ["--support", "--footholds"]),
    "ftl_side_volumes": ("decel", "side", 4.0, ["--volumes"]),
    "wave_top_support": ("wave_straight", "top", 3.0, ["--support", "--footholds"]),
}
FPS = 10.0


def scenario_path(name, work):
    if name == "decel":
        p = Path(work) / "display_decel.json"
        if not p.exists():
            p.write_text(json.dumps(DECEL_SCENARIO, indent=2))
        return p
    return REPO / "scenarios" / f"{name}.json"


def make_log(build, name, work):
    """Runs asv_sim once per scenario (cached in work); returns (log, trace)."""
    os.makedirs(work, exist_ok=True)
    log = Path(work) / f"{name}.lcmlog"
    trace = Path(work) / f"{name}.csv"
    if not log.exists():
        r = subprocess.run(
            [
                str(Path(build) / "bin" / "asv_sim"),
                str(scenario_path(name, work)),
                "--trace",
                str(trace),
                "--log",
                str(log),
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        if r.returncode != 0:
            raise RuntimeError(f"asv_sim {name}: exit {r.returncode}\n{r.stderr}")
    return log, trace


def render_golden_frames(build, work):
    """Renders every golden frame into work; returns {name: png path}."""
    out = {}
    for gname, (scen, view, t, extra) in GOLDEN.items():
        log, _ = make_log(build, scen, work)
        d = Path(work) / f"frames_{gname}"
        if d.exists():
            shutil.rmtree(d)
        cmd = [
            str(Path(build) / "bin" / "asv_display"),
            "--from-log",
            str(log),
            "--size",
            SIZE,
            "--view",
            view,
            "--fps",
            str(FPS),
            "--png-dir",
            str(d),
            "--quiet",
            *extra,
        ]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise RuntimeError(f"asv_display {gname}: exit {r.returncode}\n{r.stderr}")
        out[gname] = d / f"frame_{round(t * FPS):06d}.png"
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-dir", default=os.environ.get("ASV_BUILD_DIR", str(REPO / "build")))
    ap.add_argument("--out", default=str(GOLDEN_DIR))
    a = ap.parse_args()
    if not (Path(a.build_dir) / "bin" / "asv_display").exists():
        sys.exit(f"{a.build_dir}/bin/asv_display is missing: run ./asv build first")
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        for name, png in render_golden_frames(a.build_dir, work).items():
            dst = Path(a.out) / f"{name}.png"
            shutil.copyfile(png, dst)
            print(f"{dst.relative_to(REPO) if dst.is_relative_to(REPO) else dst}  ({dst.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
