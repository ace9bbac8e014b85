"""The smooth swing (scenario key "swing_profile", asv_sim / asv_leg_controller --swing-profile; docs/dynamics.md
"A smooth swing"): the listing's path stays the default, byte for byte; the smooth one removes the physical vehicle's
hop at lift-off and meets the plant's goals on ftl_straight.json; bad values and a terrain are refused with the field
named."""

import json
import re
import subprocess

from test_plant import GOALS, REPO, SIM, figures, sim

FTL = REPO / "scenarios" / "ftl_straight.json"


def load_share(out):
    m = re.search(r"ground load ([\d.]+)-([\d.]+) of the weight", out)
    assert m, out
    return float(m.group(1)), float(m.group(2))


def test_the_listing_path_is_the_default(sim_built, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    sim(FTL, a)
    sim(FTL, b, "--swing-profile", "listing")
    assert a.read_bytes() == b.read_bytes()
    meta = json.loads((tmp_path / "a.csv.json").read_text())
    assert "swing_profile" not in meta["scenario"]  # run metadata as they were


def test_the_smooth_swing_removes_the_hop(sim_built, tmp_path):
    """Measured (docs/dynamics.md "A smooth swing"): the listing's lift unloads the ground to 12 % of the weight and
    loads it to 2.15 times; the smooth swing keeps it within 0.41-1.24, and the plant's goals are met."""
    listing = sim(FTL, tmp_path / "l.csv", "--plant", "mujoco")
    lo, hi = load_share(listing)
    assert lo < 0.2 and hi > 2.0, (lo, hi)
    trace = tmp_path / "s.csv"
    smooth = sim(FTL, trace, "--plant", "mujoco", "--swing-profile", "smooth")
    lo, hi = load_share(smooth)
    assert lo > 0.35 and hi < 1.5, (lo, hi)
    f = figures(trace)
    assert f["position_m"] < GOALS["position_m"], f
    assert f["attitude_deg"] < GOALS["attitude_deg"], f
    assert f["slip_m"] < GOALS["slip_m"], f
    assert f["tipped"] == 0
    meta = json.loads((tmp_path / "s.csv.json").read_text())
    assert meta["scenario"]["swing_profile"] == "smooth"


def test_the_kinematic_run_walks_as_far_with_the_smooth_swing(sim_built, tmp_path):
    """Only the feet's path in the air changes: the body's path, the phases and the footholds stay (the same number of
    ticks, the stride over the run within a millimetre)."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    sim(FTL, a)
    sim(FTL, b, "--swing-profile", "smooth")
    la, lb = a.read_text().splitlines(), b.read_text().splitlines()
    assert len(la) == len(lb)
    head = la[0].split(",")
    x, st = head.index("x"), head.index("leg1_state")
    ra, rb = la[-1].split(","), lb[-1].split(",")
    assert abs(float(ra[x]) - float(rb[x])) < 1e-3
    # the sub-phases are the phase's, whatever the path
    assert [r.split(",")[st] for r in la[1:]] == [r.split(",")[st] for r in lb[1:]]


def write(tmp_path, **keys):
    doc = json.loads(FTL.read_text())
    doc.update(keys)
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    return p


def test_a_bad_swing_profile_names_the_field(sim_built, tmp_path):
    r = subprocess.run([str(SIM), str(write(tmp_path, swing_profile="wobbly")), "--quiet"], capture_output=True,
                       text=True, timeout=60)  # fmt: skip
    assert r.returncode == 2
    assert "swing_profile" in r.stderr and '"listing"' in r.stderr and '"smooth"' in r.stderr, r.stderr


def test_the_smooth_swing_is_refused_on_a_terrain(sim_built, tmp_path):
    doc = json.loads((REPO / "scenarios" / "terrain" / "steps_wave.json").read_text())
    doc["swing_profile"] = "smooth"
    p = tmp_path / "t.json"
    p.write_text(json.dumps(doc))
    r = subprocess.run([str(SIM), str(p), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "swing_profile" in r.stderr and "level ground" in r.stderr, r.stderr
    # the command line's override is checked too
    r = subprocess.run(
        [str(SIM), str(REPO / "scenarios" / "terrain" / "steps_wave.json"), "--swing-profile", "smooth", "--quiet"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2 and "level ground" in r.stderr, r.stderr


def test_the_leg_controller_takes_the_option(sim_built):
    exe = SIM.parent / "asv_leg_controller"
    r = subprocess.run([str(exe), "--lcm-url", "memq://", "--leg", "1", "--swing-profile", "wobbly"], capture_output=True, text=True,
                       timeout=30)  # fmt: skip
    assert r.returncode != 0 and "--swing-profile" in r.stderr, r.stderr
    r = subprocess.run([str(exe), "--lcm-url", "memq://", "--leg", "1", "--swing-profile", "smooth", "--terrain"], capture_output=True,
                       text=True, timeout=30)  # fmt: skip
    assert r.returncode == 2 and "level ground" in r.stderr, r.stderr
