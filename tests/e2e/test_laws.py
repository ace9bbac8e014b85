"""The period and steering laws beside the listing's (docs/reproduction.md "The laws") through asv_sim: a
regression guard on one wave-gait cell where the listing's period law loses static stability and the stability
law keeps a margin (the figures of docs/reproduction.md), the law trace group present only with a non-default
law, and the minmax steering law's objective reported per tick in an FTL walk."""

import csv
import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
SIM = BIN / "asv_sim"


def run(tmp_path, scenario, *args):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scenario))
    trace = tmp_path / f"t{len(list(tmp_path.iterdir()))}.csv"
    r = subprocess.run(
        [str(SIM), str(path), "--quiet", "--trace", str(trace), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    meta = json.loads(Path(str(trace) + ".json").read_text())
    with open(trace) as f:
        rows = list(csv.DictReader(f))
    return meta["summary"], rows


# vx 0.4, vy 0.2 m/s from rest: the listing's law lets the CG cross a support edge (docs/findings.md)
WAVE_CELL = {
    "name": "law guard",
    "gait": "wave",
    "dt": 0.01,
    "duration": 20,
    "commands": [{"t": 0, "vx": 0.4, "vy": 0.2, "wz": 0.0}],
}


def test_stability_period_law_keeps_the_margin_the_listings_law_loses(tmp_path):
    listing, rows_l = run(tmp_path, WAVE_CELL)
    stability, rows_s = run(tmp_path, WAVE_CELL, "--period-law", "stability")
    # measured: -0.012 m (listing) against 0.134 m (stability); the guard: the law beats it by >= 0.1 m
    assert listing["min_stability_margin_m"] < 0.0
    assert stability["min_stability_margin_m"] > 0.1
    assert stability["min_stability_margin_m"] - listing["min_stability_margin_m"] > 0.1
    assert stability["unstable_ticks"] == 0 and stability["outside_cwv_ticks"] == 0
    # the same walk: the law changes the timing of the steps, not the speed the driver asked for
    assert abs(stability["distance_m"] - listing["distance_m"]) < 0.05
    # the law group only with a non-default law; its look-ahead margin is what the summary reports
    assert not any(k.startswith("law_") for k in rows_l[0])
    assert rows_s[0]["law_period_law"] == "stability" and rows_s[0]["law_steering_law"] == "centroid"
    predicted = [float(r["law_predicted_margin"]) for r in rows_s]
    assert min(predicted) == stability["law_min_predicted_margin_m"]
    assert max(float(r["period"]) for r in rows_s) <= 4.0 + 1e-9  # bounded (the listing's grows without bound)


def test_minmax_steering_law_reports_its_objective_every_tick(tmp_path):
    scenario = {
        "name": "minmax",
        "gait": "ftl",
        "dt": 0.01,
        "duration": 20,
        "commands": [{"t": 0, "speed": 0.5, "heading": 0.0}],
    }
    summary, rows = run(tmp_path, scenario, "--steering-law", "minmax")
    assert summary["unstable_ticks"] == 0 and summary["outside_cwv_ticks"] == 0
    assert rows[0]["law_steering_law"] == "minmax"
    excursion = [float(r["law_max_excursion"]) for r in rows if r["law_max_excursion"] != "nan"]
    assert len(excursion) > 0.5 * len(rows)
    assert 0.0 <= max(excursion) == summary["law_max_excursion_m"]
    # the objective (a share of the half-width) is the run summary's largest one; a straight walk's is a
    # foothold ahead of the volume at the present pose, not an excursion of a supporting foot
    objective = [float(r["law_objective"]) for r in rows if r["law_objective"] != "nan"]
    assert max(objective) == summary["law_max_objective"]
    assert 0.0 < max(objective) < 2.0
