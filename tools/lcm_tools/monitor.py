"""Watch a running set for the launcher: one JSON object per line on stdout.

  {"kind": "ready"}                                   subscribed
  {"kind": "heartbeat", "name", "pid", "state", "tick", "seq"}   first heartbeat of a name, or a state change
  {"kind": "event", "severity", "code", "leg", "process", "tick", "t", "text"}   every EVENT
  {"kind": "status", "tick", "t", "dt", "run_ticks", "ticks_per_s", "late_leg_states", "warnings",
   "mode", "input_source", "x", "y", "yaw", "heartbeats": {name: seconds since last}}   every --interval s

Run inside the set's namespace with the venv's python; ends when stdin closes (the launcher is gone)
or on SIGTERM/SIGINT.
"""
import argparse
import json
import os
import select
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import asvtypes  # noqa: E402
import lcm  # noqa: E402
from asv import body_state_t, event_t, heartbeat_t  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--interval", type=float, default=0.5)
    a = ap.parse_args()
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    out = sys.stdout

    def emit(d):
        out.write(json.dumps(d, allow_nan=False, default=str) + "\n")
        out.flush()

    lc = lcm.LCM(a.lcm_url)
    hb_state = {}
    hb_last = {}
    body = {}
    rate = {"first": None, "n": 0, "win": []}

    def on_hb(ch, data):
        try:
            m = heartbeat_t.decode(data)
        except Exception:
            return
        name = asvtypes.text(m.name)
        hb_last[name] = time.monotonic()
        if hb_state.get(name) != m.state:
            hb_state[name] = m.state
            emit({"kind": "heartbeat", "name": name, "pid": m.pid, "state": m.state, "tick": m.tick,
                  "seq": m.seq})

    def on_event(ch, data):
        try:
            m = event_t.decode(data)
        except Exception:
            return
        emit({"kind": "event", "severity": m.severity, "code": m.kind, "leg": m.leg,
              "process": asvtypes.text(m.process), "tick": m.tick,
              "t": m.t if m.t == m.t else None, "text": asvtypes.text(m.text)})

    def on_body(ch, data):
        try:
            m = body_state_t.decode(data)
        except Exception:
            return
        now = time.monotonic()
        rate["win"].append((now, m.tick))
        while rate["win"] and now - rate["win"][0][0] > 2.0:
            rate["win"].pop(0)
        body.update(tick=m.tick, t=m.t, dt=m.dt, run_ticks=m.run_ticks, late_leg_states=m.late_leg_states,
                    warnings=m.warnings, mode=m.mode, input_source=m.input_source,
                    x=m.position[0], y=m.position[1], yaw=m.euler[2])

    lc.subscribe("HEARTBEAT", on_hb)
    lc.subscribe("EVENT", on_event)
    lc.subscribe("BODY_STATE", on_body)
    emit({"kind": "ready", "pid": os.getpid()})
    fd = lc.fileno()
    stdin_fd = sys.stdin.fileno()
    next_status = time.monotonic() + a.interval
    while not stop:
        try:
            r, _, _ = select.select([fd, stdin_fd], [], [], max(0.0, next_status - time.monotonic()))
        except InterruptedError:
            continue
        if stdin_fd in r:
            if not os.read(stdin_fd, 4096):
                break
        if fd in r:
            lc.handle()
        now = time.monotonic()
        if now >= next_status:
            next_status = now + a.interval
            st = {"kind": "status", "heartbeats": {n: round(now - t, 2) for n, t in sorted(hb_last.items())}}
            if body:
                w = rate["win"]
                tps = (w[-1][1] - w[0][1]) / (w[-1][0] - w[0][0]) if len(w) >= 2 and w[-1][0] > w[0][0] else 0.0
                st.update(body, ticks_per_s=round(tps, 1))
                for k in ("x", "y", "yaw", "t"):
                    if st[k] != st[k] or st[k] in (float("inf"), float("-inf")):
                        st[k] = None
            emit(st)


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:
        pass
