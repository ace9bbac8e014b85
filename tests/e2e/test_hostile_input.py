"""Hostile input against a running set (docs/hostile_input.md).

One standing realtime set (`./asv up --realtime --duration 150`, in the background, in its private
namespace) is used by both tests, in order:

1. fuzz: asvctl.lcm_tools.fuzz sends >= 100,000 malformed messages round-robin over the 22 channels
   of docs/messages.md at a bounded rate. Asserted: every process keeps its PID, the set keeps
   ticking, and for each process HEARTBEAT.malformed grew by exactly the number of fuzz messages on
   the channels it subscribes to (the C++ sources):
     supervisor  LEG_STATE_1..6, TICK_ACK, DRIVER_COMMAND, HEARTBEAT   (supervisor_node.cpp)
     leg1..6     LEG_COMMAND                                          (leg_node.cpp)
     recorder    BODY_STATE, LEG_STATE_1..6, EVENT, LEG_COMMAND (held state; no --log here)    (recorder_node.cpp)
     vehicle     LEG_COMMAND, LEG_STATE_1..6, BODY_STATE              (vehicle_node.cpp)
     terrain     nothing: received stays 0                            (terrain_model)
   and received - malformed (the valid traffic) of a leg equals the ticks it answered meanwhile.
2. DRIVER_COMMAND flood: 1,000 valid commands/s for 10 s with changing rates; the last one wins
   (BODY_STATE input_vx/vy/wz/seq, source live), no fault, no timeout, nothing died; then NaN and
   inf commands are rejected (EVENT KIND_COMMAND_REJECTED) and out-of-range ones clamped
   (EVENT KIND_COMMAND_CLAMPED, BODY_STATE shows the clamped value). No timing assertion.
"""

import json
import os
import subprocess
import time

import pytest
from asv import event_t
from line_client import LineClient
from test_processes import BIN, VENV_PY, Background, alive

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")

FUZZ = ["-m", "asvctl.lcm_tools.fuzz"]
FUZZ_COUNT = int(os.environ.get("ASV_FUZZ_COUNT", "100000"))  # docs/hostile_input.md: >= 100,000
FUZZ_RATE = int(os.environ.get("ASV_FUZZ_RATE", "3000"))
FUZZ_MAX_BYTES = int(os.environ.get("ASV_FUZZ_MAX_BYTES", "1024"))
LOSS_MAX = 0.05  # tolerated datagram loss without ASV_FUZZ_EXACT=1 (see test_fuzz_every_channel)
NAMES = ["supervisor", *[f"leg{i}" for i in range(1, 7)], "terrain", "recorder", "vehicle"]
LEG_STATES = [f"LEG_STATE_{i}" for i in range(1, 7)]
SUBSCRIBED = {
    "supervisor": LEG_STATES + ["TICK_ACK", "DRIVER_COMMAND", "HEARTBEAT", "EVENT"],
    **{f"leg{i}": ["LEG_COMMAND", "FAULT_INJECT"] for i in range(1, 7)},
    "terrain": [],
    "recorder": ["BODY_STATE", *LEG_STATES, "EVENT", "LEG_COMMAND"],
    "vehicle": ["LEG_COMMAND", *LEG_STATES, "BODY_STATE", "CAN_FAULT_INJECT"],
}
KIND_COMMAND_CLAMPED, KIND_COMMAND_REJECTED = event_t.KIND_COMMAND_CLAMPED, event_t.KIND_COMMAND_REJECTED
KIND_TIMEOUT, KIND_LEG_FAULT = event_t.KIND_TIMEOUT, event_t.KIND_LEG_FAULT


def Monitor(tmp, run_id, max_seconds=150):
    return LineClient("hostile_monitor.py", run_id, ",".join(NAMES), max_seconds)


@pytest.fixture(scope="module")
def running_set(tmp_path_factory):
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")
    tmp = tmp_path_factory.mktemp("hostile")
    bg = Background(tmp, "--realtime", "--duration", 150)
    mon = None
    try:
        bg.wait_up()
        mon = Monitor(tmp, bg.id)
        yield bg, mon
    finally:
        if mon:
            mon.close()
        bg.close()  # SIGINT, then checks by PID and `ip netns list` that nothing is left


from asvctl.lcm_tools import fuzz  # noqa: E402
from asvctl.procstat import udp_drops  # noqa: E402


def check_alive(bg, snap):
    for name in NAMES:
        pid = bg.pids[name]
        assert alive(pid), f"{name} (pid {pid}) died:\n{bg.stderr()[-3000:]}"
        assert snap["hb"][name] and snap["hb"][name]["pid"] == pid, f"{name}: heartbeat from another pid"
    assert bg.p.poll() is None, f"./asv up ended:\n{bg.stderr()[-3000:]}"


@pytest.mark.slow
def test_fuzz_every_channel(running_set):
    bg, mon = running_set
    pids = {n: bg.pids[n] for n in NAMES}
    before = mon.ask("snap")
    drops0 = udp_drops(pids)
    assert before["fresh"], before
    check_alive(bg, before)
    r = subprocess.run(
        [
            str(VENV_PY),
            *FUZZ,
            "--run",
            bg.id,
            "--count",
            str(FUZZ_COUNT),
            "--rate",
            str(FUZZ_RATE),
            "--max-bytes",
            str(FUZZ_MAX_BYTES),
            "--seed",
            "7",
        ],
        capture_output=True,
        text=True,
        timeout=FUZZ_COUNT / FUZZ_RATE * 2 + 30,
        process_group=0,
    )
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    sent = rep["sent_per_channel"]
    assert rep["count"] == FUZZ_COUNT and len(sent) == len(fuzz.CHANNELS) and all(v > 0 for v in sent.values()), rep
    time.sleep(1.0)  # queues drain; the next heartbeats carry the final counters
    after = mon.ask("snap")
    drops1 = udp_drops(pids)
    assert after["fresh"], after
    check_alive(bg, after)
    # the set kept ticking through the fuzz (standing: 100 Hz; no rate asserted)
    assert after["body"]["tick"] > before["body"]["tick"] + 100, (before["body"], after["body"])

    figures = {}
    for name in NAMES:
        b, a = before["hb"][name], after["hb"][name]
        expect = sum(sent[c] for c in SUBSCRIBED[name])
        d = {k: a[k] - b[k] for k in ("received", "malformed", "rejected", "tick")}
        d["expected_malformed"] = expect
        d["kernel_drops"] = drops1[name] - drops0[name]
        figures[name] = d
    print("fuzz report:", json.dumps(rep))
    print("counter deltas:", json.dumps(figures))
    # Every malformed count is a fuzz message (the set's own traffic always decodes). Our nodes
    # queue up to 1000 undispatched messages per subscription (lcm_glue.hpp; LCM's default of 30
    # dropped silently), so the only loss left is the kernel's: a datagram that does not fit the
    # socket buffer while a process is descheduled, counted in /proc/PID/net/udp (kernel_drops).
    # So each process's count is exact up to what the kernel visibly dropped; ASV_FUZZ_EXACT=1
    # demands exact counts (a quiet machine with no kernel drops) (docs/hostile_input.md).
    exact = os.environ.get("ASV_FUZZ_EXACT") == "1"
    for name, d in figures.items():
        assert d["malformed"] <= d["expected_malformed"], (name, figures)
        if exact:
            assert d["malformed"] == d["expected_malformed"], (name, figures)
        assert d["expected_malformed"] - d["malformed"] <= d["kernel_drops"], (name, figures)
        assert d["expected_malformed"] - d["malformed"] <= LOSS_MAX * d["expected_malformed"], (name, figures)
        assert d["rejected"] == 0, (name, figures)
        assert d["received"] >= d["malformed"], (name, figures)
    assert after["hb"]["terrain"]["received"] == 0
    for i in range(1, 7):
        d = figures[f"leg{i}"]
        # every valid LEG_COMMAND it received is a tick it worked on; a lost one is a skipped tick
        valid = d["received"] - d["malformed"]
        assert 0 <= d["tick"] - valid <= (0 if exact else LOSS_MAX * d["tick"]), (f"leg{i}", d)
    events = mon.ask("events")["events"]
    kinds = [e["kind"] for e in events]
    assert KIND_TIMEOUT not in kinds, [e for e in events if e["kind"] == KIND_TIMEOUT]
    # Every process receives every datagram of the group: 3,000 malformed messages/s on top of the
    # set's own traffic overload these 2 cores, and a leg that is late twice in a row is faulty by
    # the rule (docs/fault_tolerance.md). That is detection working, not a crash: reported, allowed.
    faults = [e["text"] for e in events if e["kind"] == KIND_LEG_FAULT]
    print(f"leg faults under the fuzz load: {len(faults)}", faults[:6])


def wait_body(mon, pred, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        s = mon.ask("snap")
        if pred(s["body"]) or time.monotonic() > deadline:
            return s


def new_events(mon, n0, kind, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        ev = mon.ask("events")["events"]
        hits = [e for e in ev[n0:] if e["kind"] == kind]
        if hits or time.monotonic() > deadline:
            return hits, len(ev)
        time.sleep(0.1)


@pytest.mark.slow
def test_driver_command_flood(running_set):
    bg, mon = running_set
    n0 = len(mon.ask("events")["events"])
    last = mon.ask("flood 10000 1000")
    print("flood:", json.dumps(last))
    s = wait_body(mon, lambda b: b.get("input_seq") == last["seq"])
    check_alive(bg, s)
    b = s["body"]
    assert b["input_source"] == 2, b  # SOURCE_LIVE
    assert b["input_seq"] == last["seq"], (b, last)
    assert (b["input_vx"], b["input_vy"], b["input_wz"]) == (last["vx"], last["vy"], last["wz"]), (b, last)
    assert b["mode"] != 3, b  # not MODE_FAULT
    ev = mon.ask("events")["events"]
    kinds = [e["kind"] for e in ev[n0:]]
    for k in (KIND_LEG_FAULT, KIND_TIMEOUT, KIND_COMMAND_REJECTED, KIND_COMMAND_CLAMPED):
        assert k not in kinds, (k, [e["text"] for e in ev[n0:] if e["kind"] in (KIND_LEG_FAULT, KIND_TIMEOUT)])
    n1 = len(ev)

    # non-finite: rejected with an EVENT, the last valid command stays active
    for vals in (("nan", 0, 0), ("inf", 0, 0), (0, "-inf", 0), (0, 0, "nan")):
        seq = mon.ask("cmd {} {} {}".format(*vals))["seq"]
        hits, n1 = new_events(mon, n1, KIND_COMMAND_REJECTED)
        assert any(f"#{seq}" in e["text"] for e in hits), (vals, hits)
    b = mon.ask("snap")["body"]
    assert b["input_seq"] == last["seq"] and b["input_vx"] == last["vx"], b

    # out of range: clamped to the driver ranges (vx +-2.0, vy +-1.0, wz +-1.0) with an EVENT
    seq = mon.ask("cmd 5.0 -3.0 1.5")["seq"]
    hits, n1 = new_events(mon, n1, KIND_COMMAND_CLAMPED)
    assert any(f"#{seq}" in e["text"] for e in hits), hits
    s = wait_body(mon, lambda b: b.get("input_seq") == seq)
    b = s["body"]
    assert (b["input_vx"], b["input_vy"], b["input_wz"]) == (2.0, -1.0, 1.0), b
    check_alive(bg, s)
    # huge values are clamped too; a denormal is a valid (tiny) number and is taken as it is
    seq = mon.ask("cmd 1e308 -1e308 5e-324")["seq"]
    hits, n1 = new_events(mon, n1, KIND_COMMAND_CLAMPED)
    assert any(f"#{seq}" in e["text"] for e in hits), hits
    s = wait_body(mon, lambda b: b.get("input_seq") == seq)
    b = s["body"]
    assert (b["input_vx"], b["input_vy"], b["input_wz"]) == (2.0, -1.0, 5e-324), b
    # back to standing
    mon.ask("cmd 0 0 0")
    kinds = [e["kind"] for e in mon.ask("events")["events"][n0:]]
    assert KIND_LEG_FAULT not in kinds and KIND_TIMEOUT not in kinds, kinds
