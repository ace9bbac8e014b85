#!/usr/bin/env python3
"""Process set over udpm:// vs the raw LCM floor of its pattern vs ./asv sim, side by side.

usage: bench/process_set.py [--quick] [--repeat N] [--no-candidates] [--scenario F]
(run with the venv's python after ./asv build; needs root for `ip netns`). Prints a Markdown
report for docs/benchmarks.md:
  (a) lockstep ticks/s of the 9 processes (terrain, recorder --trace, legs 1..6, supervisor
      --lockstep), measured from the recorder's first to its last trace write (start-up excluded),
      vs asv_bench_lcm_floor (same pattern, no walking logic) vs in-process asv_sim;
  (b) realtime at 100 Hz and 1 kHz (recorder --no-ack): late ticks and tick-to-sixth-reply latency
      from the supervisor's --stats-json;
  (c) CPU per process (utime + stime from /proc/PID/stat) as % of one core;
  and, unless --no-candidates, candidate fixes tried in the floor program (second URL on another
  port for all but LEG_COMMAND, 48-byte messages, SCHED_FIFO via chrt, a publish-only terrain), in
  lockstep and at 1 kHz, plus the real set at 1 kHz under chrt.
Every run gets its own network namespace (asv-bench-<pid>-<n>, deleted afterwards) and a ttl=0 URL;
every process is started through asvctl.process_set (the launcher's own spawning and stopping), ends
by itself or by SIGTERM to its process group, and is waited for.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from asvctl import netns, process_set

REPO = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
URL = "udpm://239.255.76.67:7667?ttl=0"
URL2 = "udpm://239.255.76.68:7668?ttl=0"  # another port: Linux filters multicast by port, not group
HZ = os.sysconf("SC_CLK_TCK")
_ns_count = 0


class Netns:
    """A private network namespace with multicast on lo (asvctl.netns.create), whose processes are
    started and stopped by asvctl.process_set: each the leader of its own process group, started
    inside the namespace, ended by SIGTERM (then SIGKILL) and waited for."""

    def __init__(self):
        global _ns_count
        _ns_count += 1
        self.name = f"asv-bench-{os.getpid()}-{_ns_count}"
        self.set = None
        self.home = None

    def __enter__(self):
        netns.create(self.name)
        self.home = os.open("/proc/self/ns/net", os.O_RDONLY | os.O_CLOEXEC)
        self.set = process_set.Processes(out_dir=None, home=f"/proc/self/fd/{self.home}")
        return self

    @property
    def procs(self):
        """name -> Popen of every process started here."""
        return {n: c.p for n, c in self.set.children.items()}

    def start(self, name, cmd, stdout=subprocess.DEVNULL, stderr=None, prefix=()):
        c = self.set.spawn(
            name,
            [*prefix, *map(str, cmd)],
            namespace=self.name,
            stdout=stdout,
            stderr=stderr if stderr is not None else subprocess.DEVNULL,
        )
        return c.p

    def stop(self, name, timeout=5.0):
        self.set.stop_one(name, timeout)

    def __exit__(self, *exc):
        for name in list(self.set.children):
            self.stop(name)
        os.close(self.home)
        netns.delete(self.name)


def cpu_jiffies(pid):
    """utime + stime of a process (also readable while it is a zombie, before wait)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            rest = f.read().rsplit(")", 1)[1].split()
        return int(rest[11]) + int(rest[12])
    except (OSError, IndexError):
        return None


def system_busy():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return sum(v) - v[3] - v[4]  # everything but idle and iowait


def snapshot(procs):
    return time.monotonic(), system_busy(), {n: cpu_jiffies(p.pid) for n, p in procs.items()}


def cpu_share(s0, s1):
    """% of one core per process between two snapshots, and the rest of the machine's busy time."""
    dt = s1[0] - s0[0]
    out = {}
    for n, j0 in s0[2].items():
        j1 = s1[2].get(n)
        if j0 is not None and j1 is not None:
            out[n] = 100.0 * (j1 - j0) / HZ / dt
    others = 100.0 * (s1[1] - s0[1]) / HZ / dt - sum(out.values())
    return out, others


def scenario_copy(src, duration, d):
    sc = json.loads(Path(src).read_text())
    sc["name"] = f"{sc.get('name', 'scenario')}_{duration:g}s"
    sc["duration"] = duration
    p = Path(d) / f"{sc['name']}.json"
    p.write_text(json.dumps(sc, indent=2))
    return p, round(duration / sc.get("dt", 0.01))


def start_set(ns, d, sup_args, rec_args, tag, prefix=()):
    """The process set of ./asv up (asvctl.process_set.set_commands: terrain, recorder, legs 1..6,
    the supervisor last), without the vehicle, every stderr into one log."""
    logs = open(Path(d) / f"{tag}.stderr", "w")
    for name, cmd in process_set.set_commands(BIN, URL, recorder=rec_args, supervisor=sup_args):
        ns.start(name, cmd, stderr=logs, prefix=prefix)
    return logs


def wait_or_fail(ns, name, timeout, d, tag):
    p = ns.procs[name]
    try:
        rc = p.wait(timeout)
    except subprocess.TimeoutExpired:
        rc = None
    if rc != 0:
        sys.exit(
            f"{tag}: {name} exit status {rc}; see {d}/{tag}.stderr:\n" + Path(d, f"{tag}.stderr").read_text()[-3000:]
        )


def set_lockstep(scenario, ticks, d, tag):
    """Lockstep ticks/s of the process set, from the first to the last trace write."""
    trace = Path(d) / f"{tag}.csv"
    stats = Path(d) / f"{tag}.stats.json"
    with Netns() as ns:
        logs = start_set(
            ns,
            d,
            ["--lockstep", "--scenario", scenario, "--stats-json", stats, "--reply-timeout-ms", 1000],
            ["--trace", trace],
            tag,
        )
        # the recorder's trace grows every few rows (stdio block size): (time, size) at each change
        # gives the rows done; CPU is sampled at the first change and every 0.5 s after
        events, last, cpu0, cpu1 = [], -1, None, None
        rec, sup = ns.procs["recorder"], ns.procs["supervisor"]
        deadline = time.monotonic() + 30 + ticks / 200
        while time.monotonic() < deadline:
            size = trace.stat().st_size if trace.exists() else -1
            now = time.monotonic()
            if size != last and size > 0:
                events.append((now, size))
                last = size
                if cpu0 is None:
                    cpu0 = snapshot(ns.procs)
            if cpu0 is not None and sup.poll() is None and now - (cpu1 or cpu0)[0] >= 0.5:
                cpu1 = snapshot(ns.procs)
            if rec.poll() is not None:
                break
            time.sleep(0.01)
        wait_or_fail(ns, "supervisor", 5, d, tag)
        wait_or_fail(ns, "recorder", 5, d, tag)
        logs.close()
    data = trace.read_bytes()
    header = data.index(b"\n") + 1

    def rows(size):
        return data.count(b"\n", header, size)

    st = json.loads(stats.read_text())
    if len(events) < 2 or rows(len(data)) != ticks or st["ticks"] != ticks:
        sys.exit(
            f"{tag}: {rows(len(data))} trace rows, {st['ticks']} ticks, {len(events)} trace writes; expected {ticks}"
        )
    (t0, z0), (t1, z1) = events[0], events[-1]
    return {
        "ticks": ticks,
        "ticks_per_s": (rows(z1) - rows(z0)) / (t1 - t0),
        "window_rows": rows(z1) - rows(z0),
        "cpu": cpu_share(cpu0, cpu1 or snapshot(ns.procs)),
    }


def floor(ticks, d, tag, variant="full", split=False, small=False, terrain=None, chrt=False, rate=None):
    """One run of asv_bench_lcm_floor; terrain None (absent), 'listen' or 'quiet'; rate: realtime [Hz]."""
    exe = BIN / "asv_bench_lcm_floor"
    common = ["--lcm-url", URL] + (["--url2", URL2] if split else []) + (["--small"] if small else [])
    prefix = ("chrt", "-f", "10") if chrt else ()
    with Netns() as ns:
        logs = open(Path(d) / f"{tag}.stderr", "w")
        for i in range(1, 7):
            ns.start(
                f"leg{i}", [exe, "--role", "leg", "--leg", i, *common, "--max-seconds", 120], stderr=logs, prefix=prefix
            )
        if variant == "full":
            ns.start(
                "recorder",
                [exe, "--role", "recorder", *common, "--max-seconds", 120, *(["--no-ack"] if rate else [])],
                stderr=logs,
                prefix=prefix,
            )
        if terrain:
            ns.start(
                "terrain",
                [exe, "--role", "terrain", *common, "--listen", int(terrain == "listen"), "--max-seconds", 120],
                stderr=logs,
                prefix=prefix,
            )
        sup = ns.start(
            "supervisor",
            [
                exe,
                "--role",
                "supervisor",
                "--variant",
                variant,
                "--ticks",
                ticks,
                *common,
                *(["--rate", rate] if rate else []),
            ],
            stdout=subprocess.PIPE,
            stderr=logs,
            prefix=prefix,
        )
        out, _ = sup.communicate(timeout=60 + ticks / 100)
        for n in ns.procs:
            if n.startswith("leg") or n == "recorder":
                try:
                    ns.procs[n].wait(5)
                except subprocess.TimeoutExpired:
                    pass
        logs.close()
    if sup.returncode != 0:
        sys.exit(f"{tag}: lcm_floor supervisor exit {sup.returncode}: " + Path(d, f"{tag}.stderr").read_text()[-2000:])
    return json.loads(out)


def sim(scenario, d, trace):
    extra = ["--trace", str(Path(d) / "sim.csv")] if trace else []
    t0 = time.perf_counter()
    r = subprocess.run([str(BIN / "asv_sim"), str(scenario), "--quiet", *extra], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"asv_sim failed ({r.returncode}): {r.stderr}")
    return wall


def set_realtime(scenario, rate, duration, d, tag, prefix=()):
    stats = Path(d) / f"{tag}.stats.json"
    with Netns() as ns:
        t_launch = time.monotonic()
        logs = start_set(
            ns,
            d,
            ["--realtime", "--rate", rate, "--duration", duration, "--scenario", scenario, "--stats-json", stats],
            ["--no-ack", "--trace", Path(d) / f"{tag}.csv"],
            tag,
            prefix,
        )
        sup = ns.procs["supervisor"]
        # CPU window: from 2 s after launch (the supervisor ticks once every heartbeat is in, ~0.2 s)
        # to 1 s before the run's end
        time.sleep(2.0)
        s0 = snapshot(ns.procs)
        end = t_launch + 2.0 + max(1.0, duration - 3.0)
        while time.monotonic() < end and sup.poll() is None:
            time.sleep(0.05)
        s1 = snapshot(ns.procs)
        wait_or_fail(ns, "supervisor", duration + 20, d, tag)
        wait_or_fail(ns, "recorder", 10, d, tag)
        logs.close()
    st = json.loads(stats.read_text())
    st["cpu"] = cpu_share(s0, s1)
    return st


def med(xs):
    return statistics.median(xs)


def fmt(x):
    return f"{x:,.0f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (1,000 lockstep ticks, 5 s realtime): smoke check")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each lockstep / floor / sim variant (median)")
    ap.add_argument("--no-candidates", action="store_true", help="skip the floor variants with candidate fixes")
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "wave_straight.json"))
    a = ap.parse_args()
    for b in (
        "asv_supervisor",
        "asv_leg_controller",
        "asv_terrain_model",
        "asv_recorder",
        "asv_sim",
        "asv_bench_lcm_floor",
    ):
        if not (BIN / b).exists():
            sys.exit(f"{BIN / b} missing: run ./asv build first")
    if os.geteuid() != 0:
        sys.exit("needs root (ip netns)")
    lock_s, rt_s = (10.0, 5.0) if a.quick else (100.0, 60.0)

    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    load0 = open("/proc/loadavg").read().split()[:3]
    t_begin = time.time()
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as d:
        scen, ticks = scenario_copy(a.scenario, lock_s, d)
        R = a.repeat
        res = {"set": [], "floor8": [], "floor9": [], "fanout": [], "sim": [], "sim_trace": []}
        cand = {}
        candidates = {
            "split URL (LEG_COMMAND on its own port)": dict(split=True),
            "small messages (48 B on every channel)": dict(small=True),
            "SCHED_FIFO (chrt -f 10, every process)": dict(chrt=True),
            "split URL + SCHED_FIFO": dict(split=True, chrt=True),
        }
        for r in range(R):  # interleaved, so a burst of outside load hits every variant alike
            res["set"].append(set_lockstep(scen, ticks, d, f"set{r}"))
            res["floor8"].append(floor(ticks, d, f"floor8_{r}"))
            res["floor9"].append(floor(ticks, d, f"floor9_{r}", terrain="listen"))
            res["fanout"].append(floor(ticks, d, f"fanout{r}", variant="fanout"))
            res["sim"].append(ticks / sim(scen, d, False))
            res["sim_trace"].append(ticks / sim(scen, d, True))
            if not a.no_candidates:
                for name, kw in candidates.items():
                    cand.setdefault(name, []).append(floor(ticks, d, f"cand{len(cand)}_{r}", **kw))
                cand.setdefault("terrain publish-only (9 processes)", []).append(
                    floor(ticks, d, f"quiet{r}", terrain="quiet")
                )
        rt = {hz: set_realtime(scen, hz, rt_s, d, f"rt{hz}") for hz in (100, 1000)}
        rt_cand = {}
        if not a.no_candidates:  # 1 kHz: the floor of (b) and candidate fixes, shorter runs
            c_s = rt_s / 4
            n = round(1000 * c_s)
            rt_cand["lcm_floor, 8 processes"] = floor(n, d, "rtf", rate=1000)
            rt_cand["lcm_floor, split URL"] = floor(n, d, "rtf_split", rate=1000, split=True)
            rt_cand["lcm_floor, SCHED_FIFO"] = floor(n, d, "rtf_fifo", rate=1000, chrt=True)
            rt_cand["lcm_floor, split URL + SCHED_FIFO"] = floor(n, d, "rtf_both", rate=1000, split=True, chrt=True)
            st = set_realtime(scen, 1000, c_s, d, "rt_fifo", prefix=("chrt", "-f", "10"))
            rt_cand["process set under SCHED_FIFO (chrt -f 10)"] = {
                "ticks": st["ticks"],
                "late_ticks": st["late_ticks"],
                "late_tick_share": st["late_tick_share"],
                "late_leg_states": st["late_leg_states"],
                "overruns": st["overruns"],
                "sixth_reply_us": st["reply_latency_us"],
            }
    load1 = open("/proc/loadavg").read().split()[:3]

    cmd = (
        "./asv build && .venv/bin/python bench/process_set.py"
        + (" --quick" if a.quick else "")
        + (f" --repeat {R}" if R != 3 else "")
        + (" --no-candidates" if a.no_candidates else "")
    )
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {cpu}, {platform.system()} {platform.release()}")
    print(
        f"command: `{cmd}`; {time.strftime('%Y-%m-%d %H:%M', time.localtime(t_begin))}, "
        f"{time.time() - t_begin:.0f} s; load average before {' '.join(load0)}, after {' '.join(load1)}"
    )
    print(
        f"scenario: {Path(a.scenario).name} with duration {lock_s:g} s ({ticks:,} lockstep ticks); "
        f"{R} runs of each lockstep variant (median, min-max)\n"
    )

    f8 = med([x["ticks_per_s"] for x in res["floor8"]])
    print("### (a) Lockstep throughput\n")
    print("| variant | processes | median ticks/s | min - max | round trip p50 / p99 / max [us] | vs floor (8) |")
    print("|---|---|---|---|---|---|")

    def row(name, procs, rates, rtt=None):
        rt_txt = (
            "-"
            if rtt is None
            else f"{med([x['p50'] for x in rtt]):.0f} / {med([x['p99'] for x in rtt]):.0f} / {max(x['max'] for x in rtt):.0f}"
        )
        print(
            f"| {name} | {procs} | {fmt(med(rates))} | {fmt(min(rates))} - {fmt(max(rates))} | {rt_txt} | {100 * med(rates) / f8:.0f} % |"
        )

    row("process set, `asv_supervisor --lockstep` (trace on)", 9, [x["ticks_per_s"] for x in res["set"]])
    row(
        "lcm_floor full (1 + 6 + recorder)",
        8,
        [x["ticks_per_s"] for x in res["floor8"]],
        [x["round_trip_us"] for x in res["floor8"]],
    )
    row(
        "lcm_floor full + terrain polling LCM",
        9,
        [x["ticks_per_s"] for x in res["floor9"]],
        [x["round_trip_us"] for x in res["floor9"]],
    )
    row(
        "lcm_floor fanout (1 -> 6 -> 6 replies)",
        7,
        [x["ticks_per_s"] for x in res["fanout"]],
        [x["round_trip_us"] for x in res["fanout"]],
    )
    row("`asv_sim` in process (InprocTransport), no trace", 1, res["sim"])
    row("`asv_sim` in process (InprocTransport), --trace", 1, res["sim_trace"])
    b = res["floor8"][0]["bytes"]
    print(
        f"\nEncoded sizes (with the 8-byte fingerprint): LEG_COMMAND {b['LEG_COMMAND']} B, LEG_STATE {b['LEG_STATE']} B, "
        f"BODY_STATE {b['BODY_STATE']} B. Process-set figure: trace rows between the recorder's first and last "
        f"write / wall time between them ({res['set'][0]['window_rows']:,} of {ticks:,} rows). "
        f"Floor round trip: LEG_COMMAND k published -> tick complete."
    )
    if cand:
        print("\nCandidate fixes, in lcm_floor (full pattern, 8 processes unless noted):\n")
        print("| floor variant | median ticks/s | min - max | round trip p50 / p99 / max [us] | vs floor (8) |")
        print("|---|---|---|---|---|")
        for name, xs in cand.items():
            rates = [x["ticks_per_s"] for x in xs]
            rtt = [x["round_trip_us"] for x in xs]
            print(
                f"| {name} | {fmt(med(rates))} | {fmt(min(rates))} - {fmt(max(rates))} | "
                f"{med([x['p50'] for x in rtt]):.0f} / {med([x['p99'] for x in rtt]):.0f} / {max(x['max'] for x in rtt):.0f} | "
                f"{100 * med(rates) / f8:.0f} % |"
            )

    print(f"\n### (b) Realtime, {rt_s:g} s each (recorder --no-ack --trace)\n")
    print("| rate | ticks | late ticks | late share | late leg states | overruns | sixth reply p50 / p99 / max [us] |")
    print("|---|---|---|---|---|---|---|")
    for hz, st in rt.items():
        lat = st["reply_latency_us"]
        print(
            f"| {hz} Hz | {st['ticks']:,} | {st['late_ticks']} | {100 * st['late_tick_share']:.3f} % | "
            f"{st['late_leg_states']} | {st['overruns']} | {lat['p50']} / {lat['p99']} / {lat['max']} |"
        )

    if rt_cand:
        print(
            f"\n1 kHz candidates, {rt_s / 4:g} s each (lcm_floor --rate 1000: same realtime rule, recorder --no-ack):\n"
        )
        print(
            "| variant | ticks | late ticks | late share | late leg states | overruns | sixth reply p50 / p99 / max [us] |"
        )
        print("|---|---|---|---|---|---|---|")
        for name, st in rt_cand.items():
            lat = st["sixth_reply_us"]
            print(
                f"| {name} | {st['ticks']:,} | {st['late_ticks']} | {100 * st['late_tick_share']:.3f} % | "
                f"{st['late_leg_states']} | {st['overruns']} | {lat['p50']} / {lat['p99']} / {lat['max']} |"
            )

    print("\n### (c) CPU per process, % of one core (utime + stime over the run)\n")
    names = ["supervisor", "recorder", "terrain"] + [f"leg{i}" for i in range(1, 7)]
    lk = med([x["ticks_per_s"] for x in res["set"]])
    print(
        f"| process | realtime 100 Hz | realtime 1 kHz | lockstep (run 1, {fmt(res['set'][0]['ticks_per_s'])} ticks/s) |"
    )
    print("|---|---|---|---|")
    c100, c1k, cls = rt[100]["cpu"][0], rt[1000]["cpu"][0], res["set"][0]["cpu"][0]
    for n in names:
        print(f"| {n} | {c100.get(n, 0):.1f} | {c1k.get(n, 0):.1f} | {cls.get(n, 0):.1f} |")
    print(f"| **all 9** | {sum(c100.values()):.1f} | {sum(c1k.values()):.1f} | {sum(cls.values()):.1f} |")

    print("\n### Targets\n")
    ratio = lk / f8
    print(
        f"- lockstep >= 80 % of the raw floor (8 processes): {100 * ratio:.0f} % -> {'met' if ratio >= 0.8 else 'MISSED'}"
    )
    print(
        f"- 100 Hz with no late tick: {rt[100]['late_ticks']} late -> {'met' if rt[100]['late_ticks'] == 0 else 'MISSED'}"
    )
    s = rt[1000]["late_tick_share"]
    print(f"- 1 kHz with < 1 % late ticks: {100 * s:.3f} % -> {'met' if s < 0.01 else 'MISSED'}")


if __name__ == "__main__":
    main()
