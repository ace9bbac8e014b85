"""./asv reliability --soak S: the supervisor restart, the recorder kill and the soak, measured, and
their section of docs/reliability.md ("Supervisor restart, recordings that survive, soak").

The figures are kept in docs/reliability_trust.json and the soak's RSS plot in
docs/reliability_soak_rss.png, so that a later full `./asv reliability` (which writes the whole
report) keeps the section (report.write_report appends section()).
"""

import json
import os
import re
import subprocess
import time

from .. import paths, restart_metrics
from . import matrix, soak

HEADING = "## Supervisor restart, recordings that survive, soak"
PERSIST = os.path.join(paths.ROOT, "docs", "reliability_trust.json")
PLOT = os.path.join(paths.ROOT, "docs", "reliability_soak_rss.png")
KILL_TIMES = (2.03, 3.03, 4.27)  # moments of the straight walk: tripods in the air and in support


def _scenario(path, gait, duration, faults, **extra):
    s = matrix.base_scenario(gait, duration, name=f"trust_{gait}")
    s["faults"] = faults
    s.update(extra)
    with open(path, "w") as f:
        json.dump(s, f)
    return path


def _add_restart(row, log, readable):
    """The first supervisor restart in the log, as figures in the row (nothing when there is none)."""
    res = restart_metrics.analyse(log)["restarts"] if readable else []
    if res:
        row.update(_figures(res[0]))


def _figures(one):
    sup = [v for k, v in one["foot_jump_m"].items() if v is not None and one["supporting"].get(k)]
    air = [
        (v - one["hold_step_m"][k])
        for k, v in one["foot_jump_m"].items()
        if v is not None and not one["supporting"].get(k)
    ]
    return {
        "last_tick": one["last_tick_before"],
        "first_tick": one.get("first_tick_after"),
        "death_to_rebuilt_s": one.get("death_to_rebuilt_s"),
        "death_to_walking_s": one.get("death_to_walking_s"),
        "support_jump_max_m": max(sup) if sup else 0.0,
        "air_jump_beyond_hold_step_max_m": max(air) if air else 0.0,
        "legs_in_air": len(air),
        "ftl_follow": one.get("ftl_follow"),
    }


def restarts_in_process(work, progress=print):
    """asv_sim: a kill of the supervisor at each KILL_TIMES moment, both gaits."""
    out = []
    sim = os.path.join(paths.BIN, "asv_sim")
    for gait in ("wave", "ftl"):
        for t in KILL_TIMES:
            name = f"sup_{gait}_{t:g}"
            sp = _scenario(
                os.path.join(work, name + ".json"),
                gait,
                t + 5.0,
                [{"t": t, "fault": "kill", "target": "supervisor"}],
                restart_backoff=0.5,
            )
            log = os.path.join(work, name + ".lcmlog")
            r = subprocess.run([sim, sp, "--log", log, "--quiet"], capture_output=True, text=True, timeout=300)
            row = {"where": "asv_sim", "gait": gait, "kill_t": t, "exit": r.returncode}
            _add_restart(row, log, r.returncode == 0)
            out.append(row)
            progress(
                f"  supervisor restart in process, {gait} at t={t:g} s: exit {r.returncode}, "
                f"death to walking {row.get('death_to_walking_s')} s"
            )
    return out


def restarts_in_set(work, env=None, progress=print):
    """./asv up --lockstep: a kill of the supervisor (scenario fault) at t=2.5 s, both gaits."""
    out = []
    for gait in ("wave", "ftl"):
        sp = _scenario(
            os.path.join(work, f"set_{gait}.json"), gait, 6.0, [{"t": 2.5, "fault": "kill", "target": "supervisor"}]
        )
        log = os.path.join(work, f"set_{gait}.lcmlog")
        t0 = time.monotonic()
        r = subprocess.run(
            [os.path.join(paths.ROOT, "asv"), "up", "--lockstep", "--scenario", sp, "--log", log],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
            stdin=subprocess.DEVNULL,
        )
        row = {
            "where": "./asv up --lockstep",
            "gait": gait,
            "kill_t": 2.5,
            "exit": r.returncode,
            "wall_s": round(time.monotonic() - t0, 1),
        }
        _add_restart(row, log, os.path.exists(log))
        out.append(row)
        progress(
            f"  supervisor restart in the set, {gait}: exit {r.returncode}, "
            f"death to walking {row.get('death_to_walking_s')} s"
        )
    return out


def recorder_kill(work, env=None, progress=print):
    """./asv up --lockstep, 60 s mission: SIGKILL of the recorder once its trace has a few hundred rows."""
    import lcm

    from .. import runs

    sp = _scenario(os.path.join(work, "rec.json"), "wave", 60.0, [])
    log, trace = os.path.join(work, "rec.lcmlog"), os.path.join(work, "rec.csv")
    for f in os.listdir(work):
        if f.startswith(("rec.lcmlog", "rec.csv")):
            os.remove(os.path.join(work, f))
    run_id = runs.new_id()
    err_path = os.path.join(work, "rec_up.err")
    with open(err_path, "w") as err:
        up = subprocess.Popen(
            [
                os.path.join(paths.ROOT, "asv"),
                "up",
                "--lockstep",
                "--scenario",
                sp,
                "--log",
                log,
                "--trace",
                trace,
                "--run-id",
                run_id,
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=err,
            env=env,
            process_group=0,
        )
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and up.poll() is None:
            if os.path.exists(trace) and os.path.getsize(trace) > 300_000:
                break
            time.sleep(0.05)
        t_kill = time.time()
        killed = soak.kill_recorder(run_id)
        try:
            up.wait(300)
        except subprocess.TimeoutExpired:
            os.killpg(up.pid, 9)
            up.wait(10)
    row = {"exit": up.returncode, "kill": killed.stdout or killed.stderr}
    try:
        rows1 = open(trace).read().splitlines()[1:]
        rows2 = open(trace + ".part002").read().splitlines()[1:]
        last1, first2 = int(rows1[-1].split(",")[77]), int(rows2[0].split(",")[77])
        stamps = [ev.timestamp for ev in lcm.EventLog(log, "r")]
        ex = subprocess.run(
            [
                os.path.join(paths.ROOT, "asv"),
                "log",
                "export",
                log,
                "--join",
                "--csv",
                os.path.join(work, "rec_export"),
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
        gap = [ln for ln in open(err_path).read().splitlines() if "no TICK_ACK from recorder" in ln]
        row.update(
            {
                "part1_last_row_tick": last1,
                "part2_first_row_tick": first2,
                "rows_lost": first2 - last1 - 1,
                "part2_last_row_tick": int(rows2[-1].split(",")[77]),
                "log_last_event_before_kill_s": round(t_kill - stamps[-1] * 1e-6, 3),
                "export_join_exit": ex.returncode,
                "export_lines": [
                    ln
                    for ln in ex.stdout.splitlines()
                    if ln.startswith(("read as one", "rec.lcmlog")) or "ends in the middle" in ln
                ][:4],
                "gap_event": gap[0].split("EVENT", 1)[-1].strip()[:300] if gap else None,
            }
        )
    except (OSError, IndexError, ValueError) as e:
        row["error"] = str(e)
    progress(
        f"  recorder kill: exit {row['exit']}, rows lost {row.get('rows_lost')}, "
        f"last log event {row.get('log_last_event_before_kill_s')} s before the kill"
    )
    return row


def measure(duration, work, env=None, progress=print):
    os.makedirs(work, exist_ok=True)
    data = {"date": time.strftime("%Y-%m-%d %H:%M %Z")}
    data["restart_sim"] = restarts_in_process(work, progress)
    data["restart_set"] = restarts_in_set(work, env, progress)
    data["recorder_kill"] = recorder_kill(work, env, progress)
    every = 60.0 if duration >= 1800 else max(20.0, duration / 7.5)
    progress(f"  soak: {duration:g} s, a fault every {every:g} s ...")
    res = soak.run(duration, every, os.path.join(work, "soak"), env, progress)
    soak.plot(res, PLOT)
    data["soak"] = {k: v for k, v in res.items() if k != "samples"}
    data["soak"]["goals"] = res["goals"]
    with open(PERSIST, "w") as f:
        json.dump(data, f, indent=1)
    return data


def goals(data):
    g = []
    sim = data.get("restart_sim", []) + data.get("restart_set", [])
    ok_exit = all(r["exit"] == 0 for r in sim)
    sup = max([r.get("support_jump_max_m", 1.0) for r in sim] or [1.0])
    air = max([r.get("air_jump_beyond_hold_step_max_m", 1.0) for r in sim] or [1.0])
    ftl = [r["ftl_follow"]["worst_m"] for r in sim if r.get("ftl_follow")]
    g.append(
        (
            "supervisor restart: every run walks on (exit 0)",
            ok_exit,
            f"{sum(r['exit'] == 0 for r in sim)} of {len(sim)}",
        )
    )
    g.append(
        (
            "supervisor restart: no foot jump (< 1 mm)",
            ok_exit and sup < 1e-3 and air < 1e-3,
            f"supporting feet {sup:.2g} m, feet in the air beyond their hold step {air:.2g} m",
        )
    )
    g.append(
        (
            "supervisor restart: FTL followers on their leaders' footholds (< 1 mm)",
            bool(ftl) and max(ftl) < 1e-3,
            f"worst {max(ftl):.2g} m" if ftl else "no FTL run",
        )
    )
    rk = data.get("recorder_kill", {})
    g.append(
        (
            "recorder kill: the run completes, parts joined, at most 1 s lost before the kill",
            rk.get("exit") == 0
            and rk.get("export_join_exit") == 0
            and (rk.get("log_last_event_before_kill_s") or 9) <= 1.0,
            f"exit {rk.get('exit')}, rows lost {rk.get('rows_lost')}, log ends "
            f"{rk.get('log_last_event_before_kill_s')} s before the kill",
        )
    )
    g += [tuple(x) for x in data.get("soak", {}).get("goals", [])]
    return g


def _fmt(v, nd=3):
    return "—" if v is None else (f"{v:.{nd}g}" if isinstance(v, float) else str(v))


def section(data):
    """The report's lines for `data` (measure() or the persisted JSON)."""
    L = [
        HEADING,
        "",
        f"Measured by `./asv reliability --soak {data.get('soak', {}).get('duration_s', 0):g}` on "
        f"{data.get('date')} (figures kept in docs/reliability_trust.json). The contracts: docs/fault_tolerance.md "
        "\"Supervisor restart\", docs/processes.md (recorder death, `--ack-restart-wait-ms`).",
        "",
    ]
    L += ["| goal | result | measured |", "|---|---|---|"]
    L += [f"| {a} | {'PASS' if ok else '**MISS**'} | {m} |" for a, ok, m in goals(data)]
    L += [
        "",
        "### Supervisor restart",
        "",
        "A scenario's `{\"fault\": \"kill\", \"target\": \"supervisor\"}` while walking straight at 0.5 m/s. Death to "
        "walking: from the supervisor's `KIND_PROCESS_DIED` to the rebuilt supervisor's `KIND_WALKING_RESUMED` "
        "(simulated time in process: the 0.5 s back-off plus the hold until every foot stands; wall clock in the "
        "set). Foot jump: a foot's move from its last holding state to its first state after the restart "
        "(supporting feet), or beyond the step it made each tick while being put down (feet in the air).",
        "",
        "| where | gait | kill t [s] | exit | last tick / first tick after | death to rebuilt [s] | death to walking [s] "
        "| supporting-foot jump [m] | air-foot jump beyond its hold step [m] | FTL touchdowns, worst [m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in data.get("restart_sim", []) + data.get("restart_set", []):
        f = r.get("ftl_follow") or {}
        L.append(
            f"| {r['where']} | {r['gait']} | {r['kill_t']:g} | {r['exit']} | {r.get('last_tick')} / "
            f"{r.get('first_tick')} | {_fmt(r.get('death_to_rebuilt_s'))} | {_fmt(r.get('death_to_walking_s'))} | "
            f"{_fmt(r.get('support_jump_max_m'), 2)} | {_fmt(r.get('air_jump_beyond_hold_step_max_m'), 2)} | "
            + (f"{f.get('touchdowns')}, {_fmt(f.get('worst_m'), 2)} |" if f else "— |")
        )
    rk = data.get("recorder_kill", {})
    L += [
        "",
        "### Recordings that survive",
        "",
        "Flush policy: the recorder process hands its trace rows and log events to the kernel every 0.5 s of wall "
        "clock (`RecorderNode::flush`), so a `kill -9` loses at most the last 0.5 s (plus the tick in progress); a "
        "power cut is not covered (no fsync). A write that fails (a full disk) cuts that file back to what the last "
        "flush left (a complete row / event), stops it, publishes an ERROR `EVENT` (`KIND_RECORDING`) with the file "
        "and the error, and the set walks on (tests/e2e/test_recordings.py).",
        "",
        f"Recorder `kill -9` in a lockstep 60 s mission: exit {rk.get('exit')}; part 1's last row tick "
        f"{rk.get('part1_last_row_tick')}, part 2 (`.part002`) from tick {rk.get('part2_first_row_tick')} to "
        f"{rk.get('part2_last_row_tick')}: **{rk.get('rows_lost')} rows lost**; part 1's log ends "
        f"{rk.get('log_last_event_before_kill_s')} s before the kill. The supervisor's report of the gap: "
        f"{rk.get('gap_event')!s}. `./asv log export --join`: exit {rk.get('export_join_exit')}; "
        + "; ".join(f"`{x}`" for x in rk.get("export_lines", [])),
        "",
    ]
    s = data.get("soak")
    if s:
        L += soak_lines(s)
    # paths inside the repository as the repository sees them (a clone elsewhere gives the same report)
    return [x.replace(paths.ROOT + os.sep, "") for x in L]


def soak_lines(s, heading="### Soak", plot="reliability_soak_rss.png"):
    """The soak's part of the report: its faults with their detection and recovery, the growth of every
    process, the ticks run and the RSS plot (`plot`, beside the report). `s`: soak.run()'s result."""
    L = [
        heading,
        "",
        f"The lockstep set (`{s.get('command')}`) walking a 3 m circle for {s['duration_s']:g} s of wall clock, a "
        f"fault every {s['every_s']:g} s cycling kill / freeze 1 s / garble 1 s / kill supervisor / drop 0.5 for 1 s "
        "/ kill recorder over legs 1..6 (asvctl.reliability.soak, bench/soak.py for the hour). RSS, open fds and "
        "CPU of every process every 10 s (psutil); growth from the end of a process's first minute to the end, "
        "for the processes that lived at least 2 minutes.",
        "",
        "Times from the start of the injecting command (`./asv fault`, itself about a second on this loaded "
        "machine: its own column).",
        "",
        "| # | t [s] | fault | leg | command [s] | detected after [s] | walking again after [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in s.get("faults", []):
        leg = f["leg"] if not f["kind"].startswith("kill-") else "—"
        L.append(
            f"| {f['n'] + 1} | {f['t']:g} | {f['kind']} | {leg} | {_fmt(f.get('command_s'))} "
            f"| {_fmt(f.get('detected_s'))} | {_fmt(f.get('recovered_s'))} |"
        )
    L += [
        "",
        "| process | lived [s] | RSS at 1 min [MiB] | RSS growth [KiB] | fds at 1 min | fd growth | CPU [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, g in sorted(s.get("growth", {}).items()):
        if g.get("rss_growth_bytes") is None:
            L.append(f"| {n} | {g['lived_s']:.0f} | — | — (restarted by a fault) | — | — | — |")
        else:
            L.append(
                f"| {n} | {g['lived_s']:.0f} | {g['rss_start_bytes'] / 2**20:.1f} | "
                f"{g['rss_growth_bytes'] / 1024:+.0f} | {g['fd_start']} | {g['fd_growth']:+d} | {g['cpu_s']:.0f} |"
            )
    if s.get("ticks"):
        t, st = s["ticks"][-1]
        L += [
            "",
            f"Ticks: {st.get('tick')} after {t:g} s (the monitor's last status, "
            f"{_fmt(st.get('ticks_per_s'))} ticks/s then).",
        ]
    L += ["", f"![RSS per process over the soak]({plot})", ""]
    return L


def persisted_section():
    """The section from docs/reliability_trust.json, or [] (report.write_report appends it)."""
    try:
        with open(PERSIST) as f:
            return [""] + section(json.load(f))
    except (OSError, ValueError):
        return []


def splice(path, lines, heading=HEADING):
    """Replace the section in `path` (from `heading` to the next "## " or the end), or append it."""
    try:
        text = open(path).read()
    except OSError:
        text = "# Reliability report\n"
    new = "\n".join(lines).rstrip() + "\n"
    m = re.search("^" + re.escape(heading) + "$", text, re.M)
    if m:
        rest = re.search(r"^## ", text[m.end() :], re.M)
        text = text[: m.start()] + new + ("\n" + text[m.end() + rest.start() :] if rest else "")
    else:
        text = text.rstrip() + "\n\n" + new
    with open(path, "w") as f:
        f.write(text)
