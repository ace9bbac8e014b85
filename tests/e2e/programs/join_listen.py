"""Joins a running set (asvctl.runs) and prints BODY_STATE (every 5th) and DRIVER_COMMAND as JSON lines.

.venv/bin/python tests/e2e/programs/join_listen.py RUN_ID
"""

import json
import sys

import lcm
from asv import body_state_t, driver_command_t
from asvctl import runs
from asvctl.lcm_tools.asvtypes import text

run = runs.select(sys.argv[1])
runs.enter(run)

lc = lcm.LCM(run.lcm_url)
n = [0]


def body(ch, data):
    n[0] += 1
    if n[0] % 5:
        return
    b = body_state_t.decode(data)
    print(
        json.dumps(
            {
                "ch": ch,
                "t": b.t,
                "tick": b.tick,
                "gait": b.gait,
                "mode": b.mode,
                "ordered_vx": b.ordered_rates[0],
                "vx": b.rates[0],
                "input_vx": b.input_vx,
                "input_source": b.input_source,
                "input_seq": b.input_seq,
                "x": b.position[0],
                "input_stop": b.input_stop,
            }
        ),
        flush=True,
    )


def cmd(ch, data):
    m = driver_command_t.decode(data)
    src = text(m.source)
    print(
        json.dumps(
            {"ch": ch, "seq": m.seq, "source": src, "vx": m.vx, "gait": m.gait, "reset": m.reset, "stop": m.stop}
        ),
        flush=True,
    )


lc.subscribe("BODY_STATE", body)
lc.subscribe("DRIVER_COMMAND", cmd)
print(json.dumps({"ch": "READY"}), flush=True)
while True:
    lc.handle_timeout(200)
