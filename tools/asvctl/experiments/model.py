"""The envelope model of docs/reproduction.md (section 3), in two parts. Every constant is the listing's;
none is fitted to sweep results.

1. The settled turn in closed form (`steady_turn`, `settled_bound`): where the footholds chosen by the front
   legs fall in the middle and rear legs' volumes in a turn of a given radius, and which foot leaves its
   volume first. It names the foot and the face, but the radius at which that settled foot reaches its face
   is only a lower bound of the limit (35-40 % below the sweep's): the runs fail in the turn's entry, not in
   the settled turn.
2. The cycle-to-cycle recursion (`recursion.py`): the listing's rules that move footholds and the body in
   the plane, iterated from the straight walk through the turn's entry until the turn is complete or a foot
   leaves its volume. `predict()` bisects its heading limit per volume, speed and side and reports the
   smallest stable radius and the failing foot.

Constants of part 1:

  HALFLENGTH 1.55 m, LENGTH 3.10 m, proj_dist = 0.21666 * LENGTH   ft_traj.c, the front footholds
  foothold lines y = +-0.82 m                                       ft_traj.c (L3181/L3193)
  the working volumes' x faces (init.c; full: every face 0.175 m out)  working_volume.cpp, docs/conventions.md
  support ends (tmin - 0.1 s) before a foot would leave its volume  opt_period.c
  tripods (1, 4, 5) and (2, 3, 6); FTL: leg i steps into the foothold leg i-2 left   init.c, ft_traj.c

The settled turn: the body turns about a centre R to the inside, abeam its centre. An earth-fixed point at
body lateral y moves backwards in the body frame at v (R - y) / R: on the inner foothold line at u_in = v (R -
0.82) / R, on the outer at u_out = v (R + 0.82) / R. A front leg chooses its foothold at its first transfer
tick, at body x_sel = HALFLENGTH + d cos(hd) - (y_line - d sin(hd)) tan(hd) (hd = atan(HALFLENGTH / R), the
steering point's heading about that centre); the leg behind steps into it when it has been left.

Tripod A = (1, 4, 5) supports for a while B = (2, 3, 6) transfers, then B supports for b while A transfers.
Following one foothold down the inner chain of a left turn (legs 1 (A), 3 (B), 5 (A)): leg 1 lifts at
x_sel - u (a + b); leg 3 lands on it a + b later and lifts after its support b: x_sel - u (2a + 3b); leg 5
lands on that a + b later: x_td5 = x_sel_in - u_in (3a + 4b). The outer chain (2 (B), 4 (A), 6 (B)) is the
same with a and b exchanged. The period law ends each tripod's support at its first foot to reach its rear
face (x_min, plus 0.1 s of travel); a and b are the fixed point of those six conditions. In a turn the
outer feet move faster, so tripod B (with two outer legs, 2 and 6) is cut short by the outer rear foot: b < a.
The inner middle leg 3, in tripod B, then lifts early and leaves its foothold further forward; the inner rear
leg 5 lands on it one cycle later, further forward than in straight walking. The turn fails when that is ahead
of the rear volume's front face x_max: the inner rear foot stands outside its volume (con_work_vol.c). By
symmetry a right turn fails with leg 6.
"""

import math

import pandas as pd

from . import recursion
from . import turning as tr

HALFLENGTH = 1.55  # [m] walk.h
LENGTH = 3.10  # [m] walk.h
PROJ_DIST = 0.21666 * LENGTH  # [m] ft_traj.c
Y_LINE = 0.82  # [m] ft_traj.c: the FTL foothold lines
TMIN_MARGIN = 0.1  # [s] opt_period.c
X_FACES = {"front": (0.95, 2.15), "middle": (-0.60, 0.60), "rear": (-2.15, -0.95)}  # [m] init.c (min, max)
GROWTH = {"constrained": 0.0, "full": 0.175}  # [m] the full volume (docs/conventions.md)
INNER_REAR = {"left": 5, "right": 6}  # a left turn (heading > 0) has its centre on the left


def x_select(radius, inner):
    """ft_traj.c's front foothold x [m], body frame, in a turn of radius `radius` [m]."""
    hd = math.atan(HALFLENGTH / radius)
    y = Y_LINE if inner else -Y_LINE  # in the frame of a left turn
    return HALFLENGTH + PROJ_DIST * math.cos(hd) - (y - PROJ_DIST * math.sin(hd)) * math.tan(hd)


def steady_turn(radius, working_volume="constrained", speed=0.3):
    """The model's steady turn at `radius` [m] (a left turn; a right one is its mirror image): the supports a
    (tripod 1, 4, 5) and b (2, 3, 6) [s], and every touchdown and lift-off x [m] in the body frame."""
    g = GROWTH[working_volume]
    fmin, mmin, rmin = X_FACES["front"][0] - g, X_FACES["middle"][0] - g, X_FACES["rear"][0] - g
    ui, uo = speed * (radius - Y_LINE) / radius, speed * (radius + Y_LINE) / radius
    xi, xo = x_select(radius, True), x_select(radius, False)
    m = TMIN_MARGIN
    a = b = 1.0
    for _ in range(400):  # the fixed point of the period law's six conditions (a damped iteration)
        a_new = min(
            (xi - fmin - m * ui) / ui - b,  # leg 1 (inner front)
            ((xo - mmin - m * uo) / uo - 2 * b) / 3,  # leg 4 (outer middle)
            (xi - rmin - m * ui) / ui / 4 - b,  # leg 5 (inner rear)
        )
        b_new = min(
            (xo - fmin - m * uo) / uo - a,  # leg 2 (outer front)
            ((xi - mmin - m * ui) / ui - 2 * a) / 3,  # leg 3 (inner middle)
            (xo - rmin - m * uo) / uo / 4 - a,  # leg 6 (outer rear)
        )
        a, b = 0.5 * (a + a_new), 0.5 * (b + b_new)
    s = {"a": a, "b": b}
    s["lo1"] = xi - ui * (a + b)
    s["td3"] = s["lo1"] - ui * (a + b)
    s["lo3"] = s["td3"] - ui * b
    s["td5"] = s["lo3"] - ui * (a + b)
    s["lo5"] = s["td5"] - ui * a
    s["lo2"] = xo - uo * (a + b)
    s["td4"] = s["lo2"] - uo * (a + b)
    s["lo4"] = s["td4"] - uo * a
    s["td6"] = s["lo4"] - uo * (a + b)
    s["lo6"] = s["td6"] - uo * b
    s["td1"] = xi - ui * b
    s["td2"] = xo - uo * a
    return s


def _first_out(radius, working_volume, speed):
    """The first touchdown ahead of its volume's front face in the model's steady turn, or None."""
    g = GROWTH[working_volume]
    s = steady_turn(radius, working_volume, speed)
    for leg, key, part in ((5, "td5", "rear"), (6, "td6", "rear"), (3, "td3", "middle"), (4, "td4", "middle")):
        if s[key] > X_FACES[part][1] + g:
            return leg
    return None


def settled_bound(working_volume="constrained", speed=0.3):
    """The smallest radius [m] at which every follower of the closed-form settled turn still touches down
    inside its volume: a lower bound of the limit (docs/reproduction.md, section 3)."""
    lo, hi = 1.0, 1e5  # fails at lo, holds at hi
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        if _first_out(mid, working_volume, speed):
            lo = mid
        else:
            hi = mid
    return hi


def limits(volumes=("constrained", "full"), speeds=tr.SPEEDS, sides=("left", "right"), **kw):
    """The recursion's heading limit per volume, speed [m/s] and side, found as turning.bisect finds the
    sweep's (the grid of magnitudes up to the first failure, then bisection to 0.002 rad; `grid` in `kw`,
    default the sweep's 20): one row each with the limit [rad], the outcome and radius [m, L] of the run
    at the limit, and the first failure just beyond it (kind, leg, face, degrees turned). `kw` goes to
    recursion.heading_limit and recursion.run."""
    rows = []
    for wv in volumes:
        for v in speeds:
            for side in sides:
                r = recursion.heading_limit(wv, float(v), side, **kw)
                at, beyond = r["at_limit"] or {}, r["beyond"] or {}
                rows.append(
                    {
                        "working_volume": wv,
                        "speed": float(v),
                        "side": side,
                        "heading_limit": r["limit"],
                        "limit_reached": r["beyond"] is not None,
                        "outcome_at_limit": at.get("outcome", ""),
                        "radius_m": at.get("radius_m", math.nan),
                        "radius_L": at.get("radius_L", math.nan),
                        "fail_kind": beyond.get("fail_kind", ""),
                        "failing_leg": beyond.get("fail_leg", 0),
                        "face": beyond.get("fail_face", ""),
                        "fail_deg": abs(beyond.get("fail_deg", math.nan)),
                    }
                )
    return pd.DataFrame(rows)


def predict(volumes=("constrained", "full"), speeds=tr.SPEEDS, sides=("left", "right"), **kw):
    """Per volume and side: the smallest stable radius [m, L] of the recursion over `speeds` [m/s] (each
    speed's radius at its bisected heading limit), the speed and heading limit where it is reached, and the
    foot that fails just beyond that limit, its face and how far into the turn; beside it the closed-form
    settled turn's bound at that speed (settled_bound_L)."""
    lim = limits(volumes, speeds, sides, **kw)
    rows = []
    for (wv, side), g in lim.groupby(["working_volume", "side"], sort=False):
        ok = g[g.radius_L.notna()]
        best = ok.loc[ok.radius_L.idxmin()] if len(ok) else g.iloc[0]
        rows.append(
            {
                "working_volume": wv,
                "side": side,
                "min_radius_m": best.radius_m,
                "min_radius_L": best.radius_L,
                "speed": best.speed,
                "heading_limit": best.heading_limit,
                "failing_leg": int(best.failing_leg),
                "face": best.face,
                "fail_deg": best.fail_deg,
                "settled_bound_L": settled_bound(wv, best.speed) / LENGTH,
            }
        )
    return pd.DataFrame(rows)
