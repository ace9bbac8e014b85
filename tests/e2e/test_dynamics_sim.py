"""The dynamics estimate through asv_sim (docs/dynamics.md "Forces and the ZMP in the controller",
docs/trace_format.md "The dyn group"): with --dynamics (or the scenario key "dynamics": true) the trace gets the dyn
group and every other column stays byte for byte; deterministic; the summary's figures; standing, the feet carry the
weight and the ZMP is the CG's projection."""

import csv
import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SIM = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin" / "asv_sim"
WEIGHT = 2700.0 * 9.80665
DYN = ["dyn_zmp_x", "dyn_zmp_y", "dyn_zmp_margin", "dyn_power", "dyn_power_positive", "dyn_power_absolute"]
DYN += ["dyn_feasible", "dyn_max_friction"] + [f"dyn_leg{i}_f{c}" for i in range(1, 7) for c in "xyz"]

SCENARIO = {
    "name": "dynamics",
    "gait": "wave",
    "dt": 0.01,
    "duration": 6,
    "commands": [{"t": 0, "stop": True}, {"t": 1, "vx": 0.5, "vy": 0.0, "wz": 0.0}, {"t": 4, "stop": True}],
}


def run(tmp_path, scenario, *args, name="t"):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(scenario))
    trace = tmp_path / f"{name}.csv"
    r = subprocess.run([str(SIM), str(path), "--quiet", "--trace", str(trace), *args], capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return trace.read_bytes(), json.loads(Path(str(trace) + ".json").read_text())["summary"], r.stdout


def test_dyn_group_observes_only(tmp_path):
    base, _, _ = run(tmp_path, SCENARIO, name="base")
    dyn, summary, out = run(tmp_path, SCENARIO, "--dynamics", name="dyn")
    again, _, _ = run(tmp_path, SCENARIO, "--dynamics", name="again")
    assert dyn == again, "the dyn group is deterministic"
    keyed, _, _ = run(tmp_path, {**SCENARIO, "dynamics": True}, name="keyed")
    assert keyed == dyn, "the scenario key is --dynamics"
    b, d = base.decode().splitlines(), dyn.decode().splitlines()
    assert len(b) == len(d)
    assert d[0] == b[0] + "," + ",".join(DYN)
    for rb, rd in zip(b, d):  # every earlier column byte for byte
        assert rd.rsplit(",", len(DYN))[0] == rb
    rows = list(csv.DictReader(d))
    # standing (the first second): the feet carry the weight, the ZMP on the body's axis, no power
    for r in rows[10:90]:
        fz = sum(float(r[f"dyn_leg{i}_fz"]) for i in range(1, 7))
        assert abs(fz - WEIGHT) < 1e-6 * WEIGHT
        assert abs(float(r["dyn_zmp_x"])) < 0.02 and abs(float(r["dyn_zmp_y"])) < 1e-6
        # standing: no power to speak of (measured: 6.4 mW, the three legs in lift-off rising at the listing's
        # zero-speed lift of 4 um/s, each holding its own weight on d1: docs/dynamics.md)
        assert r["dyn_feasible"] == "1" and abs(float(r["dyn_power_absolute"])) < 0.01
    # walking: feasible, the ZMP inside the support, a foot in the air carries nothing
    for r in rows:
        assert r["dyn_feasible"] == "1", r["t"]
        for i in range(1, 7):
            if r[f"leg{i}_state"] != "0":
                assert all(float(r[f"dyn_leg{i}_f{c}"]) == 0.0 for c in "xyz")
    assert summary["dyn_ticks"] == len(rows)
    assert summary["dyn_infeasible_ticks"] == 0
    assert summary["dyn_min_zmp_margin_m"] == min(float(r["dyn_zmp_margin"]) for r in rows)
    assert WEIGHT / 3 < summary["dyn_peak_foot_force_n"] < WEIGHT
    assert summary["dyn_peak_f_d1_n"] > 4 * WEIGHT / 3 * 0.8
    assert summary["dyn_mean_power_absolute_w"] >= summary["dyn_mean_power_positive_w"] >= 0.0
    assert "dynamics: peak foot force" in out
    print(json.dumps({k: v for k, v in summary.items() if k.startswith("dyn_")}, indent=1))
