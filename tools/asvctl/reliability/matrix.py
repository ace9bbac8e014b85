"""The fault matrix of ./asv reliability (docs/fault_tolerance.md): its kinds, gaits and phases, the
scenarios that inject one fault into straight walking, and the injection moments read from a trace."""

import json
import os

from ..errors import Failure

DT = 0.01


SPEED = 0.5


PHASE_FROM_S = 3.0  # pick the phases after the start-up transient


AFTER_S = 10.0  # simulated time after the injection (stop, recovery, resume, a few FTL steps)


HOLD_S = 4.0  # freeze / delay / drop / garble last this long (then thaw / clear)


RESTART_BACKOFF = 4.0  # default of the matrix's kill (after the standstill); kill05 uses 0.5


SLIP_ZERO = 1e-6


FOLLOW_MAX = 1e-3


DETECT_TICKS = 3


RECOVERY_S = 2.0


SUB_SUPPORT, SUB_TRANSFER = 0, 2


PHASES = {"support": SUB_SUPPORT, "transfer": SUB_TRANSFER}


GAITS = ("wave", "ftl")


# kind id -> (label, first fault entry (t, leg added), end entry or None, fault expected: True/False/"rule",
#             scenario options)
KINDS = {
    "kill": ("kill, restart after 4 s", {"fault": "kill"}, None, True, {"restart_backoff": 4.0}),
    "kill05": ("kill, restart after 0.5 s (default back-off)", {"fault": "kill"}, None, True, {"restart_backoff": 0.5}),
    "freeze": ("freeze, thaw after 4 s", {"fault": "freeze"}, {"fault": "thaw"}, True, {}),
    "delay30": ("delay 30 ms (above)", {"fault": "delay", "ms": 30}, {"fault": "clear"}, True, {}),
    "delay5": ("delay 5 ms (below)", {"fault": "delay", "ms": 5}, {"fault": "clear"}, False, {}),
    "drop50": ("drop 0.5 (above)", {"fault": "drop", "fraction": 0.5}, {"fault": "clear"}, "rule", {}),
    "drop2": ("drop 0.02 (below)", {"fault": "drop", "fraction": 0.02}, {"fault": "clear"}, "rule", {}),
    "garble": ("garble (NaN foot positions), clear after 4 s", {"fault": "garble"}, {"fault": "clear"}, True, {}),
}


# the body needs about 1.5 s to stop from 0.5 m/s (rates below 1e-3): the kinds that end before that
# resume while it is still stopping, so no SAFE_STOP is reached
NO_STANDSTILL = {"kill05"}


DROP_SEEDS = {"drop50": 1, "drop2": 2}


def base_scenario(gait, duration, name=None):
    """Straight walking at 0.5 m/s in either gait, dt 10 ms."""
    cmd = {"t": 0, "vx": SPEED, "vy": 0, "wz": 0} if gait == "wave" else {"t": 0, "speed": SPEED, "heading": 0}
    return {
        "name": name or f"rel_{gait}_base",
        "description": f"{gait} gait straight at {SPEED} m/s",
        "gait": gait,
        "dt": DT,
        "duration": duration,
        "commands": [cmd],
    }


def phase_intervals(states, sub_phase, from_tick):
    """[(first tick, last tick)] of the runs of sub_phase in a leg's per-tick sub-phases (row r =
    tick r+1) that begin at or after from_tick."""
    out, start = [], None
    for r, s in enumerate(states):
        if s == sub_phase and start is None:
            start = r + 1
        elif s != sub_phase and start is not None:
            if start >= from_tick:
                out.append((start, r))
            start = None
    return out


def injection_times(trace_states, leg, phase, n=1, from_s=PHASE_FROM_S, dt=DT):
    """n injection times t inside the first `phase` interval of leg after from_s: the fault acts
    before tick round(t/dt)+1, so the last state before it (tick round(t/dt)) is in that phase.
    Spread at fractions (j+1)/(n+1) of the interval."""
    iv = phase_intervals(trace_states[leg], PHASES[phase], int(round(from_s / dt)))
    if not iv:
        raise Failure(f"no {phase} phase of leg {leg} after {from_s} s in the fault-free run")
    a, b = iv[0]
    out = []
    for j in range(n):
        k = a + int(round((j + 1) / (n + 1) * (b - a)))
        out.append(round(k * dt, 6))
    return out, (a, b)


def read_states(trace_csv):
    """leg -> [sub-phase per row] of a trace CSV (stdlib csv)."""
    import csv

    with open(trace_csv, newline="") as f:
        rd = csv.reader(f)
        head = next(rd)
        idx = {leg: head.index(f"leg{leg}_state") for leg in range(1, 7)}
        out = {leg: [] for leg in range(1, 7)}
        for row in rd:
            for leg, j in idx.items():
                out[leg].append(int(float(row[j])))
    return out


def fault_scenario(gait, kind, leg, t, seed=None, name=None, hold_s=HOLD_S, after_s=AFTER_S, auto_restart=True):
    label, first, end, _, opts = KINDS[kind]
    f = {"t": t, "fault": first["fault"], "leg": leg, **{k: v for k, v in first.items() if k != "fault"}}
    if first["fault"] == "drop":
        f["seed"] = DROP_SEEDS.get(kind, 1) if seed is None else seed
    faults = [f]
    if end:
        faults.append({"t": round(t + hold_s, 6), "fault": end["fault"], "leg": leg})
    sc = base_scenario(gait, round(t + after_s, 6), name or f"rel_{gait}_{kind}_leg{leg}")
    sc["description"] = f"{label} of leg {leg} at t {t} s, {gait} gait straight at {SPEED} m/s"
    sc["faults"] = faults
    sc["auto_restart"] = auto_restart
    sc["restart_backoff"] = opts.get("restart_backoff", RESTART_BACKOFF)
    sc["auto_resume"] = True
    return sc


def write_json(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")
