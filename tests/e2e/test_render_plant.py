"""Rendering a run of the physical plant (docs/display.md "The physical plant: the true pose"): asv_display
--from-log draws the vehicle at PLANT_STATE's true pose of each frame's own tick, the feet at the plant's foot
points in the colour of their contact, and --commanded-pose draws it as without the plant."""

import json
import subprocess

import lcm
import numpy as np
import pytest
from asv import body_state_t, plant_state_t
from conftest import BUILD, SIM
from PIL import Image

DISPLAY = BUILD / "bin" / "asv_display"
SUPPORT, AIR = np.array([200, 20, 40]), np.array([40, 120, 255])
W, H = 480, 270


@pytest.fixture(scope="module")
def plant_log(sim_built, tmp_path_factory):
    if not DISPLAY.exists():
        pytest.fail(f"{DISPLAY} is missing: run ./asv build (or ./asv test, which builds first)")
    d = tmp_path_factory.mktemp("render_plant")
    sc = d / "short.json"
    sc.write_text(
        json.dumps({"gait": "wave", "dt": 0.01, "duration": 2.0, "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]})
    )
    log = d / "run.lcmlog"
    r = subprocess.run(
        [str(SIM), str(sc), "--plant", "mujoco", "--log", str(log), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    plant, body = {}, {}
    ev_log = lcm.EventLog(str(log), "r")
    for ev in ev_log:
        if ev.channel == "PLANT_STATE":
            m = plant_state_t.decode(ev.data)
            plant[m.tick] = m
        elif ev.channel == "BODY_STATE":
            m = body_state_t.decode(ev.data)
            body[m.tick] = m
    ev_log.close()
    return d, log, plant, body


def render(log, out, *extra):
    out.mkdir(parents=True, exist_ok=True)
    info = out / "frames.jsonl"
    cmd = [str(DISPLAY), "--from-log", str(log), "--size", f"{W}x{H}", "--view", "side", "--fps", "10"]
    cmd += ["--png-dir", str(out), "--frame-info", str(info), "--no-panels", "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return [json.loads(x) for x in info.read_text().splitlines()]


def project(info, p):
    m = np.array(info["view_projection"]).reshape(4, 4, order="F")
    c = m @ np.array([p[0], p[1], p[2], 1.0])
    return (c[0] / c[3] + 1) * 0.5 * info["width"], (1 - c[1] / c[3]) * 0.5 * info["height"]


def near(pixels, colour):
    return np.all(np.abs(pixels - colour) <= 16, axis=1)


def test_each_frame_is_drawn_at_its_ticks_true_pose(plant_log):
    d, log, plant, body = plant_log
    frames = render(log, d / "true")
    assert len(frames) == 20
    for f in frames:
        p, b = plant[f["tick"]], body[f["tick"]]
        assert f["plant_tick"] == f["tick"]
        assert f["plant_position"] == list(p.position) and f["plant_euler"] == list(p.euler)
        assert f["body_position"] == list(b.position)  # the ghost: the supervisor's pose
    # the true body is not exactly the commanded one (the servos give under load)
    assert max(abs(f["plant_position"][2] - f["body_position"][2]) for f in frames) > 1e-4


def test_the_feet_stand_at_the_plants_foot_points_in_their_contact_colour(plant_log):
    d, log, plant, _ = plant_log
    out = d / "feet"
    frames = render(log, out, "--no-shadows")
    checked = 0
    for f in frames[::4]:
        img = np.asarray(Image.open(out / f"frame_{f['frame']:06d}.png").convert("RGB")).astype(int)
        p = plant[f["tick"]]
        for leg in (2, 4, 6):  # the side view looks from the right: the right legs' pads are in front
            x, y = project(f, p.foot_earth[leg - 1])
            want, other = (SUPPORT, AIR) if p.contact[leg - 1] else (AIR, SUPPORT)
            # just above the foot point, inside the pad (the ghost's outline may cross a pixel of it)
            patch = img[int(y) - 3 : int(y), int(x) - 2 : int(x) + 3].reshape(-1, 3)
            assert near(patch, want).sum() >= 3 and not near(patch, other).any(), (f["tick"], leg, patch, want)
            checked += 1
    assert checked == 15


def test_commanded_pose_draws_as_without_the_plant(plant_log):
    d, log, _, _ = plant_log
    frames = render(log, d / "commanded", "--commanded-pose")
    assert frames and all("plant_position" not in f for f in frames)
