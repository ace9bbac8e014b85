"""Evaluation of one matrix run against the goals (docs/fault_tolerance.md): the metrics of its LCM
log (asvctl.fault_metrics --batch in the venv) and whether each goal was met."""

import json
import re
import subprocess

from .. import paths
from ..errors import Failure
from .matrix import DETECT_TICKS, FOLLOW_MAX, KINDS, NO_STANDSTILL, RECOVERY_S, SLIP_ZERO


class Metrics:
    """asvctl.fault_metrics --batch in the venv's python: one request line -> one result line."""

    def __init__(self, env):
        self.p = subprocess.Popen(
            paths.module_cmd("fault_metrics", "--batch"),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
            start_new_session=True,
        )

    def __call__(self, log, scenario=None):
        self.p.stdin.write(json.dumps({"log": log, "scenario": scenario}) + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise Failure(f"asvctl.fault_metrics ended (status {self.p.poll()})")
        return json.loads(line)

    def close(self):
        try:
            self.p.stdin.close()
            self.p.wait(10)
        except (OSError, subprocess.TimeoutExpired):
            self.p.kill()


def expected_fault(kind, fault_record):
    exp = KINDS[kind][3]
    if exp == "rule":
        return bool(fault_record.get("rule_expects_fault"))
    return exp


def evaluate(kind, res, realtime=False):
    """(misses, the fault record) of one run against the goals. Realtime, ./asv up restarts a dead
    leg after 0.2 s (not the scenario's restart_backoff): a kill resumes before any standstill."""
    miss = []
    if "error" in res:
        return [f"metrics failed: {res['error']}"], None
    faults = res.get("faults") or []
    fr = faults[0] if faults else None
    if res.get("false_faults"):
        ff = res["false_faults"]
        miss.append(
            f"{len(ff)} false fault(s): "
            + ", ".join(f"leg {x['leg']} tick {x['tick']} ({short_cause(x['text'])})" for x in ff[:3])
        )
    if res.get("healthy_slip_max_m", 0) > SLIP_ZERO:
        miss.append(f"healthy foot slip {res['healthy_slip_max_m']:.3g} m at {res.get('healthy_slip_where')}")
    if fr is None:
        miss.append("no injection event")
        return miss, None
    exp = expected_fault(kind, fr)
    if exp and not fr["detected"]:
        miss.append(
            "fault not detected"
            + (
                f" (the leg was already faulty since tick {fr['already_faulty_since']})"
                if fr.get("already_faulty_since") is not None
                else ""
            )
        )
    if not exp and fr["detected"]:
        miss.append(f"fault below the threshold (tick {fr['fault']['tick']})")
    if fr["detected"]:
        lat = fr["latency_from_streak_ticks"] if kind.startswith("drop") else fr["latency_ticks"]
        if lat is None or lat < 0 or lat > DETECT_TICKS:
            miss.append(f"detection latency {lat} ticks")
        if (
            not kind.startswith("drop")
            and fr["latency_ticks_own"] is not None
            and fr["latency_ticks_own"] > DETECT_TICKS
        ):
            miss.append(f"detection {fr['latency_ticks_own']} ticks after the injection event")
        if fr["supporting"] and fr["drag_m"] > stop_distance(fr) + SLIP_ZERO:
            miss.append(f"drag {fr['drag_m']:.4f} m > stopping distance {stop_distance(fr):.4f} m")
        # a delayed or dropping leg still sends (late, or some) setpoints: its own foot lags behind
        # them, which is the fault's effect, reported in the tables; a silent leg's foot must not jump
        silent = not kind.startswith(("delay", "drop"))
        if silent and fr.get("failed_foot_jump_m", 0) > SLIP_ZERO:
            miss.append(
                f"the failed leg's supporting foot jumped {fr['failed_foot_jump_m']:.4f} m at tick "
                f"{fr['failed_foot_jump_tick']}"
            )
        if silent and not fr["supporting"] and fr["drag_m"] > SLIP_ZERO:
            miss.append(f"foot in the air at the fault dragged {fr['drag_m']:.3g} m")
        no_stop = kind in NO_STANDSTILL or (realtime and kind == "kill")
        if not no_stop and (fr.get("standstill_tick") is None or not fr.get("safe_stop")):
            miss.append("no standstill / SAFE_STOP")
        elif (
            fr.get("safe_stop")
            and fr.get("standstill_tick") is not None
            and fr["safe_stop"]["tick"] < fr["standstill_tick"]
        ):
            miss.append(
                f"SAFE_STOP at tick {fr['safe_stop']['tick']} before the rates are below 1e-3 "
                f"(tick {fr['standstill_tick']})"
            )
        rec = recovery_s(kind, fr)
        if rec is None:
            miss.append("not recovered")
        elif rec > RECOVERY_S:
            miss.append(f"recovery {rec:.2f} s")
        if not fr["walking_resumed"]:
            miss.append("walking not resumed")
        fol = fr.get("ftl_follow")
        if res.get("gait") == "ftl" and fr["walking_resumed"]:
            if not fol or not fol["count"]:
                miss.append("no FTL following touchdown after the resume")
            elif fol["max_m"] > FOLLOW_MAX:
                miss.append(f"FTL follow error {fol['max_m'] * 1000:.1f} mm")
    return miss, fr


def short_cause(text):
    """'leg 3 faulty: invalid state: joints beyond ... (d1 ..); stopping: ...' -> 'invalid state: joints beyond ...'"""
    t = text.split("faulty:", 1)[-1].split(";", 1)[0].strip()
    return re.sub(r"\s*\(.*?\)", "", t)[:60]


def stop_distance(fr):
    """The body's stopping distance at the failed foot (the body point where it stood; the centre's
    travel when unknown): what a foot locked in the body is dragged by."""
    v = fr.get("stop_distance_at_foot_m")
    return v if v is not None else fr["stop_distance_from_acting_m"]


def recovery_s(kind, fr):
    """Recovery time: from the restarted process (kill) or the end of the fault (thaw / clear)."""
    if not fr.get("recovered"):
        return None
    if fr.get("recovery_from_end_s") is not None:
        return fr["recovery_from_end_s"]
    return fr.get("recovery_s")
