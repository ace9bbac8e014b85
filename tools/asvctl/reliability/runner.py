"""Running the matrix: in process through asv_sim, realtime through ./asv up, and the hostile-input
run (asvctl.lcm_tools.fuzz against a standing set, HEARTBEAT counters before and after)."""

import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time

from .. import paths, procstat, ui
from ..errors import Failure
from .evaluation import evaluate, recovery_s, stop_distance
from .matrix import (
    AFTER_S,
    DROP_SEEDS,
    GAITS,
    KINDS,
    PHASE_FROM_S,
    PHASES,
    base_scenario,
    fault_scenario,
    injection_times,
    read_states,
    write_json,
)
from .report import fmt

KEEP_MISSED = 2  # logs kept per (kind, gait) of runs that missed a goal (--keep-logs: every log)


OUT_DIR = os.path.join(paths.OUT, "reliability")


DEFAULT_REPORT = os.path.join(paths.ROOT, "docs", "reliability.md")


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
        results.append(_run_result(c, sp, log, res, fr, miss, "sim"))
    return results


def _run_result(cell, scenario, log, res, fault, miss, clock, **extra):
    """One run of the matrix as the report reads it (the log only if it was kept)."""
    return {
        "cell": cell,
        "scenario": paths.rel(scenario),
        "log": paths.rel(log) if os.path.exists(log) else None,
        "result": res,
        "fault": fault,
        "miss": miss,
        "clock": clock,
        **extra,
    }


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
        results.append(_run_result(c, sp, log, res, fr, miss, "realtime", exit=rc))
    return results


FUZZ_NAMES = ["supervisor", *[f"leg{i}" for i in range(1, 7)], "terrain", "recorder", "vehicle"]


_LEG_STATES = [f"LEG_STATE_{i}" for i in range(1, 7)]


FUZZ_SUBSCRIBED = {  # docs/hostile_input.md, plus EVENT (supervisor) and FAULT_INJECT (legs) (docs/fault_tolerance.md)
    "supervisor": _LEG_STATES + ["TICK_ACK", "DRIVER_COMMAND", "HEARTBEAT", "EVENT"],
    **{f"leg{i}": ["LEG_COMMAND", "FAULT_INJECT"] for i in range(1, 7)},
    "terrain": [],
    "recorder": ["BODY_STATE", *_LEG_STATES, "EVENT", "LEG_COMMAND"],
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
