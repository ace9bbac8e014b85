"""Joins a running set and prints the HEARTBEAT counters of the named processes as one JSON line.

    .venv/bin/python -m asvctl.lcm_tools.heartbeats --run ID --names supervisor,leg1,... [--seconds 5]

Prints {name: {"pid", "received", "malformed", "rejected", "tick"}} with the first HEARTBEAT of each
name that arrives after the start (at most --seconds s; a name that sent none is missing). Used by
./asv reliability before and after its hostile-input run (docs/hostile_input.md).
"""

import argparse
import json
import sys
import time

from asvctl import runs
from asvctl.errors import AsvError


def main(argv=None):
    ap = argparse.ArgumentParser(prog="asvctl.lcm_tools.heartbeats", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", metavar="ID", help="the running set (default: the only one)")
    ap.add_argument("--names", required=True, metavar="A,B,...", help="heartbeat names to wait for")
    ap.add_argument("--seconds", type=float, default=5.0, metavar="S", help="wait at most S s (default 5)")
    a = ap.parse_args(argv)
    try:
        run = runs.select(a.run)
        runs.enter(run)  # before lcm opens a socket (and before any thread)
    except AsvError as e:
        print(f"heartbeats: {e}", file=sys.stderr)
        return e.exit_code
    import lcm
    from asv import heartbeat_t

    from asvctl.lcm_tools.asvtypes import text

    names = [n for n in a.names.split(",") if n]
    hb = {}

    def on_hb(channel, data):
        try:
            m = heartbeat_t.decode(data)
        except Exception:  # a malformed HEARTBEAT: not ours to count
            return
        hb[text(m.name)] = dict(pid=m.pid, received=m.received, malformed=m.malformed, rejected=m.rejected, tick=m.tick)

    lc = lcm.LCM(run.lcm_url)
    lc.subscribe("HEARTBEAT", on_hb)
    t0 = time.monotonic()
    while time.monotonic() - t0 < a.seconds and not all(n in hb for n in names):
        lc.handle_timeout(50)
    print(json.dumps(hb))
    return 0


if __name__ == "__main__":
    sys.exit(main())
