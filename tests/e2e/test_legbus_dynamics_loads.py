"""The leg bus's load frames carry the dynamics estimate's actuator loads with --dynamics (docs/dynamics.md "Forces
and the ZMP in the controller", docs/legbus.md "The load frame"): through asv_sim --leg-bus inproc --dynamics --log,
every Load_n frame (decoded with the bus's DBC) equals DYNAMICS.actuator_force of the leg for the last tick before
it, to the frame's resolution; without --dynamics the frames carry the static estimate, which differs."""

import json
import subprocess

import cantools
import lcm
from asv import can_frame_t, dynamics_t
from conftest import REPO, SIM

SCENARIO = {"gait": "wave", "dt": 0.01, "duration": 2.0, "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]}
RESOLUTION = {"F_D1": 0.5, "F_D2": 0.5, "Torque_Theta": 0.25}  # legbus/asv_legbus.dbc


def run(tmp_path, name, *args):
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(SCENARIO))
    log = tmp_path / f"{name}.lcmlog"
    r = subprocess.run([str(SIM), str(sc), "--leg-bus", "inproc", "--quiet", "--log", str(log), *args],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    db = cantools.database.load_file(str(REPO / "legbus" / "asv_legbus.dbc"))
    dyn, loads = {}, []
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel == "DYNAMICS":
            d = dynamics_t.decode(ev.data)
            dyn[d.tick] = d
        elif ev.channel == "CAN_FRAME":
            f = can_frame_t.decode(ev.data)
            if 0x281 <= f.id <= 0x286:  # Load_1 .. Load_6
                loads.append((f.utime, f.id - 0x280, db.decode_message(f.id, bytes(f.data[: f.dlc]))))
    return dyn, loads


def test_load_frames_carry_the_dynamics_loads(sim_built, tmp_path):
    dyn, loads = run(tmp_path, "dyn", "--dynamics")
    assert len(loads) == 120  # every 0.1 s, six legs, 2 s
    for utime, leg, m in loads:
        d = dyn[utime // 10000]  # the last tick before the frame (the frame goes out within the next tick)
        for k, name in enumerate(("F_D1", "F_D2", "Torque_Theta")):
            assert abs(m[name] - d.actuator_force[leg - 1][k]) <= RESOLUTION[name] / 2 + 1e-9, (utime, leg, name)
    _, static = run(tmp_path, "static")
    assert [(u, leg) for u, leg, _ in static] == [(u, leg) for u, leg, _ in loads]
    diff = max(abs(a["F_D1"] - b["F_D1"]) for (_, _, a), (_, _, b) in zip(static, loads))
    print(f"largest difference of F_d1 between the static estimate and the dynamics': {diff:.1f} N")
    assert diff > 100.0
