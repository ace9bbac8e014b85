"""The controller's dynamics estimate against the physical plant (docs/dynamics.md "Against the MuJoCo plant"): runs
build/bin/asv_sim S.json --plant mujoco --dynamics --log, pairs each tick's DYNAMICS (our model, from the commanded
motion) with its PLANT_STATE (MuJoCo's contact forces), and compares

- the sum of the ground forces: |sum f_plant - sum f_model| / |sum f_model|,
- MuJoCo's centre of pressure (the contact forces' vertical components averaged over the true feet) against our ZMP,
  as they are and each relative to its own body centre (the true one, the commanded one: without the true pose's
  drift from the commanded one),

over the ticks of steady walking: from `--from` seconds on, not within `--settle` ticks after nor `--lead` ticks before a change of any leg's sub-phase, of our set of supporting feet or of MuJoCo's set of feet in contact
(the listing's foot velocity steps at every sub-phase change, which our analytic accelerations leave out; the plant hops at the listing's lift-off: for some ticks after
it the ground carries less or more than the weight, docs/dynamics.md "Goals"). Also each run's verdict of the plant:
the largest tilt, whether it tipped, the largest slip.

    .venv/bin/python bench/plant_agreement.py S.json [--from 2] [--to T] [--settle 20] [--lead 3] [--args ...]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import lcm
from asv import body_state_t, dynamics_t, leg_state_t, plant_state_t

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIM = os.path.join(REPO, "build", "bin", "asv_sim")


def read_log(path):
    """{tick: dynamics_t}, {tick: plant_state_t}, {tick: the six legs' sub-phases}, {tick: commanded body x, y}."""
    dyn, plant, subs, body = {}, {}, {}, {}
    for ev in lcm.EventLog(path, "r"):
        if ev.channel == "BODY_STATE":
            m = body_state_t.decode(ev.data)
            body[m.tick] = (m.position[0], m.position[1])
        elif ev.channel.startswith("LEG_STATE_"):
            m = leg_state_t.decode(ev.data)
            subs.setdefault(m.tick, [None] * 6)[int(ev.channel[len("LEG_STATE_") :]) - 1] = m.sub_phase
        elif ev.channel == "DYNAMICS":
            m = dynamics_t.decode(ev.data)
            dyn[m.tick] = m
        elif ev.channel == "PLANT_STATE":
            m = plant_state_t.decode(ev.data)
            plant[m.tick] = m
    return dyn, plant, subs, body


def compare(dyn, plant, subs, body, t_from, t_to, settle, lead=3):
    """The agreement figures over the steady ticks (see the module's text)."""
    ticks = sorted(set(dyn) & set(plant))
    changes, prev = [], None  # the ticks where our support, MuJoCo's contacts or a leg's sub-phase change
    for k in ticks:
        masks = (dyn[k].support_mask, tuple(plant[k].contact), tuple(subs.get(k, ())))
        if masks != prev:
            changes.append(k)
            prev = masks
    force_err, vertical_err, horizontal, cop_err, cop_rel, used = [], [], [], [], [], []
    j = 0
    for k in ticks:
        d, p = dyn[k], plant[k]
        while j + 1 < len(changes) and changes[j + 1] <= k:
            j += 1
        after = k - changes[j]
        before = changes[j + 1] - k if j + 1 < len(changes) else math.inf
        if not (t_from <= d.t <= t_to) or after < settle or before <= lead:
            continue
        fm = [d.ground_force[c] for c in range(3)]
        fp = [sum(p.foot_force[i][c] for i in range(6)) for c in range(3)]
        fz = fp[2]
        if fz <= 0.0 or not math.isfinite(d.zmp[0]):
            continue
        cop = [sum(p.foot_force[i][2] * p.foot_earth[i][c] for i in range(6)) / fz for c in range(2)]
        norm = math.hypot(*fm)
        force_err.append(math.dist(fp, fm) / norm)
        vertical_err.append(abs(fp[2] - fm[2]) / norm)
        horizontal.append(math.dist(fp[:2], fm[:2]))
        cop_err.append(math.dist(cop, d.zmp))
        # each relative to its own body centre: without the true pose's drift from the commanded one
        b = body[k]
        cop_rel.append(math.dist([cop[c] - p.position[c] for c in range(2)], [d.zmp[c] - b[c] for c in range(2)]))
        used.append(k)
    tilt = max(p.tilt for p in plant.values())
    return {
        "ticks_compared": len(used),
        "ticks_in_run": len(ticks),
        "force_error_max": max(force_err) if force_err else math.nan,
        "force_error_mean": sum(force_err) / len(force_err) if force_err else math.nan,
        "vertical_error_max": max(vertical_err) if vertical_err else math.nan,
        "vertical_error_mean": sum(vertical_err) / len(vertical_err) if vertical_err else math.nan,
        "horizontal_difference_mean_n": sum(horizontal) / len(horizontal) if horizontal else math.nan,
        "cop_error_max_m": max(cop_err) if cop_err else math.nan,
        "cop_error_mean_m": sum(cop_err) / len(cop_err) if cop_err else math.nan,
        "cop_error_p95_m": sorted(cop_err)[int(0.95 * (len(cop_err) - 1))] if cop_err else math.nan,
        "cop_rel_error_mean_m": sum(cop_rel) / len(cop_rel) if cop_rel else math.nan,
        "cop_rel_error_p95_m": sorted(cop_rel)[int(0.95 * (len(cop_rel) - 1))] if cop_rel else math.nan,
        "cop_rel_error_max_m": max(cop_rel) if cop_rel else math.nan,
        "plant_max_position_error_m": max(p.position_error for p in plant.values()),
        "plant_max_tilt_deg": math.degrees(tilt),
        "plant_tipped": any(p.tipped for p in plant.values()),
        "plant_max_slip_m": max(p.max_slip for p in plant.values()),
        "model_min_zmp_margin_m": min(m.zmp_margin for m in dyn.values()),
    }


def run(scenario, extra=(), t_from=2.0, t_to=math.inf, settle=20, lead=3):
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "run.lcmlog")
        cmd = [SIM, scenario, "--plant", "mujoco", "--dynamics", "--quiet", "--log", log, *extra]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr}")
        dyn, plant, subs, body = read_log(log)
    return compare(dyn, plant, subs, body, t_from, t_to, settle, lead)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--from", dest="t_from", type=float, default=2.0, help="first time compared [s]")
    ap.add_argument("--to", dest="t_to", type=float, default=math.inf, help="last time compared [s]")
    ap.add_argument("--settle", type=int, default=20, help="ticks skipped after each change (see above)")
    ap.add_argument("--lead", type=int, default=3, help="ticks skipped before each change (the transfer's end)")
    ap.add_argument("--args", nargs=argparse.REMAINDER, default=[], help="more options for asv_sim")
    a = ap.parse_args()
    print(json.dumps(run(a.scenario, a.args, a.t_from, a.t_to, a.settle, a.lead), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
