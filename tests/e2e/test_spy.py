"""./asv spy and the types jar.

1. The jar decodes a logged message of every type of lcmtypes/: a log written with the Python bindings
   (lcm.EventLog, no network) is decoded by tests/java/DecodeLog.java (compiled here with javac
   against lcm.jar + asv_types.jar), which picks each class by its LCM_FINGERPRINT.
2. `./asv spy --screenshot F.png` on a running set (`./asv up`): a PNG of the Xvfb screen size that
   is not blank, showing lcm-spy's channel table with one row per channel and a type in every row;
   lcm-spy and Xvfb are gone afterwards.
"""

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from asvctl.procstat import alive
from test_drive import ASV, BUILD, REPO, AsvSet, run_id

TYPES_JAR = BUILD / "java" / "asv_types.jar"
DECODE_LOG = REPO / "tests" / "java" / "DecodeLog.java"


def lcm_java_dir():
    import lcm

    site = os.path.dirname(os.path.dirname(os.path.abspath(lcm.__file__)))
    return Path(os.environ.get("ASV_LCM_PREFIX", site)) / "share" / "java"


def text(s, n):
    b = s.encode()
    return list(b) + [0] * (n - len(b))


def lcm_types():
    names = []
    for f in sorted((REPO / "lcmtypes").glob("*.lcm")):
        names += re.findall(r"^\s*struct\s+(\w+)", f.read_text(), re.M)
    return names


def example_messages():
    """One message per type with values that are exact in decimal (so Java prints them alike);
    returns {type: (channel, msg, {field: expected DecodeLog text})}."""
    import asv

    out = {}

    hb = asv.heartbeat_t()
    hb.utime, hb.name, hb.pid, hb.seq, hb.state, hb.tick = 1000, text("leg3", 24), 4242, 7, 1, 55
    hb.received, hb.malformed, hb.rejected = 900, 2, 1
    out["heartbeat_t"] = ("HEARTBEAT", hb, {"pid": "4242", "name": '"leg3"', "malformed": "2", "state": "1"})

    b = asv.body_state_t()
    b.tick, b.t, b.dt, b.gait, b.mode = 77, 0.77, 0.01, 1, 1
    b.position, b.euler = [1.5, -2.25, 0.625], [0.0, 0.0, 0.125]
    b.ordered_rates, b.rates = [0.3, 0, 0, 0, 0, 0.05], [0.25, 0, 0, 0, 0, 0.0]
    b.period, b.warnings, b.input_stop = -2.5, 3, True
    out["body_state_t"] = (
        "BODY_STATE",
        b,
        {"tick": "77", "position": "[1.5,-2.25,0.625]", "period": "-2.5", "warnings": "3", "input_stop": "true"},
    )

    d = asv.driver_command_t()
    d.seq, d.source, d.gait, d.vx, d.vy, d.wz, d.reset = 12, text("drive", 24), 2, 0.5, -0.25, 0.125, True
    out["driver_command_t"] = (
        "DRIVER_COMMAND",
        d,
        {"seq": "12", "source": '"drive"', "gait": "2", "vx": "0.5", "reset": "true"},
    )

    e = asv.event_t()
    e.tick, e.t, e.severity, e.kind, e.leg = 5, 0.05, 1, 19, 2
    e.process, e.text, e.latency_ticks, e.latency_s = text("supervisor", 24), text("hello spy", 200), -1, 0.5
    out["event_t"] = ("EVENT", e, {"kind": "19", "text": '"hello_spy"', "process": '"supervisor"', "leg": "2"})

    fi = asv.fault_inject_t()
    fi.seq, fi.leg, fi.kind, fi.delay_s, fi.fraction, fi.seed = 3, 4, 2, 0.0, 0.25, 99
    fi.source = text("test", 24)
    out["fault_inject_t"] = ("FAULT_INJECT", fi, {"leg": "4", "fraction": "0.25", "seed": "99"})

    lc = asv.leg_command_t()
    lc.tick, lc.t, lc.dt, lc.gait = 88, 0.88, 0.01, 1
    lc.h = [[1.0, 0, 0, 1.25], [0, 1.0, 0, 0], [0, 0, 1.0, 0.5], [0, 0, 0, 1.0]]
    lc.invh = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    lc.phase = [0.0, 0.5, 0.25, 0.75, 0.5, 0.0]
    lc.order = [0, 1, 0, 0, 0, 0]
    lc.follow_target = [[float("nan")] * 3 for _ in range(6)]
    lc.echo_valid = [True, False, True, True, True, True]
    out["leg_command_t"] = (
        "LEG_COMMAND",
        lc,
        {
            "tick": "88",
            "phase": "[0.0,0.5,0.25,0.75,0.5,0.0]",
            "echo_valid": "[true,false,true,true,true,true]",
            "h": "[[1.0,0.0,0.0,1.25],[0.0,1.0,0.0,0.0],[0.0,0.0,1.0,0.5],[0.0,0.0,0.0,1.0]]",
        },
    )

    ls = asv.leg_state_t()
    ls.tick, ls.t, ls.leg, ls.sub_phase, ls.mode = 88, 0.88, 5, 2, 0
    ls.foot_earth, ls.foot_body = [0.5, 0.75, 0.125], [0.25, 0.75, -1.5]
    ls.foot_target = [float("nan")] * 3
    ls.linkage_closed, ls.alpha, ls.gamma = True, 0.5, -0.5
    ls.foothold_held, ls.warnings = True, 1
    out["leg_state_t"] = (
        "LEG_STATE_5",
        ls,
        {
            "leg": "5",
            "sub_phase": "2",
            "foot_earth": "[0.5,0.75,0.125]",
            "foot_target": "[NaN,NaN,NaN]",
            "linkage_closed": "true",
        },
    )

    tr = asv.terrain_t()
    tr.seq, tr.kind, tr.plane, tr.square_size = 1, 1, [0.0, 0.0, 1.0, 0.0], 0.5
    tr.color_a, tr.color_b, tr.grid_nx, tr.grid_ny, tr.grid_step = 0x202020, 0xE0E0E0, 64, 64, 0.25
    tr.heights = [[0.0] * 64 for _ in range(64)]
    tr.heights[0][1] = 0.5
    out["terrain_t"] = (
        "TERRAIN",
        tr,
        {"grid_nx": "64", "color_a": str(0x202020), "square_size": "0.5", "plane": "[0.0,0.0,1.0,0.0]"},
    )

    ta = asv.tick_ack_t()
    ta.tick, ta.node = 99, text("recorder", 24)
    out["tick_ack_t"] = ("TICK_ACK", ta, {"tick": "99", "node": '"recorder"'})

    vs = asv.vehicle_state_t()
    vs.tick, vs.t, vs.max_slip = 101, 1.01, 0.0125
    vs.contact = [True, False, True, False, True, False]
    vs.slip = [0.0125, 0, 0, 0, 0, 0]
    out["vehicle_state_t"] = (
        "VEHICLE_STATE",
        vs,
        {"tick": "101", "max_slip": "0.0125", "contact": "[true,false,true,false,true,false]"},
    )

    cf = asv.can_frame_t()  # its byte array has no usable default (an empty bytes object encodes short)
    cf.utime, cf.bus, cf.id, cf.dlc, cf.data = 5000, text("shared", 16), 0x181, 8, bytes(range(1, 9))
    out["can_frame_t"] = ("CAN_FRAME", cf, {"id": str(0x181), "dlc": "8", "extended": "false"})

    sc = asv.signed_command_t()  # its fixed tag has no usable default either
    sc.utime, sc.source, sc.epoch, sc.seq = 6000, text("drive", 24), 1_700_000_000_000_000_000, 7
    sc.channel, sc.payload, sc.tag = text("DRIVER_COMMAND", 32), bytes(range(5)), bytes(range(32))
    sc.length = len(sc.payload)
    out["signed_command_t"] = ("DRIVER_COMMAND_SIGNED", sc, {"seq": "7", "length": "5"})

    # a type added to lcmtypes/ later still gets one (default) message
    for name in lcm_types():
        if name not in out:
            out[name] = (name.upper(), getattr(asv, name)(), {})
    return out


def parse_decodelog(stdout):
    msgs, counts, undecoded, ntypes = {}, {}, None, None
    for line in stdout.splitlines():
        if line.startswith("MSG "):
            parts = line.split(" ")
            fields = dict(p.split("=", 1) for p in parts[3:])
            msgs[parts[1]] = (parts[2], fields)
        elif line.startswith("COUNT "):
            _, t, n = line.split()
            counts[t] = int(n)
        elif line.startswith("UNDECODED "):
            undecoded = int(line.split()[1])
        elif line.startswith("TYPES "):
            ntypes = int(line.split()[1])
    return msgs, counts, undecoded, ntypes


def test_types_jar_decodes_every_logged_type(tmp_path):
    import lcm

    for tool in ("javac", "java"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is missing (default-jdk-headless in tools/asvctl/apt-packages.txt)")
    assert TYPES_JAR.is_file(), f"{TYPES_JAR} is missing: ./asv build makes it"
    jars = lcm_java_dir() / "lcm.jar"
    cp = f"{jars}{os.pathsep}{TYPES_JAR}"

    examples = example_messages()
    assert set(examples) == set(lcm_types()) and len(examples) >= 10
    log_path = tmp_path / "every_type.lcmlog"
    log = lcm.EventLog(str(log_path), "w", overwrite=True)
    utime = 1_700_000_000_000_000
    for i, (name, (channel, msg, _)) in enumerate(sorted(examples.items())):
        for k in range(2 if name == "heartbeat_t" else 1):
            log.write_event(utime + i * 1000 + k, channel, msg.encode())
    log.write_event(utime + 99_000, "JUNK", b"\x01\x02\x03 not an lcm type at all")
    log.close()

    classes = tmp_path / "classes"
    classes.mkdir()
    r = subprocess.run(
        ["javac", "-cp", cp, "-d", str(classes), str(DECODE_LOG)], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        ["java", "-cp", f"{classes}{os.pathsep}{cp}", "DecodeLog", str(log_path), str(TYPES_JAR)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    msgs, counts, undecoded, ntypes = parse_decodelog(r.stdout)
    assert ntypes == len(examples), r.stdout
    assert undecoded == 1, r.stdout  # the JUNK event only
    for name, (channel, _, expected) in examples.items():
        assert counts.get(f"asv.{name}") == (2 if name == "heartbeat_t" else 1), (name, r.stdout)
        jtype, fields = msgs[channel]
        assert jtype == f"asv.{name}"
        for field, want in expected.items():
            assert fields.get(field) == want, (name, field, fields.get(field), want)


# --------------------------------------------------------------------------------------------------
# ./asv spy --screenshot


def read_png_rgb(path):
    """(width, height, rows of (r, g, b) tuples) of a PNG (Pillow comes with matplotlib)."""
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "PNG"
        rgb = im.convert("RGB")
        w, h = rgb.size
        raw = rgb.tobytes()
    px = [tuple(raw[i : i + 3]) for i in range(0, len(raw), 3)]
    return w, h, [px[y * w : (y + 1) * w] for y in range(h)]


def table_rows(rows, w):
    """lcm-spy's channel table: white row bands (>= 10 px) along the right edge of the last column,
    below the header. Returns [(y0, y1)]."""
    x = w - 20
    bands, start = [], None
    for y in range(len(rows)):
        white = rows[y][x] == (255, 255, 255)
        if white and start is None:
            start = y
        elif not white and start is not None:
            if y - start >= 10:
                bands.append((start, y))
            start = None
    return bands


@pytest.mark.slow
def test_spy_screenshot_of_a_running_set(tmp_path):
    for tool in ("Xvfb", "import", "java"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is missing (tools/asvctl/apt-packages.txt lists it; run ./asv setup)")
    rid = run_id("sp")
    aset = AsvSet(tmp_path, rid)
    shot = tmp_path / "spy.png"
    try:
        aset.wait_up()
        time.sleep(1.0)
        r = subprocess.run(
            [str(ASV), "spy", "--run", rid, "--screenshot", str(shot), "--after", "5"],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stdout + r.stderr
        assert "screenshot:" in r.stdout
        pids = [int(p) for p in re.findall(r"pid (\d+)", r.stderr)]
        assert len(pids) == 2, r.stderr  # Xvfb and lcm-spy, both reported
        for pid in pids:
            assert not alive(pid), f"pid {pid} left running"  # gone, or a zombie
        keep = os.environ.get("ASV_KEEP_SCREENSHOT")
        if keep:
            shutil.copy(shot, keep)
    finally:
        aset.stop()
    aset.assert_all_gone()

    w, h, rows = read_png_rgb(shot)
    assert (w, h) == (1024, 768)
    flat = [p for row in rows[::4] for p in row[::4]]
    mean = sum(sum(p) for p in flat) / (3 * len(flat))
    var = sum((sum(p) / 3 - mean) ** 2 for p in flat) / len(flat)
    assert var > 50, f"blank screenshot (variance {var:.1f})"
    bands = table_rows(rows, w)
    # BODY_STATE, HEARTBEAT, LEG_COMMAND, LEG_STATE_1..6, TERRAIN (EVENT only when one comes after
    # lcm-spy's start)
    assert len(bands) >= 10, f"lcm-spy shows {len(bands)} channel rows"
    # the Type column (x 240..470) has dark text in every row: every channel decoded
    for y0, y1 in bands:
        dark = sum(1 for y in range(y0, y1) for x in range(240, 470) if sum(rows[y][x]) < 300)
        assert dark > 20, f"row at y {y0}..{y1} shows no type"
