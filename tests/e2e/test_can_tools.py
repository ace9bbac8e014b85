"""./asv can (docs/legbus-transports.md "Tools") on a bus given with --bus-spec, run inside a private
namespace made here: `nodes` (the canopen package) sees the heartbeats of C++ and python-can senders,
their NMT states and an EMCY; `dump` decodes with a small DBC of the test's own; `log` writes .blf,
.asc and .log files that python-can reads back; `load` measures rate, load and latency behind the
arbiter; `monitor` (cantools monitor, curses) in tmux keeps updating through stray datagrams; and the
errors of bad specs, the host network and no running set."""

import json
import os
import shutil
import subprocess
import tempfile
import time

import can
import pytest
from test_can_wire import ARBITER, ASV, PEER, PYCAN, REPO, VENV_PY, ns, stderr_of, wait_line  # noqa: F401

GROUP, PORT = "239.255.65.89", 47330
BUS = f"udp:{GROUP}:{PORT}"

# One frame of our own in the leg bus's style: 10 um and 1e-4 rad resolution, signed, little-endian.
DBC = """VERSION ""

NS_ :

BS_:

BU_: ACT1 LC1

BO_ 385 FEEDBACK_1: 8 ACT1
 SG_ d1 : 0|16@1- (1e-05,0) [-0.3|0.3] "m" LC1
 SG_ d2 : 16|16@1- (1e-05,0) [-0.3|0.3] "m" LC1
 SG_ theta : 32|16@1- (0.0001,0) [-3|3] "rad" LC1
 SG_ status : 48|8@1+ (1,0) [0|255] "" LC1
"""
# d1 = 0.12345 m (12345 = 0x3039), d2 = -0.05 m (-5000 = 0xEC78), theta = 0.5 rad (5000 = 0x1388), status 7
FEEDBACK = "181#393078EC88130700"


@pytest.fixture
def dbc(tmp_path):
    p = tmp_path / "test.dbc"
    p.write_text(DBC)
    return p


def asv_can(ns, *args):  # noqa: F811
    return ns.popen([ASV, "can", *map(str, args), "--bus-spec", BUS])


def ready(*procs, timeout=60):
    """Waits until each tool says its receiver is open ("listening:" on stderr)."""
    deadline = time.monotonic() + timeout
    for p in procs:
        while "listening:" not in stderr_of(p):
            assert p.poll() is None, f"ended early ({p.returncode}): {stderr_of(p)}"
            assert time.monotonic() < deadline, f"not listening after {timeout} s: {stderr_of(p)}"
            time.sleep(0.1)


def finish(p, timeout=60):
    out, _ = p.communicate(timeout=timeout)
    assert p.returncode == 0, f"exit {p.returncode}\n{stderr_of(p)}"
    return out


def test_nodes_sees_heartbeats_states_and_an_emcy(ns):  # noqa: F811
    nodes = asv_can(ns, "nodes", "--duration", 4, "--json")
    ready(nodes)
    senders = [
        ns.popen(
            [PEER, "--bus", BUS, "--send", f"70{n}#05", "--count", 20, "--rate", 10, "--delay", 0.1 * n, "--quiet"]
        )
        for n in (1, 2, 3)
    ]
    # node 2: EMCY 0x1000 "Generic error", error register 0x01; then the bus-wide ESTOP (NMT stop all nodes)
    r = ns.run([PEER, "--bus", BUS, "--send", "082#0010010000000000", "--send", "000#0200"])
    assert r.returncode == 0, r.stderr
    hb11 = [{"id": 0x711, "extended": False, "remote": False, "dlc": 1, "data": "7f"}] * 3  # pre-operational
    r = ns.run([VENV_PY, "-c", PYCAN, "send", GROUP, PORT, json.dumps(hb11)])
    assert r.returncode == 0, r.stderr
    r = ns.run([VENV_PY, "-m", "asvctl.can_tools.fuzz", "--bus", BUS, "--count", 400, "--rate", 2000, "--sentinels", 1])
    assert r.returncode == 0, r.stderr
    for s in senders:
        finish(s)
    report = json.loads(finish(nodes).strip().splitlines()[-1])[0]
    seen = {n["node"]: n for n in report["nodes"]}
    for n in (1, 2, 3):
        assert seen[n]["state"] == "OPERATIONAL" and seen[n]["heartbeats"] >= 10, seen.get(n)
        assert seen[n]["role"] == f"actuator leg {n}"
    assert seen[0x11]["state"] == "PRE-OPERATIONAL" and seen[0x11]["role"] == "leg controller 1"
    emcy = seen[2]["emcy"]
    assert [(e["code"], e["register"], e["data"]) for e in emcy] == [(0x1000, 1, "0000000000")], emcy
    assert "Generic" in emcy[0]["description"]
    assert {"command": "stop", "target": 0} in [{k: c[k] for k in ("command", "target")} for c in report["nmt"]]
    assert sum(report["refused"].values()) > 0  # the stray datagrams, counted; the view went on


def test_dump_decodes_with_the_dbc(ns, dbc):  # noqa: F811
    dump = asv_can(ns, "dump", "--dbc", dbc, "--count", 3, "--duration", 20, "--json")
    ready(dump)
    r = ns.run(
        [PEER, "--bus", BUS, "--send", "080#", "--send", FEEDBACK, "--send", "701#05", "--rate", 50, "--delay", 0.5]
    )
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in finish(dump).strip().splitlines()]
    assert [x["name"] for x in lines] == ["SYNC", "FEEDBACK_1", "heartbeat node 1"]
    s = lines[1]["signals"]
    assert s == {"d1": pytest.approx(0.12345), "d2": pytest.approx(-0.05), "theta": pytest.approx(0.5), "status": 7}
    assert lines[1]["data"] == "393078ec88130700" and lines[1]["id"] == 0x181


@pytest.mark.slow
def test_log_writes_files_python_can_reads(ns, tmp_path):  # noqa: F811
    files = {ext: tmp_path / f"bus{ext}" for ext in (".blf", ".asc", ".log")}
    loggers = [asv_can(ns, "log", f, "--duration", 3, "--json") for f in files.values()]
    ready(*loggers)
    r = ns.run([PEER, "--bus", BUS, "--send", FEEDBACK, "--send", "1ABCDEF0#0102", "--count", 25, "--rate", 200])
    assert r.returncode == 0, r.stderr
    for p in loggers:
        summary = json.loads(finish(p).strip().splitlines()[-1])
        assert summary["frames"] == 50 and summary["kernel_drops"] == 0, summary
    readers = {".blf": can.BLFReader, ".asc": can.ASCReader, ".log": can.CanutilsLogReader}
    for ext, path in files.items():
        msgs = list(readers[ext](str(path)))
        assert len(msgs) == 50, ext
        assert [m.arbitration_id for m in msgs[:2]] == [0x181, 0x1ABCDEF0], ext
        assert msgs[0].data == bytes.fromhex(FEEDBACK.split("#")[1]) and msgs[1].is_extended_id, ext


@pytest.mark.slow
def test_load_behind_the_arbiter(ns):  # noqa: F811
    """Two nodes at 400 frames/s each through the arbiter at 1 Mbit/s: rates, load = 800 x 135 bits /
    1 Mbit/s = 10.8 %, and latencies of at least one frame time."""
    arb = ns.popen([ARBITER, "--bus", f"{BUS}?arbiter", "--bitrate", "1M", "--duration", 30])
    time.sleep(0.3)
    senders = [  # 15 s of traffic: the window below lies inside it
        ns.popen([PEER, "--bus", f"{BUS}?arbiter", "--send", f, "--count", 6000, "--rate", 400, "--quiet"])
        for f in ("181#0011223344556677", "201#0011223344556677")
    ]
    for s in senders:
        wait_line(s, "ready")
    load = asv_can(ns, "load", "--window", 3, "--bitrate", "1M", "--json")
    ready(load)
    report = json.loads(finish(load).strip().splitlines()[-1])[0]
    for s in senders:
        s.terminate()
    arb.terminate()
    ids = {r["id"]: r for r in report["ids"]}
    assert set(ids) == {0x181, 0x201}, ids
    for r in ids.values():
        assert 300 <= r["rate_hz"] <= 450, r
        assert 135e-6 - 5e-6 <= r["latency_p50"] < 5e-3, r
        assert r["latency_max"] >= r["latency_p99"] >= r["latency_p50"]
    assert 0.08 <= report["load"] <= 0.125, report["load"]
    assert report["kernel_drops"] == 0 and sum(report["refused"].values()) == 0


@pytest.mark.slow
def test_monitor_in_tmux_survives_stray_datagrams(ns, dbc, tmp_path):  # noqa: F811
    if shutil.which("tmux") is None:
        pytest.fail("tmux is missing (tools/asvctl/apt-packages.txt lists it; run ./asv setup)")
    sock = f"asvcan{int(time.time() * 1000) % 100000}"
    cmd = " ".join(map(str, ns.cmd([ASV, "can", "monitor", "--bus-spec", BUS, "--dbc", dbc])))
    cmd += "; echo MONITOR-EXIT=$?; sleep 600"  # the pane stays: its exit status can be read

    def tmux(*args, check=True):
        return subprocess.run(["tmux", "-L", sock, *args], capture_output=True, text=True, timeout=20, check=check)

    def wait_screen(pred, timeout=30):
        deadline, screen = time.monotonic() + timeout, ""
        while time.monotonic() < deadline:
            screen = tmux("capture-pane", "-p", "-t", "mon", check=False).stdout
            if pred(screen):
                return screen
            time.sleep(0.3)
        raise AssertionError(f"the monitor did not show it within {timeout} s:\n{screen}")

    def received(screen):
        for line in screen.splitlines():
            if "Received:" in line:
                return int(line.split("Received:")[1].split(",")[0])
        return -1

    tmux("new-session", "-d", "-s", "mon", "-x", "120", "-y", "30", cmd)
    try:
        wait_screen(lambda s: "Received:" in s)
        r = ns.run([PEER, "--bus", BUS, "--send", FEEDBACK, "--count", 10, "--rate", 20])
        assert r.returncode == 0, r.stderr
        screen = wait_screen(lambda s: "FEEDBACK_1" in s and "0.12345" in s and received(s) >= 10)
        assert "theta" in screen and "-0.05" in screen
        r = ns.run(
            [VENV_PY, "-m", "asvctl.can_tools.fuzz", "--bus", BUS, "--count", 200, "--rate", 1000, "--sentinels", 1]
        )
        assert r.returncode == 0, r.stderr
        before = received(wait_screen(lambda s: "Errors:" in s))
        r = ns.run([PEER, "--bus", BUS, "--send", FEEDBACK, "--count", 10, "--rate", 20])
        assert r.returncode == 0, r.stderr
        screen = wait_screen(lambda s: received(s) >= before + 10)  # still receiving after the junk
        errors = int(screen.split("Errors:")[1].split()[0])
        assert errors > 0, screen
        tmux("send-keys", "-t", "mon", "q")  # cantools monitor's key to quit: it ends, and ./asv with it
        wait_screen(lambda s: "MONITOR-EXIT=0" in s)
    finally:
        tmux("kill-server", check=False)


def test_errors():
    r = subprocess.run(
        [ASV, "can", "dump", "--bus-spec", "udp:10.1.2.3:50000"], capture_output=True, text=True, cwd=REPO, timeout=60
    )
    assert r.returncode == 2 and "GROUP 10.1.2.3 is not an IPv4 multicast address" in r.stderr, r.stderr
    r = subprocess.run(
        [ASV, "can", "dump", "--bus-spec", "udp", "--duration", "1"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert r.returncode == 1 and "udp bus udp:239.255.65.86:47300: refused" in r.stderr, r.stderr
    r = subprocess.run(
        [ASV, "can", "nodes", "--run", "nosuchrun"], capture_output=True, text=True, cwd=REPO, timeout=60
    )
    assert r.returncode == 2 and "no running set 'nosuchrun'" in r.stderr, r.stderr
    r = subprocess.run(
        [ASV, "can", "log", "x.txt", "--duration", "1", "--bus-spec", "udp"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert r.returncode in (1, 2) and ("refused" in r.stderr or "accepted are files ending in" in r.stderr), r.stderr


BAD_SPECS = [
    "",
    "tcp:1.2.3.4:5",
    "inproc:x",
    "udp:239.1.2.3",
    "udp:10.0.0.1:50000",
    "udp:224.0.0.5:50000",
    "udp:ff15::1:50000",
    "udp:239.1.2:50000",
    "udp:239.1.2.3:80",
    "udp:239.1.2.3:5x000",
    "udp:239.74.163.2:50000",
    "udp:239.255.76.67:7667",
    "udp:239.1.2.3:50000?ttl=2",
    "udp:239.1.2.3:50000?ttl=0&ttl=0",
    "udp:239.1.2.3:50000?loop=1",
    "udp:239.1.2.3:50000?",
    "udp:239.1.2.3:50000?arbiter=50000",
    "udp:239.1.2.3:65530?arbiter",
    "udpx",
    "socketcan",
    "socketcan:vcan0;rm",
    "socketcan:a234567890123456",
]


def test_the_python_and_cpp_spec_parsers_agree():
    """The tools' parser (can_tools/spec.py) and the C++ one (bus_spec.cpp) give the same error text."""
    from asvctl.can_tools import spec

    for text in BAD_SPECS:
        r = subprocess.run([PEER, "--bus", text], capture_output=True, text=True, timeout=20)
        assert r.returncode == 2, (text, r.stderr)
        with pytest.raises(spec.SpecError) as e:
            spec.parse(text)
        assert r.stderr.strip() == f"asv_can_peer: {e.value}", text
    for text in ("inproc", "udp", "udp:239.1.2.3:50000?ttl=1&arbiter", "socketcan:vcan0"):
        assert spec.parse(spec.parse(text).canonical()) == spec.parse(text)
    assert spec.parse("udp:239.1.2.3:50000?ttl=1&arbiter").canonical() == "udp:239.1.2.3:50000?ttl=1&arbiter=50016"


def test_a_running_sets_buses_from_its_run_file(ns):  # noqa: F811
    """`./asv can nodes --run ID` joins the set's namespace and takes the buses its run file records
    under "leg_buses" (a run file written here for the test's own namespace, as ./asv up writes one)."""
    from asvctl import runs

    rid = f"cantest{os.getpid() % 1000}"
    run_ = runs.Run(rid, mode="userns", holder_pid=ns.holder.pid, clock="realtime")
    run_.save()
    try:
        with open(run_.path) as f:
            record = json.load(f)
        record["leg_buses"] = {"shared": BUS}
        with open(run_.path, "w") as f:
            json.dump(record, f)
        r = subprocess.run(
            [ASV, "can", "nodes", "--run", rid, "--bus", "leg3"], capture_output=True, text=True, cwd=REPO, timeout=60
        )
        assert r.returncode == 2 and "--bus leg3: the buses are shared" in r.stderr, r.stderr
        err = tempfile.TemporaryFile(mode="w+")
        nodes = subprocess.Popen(
            [str(a) for a in (ASV, "can", "nodes", "--run", rid, "--duration", 4, "--json")],
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            cwd=REPO,
        )
        nodes.err_file = err
        ready(nodes)
        ns.run([PEER, "--bus", BUS, "--send", "704#05", "--count", 10, "--rate", 10])
        out = finish(nodes)
        report = json.loads(out.strip().splitlines()[-1])
        assert report[0]["bus"] == "shared" and report[0]["spec"] == BUS
        assert [(n["node"], n["state"]) for n in report[0]["nodes"]] == [(4, "OPERATIONAL")]
    finally:
        run_.remove()
