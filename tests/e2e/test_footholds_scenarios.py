"""The shipped terrain scenarios (scenarios/terrain/, docs/scenarios.md "Terrain scenarios"): a 10 deg slope walked
up and across in both gaits, five 0.2 m steps in both gaits, a rough course in both gaits. Each is walked to its end
with every supporting foot on the true terrain (within 5 mm), slip at most 5 mm (the plant's horizontal motion of a
foot in contact from its touchdown point), the static and the energy stability margins above 0, no touchdown fault,
and in FTL no probe but the front legs' and no follower search failure (asvctl.terrain_goals)."""

import concurrent.futures
import json
import math
import subprocess

import pytest
from asvctl import terrain_goals
from conftest import REPO, SIM

TERRAIN = sorted((REPO / "scenarios" / "terrain").glob("*.json"))
H0 = 1.60  # the body's altitude along the support plane's normal [m] (docs/terrain.md)


def _run(sc, d):
    trace = d / f"{sc.stem}.csv"
    r = subprocess.run(
        [str(SIM), str(sc), "--trace", str(trace), "--quiet"], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, f"{sc.name}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    meta = json.loads(trace.with_name(trace.name + ".json").read_text())
    lines = trace.read_text().splitlines()
    final = dict(zip(lines[0].split(","), lines[-1].split(","), strict=True))
    return json.loads(sc.read_text()), meta, final, r.stdout


@pytest.fixture(scope="module")
def runs(sim_built, tmp_path_factory):
    """Every terrain scenario once, two at a time (each about 1.5 s): stem -> (scenario, metadata, last row, stdout)."""
    d = tmp_path_factory.mktemp("terrain_scenarios")
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        done = {sc.stem: pool.submit(_run, sc, d) for sc in TERRAIN}
    return {stem: f.result() for stem, f in done.items()}


def test_the_shipped_terrain_scenarios_are_the_slopes_steps_and_rough_course_in_both_gaits():
    stems = sorted(p.stem for p in TERRAIN)
    assert stems == sorted(f"{c}_{g}" for c in ("slope_up", "slope_across", "steps", "rough") for g in ("wave", "ftl"))
    for p in TERRAIN:
        sc = json.loads(p.read_text())
        assert sc["gait"] in p.stem and "terrain" in sc and sc["duration"] == 20.0
        t = sc["terrain"]
        if p.stem.startswith("slope_up"):
            assert t == {"kind": "slope", "pitch": math.radians(10), "roll": 0}
        if p.stem.startswith("slope_across"):
            assert t == {"kind": "slope", "pitch": 0, "roll": math.radians(10)}
        if p.stem.startswith("steps"):
            assert t["kind"] == "steps" and t["height"] == 0.2


@pytest.mark.parametrize("stem", [p.stem for p in TERRAIN])
def test_terrain_scenario_meets_its_goals(runs, stem):
    sc, meta, final, stdout = runs[stem]
    goals = terrain_goals.check(meta)
    assert terrain_goals.met(goals), (stem, terrain_goals.line(meta))
    f = meta["vehicle"]["footholds"]
    # the numbers behind the goals (measured: supporting feet within 2e-15 m of the true ground, slip 7e-15 m,
    # static margin 0.16 to 0.18 m, energy margin 0.008 to 0.010 m)
    assert f["max_support_clearance_m"] <= 0.005 and f["support_leg_ticks"] == 6000
    assert meta["vehicle"]["max_slip_m"] <= 0.005
    assert meta["summary"]["min_stability_margin_m"] > 0.1
    assert f["min_energy_margin_m"] > 0.005
    assert sum(f["touchdown_faults"]) == 0 and sum(f["touchdowns"]) >= 40
    assert meta["summary"]["unstable_ticks"] == 0
    # walked the course: 20 s at 0.5 m/s from rest (measured 9.4 to 9.9 m)
    assert meta["summary"]["distance_m"] > 9.0
    if sc["gait"] == "ftl":
        assert f["probes"][2:] == [0, 0, 0, 0] and min(f["probes"][:2]) >= 8
        assert sum(f["search_failures"]) == 0 and sum(f["follower_touchdowns"]) >= 28
    else:
        assert min(f["probes"]) >= 7  # every leg searches every step
    assert "goals met" in terrain_goals.line(meta)


@pytest.mark.parametrize("stem", ["slope_up_wave", "slope_up_ftl", "slope_across_wave", "slope_across_ftl"])
def test_on_the_slopes_the_body_ends_parallel_to_the_ground_at_h0_along_its_normal(runs, stem):
    sc, meta, final, _ = runs[stem]
    t = sc["terrain"]
    x, y, z = float(final["x"]), float(final["y"]), float(final["z"])
    ground = math.tan(t["pitch"]) * x + math.tan(t["roll"]) * y
    # H0 along the plane's normal is H0 / cos(slope) vertically (the CG above the ground under it)
    assert z - ground == pytest.approx(H0 / math.cos(math.radians(10)), abs=0.01)
    # the body's attitude is the plane's (the listing's angles: pitch positive nose down; measured 1e-5 rad)
    tilt = math.hypot(float(final["roll"]), float(final["pitch"]))
    assert tilt == pytest.approx(math.radians(10), abs=math.radians(0.5))


def test_up_the_steps_the_body_climbs_the_treads(runs):
    for stem in ("steps_wave", "steps_ftl"):
        sc, meta, final, _ = runs[stem]
        t = sc["terrain"]
        x = float(final["x"])
        risers_behind = sum(1 for k in range(t["count"]) if t["start"] + k * t["spacing"] <= x)
        # the body has walked past risers it climbed: its height above the lowest ground grows with them
        assert risers_behind >= 4, (stem, x)
        assert float(final["z"]) > H0 + 0.5 * t["height"] * risers_behind
