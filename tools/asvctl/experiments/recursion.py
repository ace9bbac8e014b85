"""The FTL turn as the listing's cycle-to-cycle foothold recursion, in the plane (docs/reproduction.md,
section 3): the model that predicts the smallest stable radius. Pure Python; it runs no engine. Per tick of
the listing's DELTA_TIME it applies, in walk.c's order, only the rules that move footholds and the body in
the ground plane:

  steering.c, eqs. 3.1-3.13   the head HALFLENGTH ahead of the centre goes dt * v along the heading; the
                              desired yaw points from the centroid of footholds 3..6 to it (eq. 3.4); the
                              desired centre HALFLENGTH behind; the ordered rates are the errors / dt
  body_rates.c, eqs. 3.35-3.37  first-order filters: vx with TIME_CONSTANT_2 (0.25 s), vy and wz with
                              TIME_CONSTANT_3 (0.5 s) (walk.h); the pose integrates the filtered rates
  opt_period.c                the period (tmin - 0.1) / (1 - phase / BETA) over the supporting feet, tmin
                              the time until the first leaves its volume at the current rates; a foot
                              outside sets tmin = 0.1
  decelerate.c                period < min_period (0.8 s, docs/conventions.md): period = min_period and
                              the rates times 0.95 (vx) and 0.7 (vy, wz) per 0.01 s tick
  leg_phase.c, init.c         one body phase, legs' phases by the relative phases of BETA 0.5: tripods
                              (1, 4, 5) and (2, 3, 6); sub-phases at END_LIFT_PHASE 0.2 and
                              BEGIN_PLACE_PHASE 0.8 of the transfer (walk.h)
  ft_traj.c                   at its first transfer tick a front leg takes its foothold at body x =
                              HALFLENGTH + d cos(hd) - (y - d sin(hd)) tan(hd), d = 0.21666 LENGTH,
                              y = +-0.82 m, hd the steering point's heading from the rates; leg i >= 3 takes
                              the foothold leg i-2 left (oldfh[i-2]); a foot stands on its foothold from
                              touchdown to lift-off
  init.c, con_work_vol.c      the start footholds; the volumes' x and y faces (the full volume every face
                              0.175 m out, docs/conventions.md); a supporting foot outside is the failure

It leaves out everything that does not move a foothold or the body in the plane: the leg's linkage and
joints, the foot's path between footholds (it is at its foothold when it touches down, as ft_traj.c makes
it), altitude, attitude and the support plane (level ground), the static margin. A run is the turning
sweep's cell (tools/asvctl/experiments/turning.py): straight for max(20 s, 6 m / v), then the heading held
until the body has turned 2 pi or 600 s have passed, with the sweep's failure rules on the model's own
signals: a supporting foot outside its volume (`cwv`, with the leg and the face), deceleration for 1 s
without a break or a mean steering-point speed below half the command (`decel_lock`).
"""

import math

import numpy as np

from . import turning as tr

HALFLENGTH = 1.55  # [m] walk.h
LENGTH = 3.10  # [m] walk.h
PROJ_DIST = 0.21666 * LENGTH  # [m] ft_traj.c
Y_LINE = 0.82  # [m] ft_traj.c: the FTL foothold lines
TMIN_MARGIN = 0.1  # [s] opt_period.c
BETA = 0.5  # walk.h
END_LIFT, BEGIN_PLACE = 0.2, 0.8  # walk.h, fractions of the transfer
TAU2, TAU3 = 0.25, 0.5  # [s] walk.h TIME_CONSTANT_2 (vx), TIME_CONSTANT_3 (vy, wz)
DECEL = (0.95, 0.7, 0.7)  # decelerate.c, per 0.01 s tick: vx, vy, wz
DECEL_TICK = 0.01  # [s] the tick the factors are written for (walk.h DELTA_TIME)
MIN_PERIOD = 0.8  # [s] docs/conventions.md
LONG_TIME = 1.0e6  # [s] walk.h
REL_PHASE = (0.0, 0.5, BETA, BETA - 0.5, 2 * BETA - 1.0, (2 * BETA - 0.5) % 1.0)  # init.c
X_FACES = {"front": (0.95, 2.15), "middle": (-0.60, 0.60), "rear": (-2.15, -0.95)}  # [m] init.c (min, max)
X_CENTRE = {"front": 1.55, "middle": 0.0, "rear": -1.55}  # [m] init.c
Y_FACES = {1: (0.60, 1.31), -1: (-1.31, -0.60)}  # [m] init.c, left / right legs
Y_CENTRE = {1: 0.95, -1: -0.95}  # [m] init.c
GROWTH = {"constrained": 0.0, "full": 0.175}  # [m] the full volume (docs/conventions.md)
PART = ("front", "front", "middle", "middle", "rear", "rear")
SIDE = (1, -1, 1, -1, 1, -1)  # +1 left legs (1, 3, 5)

SUPPORT, LIFTOFF, TRANSFER, PLACEMENT = 0, 1, 2, 3
GROUP_PHASE = tuple(sorted(set(REL_PHASE)))  # legs of one relative phase move together (the tripods)
GROUP = tuple(GROUP_PHASE.index(r) for r in REL_PHASE)


def volumes(working_volume):
    """Per leg (x_min, x_max, y_min, y_max) [m], body frame."""
    g = GROWTH[working_volume]
    return [
        (X_FACES[PART[i]][0] - g, X_FACES[PART[i]][1] + g, Y_FACES[SIDE[i]][0] - g, Y_FACES[SIDE[i]][1] + g)
        for i in range(6)
    ]


def front_foothold_body(hd, left):
    """ft_traj.c's FTL front foothold (x, y) [m] in the body frame for the steering point's heading hd."""
    y = Y_LINE if left else -Y_LINE
    return HALFLENGTH + PROJ_DIST * math.cos(hd) - (y - PROJ_DIST * math.sin(hd)) * math.tan(hd), y


def _sub_phase(phase):
    if phase < BETA:
        return SUPPORT
    tp = (phase - BETA) / (1.0 - BETA)
    return LIFTOFF if tp < END_LIFT else TRANSFER if tp < BEGIN_PLACE else PLACEMENT


def _face(bx, by, vol):
    x0, x1, y0, y1 = vol
    if bx > x1:
        return "x_max", bx - x1
    if bx < x0:
        return "x_min", x0 - bx
    if by > y1:
        return "y_max", by - y1
    if by < y0:
        return "y_min", y0 - by
    return None, 0.0


def _time_to_leave(bx, by, fvx, fvy, vol):
    x0, x1, y0, y1 = vol
    t = LONG_TIME
    if fvx > 0.0:
        t = (x1 - bx) / fvx
    elif fvx < 0.0:
        t = (bx - x0) / -fvx
    if fvy > 0.0:
        t = min(t, (y1 - by) / fvy)
    elif fvy < 0.0:
        t = min(t, (by - y0) / -fvy)
    return t


def circle_radius(x, y):
    """Algebraic (Kåsa) circle fit [m], as the metrics sink fits the body-centre path."""
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    c = np.linalg.lstsq(a, x * x + y * y, rcond=None)[0]
    return float(math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2))


def run(
    working_volume,
    speed,
    heading,
    dt=0.01,
    straight_s=None,
    max_turn_s=tr.MAX_TURN_S,
    filters=True,
    ramp_s=0.0,
    engine_feet=False,
    record=False,
):
    """One turning cell in the model: straight for `straight_s` (default the sweep's max(20 s, 6 m / v)),
    then `heading` [rad, + left] at `speed` [m/s]. Returns a dict: outcome (clean, decel, fail), fail_kind
    (cwv, decel_lock), fail_leg, fail_face, fail_by_m, fail_deg (degrees turned), fail_t [s], radius_m and
    radius_L (the sweep's rule: from 20 s into the turn), decel_duty, and with `record` the per-tick
    arrays and every touchdown (leg, t, body x, y, earth x, y). `filters` False makes the steering ideal (the pose
    jumps to eq. 3.4-3.7's desired pose each tick), to show what the filters do; `ramp_s` [s] > 0 ramps
    the heading linearly from 0 to `heading` over that time instead of stepping it. `engine_feet` True adds
    two of the engine's rules the listing's walk does not need: the foot's own path in the transfer
    (ft_traj.c's per-tick approach of the foothold, so that a foot can touch down short of it) and the
    project's rule for a step a containment interrupted (a foot more than 1 mm off its foothold at its first
    transfer tick steps to that foothold again; docs/fault_tolerance.md, "Planned resume")."""
    vol = volumes(working_volume)
    t0 = tr.straight_time(speed) if straight_s is None else straight_s
    t0 = round(t0 / dt) * dt
    fh, ofh = [], []
    for i in range(6):  # init.c: + LENGTH/12 for legs 1, 4, 5, - for 2, 3, 6; oldfh LENGTH/3 behind
        s = 1.0 if i in (0, 3, 4) else -1.0
        x, y = X_CENTRE[PART[i]] + s * LENGTH / 12.0, Y_CENTRE[SIDE[i]]
        fh.append((x, y))
        ofh.append((x - LENGTH / 3.0, y))
    sub = [SUPPORT] * 6  # init.c: every foot on the ground
    foot = list(fh)  # the feet (earth x, y); without engine_feet always on their footholds in support
    px = py = yaw = 0.0
    rvx = rvy = rwz = 0.0
    body_phase = 0.0
    phase = [(body_phase - r) % 1.0 for r in REL_PHASE]
    group_sub = None
    e = dt / DECEL_TICK
    fx, fy, fw = (f**e for f in DECEL)
    n_turn = int(round(max_turn_s / dt)) + 1
    n = int(round(t0 / dt)) + n_turn
    yaw0 = None
    path = []
    decel_ticks = decel_run = 0
    sp_speed_sum = 0.0
    rec = {"t": [], "x": [], "y": [], "yaw": [], "period": [], "decel": [], "touchdowns": []} if record else None
    out = {"outcome": "clean", "fail_kind": "", "fail_leg": 0, "fail_face": "", "fail_by_m": math.nan}
    out.update(fail_deg=math.nan, fail_t=math.nan)
    t = 0.0
    for k in range(1, n + 1):
        t = k * dt
        turning = t > t0 + 1e-9
        h = 0.0 if not turning else heading if ramp_s <= 0.0 else heading * min(1.0, (t - t0) / ramp_s)
        if turning and yaw0 is None:
            yaw0 = yaw
        c, s = math.cos(yaw), math.sin(yaw)
        # steering.c (eqs. 3.1-3.13): the centroid of footholds 3..6
        cx = (fh[2][0] + fh[3][0] + fh[4][0] + fh[5][0]) / 4.0
        cy = (fh[2][1] + fh[3][1] + fh[4][1] + fh[5][1]) / 4.0
        dhx = px + HALFLENGTH * c + dt * speed * math.cos(h + yaw)
        dhy = py + HALFLENGTH * s + dt * speed * math.sin(h + yaw)
        dyaw = math.atan2(dhy - cy, dhx - cx)
        xd = (dhx - HALFLENGTH * math.cos(dyaw) - px) / dt
        yd = (dhy - HALFLENGTH * math.sin(dyaw) - py) / dt
        ovx, ovy = c * xd + s * yd, c * yd - s * xd
        owz = math.remainder(dyaw - yaw, 2.0 * math.pi) / dt
        if filters:  # eqs. 3.35-3.37
            vx = dt * (ovx - rvx) / TAU2 + rvx
            vy = dt * (ovy - rvy) / TAU3 + rvy
            wz = dt * (owz - rwz) / TAU3 + rwz
        else:
            vx, vy, wz = ovx, ovy, owz
        # the supervisor judges the feet as the legs reported them last tick (the pose before this step)
        tmin = period = LONG_TIME
        for i in range(6):
            if sub[i] != SUPPORT:
                continue
            dx, dy = foot[i][0] - px, foot[i][1] - py
            bx, by = c * dx + s * dy, -s * dx + c * dy
            face, by_m = _face(bx, by, vol[i])
            if face is not None:
                # con_work_vol.c: OUTSIDE CWV; named, as the metrics sink names it, by the foot furthest out
                if out["fail_kind"] in ("", "cwv") and not by_m <= out["fail_by_m"]:
                    out.update(outcome="fail", fail_kind="cwv", fail_leg=i + 1, fail_face=face, fail_by_m=by_m)
                    out.update(fail_t=t, fail_deg=0.0 if yaw0 is None else math.degrees(yaw - yaw0))
                tmin = TMIN_MARGIN
            else:  # opt_period.c: the support foot moves at -(v + w x r)
                tmin = min(tmin, _time_to_leave(bx, by, -(vx - wz * by), -(vy + wz * bx), vol[i]))
            # the listing's running minimum: each supporting leg's period from tmin so far
            fs = phase[i] / BETA
            period = min(period, (tmin - TMIN_MARGIN) / (1.0 - fs) if fs < 1.0 else LONG_TIME)
        if out["fail_kind"]:
            break
        # the pose integrates the filtered rates (eq. 3.39)
        px += (c * vx - s * vy) * dt
        py += (s * vx + c * vy) * dt
        yaw += wz * dt
        decel = period < MIN_PERIOD  # decelerate.c
        if decel:
            period = MIN_PERIOD
            vx, vy, wz = vx * fx, vy * fy, wz * fw
        rvx, rvy, rwz = vx, vy, wz
        body_phase = (body_phase + dt / period) % 1.0  # leg_phase.c
        group_phase = [(body_phase - r) % 1.0 for r in GROUP_PHASE]
        phase = [group_phase[g] for g in GROUP]
        c, s = math.cos(yaw), math.sin(yaw)
        subs = [_sub_phase(p) for p in group_phase]
        if subs != group_sub or engine_feet:  # a tripod changes sub-phase (or a foot moves)
            group_sub = subs
            new_ofh = list(ofh)
            trans_time = (1.0 - BETA) * abs(period)
            for i in range(6):
                ns = subs[GROUP[i]]
                first = ns == TRANSFER and sub[i] != TRANSFER
                off = first and engine_feet and math.hypot(foot[i][0] - fh[i][0], foot[i][1] - fh[i][1]) > 1e-3
                if first and not off:  # ft_traj.c: footholds at the first transfer tick
                    new_ofh[i] = fh[i]
                    if i < 2:
                        bx, by = front_foothold_body(math.atan2(rvy + rwz * HALFLENGTH, rvx), i == 0)
                        fh[i] = (px + c * bx - s * by, py + s * bx + c * by)
                    else:
                        fh[i] = ofh[i - 2]
                if ns == TRANSFER:
                    rem = trans_time * (BEGIN_PLACE - (phase[i] - BETA) / (1.0 - BETA))
                    if engine_feet and dt < rem:  # ft_traj.c's approach: the rest times dt / the time left
                        k = dt / rem
                        foot[i] = (foot[i][0] + (fh[i][0] - foot[i][0]) * k, foot[i][1] + (fh[i][1] - foot[i][1]) * k)
                    else:
                        foot[i] = fh[i]
                if record and ns == SUPPORT and sub[i] != SUPPORT:
                    dx, dy = foot[i][0] - px, foot[i][1] - py
                    rec["touchdowns"].append((i + 1, t, c * dx + s * dy, -s * dx + c * dy, foot[i][0], foot[i][1]))
                sub[i] = ns
            ofh = new_ofh
        if record:
            for key, val in (("t", t), ("x", px), ("y", py), ("yaw", yaw), ("period", period), ("decel", decel)):
                rec[key].append(val)
        if turning:
            decel_ticks += decel
            decel_run = decel_run + 1 if decel else 0
            sp_speed_sum += math.hypot(rvx, rvy + rwz * HALFLENGTH)
            path.append((t - t0, px, py, yaw))
            if decel_run * dt >= 1.0 - 1e-9 and out["fail_kind"] == "":
                out.update(outcome="fail", fail_kind="decel_lock", fail_t=t, fail_deg=math.degrees(yaw - yaw0))
                break
            if abs(yaw - yaw0) >= 2.0 * math.pi:
                break
    nt = max(len(path), 1)
    out["decel_duty"] = decel_ticks / nt
    out["mean_sp_speed"] = sp_speed_sum / nt
    out["turned_deg"] = math.degrees(path[-1][3] - path[0][3]) if path else 0.0
    if out["outcome"] == "clean" and path and out["mean_sp_speed"] < 0.5 * speed:
        out.update(outcome="fail", fail_kind="decel_lock", fail_t=t, fail_deg=out["turned_deg"])
    if out["outcome"] == "clean" and decel_ticks:
        out["outcome"] = "decel"
    out["radius_m"] = math.nan
    p = np.array([q for q in path if q[0] >= 20.0 - 1e-9]) if path else np.zeros((0, 4))
    if len(p) > 10:
        dyaw = p[-1, 3] - p[0, 3]
        if abs(dyaw) >= 0.5:
            out["radius_m"] = circle_radius(p[:, 1], p[:, 2])
        elif abs(dyaw) > 0.0:
            out["radius_m"] = float(np.hypot(np.diff(p[:, 1]), np.diff(p[:, 2])).sum() / abs(dyaw))
    out["radius_L"] = out["radius_m"] / LENGTH
    if record:
        out["record"] = rec
    return out


def stable(result):
    return result["outcome"] in tr.STABLE


def heading_limit(working_volume, speed, side, grid=tr.MAGNITUDES, tolerance=tr.BISECT_TOLERANCE, **kw):
    """The model's heading limit [rad] on `side` (left, right) as turning.bisect finds the sweep's: the grid's
    magnitudes in increasing order up to the first that fails, then bisection to `tolerance` between the
    last stable one and it. Returns the limit (0 when the smallest fails; the largest, with beyond None,
    when none fails) and the model's runs at the limit and just beyond. `kw` goes to run()."""
    sign = 1.0 if side == "left" else -1.0
    lo, hi, at_lo, beyond = 0.0, None, None, None
    for mag in sorted(grid):
        r = run(working_volume, speed, sign * mag, **kw)
        if not stable(r):
            hi, beyond = mag, r
            break
        lo, at_lo = mag, r
    while hi is not None and hi - lo > tolerance:
        mid = float(f"{0.5 * (lo + hi):.6g}")
        r = run(working_volume, speed, sign * mid, **kw)
        if stable(r):
            lo, at_lo = mid, r
        else:
            hi, beyond = mid, r
    return {"limit": lo, "at_limit": at_lo, "beyond": beyond}
