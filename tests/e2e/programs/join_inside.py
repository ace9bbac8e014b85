"""Joins a running set (asvctl.runs.enter), then runs a small LCM job and prints one JSON line.

    .venv/bin/python tests/e2e/programs/join_inside.py RUN_ID heartbeats|drive

heartbeats: the names and pids of the HEARTBEATs; drive: DRIVER_COMMANDs until BODY_STATE follows them.
"""

import json
import sys
import time

import lcm
from asv import body_state_t, driver_command_t, heartbeat_t
from asvctl import runs
from asvctl.lcm_tools.asvtypes import text

run = runs.select(sys.argv[1])
runs.enter(run)

lc = lcm.LCM(run.lcm_url)
job = sys.argv[2]
names = {}
state = {}


def hb(ch, data):
    m = heartbeat_t.decode(data)
    names[text(m.name)] = m.pid


def body(ch, data):
    b = body_state_t.decode(data)
    state.update(
        tick=b.tick,
        input_source=b.input_source,
        input_vx=b.input_vx,
        input_wz=b.input_wz,
        ordered_vx=b.ordered_rates[0],
        ordered_wz=b.ordered_rates[5],
        vx=b.rates[0],
        x=b.position[0],
    )


lc.subscribe("HEARTBEAT", hb)
lc.subscribe("BODY_STATE", body)
t0 = time.monotonic()
seq = 0
last = 0
result = None
while time.monotonic() - t0 < 20:
    lc.handle_timeout(50)
    if job == "heartbeats" and len(names) >= 9 and time.monotonic() - t0 > 1:
        result = {"names": names}
        break
    if job == "drive":
        if time.monotonic() - last > 0.2:
            last = time.monotonic()
            seq += 1
            c = driver_command_t()
            c.utime = int(time.time() * 1e6)
            c.seq = seq
            src = b"test"
            c.source = list(src) + [0] * (24 - len(src))
            c.gait = driver_command_t.GAIT_WAVE
            c.vx = 0.3
            c.wz = 0.05
            lc.publish("DRIVER_COMMAND", c.encode())
        if state.get("input_source") == 2 and abs(state.get("ordered_vx", 0) - 0.3) < 1e-9:
            result = dict(state, seq=seq)
            break
print(json.dumps({"result": result, "names": names, "state": state}), flush=True)
