"""The leg bus's faults in process (docs/legbus.md "Faults"): one asv_sim --leg-bus run per CAN fault kind and gait,
with assertions on the detection tick from the observable one, the safe stop, the healthy feet's slip, the failed
leg's foot, the recovery and the resumed walk (figures by asvctl.reliability.can_faults from each run's LCM log);
the corrupt rule on both sides of its threshold; the refusals (a CAN kind without --leg-bus, bad entries)."""

import json
import subprocess

import pytest
from asvctl.reliability import can_faults as cf
from conftest import BUILD, SIM

N_100HZ = 8  # the corrupt rule's N at 100 Hz (docs/legbus.md "Faults": 0.1^8 x 360,000 < 0.01)
# with the bus on the plant moves on the quantised joints: a slip of a healthy foot is within 2.5e-4 m
# (docs/legbus.md "In the simulator"), as in a run without faults
SLIP_BOUND = 2.5e-4
# the kinds that last until the body stands (3 s > its ~2.3 s stop): a SAFE_STOP; bus-off (0.5 s) and babble
# (0.3 s) end while the body is still stopping, so the leg recovers and walking resumes before any standstill
SAFE_STOP = {"can-silence", "can-stuck", "can-corrupt", "can-stale"}


@pytest.fixture(scope="module")
def fault_free_slip(sim_built, tmp_path_factory):
    """The largest foot slip of the same walk with the bus on and no fault, per gait (the quantisation's)."""
    out = {}
    d = tmp_path_factory.mktemp("fault_free")
    for gait in cf.GAITS:
        sc = cf.scenario("can-silence", gait, name=f"fault_free_{gait}")
        sc["faults"] = []
        rc, _, err, log = cf.run_sim(str(SIM), sc, str(d))
        assert rc == 0, err
        out[gait] = max(max(v.slip) for v in cf.read_log(log)["veh"])
    return out


def run(tmp_path, kind, gait, leg=3, params=None, name=None):
    sc = cf.scenario(kind, gait, leg, params=params, name=name)
    rc, out, err, log = cf.run_sim(str(SIM), sc, str(tmp_path))
    assert rc == 0, err
    r = cf.analyse(cf.read_log(log), kind, leg, sc["faults"][0])
    r["stdout"] = out
    return r


@pytest.mark.parametrize("gait", cf.GAITS)
@pytest.mark.parametrize("kind", [k for k in cf.KINDS if k != "can-babble"])
def test_each_board_fault_is_detected_contained_and_recovered(sim_built, tmp_path, fault_free_slip, kind, gait):
    r = run(tmp_path, kind, gait)
    assert r["observable"] is not None, r
    if kind != "can-stuck":  # observable on the first tick the fault acts
        assert r["observable"] == r["injected"], r
    if kind == "can-corrupt":  # fraction 1: the N-th corrupt tick
        assert r["latency_ticks"] == N_100HZ, r
    else:
        assert 1 <= r["latency_ticks"] <= 3, r
    assert r["per_leg"][3]["supervisor_fault_tick"] == r["detected"], r  # MODE_FAULTY is a fault at once
    if kind in SAFE_STOP:
        assert r["safe_stop_tick"] is not None and r["safe_stop_tick"] < r["end_tick"], r
    assert r["healthy_legs"] == [1, 2, 4, 5, 6]
    assert r["healthy_slip_m"] <= min(SLIP_BOUND, fault_free_slip[gait] + 1e-12), r  # as without the fault
    if kind in (
        "can-silence",
        "can-busoff",
    ):  # locked: pre-operational after the reset (silent: no boot-up), or bus-off
        assert r["held_joint_motion"] is not None and r["held_joint_motion"] <= 1e-12, r
    assert r["recovered"] is not None and r["recovered"] >= r["end_tick"], r
    assert r["recovery_s"] <= 0.5, r
    assert r["walking_resumed_tick"] is not None, r
    assert r["faulty_at_end"] == [], r


@pytest.mark.parametrize("gait", cf.GAITS)
def test_a_babbling_node_fails_the_legs_only_while_the_flood_lasts(sim_built, tmp_path, gait):
    r = run(tmp_path, "can-babble", gait)
    flood_end = r["end_tick"]
    faulty = {n: p for n, p in r["per_leg"].items() if p["detected"] is not None}
    assert faulty, r  # on the shared bus at id 0x001 every leg's feedback starves
    for n, p in faulty.items():
        assert p["observable"] == r["injected"], (n, p)
        assert p["latency_ticks"] <= 3, (n, p)
        assert p["detected"] < flood_end, (n, p)
        assert p["recovered"] is not None and p["recovered"] >= flood_end, (n, p)
        assert (p["recovered"] - flood_end) * cf.DT <= 0.5, (n, p)
    assert r["faulty_at_end"] == [], r  # no leg faulty after the flood
    assert r["walking_resumed_tick"] is not None, r
    lat = {fid: (n, during, rest) for _, fid, n, during, rest in cf.babble_latencies(r["stdout"])}
    assert 0x001 in lat  # the flood itself
    # SYNC and the setpoints starve behind the flood (latencies of the flood's length, not a fraction of a tick), so
    # the feedback, sent after SYNC, mostly does not come: in the 40 ticks of the window a few frames of leg 3
    for fid in (0x080, 0x203):
        n, during, rest = lat[fid]
        assert during > 100 * rest and during > 0.05e6, (hex(fid), lat[fid])
    assert lat[0x183][0] < 10, lat[0x183]


def test_the_corrupt_rule_both_sides_of_its_threshold(sim_built, tmp_path):
    # fraction 1: on the N-th tick (above); fraction 0.1: counted, never a fault, over three seeds
    for seed in (1, 2, 3):
        params = {"fraction": 0.1, "seed": seed, "duration": 5.0}
        r = run(tmp_path, "can-corrupt", "wave", params=params, name=f"corrupt01_seed{seed}")
        assert r["detected"] is None, r
        assert r["observable"] is not None  # a bad CRC was counted
        assert r["actuator_fault_events"] == 0
        assert r["per_leg"][3]["supervisor_fault_tick"] is None


def write(tmp_path, faults, name="bad"):
    sc = cf.scenario("can-silence", "wave")
    sc["faults"] = faults
    p = tmp_path / f"{name}.json"
    p.write_text(json.dumps(sc))
    return p


def test_a_can_fault_without_the_leg_bus_is_refused(sim_built, tmp_path):
    p = write(tmp_path, [{"t": 1.0, "fault": "can-silence", "leg": 2}])
    r = subprocess.run([str(SIM), str(p), "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "faults[0]: can-silence acts on the leg bus" in r.stderr and "--leg-bus" in r.stderr, r.stderr


@pytest.mark.parametrize(
    "fault, says",
    [
        ({"t": 1, "fault": "can-stuck", "leg": 2, "joint": "d4"}, 'faults[0].joint: "d4" is not a joint'),
        ({"t": 1, "fault": "can-stuck", "leg": 2}, 'missing "joint"'),
        ({"t": 1, "fault": "can-corrupt", "leg": 2, "fraction": 2}, "faults[0].fraction: 2 is out of range"),
        ({"t": 1, "fault": "can-babble", "leg": 2}, 'missing "duration"'),
        ({"t": 1, "fault": "can-babble", "leg": 2, "duration": 1, "id": 4096}, "faults[0].id: 4096 is not accepted"),
        ({"t": 1, "fault": "can-busoff", "leg": 2, "duration": 0}, "faults[0].duration: 0 is out of range"),
        ({"t": 1, "fault": "can-silence", "leg": 2, "ms": 5}, '"ms" is accepted only with "fault": "delay"'),
    ],
)
def test_bad_can_fault_entries_name_the_field_and_what_is_accepted(sim_built, tmp_path, fault, says):
    p = write(tmp_path, [fault])
    r = subprocess.run([str(SIM), str(p), "--leg-bus", "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert says in r.stderr, r.stderr


def test_the_fault_table_lists_the_can_kinds_for_the_launcher(sim_built):
    out = subprocess.run(
        [str(BUILD / "bin" / "asv_supervisor"), "--fault-kinds"], capture_output=True, text=True, timeout=30
    )
    kinds = {k["name"]: k for k in json.loads(out.stdout)["kinds"]}
    for name in cf.KINDS:
        assert kinds[name]["leg_bus"] is True and kinds[name]["needs_fault_injection"] is True
        assert kinds[name]["inject_kind"] is None and kinds[name]["signal"] is None
    assert kinds["can-clear"]["can_inject_kind"] == 0
    joint = next(p for p in kinds["can-stuck"]["params"] if p["name"] == "joint")
    assert joint["choices"] == ["d1", "d2", "theta"]
    assert "can_inject_kind" not in kinds["drop"]  # the old kinds' entries are as they were


def test_at_1khz_the_corrupt_rule_takes_nine_ticks(sim_built, tmp_path):
    # 0.1^8 x 3.6e6 ticks per hour = 0.036 > 0.01: N = 9 at 1 kHz (per-leg buses: a shared one is refused there)
    sc = cf.scenario("can-corrupt", "wave", params={"fraction": 1.0, "duration": 0.5}, t=1.0, name="corrupt_1khz")
    sc["dt"], sc["duration"] = 0.001, 2.0
    rc, _, err, log = cf.run_sim(str(SIM), sc, str(tmp_path), extra=("--leg-bus-topology", "per-leg"))
    assert rc == 0, err
    r = cf.analyse(cf.read_log(log), "can-corrupt", 3, sc["faults"][0], dt=0.001)
    assert r["observable"] == r["injected"], r
    assert r["latency_ticks"] == 9, r
    assert r["recovered"] is not None and r["faulty_at_end"] == [], r
