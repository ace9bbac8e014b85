"""The hostile-input test's monitor: joins a running set (asvctl.runs.enter) and answers commands on stdin.

    .venv/bin/python tests/e2e/programs/hostile_monitor.py RUN_ID NAMES MAX_SECONDS

Joins the set's namespace; answers one JSON line per command line on stdin:
  snap             fresh heartbeats of every name (published after the request) + latest BODY_STATE
  events           every EVENT heard so far
  flood N RATE     N valid DRIVER_COMMANDs at RATE/s with changing rates; returns the last one
  cmd VX VY WZ     one DRIVER_COMMAND (floats, 'nan'/'inf' allowed); returns its seq
  quit
"""

import json
import math
import os
import selectors
import sys
import time

import lcm
from asv import body_state_t, driver_command_t, event_t, heartbeat_t
from asvctl import runs
from asvctl.lcm_tools.asvtypes import text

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
seq = [0]


def command(vx, vy, wz):
    seq[0] += 1
    c = driver_command_t()
    c.utime = int(time.time() * 1e6)
    c.seq = seq[0]
    src = b"hostile"
    c.source = list(src) + [0] * (24 - len(src))
    c.gait = driver_command_t.GAIT_WAVE
    c.vx = vx
    c.vy = vy
    c.wz = wz
    lc.publish("DRIVER_COMMAND", c.encode())
    return seq[0]


def pump(t):
    end = time.monotonic() + t
    while True:
        lc.handle_timeout(max(0, int((end - time.monotonic()) * 1000)))
        if time.monotonic() >= end:
            return


sel = selectors.DefaultSelector()
sel.register(lc.fileno(), selectors.EVENT_READ, "lcm")
sel.register(sys.stdin.fileno(), selectors.EVENT_READ, "stdin")
buf = b""
t_end = time.monotonic() + float(sys.argv[3])


def reply(d):
    sys.stdout.write(json.dumps(d) + "\n")
    sys.stdout.flush()


while time.monotonic() < t_end:
    for key, _ in sel.select(0.1):
        if key.data == "lcm":
            lc.handle_timeout(0)
            continue
        chunk = os.read(sys.stdin.fileno(), 4096)
        if not chunk:
            sys.exit(0)
        buf += chunk
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            w = line.decode().split()
            if not w:
                continue
            if w[0] == "quit":
                sys.exit(0)
            if w[0] == "snap":
                t0 = time.monotonic()
                while time.monotonic() - t0 < 5 and not all(n in hb and hb[n]["at"] > t0 for n in names):
                    pump(0.05)
                reply(
                    {
                        "hb": {n: hb.get(n) for n in names},
                        "body": dict(body),
                        "bad": bad["n"],
                        "fresh": all(n in hb and hb[n]["at"] > t0 for n in names),
                    }
                )
            elif w[0] == "events":
                reply({"events": events})
            elif w[0] == "flood":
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
                reply(last)
            elif w[0] == "cmd":
                reply({"seq": command(float(w[1]), float(w[2]), float(w[3]))})
