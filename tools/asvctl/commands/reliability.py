"""./asv reliability: the fault matrix (docs/fault_tolerance.md) -> docs/reliability.md."""

import datetime
import json
import os
import platform
import re
import shlex
import signal
import statistics
import subprocess
import sys
import time

from .. import (
    paths,
    procstat,  # shared with the tests
    runs,
    setup_env,
    ui,
)
from ..errors import Failure, UsageError

NAME = "reliability"
ORDER = 45
HELP = "run the fault matrix (in-process and realtime) and write docs/reliability.md"
DESCRIPTION = """\
Set up and build (--no-build: use build/ as it is), then run the fault matrix of
docs/fault_tolerance.md and write the reliability report (default docs/reliability.md):

1. in-process (build/bin/asv_sim, deterministic): every fault kind -- kill (automatic restart),
   freeze + thaw, delay above (30 ms) and below (5 ms) the miss limit at dt 10 ms, drop above (0.5)
   and below (0.02) with a seed, garble -- on every leg 1..6, injected once in the middle of a
   support phase and once in the middle of a transfer phase of that leg (the phases are read from
   a fault-free run's trace), in both gaits (wave: vx 0.5 m/s straight; FTL: speed 0.5 m/s),
   with "auto_resume": true. The scenario files are written to out/reliability/.
2. realtime (skipped with --no-realtime): a few runs of each kind through
   `./asv up --scenario F --allow-fault-injection --log L`, and a fuzz run of
   asvctl.lcm_tools.fuzz against a standing set (HEARTBEAT counters before and after).

Each run's log is measured by asvctl.fault_metrics (the venv's python). One line per run; a
summary at the end. Goals (issue 5): detection within 3 ticks at 100 Hz (drop: of the first run of
missed states that makes a fault), zero healthy-foot slip (< 1e-6 m), drag of a failed supporting
foot <= the body's stopping distance from the moment of the fault, recovery within 2 s of the
restarted process starting (thaw/clear for the other kinds), below the threshold no fault, no false
fault, walking resumed, and in FTL after the resume following feet within 1 mm of the leading
feet's footholds.

--runs N: N injection moments per (kind, leg, phase, gait), spread over the phase (and a different
drop seed each), and N realtime runs per kind. --quick: legs 1 and 3 only and fewer realtime runs
and fuzz messages.

exit status: 0 every goal met, 1 a goal missed (or a run failed), 2 bad options, 130 Ctrl-C."""

KEEP_MISSED = 2  # logs kept per (kind, gait) of runs that missed a goal (--keep-logs: every log)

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

OUT_DIR = os.path.join(paths.OUT, "reliability")
DEFAULT_REPORT = os.path.join(paths.ROOT, "docs", "reliability.md")
HOSTILE_DOC = os.path.join(paths.ROOT, "docs", "hostile_input.md")


def add_arguments(p):
    p.add_argument(
        "--runs",
        type=int,
        default=1,
        metavar="N",
        help="injection moments per matrix cell and realtime runs per kind (default 1)",
    )
    p.add_argument("--out", metavar="F.md", default=DEFAULT_REPORT, help="the report (default docs/reliability.md)")
    p.add_argument("--quick", action="store_true", help="legs 1 and 3 only; fewer realtime runs and fuzz messages")
    p.add_argument("--no-realtime", action="store_true", help="in-process runs only (no ./asv up, no fuzz run)")
    p.add_argument("--no-build", action="store_true", help="use build/ as it is (no set-up or build)")
    p.add_argument(
        "--keep-logs",
        action="store_true",
        help="keep every run's log in out/reliability/logs (default: those of the first 2 runs per kind "
        "and gait that missed a goal)",
    )
    p.add_argument(
        "--fuzz-count",
        type=int,
        default=None,
        metavar="N",
        help="malformed messages of the fuzz run (default 100000, --quick 20000)",
    )


# ------------------------------------------------------------------------------- scenario helpers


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


# --------------------------------------------------------------------------------- measurements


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


def one_line(i, n, cell, res, miss, fr, seconds):
    tag = f"[{i}/{n}] {cell['gait']:<4} {cell['kind']:<7} leg {cell['leg']} {cell['phase']:<8} t {cell['t']:<6g}"
    if fr is None:
        return f"{tag}: {'; '.join(miss) or 'ok'}"
    if fr["detected"]:
        parts = [
            f"fault +{fr['latency_ticks']} ticks",
            f"standstill {fmt(fr.get('time_to_standstill_s'), 2)} s",
            f"drag {fmt(fr['drag_m'], 4)} m{'' if fr['supporting'] else ' (in air)'}"
            f" / stop {fmt(stop_distance(fr), 4)} m",
            f"slip {res['healthy_slip_max_m']:.1e}",
            f"recovery {fmt(recovery_s(cell['kind'], fr), 2)} s",
            "resumed" if fr["walking_resumed"] else "NOT resumed",
        ]
        if fr.get("ftl_follow"):
            parts.append(
                f"follow {fmt(fr['ftl_follow']['max_m'] and fr['ftl_follow']['max_m'] * 1000, 2)} mm"
                f" (n {fr['ftl_follow']['count']})"
            )
    else:
        parts = [f"no fault ({fr['missed_states']} missed states)", f"slip {res['healthy_slip_max_m']:.1e}"]
    status = "MISS: " + "; ".join(miss) if miss else "ok"
    return f"{tag}: {', '.join(parts)} [{seconds:.1f} s] {status}"


def fmt(v, nd=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


# ------------------------------------------------------------------------------------ in-process


def sim_probe(env, sim, work):
    """None when asv_sim simulates scenario faults; else the reason."""
    sc = fault_scenario("wave", "kill", 3, 0.5, name="rel_probe", after_s=0.5)
    path = os.path.join(work, "probe.json")
    write_json(path, sc)
    r = subprocess.run([sim, path, "--quiet"], capture_output=True, text=True, env=env, timeout=60)
    if r.returncode == 2:
        return (r.stderr.strip().splitlines() or ["exit 2"])[0]
    if r.returncode not in (0, 1):
        return f"asv_sim ended with status {r.returncode}: {r.stderr.strip()[-300:]}"
    return None


def run_matrix(args, env, metrics, work):
    sim = paths.binary("asv_sim")
    if not os.access(sim, os.X_OK):
        raise Failure(f"{paths.rel(sim)} was not built")
    why = sim_probe(env, sim, work)
    if why:
        raise Failure(f"asv_sim does not simulate scenario faults yet: {why}")
    legs = (1, 3) if args.quick else (1, 2, 3, 4, 5, 6)
    logs = os.path.join(work, "logs")
    os.makedirs(logs, exist_ok=True)
    # fault-free runs: where each leg is in support / transfer
    times = {}
    for gait in GAITS:
        base = base_scenario(gait, PHASE_FROM_S + 8.0)
        bp = os.path.join(work, f"{base['name']}.json")
        write_json(bp, base)
        tr = os.path.join(logs, f"{base['name']}.csv")
        r = subprocess.run([sim, bp, "--trace", tr, "--quiet"], capture_output=True, text=True, env=env, timeout=120)
        if r.returncode != 0:
            raise Failure(f"fault-free {gait} run failed ({r.returncode}): {r.stderr.strip()[-500:]}")
        states = read_states(tr)
        for leg in legs:
            for ph in PHASES:
                ts, iv = injection_times(states, leg, ph, args.runs)
                times[(gait, leg, ph)] = (ts, iv)
    cells = []
    for gait in GAITS:
        for kind in KINDS:
            for leg in legs:
                for ph in PHASES:
                    ts, iv = times[(gait, leg, ph)]
                    for j, t in enumerate(ts):
                        cells.append(
                            {
                                "gait": gait,
                                "kind": kind,
                                "leg": leg,
                                "phase": ph,
                                "t": t,
                                "j": j,
                                "interval": iv,
                                "seed": DROP_SEEDS.get(kind, 1) + 100 * j,
                            }
                        )
    ui.info(
        f"in-process fault matrix: {len(cells)} runs of asv_sim "
        f"({len(KINDS)} kinds x {len(legs)} legs x 2 phases x 2 gaits"
        f"{f' x {args.runs} moments' if args.runs > 1 else ''}); scenarios in {paths.rel(work)}/"
    )
    results, kept = [], {}
    for name in os.listdir(logs):  # the previous report's logs
        if name.endswith(".lcmlog"):
            os.remove(os.path.join(logs, name))
    for i, c in enumerate(cells, 1):
        name = f"{c['gait']}_{c['kind']}_leg{c['leg']}_{c['phase']}" + (f"_{c['j'] + 1}" if args.runs > 1 else "")
        sc = fault_scenario(c["gait"], c["kind"], c["leg"], c["t"], seed=c["seed"], name=name)
        sp = os.path.join(work, name + ".json")
        write_json(sp, sc)
        log = os.path.join(logs, name + ".lcmlog")
        t0 = time.monotonic()
        r = subprocess.run([sim, sp, "--log", log, "--quiet"], capture_output=True, text=True, env=env, timeout=300)
        if r.returncode not in (0, 1):
            miss, fr, res = [f"asv_sim exit {r.returncode}: {r.stderr.strip()[-300:]}"], None, {}
        else:
            res = metrics(log, sp)
            miss, fr = evaluate(c["kind"], res)
            if r.returncode == 1:
                miss.append("asv_sim exit 1: " + r.stderr.strip()[-200:])
        line = one_line(i, len(cells), c, res, miss, fr, time.monotonic() - t0)
        print(line, file=sys.stderr, flush=True)
        # keep the logs of the first few runs per kind and gait that missed a goal (about 6 MB each)
        key = (c["kind"], c["gait"])
        keep = args.keep_logs or (miss and kept.get(key, 0) < KEEP_MISSED)
        if miss and keep:
            kept[key] = kept.get(key, 0) + 1
        if not keep and os.path.exists(log):
            os.remove(log)
        results.append(
            {
                "cell": c,
                "scenario": paths.rel(sp),
                "log": paths.rel(log) if os.path.exists(log) else None,
                "result": res,
                "fault": fr,
                "miss": miss,
                "clock": "sim",
            }
        )
    return results


# -------------------------------------------------------------------------------------- realtime


def up_supports_faults(env):
    r = subprocess.run(
        [os.path.join(paths.ROOT, "asv"), "up", "--help"], capture_output=True, text=True, env=env, timeout=60
    )
    return "--allow-fault-injection" in r.stdout


def run_realtime(args, env, metrics, work):
    env = dict(env, ASV_UP_NO_BUILD="1")
    if not up_supports_faults(env):
        ui.warn("realtime runs skipped: ./asv up has no --allow-fault-injection yet (docs/fault_tolerance.md)")
        return None
    n = max(1, args.runs if not args.quick else 1)
    legs = (1, 3)
    kinds = list(KINDS)
    sim = paths.binary("asv_sim")
    logs = os.path.join(work, "logs")
    # the phases once more from a fault-free wave run (same as the matrix)
    base = base_scenario("wave", PHASE_FROM_S + 8.0)
    bp = os.path.join(work, f"{base['name']}.json")
    write_json(bp, base)
    tr = os.path.join(logs, f"{base['name']}.csv")
    subprocess.run([sim, bp, "--trace", tr, "--quiet"], capture_output=True, env=env, timeout=120, check=True)
    states = read_states(tr)
    cells = []
    for kind in kinds:
        for j in range(n):
            leg = legs[j % len(legs)]
            ph = ("support", "transfer")[(j // len(legs)) % 2]
            ts, iv = injection_times(states, leg, ph, 1)
            cells.append(
                {
                    "gait": "wave",
                    "kind": kind,
                    "leg": leg,
                    "phase": ph,
                    "t": ts[0],
                    "j": j,
                    "interval": iv,
                    "seed": DROP_SEEDS.get(kind, 1) + 100 * j,
                }
            )
    ui.info(
        f"realtime runs: {len(cells)} through ./asv up --allow-fault-injection (about "
        f"{PHASE_FROM_S + AFTER_S + 5:.0f} s each)"
    )
    results = []
    for i, c in enumerate(cells, 1):
        name = f"rt_{c['gait']}_{c['kind']}_leg{c['leg']}_{c['phase']}_{c['j'] + 1}"
        sc = fault_scenario(c["gait"], c["kind"], c["leg"], c["t"], seed=c["seed"], name=name)
        sp = os.path.join(work, name + ".json")
        write_json(sp, sc)
        log = os.path.join(logs, name + ".lcmlog")
        if os.path.exists(log):
            os.remove(log)
        t0 = time.monotonic()
        cmd = [
            os.path.join(paths.ROOT, "asv"),
            "up",
            "--scenario",
            sp,
            "--allow-fault-injection",
            "--auto-resume",
            "--log",
            log,
        ]
        try:
            r = subprocess.run(
                cmd, capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL, timeout=sc["duration"] + 90
            )
            rc, err = r.returncode, r.stderr
        except subprocess.TimeoutExpired as e:
            rc, err = (
                "timeout",
                (e.stderr or b"").decode(errors="replace") if isinstance(e.stderr, bytes) else str(e.stderr),
            )
        with open(os.path.join(logs, name + ".up.log"), "w") as f:
            f.write(f"$ {shlex.join(cmd)}\nexit {rc}\n{err}")
        if not os.path.exists(log):
            miss, fr, res = [f"./asv up exit {rc}, no log: {err.strip()[-300:]}"], None, {}
        else:
            res = metrics(log, sp)
            miss, fr = evaluate(c["kind"], res, realtime=True)
            if rc != 0:
                miss.append(f"./asv up exit {rc}")
        print(
            one_line(i, len(cells), c, res, miss, fr, time.monotonic() - t0).replace("[", "[rt ", 1),
            file=sys.stderr,
            flush=True,
        )
        if not miss and not args.keep_logs and os.path.exists(log):
            os.remove(log)
        results.append(
            {
                "cell": c,
                "scenario": paths.rel(sp),
                "log": paths.rel(log) if os.path.exists(log) else None,
                "result": res,
                "fault": fr,
                "miss": miss,
                "clock": "realtime",
                "exit": rc,
            }
        )
    return results


FUZZ_NAMES = ["supervisor", *[f"leg{i}" for i in range(1, 7)], "terrain", "recorder", "vehicle"]
_LEG_STATES = [f"LEG_STATE_{i}" for i in range(1, 7)]
FUZZ_SUBSCRIBED = {  # docs/hostile_input.md, plus EVENT (supervisor) and FAULT_INJECT (legs) of the faults issue
    "supervisor": _LEG_STATES + ["TICK_ACK", "DRIVER_COMMAND", "HEARTBEAT", "EVENT"],
    **{f"leg{i}": ["LEG_COMMAND", "FAULT_INJECT"] for i in range(1, 7)},
    "terrain": [],
    "recorder": ["BODY_STATE", *_LEG_STATES, "EVENT"],
    "vehicle": ["LEG_COMMAND", *_LEG_STATES, "BODY_STATE"],
}


def run_fuzz(args, env, work):
    """A standing realtime set, fuzz.py against it, HEARTBEAT counters before and after."""
    env = dict(env, ASV_UP_NO_BUILD="1")
    count = args.fuzz_count or (20000 if args.quick else 100000)
    rate = 3000
    run_id = "rel" + os.urandom(2).hex()
    err_path = os.path.join(work, "logs", f"fuzz_up_{run_id}.log")
    os.makedirs(os.path.dirname(err_path), exist_ok=True)
    duration = count / rate + 60
    ui.info(f"fuzz: {count} malformed messages at {rate}/s against a standing set (./asv up --realtime, run {run_id})")
    errf = open(err_path, "w")
    p = subprocess.Popen(
        [os.path.join(paths.ROOT, "asv"), "up", "--realtime", "--duration", str(duration), "--run-id", run_id],
        stdin=subprocess.DEVNULL,
        stdout=errf,
        stderr=errf,
        env=env,
        start_new_session=True,
    )
    out = {"count": count, "rate": rate, "run_id": run_id}
    try:
        deadline = time.monotonic() + 60
        pids = {}
        while time.monotonic() < deadline and p.poll() is None:
            with open(err_path) as f:
                m = re.search(r"processes are up[^:]*: (.*)", f.read())
            if m:
                pids = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", m.group(1))}
                break
            time.sleep(0.2)
        if not pids:
            out["error"] = "the set did not come up"
            return out

        def snap():
            r = subprocess.run(
                paths.module_cmd("lcm_tools.heartbeats", "--run", run_id, "--names", ",".join(FUZZ_NAMES)),
                capture_output=True,
                text=True,
                env=env,
                timeout=30,
            )
            return json.loads(r.stdout) if r.returncode == 0 and r.stdout.strip() else {}

        time.sleep(1.0)
        before = snap()
        wanted = {n: pids[n] for n in FUZZ_NAMES if n in pids}
        drops0 = udp_drops(wanted)
        r = subprocess.run(
            [
                *paths.module_cmd("lcm_tools.fuzz"),
                "--run",
                run_id,
                "--count",
                str(count),
                "--rate",
                str(rate),
                "--max-bytes",
                "1024",
                "--seed",
                "7",
            ],
            capture_output=True,
            text=True,
            env=env,
            timeout=count / rate * 2 + 60,
        )
        rep = json.loads(r.stdout) if r.stdout.strip() else {}
        time.sleep(1.0)
        after = snap()
        drops1 = udp_drops(wanted)
        out["fuzz"] = rep
        out["fuzz_exit"] = r.returncode
        figures = {}
        crashes = []
        for name in FUZZ_NAMES:
            b, a = before.get(name), after.get(name)
            alive = pids.get(name) is not None and _alive(pids[name])
            if not (b and a) or a["pid"] != pids.get(name) or not alive:
                crashes.append(name)
                continue
            sent = rep.get("sent_per_channel", {})
            figures[name] = {
                "received": a["received"] - b["received"],
                "malformed": a["malformed"] - b["malformed"],
                "rejected": a["rejected"] - b["rejected"],
                "expected_malformed": sum(sent.get(c, 0) for c in FUZZ_SUBSCRIBED[name]),
                "kernel_drops": (drops1[name] - drops0[name]) if name in drops0 and name in drops1 else None,
            }
        out["figures"] = figures
        out["crashes"] = crashes
        out["set_running"] = p.poll() is None
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)  # the launcher stops its set
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
        errf.close()
        out["up_exit"] = p.returncode
    return out


def udp_drops(pids):
    return procstat.udp_drops(pids)


def _alive(pid):
    return procstat.alive(pid)


# ---------------------------------------------------------------------------------------- report


def pct(vals, q):
    vals = sorted(v for v in vals if v is not None)
    if not vals:
        return None
    if q == 50:
        return statistics.median(vals)
    return vals[-1]


def p50max(vals, nd=1, scale=1.0):
    vals = [v * scale for v in vals if v is not None]
    if not vals:
        return "-"
    return f"{fmt(float(pct(vals, 50)), nd)} / {fmt(float(max(vals)), nd)}"


def aggregate(rows, kind):
    det = [r["fault"] for r in rows if r["fault"] and r["fault"]["detected"]]
    frs = [r["fault"] for r in rows if r["fault"]]
    exp = sum(1 for r in rows if r["fault"] and expected_fault(kind, r["fault"]))
    sup = [f for f in det if f["supporting"]]
    air = [f for f in det if not f["supporting"]]
    ftl = [f["ftl_follow"] for f in det if f.get("ftl_follow") and f["ftl_follow"]["count"]]
    lat_ms = [f["latency_s"] * 1000 if f.get("latency_s") is not None else None for f in det]
    margins = [f["min_margin_stopped_m"] for f in det if f.get("min_margin_stopped_m") is not None]
    neg = sum(1 for f in det if f.get("margin_negative"))
    a = {
        "runs": len(rows),
        "faults": f"{len(det)} / {exp}",
        "lat_ticks": p50max([f["latency_ticks"] for f in det], 0),
        "lat_own": p50max([f["latency_ticks_own"] for f in det], 0),
        "lat_ms": p50max(lat_ms, 1),
        "standstill": p50max([f.get("time_to_standstill_s") for f in det], 2),
        "drag_sup": fmt(max((f["drag_m"] for f in sup), default=None), 4),
        "stop_sup": (f"{fmt(min(stop_distance(f) for f in sup), 4)} .. {fmt(max(stop_distance(f) for f in sup), 4)}")
        if sup
        else "-",
        "stop_centre": p50max([f["stop_distance_from_acting_m"] for f in det], 4),
        "drag_excess": (f"{max(f['drag_m'] - stop_distance(f) for f in sup):.1e}") if sup else "-",
        "jump": fmt(max((f.get("failed_foot_jump_m", 0) for f in det), default=None), 4),
        "drag_air": fmt(max((f["drag_m"] for f in air), default=None), 6) if air else "-",
        "slip": f"{max((r['result'].get('healthy_slip_max_m', 0) for r in rows if r['result']), default=0):.1e}",
        "margin": (fmt(min(margins), 3) + (f" ({neg} negative)" if neg else "")) if margins else "-",
        "margin_ss": fmt(
            min((f["safe_stop_margin_m"] for f in det if f.get("safe_stop_margin_m") is not None), default=None), 3
        )
        + (
            f" ({sum(1 for f in det if f.get('safe_stop_negative'))} NEGATIVE)"
            if any(f.get("safe_stop_negative") for f in det)
            else ""
        ),
        "cwv": (
            f"{sum(f['cwv_leg_states_after_fault'] for f in det)} / {sum(f['cwv_body_ticks_after_fault'] for f in det)}"
        )
        if det
        else "-",
        "recovery": p50max([recovery_s(kind, f) for f in det], 2),
        "resumed": f"{sum(1 for f in det if f['walking_resumed'])} / {len(det)}" if det else "-",
        "follow": (f"{fmt(max(x['max_m'] for x in ftl) * 1000, 3)} (n {sum(x['count'] for x in ftl)})") if ftl else "-",
        "missed": sum(1 for r in rows if r["miss"]),
        "no_fault_missed_states": p50max([f["missed_states"] for f in frs if not f["detected"]], 0),
        "affected_slip": fmt(max((f.get("affected_slip_m") or 0.0 for f in frs if not f["detected"]), default=None), 4),
    }
    return a


COLS_STOP = [
    ("runs", "runs"),
    ("faults", "faults / expected"),
    ("lat_ticks", "detection ticks p50 / max"),
    ("lat_ms", "detection ms p50 / max"),
    ("standstill", "time to standstill s p50 / max"),
    ("stop_centre", "body stopping distance m p50 / max"),
    ("margin", "min stability margin while stopping (m)"),
    ("margin_ss", "margin at SAFE_STOP min (m)"),
    ("cwv", "outside CWV after the fault: leg states / body ticks"),
]
COLS_FEET = [
    ("drag_sup", "drag of a failed supporting foot max (m)"),
    ("stop_sup", "stopping distance at that foot (m)"),
    ("drag_excess", "drag - stopping distance max (m)"),
    ("jump", "failed foot jump on the ground max (m)"),
    ("drag_air", "slip of a failed foot in the air at the fault max (m)"),
    ("slip", "healthy-foot slip max (m)"),
    ("recovery", "recovery s p50 / max"),
    ("resumed", "walking resumed"),
    ("follow", "FTL follow after resume max (mm)"),
    ("missed", "runs missing a goal"),
]
COLS = COLS_STOP + COLS_FEET


def table(header_cells, rows):
    out = ["| " + " | ".join(header_cells) + " |", "|" + "---|" * len(header_cells)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def goal_rows(results):
    """[(goal, PASS/MISS, figures)]"""
    det = [(r["cell"]["kind"], r["fault"], r) for r in results if r["fault"] and r["fault"]["detected"]]
    rows = []
    lat = [(k, f["latency_from_streak_ticks"] if k.startswith("drop") else f["latency_ticks"], f) for k, f, _ in det]
    bad = [x for x in lat if x[1] is None or x[1] > DETECT_TICKS or x[1] < 0]
    own = [f["latency_ticks_own"] for k, f, _ in det if not k.startswith("drop")]
    rows.append(
        (
            "detection within 3 ticks at 100 Hz (drop: from the first of the consecutive missed states)",
            not bad,
            f"max {max((x[1] for x in lat if x[1] is not None), default='-')} ticks over {len(lat)} "
            f"faults (own count from the injection event: max {max(own, default='-')}); {len(bad)} beyond",
        )
    )
    undetected = [
        r
        for r in results
        if r["fault"] and expected_fault(r["cell"]["kind"], r["fault"]) and not r["fault"]["detected"]
    ]
    rows.append(("every fault above the threshold detected", not undetected, f"{len(undetected)} undetected"))
    below = [r for r in results if r["fault"] and not expected_fault(r["cell"]["kind"], r["fault"])]
    below_bad = [r for r in below if r["fault"]["detected"]]
    rows.append(
        (
            "below the threshold no fault (delay 5 ms; drop 0.02 without 2 consecutive missed states)",
            not below_bad,
            f"{len(below) - len(below_bad)} of {len(below)} runs without a fault",
        )
    )
    false = [r for r in results if r["result"] and r["result"].get("false_faults")]
    rows.append(("no false fault (LEG_FAULT without an injection)", not false, f"{len(false)} runs with one"))
    slip = max((r["result"].get("healthy_slip_max_m", 0) for r in results if r["result"]), default=0)
    rows.append(("zero healthy-foot slip (< 1e-6 m)", slip <= SLIP_ZERO, f"max {slip:.2e} m"))
    sup = [f for _, f, _ in det if f["supporting"]]
    ex = max((f["drag_m"] - stop_distance(f) for f in sup), default=None)
    air = max((f["drag_m"] for _, f, _ in det if not f["supporting"]), default=0.0)
    rows.append(
        (
            "drag of a failed supporting foot <= the body's stopping distance from the fault",
            ex is None or ex <= SLIP_ZERO,
            f"{len(sup)} supporting: max drag - distance "
            + (f"{ex:.1e}" if ex is not None else "-")
            + f" m; failed feet in the air at the fault: max slip later {air:.1e} m",
        )
    )
    jumps = [(f.get("failed_foot_jump_m") or 0.0) for k, f, _ in det if not k.startswith(("delay", "drop"))]
    lag = [(f.get("failed_foot_jump_m") or 0.0) for k, f, _ in det if k.startswith(("delay", "drop"))]
    njump = sum(1 for j in jumps if j > SLIP_ZERO)
    rows.append(
        (
            "a silent failed leg's foot in contact never jumps (kill, freeze, garble: it stays in the earth "
            "frame or, locked, moves with the body; a restarted leg takes it where it stands)",
            not njump,
            f"max {max(jumps, default=0):.2e} m; {njump} runs with a jump; delay/drop legs (late or lost "
            f"setpoints, not a goal): largest step {max(lag, default=0):.2e} m",
        )
    )
    recs = [(k, recovery_s(k, f)) for k, f, _ in det]
    badrec = [x for x in recs if x[1] is None or x[1] > RECOVERY_S]
    rows.append(
        (
            "recovery within 2 s of the restarted process starting (thaw / clear for the other kinds)",
            not badrec,
            f"max {fmt(max((x[1] for x in recs if x[1] is not None), default=None), 2)} s; "
            f"{len(badrec)} late or not recovered",
        )
    )
    nores = [f for _, f, _ in det if not f["walking_resumed"]]
    rows.append(("walking resumed after every recovery", not nores, f"{len(det) - len(nores)} of {len(det)}"))
    fol = [f["ftl_follow"] for _, f, r in det if r["result"].get("gait") == "ftl" and f["walking_resumed"]]
    fol_bad = [x for x in fol if not x or not x["count"] or x["max_m"] > FOLLOW_MAX]
    fmax = max((x["max_m"] for x in fol if x and x["count"]), default=None)
    rows.append(
        (
            "FTL: after the resume the following feet land on the leading feet's footholds (< 1 mm)",
            not fol_bad,
            f"max {fmt(fmax and fmax * 1000, 3)} mm over {sum(x['count'] for x in fol if x)} "
            f"touchdowns; {len(fol_bad)} runs missing",
        )
    )
    st = [f for k, f, r in det if k not in NO_STANDSTILL and not (r.get("clock") == "realtime" and k == "kill")]
    stand = [f for f in st if f.get("standstill_tick") is None or not f.get("safe_stop")]
    early = [
        f
        for f in st
        if f.get("safe_stop") and f.get("standstill_tick") is not None and f["safe_stop"]["tick"] < f["standstill_tick"]
    ]
    rows.append(
        (
            "standstill (SAFE_STOP) after every fault that lasts longer than the stop (all but "
            + ", ".join(NO_STANDSTILL)
            + "), SAFE_STOP once every body rate is below 1e-3",
            not stand and not early,
            f"{len(st) - len(stand)} of {len(st)}; SAFE_STOP before the rates were below 1e-3 in {len(early)}"
            + (
                f" (by up to {max(f['standstill_tick'] - f['safe_stop']['tick'] for f in early)} ticks)"
                if early
                else ""
            ),
        )
    )
    return rows


def machine():
    model = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if ln.startswith("model name"):
                    model = ln.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "?"
    return {"nproc": os.cpu_count(), "cpu": model, "kernel": f"{platform.system()} {platform.release()}", "load": load}


def git_version():
    try:
        r = subprocess.run(
            ["git", "-C", paths.ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10
        )
        return r.stdout.strip() or "?"
    except OSError:
        return "?"


def cited_fuzz():
    """The last figures of docs/hostile_input.md (the test's run), quoted when no fuzz run was made."""
    try:
        with open(HOSTILE_DOC) as f:
            text = f.read()
    except OSError:
        return None
    m = re.search(r"## Update: LCM's per-subscription queue\n(.*?)(\n## |\Z)", text, re.S)
    return m.group(1).strip() if m else None


def write_report(path, args, argv, started, results_sim, results_rt, fuzz, goals, wall):
    mc = machine()
    L = [
        "# Reliability report",
        "",
        "Generated by `./asv reliability` (tools/asvctl/commands/reliability.py; figures by "
        "asvctl.fault_metrics from each run's LCM log). The contract is docs/fault_tolerance.md; "
        "the goals are issue 5 item 7.",
        "",
        "| | |",
        "|---|---|",
        f"| command | `{argv}` |",
        f"| date | {started} |",
        f"| git version | {git_version()} |",
        f"| machine | {mc['nproc']} CPUs, {mc['cpu']}, {mc['kernel']}, load average {mc['load']} at the end |",
        f"| runs | {len(results_sim)} in-process (asv_sim), "
        f"{len(results_rt) if results_rt is not None else 'no'} realtime; {wall:.0f} s wall |",
        "",
        "## Goals",
        "",
        table(["goal", "result", "measured"], [(g, "PASS" if ok else "**MISS**", m) for g, ok, m in goals]),
        "",
        "In process every tick ends when nothing more can arrive, so a state is missed only when the "
        "fault withholds it: these goals measure the design. Realtime runs measure the design on this "
        "machine's timing: a 2-vCPU VM whose host takes its CPUs away (docs/benchmarks.md: a bare "
        "process sleeping to 10 ms deadlines misses 1.6-5 % of them, worst case 60-75 ms). A leg state "
        "that comes after the next tick has begun is, for the simulated vehicle, a setpoint that did "
        "not come: the actuators hold for that tick and the foot slips by one tick of body motion "
        "(5 mm at 0.5 m/s) until the late setpoint arrives, which is the realtime healthy-foot slip "
        "and the jumps; a leg process descheduled for two ticks is, by the N = 2 rule, faulty (the "
        "realtime false faults, and a 5 ms delay or 2 % drop that, with the platform's own lateness, "
        "makes two misses in a row). The supervisor already excuses lateness common to two or more "
        "legs and ticks whose LEG_COMMAND went out late (docs/fault_tolerance.md); what is left needs "
        "cores that are not shared, as for the realtime targets of docs/benchmarks.md.",
        "",
        "## What was run",
        "",
        f"In-process: every fault kind on legs {'1 and 3' if args.quick else '1 .. 6'}, injected in the middle of a "
        f"support phase and in the middle of a transfer phase of that leg (read from a fault-free run's trace, "
        f"the first such phase after {PHASE_FROM_S:g} s), in both gaits: wave gait straight at vx {SPEED} m/s and "
        f"FTL at speed {SPEED} m/s, dt {DT * 1000:g} ms (100 Hz), `\"auto_restart\": true, \"auto_resume\": true`; "
        "a killed leg is restarted after 4 s (`restart_backoff`, so that the body has stopped first) and, "
        "as a kind of its own, after the default 0.5 s (then it recovers while the body is still stopping, "
        f"and walking resumes before any standstill). Freeze, delay, drop and garble end after {HOLD_S:g} s "
        f"(thaw / clear); each run lasts {AFTER_S:g} s after the injection. Scenario files: out/reliability/; "
        "per-run figures: out/reliability/results.json.",
        "",
        "Definitions: *detection* is the LEG_FAULT event's `latency_ticks` / `latency_s` (from the injection "
        "the supervisor heard); for drop, the goal is taken from the first of the consecutive missed states "
        "that made the fault (the log shows which states were not sent). *Time to standstill*: from the "
        "fault event to the first BODY_STATE with every rate below 1e-4. *Stopping distance*: body travel "
        "from the last state before the fault acted until walking resumed (the centre; *at the foot*: "
        "of the body point where the failed foot stood, which is what a foot locked in the body is dragged "
        "by: more than the centre's when the body turns, as in FTL). *Drag*: largest VEHICLE_STATE slip of "
        "the failed leg's foot while it stays in contact (a foot in the air at the fault: slip after it). "
        "*Healthy-foot slip*: every other foot over the whole run. *Min stability margin*: BODY_STATE, "
        "from the fault to the resume (the faulty leg does not count as support: while the feet that were in "
        "the air are placed, it can be negative); *at SAFE_STOP*: the margin the SAFE_STOP event reports "
        "over the remaining support. *Outside CWV*: LEG_STATE messages / BODY_STATE ticks with "
        "WARN_OUTSIDE_CWV after the fault. *Jump*: the largest step of the failed leg's foot on the ground that "
        "neither stays in the earth frame nor moves with the body (a restarted or thawed leg moving the foot "
        "to where it believes it is). *Recovery*: PROCESS_RESTARTED -> LEG_RECOVERED for a kill, "
        "thaw / clear -> LEG_RECOVERED for the others. *FTL follow*: touchdowns of legs 3..6 whose transfer "
        "began after the resume, against where the leg two ahead last lifted off.",
        "",
    ]
    L += ["## In-process (asv_sim), per fault kind", ""]

    def kind_tables(results, label_rows):
        out = []
        for cols, title in ((COLS_STOP, "Detection and stop"), (COLS_FEET, "Feet and recovery")):
            rows = []
            for label, rr, kind in label_rows(results):
                a = aggregate(rr, kind)
                rows.append([label] + [a[c[0]] for c in cols])
            out += [f"{title}:", "", table(["fault"] + [c[1] for c in cols], rows), ""]
        return out

    def by_kind(results):
        for kind in KINDS:
            rr = [r for r in results if r["cell"]["kind"] == kind]
            if rr:
                yield KINDS[kind][0], rr, kind

    L += kind_tables(results_sim, by_kind)
    for kind in KINDS:
        rr = [r for r in results_sim if r["cell"]["kind"] == kind]
        if not rr:
            continue
        L += [f"### {KINDS[kind][0]}", ""]

        def by_cell(results, kind=kind):
            for gait in GAITS:
                for ph in PHASES:
                    x = [r for r in results if r["cell"]["gait"] == gait and r["cell"]["phase"] == ph]
                    if x:
                        yield f"{gait}, {ph}", x, kind

        L += kind_tables(rr, by_cell)
        if not KINDS[kind][3] or KINDS[kind][3] == "rule":
            nf = [r for r in rr if r["fault"] and not r["fault"]["detected"]]
            L += [
                f"Runs without a fault: {len(nf)} of {len(rr)}; states not sent in time per such run p50 / max "
                f"{p50max([r['fault']['missed_states'] for r in nf], 0)}; slip of the injected leg's foot "
                f"meanwhile (a state not sent is a tick without a setpoint for asv_vehicle; not counted as "
                f"healthy) max {fmt(max((r['fault'].get('affected_slip_m') or 0.0 for r in nf), default=None), 4)} m.",
                "",
            ]
        misses = [r for r in rr if r["miss"]]
        if misses:
            L += ["Missed goals:", ""]
            L += [
                f"- {r['cell']['gait']} leg {r['cell']['leg']} {r['cell']['phase']} (t {r['cell']['t']}, "
                f"{r['scenario']}): {'; '.join(r['miss'])}"
                for r in misses[:30]
            ]
            if len(misses) > 30:
                L.append(f"- ... {len(misses) - 30} more in out/reliability/results.json")
            L.append("")
    neg = [r for r in results_sim if r["fault"] and r["fault"].get("margin_negative")]
    if neg:
        L += [
            "**Negative stability margin** (the remaining feet leave no stable triangle) after: "
            + ", ".join(
                f"{r['cell']['gait']} {r['cell']['kind']} leg {r['cell']['leg']} {r['cell']['phase']} "
                f"({r['fault']['min_margin_stopped_m']:.3f} m)"
                for r in neg[:20]
            )
            + (f" and {len(neg) - 20} more" if len(neg) > 20 else "")
            + ".",
            "",
        ]
    else:
        L += ["The stability margin stayed positive after every fault.", ""]
    L += ["## Realtime (`./asv up --allow-fault-injection`)", ""]
    if results_rt is None:
        L += [
            "Not run"
            + (
                " (--no-realtime)."
                if args.no_realtime
                else ": `./asv up` had no `--allow-fault-injection` when this report was made."
            ),
            "",
        ]
    else:
        L += ["Wave gait, legs 1 and 3 in turn; detection in ms is wall clock.", ""]
        L += kind_tables(results_rt, by_kind)
        misses = [r for r in results_rt if r["miss"]]
        if misses:
            L += (
                ["Missed goals:", ""]
                + [
                    f"- {r['cell']['kind']} leg {r['cell']['leg']} {r['cell']['phase']}: {'; '.join(r['miss'])}"
                    for r in misses
                ]
                + [""]
            )
    L += ["## Fuzzing (hostile input)", ""]
    if fuzz and "figures" in fuzz:
        rep = fuzz.get("fuzz", {})
        L += [
            f"asvctl.lcm_tools.fuzz against a standing realtime set (`./asv up --realtime`): "
            f"{rep.get('count')} malformed messages at {rep.get('rate')}/s (limit {fuzz['rate']}), max 1,024 "
            f"random bytes, seed 7, {rep.get('seconds')} s; round-robin over {len(rep.get('sent_per_channel', {}))} "
            "channels.",
            "",
            "Sent per channel: "
            + ", ".join(f"{c} {n}" for c, n in sorted(rep.get("sent_per_channel", {}).items()))
            + ".",
            "",
            table(
                [
                    "process",
                    "received",
                    "malformed (counted)",
                    "expected (fuzz on its channels)",
                    "missing",
                    "kernel drops (any channel)",
                    "rejected",
                ],
                [
                    (
                        n,
                        d["received"],
                        d["malformed"],
                        d["expected_malformed"],
                        d["expected_malformed"] - d["malformed"],
                        fmt(d.get("kernel_drops")),
                        d["rejected"],
                    )
                    for n, d in fuzz["figures"].items()
                ],
            ),
            "",
            f"Crashes: {len(fuzz['crashes'])}{' (' + ', '.join(fuzz['crashes']) + ')' if fuzz['crashes'] else ''}; "
            f"the set {'kept running' if fuzz.get('set_running') else 'had ended'} (./asv up exit "
            f"{fuzz.get('up_exit')} after Ctrl-C). A shortfall of `malformed` against `expected` is datagrams "
            "the kernel dropped (docs/hostile_input.md).",
            "",
        ]
    else:
        if fuzz and fuzz.get("error"):
            L += [f"The fuzz run failed: {fuzz['error']}.", ""]
        cited = cited_fuzz()
        L += [
            "**Not measured by this run** ("
            + ("--no-realtime" if args.no_realtime else "no realtime fuzz run")
            + "). Reported from tests/e2e/test_hostile_input.py (its last figures, docs/hostile_input.md, "
            "100,000 malformed messages at 3,000/s over the 15 channels, max 1,024 random bytes, seed 7; measured "
            "before the fault-tolerance changes, when the legs did not subscribe FAULT_INJECT nor the "
            "supervisor EVENT):",
            "",
        ]
        if cited:
            L += ["> " + cited.replace("\n", "\n> "), ""]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        f.write("\n".join(L).rstrip() + "\n")


# ------------------------------------------------------------------------------------------- run


def run(args):
    if args.runs < 1:
        raise UsageError("--runs must be >= 1")
    argv = "./asv reliability" + "".join(" " + shlex.quote(a) for a in sys.argv[2:])
    started = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    t0 = time.monotonic()
    if args.no_build or os.environ.get("ASV_UP_NO_BUILD") == "1":
        env = runs.quick_env()
    else:
        env = setup_env.ensure()
    child = env.child_env()
    work = OUT_DIR
    os.makedirs(os.path.join(work, "logs"), exist_ok=True)
    metrics = Metrics(child)
    try:
        results_sim = run_matrix(args, child, metrics, work)
        results_rt, fuzz = None, None
        if not args.no_realtime:
            results_rt = run_realtime(args, child, metrics, work)
            if results_rt is not None:
                fuzz = run_fuzz(args, child, work)
    finally:
        metrics.close()
    allr = results_sim + (results_rt or [])
    # the goals per clock: in process (deterministic) and realtime (this machine's timing)
    goals = [("in-process: " + g, ok, m) for g, ok, m in goal_rows(results_sim)]
    if results_rt:
        goals += [("realtime: " + g, ok, m) for g, ok, m in goal_rows(results_rt)]
    if fuzz and "figures" in fuzz:
        goals.append(
            (
                "fuzzing: no crash",
                not fuzz["crashes"] and fuzz.get("fuzz_exit") == 0,
                f"{fuzz.get('fuzz', {}).get('count')} messages, crashes {len(fuzz['crashes'])}",
            )
        )
    elif fuzz and fuzz.get("error"):
        goals.append(("fuzzing: no crash", False, fuzz["error"]))
    write_json(os.path.join(work, "results.json"), {"sim": results_sim, "realtime": results_rt, "fuzz": fuzz})
    write_report(args.out, args, argv, started, results_sim, results_rt, fuzz, goals, time.monotonic() - t0)
    missed = [g for g in goals if not g[1]]
    nmiss = sum(1 for r in allr if r["miss"])
    print(
        f"reliability: {len(results_sim)} in-process runs"
        + (f", {len(results_rt)} realtime runs" if results_rt is not None else ", realtime skipped")
        + (f", fuzz {fuzz.get('fuzz', {}).get('count')} messages" if fuzz and 'figures' in fuzz else "")
        + f"; {nmiss} runs missed a goal; {time.monotonic() - t0:.0f} s"
    )
    for g, ok, m in goals:
        print(f"  {'PASS' if ok else 'MISS'}  {g}: {m}")
    print(
        f"report: {paths.rel(os.path.abspath(args.out))}; scenarios and results.json: {paths.rel(work)}/"
        + ("; logs of missed runs: " + paths.rel(os.path.join(work, 'logs')) + "/" if nmiss else "")
    )
    return 1 if missed else 0
