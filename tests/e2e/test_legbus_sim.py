"""The leg bus in the simulator (docs/legbus.md "In the simulator"): with `asv_sim --leg-bus` every shipped
scenario walks exactly as without it (today's trace columns byte-identical), the plant moves on the actuators'
joints (within the frames' resolution), nothing is clamped, no actuator faults on healthy runs, the trace's bus group
holds what LEG_ACTUATORS_n said, the same run gives the same bytes, the scenario key "leg_bus" turns the bus on, and
a configuration the bus cannot carry is refused with the figures."""

import json
import subprocess

import asv
import pytest
from conftest import REPO, SIM

SCENARIOS = sorted((REPO / "scenarios").glob("*.json")) + sorted((REPO / "scenarios" / "faults").glob("*.json"))
# the largest slip the quantisation of the joints can make (docs/legbus.md "In the simulator"): joints within half
# a step of the setpoint (5e-6 m, 5e-5 rad) move a foot by at most 5 x 5e-6 m along x and 4 x 5e-6 + 2 m x 5e-5 rad
# across; a slip compares two such positions
SLIP_BOUND = 2.5e-4
BASE_COLUMNS = 81  # docs/trace_format.md "Base group"
BUS_COLUMNS = [
    "d1", "d2", "theta", "err_d1", "err_d2", "err_theta", "valid", "status", "fault", "bad_ticks", "e2e_accepted",
    "e2e_lost", "e2e_repeated", "e2e_wrong_sequence", "e2e_bad_crc", "e2e_format", "clamped", "missing",
]  # fmt: skip


def base_columns(trace):
    """The trace's lines cut to the base group (every value is one field: no commas inside)."""
    return [",".join(line.split(",")[:BASE_COLUMNS]) for line in trace.read_text().splitlines()]


def sim(scenario, out, *extra, log=False):
    cmd = [str(SIM), str(scenario), "--trace", str(out), "--quiet", *extra]
    if log:
        cmd += ["--log", str(out.with_suffix(".lcm"))]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def actuators(log_path):
    import lcm

    rows = []
    for ev in lcm.EventLog(str(log_path), "r"):
        if ev.channel.startswith("LEG_ACTUATORS_"):
            rows.append(asv.leg_actuators_t.decode(ev.data))
    return rows


def summary(trace):
    meta = json.loads(trace.with_name(trace.name + ".json").read_text())
    return meta["summary"], meta["vehicle"]


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.stem)
def test_every_shipped_scenario_walks_the_same_with_the_leg_bus(sim_built, tmp_path, scenario):
    off, on = tmp_path / "off.csv", tmp_path / "on.csv"
    r_off = sim(scenario, off)
    r_on = sim(scenario, on, "--leg-bus", log=True)
    assert r_on.returncode == r_off.returncode, r_on.stderr
    assert base_columns(on) == off.read_text().splitlines()  # every column of today's trace
    s_off, v_off = summary(off)
    s_on, v_on = summary(on)
    assert s_on == s_off
    faulty = "faults" in json.loads(scenario.read_text())
    rows = actuators(on.with_suffix(".lcm"))
    assert len(rows) > 0
    last = {}
    for r in rows:  # each leg's counters at its last tick
        last[r.leg] = r
    assert sum(r.clamped for r in last.values()) == 0  # the field margins cover every shipped scenario
    if not faulty:
        assert v_on["max_slip_m"] <= SLIP_BOUND
        assert v_off["max_slip_m"] <= 1e-12
        assert "SYNCs without every setpoint 0" in r_on.stdout
        assert not any(r.actuator_fault for r in rows)
        assert all(r.feedback_valid for r in rows)
        worst = [max(abs(r.tracking_error[j]) for r in rows) for j in range(3)]
        assert worst[0] <= 5e-6 + 1e-12 and worst[1] <= 5e-6 + 1e-12 and worst[2] <= 5e-5 + 1e-12, worst
    else:  # a killed or frozen controller sends no setpoints: SYNC comes when the bus is idle
        assert "SYNCs without every setpoint 0" not in r_on.stdout
        assert abs(v_on["max_slip_m"] - v_off["max_slip_m"]) <= SLIP_BOUND


def test_the_same_run_gives_the_same_bytes_and_per_leg_buses_the_same_walk(sim_built, tmp_path):
    mission = REPO / "scenarios" / "mission.json"
    a, b, c, off = (tmp_path / n for n in ("a.csv", "b.csv", "c.csv", "off.csv"))
    assert sim(mission, a, "--leg-bus", log=True).returncode == 0
    assert sim(mission, b, "--leg-bus", log=True).returncode == 0
    assert a.read_bytes() == b.read_bytes()
    # the log too, LEG_ACTUATORS_n included: asv_sim stamps with the simulated time
    assert a.with_suffix(".lcm").read_bytes() == b.with_suffix(".lcm").read_bytes()
    r = sim(mission, c, "--leg-bus", "--leg-bus-topology", "per-leg", "--leg-bus-bitrate", "500k")
    assert r.returncode == 0, r.stderr
    assert sim(mission, off).returncode == 0
    assert base_columns(c) == off.read_text().splitlines()
    for leg in range(1, 7):
        assert f"leg{leg} " in r.stdout  # one line per bus


def short(tmp_path, dt, duration):
    sc = {
        "name": f"short_dt{dt}",
        "gait": "wave",
        "dt": dt,
        "duration": duration,
        "commands": [{"t": 0, "vx": 0.3, "vy": 0, "wz": 0}],
    }
    p = tmp_path / "short.json"
    p.write_text(json.dumps(sc))
    return p


def test_a_shared_bus_at_1khz_is_refused_with_its_figures_and_per_leg_buses_carry_it(sim_built, tmp_path):
    sc = short(tmp_path, 0.001, 0.5)
    r = sim(sc, tmp_path / "t.csv", "--leg-bus")
    assert r.returncode == 2
    assert "refused" in r.stderr and "%" in r.stderr, r.stderr
    r = sim(sc, tmp_path / "t.csv", "--leg-bus", "--leg-bus-topology", "per-leg")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(
    "args, says",
    [
        (["--leg-bus", "udp"], "inproc"),
        (["--leg-bus", "--leg-bus-topology", "ring"], "per-leg"),
        (["--leg-bus", "--leg-bus-bitrate", "2M"], "bit"),
        (["--leg-bus", "--engine", "memq"], "--engine inproc"),
    ],
)
def test_bad_leg_bus_options_are_refused_with_what_is_accepted(sim_built, tmp_path, args, says):
    r = sim(short(tmp_path, 0.01, 0.1), tmp_path / "t.csv", *args)
    assert r.returncode == 2
    assert says in r.stderr, r.stderr


def test_the_trace_bus_group_is_what_leg_actuators_said(sim_built, tmp_path):
    sc = short(tmp_path, 0.01, 3.0)
    out = tmp_path / "t.csv"
    r = sim(sc, out, "--leg-bus", log=True)
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    header = lines[0].split(",")
    expected = [f"leg{i}_bus_{c}" for i in range(1, 7) for c in BUS_COLUMNS]
    assert header[BASE_COLUMNS:] == expected
    # registered in docs/trace_format.md
    registry = (REPO / "docs" / "trace_format.md").read_text()
    assert "| 1 | bus |" in registry
    group = registry[registry.index("## The bus group") :]
    assert all(f"_{c}`" in group for c in BUS_COLUMNS)
    rows = {int(line.split(",")[77]): line.split(",") for line in lines[1:]}  # by tick (column 78)
    assert len(rows) == 300
    seen = 0
    for a in actuators(out.with_suffix(".lcm")):
        row = rows[a.tick]
        o = BASE_COLUMNS + (a.leg - 1) * len(BUS_COLUMNS)
        assert [float(v) for v in row[o : o + 6]] == [*a.measured, *a.tracking_error]
        assert int(row[o + 6]) == int(a.feedback_valid) and int(row[o + 7]) == a.status
        assert [int(v) for v in row[o + 10 : o + 18]] == [
            a.e2e_accepted, a.e2e_lost, a.e2e_repeated, a.e2e_wrong_sequence, a.e2e_bad_crc, a.e2e_format, a.clamped,
            a.missing_feedback,
        ]  # fmt: skip
        seen += 1
    assert seen == 6 * 300
    assert int(rows[300][BASE_COLUMNS + 10]) == 300  # leg 1: one accepted feedback per tick


def test_the_scenario_key_turns_the_bus_on_and_the_command_line_wins(sim_built, tmp_path):
    sc = json.loads(short(tmp_path, 0.001, 0.2).read_text())
    sc["leg_bus"] = {"topology": "per-leg", "bitrate": "1M"}
    p = tmp_path / "keyed.json"
    p.write_text(json.dumps(sc))
    out = tmp_path / "t.csv"
    r = sim(p, out)
    assert r.returncode == 0, r.stderr
    assert "leg bus (inproc, per-leg, 1 Mbit/s)" in r.stdout
    assert len(out.read_text().splitlines()[0].split(",")) == BASE_COLUMNS + 6 * len(BUS_COLUMNS)
    meta = json.loads(out.with_name(out.name + ".json").read_text())
    assert meta["scenario"]["leg_bus"] == {"topology": "per-leg", "bitrate": "1M"}
    # the command line's topology wins: a shared bus at 1 kHz is refused with the figures
    r = sim(p, out, "--leg-bus-topology", "shared")
    assert r.returncode == 2 and "refused" in r.stderr and "%" in r.stderr


@pytest.mark.parametrize(
    "leg_bus, says",
    [
        ({"topology": "ring"}, "leg_bus.topology"),
        ({"bitrate": 1000000}, "leg_bus.bitrate"),
        ({"speed": "1M"}, "unknown key in leg_bus"),
        ("udp", "leg_bus: expected an object"),
    ],
)
def test_a_bad_leg_bus_key_names_the_field(sim_built, tmp_path, leg_bus, says):
    sc = json.loads(short(tmp_path, 0.01, 0.1).read_text())
    sc["leg_bus"] = leg_bus
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(sc, indent=1))
    r = sim(p, tmp_path / "t.csv")
    assert r.returncode == 2
    assert says in r.stderr and "bad.json:" in r.stderr, r.stderr
