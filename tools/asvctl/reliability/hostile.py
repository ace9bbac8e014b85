"""The strong check of well-formed hostile input for ./asv reliability (docs/security.md): the set in
lockstep walks a scenario while asvctl.lcm_tools.fuzz --hostile sends 1,000,000 messages (--quick
100,000) into it; its trace must be byte-identical to asv_sim's without fuzz, with no leg fault.
The same check as tests/e2e/test_hostile_wellformed.py, with ten times the messages."""

import json
import os
import re
import signal
import subprocess
import time

from .. import paths, ui

PER_TICK = 25
# The set is paced (./asv up --max-tick-rate) so that the fuzzer, which hears every tick and sends its
# share after each, keeps up: unpaced, the lockstep set runs ~900 ticks/s here, faster than a Python
# fuzzer can send 25 messages per tick, and the million was never reached (docs/security.md).
PACE_HZ = 120.0
# A lockstep reply may take this long before a leg is faulty: the default 250 ms faulted three healthy
# legs in a 1,000,000-message run when this 2-core machine, loaded by builds beside it, stalled the set
# for 555 ms (docs/security.md). The trace does not depend on it.
REPLY_TIMEOUT_MS = 2000


def scenario(path, ticks):
    """Wave gait: straight, sideways, turning; `ticks` ticks at 100 Hz (as the e2e test's)."""
    d = ticks / 100.0
    with open(path, "w") as f:
        json.dump(
            {
                "name": "hostile_walk",
                "gait": "wave",
                "dt": 0.01,
                "duration": d,
                "commands": [
                    {"t": 0, "vx": 0.4, "vy": 0, "wz": 0},
                    {"t": d / 3, "vx": 0.2, "vy": 0.1, "wz": 0},
                    {"t": 2 * d / 3, "vx": 0.3, "vy": 0, "wz": 0.1},
                ],
            },
            f,
        )
    return path


def run(args, env, work):
    env = dict(env, ASV_UP_NO_BUILD="1")
    count = 100_000 if args.quick else 1_000_000
    d = os.path.join(work, "hostile")
    os.makedirs(d, exist_ok=True)
    ticks = count // PER_TICK + 2_000  # the fuzzer's share, and room for its start and a stall
    scen = scenario(os.path.join(d, "walk.json"), ticks)
    ref, fuzzed = os.path.join(d, "sim.csv"), os.path.join(d, "set.csv")
    out = {"count": count, "per_tick": PER_TICK, "pace_hz": PACE_HZ, "ticks": ticks, "scenario": paths.rel(scen)}
    budget = ticks / PACE_HZ + 60  # seconds: the paced run and the set's start
    r = subprocess.run(
        [os.path.join(paths.BIN, "asv_sim"), scen, "--trace", ref, "--quiet"], capture_output=True, text=True, env=env
    )
    if r.returncode != 0:
        out["error"] = "asv_sim failed: " + r.stderr[-500:]
        return out
    run_id = "hos" + os.urandom(2).hex()
    err_path = os.path.join(d, f"up_{run_id}.log")
    ui.info(
        f"hostile fuzz: {count} well-formed hostile messages into a lockstep set (run {run_id}), paced at "
        f"{PACE_HZ:g} ticks/s: about {budget / 60:.0f} min"
    )
    errf = open(err_path, "w")
    p = subprocess.Popen(
        [
            os.path.join(paths.ROOT, "asv"),
            "up",
            "--lockstep",
            "--max-tick-rate",
            repr(PACE_HZ),
            "--reply-timeout-ms",
            str(REPLY_TIMEOUT_MS),
            "--scenario",
            scen,
            "--trace",
            fuzzed,
            "--run-id",
            run_id,
        ],
        stdin=subprocess.DEVNULL,
        stdout=errf,
        stderr=errf,
        env=env,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        up = False
        while time.monotonic() < deadline and p.poll() is None and not up:
            with open(err_path) as f:
                up = re.search(r"processes are up", f.read()) is not None
            time.sleep(0.2)
        if not up:
            out["error"] = "the set did not come up"
            return out
        f = subprocess.run(
            [
                *paths.module_cmd("lcm_tools.fuzz"),
                *("--hostile", "--run", run_id, "--per-tick", str(PER_TICK), "--count", str(count)),
                *("--seed", "19", "--linger", "1.5", "--max-seconds", str(round(budget))),
            ],
            capture_output=True,
            text=True,
            env=env,
            timeout=budget + 60,
        )
        rep = json.loads(f.stdout) if f.stdout.strip() else {}
        out["fuzz"] = rep
        out["fuzz_exit"] = f.returncode
        out["up_exit"] = p.wait(timeout=budget + 60)
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
        errf.close()
    out["identical"] = os.path.exists(fuzzed) and open(fuzzed, "rb").read() == open(ref, "rb").read()
    return out


def goal_rows(res):
    if res is None:
        return []
    if res.get("error"):
        return [("hostile well-formed fuzz: lockstep trace identical, no leg fault", False, res["error"])]
    rep = res.get("fuzz", {})
    ok = res["identical"] and res.get("fuzz_exit") == 0 and res.get("up_exit") == 0 and rep.get("count") == res["count"]
    sup = rep.get("rejections", {}).get("supervisor", {}).get("rejected", {})
    refused = ", ".join(f"{k} {v}" for k, v in sup.items() if v)
    return [
        (
            "hostile well-formed fuzz: lockstep trace identical, no leg fault",
            ok,
            f"{rep.get('count')} messages on {len(rep.get('sent_per_channel', {}))} channels in "
            f"{rep.get('seconds')} s; trace {'identical' if res['identical'] else 'DIFFERENT'}; "
            f"the supervisor refused: {refused or '-'}",
        )
    ]
