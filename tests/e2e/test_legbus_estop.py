"""The leg bus's ESTOP (docs/legbus.md "ESTOP"), NMT "stop all nodes": the drive console's emergency key `!` builds
exactly CiA 301's frame (ID 0x000, data 02 00, what the DBC and the canopen package call it) and sends it with
python-can on the set's bus, inside a private network namespace made here; the console says so on its status
line, or says that the set has no bus. The supervisor in the process set hears an ESTOP sent by another node and
reports it (EVENT KIND_ESTOP). The supervisor's own ESTOP in the simulator is tests/nodes/test_estop.cpp."""

import json
import shlex
import shutil
import subprocess
import time

import pytest
from test_can_wire import PYCAN, REPO, VENV_PY, Namespace, stderr_of, wait_line

GROUP, PORT = "239.255.65.91", 47391
SPEC = f"udp:{GROUP}:{PORT}"
BUILD = REPO / "build"


def test_the_estop_frame_is_nmt_stop_all_nodes():
    import cantools
    from asvctl.lcm_tools import drive_console as dc

    m = dc.estop_message()
    assert (m.arbitration_id, m.is_extended_id, m.is_remote_frame, m.dlc, bytes(m.data)) == (
        0,
        False,
        False,
        2,
        b"\x02\x00",
    )
    db = cantools.database.load_file(str(REPO / "legbus" / "asv_legbus.dbc"))
    sig = db.decode_message(m.arbitration_id, bytes(m.data), decode_choices=True)
    assert str(sig["Command"]) == "Stop" and sig["Node"] == 0
    # the canopen package's broadcast stop (its NmtMaster packs command, node) is the same bytes
    import struct

    assert struct.pack("<BB", 0x02, 0) == bytes(m.data)
    # the key: no ordered input changes, no takeover, nothing published
    d = dc.Driver()
    assert d.key(dc.ESTOP_KEY) == "estop"
    assert (d.active, d.seq, d.vx, d.stop) == (False, 0, 0.0, False)
    assert dc.ESTOP_KEY not in dc.KEYMAP[dc.WAVE] and dc.ESTOP_KEY not in dc.KEYMAP[dc.FTL]
    # without a bus: a status line that says why nothing went out
    assert dc.Estop({}).send().startswith("ESTOP NOT SENT: this set has no leg bus")


def tmux(sock, *args, check=True):
    return subprocess.run(["tmux", "-L", sock, *args], capture_output=True, text=True, timeout=10, check=check)


def screen_until(sock, text, timeout=15):
    deadline = time.monotonic() + timeout
    shown = ""
    while time.monotonic() < deadline:
        shown = tmux(sock, "capture-pane", "-p", "-t", "drive", check=False).stdout
        if text in shown:
            return shown
        time.sleep(0.2)
    raise AssertionError(f"{text!r} not on the console within {timeout} s:\n{shown}")


@pytest.mark.parametrize("with_bus", [True, False], ids=["bus", "no-bus"])
def test_the_emergency_key_sends_the_estop_on_the_sets_bus(tmp_path, with_bus):
    if shutil.which("tmux") is None:
        pytest.fail("tmux is missing (tools/asvctl/apt-packages.txt)")
    ns = Namespace()
    sock = f"asv-estop-{tmp_path.name}"
    try:
        rx = ns.popen([VENV_PY, "-c", PYCAN, "receive", GROUP, str(PORT), "1", "12" if with_bus else "4"])
        wait_line(rx, "ready")
        console = [
            str(VENV_PY),
            "-m",
            "asvctl.lcm_tools.drive_console",
            "--lcm-url",
            "udpm://239.255.76.91:7691?ttl=0",
            "--title",
            "estop test",
        ] + (["--leg-bus", f"shared={SPEC}"] if with_bus else [])
        # the tmux server starts inside the namespace, so the console runs there; keys come through its socket
        # (the pane stays open after the console ends, with its exit status and errors)
        line = shlex.join(console) + f" 2>{tmp_path / 'console.err'}; echo CONSOLE-EXIT=$?; sleep 60"
        r = ns.run(["tmux", "-L", sock, "new-session", "-d", "-s", "drive", "-x", "130", "-y", "45", line])
        assert r.returncode == 0, r.stderr
        screen_until(sock, "ESTOP: NMT stop all nodes on the leg bus")
        tmux(sock, "send-keys", "-t", "drive", "!")
        if with_bus:
            shown = screen_until(sock, "ESTOP sent: NMT stop all nodes (000#0200) on shared")
            got = wait_line(rx, "done", timeout=15)["frames"]
            assert [(f["id"], f["extended"], f["dlc"], f["data"]) for f in got] == [(0, False, 2, "0200")]
        else:
            shown = screen_until(sock, "ESTOP NOT SENT: this set has no leg bus")
            assert wait_line(rx, "done", timeout=15)["frames"] == []
        assert "DRIVING" not in shown  # the key does not take over the driving
        tmux(sock, "send-keys", "-t", "drive", "x")
    finally:
        tmux(sock, "kill-server", check=False)
        ns.close()


def test_the_supervisor_of_a_set_hears_an_estop_sent_by_another_node(tmp_path):
    sup = BUILD / "bin" / "asv_supervisor"
    if not sup.exists():
        pytest.fail(f"{sup} is missing: run ./asv build")
    url = "udpm://239.255.76.92:7692?ttl=0"
    listen = r"""
import json, sys, time, lcm
from asv import event_t
lc = lcm.LCM(sys.argv[1])
out = []
lc.subscribe("EVENT", lambda ch, data: out.append(event_t.decode(data)))
print(json.dumps({"event": "ready"}), flush=True)
deadline = time.monotonic() + float(sys.argv[2])
while time.monotonic() < deadline and not any(e.kind == event_t.KIND_ESTOP for e in out):
    lc.handle_timeout(50)
text = lambda a: bytes(x & 0xFF for x in a).split(b"\0", 1)[0].decode()
print(json.dumps({"event": "done", "events": [[e.kind, e.severity, text(e.text)] for e in out]}), flush=True)
"""
    ns = Namespace()
    try:
        lis = ns.popen([VENV_PY, "-c", listen, url, "20"])
        wait_line(lis, "ready")
        # a supervisor that stands (no scenario) and waits for nobody; on the bus
        s = ns.popen([sup, "--lcm-url", url, "--wait-for", "", "--leg-bus", SPEC, "--duration", "30"])
        deadline = time.monotonic() + 20  # its bus is open (it says so) before the frame goes out
        while f"leg bus shared: {SPEC}" not in stderr_of(s) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.3)
        tx = ns.run(
            [
                VENV_PY,
                "-c",
                PYCAN,
                "send",
                GROUP,
                str(PORT),
                json.dumps([{"id": 0, "extended": False, "remote": False, "dlc": 2, "data": "0200"}]),
            ]
        )
        assert tx.returncode == 0, tx.stderr
        events = wait_line(lis, "done", timeout=25)["events"]
        estops = [e for e in events if e[0] == 23]
        assert estops, (events, stderr_of(s))
        assert estops[0][1] == 2  # SEV_ERROR
        assert estops[0][2].startswith("ESTOP heard on bus shared: NMT stop all nodes from another node")
        assert f"leg bus shared: {SPEC}" in stderr_of(s)
    finally:
        ns.close()
