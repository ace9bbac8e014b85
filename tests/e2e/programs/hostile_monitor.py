"""The hostile-input test's monitor: joins a running set (asvctl.runs.enter) and answers commands on stdin.

    .venv/bin/python tests/e2e/programs/hostile_monitor.py RUN_ID NAMES MAX_SECONDS

Joins the set's namespace; answers one JSON line per command line on stdin:
  snap             fresh heartbeats of every name (published after the request) + latest BODY_STATE
  events           every EVENT heard so far
  flood N RATE     N valid DRIVER_COMMANDs at RATE/s with changing rates; returns the last one
  cmd VX VY WZ     one DRIVER_COMMAND (floats, 'nan'/'inf' allowed); returns its seq
  quit
"""

import math
import sys
import time

import lcm
from asv import body_state_t, event_t, heartbeat_t
from asvctl import runs
from asvctl.lcm_tools.asvtypes import text
from line_server import DriverCommands, serve

run = runs.select(sys.argv[1])
runs.enter(run)

names = sys.argv[2].split(",")
lc = lcm.LCM(run.lcm_url)
hb, body, events, bad = {}, {}, [], {"n": 0}


def on_hb(ch, data):
    try:
        m = heartbeat_t.decode(data)
    except Exception:
        bad["n"] += 1
        return
    hb[text(m.name)] = dict(
        pid=m.pid,
        seq=m.seq,
        state=m.state,
        tick=m.tick,
        received=m.received,
        malformed=m.malformed,
        rejected=m.rejected,
        at=time.monotonic(),
    )


def on_body(ch, data):
    try:
        b = body_state_t.decode(data)
    except Exception:
        bad["n"] += 1
        return
    body.update(
        tick=b.tick,
        mode=b.mode,
        input_source=b.input_source,
        input_seq=b.input_seq,
        input_vx=b.input_vx,
        input_vy=b.input_vy,
        input_wz=b.input_wz,
        at=time.monotonic(),
    )


def on_event(ch, data):
    try:
        e = event_t.decode(data)
    except Exception:
        bad["n"] += 1
        return
    events.append(dict(kind=e.kind, severity=e.severity, process=text(e.process), text=text(e.text)))


lc.subscribe("HEARTBEAT", on_hb)
lc.subscribe("BODY_STATE", on_body)
lc.subscribe("EVENT", on_event)


commands = DriverCommands("hostile")


def command(vx, vy, wz):
    c = commands.next(vx, vy, wz)
    lc.publish("DRIVER_COMMAND", c.encode())
    return c.seq


def pump(t):
    end = time.monotonic() + t
    while True:
        lc.handle_timeout(max(0, int((end - time.monotonic()) * 1000)))
        if time.monotonic() >= end:
            return


def do(w):
    if w[0] == "snap":
        t0 = time.monotonic()
        while time.monotonic() - t0 < 5 and not all(n in hb and hb[n]["at"] > t0 for n in names):
            pump(0.05)
        return {
            "hb": {n: hb.get(n) for n in names},
            "body": dict(body),
            "bad": bad["n"],
            "fresh": all(n in hb and hb[n]["at"] > t0 for n in names),
        }
    if w[0] == "events":
        return {"events": events}
    if w[0] == "flood":
        n, rate = int(w[1]), float(w[2])
        t0 = time.monotonic()
        last = None
        for i in range(1, n + 1):
            while time.monotonic() - t0 < (i - 1) / rate:
                lc.handle_timeout(1)
            vx = round(0.4 * math.sin(i * 0.003), 6)
            vy = round(0.2 * math.cos(i * 0.005), 6)
            wz = round(0.1 * math.sin(i * 0.007), 6)
            last = dict(seq=command(vx, vy, wz), vx=vx, vy=vy, wz=wz)
            lc.handle_timeout(0)
        last["seconds"] = time.monotonic() - t0
        return last
    if w[0] == "cmd":
        return {"seq": command(float(w[1]), float(w[2]), float(w[3]))}
    return {"error": f"unknown command {w[0]!r}"}


serve(lc, do, sys.argv[3])
