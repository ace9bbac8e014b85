"""The leg bus in the process set (docs/legbus.md "In the process set"): `./asv up --leg-bus` runs the leg
controllers and the vehicle's six actuator boards on a udp bus (one asv_can_arbiter per bus: CAN timing and the
SYNC) inside the set's namespace. In lockstep the trace is byte-identical to `./asv sim --leg-bus` (the bus group
included) and, in its base columns, to the bus-off trace; per-leg buses carry 1 kHz; --boards 2 keeps the bus on the legs' board; the run file records every
bus; what the timing model refuses is refused with its figures; nothing is left running."""

import json
import os
import re
import subprocess
import time

import pytest
from test_processes import ASV, BIN, REPO, SCEN, Background, assert_clean, new_id, up

SIM = BIN / "asv_sim"
pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")


def sim(scenario, trace, *extra):
    r = subprocess.run(
        [str(SIM), str(scenario), "--trace", str(trace), "--quiet", *map(str, extra)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    return r


def short(tmp_path, dt, duration, name="short"):
    sc = {
        "name": f"{name}_dt{dt}",
        "gait": "wave",
        "dt": dt,
        "duration": duration,
        "commands": [{"t": 0, "vx": 0.3, "vy": 0, "wz": 0}],
    }
    p = tmp_path / f"{name}.json"
    p.write_text(json.dumps(sc))
    return p


def base_columns(trace):
    """The trace's lines cut to the base group (docs/trace_format.md: 81 columns; no value holds a comma)."""
    return [",".join(line.split(",")[:81]) for line in trace.read_text().splitlines()]


def can_nodes(run_id):
    """./asv can nodes --json on the run's bus: {node: NMT state} of the first bus."""
    r = subprocess.run(
        [str(ASV), "can", "nodes", "--run", run_id, "--duration", "1.5", "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    return {n["node"]: n["state"] for n in json.loads(r.stdout.strip().splitlines()[-1])[0]["nodes"]}


def printed_buses(stderr):
    """{NAME: SPEC} from ./asv up's "leg bus NAME: SPEC (...)" lines (the legs' board)."""
    return dict(re.findall(r"leg bus (\w+): (\S+) \(", stderr))


def arbiter_counters(run_id, name="arbiter"):
    """The arbiter's last counters (its JSON line at SIGTERM) from out/up-ID/NAME.log."""
    lines = (REPO / "out" / f"up-{run_id}" / f"{name}.log").read_text().splitlines()
    return json.loads([ln for ln in lines if ln.startswith("{")][-1])


def leg_bus_line(run_id, leg):
    """The leg controller's last words on its bus: (setpoints, feedback accepted, ticks without feedback, faults)."""
    text = (REPO / "out" / f"up-{run_id}" / f"leg{leg}.log").read_text()
    m = re.findall(
        r"leg bus: (\d+) setpoints, (\d+) feedback accepted, (\d+) ticks without feedback, \d+ lost \(E2E\), "
        r"(\d+) actuator faults",
        text,
    )
    assert m, text[-2000:]
    return tuple(map(int, m[-1]))


@pytest.mark.heavy
def test_lockstep_mission_over_udp_is_byte_identical_to_the_simulator(leg_bus_set_built, tmp_path):
    """The mission (9,000 ticks) through the set with the shared udp bus: the trace equals asv_sim's with the
    inproc bus byte for byte, and the bus-off trace in its base columns; every tick's setpoint met its feedback; one SYNC per tick."""
    mission = SCEN / "mission.json"
    sim(mission, tmp_path / "sim_on.csv", "--leg-bus")
    sim(mission, tmp_path / "sim_off.csv")
    r, rid = up("--lockstep", "--leg-bus", "--scenario", mission, "--trace", tmp_path / "up.csv", timeout=400)
    assert r.returncode == 0, r.stderr[-3000:]
    assert printed_buses(r.stderr) == {"shared": "udp:239.255.65.86:47300?arbiter=47316"}, r.stderr
    up_bytes = (tmp_path / "up.csv").read_bytes()
    assert up_bytes == (tmp_path / "sim_on.csv").read_bytes()
    assert base_columns(tmp_path / "up.csv") == (tmp_path / "sim_off.csv").read_text().splitlines()
    assert len(up_bytes.split(b"\n", 1)[0].split(b",")) == 81 + 6 * 18  # the bus group written by the recorder
    a = arbiter_counters(rid)
    assert a["sync"]["mode"] == "lockstep" and a["sync"]["ticks"] == 9000 and a["sync"]["syncs"] == 9000, a
    assert a["sync"]["without_every_setpoint"] == 0 and a["dropped_full"] == 0 and a["kernel_drops"] == 0, a
    for leg in range(1, 7):
        sent, accepted, missing, faults = leg_bus_line(rid, leg)
        assert (sent, accepted, missing, faults) == (9000, 9000, 0, 0), (leg, sent, accepted, missing, faults)


def test_per_leg_buses_carry_1khz_in_lockstep(leg_bus_set_built, tmp_path):
    """dt 0.001 s on six buses (one per leg) at 1 Mbit/s: the timing model accepts it, the trace is asv_sim's."""
    sc = short(tmp_path, 0.001, 0.5)
    sim(sc, tmp_path / "sim.csv", "--leg-bus", "--leg-bus-topology", "per-leg")
    log = tmp_path / "u.lcm"
    r, rid = up(
        "--lockstep", "--leg-bus", "--leg-bus-topology", "per-leg", "--scenario", sc, "--trace", tmp_path / "u.csv",
        "--log", log,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    # LEG_ACTUATORS_n: every tick's feedback valid, the round trip setpoint -> feedback on the wall clock
    import asv
    import lcm

    rows = [asv.leg_actuators_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel.startswith("LEG_ACT")]
    assert len(rows) == 6 * 500 and all(a.feedback_valid and not a.actuator_fault for a in rows)
    lat = sorted(a.latency_us for a in rows)
    assert 0 < lat[0] and lat[len(lat) // 2] < 20000 and lat[-1] < 125000, (lat[0], lat[len(lat) // 2], lat[-1])
    buses = printed_buses(r.stderr)
    assert buses == {f"leg{n}": f"udp:239.255.65.86:{47299 + n}?arbiter={47315 + n}" for n in range(1, 7)}, r.stderr
    assert (tmp_path / "u.csv").read_bytes() == (tmp_path / "sim.csv").read_bytes()
    for n in range(1, 7):
        a = arbiter_counters(rid, f"arbiter{n}")
        assert a["sync"]["ticks"] == 500 and a["sync"]["without_every_setpoint"] == 0, a
        assert leg_bus_line(rid, n) == (500, 500, 0, 0)


def test_two_boards_keep_the_bus_on_the_legs_board(leg_bus_set_built, tmp_path):
    """--boards 2: the vehicle and the arbiter run with the legs; the trace is still asv_sim's; the main board
    gets the arbiter's ttl-1 mirror (every frame it put on the bus)."""
    sc = short(tmp_path, 0.01, 1.0)
    sim(sc, tmp_path / "sim.csv", "--leg-bus")
    sim(sc, tmp_path / "off.csv")
    r, rid = up("--lockstep", "--leg-bus", "--boards", 2, "--scenario", sc, "--trace", tmp_path / "u.csv")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "on the main board (the arbiter's ttl-1 mirror): udp:239.255.65.86:47332?ttl=1&arbiter=47316" in r.stderr
    assert (tmp_path / "u.csv").read_bytes() == (tmp_path / "sim.csv").read_bytes()
    assert base_columns(tmp_path / "u.csv") == (tmp_path / "off.csv").read_text().splitlines()  # today's columns
    meta = json.loads((tmp_path / "u.csv.json").read_text())
    assert meta["options"]["leg_buses"] == {"shared": "udp:239.255.65.86:47332?ttl=1&arbiter=47316"}, meta["options"]
    veh = (REPO / "out" / f"up-{rid}" / "vehicle.log").read_text()
    assert "leg bus shared: udp:239.255.65.86:47300?arbiter=47316" in veh
    a = arbiter_counters(rid)
    assert a["forwarded"] > 0 and a["mirrored"] == a["forwarded"] and a["mirror_failed"] == 0, a


def test_the_run_file_records_the_buses_and_the_tools_find_them(leg_bus_set_built, tmp_path):
    """A standing realtime set with the bus: the run file's "leg_buses" is what ./asv can reads; the canopen view
    shows the six actuator nodes and the six leg controllers operational."""
    bg = Background(tmp_path, "--realtime", "--leg-bus", "--leg-bus-bitrate", "500k")
    try:
        bg.wait_up()
        record = json.loads((REPO / ".asv-state" / "runs" / f"{bg.id}.json").read_text())
        assert record["leg_buses"] == {"shared": "udp:239.255.65.86:47300?arbiter=47316"}
        states = can_nodes(bg.id)
        assert states == {**{n: "OPERATIONAL" for n in range(1, 7)}, **{0x10 + n: "OPERATIONAL" for n in range(1, 7)}}
        assert "leg bus shared: udp:239.255.65.86:47300?arbiter=47316 (shared, 500kbit/s" in bg.stderr()
    finally:
        bg.close()


@pytest.mark.parametrize(
    "args, says",
    [
        (["--leg-bus", "inproc"], "inproc is the simulator's in-process bus"),
        (["--leg-bus", "socketcan:vcan0"], "this kernel has no SocketCAN"),  # this machine: no AF_CAN
        (["--leg-bus", "socketcan:vcan0", "--boards", "2"], "a SocketCAN interface lives in one namespace"),
        (["--leg-bus-topology", "per-leg"], "--leg-bus-topology goes with --leg-bus"),
        (["--leg-bus", "--leg-bus-bitrate", "2M"], "accepted are 500k, 1M"),
    ],
)
def test_bad_leg_bus_options_are_refused(leg_bus_set_built, args, says):
    from asvctl.process_set import socketcan_missing

    if says.startswith("this kernel has no SocketCAN") and not socketcan_missing():
        pytest.skip("this kernel has SocketCAN")
    r, _ = up("--lockstep", *args, "--duration", 0.1, timeout=60)
    assert r.returncode == 2 and says in r.stderr, r.stderr


def test_on_a_socketcan_bus_the_arbiter_is_only_the_sync_node(leg_bus_set_built):
    arb = str(BIN / "asv_can_arbiter")
    r = subprocess.run([arb, "--bus", "socketcan:vcan0"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "only the SYNC node: give --sync" in r.stderr, r.stderr
    r = subprocess.run([arb, "--bus", "socketcan:vcan0", "--sync", "lockstep", "--mirror", "udp"], capture_output=True,
                       text=True, timeout=30)  # fmt: skip
    assert r.returncode == 2 and "--mirror: only for a udp bus" in r.stderr, r.stderr
    from asvctl.process_set import socketcan_missing

    if socketcan_missing():  # where the kernel has no AF_CAN, the SYNC node says so
        r = subprocess.run([arb, "--bus", "socketcan:vcan0", "--sync", "lockstep", "--duration", "0.2"],
                           capture_output=True, text=True, timeout=30)  # fmt: skip
        assert r.returncode == 1 and "AF_CAN" in r.stderr, r.stderr


def test_a_shared_bus_at_1khz_is_refused_with_its_figures(leg_bus_set_built, tmp_path):
    """The timing model's refusal (the table asv_sim prints): 169 % load, the frames past their deadline; the
    scenario's "leg_bus" key asks for the bus as well."""
    sc = json.loads(short(tmp_path, 0.001, 0.2).read_text())
    rid = new_id()
    r, _ = up("--lockstep", "--leg-bus", "--scenario", short(tmp_path, 0.001, 0.2), run_id=rid, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "refused by its timing model (topology shared, 1M, 1000 Hz tick" in r.stderr, r.stderr
    assert "load 169.09 % (limit 70 %), refused" in r.stderr and "Setpoint_6" in r.stderr, r.stderr
    assert not (REPO / "out" / f"up-{rid}").exists() or not list((REPO / "out" / f"up-{rid}").glob("*.log"))
    sc["leg_bus"] = {"topology": "shared", "bitrate": "1M"}
    (tmp_path / "keyed.json").write_text(json.dumps(sc))
    r, _ = up("--lockstep", "--scenario", tmp_path / "keyed.json", timeout=60)
    assert r.returncode == 2, r.stderr
    # asv_supervisor --check refuses the key as unknown until the scenario parser knows it; then the timing model
    assert "leg_bus: unknown key" in r.stderr or "refused by its timing model" in r.stderr, r.stderr
    assert_clean(rid)


def test_the_arbiter_sends_sync_when_the_tick_is_complete_or_the_wait_ends(tmp_path):
    """asv_can_arbiter --sync lockstep for legs 1 and 2: the tick of tag 1 is complete with both setpoints on the
    bus, SYNC follows at once; the tick of tag 2 lacks leg 2's setpoint, SYNC after --sync-wait-ms (200 ms); a
    setpoint repeating the last tag opens no tick."""
    from test_can_wire import ARBITER, PEER, Namespace, wait_line

    ns = Namespace()
    try:
        bus = "udp:239.255.65.90:47500"
        arb = ns.popen([ARBITER, "--bus", f"{bus}?arbiter", "--sync", "lockstep", "--sync-legs", "1,2",
                        "--sync-wait-ms", 200, "--duration", 20])  # fmt: skip
        time.sleep(0.3)
        rx = ns.popen([PEER, "--bus", bus, "--receive-for", 3, "--expect", 6])
        wait_line(rx, "ready")
        # byte 1's low nibble is the E2E counter, the tick tag
        for frames in (["201#0011223344556677", "202#0011223344556677"], ["201#0002223344556677"],
                       ["202#0002223344556677"]):  # fmt: skip
            r = ns.run([PEER, "--bus", f"{bus}?arbiter", *[a for f in frames for a in ("--send", f)]])
            assert r.returncode == 0, r.stderr
            time.sleep(0.5)
        got = [wait_line(rx, "frame") for _ in range(6)]
        ids = [f["id"] for f in got]
        assert ids == [0x201, 0x202, 0x080, 0x201, 0x080, 0x202], [hex(i) for i in ids]
        assert got[2]["time"] - got[1]["time"] < 0.05  # complete: at once (one SYNC frame time, plus scheduling)
        assert 0.19 < got[4]["time"] - got[3]["time"] < 0.3  # the wait
        arb.send_signal(2)
        out, _ = arb.communicate(timeout=10)
        sync = json.loads(out.strip().splitlines()[-1])["sync"]
        assert sync == {"mode": "lockstep", "ticks": 2, "syncs": 2, "without_every_setpoint": 1,
                        "late_ticks_merged": 0, "silent_bus": 0}, sync  # fmt: skip
    finally:
        ns.close()


def test_two_boards_the_main_board_reaches_the_bus_through_the_arbiter(leg_bus_set_built, tmp_path):
    """--boards 2, standing: an NMT "stop node 3" sent from the main board at ttl 1 to the arbiter's input reaches
    actuator node 3 on the legs' board, and the main board sees it stopped through the arbiter's mirror
    (./asv can nodes --run ID joins the main namespace and reads the run file's leg_buses)."""
    bg = Background(tmp_path, "--realtime", "--leg-bus", "--boards", 2)
    try:
        bg.wait_up()
        record = json.loads((REPO / ".asv-state" / "runs" / f"{bg.id}.json").read_text())
        main = "udp:239.255.65.86:47332?ttl=1&arbiter=47316"
        assert record["leg_buses"] == {"shared": main}
        r = subprocess.run(
            ["ip", "netns", "exec", f"asv-{bg.id}a", str(BIN / "asv_can_peer"), "--bus", main,
             "--send", "000#0203", "--count", "3", "--rate", "10"],
            capture_output=True, text=True, timeout=30,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        states = can_nodes(bg.id)
        assert states[3] == "STOPPED", states
        assert all(states[n] == "OPERATIONAL" for n in (1, 2, 4, 5, 6)), states
    finally:
        bg.close()
