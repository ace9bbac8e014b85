"""The display (asv_display, ./asv render): frames checked against the trace of the same run.

Runs asv_sim on a scenario that triggers DECELERATION and OUTSIDE CWV (asvctl.regen_golden's
DECEL_SCENARIO), renders its log with asv_display --from-log --frame-info, and checks the frames with
the camera model of each frame (view_projection, column-major) against the trace: foot colours
(support / air), supporting feet on the ground, the body moving as the trace says, the warning boxes
exactly at the flagged ticks; golden images; ./asv render to MP4 (ffprobe); bad input (exit 2).
"""

import json
import os
import shutil
import subprocess

import numpy as np
import pytest
from asvctl import regen_golden
from conftest import BUILD, REPO
from PIL import Image

DISPLAY = BUILD / "bin" / "asv_display"
SUPPORT = np.array([200, 20, 40])
AIR = np.array([40, 120, 255])
W, H = 640, 360


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    if not DISPLAY.exists():
        pytest.fail(f"{DISPLAY} is missing: run ./asv build (or ./asv test, which builds first)")
    return tmp_path_factory.mktemp("display")


@pytest.fixture(scope="module")
def decel(work):
    log, trace = regen_golden.make_log(BUILD, "decel", work)
    rows = {}
    import csv

    with open(trace) as f:
        for r in csv.DictReader(f):
            rows[int(r["tick"])] = r
    return log, rows


def render(log, out, view, fps, size=f"{W}x{H}", extra=()):
    out.mkdir(parents=True, exist_ok=True)
    info = out / "frames.jsonl"
    cmd = [
        str(DISPLAY),
        "--from-log",
        str(log),
        "--size",
        size,
        "--view",
        view,
        "--fps",
        str(fps),
        "--png-dir",
        str(out),
        "--frame-info",
        str(info),
        "--quiet",
        "--png-compression",
        "1",
        *extra,
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return [json.loads(l) for l in info.read_text().splitlines()]


def image(d, i):
    return np.asarray(Image.open(d / f"frame_{i:06d}.png").convert("RGB")).astype(int)


def project(info, p):
    m = np.array(info["view_projection"]).reshape(4, 4, order="F")
    c = m @ np.array([p[0], p[1], p[2], 1.0])
    return (c[0] / c[3] + 1) * 0.5 * info["width"], (1 - c[1] / c[3]) * 0.5 * info["height"]


def close(px, c, tol=16):
    return bool(np.all(np.abs(px - c) <= tol))


@pytest.fixture(scope="module")
def chase(decel, work):
    log, rows = decel
    d = work / "chase"
    return d, render(log, d, "chase", 10), rows


@pytest.fixture(scope="module")
def side(decel, work):
    log, rows = decel
    d = work / "side"
    return d, render(log, d, "side", 5, extra=["--no-panels"]), rows


def check_feet(d, frames, rows, legs):
    checked = 0
    for f in frames:
        img = image(d, f["frame"])
        r = rows[f["tick"]]
        for leg in legs:
            ex, ey, ez = (float(r[f"leg{leg}_e{a}"]) for a in "xyz")
            x, y = project(f, (ex, ey, ez))  # the foot point itself: the pad's bottom centre
            xi, yi = int(x), int(y)
            supporting = int(float(r[f"leg{leg}_state"])) == 0
            want, other = (SUPPORT, AIR) if supporting else (AIR, SUPPORT)
            px = img[yi, xi]
            assert close(px, want), f"frame {f['frame']} tick {f['tick']} leg {leg}: {px} at {xi},{yi}, want {want}"
            assert not close(px, other)
            if supporting:
                # the pad stands on the ground: going down the image column from the foot point, the
                # pad ends where its rim nearest the camera touches z = 0 (within 2 px), ground follows
                e = np.array(f["eye"][:2]) - (ex, ey)
                u = e / np.linalg.norm(e) * f["foot_pad_radius"]
                fx, _ = project(f, (ex, ey, 0.0))
                _, fy = project(f, (ex + u[0], ey + u[1], 0.0))
                assert abs(ez) < 1e-6
                col = img[:, int(fx)]
                yb = int(fy)
                while yb < H - 1 and close(col[yb], want):
                    yb += 1
                assert abs(yb - fy) <= 2, f"leg {leg}: pad ends at {yb}, ground point at {fy:.1f}"
                below = col[min(H - 1, yb + 2)]
                assert below[1] >= below[2], f"leg {leg}: below the pad {below} is not ground"
            checked += 1
    return checked


def test_feet_have_their_colour_at_their_trace_position_chase(chase):
    d, frames, rows = chase
    # the left feet (1, 3, 5) face the chase camera (behind, left, above)
    assert check_feet(d, frames[::5], rows, (1, 3, 5)) >= 30


def test_feet_have_their_colour_at_their_trace_position_side(side):
    d, frames, rows = side
    # the side camera looks from the right: feet 2, 4, 6
    assert check_feet(d, frames[::3], rows, (2, 4, 6)) >= 30


def test_body_moves_as_the_trace_says(decel, work):
    log, rows = decel
    d = work / "free"
    frames = render(log, d, "free", 2, extra=["--no-panels", "--free-eye", "-2,12,6", "--free-target", "2.5,0,0.8"])
    ground = (np.array([60, 150, 60]), np.array([235, 238, 230]))
    seen = []
    for f in frames[1::3]:
        r = rows[f["tick"]]
        img = image(d, f["frame"])
        x, y = project(f, (float(r["x"]), float(r["y"]), float(r["z"]) + 0.1))
        px = img[int(y), int(x)]
        assert not any(close(px, g, 30) for g in ground), f"frame {f['frame']}: body pixel {px} is ground"
        seen.append((x, y, f))
    # it walked: the body's image moved, and where it stood at the start there is ground again
    assert abs(seen[-1][0] - seen[0][0]) > 50
    x0, y0 = project(seen[-1][2], (0.5, 0.3, 0.0))  # inside a square, where the body stood
    last = image(d, seen[-1][2]["frame"])
    assert any(close(last[int(y0), int(x0)], g, 40) for g in ground)


@pytest.mark.slow
def test_warnings_appear_exactly_at_the_flagged_ticks(decel, work):
    log, rows = decel
    d = work / "warn"
    frames = render(log, d, "chase", 100, size="320x180")  # fps 100: every tick
    assert len(frames) == 1000
    n_decel = n_cwv = 0
    for f in frames:
        img = image(d, f["frame"])
        r = rows[f["tick"]]
        for key, box, col in (
            ("warn_cwv", f["warn_cwv"], np.array([220, 20, 20])),
            ("warn_decel", f["warn_decel"], np.array([250, 215, 0])),
        ):
            x, y, w, h = box
            region = img[y + 2 : y + h - 2, x + 2 : x + 2 + max(2, w // 20)]  # the left end of the box: no text
            share = np.mean(np.all(np.abs(region - col) <= 6, axis=2))
            flagged = r[key] == "1"
            assert (share > 0.9) == flagged, f"tick {f['tick']} {key}: trace {flagged}, image share {share:.2f}"
            n_cwv += flagged and key == "warn_cwv"
            n_decel += flagged and key == "warn_decel"
    assert n_decel > 50 and n_cwv > 20


def test_golden_images(work):
    frames = regen_golden.render_golden_frames(BUILD, work / "golden")
    for name, png in frames.items():
        gold = REPO / "tests" / "e2e" / "golden" / f"{name}.png"
        assert gold.exists(), f"{gold} missing: run .venv/bin/python -m asvctl.regen_golden"
        a = np.asarray(Image.open(png).convert("RGB")).astype(int)
        b = np.asarray(Image.open(gold).convert("RGB")).astype(int)
        assert a.shape == b.shape
        diff = np.abs(a - b).max(axis=2)
        assert diff.mean() < 3.0 and np.mean(diff > 48) < 0.01, (
            f"{name}: differs from {gold.name} (mean {diff.mean():.2f}, {100 * np.mean(diff > 48):.2f}% of pixels);"
            " if the change is intended, run .venv/bin/python -m asvctl.regen_golden and look at the images"
        )


def test_asv_render_makes_an_mp4(decel, work):
    if not shutil.which("ffprobe"):
        pytest.fail("ffprobe missing (Debian ffmpeg)")
    log, _ = decel
    out = work / "render" / "out.mp4"
    out.parent.mkdir(exist_ok=True)
    env = dict(os.environ)
    r = subprocess.run(
        [
            str(REPO / "asv"),
            "render",
            str(log),
            "--mp4",
            str(out),
            "--fps",
            "12",
            "--size",
            "320x180",
            "--view",
            "side",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert "100%" in r.stderr  # the progress bar
    p = subprocess.run(
        [
            "ffprobe",
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
            "stream=nb_read_frames,width,height,codec_name,pix_fmt:format=duration",
            "-of",
            "json",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    j = json.loads(p.stdout)
    s = j["streams"][0]
    assert (s["codec_name"], s["pix_fmt"], s["width"], s["height"]) == ("h264", "yuv420p", 320, 180)
    assert int(s["nb_read_frames"]) == 120  # 10 s at 12 fps
    assert abs(float(j["format"]["duration"]) - 10.0) < 0.1


@pytest.mark.parametrize("case", ["unwritable", "view", "not_lcm", "missing"])
def test_bad_input_exits_2_naming_the_culprit(decel, work, case):
    log, _ = decel
    junk = work / "not_a_log.lcmlog"
    junk.write_bytes(b"this is not an LCM log\n" * 100)
    args, culprit = {
        "unwritable": (["--from-log", str(log), "--mp4", "/nonexistent-dir/out.mp4"], "/nonexistent-dir/out.mp4"),
        "view": (["--from-log", str(log), "--view", "sideways", "--mp4", str(work / "x.mp4")], "sideways"),
        "not_lcm": (["--from-log", str(junk), "--mp4", str(work / "x.mp4")], "not an LCM log"),
        "missing": (["--from-log", str(work / "nope.lcmlog")], "nope.lcmlog"),
    }[case]
    r = subprocess.run([str(DISPLAY), *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert culprit in r.stderr
    if case == "view":
        r = subprocess.run(
            [str(REPO / "asv"), "render", str(log), "--mp4", str(work / "x.mp4"), "--view", "sideways"],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert r.returncode == 2 and "sideways" in r.stderr
