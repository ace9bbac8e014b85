"""The leg bus's CiA 301 frames as the `canopen` package sees them (docs/legbus.md, "CANopen frames").

The C++ builders (through build/bin/asv_legbus_vectors) make NMT, EMCY and heartbeat frames; they go over
python-can's in-process `virtual` bus (no network) to a `canopen.Network` with the six actuator nodes and the six
leg controllers, which must decode them as CiA 301 says; canopen's own NMT master sends the ESTOP and the C++
parser must read it.
"""

import subprocess
import time
import uuid

import can
import canopen
import pytest
from conftest import BUILD

TOOL = BUILD / "bin" / "asv_legbus_vectors"
NODES = [1, 2, 3, 4, 5, 6, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16]


def cpp(lines):
    if not TOOL.exists():
        pytest.fail(f"{TOOL} is missing: run ./asv build (or ./asv test, which builds first)")
    r = subprocess.run([str(TOOL)], input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def to_message(line):
    fid, dlc, hexdata = line.split()
    data = b"" if hexdata == "-" else bytes.fromhex(hexdata)
    assert len(data) == int(dlc)
    return can.Message(arbitration_id=int(fid, 16), is_extended_id=False, data=data)


@pytest.fixture
def network():
    channel = f"asv-legbus-{uuid.uuid4().hex}"  # python-can's virtual bus: in this process only
    net = canopen.Network()
    net.connect(interface="virtual", channel=channel, receive_own_messages=False)
    nodes = {n: net.add_node(canopen.RemoteNode(n, canopen.ObjectDictionary())) for n in NODES}
    peer = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
    try:
        yield net, nodes, peer
    finally:
        peer.shutdown()
        net.disconnect()


def wait_for(pred, timeout=5.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.005)
    return pred()


def test_canopen_sees_our_heartbeats_as_nmt_states(network):
    net, nodes, peer = network
    for n in NODES:
        peer.send(to_message(cpp([f"heartbeat {n} 5"])[0]))
    assert wait_for(lambda: all(nodes[n].nmt.state == "OPERATIONAL" for n in NODES))
    for state, name in ((4, "STOPPED"), (0x7F, "PRE-OPERATIONAL"), (0, "PRE-OPERATIONAL")):  # boot-up -> pre-op
        peer.send(to_message(cpp([f"heartbeat 3 {state}"])[0]))
        assert wait_for(lambda name=name: nodes[3].nmt.state == name), (state, nodes[3].nmt.state)


def test_canopen_decodes_our_emcy(network):
    net, nodes, peer = network
    peer.send(to_message(cpp(["emcy 4 0x8250 0x11 0102030405"])[0]))
    assert wait_for(lambda: len(nodes[4].emcy.log) == 1)
    e = nodes[4].emcy.log[0]
    assert (e.code, e.register, e.data) == (0x8250, 0x11, bytes([1, 2, 3, 4, 5]))
    assert nodes[4].emcy.active and not nodes[5].emcy.log
    peer.send(to_message(cpp(["emcy 4 0 0 0000000000"])[0]))  # error reset clears the active list
    assert wait_for(lambda: len(nodes[4].emcy.log) == 2 and not nodes[4].emcy.active)


def test_canopen_nmt_master_and_our_parser_agree(network):
    net, nodes, peer = network
    sent = []
    net.nmt.send_command(0x02)  # canopen's broadcast "stop all nodes": the ESTOP
    nodes[3].nmt.send_command(0x81)  # reset node 3
    nodes[0x12].nmt.send_command(0x01)  # start leg controller 2
    for _ in range(3):
        m = peer.recv(timeout=5)
        assert m is not None
        sent.append(m)
    lines = cpp([f"parse {m.arbitration_id:#x} {m.data.hex() or '-'}" for m in sent])
    assert lines == ["nmt 2 0", "nmt 129 3", "nmt 1 18"]
    assert cpp(["nmt 2 0"])[0] == f"0x000 2 {sent[0].data.hex().upper()}"  # make_estop() = canopen's bytes


def test_our_nmt_slave_states_match_canopens_command_table():
    from canopen.nmt import COMMAND_TO_STATE

    for cmd in (0x01, 0x02, 0x80, 0x81, 0x82):
        ours = [int(x) for x in cpp([f"nmtnext {s} {cmd}" for s in (0x04, 0x05, 0x7F)])]
        assert ours == [COMMAND_TO_STATE[cmd]] * 3, cmd
