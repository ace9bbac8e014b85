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
    assert r["ticks_compared"] > 0.4 * r["ticks_in_run"]  # measured 911 of 2000
    # the sum of the ground forces as a vector: within 5 % in every compared tick (measured 3.1 % at most, 0.75 % on
    # average), and no steady horizontal force left (measured: the horizontal difference 62 N on average)
    assert r["force_error_max"] < 0.05 and r["force_error_mean"] < 0.02
    assert r["horizontal_difference_mean_n"] < 200
    # the vertical sum: within 5 % in every compared tick (measured 1.3 % at most, 0.55 % on average)
    assert r["vertical_error_max"] < 0.05
    # the centre of pressure within 2 cm of our ZMP in 95 % of the ticks (measured: 16 mm; mean 7 mm, largest 31 mm)
    assert r["cop_error_p95_m"] < 0.02 and r["cop_error_mean_m"] < 0.01
    assert r["cop_error_max_m"] < 0.05
    assert not r["plant_tipped"]
