"""Watch a running set for the launcher: one JSON object per line on stdout.

  {"kind": "ready"}                                   subscribed
  {"kind": "heartbeat", "name", "pid", "state", "tick", "seq"}   first heartbeat of a name, a state
                                                      change, or a new pid (a restarted process)
  {"kind": "event", "severity", "code", "leg", "process", "tick", "t", "text"}   every EVENT
  {"kind": "status", "tick", "t", "dt", "run_ticks", "ticks_per_s", "late_leg_states", "warnings",
   "mode", "input_source", "x", "y", "yaw", "heartbeats": {name: seconds since last}}   every --interval s
  {"kind": "time", "t": T, "body_t", "tick"}          the first BODY_STATE with t >= T - 1e-9 (--at, notify_at)
  {"kind": "published", "id", "channel"}              a stdin command with an "id" was published
  {"kind": "error", "text"}                           a stdin command was refused

Commands on stdin, one JSON object per line (EOF on stdin ends the monitor):
  {"cmd": "event", "severity", "kind", "leg", "process", "tick", "text" [, "t"] [, "id"]}
      publishes asv.event_t on EVENT (utime now, latency -1 / NaN; tick and t default to the last
      BODY_STATE's)
  {"cmd": "fault_inject", "leg", "kind" (0 clear, 1 delay, 2 drop, 3 garble), "delay_s", "fraction",
   "seed", "source" [, "id"]}
      publishes asv.fault_inject_t on FAULT_INJECT (with --command-key FILE: signed, on FAULT_INJECT_SIGNED)
  {"cmd": "can_fault_inject", "fault": {"leg", "kind" (can_fault_inject_t.KIND_*), "joint", "fraction", "id",
   "duration_s", "seed", "source"} [, "id"]}
      (the request nested: its "id" is the babble's identifier) publishes asv.can_fault_inject_t on CAN_FAULT_INJECT (the leg bus's faults, docs/legbus.md "Faults")
  {"cmd": "notify_at", "t": T}    like --at T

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

import lcm
from asv import body_state_t, event_t, heartbeat_t

from asvctl.lcm_tools import asvtypes, command_auth, trust
from asvctl.lcm_tools.inject import can_fault_msg, event_msg, fault_msg


def parse_times(text):
    out = []
    for part in (text or "").split(","):
        part = part.strip()
        if part:
            v = float(part)
            if v != v:
                raise ValueError("NaN")
            out.append(v)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--interval", type=float, default=0.5)
    ap.add_argument(
        "--at",
        default="",
        metavar="T1,T2,...",
        help="simulated times [s] to report ({\"kind\": \"time\"}) when BODY_STATE reaches them",
    )
    ap.add_argument(
        "--command-key",
        metavar="FILE",
        help="sign the fault injections (source launcher) with the key in FILE (docs/security.md)",
    )
    a = ap.parse_args()
    try:
        publish_command = command_auth.publisher(a.command_key, "launcher")
    except command_auth.CommandKeyError as e:
        ap.error(str(e))
    try:
        pending = sorted(parse_times(a.at))
    except ValueError:
        ap.error(f"--at {a.at!r}: comma-separated numbers expected")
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
    event_order = trust.EventOrder()
    bodies = trust.BodyStream()  # hostile input: only BODY_STATE that fits the run (docs/security.md)
    refused = {"BODY_STATE": 0, "EVENT": 0}

    def on_hb(ch, data):
        try:
            m = heartbeat_t.decode(data)
        except Exception:
            return
        name = asvtypes.text(m.name)
        hb_last[name] = time.monotonic()
        if hb_state.get(name) != (m.state, m.pid):
            hb_state[name] = (m.state, m.pid)
            emit({"kind": "heartbeat", "name": name, "pid": m.pid, "state": m.state, "tick": m.tick, "seq": m.seq})

    def on_event(ch, data):
        try:
            m = event_t.decode(data)
        except Exception:
            return
        problem = trust.event_problem(m, int(time.time() * 1e6)) or event_order.take(m)
        if problem:
            refused["EVENT"] += 1
        emit(
            {
                "kind": "event",
                "trusted": problem is None,  # well formed and from the set (the launcher acts only on these)
                "severity": m.severity,
                "code": m.kind,
                "leg": m.leg,
                "process": asvtypes.text(m.process),
                "tick": m.tick,
                "t": m.t if m.t == m.t else None,
                "text": asvtypes.text(m.text),
            }
        )

    def on_body(ch, data):
        try:
            m = body_state_t.decode(data)
        except Exception:
            return
        if bodies.take(m, int(time.time() * 1e6)):
            refused["BODY_STATE"] += 1
            return
        now = time.monotonic()
        rate["win"].append((now, m.tick))
        while rate["win"] and now - rate["win"][0][0] > 2.0:
            rate["win"].pop(0)
        body.update(
            tick=m.tick,
            t=m.t,
            dt=m.dt,
            run_ticks=m.run_ticks,
            late_leg_states=m.late_leg_states,
            warnings=m.warnings,
            mode=m.mode,
            input_source=m.input_source,
            x=m.position[0],
            y=m.position[1],
            yaw=m.euler[2],
        )
        while pending and m.t >= pending[0] - 1e-9:
            emit({"kind": "time", "t": pending.pop(0), "body_t": m.t if m.t == m.t else None, "tick": m.tick})

    seq = [0]

    def command(line):
        try:
            c = json.loads(line)
            if not isinstance(c, dict):
                raise ValueError("not a JSON object")
            cmd = c.get("cmd")
            if cmd == "event":
                t = body.get("t", float("nan"))
                msg = event_msg(c, t_default=t if t is not None else float("nan"), tick_default=body.get("tick", -1))
                lc.publish("EVENT", msg.encode())
                channel = "EVENT"
            elif cmd == "fault_inject":
                seq[0] += 1
                publish_command(lc, "FAULT_INJECT", fault_msg(c, seq=seq[0]))
                channel = "FAULT_INJECT"
            elif cmd == "can_fault_inject":
                seq[0] += 1
                request = c["fault"]
                if not isinstance(request, dict):
                    raise ValueError("fault is not a JSON object")
                publish_command(lc, "CAN_FAULT_INJECT", can_fault_msg(request, seq=seq[0]))
                channel = "CAN_FAULT_INJECT"
            elif cmd == "notify_at":
                t = float(c["t"])
                if t != t:
                    raise ValueError("t is NaN")
                if body and body.get("t") is not None and body["t"] >= t - 1e-9:
                    emit({"kind": "time", "t": t, "body_t": body["t"], "tick": body.get("tick")})
                else:
                    pending.append(t)
                    pending.sort()
                return
            else:
                raise ValueError(f"unknown cmd {cmd!r} (event, fault_inject, can_fault_inject, notify_at)")
        except (ValueError, TypeError, KeyError, OverflowError) as e:
            emit({"kind": "error", "text": f"stdin command refused: {e}: {line[:200]!r}"})
            return
        if c.get("id") is not None:
            emit({"kind": "published", "id": c.get("id"), "channel": channel})

    lc.subscribe("HEARTBEAT", on_hb)
    lc.subscribe("EVENT", on_event)
    lc.subscribe("BODY_STATE", on_body)
    emit({"kind": "ready", "pid": os.getpid()})
    fd = lc.fileno()
    stdin_fd = sys.stdin.fileno()
    inbuf = b""
    next_status = time.monotonic() + a.interval
    while not stop:
        try:
            r, _, _ = select.select([fd, stdin_fd], [], [], max(0.0, next_status - time.monotonic()))
        except InterruptedError:
            continue
        if stdin_fd in r:
            data = os.read(stdin_fd, 65536)
            if not data:
                break
            inbuf += data
            *lines, inbuf = inbuf.split(b"\n")
            for ln in lines:
                if ln.strip():
                    command(ln.decode("utf-8", "replace"))
        if fd in r:
            lc.handle()
        now = time.monotonic()
        if now >= next_status:
            next_status = now + a.interval
            st = {"kind": "status", "heartbeats": {n: round(now - t, 2) for n, t in sorted(hb_last.items())}}
            st["refused"] = dict(refused)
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
