"""The soak (docs/reliability.md "Soak"): the lockstep process set walking a looping mission for a
long time, a fault injected every `every` seconds (cycling through the kinds and the legs) and
recovered, and every process's RSS, open file descriptors and CPU time sampled every 10 s (psutil).

Faults, in turn: kill LEG (the launcher restarts it), freeze LEG for 1 s then thaw, garble LEG for 1 s
then clear, kill supervisor (restarted with --rebuild), drop LEG 0.5 for 1 s then clear, kill recorder
(restarted, next file part); legs 1..6 in turn. Each is judged from the set's EVENTs (asvctl's LCM
monitor, inside the set's namespace): a leg fault must be declared (KIND_LEG_FAULT of that leg) and
recovered (KIND_LEG_RECOVERED, then KIND_WALKING_RESUMED) before the next injection; a supervisor kill
must be followed by the restarted supervisor's resume; a recorder kill by its restart. A KIND_LEG_FAULT
outside an injection's window (or of another leg) is a false fault.

Goals: every fault detected and recovered, no false fault, and for every process that lived through
the soak (the terrain model, the vehicle, and any other not killed): RSS growth < 1 MB and no fd
growth from the end of the first minute to the end.

    python -m asvctl.reliability.soak --duration 3600 [--every 60] [--out DIR]      (bench/soak.py)
    ./asv reliability --soak 300
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time

import psutil

from .. import paths, runs

SAMPLE_EVERY = 10.0
LEGS = (1, 2, 3, 4, 5, 6)
KINDS = ("kill", "freeze", "garble", "kill-supervisor", "drop", "kill-recorder")
CLEAR_AFTER = 1.0  # freeze, garble, drop end after 1 s (thaw, clear)
RECOVER_WITHIN = 20.0  # a fault not recovered this long after its injection is missed
START_TIMEOUT = 90.0


def loop_scenario(path):
    """Wave gait on a circle (vx 0.3 m/s, yaw rate 0.1 rad/s: radius 3 m), open-ended."""
    s = {
        "name": "soak_loop",
        "description": "the soak's looping mission: a 3 m circle at 0.3 m/s, wave gait",
        "gait": "wave",
        "dt": 0.01,
        "duration": 1.0e6,
        "commands": [{"t": 0, "vx": 0.3, "vy": 0, "wz": 0.1}],
    }
    with open(path, "w") as f:
        json.dump(s, f, indent=1)
    return path


def schedule(n):
    """The n-th fault (0-based): (kind, leg), the kinds in turn and the legs in turn, the legs shifted by
    one every round of kinds, so that over 36 faults every kind meets every leg."""
    return KINDS[n % len(KINDS)], LEGS[(n + n // len(KINDS)) % len(LEGS)]


class Samples:
    """Per process name: [(t, pid, rss, fds, cpu)] every SAMPLE_EVERY s."""

    def __init__(self):
        self.series = {}

    def take(self, t, pids):
        for name, pid in pids.items():
            if name in ("monitor",) or not pid:
                continue
            try:
                p = psutil.Process(pid)
                with p.oneshot():
                    rss = p.memory_info().rss
                    fds = p.num_fds()
                    cpu = sum(p.cpu_times()[:2])
            except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
                continue
            self.series.setdefault(name, []).append((round(t, 1), pid, rss, fds, round(cpu, 2)))

    def growth(self, after_s=60.0):
        """Per name, for its longest-lived process: RSS and fd growth from the first sample at or after
        `after_s` of that process's life to its last sample; None when it lived less than 2 minutes."""
        out = {}
        for name, rows in self.series.items():
            by_pid = {}
            for r in rows:
                by_pid.setdefault(r[1], []).append(r)
            pid, rs = max(by_pid.items(), key=lambda kv: kv[1][-1][0] - kv[1][0][0])
            t0 = rs[0][0]
            late = [r for r in rs if r[0] - t0 >= after_s]
            if len(late) < 2 or rs[-1][0] - t0 < 120.0:
                out[name] = {"pid": pid, "lived_s": rs[-1][0] - t0, "rss_growth_bytes": None, "fd_growth": None}
                continue
            out[name] = {
                "pid": pid,
                "lived_s": rs[-1][0] - t0,
                "rss_start_bytes": late[0][2],
                "rss_end_bytes": late[-1][2],
                "rss_growth_bytes": late[-1][2] - late[0][2],
                "rss_max_growth_bytes": max(r[2] for r in late) - late[0][2],
                "fd_start": late[0][3],
                "fd_end": late[-1][3],
                "fd_growth": max(r[3] for r in late) - late[0][3],
                "cpu_s": rs[-1][4] - rs[0][4],
            }
        return out


def fault_cmd(run_id, *args, env=None):
    """./asv fault --run ID ARGS started (not waited for: the soak goes on reading the set's EVENTs, which
    are timed as they arrive, while the command starts up; on a loaded machine that takes seconds)."""
    return subprocess.Popen(
        [os.path.join(paths.ROOT, "asv"), "fault", "--run", run_id, *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        stdin=subprocess.DEVNULL,
    )


class Judge:
    """The set's EVENTs against the injections."""

    def __init__(self):
        self.events = []  # (wall t, msg)
        self.injections = []  # {"n", "kind", "leg", "t", ...}

    def on_event(self, t, m):
        self.events.append((t, m))

    def judge(self, KIND):
        """Fill each injection's detected / recovered, and list false faults."""
        windows = []
        for i, inj in enumerate(self.injections):
            end = self.injections[i + 1]["t"] if i + 1 < len(self.injections) else float("inf")
            windows.append((inj["t"], min(end, inj["t"] + inj.get("command_s", 0.0) + RECOVER_WITHIN)))
            evs = [(t, m) for t, m in self.events if inj["t"] - 0.5 <= t < windows[-1][1]]

            def after(code, leg=None, since=None, text=None, evs=evs):
                for t, m in evs:
                    if m.get("code") != code or (leg is not None and m.get("leg") != leg):
                        continue
                    if since is not None and t < since:
                        continue
                    if text is not None and text not in (m.get("text") or ""):
                        continue
                    return t
                return None

            k = inj["kind"]
            if k == "kill-supervisor":
                d = after(KIND["PROCESS_DIED"], 0, text="supervisor")
                r = after(KIND["WALKING_RESUMED"], since=d, text="restart") if d is not None else None
            elif k == "kill-recorder":
                d = after(KIND["PROCESS_DIED"], 0, text="recorder")
                r = after(KIND["PROCESS_RESTARTED"], 0, since=d, text="recorder") if d is not None else None
            else:
                d = after(KIND["LEG_FAULT"], inj["leg"])
                rec = after(KIND["LEG_RECOVERED"], inj["leg"], since=d) if d is not None else None
                r = after(KIND["WALKING_RESUMED"], since=rec) if rec is not None else None
            inj["detected_s"] = None if d is None else round(d - inj["t"], 3)
            inj["recovered_s"] = None if r is None else round(r - inj["t"], 3)
        false = []
        for t, m in self.events:
            if m.get("code") != KIND["LEG_FAULT"]:
                continue
            ok = False
            for inj, (a, b) in zip(self.injections, windows):
                if a - 0.5 <= t < b and (
                    inj["kind"] in ("kill-supervisor", "kill-recorder") or inj["leg"] == m.get("leg")
                ):
                    ok = inj["kind"] not in ("kill-supervisor", "kill-recorder")
                    break
            if not ok:
                false.append({"t": round(t, 2), "leg": m.get("leg"), "text": m.get("text")})
        return false


def run(duration, every=60.0, out_dir=None, env=None, progress=print):
    """One soak of `duration` s of wall clock; returns the results (also written to out_dir/soak.json)."""
    from asv import event_t

    from ..lcm_tools.monitor_client import MonitorClient

    names = ("LEG_FAULT", "LEG_RECOVERED", "WALKING_RESUMED", "PROCESS_DIED", "PROCESS_RESTARTED")
    KIND = {n: getattr(event_t, "KIND_" + n) for n in names}
    out_dir = out_dir or os.path.join(paths.OUT, "soak")
    os.makedirs(out_dir, exist_ok=True)
    scen = loop_scenario(os.path.join(out_dir, "soak_loop.json"))
    run_id = runs.new_id()
    err_path = os.path.join(out_dir, "up.err")
    # the binaries as built (./asv build first): the set must not start a build of its own; and a SIGTERM
    # to the soak ends it like Ctrl-C, so that the set it started is stopped (the finally below)
    env = dict(env if env is not None else os.environ, ASV_UP_NO_BUILD="1")
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    cmd = [os.path.join(paths.ROOT, "asv"), "up", "--lockstep", "--scenario", scen, "--allow-fault-injection"]
    cmd += ["--auto-resume", "--restart-tries", "100", "--run-id", run_id]
    err = open(err_path, "w")
    up = subprocess.Popen(
        cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, env=env, process_group=0
    )
    samples, judge = Samples(), Judge()
    res = {"duration_s": duration, "every_s": every, "run_id": run_id, "command": " ".join(cmd[1:])}
    monitor = None
    t0 = time.monotonic()
    try:
        run = None
        while time.monotonic() - t0 < START_TIMEOUT and up.poll() is None:
            with open(err_path) as f:
                if "processes are up" in f.read():
                    run = runs.load(run_id)
                    break
            time.sleep(0.2)
        if run is None:
            with open(err_path) as f:
                raise RuntimeError(f"the set did not come up:\n{f.read()[-3000:]}")
        runs.enter(run)  # this process joins the set's namespace: the monitor opens its socket there
        monitor = MonitorClient(run.lcm_url, env, os.path.join(out_dir, "monitor.log"), interval=5.0)
        last_status = {}

        def on_message(m):
            if m.get("kind") == "event":
                judge.on_event(time.monotonic(), m)
            elif m.get("kind") == "status":
                last_status.update(tick=m.get("tick"), ticks_per_s=m.get("ticks_per_s"), mode=m.get("mode"))

        monitor.on_message = on_message
        monitor.start()
        t0 = time.monotonic()
        next_sample, n, pending, commands = 0.0, 0, [], []
        ticks = []
        while True:
            now = time.monotonic() - t0
            if now >= duration or up.poll() is not None:
                break
            monitor.read(0.2)
            if now >= next_sample:
                run = runs.load(run_id) or run
                samples.take(now, dict(run.pids))
                if last_status:
                    ticks.append((round(now, 1), dict(last_status)))
                next_sample += SAMPLE_EVERY
            for item in [p for p in pending if now >= p[0]]:
                pending.remove(item)
                commands.append((fault_cmd(run_id, *item[1], env=env), None))
            for c, inj in [c for c in commands if c[0].poll() is not None]:
                commands.remove((c, inj))
                out = c.communicate()[0] or ""
                if inj is not None:
                    inj["command_s"] = round(time.monotonic() - inj["t"], 3)  # ./asv fault's own time
                    inj["command_ok"] = c.returncode == 0
                    inj["command"] = out.strip()[-300:]
                    if inj.get("then"):  # thaw / clear 1 s after the fault took effect
                        pending.append((now + CLEAR_AFTER, inj.pop("then")))
            # a fault every `every` s, the first after `every` (the baseline), none too late to recover
            if now >= every * (n + 1) and now + RECOVER_WITHIN <= duration:
                kind, leg = schedule(n)
                inj = {"n": n, "kind": kind, "leg": leg, "t": time.monotonic()}
                if kind == "kill-supervisor":
                    r = fault_cmd(run_id, "kill", "supervisor", env=env)
                elif kind == "kill-recorder":
                    r = kill_recorder(run_id)
                elif kind == "kill":
                    r = fault_cmd(run_id, "kill", leg, env=env)
                elif kind == "freeze":
                    r = fault_cmd(run_id, "freeze", leg, env=env)
                    inj["then"] = ("thaw", leg)
                elif kind == "garble":
                    r = fault_cmd(run_id, "garble", leg, env=env)
                    inj["then"] = ("clear", leg)
                else:
                    r = fault_cmd(run_id, "drop", leg, 0.5, "--seed", n, env=env)
                    inj["then"] = ("clear", leg)
                if isinstance(r, subprocess.Popen):
                    commands.append((r, inj))
                else:  # done already (the recorder's kill)
                    inj.update(command_s=0.0, command_ok=r.returncode == 0, command=(r.stdout or r.stderr).strip())
                judge.injections.append(inj)
                progress(
                    f"  soak t={now:6.0f} s: fault {n + 1}: {kind}"
                    + ("" if kind.startswith("kill-") else f" leg {leg}")
                )
                n += 1
        for c, _ in commands:
            c.wait(60)
        res["set_running_at_end"] = up.poll() is None
        res["ticks"] = ticks
    finally:
        if up.poll() is None:
            os.kill(up.pid, signal.SIGINT)
            try:
                up.wait(60)
            except subprocess.TimeoutExpired:
                os.killpg(up.pid, signal.SIGKILL)
                up.wait(10)
        if monitor is not None:
            monitor.read(0.5)
            monitor.stop()
        err.close()
    res["up_exit"] = up.returncode
    res["false_faults"] = judge.judge(KIND)
    for inj in judge.injections:
        inj["t"] = round(inj["t"] - t0, 1)
    res["faults"] = judge.injections
    res["growth"] = samples.growth()
    res["samples"] = samples.series
    res["goals"] = goals(res)
    with open(os.path.join(out_dir, "soak.json"), "w") as f:
        json.dump(res, f, indent=1)
    return res


def kill_recorder(run_id):
    """SIGKILL to the recorder's process group (./asv fault has no recorder target)."""
    run = runs.load(run_id)
    pid = run.pids.get("recorder") if run else None
    if not pid:
        return subprocess.CompletedProcess([], 1, "", "no recorder pid in the run file")
    try:
        os.killpg(pid, signal.SIGKILL)
        return subprocess.CompletedProcess([], 0, f"SIGKILL sent to recorder (pid {pid})", "")
    except OSError as e:
        return subprocess.CompletedProcess([], 1, "", str(e))


def goals(res):
    """[(goal, ok, measured)]."""
    faults = res["faults"]
    undetected = [f for f in faults if f["detected_s"] is None]
    unrecovered = [f for f in faults if f["recovered_s"] is None]
    lived = {n: g for n, g in res["growth"].items() if g.get("rss_growth_bytes") is not None}
    rss_bad = {n: g["rss_growth_bytes"] for n, g in lived.items() if g["rss_growth_bytes"] >= 1 << 20}
    fd_bad = {n: g["fd_growth"] for n, g in lived.items() if g["fd_growth"] > 0}
    det = [f["detected_s"] for f in faults if f["detected_s"] is not None]
    rec = [f["recovered_s"] for f in faults if f["recovered_s"] is not None]
    return [
        (
            "soak: every fault detected",
            bool(faults) and not undetected,
            f"{len(faults) - len(undetected)} of {len(faults)}"
            + (f", max {max(det):.2f} s after the injection" if det else "")
            + (f"; not: {[(f['kind'], f['leg']) for f in undetected]}" if undetected else ""),
        ),
        (
            "soak: every fault recovered (walking again)",
            bool(faults) and not unrecovered,
            f"{len(faults) - len(unrecovered)} of {len(faults)}"
            + (f", max {max(rec):.2f} s after the injection" if rec else "")
            + (f"; not: {[(f['kind'], f['leg']) for f in unrecovered]}" if unrecovered else ""),
        ),
        ("soak: no false fault", not res["false_faults"], f"{len(res['false_faults'])} false faults"),
        (
            "soak: RSS growth < 1 MB after the first minute (processes not killed)",
            bool(lived) and not rss_bad,
            ", ".join(f"{n} {g['rss_growth_bytes'] / 1024:+.0f} KiB" for n, g in sorted(lived.items()))
            or "no process lived 2 minutes",
        ),
        (
            "soak: no fd growth after the first minute",
            bool(lived) and not fd_bad,
            ", ".join(f"{n} {g['fd_growth']:+d}" for n, g in sorted(lived.items())) or "no process lived 2 minutes",
        ),
        (
            "soak: the set ran to the end",
            bool(res.get("set_running_at_end")),
            f"./asv up exit {res.get('up_exit')} after Ctrl-C",
        ),
    ]


def plot(res, path):
    """RSS over time per process (every process's pids in one colour: a restart starts a new line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    for i, (name, rows) in enumerate(sorted(res["samples"].items())):
        by_pid = {}
        for r in rows:
            by_pid.setdefault(r[1], []).append(r)
        for j, rs in enumerate(by_pid.values()):
            ax.plot(
                [r[0] / 60 for r in rs], [r[2] / 2**20 for r in rs], color=f"C{i % 10}", label=name if j == 0 else None
            )
    for f in res["faults"]:
        ax.axvline(f["t"] / 60, color="0.85", lw=0.6, zorder=0)
    ax.set_xlabel("time [min] (grey: a fault injected)")
    ax.set_ylabel("RSS [MiB]")
    ax.set_title(f"soak: {res['duration_s'] / 60:.0f} min lockstep set, a fault every {res['every_s']:.0f} s")
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_markdown(res, path, plot_name):
    """The soak's goals and tables as docs/reliability.md shows them (asvctl.reliability.trust)."""
    from . import trust  # noqa: PLC0415 (trust imports this module)

    L = ["| goal | result | measured |", "|---|---|---|"]
    L += [f"| {g} | {'PASS' if ok else '**MISS**'} | {m} |" for g, ok, m in res["goals"]]
    L += [""] + trust.soak_lines(res, heading=f"### Soak of {res['duration_s']:g} s", plot=plot_name)
    with open(path, "w") as f:
        f.write("\n".join(L))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=3600.0, help="wall-clock seconds (default 3600)")
    ap.add_argument("--every", type=float, default=60.0, help="a fault every S seconds (default 60)")
    ap.add_argument("--out", default=None, help="directory for soak.json, soak_rss.png, the set's output")
    ap.add_argument("--plot", default=None, help="the RSS plot (default OUT/soak_rss.png)")
    a = ap.parse_args(argv)
    res = run(a.duration, a.every, a.out)
    out = a.out or os.path.join(paths.OUT, "soak")
    png = a.plot or os.path.join(out, "soak_rss.png")
    plot(res, png)
    write_markdown(res, os.path.join(out, "soak.md"), os.path.relpath(png, out))
    for g, ok, m in res["goals"]:
        print(f"  {'PASS' if ok else 'MISS'}  {g}: {m}")
    print(f"soak: {res['duration_s']:g} s; figures in {out}/soak.json, the report in {out}/soak.md, the plot {png}")
    return 0 if all(ok for _, ok, _ in res["goals"]) else 1


if __name__ == "__main__":
    sys.exit(main())
