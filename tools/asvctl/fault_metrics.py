#!/usr/bin/env python3
"""Fault-tolerance figures of one run, from its LCM log (the goals of docs/fault_tolerance.md).

    .venv/bin/python -m asvctl.fault_metrics RUN.lcmlog [--scenario S.json] [--trace T.csv] [--indent 2]
    .venv/bin/python -m asvctl.fault_metrics --batch       # JSON lines {"log", "scenario"?, "trace"?} on
                                                          # stdin -> one JSON result line each on stdout

The log is what `asv_sim SCENARIO --log F.lcmlog` (or `./asv up --log F`) records; it is decoded with
the generated types (build/lcmgen, package asv), so run this with the venv's python.

Per fault (a KIND_FAULT_INJECTED event paired with the KIND_LEG_FAULT event of the same leg that
follows it) the result gives:
  detection    latency_ticks / latency_s of the LEG_FAULT event, and our own count (fault event
               tick - injection event tick); for missed states, the first run of `miss_limit`
               consecutive missed states seen in the log (a leg state for tick k is in time when it
               is logged after LEG_COMMAND k and before LEG_COMMAND k+1)
  standstill   the KIND_SAFE_STOP event (latency, margin text) and the first tick from the fault on
               at which every BODY_STATE rate is below 1e-3
  stop distance  body travel (BODY_STATE position) to the standstill, from the moment the fault acts
               (the body state before the acting tick) and from the fault event's tick
  drag         VEHICLE_STATE slip of the failed leg's foot after the fault (whether the foot was in
               contact, i.e. supporting, when the fault acted)
  margin, CWV  minimum BODY_STATE stability margin after the fault; LEG_STATE and BODY_STATE
               WARN_OUTSIDE_CWV counts after the fault
  recovery     KIND_PROCESS_RESTARTED -> KIND_LEG_RECOVERED (its latency_s, and our own tick count)
  resume       KIND_WALKING_RESUMED, and BODY_STATE mode back to MODE_WALKING after it
  FTL follow   after the resume: every touchdown of legs 3..6 whose transfer began after the resume,
               against where the leg two numbers ahead last lifted off (trace_properties' logic)
Per run: the largest slip of every healthy foot (the failed leg's locked supporting foot excluded
while it is locked), LEG_FAULT events without an injection (false faults), injections that caused
no fault, and every EVENT kind counted.
"""

import argparse
import bisect
import json
import math
import os
import re
import sys

import lcm
from asv import body_state_t, event_t, leg_command_t, leg_state_t, vehicle_state_t  # noqa: F401

from asvctl.lcm_tools import asvtypes
from asvctl.trace_properties import Trace, _liftoffs, _touchdowns

STILL = 1e-3  # body rates below this: standing (docs/fault_tolerance.md, SAFE_STOP)
SLIP_ZERO = 1e-6  # a healthy foot's slip is 0 within this [m]
MISS_LIMIT = 2  # the supervisor's default --miss-limit
CAUSES = ("kill", "freeze", "delay", "drop", "garble")  # injections that can make a leg faulty
ENDS = ("thaw", "clear", "restart")  # injections that end one
ACTIONS = CAUSES + ENDS
GAIT_FTL = 2

KIND_NAMES = {v: k[5:].lower() for k, v in vars(event_t).items() if k.startswith("KIND_") and isinstance(v, int)}


def _text(arr):
    return asvtypes.text(arr)


def _num(x):
    """JSON-safe number (NaN/inf -> None)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return _num(o)


class Event:
    __slots__ = (
        "index",
        "tick",
        "t",
        "utime",
        "severity",
        "kind",
        "leg",
        "process",
        "text",
        "latency_ticks",
        "latency_s",
    )

    def __init__(self, index, m):
        self.index, self.tick, self.t, self.utime = index, m.tick, m.t, m.utime
        self.severity, self.kind, self.leg = m.severity, m.kind, m.leg
        self.process, self.text = _text(m.process), _text(m.text)
        self.latency_ticks, self.latency_s = m.latency_ticks, m.latency_s

    def brief(self):
        return {
            "tick": self.tick,
            "t": _num(self.t),
            "kind": KIND_NAMES.get(self.kind, self.kind),
            "leg": self.leg,
            "process": self.process,
            "text": self.text,
            "latency_ticks": self.latency_ticks,
            "latency_s": _num(self.latency_s),
        }


class RunLog:
    """The decoded messages of one log that the metrics need."""

    def __init__(self, path):
        self.path = path
        self.events = []
        self.body = {}  # tick -> body_state_t (last one of that tick)
        self.vehicle = {}  # tick -> vehicle_state_t
        self.legs = {i: {} for i in range(1, 7)}  # leg -> tick -> leg_state_t (last one)
        self.leg_msgs = {i: 0 for i in range(1, 7)}
        self.in_time = {i: set() for i in range(1, 7)}  # ticks whose state came before the next command
        self.commanded = []  # ticks of LEG_COMMAND in log order
        self.undecoded = 0
        cmd_tick = None
        log = lcm.EventLog(path, "r")
        try:
            for ev in log:
                ch = ev.channel
                try:
                    if ch == "LEG_COMMAND":
                        # only the tick (bytes 16..24 after fingerprint and utime): the full decode is slow
                        data = bytes(ev.data)
                        if data[:8] != leg_command_t._get_packed_fingerprint():
                            self.undecoded += 1
                            continue
                        cmd_tick = int.from_bytes(data[16:24], "big", signed=True)
                        self.commanded.append(cmd_tick)
                    elif ch.startswith("LEG_STATE_"):
                        m = leg_state_t.decode(bytes(ev.data))
                        if 1 <= m.leg <= 6:
                            self.legs[m.leg][m.tick] = m
                            self.leg_msgs[m.leg] += 1
                            if cmd_tick is not None and m.tick == cmd_tick:
                                self.in_time[m.leg].add(m.tick)
                    elif ch == "BODY_STATE":
                        m = body_state_t.decode(bytes(ev.data))
                        self.body[m.tick] = m
                    elif ch == "VEHICLE_STATE":
                        m = vehicle_state_t.decode(bytes(ev.data))
                        self.vehicle[m.tick] = m
                    elif ch == "EVENT":
                        self.events.append(Event(len(self.events), event_t.decode(bytes(ev.data))))
                except Exception:
                    self.undecoded += 1
        finally:
            log.close()
        self.ticks = sorted(self.body)
        self.last_tick = self.ticks[-1] if self.ticks else 0
        self.first_tick = self.ticks[0] if self.ticks else 0
        self.dt = self.body[self.last_tick].dt if self.ticks else float("nan")
        self.realtime = self._is_realtime()
        self.commanded_set = set(self.commanded)

    def _is_realtime(self):
        """Realtime logs publish BODY_STATE about dt apart in wall clock; asv_sim is far faster."""
        u = [self.body[k].utime for k in self.ticks[:: max(1, len(self.ticks) // 200)]]
        steps = [(b - a) for a, b in zip(u, u[1:]) if b > a]
        if len(self.ticks) < 3 or not steps:
            return False
        stride = max(1, len(self.ticks) // 200)
        per_tick = sorted(steps)[len(steps) // 2] / stride
        return per_tick > 0.5 * self.dt * 1e6

    # ----------------------------------------------------------------- helpers
    def of_kind(self, kind, leg=None, after=None, before=None):
        out = []
        for e in self.events:
            if e.kind != kind or (leg is not None and e.leg != leg):
                continue
            if after is not None and e.tick < after:
                continue
            if before is not None and e.tick >= before:
                continue
            out.append(e)
        return out

    def body_at(self, tick):
        """BODY_STATE of tick, or of the nearest earlier tick."""
        if tick in self.body:
            return self.body[tick]
        i = bisect.bisect_right(self.ticks, tick) - 1
        return self.body[self.ticks[i]] if i >= 0 else (self.body[self.ticks[0]] if self.ticks else None)

    def position(self, tick):
        if tick <= 0 and 0 not in self.body:
            b = self.body_at(self.first_tick)
            # before the first published state: the body has not moved more than one tick
            return tuple(b.position) if b else None
        b = self.body_at(tick)
        return tuple(b.position) if b else None

    def seconds(self, e0, e1):
        """Time between two events: ticks x dt in asv_sim, wall clock in a realtime set."""
        if self.realtime and e0.utime > 0 and e1.utime > 0:
            return (e1.utime - e0.utime) / 1e6
        return (e1.tick - e0.tick) * self.dt

    def missed(self, leg, lo, hi):
        """Commanded ticks in [lo, hi) without an in-time state from leg."""
        return [k for k in self.commanded if lo <= k < hi and k not in self.in_time[leg]]


class LogTrace:
    """The trace_properties.Trace interface (rows, state, foot, ['gait']) over a log's LEG_STATE and
    BODY_STATE: row r is tick first_tick + r; a tick without a state from a leg repeats its last one."""

    def __init__(self, run):
        self.run = run
        self.base = run.first_tick
        self.rows = run.last_tick - run.first_tick + 1 if run.ticks else 0
        self._state, self._foot = {}, {}
        for leg in range(1, 7):
            st, ft, last = [], [], None
            for r in range(self.rows):
                m = run.legs[leg].get(self.base + r)
                if m is not None and all(math.isfinite(v) for v in m.foot_earth):
                    last = m
                if last is None:
                    st.append(-1)
                    ft.append((math.nan,) * 3)
                else:
                    st.append(last.sub_phase)
                    ft.append(tuple(last.foot_earth))
            self._state[leg], self._foot[leg] = st, ft
        gait = []
        for r in range(self.rows):
            b = run.body_at(self.base + r)
            gait.append("ftl" if b is not None and b.gait == GAIT_FTL else "wave")
        self.cols = {"gait": gait}

    def __getitem__(self, name):
        return self.cols[name]

    def state(self, leg, k):
        return self._state[leg][k]

    def foot(self, leg, frame, k):
        assert frame == "e"
        return self._foot[leg][k]

    def tick(self, row):
        return self.base + row


def ftl_follow_after(tr, from_tick, to_tick=None, tick_of_row=None, fault_ticks=(), oldfh_of=None):
    """(count, worst [m], details) of FTL touchdowns of legs 3..6 whose transfer began after from_tick
    (and touched down before to_tick), against the last lift-off of the leg two numbers ahead at or
    before that transfer began (where it really stood). trace_properties' _touchdowns/_liftoffs.
    A touchdown whose transfer was interrupted by a fault (a tick of fault_ticks) is a contained
    placement straight down, not a following step: it is left out. With oldfh_of(leader, tick) (the
    leader's reported old foothold, from the log), the leader's foothold is that one at the tick
    before the transfer began: a leader that was put down short of its foothold by a containment
    and re-lifted at the resume stood on a contained spot, which is not a foothold of the chain
    (docs/fault_tolerance.md, planned resume)."""
    tick_of = tick_of_row or (lambda r: r + 1)
    count, worst, details = 0, 0.0, []
    for leg in (3, 4, 5, 6):
        lead = _liftoffs(tr, leg - 2)
        for k, start, pos in _touchdowns(tr, leg):
            if start is None or tr["gait"][k] != "ftl":
                continue
            if tick_of(start) <= from_tick or (to_tick is not None and tick_of(k) >= to_tick):
                continue
            if any(tick_of(start) <= f <= tick_of(k) for f in fault_ticks):
                continue
            prior = [(lk, p) for (lk, p) in lead if lk <= start]
            if not prior:
                continue
            lk, p = prior[-1]
            chain = oldfh_of(leg - 2, tick_of(start) - 1) if oldfh_of else None
            if chain is not None:
                p = (chain[0], chain[1], pos[2])
            d = math.dist(pos, p)
            worst = max(worst, d)
            count += 1
            details.append(
                {
                    "leg": leg,
                    "touchdown_tick": tick_of(k),
                    "transfer_start_tick": tick_of(start),
                    "leader": leg - 2,
                    "leader_liftoff_tick": tick_of(lk),
                    "error_m": d,
                }
            )
    return count, worst, details


def _action(text):
    m = re.search(r"\b(" + "|".join(ACTIONS) + r")\b", text.lower())
    return m.group(1) if m else None


def _scenario_faults(scenario):
    if not scenario:
        return []
    dt = scenario["dt"]
    out = []
    for i, f in enumerate(scenario.get("faults", [])):
        if f.get("target") == "supervisor":
            continue
        d = dict(f)
        d["index"] = i
        d["acts_tick"] = int(round(f["t"] / dt)) + 1
        out.append(d)
    return out


def _injections(run, scenario):
    """Every KIND_FAULT_INJECTED on a leg, with its action and parameters. Paired in order, per
    leg, with the scenario's faults when their counts agree; else the action is read from the text."""
    evs = [e for e in run.of_kind(event_t.KIND_FAULT_INJECTED) if 1 <= e.leg <= 6]
    sf = _scenario_faults(scenario)
    notes = []
    by_leg_s = {}
    for f in sf:
        by_leg_s.setdefault(f["leg"], []).append(f)
    by_leg_e = {}
    for e in evs:
        by_leg_e.setdefault(e.leg, []).append(e)
    out = []
    for leg, lst in by_leg_e.items():
        spec = by_leg_s.get(leg, [])
        use = len(spec) == len(lst)
        if spec and not use:
            notes.append(
                f"leg {leg}: {len(lst)} injection events for {len(spec)} scenario faults: actions read "
                "from the event texts"
            )
        for i, e in enumerate(lst):
            d = {"event": e, "leg": leg, "action": _action(e.text), "params": {}, "acts_tick": None}
            if use:
                f = spec[i]
                d["action"] = f["fault"]
                d["params"] = {k: v for k, v in f.items() if k not in ("t", "fault", "leg", "index", "acts_tick")}
                d["t"] = f["t"]
                d["acts_tick"] = f["acts_tick"]
                if d["action"] != (_action(e.text) or d["action"]):
                    notes.append(
                        f"leg {leg}: injection event {e.text!r} paired with scenario fault {f['fault']} at t {f['t']}"
                    )
            # the fault acts before the tick after the event's (asv_sim: before tick round(t/dt)+1, the
            # event is stamped round(t/dt); ./asv up: when the launcher saw that tick's BODY_STATE)
            d["scenario_acts_tick"] = d["acts_tick"]
            if e.tick >= 0:
                d["acts_tick"] = e.tick + 1
            out.append(d)
    # scenario faults that produced no event
    for leg, spec in by_leg_s.items():
        n = len(by_leg_e.get(leg, []))
        if n < len(spec):
            for f in spec[n:]:
                if f["acts_tick"] <= run.last_tick:
                    notes.append(f"scenario fault {f['fault']} leg {leg} at t {f['t']}: no KIND_FAULT_INJECTED event")
    out.sort(key=lambda d: (d["event"].tick, d["event"].index))
    return out, notes


def _first_tick(run, lo, hi, pred):
    for k in run.ticks[bisect.bisect_left(run.ticks, lo) :]:
        if k >= hi:
            break
        if pred(run.body[k]):
            return k
    return None


def _still(b):
    return max(abs(v) for v in b.rates) < STILL


def _contact(run, leg, tick):
    v = run.vehicle.get(tick)
    return None if v is None else bool(v.contact[leg - 1])


def _slip(run, leg, tick):
    v = run.vehicle.get(tick)
    return None if v is None else v.slip[leg - 1]


def _rot(euler):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (body_state_t.euler) as rows."""
    r, p, y = euler
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def carried(b0, b1, point):
    """Where an earth point fixed in the body at BODY_STATE b0 is at BODY_STATE b1."""
    R0, R1 = _rot(b0.euler), _rot(b1.euler)
    d = [point[i] - b0.position[i] for i in range(3)]
    local = [sum(R0[j][i] * d[j] for j in range(3)) for i in range(3)]  # R0^T d
    return tuple(sum(R1[i][j] * local[j] for j in range(3)) + b1.position[i] for i in range(3))


def _first_miss_streak(misses, limit):
    """First tick of the first run of `limit` consecutive ticks in the sorted list misses."""
    s = set(misses)
    for k in misses:
        if all(k + j in s for j in range(limit)):
            return k
    return None


def analyse(run, scenario=None, trace=None, miss_limit=MISS_LIMIT):
    """The metrics of one run (a dict, JSON-ready after _clean): see the module docstring."""
    if isinstance(scenario, str):
        with open(scenario) as f:
            scenario = json.load(f)
    if isinstance(run, str):
        run = RunLog(run)
    tr = Trace(trace) if isinstance(trace, str) else trace
    tick_of_row = (lambda r: r + 1) if tr is not None else None
    if tr is None:
        tr = LogTrace(run)
        tick_of_row = tr.tick
    dt = run.dt
    injections, notes = _injections(run, scenario)
    faults_ev = run.of_kind(event_t.KIND_LEG_FAULT)
    end = run.last_tick + 1

    # pair every LEG_FAULT with the latest causing injection of its leg at or before it, unless the leg
    # was declared recovered in between (then it is a new fault: false when nothing was injected)
    recovered_ev = run.of_kind(event_t.KIND_LEG_RECOVERED)

    def order(e):
        return (e.tick, e.index)

    paired, false_faults, repeats = {}, [], []
    for f in faults_ev:
        cands = [
            d for d in injections if d["leg"] == f.leg and d["action"] not in ENDS and order(d["event"]) <= order(f)
        ]
        if cands and any(x.leg == f.leg and order(cands[-1]["event"]) < order(x) < order(f) for x in recovered_ev):
            cands = []
        if not cands:
            false_faults.append(f.brief())
            continue
        d = cands[-1]
        key = id(d)
        if key in paired:
            repeats.append({"fault": f.brief(), "injection": d["event"].brief()})
            continue
        paired[key] = f

    causing = [d for d in injections if d["action"] not in ENDS]
    results, undetected = [], []
    for idx, d in enumerate(causing):
        e, leg = d["event"], d["leg"]
        acts = d["acts_tick"] if d["acts_tick"] is not None else e.tick
        nxt = [c["acts_tick"] or c["event"].tick for c in causing[idx + 1 :]]
        win_end = min(nxt) if nxt else end
        ends = [
            x
            for x in injections
            if x["leg"] == leg
            and x["action"] in ENDS
            and x["event"].tick >= e.tick
            and (x["acts_tick"] or x["event"].tick) < win_end
        ]
        end_inj = ends[0] if ends else None
        exposure_end = (end_inj["acts_tick"] or end_inj["event"].tick) if end_inj else win_end
        misses = run.missed(leg, acts, exposure_end)
        streak = _first_miss_streak(misses, miss_limit)
        base = acts - 1  # the last state before the fault acts
        r = {
            "leg": leg,
            "kind": d["action"],
            "params": d["params"],
            "injection": e.brief(),
            "acts_tick": acts,
            "scenario_acts_tick": d.get("scenario_acts_tick"),
            "ended_by": end_inj["event"].brief() if end_inj else None,
            "missed_states": len(misses),
            "first_missed_tick": misses[0] if misses else None,
            "miss_streak_tick": streak,
            "rule_expects_fault": streak is not None,
            "sub_phase_at_fault": (run.legs[leg][base].sub_phase if base in run.legs[leg] else None),
            "supporting": _contact(run, leg, base),
        }
        f = paired.get(id(d))
        r["detected"] = f is not None
        # the leg may already have been faulty when the fault was injected (a fault before it, not yet
        # recovered): then there is nothing new to detect
        before = [x for x in faults_ev if x.leg == leg and order(x) < order(e)]
        r["already_faulty_since"] = None
        if before and not any(x.leg == leg and order(before[-1]) < order(x) < order(e) for x in recovered_ev):
            r["already_faulty_since"] = before[-1].tick
        if f is None:
            # no fault: still, a state that was not sent (drop) is a tick without a setpoint for
            # asv_vehicle: report that leg's slip while the injection lasted (+ 2 ticks) apart
            hi = min(exposure_end + 2, win_end)
            slips = [s for s in (_slip(run, leg, k) for k in range(acts, hi)) if s is not None]
            r["affected_slip_m"] = max(slips) if slips else 0.0
            r["affected_window"] = [acts, hi]
            undetected.append(r)
            results.append(r)
            continue
        F = f.tick
        r["fault"] = f.brief()
        r["latency_ticks"] = f.latency_ticks
        r["latency_s"] = _num(f.latency_s)
        r["latency_ticks_own"] = F - e.tick if e.tick >= 0 else F - acts
        r["latency_from_acting_ticks"] = F - acts + 1  # ticks of the fault up to and including F
        r["latency_from_streak_ticks"] = (F - streak + 1) if streak is not None else None

        restarted = [x for x in run.of_kind(event_t.KIND_PROCESS_RESTARTED, leg, after=e.tick, before=win_end)]
        recovered = [x for x in run.of_kind(event_t.KIND_LEG_RECOVERED, leg, after=F, before=win_end)]
        rec = recovered[0] if recovered else None
        resumed = [x for x in run.of_kind(event_t.KIND_WALKING_RESUMED, after=(rec.tick if rec else F), before=win_end)]
        res = resumed[0] if resumed else None
        stopped_end = res.tick if res else win_end
        safe = run.of_kind(event_t.KIND_SAFE_STOP, after=F, before=stopped_end + 1)
        ss = safe[0] if safe else None
        still = _first_tick(run, F, stopped_end, _still)
        holds = still is not None and all(_still(run.body[k]) for k in run.ticks if still <= k < stopped_end)
        r["safe_stop"] = ss.brief() if ss else None
        m = re.search(r"margin\s*[:=]?\s*(-?[0-9.]+(?:e-?\d+)?)", ss.text) if ss else None
        r["safe_stop_margin_m"] = float(m.group(1)) if m else None
        r["safe_stop_negative"] = bool(ss and "NEGATIVE" in ss.text)
        r["standstill_tick"] = still
        r["standstill_holds"] = holds
        r["time_to_standstill_s"] = (still - F) * dt if still is not None else None
        r["time_to_safe_stop_s"] = _num(ss.latency_s) if ss else None
        # the body's stopping distance: its travel until walking resumes (or the run / window ends);
        # rates below 1e-3 still move it a little after the standstill tick
        p_base, p_F, p_stop = run.position(base), run.position(F), run.position(stopped_end - 1)
        r["stop_distance_from_acting_m"] = math.dist(p_stop, p_base)
        r["stop_distance_from_detection_m"] = math.dist(p_stop, p_F)
        r["stop_distance_at_standstill_m"] = math.dist(run.position(still), p_base) if still is not None else None
        # ... and of the body point where the failed leg's foot was (turning moves it more than the centre)
        v0 = run.vehicle.get(base)
        b_base, b_stop = run.body_at(base), run.body_at(stopped_end - 1)
        if v0 is not None and b_base is not None:
            foot0 = tuple(v0.foot_earth[leg - 1])
            r["stop_distance_at_foot_m"] = math.dist(carried(b_base, b_stop, foot0), foot0)
        else:
            r["stop_distance_at_foot_m"] = None
        # drag of the failed leg's foot: while it stays in contact from the fault on
        supporting = bool(r["supporting"])
        lift = None
        if supporting:
            lift = next((k for k in range(acts, win_end) if _contact(run, leg, k) is False), None)
        rec_end = (rec.tick + 1) if rec else win_end
        drag_end = (
            (lift if lift is not None else win_end) if supporting else max(rec_end, min(stopped_end + 1, win_end))
        )
        slips = [s for s in (_slip(run, leg, k) for k in range(acts, min(drag_end, win_end))) if s is not None]
        r["drag_m"] = max(slips) if slips else 0.0
        # a foot in contact either stays in the earth frame (a live leg) or moves with the body (a locked
        # one); "jump": the largest step of the failed leg's foot that is neither (e.g. a restarted leg
        # taking an echo that is not where the foot is)
        jump, jump_tick = 0.0, None
        for k in range(acts + 1, min(drag_end, win_end)):
            va, vb = run.vehicle.get(k - 1), run.vehicle.get(k)
            ba, bb = run.body.get(k - 1), run.body.get(k)
            if None in (va, vb, ba, bb) or not (va.contact[leg - 1] and vb.contact[leg - 1]):
                continue
            fa, fb = tuple(va.foot_earth[leg - 1]), tuple(vb.foot_earth[leg - 1])
            # along the ground, like the vehicle's slip: a foot lifting inside the 1 mm contact band
            # moves vertically without slipping
            j = min(math.dist(fa[:2], fb[:2]), math.dist(carried(ba, bb, fa)[:2], fb[:2]))
            if j > jump:
                jump, jump_tick = j, k
        r["failed_foot_jump_m"] = jump
        r["failed_foot_jump_tick"] = jump_tick if jump > 1e-9 else None
        r["drag_window"] = [acts, drag_end]
        r["locked_until_tick"] = lift
        # body travel over the same window: what a locked foot would be dragged by
        r["body_travel_while_locked_m"] = math.dist(run.position(min(drag_end, win_end) - 1), p_base)
        margins = [run.body[k].stability_margin for k in run.ticks if F <= k < win_end]
        stopped = [run.body[k].stability_margin for k in run.ticks if F <= k < stopped_end]
        r["min_margin_after_fault_m"] = min(margins) if margins else None
        r["min_margin_stopped_m"] = min(stopped) if stopped else None
        r["margin_negative"] = bool(stopped and min(stopped) <= 0)
        r["cwv_leg_states_after_fault"] = sum(
            1
            for l in range(1, 7)
            for k, s in run.legs[l].items()
            if F <= k < win_end and s.warnings & leg_state_t.WARN_OUTSIDE_CWV
        )
        r["cwv_body_ticks_after_fault"] = sum(
            1 for k in run.ticks if F <= k < win_end and run.body[k].warnings & body_state_t.WARN_OUTSIDE_CWV
        )
        r["restarted"] = restarted[0].brief() if restarted else None
        r["recovered"] = rec.brief() if rec else None
        r["recovery_s"] = _num(rec.latency_s) if rec else None
        r["recovery_from_restart_s"] = run.seconds(restarted[0], rec) if (rec and restarted) else None
        r["recovery_from_fault_s"] = run.seconds(f, rec) if rec else None
        # from what ends the fault: the restarted process (kill), else the thaw / clear injection
        start_ev = restarted[0] if restarted else (end_inj["event"] if end_inj else None)
        r["recovery_from_end_s"] = (
            run.seconds(start_ev, rec) if (rec and start_ev and rec.tick >= start_ev.tick) else None
        )
        r["recovery_started_by"] = (
            (KIND_NAMES.get(start_ev.kind) if restarted else (end_inj["action"] if end_inj else None))
            if start_ev
            else None
        )
        r["resumed"] = res.brief() if res else None
        walking_after = res is not None and any(
            run.body[k].mode == body_state_t.MODE_WALKING for k in run.ticks if res.tick <= k < win_end
        )
        r["mode_walking_after_resume"] = walking_after
        r["walking_resumed"] = bool(res is not None and walking_after)
        r["faulty_bit_seen"] = any(run.body[k].faulty_legs & (1 << (leg - 1)) for k in run.ticks if F <= k < win_end)
        modes = [run.body[k].mode for k in run.ticks if F < k < stopped_end]
        r["modes_while_stopped"] = sorted(set(modes))
        if res is not None and run.body_at(res.tick).gait == GAIT_FTL:

            def oldfh_of(leader, tick):
                m = run.legs[leader].get(tick)
                return tuple(m.old_foothold) if m is not None else None

            n, worst, det = ftl_follow_after(tr, res.tick, win_end, tick_of_row, [x.tick for x in faults_ev], oldfh_of)
            r["ftl_follow"] = {
                "count": n,
                "max_m": worst if n else None,
                "worst": max(det, key=lambda x: x["error_m"]) if det else None,
            }
        else:
            r["ftl_follow"] = None
        results.append(r)

    # healthy slip: every foot, except a failed leg's locked supporting foot while it stays down
    excl = {}
    for r in results:
        if r.get("detected"):
            # the failed leg is not healthy while it is locked (supporting: until it lifts) or, from the
            # air, until it is recovered (its drag covers that)
            excl.setdefault(r["leg"], []).append(tuple(r["drag_window"]))
        elif not r.get("detected"):
            excl.setdefault(r["leg"], []).append(tuple(r["affected_window"]))
    worst, where = 0.0, None
    for k, v in run.vehicle.items():
        for i in range(6):
            if any(a <= k < b for a, b in excl.get(i + 1, ())):
                continue
            if v.slip[i] > worst:
                worst, where = v.slip[i], {"leg": i + 1, "tick": k}
    counts = {}
    for e in run.events:
        n = KIND_NAMES.get(e.kind, str(e.kind))
        counts[n] = counts.get(n, 0) + 1
    return _clean(
        {
            "log": run.path,
            "scenario": (scenario or {}).get("name"),
            "dt": dt,
            "ticks": run.last_tick,
            "clock": "realtime" if run.realtime else "sim",
            "undecoded": run.undecoded,
            "gait": "ftl" if run.ticks and run.body[run.ticks[0]].gait == GAIT_FTL else "wave",
            "faults": results,
            "injections_without_fault": [
                {
                    "leg": r["leg"],
                    "kind": r["kind"],
                    "params": r["params"],
                    "acts_tick": r["acts_tick"],
                    "missed_states": r["missed_states"],
                    "rule_expects_fault": r["rule_expects_fault"],
                    "affected_slip_m": r["affected_slip_m"],
                }
                for r in undetected
            ],
            "false_faults": false_faults,
            "repeated_faults": repeats,
            "healthy_slip_max_m": worst,
            "healthy_slip_where": where,
            "max_slip_m": max((v.max_slip for v in run.vehicle.values()), default=0.0),
            "event_counts": counts,
            "notes": notes,
            "distance_m": math.dist(run.position(run.last_tick), run.position(run.first_tick)) if run.ticks else 0.0,
        }
    )


def drag_series(run, leg, from_tick, step=1):
    """[(tick, slip of leg's foot [m], body travel since the body state of from_tick - 1 [m], contact)]."""
    if isinstance(run, str):
        run = RunLog(run)
    p0 = run.position(from_tick - 1)
    out = []
    for k in range(from_tick, run.last_tick + 1, step):
        v = run.vehicle.get(k)
        if v is None:
            continue
        out.append((k, v.slip[leg - 1], math.dist(run.position(k), p0), bool(v.contact[leg - 1])))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log", nargs="?")
    ap.add_argument("--scenario", help="the run's scenario (pairs injections with its faults)")
    ap.add_argument("--trace", help="the run's trace CSV for the FTL follow check (default: from the log)")
    ap.add_argument("--indent", type=int, default=None)
    ap.add_argument("--batch", action="store_true", help="JSON requests on stdin, one result line each")
    a = ap.parse_args(argv)
    if a.batch:
        for line in sys.stdin:
            line = line.strip()
            if not line:
                continue
            try:
                req = json.loads(line)
                out = analyse(req["log"], req.get("scenario"), req.get("trace"))
            except Exception as e:  # report and go on
                out = {"error": f"{type(e).__name__}: {e}", "log": line}
            sys.stdout.write(json.dumps(out, allow_nan=False) + "\n")
            sys.stdout.flush()
        return 0
    if not a.log:
        ap.error("a log is needed (or --batch)")
    if not os.path.isfile(a.log):
        print(f"fault_metrics: log not found: {a.log}", file=sys.stderr)
        return 2
    print(json.dumps(analyse(a.log, a.scenario, a.trace), indent=a.indent, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
