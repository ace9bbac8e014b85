#!/usr/bin/env python3
"""Walking properties of a trace (the checks the walking-core tests assert), as figures.

usage: .venv/bin/python -m asvctl.trace_properties SCENARIO.json TRACE.csv [SCENARIO.json TRACE.csv ...]
Prints one Markdown row per trace: worst earth-frame motion of a supporting foot, ticks without a
full supporting tripod, minimum stability margin, FTL following error, and the distance (or yaw)
against the first-order filter's prediction. Standard library only.
"""

import csv
import json
import math
import sys

TRIPODS = ((1, 4, 5), (2, 3, 6))
# axis of a single-command scenario -> the filter time constant of that axis (constants of docs/conventions.md)
TAU = {"vx": 0.25, "vy": 0.5, "speed": 0.25, "wz": 0.5}


class Trace:
    """A trace CSV as columns of floats (gait as text)."""

    def __init__(self, path):
        with open(path, newline="") as f:
            reader = csv.reader(f)
            self.header = next(reader)
            rows = list(reader)
        self.rows = len(rows)
        self.cols = {}
        for j, name in enumerate(self.header):
            vals = [r[j] for r in rows]
            self.cols[name] = vals if name == "gait" else [float(v) for v in vals]

    def __getitem__(self, name):
        return self.cols[name]

    def foot(self, leg, frame, k):
        p = f"leg{leg}_{frame}"
        return (self.cols[p + "x"][k], self.cols[p + "y"][k], self.cols[p + "z"][k])

    def state(self, leg, k):
        return int(self.cols[f"leg{leg}_state"][k])


def reset_rows(scenario, ticks):
    """Row indices (0-based) of the ticks in which a reset became active."""
    dt, out = scenario["dt"], set()
    for c in scenario["commands"]:
        if c.get("reset"):
            out.add(next(k for k in range(1, ticks + 1) if (k - 1) * dt >= c["t"] - 1e-9) - 1)
    return out


def support_slip(tr, resets):
    """Largest earth-frame motion of a foot between two consecutive support ticks [m]."""
    worst = 0.0
    for leg in range(1, 7):
        for k in range(1, tr.rows):
            if k not in resets and tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 0:
                worst = max(worst, math.dist(tr.foot(leg, "e", k), tr.foot(leg, "e", k - 1)))
    return worst


def ticks_without_tripod(tr):
    return [k + 1 for k in range(tr.rows) if not any(all(tr.state(l, k) == 0 for l in t) for t in TRIPODS)]


def grounded_support_error(tr):
    """Largest |z| of a foot of a fully supporting tripod [m]."""
    worst = 0.0
    for k in range(tr.rows):
        for tri in TRIPODS:
            if all(tr.state(l, k) == 0 for l in tri):
                worst = max([worst] + [abs(tr.foot(l, "e", k)[2]) for l in tri])
    return worst


def _touchdowns(tr, leg):
    out, start = [], None
    for k in range(1, tr.rows):
        if tr.state(leg, k) == 2 and tr.state(leg, k - 1) != 2:
            start = k
        if tr.state(leg, k) == 0 and tr.state(leg, k - 1) == 3:
            out.append((k, start, tr.foot(leg, "e", k)))
    return out


def _liftoffs(tr, leg):
    return [
        (k, tr.foot(leg, "e", k - 1)) for k in range(1, tr.rows) if tr.state(leg, k) != 0 and tr.state(leg, k - 1) == 0
    ]


def ftl_follow_error(tr, resets):
    """(count, worst distance [m]) of FTL touchdowns of legs 3..6 from where the leg two numbers
    ahead last stood before the transfer began. The first following step after a (re)start uses
    init.c's old foothold, where nobody stood, and is not counted."""
    resets = sorted(resets)
    count, worst = 0, 0.0
    for leg in (3, 4, 5, 6):
        lead = _liftoffs(tr, leg - 2)
        for k, start, pos in _touchdowns(tr, leg):
            if tr["gait"][k] not in ("ftl", "creep") or start is None:  # creep keeps the FTL chain
                continue
            since = max([r for r in resets if r <= start], default=-1)
            prior = [p for (lk, p) in lead if since < lk <= start]
            if prior:
                worst = max(worst, math.dist(pos, prior[-1]))
                count += 1
    return count, worst


def filter_prediction(scenario, tr):
    """For a one-command scenario: (what, measured, predicted) where the prediction is
    rate x (duration - tau), tau the filter constant of that axis; else None."""
    cmds = scenario["commands"]
    if len(cmds) != 1:
        return None
    c, d = cmds[0], scenario["duration"]
    if c.get("wz"):
        return ("yaw rad", tr["yaw"][-1], c["wz"] * (d - TAU["wz"]))
    for key in ("vx", "vy", "speed"):
        if c.get(key):
            return ("distance m", math.hypot(tr["x"][-1], tr["y"][-1]), abs(c[key]) * (d - TAU[key]))
    return None


def report(scenario_path, trace_path):
    with open(scenario_path) as f:
        sc = json.load(f)
    tr = Trace(trace_path)
    resets = reset_rows(sc, tr.rows)
    n, follow = ftl_follow_error(tr, resets)
    return {
        "name": sc.get("name", scenario_path),
        "ticks": tr.rows,
        "slip": support_slip(tr, resets),
        "no_tripod": len(ticks_without_tripod(tr)),
        "ground": grounded_support_error(tr),
        "min_margin": min(tr["margin"]),
        "follow_n": n,
        "follow": follow,
        "prediction": filter_prediction(sc, tr),
    }


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        sys.exit(__doc__)
    print(
        "| scenario | ticks | support slip max (m) | ticks w/o tripod | min margin (m) | FTL follow: n, max (m) | filter check |"
    )
    print("|---|---|---|---|---|---|---|")
    for sc, tr in zip(argv[::2], argv[1::2]):
        r = report(sc, tr)
        fol = f"{r['follow_n']}, {r['follow']:.1e}" if r["follow_n"] else "-"
        p = r["prediction"]
        chk = f"{p[0]}: {p[1]:.4f} vs {p[2]:.4f} ({100 * (p[1] - p[2]) / p[2]:+.2f} %)" if p else "-"
        print(
            f"| {r['name']} | {r['ticks']} | {r['slip']:.1e} | {r['no_tripod']} | {r['min_margin']:.3f} | {fol} | {chk} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
