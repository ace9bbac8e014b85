"""The FTL turning envelope (docs/reproduction.md, "The turning envelope"): steering-point speed x heading,
both sides, per working volume; each run straight for max(20 s, 6 m / speed), then the heading held until
the body has turned 2*pi or 600 s have passed. The figures of each run come from the engine's metrics sink
(asv_sim --metrics); `bisect` finds each speed's heading limit."""

import math

import numpy as np
import pandas as pd

SPEEDS = (0.1, 0.2, 0.3, 0.5, 0.75, 1.0)  # [m/s]
# 20 magnitudes from 0.005 to 0.375 rad (the driver's range), geometric: the limits lie at small headings
MAGNITUDES = tuple(float(f"{h:.4g}") for h in np.geomspace(0.005, 0.375, 20))
QUICK_SPEEDS = (0.3, 1.0)
QUICK_MAGNITUDES = (0.01, 0.05, 0.375)
VOLUMES = ("constrained", "full")
STRAIGHT_MIN_S = 20.0  # [s] the straight lead-in: at least this long ...
STRAIGHT_DISTANCE = 6.0  # [m] ... and this far, so that the start-up foothold transient dies out
MAX_TURN_S = 600.0  # [s]
BISECT_TOLERANCE = 0.002  # [rad]
BODY_LENGTH = 3.10  # [m] the fore/aft hip distance (walk.h LENGTH)
STABLE = ("clean", "decel")

COLUMNS = [
    "working_volume",
    "speed",
    "heading",
    "side",
    "outcome",
    "radius_L",
    "decel_duty",
    "fail_kind",
    "fail_leg",
    "fail_deg",
    "fail_phase",
    "fail_t",
    "thesis_outcome",
    "thesis_fail_leg",
    "thesis_fail_deg",
    "first_cwv_leg",
    "first_cwv_deg",
    "first_cwv_face",
    "radius_method",
    "mean_sp_speed",
    "turned_deg",
    "dt",
    "steering_law",
    "period_law",
    "fail_detail",
    "key",
]


def straight_time(speed):
    return max(STRAIGHT_MIN_S, STRAIGHT_DISTANCE / speed)


def side_of(heading):
    return "left" if heading > 0 else "right"


def scenario(working_volume, speed, heading, dt=0.01, steering_law="centroid", period_law="listing"):
    """The scenario dict of one cell (docs/scenarios.md)."""
    t0 = straight_time(speed)
    t0 = round(round(t0 / dt) * dt, 9)  # the turn starts on a tick
    return {
        "name": f"turning {working_volume} v={speed:g} h={heading:+g}",
        "description": "FTL turning envelope cell: straight, then the heading held (docs/reproduction.md)",
        "gait": "ftl",
        "dt": dt,
        "duration": round(t0 + MAX_TURN_S + 2 * dt, 9),
        "working_volume": working_volume,
        "steering_law": steering_law,
        "period_law": period_law,
        "commands": [{"t": 0, "speed": speed, "heading": 0}, {"t": t0, "speed": speed, "heading": heading}],
    }


def _failure(m, kind, field):
    f = (m.get("failures") or {}).get(kind)
    return None if f is None else f.get(field)


def row(cell, m):
    """One CSV row from a cell (working_volume, speed, heading, dt, laws) and its metrics."""
    nan = float("nan")

    def num(v):
        return nan if v is None else v

    planning = (m.get("failures") or {}).get("planning")
    return {
        **cell,
        "side": side_of(cell["heading"]),
        "outcome": m["outcome"],
        "radius_L": num(m.get("radius_L")) if not m.get("radius_infinite") else math.inf,
        "decel_duty": num(m.get("decel_duty")),
        "fail_kind": m.get("fail_kind") or "",
        "fail_leg": m.get("fail_leg") or 0,
        "fail_deg": num(m.get("fail_deg")),
        "fail_phase": m.get("fail_phase") or "",
        "fail_t": num(m.get("fail_t")),
        "thesis_outcome": m["thesis_outcome"],
        "thesis_fail_leg": (planning or {}).get("leg") or 0,
        "thesis_fail_deg": nan if planning is None else planning["deg"],
        "first_cwv_leg": _failure(m, "cwv", "leg") or 0,
        "first_cwv_deg": num(_failure(m, "cwv", "deg")),
        "first_cwv_face": _failure(m, "cwv", "face") or "",
        "radius_method": m.get("radius_method", ""),
        "mean_sp_speed": num(m.get("mean_sp_speed")),
        "turned_deg": num(m.get("turned_deg")),
        "fail_detail": m.get("fail_detail") or "",
        "key": m.get("key", ""),
    }


def cells(volumes, speeds, magnitudes, dt=0.01, steering_law="centroid", period_law="listing"):
    out = []
    for wv in volumes:
        for v in speeds:
            for h in magnitudes:
                for sign in (1, -1):
                    out.append(
                        {
                            "working_volume": wv,
                            "speed": float(v),
                            "heading": sign * float(h),
                            "dt": float(dt),
                            "steering_law": steering_law,
                            "period_law": period_law,
                        }
                    )
    return out


def run_cells(runner, cell_list, what="turning"):
    scen = [
        scenario(c["working_volume"], c["speed"], c["heading"], c["dt"], c["steering_law"], c["period_law"])
        for c in cell_list
    ]
    metrics = runner.run(scen, what=what)
    df = pd.DataFrame([row(c, m) for c, m in zip(cell_list, metrics, strict=True)])
    return df[COLUMNS] if len(df) else pd.DataFrame(columns=COLUMNS)


def is_stable(outcome, rule="strict"):
    """rule 'strict': clean or decel; 'thesis': no planning fault."""
    return outcome in STABLE if rule == "strict" else outcome == "stable"


def bisect(runner, table, rule="strict", tolerance=BISECT_TOLERANCE, what="bisect"):
    """Each (volume, speed, side)'s heading limit: the largest magnitude below the first failing one, to
    `tolerance`, starting from the grid in `table` (its cells are reused). Returns (limits, runs) where
    limits has one row per (working_volume, speed, side): limit [rad] (0 when the smallest magnitude fails;
    the largest magnitude tested, with limit_reached False, when nothing fails), lo/hi, and the radius_L at
    lo; runs is the table of every bisection run."""
    col = "outcome" if rule == "strict" else "thesis_outcome"
    groups = []
    for (wv, v, side), g in table.groupby(["working_volume", "speed", "side"], sort=True):
        g = g.assign(mag=g.heading.abs()).sort_values("mag")
        lo, hi, lo_row = 0.0, None, None
        for _, r in g.iterrows():
            if is_stable(r[col], rule):
                lo, lo_row = r.mag, r
            else:
                hi = r.mag
                break
        base = g.iloc[0]
        groups.append({"wv": wv, "v": v, "side": side, "lo": lo, "hi": hi, "lo_row": lo_row, "base": base})
    runs = []
    while True:
        todo = [gr for gr in groups if gr["hi"] is not None and gr["hi"] - gr["lo"] > tolerance]
        if not todo:
            break
        batch = []
        for gr in todo:
            mid = float(f"{0.5 * (gr['lo'] + gr['hi']):.6g}")
            sign = 1 if gr["side"] == "left" else -1
            b = gr["base"]
            batch.append(
                {
                    "working_volume": gr["wv"],
                    "speed": float(gr["v"]),
                    "heading": sign * mid,
                    "dt": float(b["dt"]),
                    "steering_law": b.steering_law,
                    "period_law": b.period_law,
                }
            )
        res = run_cells(runner, batch, what=what)
        runs.append(res)
        for gr, (_, r) in zip(todo, res.iterrows(), strict=True):
            mag = abs(r.heading)
            if is_stable(r[col], rule):
                gr["lo"], gr["lo_row"] = mag, r
            else:
                gr["hi"] = mag
    limits = []
    for gr in groups:
        lr = gr["lo_row"]
        limits.append(
            {
                "working_volume": gr["wv"],
                "speed": gr["v"],
                "side": gr["side"],
                "rule": rule,
                "limit": gr["lo"],
                "limit_reached": gr["hi"] is not None,
                "lo": gr["lo"],
                "hi": math.nan if gr["hi"] is None else gr["hi"],
                "radius_L_at_limit": math.nan if lr is None else lr.radius_L,
                "outcome_at_limit": "" if lr is None else lr[col],
            }
        )
    allruns = pd.concat(runs, ignore_index=True) if runs else pd.DataFrame(columns=COLUMNS)
    return pd.DataFrame(limits), allruns


def tightest(table):
    """Per volume and side: the tightest clean and the tightest stable radius [L] with their cells."""
    out = []
    for (wv, side), g in table.groupby(["working_volume", "side"], sort=True):
        entry = {"working_volume": wv, "side": side}
        for name, ok in (("clean", ("clean",)), ("stable", STABLE)):
            s = g[g.outcome.isin(ok) & np.isfinite(g.radius_L)]
            if len(s):
                r = s.loc[s.radius_L.idxmin()]
                entry[f"{name}_radius_L"] = r.radius_L
                entry[f"{name}_speed"] = r.speed
                entry[f"{name}_heading"] = r.heading
            else:
                entry[f"{name}_radius_L"] = math.nan
                entry[f"{name}_speed"] = math.nan
                entry[f"{name}_heading"] = math.nan
        out.append(entry)
    return pd.DataFrame(out)


def failure_summary(table):
    """Per volume, side and fail_kind: runs, the failing legs (counts) and the degrees turned at the
    failure (median, max)."""
    f = table[table.outcome == "fail"]
    out = []
    for (wv, side, kind), g in f.groupby(["working_volume", "side", "fail_kind"], sort=True):
        legs = g.fail_leg.value_counts().to_dict()
        out.append(
            {
                "working_volume": wv,
                "side": side,
                "fail_kind": kind,
                "runs": len(g),
                "legs": ", ".join(f"leg {int(k) if k else '-'}: {n}" for k, n in sorted(legs.items())),
                "deg_median": float(g.fail_deg.median()),
                "deg_max": float(g.fail_deg.max()),
                "within_4_deg": int((g.fail_deg <= 4.0).sum()),
            }
        )
    return pd.DataFrame(out)
