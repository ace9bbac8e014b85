"""A scenario "terrain" (docs/terrain.md) end to end: asv_sim runs it with the true terrain in the vehicle and the
rangefinder and the elevation map in the terrain model; the map is the same on every run and in the lockstep process
set; the walk itself (the trace) is the one on level ground, since the controller is not terrain-aware yet; a bad
terrain is refused with the file, line and field."""

import json
import os
import re
import secrets
import subprocess
from pathlib import Path

import lcm
import pytest
from asv import terrain_tile_t

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
SIM = BUILD / "bin" / "asv_sim"
ASV = REPO / "asv"
HERE = Path(__file__).resolve().parent / "terrain"
ROUGH = HERE / "rough_wave.json"

os.environ["ASV_UP_NO_BUILD"] = "1"


def sim(scenario, tmp, name):
    trace, log = tmp / f"{name}.csv", tmp / f"{name}.lcmlog"
    r = subprocess.run(
        [str(SIM), str(scenario), "--trace", str(trace), "--log", str(log), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, f"asv_sim {scenario.name}: exit {r.returncode}\n{r.stderr}"
    return trace, log, r.stdout


def tiles(log, drop_utime=False):
    """The TERRAIN_TILE events of a log, in order: raw bytes, or (with drop_utime) the decoded fields but utime."""
    out = []
    for e in lcm.EventLog(str(log), "r"):
        if e.channel != "TERRAIN_TILE":
            continue
        if not drop_utime:
            out.append(e.data)
            continue
        m = terrain_tile_t.decode(e.data)
        m.utime = 0
        out.append(m.encode())
    return out


@pytest.fixture(scope="module")
def rough_run(sim_built, tmp_path_factory):
    return sim(ROUGH, tmp_path_factory.mktemp("terrain"), "rough")


def test_terrain_run_scans_maps_and_reports_the_feet_on_the_true_ground(rough_run):
    trace, log, out = rough_run
    # 6 s at dt 0.01: a scan every 20th tick
    m = re.search(r"terrain model: (\d+) scans, (\d+) of (\d+) rays hit, (\d+) map cells known, (\d+) tiles", out)
    assert m, out
    scans, hits, rays, known, published = map(int, m.groups())
    assert scans == 30 and rays == 30 * 81 * 61
    assert hits > 0.99 * rays  # the ground is within 10 m of the aperture nearly everywhere
    assert known > 5000 and published == len(tiles(log))  # measured: 8,895 cells of 0.1 m known after 6 s
    c = re.search(r"terrain contacts: (\d+) leg-ticks in contact, (\d+) more than 1 mm below the ground", out)
    assert c, out
    assert int(c.group(2)) > 0  # the controller puts its feet on z = 0: inside the rough ground in places
    meta = json.loads(Path(f"{trace}.json").read_text())
    assert meta["scenario"]["terrain"]["kind"] == "rough" and meta["scenario"]["terrain"]["seed"] == 4


def test_the_same_scenario_gives_the_same_map(rough_run, tmp_path):
    _, log, _ = rough_run
    _, again, _ = sim(ROUGH, tmp_path, "again")
    first = tiles(log)
    assert first and first == tiles(again)  # byte for byte (utime is the simulated time)


def test_the_walk_is_the_level_walk_until_the_controller_uses_the_map(rough_run, tmp_path):
    trace, _, _ = rough_run
    level, _, _ = sim(HERE / "rough_wave_level.json", tmp_path, "level")
    assert trace.read_bytes() == level.read_bytes()


def test_a_bad_terrain_names_file_line_and_field(sim_built, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(
        '{"gait": "wave", "dt": 0.01, "duration": 1,\n "commands": [{"t": 0, "vx": 0, "vy": 0, "wz": 0}],\n'
        ' "terrain": {"kind": "slope",\n   "pitch": 0.5}}\n'
    )
    r = subprocess.run([str(SIM), str(bad), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert f"{bad}:4: terrain.pitch: 0.5 is out of range" in r.stderr, r.stderr


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")
def test_lockstep_set_equals_asv_sim_on_a_terrain(rough_run, tmp_path):
    trace, log, _ = rough_run
    up_trace, up_log = tmp_path / "up.csv", tmp_path / "up.lcmlog"
    run_id = "t" + secrets.token_hex(3)
    cmd = [str(ASV), "up", "--lockstep", "--scenario", str(ROUGH), "--trace", str(up_trace), "--log", str(up_log)]
    r = subprocess.run(
        cmd + ["--run-id", run_id], capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL
    )
    assert r.returncode == 0, f"./asv up: exit {r.returncode}\n{r.stderr[-4000:]}"
    assert up_trace.read_bytes() == trace.read_bytes()
    assert tiles(up_log, drop_utime=True) == tiles(log, drop_utime=True)
