"""A scenario "terrain" (docs/terrain.md) end to end: asv_sim runs it with the true terrain in the vehicle and the
rangefinder and the elevation map in the terrain model; the legs search their footholds on the map and touch down by
the plant's contact, so every supporting foot stands on the true ground; the map and the walk are the same on every
run and in the lockstep process set; without the key the walk is the level one; a bad terrain is refused with the
file, line and field."""

import hashlib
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
# the trace of rough_wave_level.json as the listing's controller wrote it before the terrain-aware one (the same digest
# since: with no "terrain" key no terrain code runs; regenerate only with a deliberate change of the level walk)
LEVEL_SHA256 = "e82af9228d8f9d329093e49f4704526296e194dfd8801adc7b0c88fd02db4aff"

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
    # a foot is inside the ground at most in the tick its contact is found in (its placement's last increment)
    assert int(c.group(2)) < 0.01 * int(c.group(1))
    meta = json.loads(Path(f"{trace}.json").read_text())
    assert meta["scenario"]["terrain"]["kind"] == "rough" and meta["scenario"]["terrain"]["seed"] == 4
    f = meta["vehicle"]["footholds"]  # the legs' probes and touchdowns (docs/terrain.md "The controller on terrain")
    assert all(n >= 1 for n in f["probes"])  # every wave leg searches each step
    assert all(n >= 1 for n in f["touchdowns"]) and f["touchdown_faults"] == [0] * 6
    assert f["max_support_clearance_m"] < 0.005 and f["support_leg_ticks"] > 1000
    assert re.search(r"footholds \(legs 1..6\): probes \d+ \d+ \d+ \d+ \d+ \d+", out), out


def test_the_same_scenario_gives_the_same_map(rough_run, tmp_path):
    _, log, _ = rough_run
    _, again, _ = sim(ROUGH, tmp_path, "again")
    first = tiles(log)
    assert first and first == tiles(again)  # byte for byte (utime is the simulated time)


def test_the_walk_follows_the_terrain_and_without_the_key_stays_the_level_walk(rough_run, tmp_path):
    trace, _, _ = rough_run
    level, _, _ = sim(HERE / "rough_wave_level.json", tmp_path, "level")
    assert trace.read_bytes() != level.read_bytes()  # the body and the feet follow the rough ground
    # without the key the listing's walk: the golden level trace of this scenario (its digest, fixed before the
    # terrain-aware controller)
    rows = level.read_text().splitlines()
    assert len(rows) == 601 and hashlib.sha256(level.read_bytes()).hexdigest() == LEVEL_SHA256


def test_a_bad_terrain_names_file_line_and_field(sim_built, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(
        '{"gait": "wave", "dt": 0.01, "duration": 1,\n "commands": [{"t": 0, "vx": 0, "vy": 0, "wz": 0}],\n'
        ' "terrain": {"kind": "slope",\n   "pitch": 0.5}}\n'
    )
    r = subprocess.run([str(SIM), str(bad), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert f"{bad}:4: terrain.pitch: 0.5 is out of range" in r.stderr, r.stderr


def test_follow_the_leader_probes_only_with_the_front_legs_on_the_steps(sim_built, tmp_path):
    trace, _, out = sim(HERE / "steps_ftl.json", tmp_path, "steps")
    f = json.loads(Path(f"{trace}.json").read_text())["vehicle"]["footholds"]
    assert f["probes"][0] > 5 and f["probes"][1] > 5 and f["probes"][2:] == [0, 0, 0, 0]
    assert all(n > 5 for n in f["touchdowns"]) and f["touchdown_faults"] == [0] * 6
    assert f["max_support_clearance_m"] < 0.005  # measured 1.6e-15 m: on the treads, none on a riser
    m = re.search(r"stability margin: min ([-0-9.]+) m", out)
    assert m and float(m.group(1)) > 0.1, out  # measured 0.180 m
    assert f["min_energy_margin_m"] > 0.005  # measured 0.010 m (0.3 kJ)
    assert re.search(r"energy stability margin: min [0-9.]+ m \([0-9.]+ kJ\)", out), out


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


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")
def test_lockstep_set_equals_asv_sim_in_follow_the_leader_on_the_steps(sim_built, tmp_path):
    # the front legs' probes on the map and every touchdown by the vehicle's contact, in separate processes
    trace, log, _ = sim(HERE / "steps_ftl.json", tmp_path, "sim")
    up_trace, up_log = tmp_path / "up.csv", tmp_path / "up.lcmlog"
    run_id = "t" + secrets.token_hex(3)
    cmd = [str(ASV), "up", "--lockstep", "--scenario", str(HERE / "steps_ftl.json"), "--trace", str(up_trace)]
    r = subprocess.run(
        cmd + ["--log", str(up_log), "--run-id", run_id],
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )
    assert r.returncode == 0, f"./asv up: exit {r.returncode}\n{r.stderr[-4000:]}"
    assert up_trace.read_bytes() == trace.read_bytes()

    def probes(path):
        out = []
        for e in lcm.EventLog(str(path), "r"):
            if e.channel in ("FOOTHOLD_PROBE", "TOUCHDOWN"):
                out.append((e.channel, e.data[:8] + e.data[16:]))  # the fingerprint, then all but utime
        return out

    # the same messages (the legs are separate processes: their order within a tick is the network's)
    first = sorted(probes(log))
    assert first and sorted(probes(up_log)) == first
