"""The envelope model of docs/reproduction.md (section 3): the steady FTL turn, in the body frame, as the
listing's algorithms walk it. Where the footholds chosen by the front legs fall in the middle and rear legs'
working volumes as the body turns, and which foot leaves its volume first. Every constant is the listing's;
none is fitted to sweep results:

  HALFLENGTH 1.55 m, LENGTH 3.10 m, proj_dist = 0.21666 * LENGTH   ft_traj.c, the front footholds
  foothold lines y = +-0.82 m                                       ft_traj.c (L3181/L3193)
  the working volumes' x faces (init.c; full: every face 0.175 m out)  working_volume.cpp, docs/conventions.md
  support ends (tmin - 0.1 s) before a foot would leave its volume  opt_period.c
  tripods (1, 4, 5) and (2, 3, 6); FTL: leg i steps into the foothold leg i-2 left   init.c, ft_traj.c

The turn: the body turns about a centre R to the inside, abeam its centre. An earth-fixed point at body
lateral y moves backwards in the body frame at v (R - y) / R: on the inner foothold line at u_in = v (R - 0.82)
/ R, on the outer at u_out = v (R + 0.82) / R. A front leg chooses its foothold at its first transfer tick, at
body x_sel = HALFLENGTH + d cos(hd) - (y_line - d sin(hd)) tan(hd) (hd = atan(HALFLENGTH / R), the steering
point's heading about that centre); the leg behind steps into it when it has been left.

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


def min_radius(working_volume="constrained", speed=0.3):
    """The smallest radius [m] at which every follower still touches down inside its volume."""
    lo, hi = 1.0, 1e5  # fails at lo, holds at hi
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        if _first_out(mid, working_volume, speed):
            lo = mid
        else:
            hi = mid
    return hi


def predict(volumes=("constrained", "full"), speed=1.0):
    """One row per volume at `speed` [m/s] (default 1.0, where the sweep's tightest stable turns are): the
    smallest stable radius [m, L], the foot that fails first on each side and its face, and the tripods'
    supports a, b there."""
    rows = []
    for wv in volumes:
        r = min_radius(wv, speed)
        leg = _first_out(r * 0.999, wv, speed)
        s = steady_turn(r, wv, speed)
        rows.append(
            {
                "working_volume": wv,
                "min_radius_m": r,
                "min_radius_L": r / LENGTH,
                "failing_leg_left": leg,
                "failing_leg_right": {5: 6, 6: 5, 3: 4, 4: 3}.get(leg),
                "face": "x_max",
                "support_a_s": s["a"],
                "support_b_s": s["b"],
            }
        )
    return pd.DataFrame(rows)
