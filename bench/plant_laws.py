"""The deceleration and stability laws on the physical plant (docs/dynamics.md "What the physical plant says"): each
scenario with each law combination through build/bin/asv_sim --plant mujoco --dynamics --log, and from the run the
full model's smallest ZMP margin (the summary's dynamics line), the plant's largest tilt (PLANT_STATE.tilt in the log),
whether it tipped and the largest slip of a foot in contact (the summary's plant line).

    .venv/bin/python bench/plant_laws.py [--swing-profile listing|smooth] [--scenarios S.json ...]

Prints a Markdown table. ASV_SIM names another asv_sim.
"""

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile

from asvctl.plant_summary import parse as parse_plant_line  # the reader of asv_sim's plant line

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIM = os.environ.get("ASV_SIM", os.path.join(REPO, "build", "bin", "asv_sim"))
SCENARIOS = [
    "scenarios/mission.json",
    "scenarios/ftl_straight.json",
    "scenarios/ftl_gentle_turn.json",
    "bench/scenarios/dyn_wave_1mps.json",
    "bench/scenarios/dyn_ftl_1mps.json",
]
LAWS = [
    ("factors", []),
    ("decel_law zmp", ["--decel-law", "zmp"]),
    ("stability zmp", ["--stability", "zmp"]),
    ("both", ["--decel-law", "zmp", "--stability", "zmp"]),
]


def max_tilt(log_path):
    import lcm  # the venv's
    from asv import plant_state_t  # the generated types (the build's .pth file)

    tilt = 0.0
    for e in lcm.EventLog(log_path, "r"):
        if e.channel == "PLANT_STATE":
            tilt = max(tilt, plant_state_t.decode(e.data).tilt)
    return math.degrees(tilt)


def run(scenario, law_args, swing):
    with tempfile.TemporaryDirectory() as d:
        log = os.path.join(d, "run.lcmlog")
        cmd = [SIM, scenario, "--plant", "mujoco", "--dynamics", "--log", log, "--quiet", *law_args]
        if swing:
            cmd += ["--swing-profile", swing]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
        if r.returncode not in (0, 1):
            raise SystemExit(f"{scenario}: asv_sim exit {r.returncode}\n{r.stderr}")
        zmp = re.search(r"ZMP margin min (-?[\d.]+) m", r.stdout)
        plant = parse_plant_line(r.stdout)
        if not zmp or not plant:
            raise SystemExit(f"{scenario}: no dynamics or plant line in asv_sim's summary:\n{r.stdout}")
        return float(zmp.group(1)), max_tilt(log), plant["tipped"], plant["slip_m"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=[os.path.join(REPO, s) for s in SCENARIOS])
    ap.add_argument("--swing-profile", choices=("listing", "smooth"), help="asv_sim --swing-profile")
    a = ap.parse_args()
    print("| run | law | model's min ZMP margin [m] | plant: max tilt [deg] | tipped | max slip [mm] |")
    print("|---|---|---|---|---|---|")
    for sc in a.scenarios:
        for name, law_args in LAWS:
            margin, tilt, tipped, slip = run(sc, law_args, a.swing_profile)
            print(f"| `{os.path.basename(sc)}` | {name} | {margin:.3f} | {tilt:.3f} | {'yes' if tipped else 'no'} | "
                  f"{slip * 1e3:.1f} |", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
