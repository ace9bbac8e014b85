"""The envelope model of docs/reproduction.md (section 3): where the footholds chosen by the front legs fall
in the middle and rear legs' working volumes as the body turns. It predicts per working volume the foot that
fails first and the smallest stable turning radius. Every constant is the listing's; none is fitted to
sweep results:

  HALFLENGTH 1.55 m, LENGTH 3.10 m, proj_dist = 0.21666 * LENGTH   ft_traj.c, the front footholds
  foothold lines y = +-0.82 m                                       ft_traj.c (L3181/L3193)
  the working volumes (init.c; full: every face 0.175 m out)        working_volume.cpp, docs/conventions.md

The steady turn: the body turns about a centre abeam its own centre, R to the inside (a left turn: the centre
at body (0, R)). A front leg chooses its foothold at its first transfer tick on its foothold line, at body
x_sel = HALFLENGTH + d cos(hd) - (y_line - d sin(hd)) tan(hd) (ft_traj.c; d = proj_dist; hd the steering
point's heading, atan(HALFLENGTH / R) for that centre). The foothold is fixed in the earth, so in the body
frame it moves on a circle about the turn's centre, of radius rho = sqrt(x_sel^2 + (R - y_line)^2): it
passes abeam the centre (x = 0, inside the middle legs' volumes, where the middle leg that follows stands on
it) at y = R - rho, closer to the body's axis than the line it was chosen on. On the inner side that is toward
the middle volume's inner face y_in (0.60 m; full volume 0.425 m): the turn fails when R - rho < y_in, the
inner middle foot standing outside its volume (con_work_vol.c's OUTSIDE CWV). The smallest stable radius
solves R - rho(R) = y_in:  R = (x_sel^2 + y_line^2 - y_in^2) / (2 (y_line - y_in)). On the outer side the
foothold moves away from the body, toward the outer face (1.31 m; full 1.485 m), which has 0.49 m (0.665 m) of
room instead of 0.22 m (0.395 m): the inner side fails first.
"""

import math

import pandas as pd

HALFLENGTH = 1.55  # [m] walk.h
LENGTH = 3.10  # [m] walk.h
PROJ_DIST = 0.21666 * LENGTH  # [m] ft_traj.c
Y_LINE = 0.82  # [m] ft_traj.c: the FTL foothold lines
MIDDLE_Y = (0.60, 1.31)  # [m] init.c: the left middle leg's constrained volume, y_min and y_max
GROWTH = {"constrained": 0.0, "full": 0.175}  # [m] the full volume: every face out (docs/conventions.md)
# the inner middle leg: a left turn (heading > 0) has its centre on the left, so leg 3 (left middle); a right
# turn leg 4 (right middle)
INNER_MIDDLE = {"left": 3, "right": 4}


def x_select(radius, inner=True):
    """ft_traj.c's front foothold x [m] in the body frame in a turn of radius `radius` [m] (inner: the foothold
    line on the centre's side)."""
    hd = math.atan(HALFLENGTH / radius)
    y = Y_LINE if inner else -Y_LINE  # in the frame of a left turn
    return HALFLENGTH + PROJ_DIST * math.cos(hd) - (y - PROJ_DIST * math.sin(hd)) * math.tan(hd)


def inner_y_abeam(radius):
    """|y| [m] of an inner foothold when it passes abeam the turn's centre (under the middle leg)."""
    rho = math.hypot(x_select(radius, True), radius - Y_LINE)
    return radius - rho


def min_radius(working_volume="constrained"):
    """The smallest radius [m] (of the body centre) at which the inner footholds stay in the middle volume."""
    y_in = MIDDLE_Y[0] - GROWTH[working_volume]
    lo, hi = 1.0, 1e5  # fails at lo, holds at hi
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if inner_y_abeam(mid) < y_in:
            lo = mid
        else:
            hi = mid
    return hi


def predict(volumes=("constrained", "full")):
    """One row per volume: the smallest stable radius [m and body lengths], the foot that fails first on each
    side, the face it crosses, and the room the inner foot has (foothold line to face)."""
    rows = []
    for wv in volumes:
        r = min_radius(wv)
        y_in = MIDDLE_Y[0] - GROWTH[wv]
        rows.append(
            {
                "working_volume": wv,
                "min_radius_m": r,
                "min_radius_L": r / LENGTH,
                "failing_leg_left": INNER_MIDDLE["left"],
                "failing_leg_right": INNER_MIDDLE["right"],
                "face": "inner y (toward the body axis)",
                "room_m": Y_LINE - y_in,
                "x_select_m": x_select(r, True),
            }
        )
    return pd.DataFrame(rows)
