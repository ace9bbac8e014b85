"""The wave gait over a grid of commands, for both period laws (docs/reproduction.md, "The wave grid").

Each cell is one command (vx, vy, wz) of the wave gait: |v| up to 1 m/s in eight directions, with yaw rates
up to the driver's 1 rad/s, and turns on the spot. Each run walks straight at PRIOR_VX from rest for CHANGE_T
seconds (a time in mid-stride), then the cell's command is given, and held for HOLD_S seconds. The figures
come from the engine's metrics sink over the whole run (it is not stopped at a decided outcome):

  min_margin        the smallest static stability margin of the run [m]
  cwv_after         ticks with a supporting foot outside its working volume after the change
  decel_ticks       ticks with deceleration active, over the run
  margin_after      the smallest static margin after the change [m]
"""

import math

import pandas as pd

SPEEDS = (0.25, 0.5, 0.75, 1.0)  # |v| [m/s]
DIRECTIONS = tuple(range(0, 360, 45))  # direction of v from body x [deg]
YAW_RATES = (0.0, 0.25, -0.5, 1.0)  # [rad/s] (the driver's range is +-1)
SPOT_YAW_RATES = (0.25, 0.5, -1.0, 1.0)  # turns on the spot [rad/s]
QUICK_CELLS = ((0.5, 0.2, 0.0), (1.0, 0.0, 0.0), (0.0, -0.75, 0.25), (-0.5, 0.5, 0.0))
PRIOR_VX = 0.5  # [m/s] before the change
CHANGE_T = 10.37  # [s] the change, in mid-stride
HOLD_S = 20.0  # [s] the cell's command held after it
PERIOD_LAWS = ("listing", "stability")
MIN_MARGIN_GOAL = 0.05  # [m]

COLUMNS = [
    "period_law",
    "vx",
    "vy",
    "wz",
    "speed",
    "direction_deg",
    "min_margin",
    "margin_after",
    "cwv_after",
    "cwv_ticks",
    "decel_ticks",
    "ticks",
    "planning",
    "key",
]


def grid(quick=False):
    """The cells: (vx, vy, wz) tuples."""
    if quick:
        return list(QUICK_CELLS)
    out = []
    for v in SPEEDS:
        for d in DIRECTIONS:
            a = math.radians(d)
            for wz in YAW_RATES:
                out.append((round(v * math.cos(a), 6) + 0.0, round(v * math.sin(a), 6) + 0.0, wz))
    out += [(0.0, 0.0, wz) for wz in SPOT_YAW_RATES]
    return out


def scenario(vx, vy, wz, period_law="listing", dt=0.01):
    """The scenario dict of one cell (docs/scenarios.md), run to its end (metrics_stop off)."""
    return {
        "name": f"wave grid vx={vx:+g} vy={vy:+g} wz={wz:+g} {period_law}",
        "description": "wave grid cell: straight from rest, then the cell's command in mid-stride "
        "(docs/reproduction.md)",
        "gait": "wave",
        "dt": dt,
        "duration": round(CHANGE_T + HOLD_S, 9),
        "working_volume": "constrained",
        "period_law": period_law,
        "commands": [{"t": 0, "vx": PRIOR_VX, "vy": 0, "wz": 0}, {"t": CHANGE_T, "vx": vx, "vy": vy, "wz": wz}],
        "_run": {"metrics_stop": False},
    }


def row(cell, law, m):
    vx, vy, wz = cell
    nan = float("nan")

    def num(v):
        return nan if v is None else v

    planning = (m.get("failures") or {}).get("planning")
    return {
        "period_law": law,
        "vx": vx,
        "vy": vy,
        "wz": wz,
        "speed": math.hypot(vx, vy),
        "direction_deg": math.degrees(math.atan2(vy, vx)) % 360.0 if (vx or vy) else nan,
        "min_margin": num(m.get("run_min_margin")),
        "margin_after": num(m.get("min_margin_after_change")),
        "cwv_after": m.get("cwv_ticks_after_change") or 0,
        "cwv_ticks": m.get("run_cwv_ticks") or 0,
        "decel_ticks": m.get("run_decel_ticks") or 0,
        "ticks": m.get("ticks") or 0,
        "planning": "" if planning is None else planning.get("detail", ""),
        "key": m.get("key", ""),
    }


def run_grid(runner, cells, laws=PERIOD_LAWS):
    specs = [(c, law) for law in laws for c in cells]
    metrics = runner.run([scenario(*c, period_law=law) for c, law in specs], what="wave-grid")
    df = pd.DataFrame([row(c, law, m) for (c, law), m in zip(specs, metrics, strict=True)])
    return df[COLUMNS] if len(df) else pd.DataFrame(columns=COLUMNS)


def summary(table):
    """Per law: the figures over the grid; and the issue's three goals for the stability law."""
    out = []
    for law, g in table.groupby("period_law", sort=False):
        out.append(
            {
                "period_law": law,
                "cells": len(g),
                "min_margin": float(g.min_margin.min()),
                "cells_margin_ge_0": int((g.min_margin >= 0.0).sum()),
                "cells_margin_ge_0.05": int((g.min_margin >= MIN_MARGIN_GOAL).sum()),
                "cells_cwv_after": int((g.cwv_after > 0).sum()),
                "cwv_after_ticks": int(g.cwv_after.sum()),
                "decel_ticks": int(g.decel_ticks.sum()),
                "cells_with_decel": int((g.decel_ticks > 0).sum()),
            }
        )
    return pd.DataFrame(out)


def goals(table):
    """The goals for the stability law against the listing's, cell by cell: a dict of figures."""
    lst = table[table.period_law == "listing"].set_index(["vx", "vy", "wz"])
    stb = table[table.period_law == "stability"].set_index(["vx", "vy", "wz"])
    both = lst.join(stb, lsuffix="_listing", rsuffix="_stability", how="inner")
    ok = both[both.min_margin_listing >= 0.0]
    return {
        "cells": len(both),
        "listing_margin_ge_0": len(ok),
        "stability_margin_ge_0.05_there": int((ok.min_margin_stability >= MIN_MARGIN_GOAL).sum()),
        "stability_min_margin_there": float(ok.min_margin_stability.min()) if len(ok) else math.nan,
        "margin_goal_met": bool(len(ok) and (ok.min_margin_stability >= MIN_MARGIN_GOAL).all()),
        "stability_cells_cwv_after": int((both.cwv_after_stability > 0).sum()),
        "listing_cells_cwv_after": int((both.cwv_after_listing > 0).sum()),
        "cwv_goal_met": bool((both.cwv_after_stability == 0).all()),
        "decel_ticks_listing": int(both.decel_ticks_listing.sum()),
        "decel_ticks_stability": int(both.decel_ticks_stability.sum()),
        "decel_goal_met": bool(both.decel_ticks_stability.sum() < both.decel_ticks_listing.sum()),
    }
