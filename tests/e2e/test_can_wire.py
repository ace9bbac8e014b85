"""The udp leg bus against python-can 4.6 (docs/legbus-transports.md "Wire format"), inside a private
network namespace made here (netns.Holder, as ./asv up does without root; processes join it with
nsenter): frames from the C++ peer (build/bin/asv_can_peer) reach a python-can
Bus(interface="udp_multicast", hop_limit=0) and are byte for byte what python-can's pack_message
writes; frames from python-can reach the C++ peer; the arbiter puts a burst on the bus in priority
order at the bitrate. The helpers here (Namespace, PYCAN) are shared by test_can_tools and
test_can_fuzz."""

import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
from asvctl import netns

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
PEER = BUILD / "bin" / "asv_can_peer"
ARBITER = BUILD / "bin" / "asv_can_arbiter"
VENV_PY = REPO / ".venv" / "bin" / "python"
ASV = REPO / "asv"

# python-can inside the namespace: `receive N TIMEOUT` prints one JSON line per message (and the
# raw datagrams it saw on a plain socket beside the bus), `send FRAMES_JSON` sends them.
PYCAN = r"""
import json, select, socket, struct, sys, time
import can
from can.interfaces.udp_multicast.utils import pack_message, unpack_message
mode, group, port = sys.argv[1], sys.argv[2], int(sys.argv[3])
bus = can.Bus(interface="udp_multicast", channel=group, port=port, hop_limit=0)
if mode == "receive":
    n, timeout = int(sys.argv[4]), float(sys.argv[5])
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    raw.bind((group, port))
    raw.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(group) + struct.pack("=I", 0))
    print(json.dumps({"event": "ready"}), flush=True)
    got, datagrams, deadline = [], [], time.monotonic() + timeout
    while len(got) < n and time.monotonic() < deadline:
        m = bus.recv(0.05)
        if m is not None:
            got.append({"id": m.arbitration_id, "extended": m.is_extended_id, "remote": m.is_remote_frame,
                        "dlc": m.dlc, "data": m.data.hex(), "time": m.timestamp})
        while select.select([raw], [], [], 0)[0]:
            data = raw.recv(8192)
            msg = unpack_message(data)
            datagrams.append({"hex": data.hex(), "repacked": pack_message(msg).hex(), "timestamp": msg.timestamp})
    print(json.dumps({"event": "done", "frames": got, "datagrams": datagrams}), flush=True)
else:
    for f in json.loads(sys.argv[4]):
        bus.send(can.Message(arbitration_id=f["id"], is_extended_id=f["extended"], is_remote_frame=f["remote"],
                             dlc=f["dlc"], data=bytes.fromhex(f["data"]) if not f["remote"] else None))
        time.sleep(0.002)
    print(json.dumps({"event": "sent"}), flush=True)
bus.shutdown()
"""


class Namespace:
    """A private network namespace (lo up, multicast on, 224.0.0.0/4 via lo) and the processes in it."""

    def __init__(self):
        self.holder = netns.Holder()
        self.procs = []

    def cmd(self, argv):
        join = ["-n"] if os.geteuid() == 0 else ["-U", "-n", "--preserve-credentials"]
        return ["nsenter", "-t", str(self.holder.pid), *join, *map(str, argv)]

    def run(self, argv, timeout=60, **kw):
        return subprocess.run(self.cmd(argv), capture_output=True, text=True, timeout=timeout, cwd=REPO, **kw)

    def popen(self, argv, **kw):
        """The program, stdout a pipe, stderr a temporary file (read it with stderr_of(p)): a chatty
        program must not block on a full stderr pipe that nobody reads."""
        err = tempfile.TemporaryFile(mode="w+")
        p = subprocess.Popen(
            self.cmd(argv), stdout=subprocess.PIPE, stderr=err, text=True, cwd=REPO, process_group=0, **kw
        )
        p.err_file = err
        self.procs.append(p)
        return p

    def close(self):
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(5)
        self.holder.terminate()


@pytest.fixture
def ns():
    for exe in (PEER, ARBITER):
        if not exe.exists():
            pytest.fail(f"{exe} is missing: run ./asv build")
    n = Namespace()
    yield n
    n.close()


def stderr_of(p):
    p.err_file.seek(0)
    return p.err_file.read()


def wait_line(p, event, timeout=20):
    """The next JSON line of p's stdout whose event is `event` (others skipped)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if not line:
            raise AssertionError(f"{event!r}: the program ended ({p.wait()}): {stderr_of(p)}")
        try:
            d = json.loads(line)
        except ValueError:
            continue
        if d.get("event") == event:
            return d
    raise AssertionError(f"no {event!r} within {timeout} s")


def cansend(f):
    ident = f"{f['id']:08X}" if f["extended"] else f"{f['id']:03X}"
    return f"{ident}#" + ("R" if f["remote"] else f["data"].upper())


FRAMES = [
    {"id": 0x000, "extended": False, "remote": False, "dlc": 2, "data": "0200"},  # NMT stop all nodes
    {"id": 0x080, "extended": False, "remote": False, "dlc": 0, "data": ""},  # SYNC
    {"id": 0x181, "extended": False, "remote": False, "dlc": 8, "data": "0102030405060708"},
    {"id": 0x7FF, "extended": False, "remote": False, "dlc": 1, "data": "ff"},
    {"id": 0x1F334455, "extended": True, "remote": False, "dlc": 3, "data": "a0b0c0"},
    {"id": 0x701, "extended": False, "remote": True, "dlc": 0, "data": ""},
]
GROUP, PORT = "239.255.65.87", 47310


def test_cpp_frames_are_python_cans_bytes(ns):
    rx = ns.popen([VENV_PY, "-c", PYCAN, "receive", GROUP, PORT, len(FRAMES), 20])
    wait_line(rx, "ready")
    sends = [a for f in FRAMES for a in ("--send", cansend(f))]
    r = ns.run([PEER, "--bus", f"udp:{GROUP}:{PORT}", *sends, "--rate", 200], timeout=30)
    assert r.returncode == 0, r.stderr
    done = wait_line(rx, "done", timeout=30)
    got = [{k: v for k, v in f.items() if k != "time"} for f in done["frames"]]
    assert got == FRAMES
    # every datagram is exactly what python-can's pack_message writes for the message it holds
    assert len(done["datagrams"]) == len(FRAMES)
    for d in done["datagrams"]:
        assert d["hex"] == d["repacked"]
        assert abs(d["timestamp"] - time.time()) < 60  # the sender's release time, CLOCK_REALTIME


def test_python_can_frames_reach_the_cpp_peer(ns):
    rx = ns.popen([PEER, "--bus", f"udp:{GROUP}:{PORT}", "--receive-for", 20, "--expect", len(FRAMES)])
    wait_line(rx, "ready")
    r = ns.run([VENV_PY, "-c", PYCAN, "send", GROUP, PORT, json.dumps(FRAMES)])
    assert r.returncode == 0, r.stderr
    frames = [wait_line(rx, "frame") for _ in FRAMES]
    done = wait_line(rx, "done")
    assert [{k: f[k] for k in ("id", "extended", "remote", "dlc", "data")} for f in frames] == FRAMES
    c = done["counters"]
    assert c["received"] == len(FRAMES)
    assert sum(c["rejected"].values()) == 0 and c["kernel_drops"] == 0 and c["own"] == 0


def test_refused_on_the_host_network_and_bad_specs():
    r = subprocess.run([PEER, "--bus", "udp", "--send", "080#"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 1
    assert "udp bus udp:239.255.65.86:47300: refused" in r.stderr
    r = subprocess.run([PEER, "--bus", "udp:239.74.163.2:43113"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2
    assert "python-can's default group" in r.stderr and "accepted: inproc, udp" in r.stderr
    r = subprocess.run([ARBITER, "--bus", "udp", "--bitrate", "2M"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and 'bitrate "2M": not a bitrate in 10k .. 1M' in r.stderr
    r = subprocess.run([ARBITER, "--version"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 0 and r.stdout.startswith("asv_can_arbiter ") and "sha256 " in r.stdout


def test_the_arbiter_orders_a_burst_by_priority_at_the_bitrate(ns):
    """Ten frames sent at once, lowest priority first: the first goes at once, the other nine (all
    arrived while it is on the bus) come out in identifier order, spaced by at least their worst-case
    length (135 bits: 2.7 ms at 50 kbit/s, 13.5 ms at 10 kbit/s; slow rates, so that the sender's
    burst is complete before the first frame's end even on a busy machine)."""
    for bitrate, bit in (("50k", 20e-6), ("10k", 100e-6)):
        arb = ns.popen([ARBITER, "--bus", f"udp:{GROUP}:{PORT}?arbiter", "--bitrate", bitrate, "--duration", 20])
        time.sleep(0.3)
        rx = ns.popen([PEER, "--bus", f"udp:{GROUP}:{PORT}", "--receive-for", 10, "--expect", 10])
        wait_line(rx, "ready")
        ids = [0x700 - 0x80 * i for i in range(10)]  # 0x700, 0x680, ..., 0x280
        sends = [a for i in ids for a in ("--send", f"{i:03X}#0011223344556677")]
        r = ns.run([PEER, "--bus", f"udp:{GROUP}:{PORT}?arbiter", *sends])
        assert r.returncode == 0, r.stderr
        frames = [wait_line(rx, "frame") for _ in ids]
        wait_line(rx, "done")
        arb.send_signal(2)
        out, _ = arb.communicate(timeout=10)
        assert arb.returncode == 0, stderr_of(arb)
        counters = json.loads(out.strip().splitlines()[-1])
        assert counters["forwarded"] == 10 and counters["dropped_full"] == 0, counters
        got = [f["id"] for f in frames]
        assert got[0] == 0x700 and got[1:] == sorted(ids[1:]), [hex(i) for i in got]
        span = frames[-1]["time"] - frames[0]["time"]
        # nominal 9 frame times; the arbiter's scheduling delay (its max_late) can shorten the first gap
        assert 9 * 135 * bit - counters["max_late"] - 20e-6 <= span < 9 * 135 * bit * 1.5, (bitrate, span, counters)
        # latency = delivery - release: at least the frame's own length; the arbiter never emits before a
        # transmission's nominal end, so the last frame arrives at least ten frame times after the first release
        lat = [f["time"] - f["sent_time"] for f in frames]
        assert min(lat) >= 135 * bit - 5e-6, lat
        assert frames[-1]["time"] - frames[0]["sent_time"] >= 10 * 135 * bit - 5e-6, lat
