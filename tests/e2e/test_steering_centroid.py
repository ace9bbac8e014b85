"""The centroid of the FTL steering (scenario key "steering_centroid", asv_sim / asv_supervisor --steering-centroid;
docs/dynamics.md "The FTL turn"): the footholds' (steering.c, eq. 3.4) stay the default, byte for byte; the feet's
takes away most of the body's lateral swing, so that with the smooth swing the physical plant meets its goals in the
FTL turn; bad values are refused with the field named."""

import csv
import json
import math
import subprocess

from test_plant import GOALS, REPO, SIM, figures, sim

TURN = REPO / "scenarios" / "ftl_gentle_turn.json"


def lateral_accelerations(trace):
    """Body-frame lateral acceleration from the trace's rates: dvy/dt + vx wz [m/s^2], and the yaw change [rad]."""
    rows = list(csv.DictReader(open(trace, newline="")))
    dt = float(rows[1]["t"]) - float(rows[0]["t"])
    acc = [(float(b["vy"]) - float(a["vy"])) / dt + float(b["vx"]) * float(b["wz"]) for a, b in zip(rows, rows[1:])]
    return acc, float(rows[-1]["yaw"]) - float(rows[0]["yaw"])


def test_the_footholds_are_the_default(sim_built, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    sim(TURN, a)
    sim(TURN, b, "--steering-centroid", "footholds")
    assert a.read_bytes() == b.read_bytes()
    assert "steering_centroid" not in json.loads((tmp_path / "a.csv.json").read_text())["scenario"]


def test_the_feet_centroid_calms_the_body_and_still_turns(sim_built, tmp_path):
    """Measured: the largest lateral acceleration 8.2 m/s^2 with the footholds' centroid, 2.2 with the feet's and the
    smooth swing (r.m.s. 1.47 and 0.55; the feet's with the listing's path: 4.1 and 0.56); the turn over the 40 s
    40 deg and 46 deg."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    sim(TURN, a)
    sim(TURN, b, "--steering-centroid", "feet", "--swing-profile", "smooth")
    acc_a, yaw_a = lateral_accelerations(a)
    acc_b, yaw_b = lateral_accelerations(b)
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))  # noqa: E731
    assert max(map(abs, acc_b)) < 0.4 * max(map(abs, acc_a)), (max(map(abs, acc_a)), max(map(abs, acc_b)))
    assert rms(acc_b) < 0.5 * rms(acc_a), (rms(acc_a), rms(acc_b))
    assert math.radians(35) < yaw_a < math.radians(50) and math.radians(35) < yaw_b < math.radians(55), (yaw_a, yaw_b)
    assert json.loads((tmp_path / "b.csv.json").read_text())["scenario"]["steering_centroid"] == "feet"


def test_with_the_smooth_swing_the_physical_plant_meets_its_goals_in_the_turn(sim_built, tmp_path):
    """Measured (docs/dynamics.md): 8.5 mm, 0.08 deg, 1.1 mm of slip; with the listing's controller 0.095 m."""
    trace = tmp_path / "t.csv"
    sim(TURN, trace, "--plant", "mujoco", "--swing-profile", "smooth", "--steering-centroid", "feet")
    f = figures(trace)
    assert f["position_m"] < GOALS["position_m"], f
    assert f["attitude_deg"] < GOALS["attitude_deg"], f
    assert f["slip_m"] < GOALS["slip_m"], f
    assert f["tipped"] == 0


def test_a_bad_steering_centroid_names_the_field(sim_built, tmp_path):
    doc = json.loads(TURN.read_text())
    doc["steering_centroid"] = "middle"
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    r = subprocess.run([str(SIM), str(p), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "steering_centroid" in r.stderr and '"footholds"' in r.stderr and '"feet"' in r.stderr, r.stderr
    r = subprocess.run([str(SIM), str(TURN), "--steering-centroid", "middle", "--quiet"], capture_output=True,
                       text=True, timeout=60)  # fmt: skip
    assert r.returncode != 0 and "--steering-centroid" in r.stderr, r.stderr
