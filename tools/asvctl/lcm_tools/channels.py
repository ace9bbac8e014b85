"""Listen to an LCM bus for S seconds and print a table of its channels (or --json).

  channel, message type (by the 8-byte fingerprint of the generated types), count, rate [Hz],
  mean size [bytes], kB/s

Run with the venv's python inside the set's namespace (./asv channels does that).
"""

import argparse
import json
import select
import signal
import sys
import time

import lcm

from asvctl.lcm_tools import asvtypes


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args()
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    lc = lcm.LCM(a.lcm_url)
    stats = {}

    def on_msg(ch, data):
        s = stats.get(ch)
        if s is None:
            s = stats[ch] = {"count": 0, "bytes": 0, "types": {}}
        s["count"] += 1
        s["bytes"] += len(data)
        t = asvtypes.type_of(data)
        tn = t.__name__ if t else ("?" + bytes(data[:8]).hex() if len(data) >= 8 else "?")
        s["types"][tn] = s["types"].get(tn, 0) + 1

    lc.subscribe(".*", on_msg)
    t0 = time.monotonic()
    end = t0 + a.seconds
    fd = lc.fileno()
    while not stop:
        left = end - time.monotonic()
        if left <= 0:
            break
        try:
            r, _, _ = select.select([fd], [], [], left)
        except InterruptedError:
            continue
        if r:
            lc.handle()
    secs = max(time.monotonic() - t0, 1e-9)
    rows = []
    for ch in sorted(stats):
        s = stats[ch]
        types = sorted(s["types"].items(), key=lambda kv: -kv[1])
        rows.append(
            {
                "channel": ch,
                "type": "/".join(t for t, _ in types),
                "count": s["count"],
                "rate_hz": s["count"] / secs,
                "mean_bytes": s["bytes"] / s["count"],
                "kB_s": s["bytes"] / secs / 1000.0,
            }
        )
    if a.json:
        print(json.dumps({"seconds": secs, "channels": rows}))
        return 0 if not stop else 130
    if not rows:
        print(f"no messages in {secs:.1f} s on {a.lcm_url}")
        return 0 if not stop else 130
    w = max(7, max(len(r["channel"]) for r in rows))
    tw = max(4, max(len(r["type"]) for r in rows))
    print(f"{'channel':<{w}}  {'type':<{tw}}  {'count':>7}  {'rate Hz':>8}  {'mean B':>7}  {'kB/s':>8}")
    for r in rows:
        print(
            f"{r['channel']:<{w}}  {r['type']:<{tw}}  {r['count']:>7}  {r['rate_hz']:>8.1f}  "
            f"{r['mean_bytes']:>7.0f}  {r['kB_s']:>8.2f}"
        )
    total = sum(r["count"] for r in rows)
    print(f"{len(rows)} channels, {total} messages in {secs:.1f} s")
    return 0 if not stop else 130


if __name__ == "__main__":
    sys.exit(main())
