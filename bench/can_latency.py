#!/usr/bin/env python3
"""Latency of the udp leg bus behind asv_can_arbiter, per frame, against the computed worst case.

usage: .venv/bin/python bench/can_latency.py [--seconds S] [--quick]
       .venv/bin/python bench/can_latency.py --set [--seconds S]      (root: ./asv up's namespaces)
(after ./asv build; no root needed without --set). Every configuration runs in its own private network namespace
(asvctl.netns.Holder; processes join it with nsenter) on a ttl=0 udp bus: asv_can_arbiter at the
bitrate, one asv_can_peer releasing a tick's frames together (--burst) at the tick rate through the
arbiter, one asv_can_peer receiving. Latency = the receiver's kernel receive time - the frame's
release (the datagram's timestamp, which the arbiter keeps). "computed" is the frame's worst-case
response time for that release: its own and every higher-priority frame's worst-case length
(worst_case_frame_bits / bitrate) from the common release on an idle bus. Prints a Markdown report
for docs/benchmarks.md ("The leg bus over udp").

--set measures the bus in the process set instead (docs/benchmarks.md "The leg bus in the process set"):
`./asv up --leg-bus` standing in realtime at 100 Hz (shared and per-leg) and per-leg at 1 kHz in lockstep with
dt 0.001 s walking; for each, `./asv can load --run ID --json` over the window (frames per second, p50/p99/max
latency per bus: kernel receive time - release, through the arbiter), then the set's own counters after it
stopped: each arbiter's (forwarded, dropped, kernel drops, SYNCs, SYNCs without every setpoint) and each leg
controller's (ticks without feedback, E2E losses, actuator faults).
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from asvctl import netns
from asvctl.can_tools.frames import frame_bits

REPO = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
PAYLOAD = "0011223344556677"
SHARED = ["201", "202", "203", "204", "205", "206", "080", "181", "182", "183", "184", "185", "186"]
PER_LEG = ["201", "080", "181"]
CONFIGS = [  # name, frames per tick, tick rate [Hz], bitrate, through the arbiter
    ("shared bus, 100 Hz, 1 Mbit/s", SHARED, 100, "1M", True),
    ("shared bus, 100 Hz, 500 kbit/s", SHARED, 100, "500k", True),
    ("one leg's bus, 1 kHz, 1 Mbit/s", PER_LEG, 1000, "1M", True),
    ("one leg's bus, 1 kHz, 500 kbit/s", PER_LEG, 1000, "500k", True),
    ("shared bus, 100 Hz, no arbiter", SHARED, 100, "1M", False),
]


def frame(ident):
    return f"{ident}#" + ("" if ident == "080" else PAYLOAD)


def dlc(ident):
    return 0 if ident == "080" else 8


def computed(ids, bitrate):
    """Worst-case response time of each frame for a common release on an idle bus [s]."""
    out, t = {}, 0.0
    for i in sorted(ids, key=lambda x: int(x, 16)):
        t += frame_bits(dlc(i)) / bitrate
        out[int(i, 16)] = t
    return out


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, int(-(-p * len(v) // 1)) - 1))]


def run(cfg, seconds, port):
    name, ids, rate, bitrate_text, arbiter = cfg
    bitrate = {"1M": 1e6, "500k": 5e5}[bitrate_text]
    holder = netns.Holder()
    join = ["nsenter", "-t", str(holder.pid), "-n"] if os.geteuid() == 0 else None
    if join is None:
        join = ["nsenter", "-t", str(holder.pid), "-U", "-n", "--preserve-credentials"]
    bus = f"udp:239.255.65.99:{port}"
    procs = []
    try:
        with tempfile.TemporaryDirectory() as d:
            arb_out = Path(d) / "arbiter.json"
            if arbiter:
                with open(arb_out, "w") as f:
                    procs.append(
                        subprocess.Popen(
                            [*join, BIN / "asv_can_arbiter", "--bus", f"{bus}?arbiter", "--bitrate", bitrate_text],
                            stdout=f,
                            stderr=subprocess.DEVNULL,
                        )
                    )
                time.sleep(0.3)
            rx_out = Path(d) / "rx.jsonl"
            with open(rx_out, "w") as f:
                rx = subprocess.Popen(
                    [*join, BIN / "asv_can_peer", "--bus", bus, "--receive-for", str(seconds + 3)], stdout=f
                )
            procs.append(rx)
            time.sleep(0.3)
            sends = [a for i in ids for a in ("--send", frame(i))]
            tx = subprocess.run(
                [*join, BIN / "asv_can_peer", "--bus", f"{bus}?arbiter" if arbiter else bus, *sends, "--burst",
                 "--rate", str(rate), "--count", str(int(seconds * rate)), "--quiet"],
                capture_output=True, text=True, timeout=seconds * 3 + 30,
            )  # fmt: skip
            assert tx.returncode == 0, tx.stderr
            rx.wait(timeout=seconds + 30)
            arb = {}
            if arbiter:
                procs[0].terminate()
                procs[0].wait(10)
                arb = json.loads(arb_out.read_text().strip().splitlines()[-1])
            lat, done = {}, None
            for line in rx_out.read_text().splitlines():
                d_ = json.loads(line)
                if d_["event"] == "frame":
                    lat.setdefault(d_["id"], []).append(d_["time"] - d_["sent_time"])
                elif d_["event"] == "done":
                    done = d_
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                p.wait(10)
        holder.terminate()
    return {"name": name, "lat": lat, "computed": computed(ids, bitrate), "arbiter": arb, "done": done,
            "expected": int(seconds * rate)}  # fmt: skip


# ------------------------------------------------------------------------------------ the process set

ASV = REPO / "asv"
SET_CONFIGS = [  # name, ./asv up arguments (the scenario, when walking, is written by set_run)
    ("realtime 100 Hz, shared bus, 1 Mbit/s", ["--realtime", "--rate", "100", "--leg-bus"], None),
    (
        "realtime 100 Hz, per-leg buses, 1 Mbit/s",
        ["--realtime", "--rate", "100", "--leg-bus", "--leg-bus-topology", "per-leg"],
        None,
    ),
    (
        "lockstep dt 0.001 s, per-leg buses, 1 Mbit/s",
        ["--lockstep", "--leg-bus", "--leg-bus-topology", "per-leg"],
        0.001,
    ),
]


def _log_json(path):
    lines = [ln for ln in Path(path).read_text().splitlines() if ln.startswith("{")]
    return json.loads(lines[-1]) if lines else {}


def _leg_line(path):
    import re

    m = re.findall(
        r"leg bus: (\d+) setpoints, (\d+) feedback accepted, (\d+) ticks without feedback, (\d+) lost \(E2E\), "
        r"(\d+) actuator faults",
        Path(path).read_text(),
    )
    return tuple(map(int, m[-1])) if m else None


def set_run(cfg, seconds, tmp):
    """One configuration in the process set: ./asv up in the background, ./asv can load over `seconds`."""
    import secrets
    import signal

    name, up_args, dt = cfg
    rid = "b" + secrets.token_hex(3)
    args = list(up_args)
    if dt is not None:  # walking long enough for the window (lockstep runs faster or slower than 1 kHz)
        sc = {"name": "bench_1khz", "gait": "wave", "dt": dt, "duration": 600.0,
              "commands": [{"t": 0, "vx": 0.3, "vy": 0, "wz": 0}]}  # fmt: skip
        p = Path(tmp) / "bench_1khz.json"
        p.write_text(json.dumps(sc))
        args += ["--scenario", str(p)]
    err = open(Path(tmp) / f"up-{rid}.err", "w")
    env = dict(os.environ, ASV_UP_NO_BUILD="1")
    up = subprocess.Popen([str(ASV), "up", *args, "--run-id", rid], stdin=subprocess.DEVNULL,
                          stdout=subprocess.DEVNULL, stderr=err, env=env, process_group=0)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while "processes are up" not in (Path(tmp) / f"up-{rid}.err").read_text():
            if up.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f"{name}: the set did not come up:\n{(Path(tmp) / f'up-{rid}.err').read_text()}")
            time.sleep(0.2)
        time.sleep(1.0)  # past the start-up (the nodes' NMT start, the first ticks)
        bitrate = "1M"
        r = subprocess.run([str(ASV), "can", "load", "--run", rid, "--window", f"{seconds:g}", "--bitrate", bitrate,
                            "--json"], capture_output=True, text=True, timeout=seconds + 60, env=env)  # fmt: skip
        if r.returncode != 0:
            raise SystemExit(f"{name}: ./asv can load failed: {r.stderr}")
        load = json.loads(r.stdout.strip().splitlines()[-1])
    finally:
        if up.poll() is None:
            os.kill(up.pid, signal.SIGINT)
        up.wait(60)
        err.close()
    out_dir = REPO / "out" / f"up-{rid}"
    arbiters = {p.stem: _log_json(p) for p in sorted(out_dir.glob("arbiter*.log"))}
    legs = {n: _leg_line(out_dir / f"leg{n}.log") for n in range(1, 7)}
    return {"name": name, "load": load, "arbiters": arbiters, "legs": legs, "seconds": seconds}


def print_set(r):
    print(f"**{r['name']}** ({r['seconds']:g} s window of `./asv can load`):\n")
    print("| bus | frames/s | load | worst p50 [us] | worst p99 [us] | max [us] | kernel drops | arbiter: "
          "forwarded, dropped, kernel drops | SYNCs (without every setpoint) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    arbs = list(r["arbiters"].values())
    for i, b in enumerate(r["load"]):
        lat = [x for row in b["ids"] for x in [row["latency_p50"]] if x is not None]
        p99 = [row["latency_p99"] for row in b["ids"] if row["latency_p99"] is not None]
        mx = [row["latency_max"] for row in b["ids"] if row["latency_max"] is not None]
        a = arbs[i] if i < len(arbs) else {}
        sy = a.get("sync", {})
        print(f"| {b['bus']} | {b['frames'] / b['window']:.0f} | {100 * b['load']:.1f} % | "
              f"{1e6 * max(lat):.0f} | {1e6 * max(p99):.0f} | {1e6 * max(mx):.0f} | {b['kernel_drops']} | "
              f"{a.get('forwarded')}, {a.get('dropped_full')}, {a.get('kernel_drops')} | "
              f"{sy.get('syncs')} ({sy.get('without_every_setpoint')}) |")  # fmt: skip
    print()
    first = r["load"][0]
    print(f"Per frame on bus {first['bus']} (latency = kernel receive time - release, through the arbiter):\n")
    print("| frame | id | frames/s | p50 [us] | p99 [us] | max [us] |")
    print("|---|---|---|---|---|---|")
    for row in first["ids"]:
        if row["latency_p50"] is None:
            continue
        print(f"| {row['name']} | 0x{row['id']:03X} | {row['rate_hz']:.0f} | {1e6 * row['latency_p50']:.0f} | "
              f"{1e6 * row['latency_p99']:.0f} | {1e6 * row['latency_max']:.0f} |")  # fmt: skip
    print()
    print("Leg controllers over the whole run (setpoints, feedback accepted, ticks without feedback, E2E lost, "
          "actuator faults): "
          + "; ".join(f"leg{n} {v}" for n, v in r["legs"].items()) + ".\n")  # fmt: skip


def main_set(seconds):
    load = os.getloadavg()[0]
    print(f"Command: `.venv/bin/python bench/can_latency.py --set --seconds {seconds:g}` "
          f"({time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, {platform.release()}, "
          f"load average {load:.2f} before).\n")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for cfg in SET_CONFIGS:
            print_set(set_run(cfg, seconds, tmp))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="3 s per configuration")
    ap.add_argument("--set", action="store_true", help="the bus in ./asv up (root)")
    args = ap.parse_args()
    seconds = 3.0 if args.quick else args.seconds
    if args.set:
        return main_set(seconds)
    load = os.getloadavg()[0]
    print(f"Command: `.venv/bin/python bench/can_latency.py --seconds {seconds:g}` ({time.strftime('%Y-%m-%d %H:%M')}, "
          f"{os.cpu_count()} cores, {platform.release()}, load average {load:.2f} before).\n")  # fmt: skip
    for i, cfg in enumerate(CONFIGS):
        r = run(cfg, seconds, 47400 + 2 * i)
        c = r["done"]["counters"]
        a = r["arbiter"]
        extra = (
            f"; arbiter: {a['forwarded']} forwarded, {a['dropped_full']} dropped on a full queue, max queue "
            f"{a['max_queue']}, emission late by {1e6 * a['mean_late']:.0f} us mean / {1e6 * a['max_late']:.0f} us max"
            if a
            else ""
        )
        print(
            f"**{r['name']}**: {r['expected']} ticks; received {c['received']} frames, kernel drops {c['kernel_drops']}{extra}.\n"
        )
        print("| frame | frames | p50 [us] | p99 [us] | max [us] | computed [us] |")
        print("|---|---|---|---|---|---|")
        for ident in sorted(r["lat"]):
            v = r["lat"][ident]
            print(f"| 0x{ident:03X} | {len(v)} | {1e6 * pct(v, 0.5):.0f} | {1e6 * pct(v, 0.99):.0f} | "
                  f"{1e6 * max(v):.0f} | {1e6 * r['computed'][ident]:.0f} |")  # fmt: skip
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
