"""A fuzz of every leg bus receiver (docs/legbus-transports.md "Strict receive"): >= 100,000
malformed datagrams at a bounded rate (asvctl.can_tools.fuzz: round-robin over the eight reasons of
the C++ receiver, each datagram made to be refused for exactly one of them, then five valid
heartbeats), inside a private namespace. Nothing crashes; every datagram lands in exactly one
counter; kernel drops (SO_RXQ_OVFL in C++, /proc/net/udp in Python) are counted on their own; each
receiver's counters sum to the number sent.

  test_cpp_receiver     the C++ udp bus (asv_can_peer): its counts per reason equal the fuzzer's
                        whenever the kernel dropped nothing (about 10 s)
  test_python_tools     the receivers of `./asv can log`, `nodes` and `load` at once (heavy: three
                        Python receivers at 12,000 datagrams/s take 20-30 s on two busy cores)

The listeners run until the fuzzer is done and are then stopped by SIGTERM (each prints its counters)."""

import json
import os
import signal
import time

import pytest
from test_can_wire import PEER, PYCAN, VENV_PY, ns, stderr_of, wait_line  # noqa: F401 -- ns is a fixture

COUNT = int(os.environ.get("ASV_CAN_FUZZ_COUNT", "100000"))
RATE = int(os.environ.get("ASV_CAN_FUZZ_RATE", "12000"))
SENTINELS = 5
BUS = "udp:239.255.65.88:47320"
LISTEN_MAX = 600  # s: the listeners' own bound, should the test fail to stop them


def fuzz(ns, sentinels=SENTINELS):  # noqa: F811
    r = ns.run(
        [
            VENV_PY,
            "-m",
            "asvctl.can_tools.fuzz",
            "--bus",
            BUS,
            "--count",
            COUNT,
            "--rate",
            RATE,
            "--sentinels",
            sentinels,
        ],
        timeout=COUNT / RATE * 5 + 60,
    )
    assert r.returncode == 0, r.stderr
    sent = json.loads(r.stdout)
    assert sum(sent["sent"].values()) == COUNT
    assert COUNT >= 100000 or "ASV_CAN_FUZZ_COUNT" in os.environ
    return sent


def drained(ns, limit=60):  # noqa: F811
    """Waits until no socket on the bus's port has datagrams queued (/proc/net/udp in the namespace)."""
    port = f"{int(BUS.rsplit(':', 1)[1]):04X}"
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        rows = [line.split() for line in ns.run(["cat", "/proc/net/udp"]).stdout.splitlines()[1:]]
        if all(int(r[4].split(":")[1], 16) == 0 for r in rows if r[1].endswith(":" + port)):
            return
        time.sleep(0.2)
    raise AssertionError(f"the receivers did not work off their queues within {limit} s")


def stop(p, what):
    ns_run_done = p.poll() is None
    if ns_run_done:
        p.send_signal(signal.SIGTERM)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0, f"{what}: exit {p.returncode}\n{stderr_of(p)}"
    return out


@pytest.mark.slow
def test_cpp_receiver(ns):  # noqa: F811
    cpp = ns.popen([PEER, "--bus", BUS, "--receive-for", LISTEN_MAX, "--quiet"])
    wait_line(cpp, "ready")
    sent = fuzz(ns)
    ns.run(["sleep", "0.5"])
    done = json.loads(stop(cpp, "asv_can_peer").strip().splitlines()[-1])
    c = done["counters"]
    total = COUNT + SENTINELS
    assert c["received"] + sum(c["rejected"].values()) + c["kernel_drops"] == total, c
    assert c["own"] == 0 and c["received"] <= SENTINELS
    if c["kernel_drops"] == 0:
        assert c["rejected"] == sent["sent"], (c["rejected"], sent["sent"])
        assert c["received"] == SENTINELS
    print(f"C++ receiver: rejected {c['rejected']}, kernel drops {c['kernel_drops']}, fuzz {sent['seconds']} s")


@pytest.mark.heavy
def test_python_tools(ns, tmp_path):  # noqa: F811
    mod = [VENV_PY, "-m"]
    bus = f"shared={BUS}"
    log = ns.popen([*mod, "asvctl.can_tools.log", "--bus", bus, tmp_path / "f.log", "--duration", LISTEN_MAX, "--json"])
    nodes = ns.popen([*mod, "asvctl.can_tools.nodes", "--bus", bus, "--duration", LISTEN_MAX, "--json"])
    load = ns.popen([*mod, "asvctl.can_tools.load", "--bus", bus, "--window", LISTEN_MAX, "--json"])
    ns.run(["sleep", "3"])  # their start: python-can, canopen's 127 remote nodes
    fuzz(ns, sentinels=1)
    drained(ns)
    # then five heartbeats of node 0x7E from python-can: every receiver must take them after the junk,
    # and three frames of an extended identifier that no fuzz datagram carries (theirs are < 0x800)
    alive = [{"id": 0x77E, "extended": False, "remote": False, "dlc": 1, "data": "05"}] * 5
    alive += [{"id": 0x1ABCDEF0, "extended": True, "remote": False, "dlc": 2, "data": "abcd"}] * 3
    group, port = BUS.split(":")[1:]
    r = ns.run([VENV_PY, "-c", PYCAN, "send", group, port, json.dumps(alive)])
    assert r.returncode == 0, r.stderr
    ns.run(["sleep", "1"])
    outs = {
        name: json.loads(stop(p, name).strip().splitlines()[-1])
        for name, p in (("log", log), ("nodes", nodes), ("load", load))
    }
    total = COUNT + 1 + len(alive)
    for name in ("log", "nodes", "load"):
        o = outs[name] if name == "log" else outs[name][0]
        frames, refused, drops = o["frames"], o["refused"], o["kernel_drops"]
        assert drops is not None, name
        # python-can takes more than the C++ receiver (missing keys get defaults, FD and error frames are
        # frames to it): frames + refused + dropped is what was sent, whatever the split
        assert frames + sum(refused.values()) + drops == total, (name, frames, refused, drops)
        print(f"{name}: frames {frames}, refused {refused}, kernel drops {drops}")
    # each took the heartbeats sent after the junk
    assert sum("77E#05" in line for line in (tmp_path / "f.log").read_text().splitlines()) == 5
    node = [n for n in outs["nodes"][0]["nodes"] if n["node"] == 0x7E]
    assert node and node[0]["state"] == "OPERATIONAL" and node[0]["heartbeats"] >= 5, node
    assert [r["frames"] for r in outs["load"][0]["ids"] if r["id"] == 0x1ABCDEF0 and r["extended"]] == [3]
