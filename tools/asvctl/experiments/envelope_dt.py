"""The turning envelope at several ticks (docs/reproduction.md, "The time step"). The thesis, ch. V:
"Decreasing the display time interval extends the maximum magnitude of the command envelope, but only
marginally improves the permitted relative direction command input." So the two limits are reported apart:

  speed limit    the largest steering-point speed at which the straightest turn of the grid (its smallest
                 heading magnitude, on both sides) is stable, the speed bisected to 0.01 m/s between grid
                 speeds; capped by the driver's 1.0 m/s;
  heading limit  per speed and side, the bisected heading limit (turning.bisect), and its maximum over
                 speeds; by the strict rule and by the thesis's (planning faults only).
"""

import math

import pandas as pd

from . import turning as tr

DTS = (0.02, 0.01, 0.005)  # [s]
# every other magnitude of the turning grid, and its largest: the dt 0.01 runs are the turning sweep's (cached)
MAGNITUDES = tuple(tr.MAGNITUDES[::2]) + (tr.MAGNITUDES[-1],)
QUICK_MAGNITUDES = (0.01, 0.05)
SPEED_TOLERANCE = 0.01  # [m/s]


def _straightest_stable(table, wv, speed, mag, rule):
    col = "outcome" if rule == "strict" else "thesis_outcome"
    g = table[(table.working_volume == wv) & (table.speed == speed) & (table.heading.abs() == mag)]
    return len(g) > 0 and all(tr.is_stable(o, rule) for o in g[col])


def speed_limit(run, table, wv, dt, speeds, mag, rule="strict"):
    """(limit, reached): reached is False when every grid speed is stable (the limit is then the top speed)."""
    lo, hi = 0.0, None
    for v in speeds:
        if _straightest_stable(table, wv, v, mag, rule):
            lo = v
        else:
            hi = v
            break
    if hi is None:
        return lo, False
    while hi - lo > SPEED_TOLERANCE:
        mid = round(0.5 * (lo + hi), 4)
        res = tr.run_cells(run, tr.cells((wv,), (mid,), (mag,), dt), what=f"speed limit dt {dt:g}")
        if _straightest_stable(res, wv, mid, mag, rule):
            lo = mid
        else:
            hi = mid
    return lo, True


def study(run, volumes, dts, speeds, mags):
    """(summary, table, limits): one summary row per (volume, dt, rule)."""
    tables, limits, summary = [], [], []
    for dt in dts:
        table = tr.run_cells(run, tr.cells(volumes, speeds, mags, dt), what=f"envelope dt {dt:g}")
        tables.append(table)
        for rule in ("strict", "thesis"):
            lim, _ = tr.bisect(run, table, rule=rule, what=f"bisect dt {dt:g} ({rule})")
            lim["dt"] = dt
            limits.append(lim)
            for wv in volumes:
                lv = lim[lim.working_volume == wv]
                sl, reached = speed_limit(run, table, wv, dt, speeds, min(mags), rule)
                summary.append(
                    {
                        "working_volume": wv,
                        "dt": dt,
                        "rule": rule,
                        "speed_limit": sl,
                        "speed_limit_reached": reached,
                        "heading_limit_left": float(lv[lv.side == "left"].limit.max()),
                        "heading_limit_right": float(lv[lv.side == "right"].limit.max()),
                        "heading_limit": float(lv.limit.max()) if len(lv) else math.nan,
                    }
                )
    return pd.DataFrame(summary), pd.concat(tables, ignore_index=True), pd.concat(limits, ignore_index=True)
