"""The fault matrix with the physical plant (./asv reliability --plant mujoco; docs/reliability.md "The physical
plant"): one of its runs, leg 3 killed in the middle of its support phase in the wave gait, measured by
asvctl.reliability.plant from the log's PLANT_STATE."""

import json
import subprocess

import pytest
from asvctl.reliability import matrix, plant
from conftest import SIM


@pytest.fixture(scope="module")
def kill_in_support(sim_built, tmp_path_factory):
    d = tmp_path_factory.mktemp("reliability_plant")
    base = matrix.base_scenario("wave", matrix.PHASE_FROM_S + 8.0, name="base")
    bp, tr = d / "base.json", d / "base.csv"
    bp.write_text(json.dumps(base))
    r = subprocess.run([str(SIM), str(bp), "--trace", str(tr), "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    t = matrix.injection_times(matrix.read_states(tr), 3, "support")[0][0]
    sc = matrix.fault_scenario("wave", "kill", 3, t, name="kill3", after_s=4.0)
    sp, log = d / "kill3.json", d / "kill3.lcmlog"
    sp.write_text(json.dumps(sc))
    r = subprocess.run(
        [str(SIM), str(sp), "--plant", "mujoco", "--log", str(log), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode in (0, 1), r.stderr
    return plant.run_figures(log, 3, t)


def test_the_held_foot_slides_but_less_than_the_kinematic_drag(kill_in_support):
    f = kill_in_support
    assert f["detected_tick"] is not None
    # the locked leg conflicts with the moving body: its foot slides most, by centimetres ...
    assert f["slider"] == 3, f
    assert 0.005 < f["held_slip_m"] < 0.1, f
    assert f["held_slip_m"] > 2.0 * f["other_slip_m"], f
    # ... but far less than the kinematic plant drags it (the whole stopping distance, 0.13 m): in the physical
    # plant the locked leg's servos give at their force limits and the body is held back; the foot's travel on the
    # ground, the servos' give and the body's drift from the supervisor's pose together take up the stopping distance
    assert f["kinematic_drag_m"] > 0.1, f
    assert f["held_slip_m"] < 0.5 * f["kinematic_drag_m"], f
    assert f["held_contact_share"] > 0.8 and f["held_max_fz_n"] > 5000.0, f  # it stays on the ground, loaded
    assert f["held_give_m"] > 0.03, f
    taken = f["held_travel_m"] + f["held_give_m"] + f["drift_m"]
    assert 0.7 * f["kinematic_drag_m"] < taken < 1.2 * f["kinematic_drag_m"], (taken, f)
    # while the other feet are placed the body stays level: nothing tips
    assert not f["tipped"] and f["tilt_deg"] < 1.0, f


def test_the_section_names_each_figure(kill_in_support):
    f = dict(kill_in_support, gait="wave", kind="kill", leg=3, phase="support", t=0.0)
    base = {g: dict(kill_in_support, slider=1, slider_slip_m=0.001) for g in matrix.GAITS}
    lines = plant.section({"runs": [f], "baseline": base, "legs": [3]}, "./asv reliability --plant mujoco", "today")
    assert lines[0] == plant.HEADING
    row = next(x for x in lines if x.startswith("| kill, restart after 4 s | wave, support"))
    assert f"| {f['held_slip_m']:.4f} |" in row and "| 1 of 1 |" in row


def test_the_section_survives_a_full_report(kill_in_support, tmp_path):
    f = dict(kill_in_support, gait="ftl", kind="garble", leg=3, phase="support", t=0.0)
    base = {g: dict(kill_in_support, slider=2, slider_slip_m=0.002) for g in matrix.GAITS}
    data = {"runs": [f], "baseline": base, "legs": [3]}
    p = tmp_path / "plant.json"
    plant.persist(data, "./asv reliability --plant mujoco", "today", path=p)
    assert plant.persisted_section(p)[1:] == plant.section(data, "./asv reliability --plant mujoco", "today")
    assert plant.persisted_section(tmp_path / "none.json") == []
