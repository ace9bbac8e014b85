"""The terrain and the forces in the display (docs/display.md "Terrain", "Forces") end to end.

asv_sim runs a short wave walk over rough ground with the dynamics estimate; asv_display renders its log with
--scenario (the true terrain drawn as a shaded heightfield) and the overlays, and each frame is checked against the
log's own messages through the frame's camera (--frame-info): the map's unknown cells in their colour where the
TERRAIN_TILEs held up to the frame's tick say so, each leg's latest FOOTHOLD_PROBE marked at its chosen point, the
scan's points, the support plane. A level run renders byte for byte as without --scenario. The live display of a
lockstep process set (./asv up --lockstep --display, in the set's private network namespace) draws the forces from
DYNAMICS: the ZMP's disc where the recorded DYNAMICS of the frame's tick puts it, the force arrows, the load panel.
"""

import json
import os
import subprocess
import sys

import lcm
import numpy as np
import pytest
from asv import dynamics_t, foothold_probe_t, ground_contact_t, leg_state_t, terrain_tile_t
from conftest import BUILD, REPO
from test_display import image, project  # the display tests' image reader and projection
from test_display import render as render_log
from test_terrain import sim as terrain_sim  # asv_sim with --trace and --log

DISPLAY = BUILD / "bin" / "asv_display"
SIM = BUILD / "bin" / "asv_sim"
ASV = REPO / "asv"
W, H = 640, 360
MAP_UNKNOWN = np.array([92, 92, 100])
SCAN = np.array([230, 30, 30])
PROBE_FOUND = np.array([0, 220, 220])
PROBE_NONE = np.array([255, 120, 200])
SUPPORT_PLANE = np.array([70, 40, 200])
ZMP = np.array([230, 0, 200])
FORCE = np.array([255, 140, 0])
GROUND = (np.array([60, 150, 60]), np.array([235, 238, 230]))

ROUGH = {
    "name": "display_rough",
    "description": "wave gait at 0.5 m/s over rough ground with the dynamics estimate (display tests)",
    "gait": "wave",
    "dt": 0.01,
    "duration": 3.0,
    "dynamics": True,
    "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}],
    "terrain": {"kind": "rough", "amplitude": 0.08, "correlation_length": 1.5, "seed": 4},
}
LEVEL = {
    "name": "display_level",
    "description": "wave gait at 0.5 m/s on level ground (display tests)",
    "gait": "wave",
    "dt": 0.01,
    "duration": 1.0,
    "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}],
}

os.environ["ASV_UP_NO_BUILD"] = "1"


def run_sim(scenario, d):
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{scenario['name']}.json"
    path.write_text(json.dumps(scenario))
    _, log, _ = terrain_sim(path, d, "run")  # asv_sim with --trace and --log (test_terrain.py)
    return path, log


def render(log, out, *extra, fps=10, view="top"):
    """Renders LOG at 640x360 into OUT (test_display.py's renderer) and returns the frames' info lines."""
    return render_log(log, out, view, fps, extra=extra)


def pixel(img, info, p):
    x, y = project(info, p)
    xi, yi = int(x), int(y)
    if not (2 <= xi < W - 2 and 2 <= yi < H - 2):
        return None
    return img[yi, xi]


def close(px, c, tol=6):
    return px is not None and bool(np.all(np.abs(px - c) <= tol))


def count(img, c, tol=6):
    return int(np.all(np.abs(img - c) <= tol, axis=2).sum())


def messages(log, channel, kind):
    return [kind.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == channel]


@pytest.fixture(scope="module")
def rough(tmp_path_factory):
    for b in (DISPLAY, SIM):
        if not b.exists():
            pytest.fail(f"{b} is missing: run ./asv build")
    d = tmp_path_factory.mktemp("display_terrain")
    scenario, log = run_sim(ROUGH, d)
    return d, scenario, log


@pytest.fixture(scope="module")
def overlays(rough):
    """The rough run rendered with every terrain overlay, and without --scenario (the board)."""
    d, scenario, log = rough
    common = ["--no-panels", "--no-shadows"]
    board = render(log, d / "board", *common)
    with_map = render(log, d / "map", *common, "--scenario", str(scenario), "--map", "height")
    marks = render(log, d / "marks", *common, "--scenario", str(scenario), "--probes", "--scan", "--support-plane")
    return d, board, with_map, marks


def test_a_level_run_renders_as_before_with_its_scenario(tmp_path):
    scenario, log = run_sim(LEVEL, tmp_path)
    a = render(log, tmp_path / "a", fps=5, view="chase")
    b = render(log, tmp_path / "b", "--scenario", str(scenario), "--map", "height", "--probes", fps=5, view="chase")
    assert len(a) == len(b) == 5
    for fa in a:
        i = fa["frame"]
        assert (tmp_path / "a" / f"frame_{i:06d}.png").read_bytes() == (
            tmp_path / "b" / f"frame_{i:06d}.png"
        ).read_bytes()


def test_the_true_terrain_is_a_shaded_heightfield(overlays):
    d, board, with_map, _ = overlays
    # the map run without the map's cells: compare the ground's pixels of the first frame (no tile yet at tick 10)
    # with the board's: level faces at 0.85 of the board's colour, the rough ground's slopes lighter and darker
    f = with_map[0]
    assert f["tick"] == 10
    b, t = image(d / "board", f["frame"]), image(d / "map", f["frame"])
    ground = np.zeros(b.shape[:2], bool)
    for c in GROUND:
        ground |= np.all(np.abs(b - c) <= 3, axis=2)
    assert ground.sum() > 0.3 * W * H
    ratio = (t[ground] @ [0.299, 0.587, 0.114]) / (b[ground] @ [0.299, 0.587, 0.114])
    lo, med, hi = np.percentile(ratio, [5, 50, 95])
    assert 0.80 < med < 0.90, (lo, med, hi)
    assert hi - lo > 0.04, (lo, med, hi)  # shaded by the slope: not one factor everywhere
    assert not np.array_equal(b, t)


def held_tiles(tiles, tick):
    """The tiles the legs hold at `tick`: the latest of each index published before it (scans up to tick - 1)."""
    held = {}
    for m in tiles:
        if m.tick < tick:
            held[(m.tile_x, m.tile_y)] = m
    return held


def test_the_map_overlay_shows_the_tiles_as_the_legs_hold_them(rough, overlays):
    _, _, log = rough
    d, board, with_map, _ = overlays
    tiles = messages(log, "TERRAIN_TILE", terrain_tile_t)
    assert tiles
    known_ok = known_n = unknown_ok = unknown_n = 0
    for f in with_map[2::4]:
        img, plain = image(d / "map", f["frame"]), image(d / "board", f["frame"])
        held = held_tiles(tiles, f["tick"])
        bx = f["eye"][0]  # top view: the eye above the body
        for m in held.values():
            for iy in range(2, 32, 5):
                for ix in range(2, 32, 5):
                    x, y = m.origin[0] + (ix + 0.5) * m.cell_size, m.origin[1] + (iy + 0.5) * m.cell_size
                    if abs(x - bx) < 3.2 and abs(y) < 2.2:  # under the vehicle
                        continue
                    h = m.height[iy][ix]
                    known = m.hits[iy][ix] > 0
                    px = pixel(img, f, (x, y, h + 0.03 if known else 0.0))
                    under = pixel(plain, f, (x, y, 0.0))
                    if px is None or under is None:
                        continue
                    if known:
                        known_n += 1
                        known_ok += not close(px, MAP_UNKNOWN) and not close(px, under, 3)
                    else:
                        unknown_n += 1
                        unknown_ok += close(px, MAP_UNKNOWN, 3)
    assert known_n > 200 and unknown_n > 100, (known_n, unknown_n)
    assert known_ok >= 0.95 * known_n, (known_ok, known_n)
    assert unknown_ok >= 0.9 * unknown_n, (unknown_ok, unknown_n)
    # without --map no cell is drawn
    assert all(count(image(d / "board", f["frame"]), MAP_UNKNOWN, 2) == 0 for f in board[::5])


def test_the_probes_are_marked_where_they_chose(rough, overlays):
    _, _, log = rough
    d, _, _, marks = overlays
    probes = messages(log, "FOOTHOLD_PROBE", foothold_probe_t)
    assert probes
    ok = n = 0
    for f in marks:
        latest = {}
        for p in probes:
            if p.tick <= f["tick"]:
                latest[p.leg] = p
        img = image(d / "marks", f["frame"])
        for p in latest.values():
            px = pixel(img, f, (p.chosen[0], p.chosen[1], p.chosen[2] + 0.03))
            if px is None:
                continue
            n += 1
            ok += close(px, PROBE_FOUND if p.found else PROBE_NONE, 8)
    assert n >= 30, n
    assert ok >= 0.85 * n, (ok, n)
    first = min(p.tick for p in probes)
    before = [f for f in marks if f["tick"] < first]
    for f in before:
        img = image(d / "marks", f["frame"])
        assert count(img, PROBE_FOUND, 8) == 0 and count(img, PROBE_NONE, 8) == 0


def test_the_scan_and_the_support_plane_are_drawn(overlays):
    d, board, _, marks = overlays
    for f in marks:
        img = image(d / "marks", f["frame"])
        assert count(img, SUPPORT_PLANE, 4) > 100, f["tick"]
        scan = count(img, SCAN, 10)
        if f["tick"] >= 20:  # the first scan at tick 20 (every 0.2 s)
            assert scan > 500, (f["tick"], scan)
        else:
            assert scan == 0, (f["tick"], scan)
    assert all(count(image(d / "board", f["frame"]), SCAN, 10) == 0 for f in board)


def test_the_overlays_need_their_inputs(rough, tmp_path):
    _, scenario, log = rough
    r = subprocess.run(
        [str(DISPLAY), "--from-log", str(log), "--scan", "--png-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "--scan needs --scenario" in r.stderr
    r = subprocess.run(
        [str(DISPLAY), "--from-log", str(log), "--map", "colour", "--png-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "off, height or sigma" in r.stderr
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**ROUGH, "terrain": {"kind": "slope", "pitch": 0.5}}))
    r = subprocess.run(
        [str(DISPLAY), "--from-log", str(log), "--scenario", str(bad), "--png-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "terrain.pitch" in r.stderr and "bad.json" in r.stderr


def test_live_forces_in_a_lockstep_set(tmp_path):
    """The live display (./asv up --lockstep --display, in the set's network namespace) draws DYNAMICS' forces."""
    scenario = tmp_path / "dyn.json"
    scenario.write_text(json.dumps({**LEVEL, "name": "display_dyn", "duration": 1.5, "dynamics": True}))
    frames, log = tmp_path / "frames", tmp_path / "up.lcmlog"
    frames.mkdir()
    info = frames / "frames.jsonl"
    extra = f"--png-dir {frames} --frame-info {info} --size {W}x{H} --no-shadows --fps 10"
    cmd = [str(ASV), "up", "--lockstep", "--display", f"--display-arg={extra}", "--scenario", str(scenario)]
    cmd += ["--log", str(log)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, f"./asv up: exit {r.returncode}\n{r.stderr[-4000:]}"
    dyn = {m.tick: m for m in messages(log, "DYNAMICS", dynamics_t)}
    infos = [json.loads(line) for line in info.read_text().splitlines()]
    assert len(infos) == 15, len(infos)  # lockstep: every frame of the 1.5 s at 10 fps
    zmp_ok = 0
    for f in infos:
        img = image(frames, f["frame"])
        m = dyn[f["tick"]]
        # the ZMP's disc (9 cm) at the recorded ZMP of the frame's own tick, drawn over the vehicle
        near = False
        x, y = project(f, (m.zmp[0], m.zmp[1], 0.014))
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                near |= close(img[int(y) + dy, int(x) + dx], ZMP, 20)
        zmp_ok += near
        assert count(img, FORCE, 25) > 40, f["tick"]  # the arrows and the load panel's bars
    assert zmp_ok >= 14, zmp_ok


HEIGHTS = BUILD / "bin" / "asv_terrain_heights"


def plot(trace, png, *extra):
    r = subprocess.run(
        [sys.executable, "-m", "asvctl.plot_trace", str(trace), str(png), *extra],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return png.read_bytes()


def test_the_plots_heights_are_the_plants_ground(rough):
    """asv_terrain_heights (the plot's contours) gives the true ground the vehicle stood the feet on (GROUND_CONTACT)."""
    d, _, log = rough
    contacts = messages(log, "GROUND_CONTACT", ground_contact_t)[::37]
    feet = {}  # (tick, leg index) -> the leg's foot point (LEG_STATE_n of that tick: where the vehicle put it)
    for i in (0, 3):
        for m in messages(log, f"LEG_STATE_{i + 1}", leg_state_t):
            feet[(m.tick, i)] = m.foot_earth
    assert len(contacts) >= 8
    for c in contacts:
        for leg in (0, 3):
            x, y = feet[(c.tick, leg)][0], feet[(c.tick, leg)][1]
            cmd = [str(HEIGHTS), "--metadata", str(d / "run.csv.json"), "--step", "1"]
            cmd += ["--x0", repr(x), "--x1", repr(x), "--y0", repr(y), "--y1", repr(y)]
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
            assert r.returncode == 0, r.stderr
            lines = r.stdout.splitlines()
            assert lines[0] == "kind rough" and lines[1].startswith("grid 1 1 ")
            assert abs(float(lines[2]) - c.ground_height[leg]) < 1e-6, (c.tick, leg)


def test_the_plot_shows_the_terrain_and_a_level_run_is_plotted_as_before(rough, tmp_path):
    d, _, _ = rough
    with_terrain = plot(d / "run.csv", tmp_path / "rough.png")
    assert with_terrain != plot(d / "run.csv", tmp_path / "rough_plain.png", "--no-terrain")
    _, _ = run_sim(LEVEL, tmp_path / "level")
    trace = tmp_path / "level" / "run.csv"
    assert plot(trace, tmp_path / "a.png") == plot(trace, tmp_path / "b.png", "--no-terrain")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "run.csv").write_bytes((d / "run.csv").read_bytes())
    meta = json.loads((d / "run.csv.json").read_text())
    meta["scenario"]["terrain"]["amplitude"] = 5.0  # out of range: refused, naming the metadata and the field
    (bad / "run.csv.json").write_text(json.dumps(meta))
    r = subprocess.run(
        [sys.executable, "-m", "asvctl.plot_trace", str(bad / "run.csv"), str(bad / "x.png")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "run.csv.json" in r.stderr and "amplitude" in r.stderr, r.stderr
