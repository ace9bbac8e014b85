"""The recorder's frame log and `./asv log export LOG FILE.{blf,asc,log,csv}` (docs/legbus.md "The frame log"):
`asv_sim --leg-bus --log` logs every frame delivered on the inproc bus (CAN_FRAME, simulated delivery time); the
export writes them with python-can's writers and python-can's LogReader reads back the same frames, as many, with
the log's timestamps; cantools decodes them with legbus/asv_legbus.dbc; a log without frames is refused with a
clear error. In a set, asv_recorder --leg-bus --log logs the frames it hears on a udp bus (a python-can sender
in a private network namespace made here)."""

import json
import re
import signal
import subprocess
import time

import pytest
from conftest import REPO, SIM

ASV = REPO / "asv"
DBC = REPO / "legbus" / "asv_legbus.dbc"


def frames_of_log(path):
    import asv
    import lcm

    out = []
    for ev in lcm.EventLog(str(path), "r"):
        if ev.channel == "CAN_FRAME":
            f = asv.can_frame_t.decode(ev.data)
            assert ev.timestamp == f.utime  # the event's time is the frame's delivery
            out.append(f)
    return out


@pytest.fixture(scope="module")
def bus_log(sim_built, tmp_path_factory):
    """One second of wave walking with the leg bus and the log: (log path, asv_sim's stdout)."""
    d = tmp_path_factory.mktemp("frames")
    sc = json.loads((REPO / "scenarios" / "wave_straight.json").read_text())
    sc["duration"] = 1.0
    scen = d / "one_second.json"
    scen.write_text(json.dumps(sc))
    log = d / "one_second.lcm"
    r = subprocess.run(
        [str(SIM), str(scen), "--leg-bus", "--log", str(log), "--quiet"], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr
    return log, r.stdout


def test_the_simulator_logs_every_frame_delivered_with_its_simulated_time(bus_log):
    log, out = bus_log
    frames = frames_of_log(log)
    m = re.search(r"log: .* \((\d+) messages, (\d+) CAN frames\)", out)
    assert m, out
    assert int(m.group(2)) == len(frames)
    delivered = int(re.search(r"shared\s+(\d+) frames", out).group(1))  # the bus's own count
    assert len(frames) == delivered
    ids = [f.id for f in frames]
    assert ids.count(0x080) == 100  # one SYNC per tick, 100 ticks
    for leg in range(1, 7):
        assert ids.count(0x200 + leg) == 100 and ids.count(0x180 + leg) == 100
    times = [f.utime for f in frames]
    assert times == sorted(times) and 0 <= times[0] and times[-1] < 1_000_000  # in simulated time, 0 .. 1 s
    # tick k's SYNC goes out when the six setpoints are on the bus: 6 x 135 us after the tick's start at the
    # earliest (1 Mbit/s, worst-case stuffing), and is delivered 55 us later
    syncs = [f.utime for f in frames if f.id == 0x080]
    for k, t in enumerate(syncs[5:20], start=5):
        assert 10_000 * k + 6 * 135 + 55 <= t < 10_000 * k + 5_000


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log", ".csv"])
def test_export_and_read_back_with_python_can(bus_log, tmp_path, suffix):
    import can
    import cantools

    log, _ = bus_log
    frames = frames_of_log(log)
    out = tmp_path / ("frames" + suffix)
    r = subprocess.run([str(ASV), "log", "export", str(log), str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"{len(frames)} frames (shared {len(frames)})" in r.stdout + r.stderr
    back = list(can.LogReader(str(out)))
    assert len(back) == len(frames)
    for f, m in zip(frames, back):
        assert m.arbitration_id == f.id and m.is_extended_id == f.extended and m.is_remote_frame == f.remote
        assert m.dlc == f.dlc
        assert bytes(m.data) == bytes(x & 0xFF for x in f.data[: f.dlc])
        # the log's timestamps (every format keeps microseconds; python-can reads .asc relative to its first)
        assert abs((m.timestamp - back[0].timestamp) - (f.utime - frames[0].utime) * 1e-6) < 2e-6
        if suffix != ".asc":
            assert abs(m.timestamp - f.utime * 1e-6) < 2e-6
    if suffix == ".log":  # candump's format keeps the channel's name
        assert {m.channel for m in back} == {"shared"}
    if suffix in (".blf", ".asc"):  # numbered channels: leg n is n, the shared bus 0
        assert {m.channel for m in back} == {0}
    db = cantools.database.load_file(str(DBC))
    setpoints = [db.decode_message(m.arbitration_id, bytes(m.data)) for m in back if m.arbitration_id == 0x201]
    assert len(setpoints) == 100
    assert [s["Counter"] for s in setpoints[:20]] == [(k + 1) % 16 for k in range(20)]  # tick k tagged k mod 16
    assert all(-0.24 <= s["D1"] <= 0.58 and s["Hold"] == 0 for s in setpoints)
    feedback = [db.decode_message(m.arbitration_id, bytes(m.data)) for m in back if m.arbitration_id == 0x181]
    assert [f["Counter"] for f in feedback[:20]] == [s["Counter"] for s in setpoints[:20]]
    assert abs(feedback[50]["D1"] - setpoints[50]["D1"]) < 1e-9  # the servo reached the latched setpoint
    beats = [m for m in back if m.arbitration_id == 0x701]
    assert len(beats) >= 10 and bytes(beats[-1].data) == b"\x05"  # operational


def test_the_demos_excerpt_decodes_the_power_up_and_a_tick_naming_nmt_sync_and_heartbeats(bus_log):
    from asvctl.lcm_tools import can_export

    log, _ = bus_log
    lines = can_export.excerpt(str(log), str(DBC), skip_s=0.5)
    text = "\n".join(lines)
    assert "## power-up and the first tick" in text and "## one tick while walking" in text
    assert "Heartbeat_Actuator1 (heartbeat node 1: boot-up) State=BootUp" in text
    assert "NMT (NMT start node 3) Command=Start Node=3" in text
    assert sum(" SYNC" in line for line in lines) == 2  # one per shown tick
    walking = lines[lines.index(next(ln for ln in lines if ln.startswith("## one tick"))) + 1 :]
    assert [ln.split()[2] for ln in walking][:7] == ["201", "202", "203", "204", "205", "206", "080"]
    assert sum(" Feedback_" in ln for ln in walking) == 6 and sum(" Load_" in ln for ln in walking) == 6


def test_a_log_without_frames_is_refused_with_a_clear_error(sim_built, tmp_path):
    sc = json.loads((REPO / "scenarios" / "wave_straight.json").read_text())
    sc["duration"] = 0.2
    scen = tmp_path / "short.json"
    scen.write_text(json.dumps(sc))
    log = tmp_path / "nobus.lcm"
    r = subprocess.run([str(SIM), str(scen), "--log", str(log), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "x.blf"
    r = subprocess.run([str(ASV), "log", "export", str(log), str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "no CAN_FRAME messages: the log has no leg-bus frames" in r.stderr
    assert not out.exists()
    r = subprocess.run([str(ASV), "log", "export", str(log), str(tmp_path / "x.mf4")], capture_output=True, text=True)
    assert r.returncode == 2 and ".blf, .asc, .log or .csv" in r.stderr


def test_the_recorder_of_a_set_logs_the_frames_it_hears(tmp_path):
    from test_can_wire import PYCAN, VENV_PY, Namespace, stderr_of

    rec = REPO / "build" / "bin" / "asv_recorder"
    if not rec.exists():
        pytest.fail(f"{rec} is missing: run ./asv build")
    group, port = "239.255.65.93", 47393
    log = tmp_path / "set.lcm"
    sent = [
        {"id": 0x000, "extended": False, "remote": False, "dlc": 2, "data": "0200"},
        {"id": 0x080, "extended": False, "remote": False, "dlc": 0, "data": ""},
        {"id": 0x201, "extended": False, "remote": False, "dlc": 8, "data": "0102030405060708"},
        {"id": 0x705, "extended": False, "remote": False, "dlc": 1, "data": "05"},
    ]
    ns = Namespace()
    try:
        url = "udpm://239.255.76.93:7693?ttl=0"
        r = ns.popen([rec, "--lcm-url", url, "--log", log, "--leg-bus", f"udp:{group}:{port}", "--no-ack"])
        deadline = time.monotonic() + 20
        while "frame log of leg bus shared" not in stderr_of(r) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert "frame log of leg bus shared" in stderr_of(r), stderr_of(r)
        t0 = time.time()
        tx = ns.run([VENV_PY, "-c", PYCAN, "send", group, str(port), json.dumps(sent)])
        assert tx.returncode == 0, tx.stderr
        time.sleep(0.5)
        r.send_signal(signal.SIGTERM)
        out, _ = r.communicate(timeout=20)
        assert r.returncode == 0, stderr_of(r)
        assert "4 CAN frames" in out
    finally:
        ns.close()
    frames = frames_of_log(log)
    got = [(f.id, f.dlc, bytes(x & 0xFF for x in f.data[: f.dlc]).hex()) for f in frames]
    assert got == [(s["id"], s["dlc"], s["data"]) for s in sent]
    assert {bytes(x & 0xFF for x in f.bus).rstrip(b"\0").decode() for f in frames} == {"shared"}
    assert all(abs(f.utime * 1e-6 - t0) < 5.0 for f in frames)  # the receive time, wall clock
