#!/usr/bin/env python3
"""The figures of a supervisor restart, from a run's LCM log (docs/fault_tolerance.md "Supervisor restart").

    .venv/bin/python -m asvctl.restart_metrics RUN.lcmlog [--indent 2]

For every death of the supervisor (EVENT KIND_PROCESS_DIED with leg 0 naming the supervisor) the
result gives:
  rebuilt        the restarted supervisor's KIND_RUN_STARTED "restart: rebuilt at tick k" event
  death_to_walking_s   log time from the death to the KIND_WALKING_RESUMED that ends the restart's
                 hold (simulated time in asv_sim, wall clock in the process set); death_to_rebuilt_s
                 likewise to the first LEG_COMMAND of the new process
  foot_jump_m    per leg, how far its foot moved from its last state before the new process's first
                 LEG_COMMAND (the state the legs sent while holding) to its first state after it;
                 hold_step_m the largest step of that foot from one holding state to the next (a foot
                 still being put down moves by that much a tick anyway); supporting: whether it stood
  ticks          the last tick before the death and the first after the restart (consecutive: the
                 restart leaves no hole in the tick numbers)
  ftl_follow     after the resume, FTL touchdowns of legs 3..6 against their leaders' footholds
                 (fault_metrics.ftl_follow_after): count and worst error [m]
The log is decoded with the generated types, so run this with the venv's python.
"""

import argparse
import json
import math
import sys

import lcm
from asv import event_t, leg_state_t

from asvctl import fault_metrics as fm

LEG_COMMAND_TICK = slice(16, 24)  # the tick of a LEG_COMMAND, after its fingerprint and utime


def _text(a):
    return fm._text(a)


def analyse(path):
    """The restarts of one log (see the module's doc)."""
    order = []  # ("cmd", tick, utime) | ("leg", leg, state) | ("event", event_t)
    log = lcm.EventLog(path, "r")
    try:
        for ev in log:
            ch = ev.channel
            if ch == "LEG_COMMAND":
                order.append(
                    ("cmd", int.from_bytes(bytes(ev.data)[LEG_COMMAND_TICK], "big", signed=True), ev.timestamp)
                )
            elif ch.startswith("LEG_STATE_"):
                order.append(("leg", ch, leg_state_t.decode(bytes(ev.data))))
            elif ch == "EVENT":
                order.append(("event", None, event_t.decode(bytes(ev.data))))
    finally:
        log.close()
    restarts = []
    for i, (kind, _, m) in enumerate(order):
        if kind != "event" or m.kind != event_t.KIND_PROCESS_DIED or m.leg != 0 or "supervisor" not in _text(m.text):
            continue
        restarts.append(_one(order, i, m))
    run = fm.RunLog(path)
    for r in restarts:
        if r.get("resumed_tick") is None:
            continue
        tr = fm.LogTrace(run)
        body = run.body_at(r["resumed_tick"])
        if body is not None and body.gait == fm.GAIT_FTL:
            # as fault_metrics does for a containment: the leader's foothold is the one it reports (a leader
            # put down short of it and re-lifted at the resume stood on a contained spot), and a step whose
            # transfer spans the death is a placement straight down, not a following step
            def oldfh_of(leader, tick):
                m = run.legs[leader].get(tick)
                return tuple(m.old_foothold) if m is not None else None

            n, worst, det = fm.ftl_follow_after(
                tr, r["resumed_tick"], tick_of_row=tr.tick, fault_ticks=[r["last_tick_before"]], oldfh_of=oldfh_of
            )
            r["ftl_follow"] = {
                "touchdowns": n,
                "worst_m": worst,
                "worst": max(det, key=lambda x: x["error_m"]) if det else None,
            }
    return {"log": path, "restarts": restarts}


def _one(order, i, died):
    out = {"died_utime": died.utime, "died_text": _text(died.text)}
    last_cmd = None
    for kind, tick, _ in order[:i]:
        if kind == "cmd":
            last_cmd = tick
    out["last_tick_before"] = last_cmd
    # the new process: its first LEG_COMMAND after the death
    first = next((j for j in range(i, len(order)) if order[j][0] == "cmd"), None)
    if first is None:
        out["rebuilt"] = None
        return out
    out["first_tick_after"] = order[first][1]
    out["death_to_rebuilt_s"] = (order[first][2] - died.utime) * 1e-6
    rebuilt = next(
        (
            m
            for kind, _, m in order[i:first]
            if kind == "event" and m.kind == event_t.KIND_RUN_STARTED and "restart" in _text(m.text)
        ),
        None,
    )
    out["rebuilt"] = _text(rebuilt.text) if rebuilt else None
    resumed = next(
        (
            m
            for kind, _, m in order[first:]
            if kind == "event" and m.kind == event_t.KIND_WALKING_RESUMED and "restart" in _text(m.text)
        ),
        None,
    )
    out["resumed_tick"] = resumed.tick if resumed else None
    out["death_to_walking_s"] = (resumed.utime - died.utime) * 1e-6 if resumed else None
    # each leg: its states from the death to the new first command, and its first state after
    jumps, steps, support = {}, {}, {}
    for leg in range(1, 7):
        ch = f"LEG_STATE_{leg}"
        before = [m for kind, c, m in order[i:first] if kind == "leg" and c == ch]
        after = next((m for kind, c, m in order[first:] if kind == "leg" and c == ch), None)
        if not before or after is None:
            jumps[leg] = None
            continue
        jumps[leg] = math.dist(before[-1].foot_earth, after.foot_earth)
        steps[leg] = max([math.dist(a.foot_earth, b.foot_earth) for a, b in zip(before, before[1:])] or [0.0])
        support[leg] = before[-1].sub_phase == leg_state_t.SUB_SUPPORT
    out["foot_jump_m"] = jumps
    out["hold_step_m"] = steps
    out["supporting"] = support
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--indent", type=int, default=None)
    a = ap.parse_args(argv)
    print(json.dumps(analyse(a.log), indent=a.indent))
    return 0


if __name__ == "__main__":
    sys.exit(main())
