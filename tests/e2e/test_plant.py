"""The physical plant through asv_sim --plant mujoco (docs/dynamics.md): deterministic, an observer (the other
columns as without it), the trace's plant group, and the goals on the two shipped scenarios that meet them (pose
within 2 cm and 1 deg of the supervisor's, no foot in contact sliding more than 5 mm, no tipping; the figures of
every scenario: docs/dynamics.md)."""

import csv
import math
import subprocess
import sys

import pytest
from conftest import REPO, SIM

sys.path.insert(0, str(REPO / "bench"))
from plant_goals import GOALS, figures  # noqa: E402

PLANT_COLUMNS = "plant_x,plant_y,plant_z,plant_roll,plant_pitch,plant_yaw,plant_max_slip,plant_tipped".split(",")


def sim(scenario, trace, *extra, timeout=600):
    r = subprocess.run(
        [str(SIM), str(scenario), "--trace", str(trace), "--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.fixture(scope="module")
def straight(sim_built, tmp_path_factory):
    d = tmp_path_factory.mktemp("plant")
    sc = REPO / "scenarios" / "wave_straight.json"
    a, b, plain = d / "a.csv", d / "b.csv", d / "plain.csv"
    out = sim(sc, a, "--plant", "mujoco")
    sim(sc, b, "--plant", "mujoco")
    sim(sc, plain)
    return a, b, plain, out


def test_deterministic(straight):
    a, b, _, _ = straight
    assert a.read_bytes() == b.read_bytes()


def test_an_observer_and_its_columns(straight):
    a, _, plain, out = straight
    with open(a, newline="") as f:
        rows = list(csv.reader(f))
    with open(plain, newline="") as f:
        base = list(csv.reader(f))
    assert rows[0][-8:] == PLANT_COLUMNS
    assert len(rows) == len(base)
    n = len(base[0])
    assert all(r[:n] == s for r, s in zip(rows, base)), "a column of the base group changed with the plant"
    assert all(len(r) == n + 8 for r in rows)
    assert "physical plant (MuJoCo, 20 steps per tick" in out
    # the true body is not exactly the commanded one (the servos give under load, the contacts are soft)
    z = [float(r[4]) - float(r[n + 2]) for r in rows[1:]]
    assert 1e-4 < max(z) < 0.01, max(z)


def test_goals_wave_straight(straight):
    f = figures(straight[0])
    assert f["rows"] == 2000
    assert f["position_m"] < GOALS["position_m"], f
    assert f["attitude_deg"] < GOALS["attitude_deg"], f
    assert f["slip_m"] < GOALS["slip_m"], f
    assert f["tipped"] == 0


def test_goals_wave_combined(sim_built, tmp_path):
    trace = tmp_path / "combined.csv"
    sim(REPO / "scenarios" / "wave_combined.json", trace, "--plant", "mujoco")
    f = figures(trace)
    assert f["position_m"] < GOALS["position_m"], f
    assert f["attitude_deg"] < GOALS["attitude_deg"], f
    assert f["slip_m"] < GOALS["slip_m"], f
    assert f["tipped"] == 0
    assert f["rows"] == 4000 and math.isfinite(f["position_m"])


def test_a_missing_model_is_named(sim_built, tmp_path):
    r = subprocess.run(
        [str(SIM), str(REPO / "scenarios" / "wave_straight.json"), "--plant", "mujoco", "--plant-model",
         str(tmp_path / "none.xml"), "--quiet"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2
    assert "none.xml" in r.stderr


def test_on_a_slope_the_body_leans_with_it_and_does_not_tip(sim_built, tmp_path):
    """On a 10 deg slope the supervisor leans the body with the support plane (docs/terrain.md), so the plant's tilt is
    measured from the commanded attitude (docs/dynamics.md, PLANT_STATE): MuJoCo's heightfield carries the slope and
    the body stays within a degree of the commanded lean."""
    trace = tmp_path / "slope.csv"
    out = sim(REPO / "tests" / "e2e" / "terrain" / "slope_wave.json", trace, "--plant", "mujoco")
    assert "no tipping" in out
    rows = list(csv.DictReader(open(trace, newline="")))
    f = figures(trace)
    assert f["tipped"] == 0
    # the commanded lean is the slope's 10 deg; the true body's attitude follows it (measured: within 3.23 deg of it
    # over the run, as the body settles from level onto the slope; within 0.045 deg in pitch over the last 10 s)
    assert max(abs(float(r["pitch"])) for r in rows[-1000:]) > math.radians(9.9)
    assert f["attitude_deg"] < 5.0
    late = [abs(float(r["pitch"]) - float(r["plant_pitch"])) for r in rows[-1000:]]
    assert math.degrees(max(late)) < 0.5


TERRAIN_SCENARIOS = sorted((REPO / "scenarios" / "terrain").glob("*.json"))


@pytest.mark.parametrize(
    "scenario",
    [s if s.stem == "steps_wave" else pytest.param(s, marks=pytest.mark.heavy) for s in TERRAIN_SCENARIOS],
    ids=lambda s: s.stem,
)
def test_the_shipped_terrain_scenarios_do_not_tip_the_physical_plant(sim_built, tmp_path, scenario):
    """Every scenarios/terrain/*.json with --plant mujoco on its height field: nothing tips (docs/dynamics.md "On
    terrain"; measured: the largest attitude difference 3.3 deg, on slope_up_ftl while it settles)."""
    trace = tmp_path / "t.csv"
    out = sim(scenario, trace, "--plant", "mujoco")
    assert "no tipping" in out
    assert figures(trace)["tipped"] == 0
