"""The physical plant's goals on the shipped scenarios (docs/dynamics.md "Goals"): for each scenario this runs
build/bin/asv_sim --plant mujoco --trace and compares the trace's plant group with the supervisor's pose:
the largest position difference [m], the largest attitude difference (the angle of the rotation between the two
attitudes) [deg], the largest slip of a foot in contact [m], whether it tipped, and the time per tick of the
plant (asv_sim's summary). Optionally with the model file written for other leg-mass fractions.

    .venv/bin/python bench/plant_goals.py [--scenarios S.json ...] [--fractions 0.1,0.3] [--swing-profile smooth]
        [--steering-centroid feet] [--model OTHER.xml ...]

The ground load is the least and the largest vertical ground force on the six feet over the run (a tick's mean) as a
share of the weight: a hop at lift-off shows as a low near 0 and a high near 2. ASV_SIM names another asv_sim.
Exit 1 if a goal is missed (2 cm, 1 deg, 5 mm, no tipping) for the default model.
"""

import argparse
import csv
import glob
import importlib.util
import math
import os
import subprocess
import sys
import tempfile

from asvctl.plant_summary import GOALS  # the goals, and the reader of asv_sim's plant line
from asvctl.plant_summary import parse as parse_plant_line

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIM = os.environ.get("ASV_SIM", os.path.join(REPO, "build", "bin", "asv_sim"))


def rotation(roll, pitch, yaw):
    """H = Rz(yaw) Ry(pitch) Rx(roll) (docs/conventions.md)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def angle_between(a, b):
    """The angle of the rotation a^T b [rad]."""
    tr = sum(a[i][j] * b[i][j] for i in range(3) for j in range(3))
    return math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0)))


def figures(trace_path):
    pos = att = slip = 0.0
    tipped = 0
    rows = 0
    with open(trace_path, newline="") as f:
        for r in csv.DictReader(f):
            rows += 1
            d = math.dist([float(r[c]) for c in ("x", "y", "z")], [float(r["plant_" + c]) for c in ("x", "y", "z")])
            a = angle_between(
                rotation(*(float(r[c]) for c in ("roll", "pitch", "yaw"))),
                rotation(*(float(r["plant_" + c]) for c in ("roll", "pitch", "yaw"))),
            )
            pos, att = max(pos, d), max(att, a)
            slip = max(slip, float(r["plant_max_slip"]))
            tipped = max(tipped, int(r["plant_tipped"]))
    return {"rows": rows, "position_m": pos, "attitude_deg": math.degrees(att), "slip_m": slip, "tipped": tipped}


def run(scenario, model=None, swing=None, centroid=None):
    with tempfile.TemporaryDirectory() as d:
        trace = os.path.join(d, "t.csv")
        cmd = [SIM, scenario, "--plant", "mujoco", "--trace", trace, "--quiet"]
        if swing:
            cmd += ["--swing-profile", swing]
        if centroid:
            cmd += ["--steering-centroid", centroid]
        if model:
            cmd += ["--plant-model", model]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
        if r.returncode != 0:
            raise SystemExit(f"{scenario}: asv_sim exit {r.returncode}\n{r.stderr}")
        out = figures(trace)
    p = parse_plant_line(r.stdout)
    out["us_per_tick"] = p["us_per_tick"] if p else None
    out["load"] = f"{p['load_min']:.2f}-{p['load_max']:.2f}" if p else "?"
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=sorted(glob.glob(os.path.join(REPO, "scenarios", "*.json"))))
    ap.add_argument("--fractions", default="", help="also these leg-mass fractions, e.g. 0.1,0.3 (models/generate.py)")
    ap.add_argument(
        "--swing-profile", choices=("listing", "smooth"), help="asv_sim --swing-profile (default: the scenario's)"
    )
    ap.add_argument("--model", action="append", default=[], metavar="F.xml",
                    help="also this model file (MJCF), in the same run beside models/asv.xml; repeatable")  # fmt: skip
    ap.add_argument("--steering-centroid", choices=("footholds", "feet"), help="asv_sim --steering-centroid")
    a = ap.parse_args()
    spec = importlib.util.spec_from_file_location("gen", os.path.join(REPO, "models", "generate.py"))
    gen = importlib.util.module_from_spec(spec)
    sys.modules["gen"] = gen  # its dataclasses look their module up
    spec.loader.exec_module(gen)
    models = [("20 % (models/asv.xml)", None)]
    tmp = tempfile.TemporaryDirectory()
    for fr in [float(x) for x in a.fractions.split(",") if x]:
        _, xml = gen.write(__import__("pathlib").Path(tmp.name), fr, stem=f"asv_{int(round(fr * 100))}")
        models.append((f"{fr:.0%}".replace("%", " %"), str(xml)))
    for path in a.model:
        models.append((os.path.basename(path), os.path.abspath(path)))
    print("| scenario | legs | position [m] | attitude [deg] | max slip [m] | tipped | ground load | CPU us per tick |")
    print("|---|---|---|---|---|---|---|---|")
    missed = False
    for sc in a.scenarios:
        for label, model in models:
            f = run(sc, model, a.swing_profile, a.steering_centroid)
            print(
                f"| {os.path.basename(sc)} | {label} | {f['position_m']:.4f} | {f['attitude_deg']:.3f} | "
                f"{f['slip_m']:.5f} | {'yes' if f['tipped'] else 'no'} | {f['load']} | {f['us_per_tick']} |",
                flush=True,
            )
            if model is None:
                missed |= any(f[k] > v for k, v in GOALS.items()) or bool(f["tipped"])
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
