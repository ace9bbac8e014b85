"""Our dynamics estimate against the MuJoCo plant in steady walking (docs/dynamics.md "Against the MuJoCo plant"):
wave_straight.json through asv_sim --plant mujoco --dynamics, compared tick by tick over the ticks of steady walking
(bench/plant_agreement.py: from 2 s, not within 20 ticks after nor 3 ticks before a change of a sub-phase, of our
support or of MuJoCo's contacts)."""

import json
import sys

from conftest import REPO

sys.path.insert(0, str(REPO / "bench"))
import plant_agreement  # noqa: E402


def test_ground_forces_and_centre_of_pressure_agree_in_steady_walking(sim_built):
    r = plant_agreement.run(str(REPO / "scenarios" / "wave_straight.json"))
    print(json.dumps(r, indent=1))
    assert r["ticks_compared"] > 0.4 * r["ticks_in_run"]  # measured 912 of 2000
    # the vertical sum: within 5 % in every compared tick (measured 1.06 % at most, 0.37 % on average)
    assert r["vertical_error_max"] < 0.05
    # the centre of pressure within 2 cm of our ZMP in 95 % of the ticks (measured: 15 mm; mean 6 mm, largest 35 mm)
    assert r["cop_error_p95_m"] < 0.02 and r["cop_error_mean_m"] < 0.01
    assert r["cop_error_max_m"] < 0.05
    # MuJoCo's feet carry a steady backward force of about 1.4 kN that our model (steady motion: none) does not
    # have: the vector sum differs by about 5.3 % of the weight (docs/dynamics.md, not explained yet)
    assert 1000 < r["horizontal_difference_mean_n"] < 2000
    assert r["force_error_mean"] < 0.06
    assert not r["plant_tipped"]
