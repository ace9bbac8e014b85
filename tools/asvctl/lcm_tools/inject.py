"""Publish a fault-injection EVENT and/or a FAULT_INJECT message on a running set (docs/fault_tolerance.md).

  inject.py --lcm-url URL [--event JSON] [--fault JSON] [--can-fault JSON] [--body-wait S] [--command-key FILE]

--event {"severity", "kind", "leg", "process", "tick", "t", "text"}  -> asv.event_t on EVENT
--fault {"leg", "kind", "delay_s", "fraction", "seed", "source", "seq"} -> asv.fault_inject_t on FAULT_INJECT
--can-fault {"leg", "kind", "joint", "fraction", "id", "duration_s", "seed", "source", "seq"}
            -> asv.can_fault_inject_t on CAN_FAULT_INJECT (the leg bus's faults, docs/legbus.md "Faults")
--command-key FILE: the FAULT_INJECT / CAN_FAULT_INJECT go signed (source "asv fault") on FAULT_INJECT_SIGNED /
CAN_FAULT_INJECT_SIGNED, as a set started with ./asv up --command-key takes them (docs/security.md).
The event is published first (an injection is announced before it acts); its tick and t are those
of the newest BODY_STATE heard within --body-wait s (default 0.3; none: -1 / NaN) unless given.
Prints one JSON line with what was published. Run inside the set's namespace with the venv's python (./asv fault does that).
The builders event_msg(), fault_msg() and can_fault_msg() are shared with monitor.py.
"""

import argparse
import json
import math
import sys
import time

from asv import event_t, fault_inject_t

FAULT_KINDS = {"clear": 0, "delay": 1, "drop": 2, "garble": 3}


def text_field(s, n):
    """s as a NUL-padded int8 array of n bytes (at most n-1 bytes of text)."""
    b = str(s or "").encode("utf-8")[: n - 1]
    return [(x - 256 if x > 127 else x) for x in b] + [0] * (n - len(b))


def _int(d, key, default):
    v = d.get(key, default)
    return default if v is None else int(v)


def _float(d, key, default):
    v = d.get(key, default)
    return default if v is None else float(v)


def event_msg(d, t_default=math.nan, tick_default=-1):
    """asv.event_t from a dict (see the module doc); utime now, latency -1 / NaN."""
    m = event_t()
    m.utime = int(time.time() * 1e6)
    m.tick = _int(d, "tick", tick_default)
    m.t = _float(d, "t", t_default)
    m.severity = _int(d, "severity", event_t.SEV_WARNING)
    m.kind = _int(d, "kind", event_t.KIND_FAULT_INJECTED)
    m.leg = _int(d, "leg", 0)
    m.process = text_field(d.get("process", ""), 24)
    m.latency_ticks = -1
    m.latency_s = math.nan
    m.text = text_field(d.get("text", ""), 200)
    return m


def fault_msg(d, seq=0):
    """asv.fault_inject_t from a dict; kind may be a number or clear/delay/drop/garble."""
    m = fault_inject_t()
    m.utime = int(time.time() * 1e6)
    m.seq = _int(d, "seq", seq)
    m.leg = _int(d, "leg", 0)
    k = d.get("kind", 0)
    m.kind = FAULT_KINDS[k] if isinstance(k, str) else int(k)
    m.delay_s = _float(d, "delay_s", 0.0)
    m.fraction = _float(d, "fraction", 0.0)
    m.seed = _int(d, "seed", 0)
    m.source = text_field(d.get("source", ""), 24)
    return m


def can_fault_msg(d, seq=0):
    """asv.can_fault_inject_t from a dict (kind: a can_fault_inject_t.KIND_* number)."""
    from asv import can_fault_inject_t

    m = can_fault_inject_t()
    m.utime = int(time.time() * 1e6)
    m.seq = _int(d, "seq", seq)
    m.kind = _int(d, "kind", 0)
    m.leg = _int(d, "leg", 0)
    m.joint = _int(d, "joint", 0)
    m.fraction = _float(d, "fraction", 0.0)
    m.id = _int(d, "id", 1)
    m.duration_s = _float(d, "duration_s", 0.0)
    m.seed = _int(d, "seed", 1)
    m.source = text_field(d.get("source", ""), 24)
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--event", metavar="JSON")
    ap.add_argument("--fault", metavar="JSON")
    ap.add_argument("--can-fault", metavar="JSON")
    ap.add_argument("--body-wait", type=float, default=0.3, metavar="S")
    ap.add_argument("--command-key", metavar="FILE", help="sign the fault injections with the key in FILE")
    a = ap.parse_args()
    import lcm
    from asv import body_state_t

    from asvctl.lcm_tools import command_auth

    try:
        publish_command = command_auth.publisher(a.command_key, "asv fault")
    except command_auth.CommandKeyError as e:
        print(f"inject.py: {e}", file=sys.stderr)
        return 2

    lc = lcm.LCM(a.lcm_url)
    done = {}
    try:
        ev = json.loads(a.event) if a.event else None
        fi = json.loads(a.fault) if a.fault else None
        cf = json.loads(a.can_fault) if a.can_fault else None
        body = {}
        if ev is not None and a.body_wait > 0 and ("tick" not in ev or "t" not in ev):

            def on_body(ch, data):
                try:
                    m = body_state_t.decode(data)
                except Exception:
                    return
                body.update(tick=m.tick, t=m.t)

            sub = lc.subscribe("BODY_STATE", on_body)
            deadline = time.monotonic() + a.body_wait
            while not body and time.monotonic() < deadline:
                lc.handle_timeout(max(1, int((deadline - time.monotonic()) * 1000)))
            lc.unsubscribe(sub)
        if ev is not None:
            lc.publish(
                "EVENT", event_msg(ev, t_default=body.get("t", math.nan), tick_default=body.get("tick", -1)).encode()
            )
            done["event"] = ev
        if fi is not None:
            publish_command(lc, "FAULT_INJECT", fault_msg(fi, seq=int(time.time() * 1e3) & 0x7FFFFFFF))
            done["fault_inject"] = fi
        if cf is not None:
            publish_command(lc, "CAN_FAULT_INJECT", can_fault_msg(cf, seq=int(time.time() * 1e3) & 0x7FFFFFFF))
            done["can_fault_inject"] = cf
    except (ValueError, TypeError, KeyError) as e:
        print(f"inject.py: bad argument: {e}", file=sys.stderr)
        return 2
    print(json.dumps(done), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
