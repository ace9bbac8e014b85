"""Measured load and latency per bus and frame over a window (./asv can load).

Load: the worst-case bits of every frame seen (frames.frame_bits) over bitrate x window. Latency:
the kernel's receive time minus the frame's timestamp in the datagram, which our C++ senders set at
release and the arbiter keeps (python-can senders leave it at their message's timestamp, often 0:
such frames show no latency). Datagrams are parsed by python-can's own unpack_message.
"""

import json
import sys
import time

from . import common, frames, receivers

PLAUSIBLE = 10.0  # s: a larger |latency| is a sender without a release timestamp


def pct(sorted_values, p):
    if not sorted_values:
        return None
    k = min(len(sorted_values) - 1, max(0, int(-(-p * len(sorted_values) // 1)) - 1))
    return sorted_values[k]


def measure(buses, window, stop):
    rx = {name: receivers.RawReceiver(spec) for name, spec in buses}
    for name, spec in buses:
        common.listening(name, spec)
    stats = {name: {} for name, _ in buses}
    by_fd = {r.fileno(): (name, r) for name, r in rx.items()}
    t_start = time.monotonic()
    t_end = t_start + window

    def take(name, got):
        for msg, t in got:
            # python-can's check passes fields by truthiness (is_extended_id "true"): normalise
            try:
                ident, ext, remote = int(msg.arbitration_id), bool(msg.is_extended_id), bool(msg.is_remote_frame)
                dlc, stamp = min(int(msg.dlc), 8), float(msg.timestamp)
            except (TypeError, ValueError):
                rx[name].errors["bad_type"] = rx[name].errors.get("bad_type", 0) + 1
                continue
            s = stats[name].setdefault((ident, ext), {"frames": 0, "bits": 0, "latencies": []})
            s["frames"] += 1
            s["bits"] += frames.frame_bits(0 if remote else dlc, ext)
            lat = t - stamp
            if stamp > 0 and abs(lat) < PLAUSIBLE:
                s["latencies"].append(lat)

    try:
        while not stop.event.is_set():
            left = t_end - time.monotonic()
            if left <= 0:
                break
            for r in receivers.wait_any([r for _, r in by_fd.values()], min(left, 0.1)):
                take(by_fd[r.fileno()][0], r.read_all())
        if stop.event.is_set():  # stopped by a signal: what reached the sockets is counted too
            for name, r in rx.items():
                take(name, r.drain())
        elapsed = min(window, time.monotonic() - t_start)
        return {name: (stats[name], rx[name].errors, rx[name].kernel_drops()) for name in rx}, elapsed
    finally:
        for r in rx.values():
            r.close()


def report(buses, results, window, bitrate, db):
    out = []
    for name, spec in buses:
        per_id, errors, drops = results[name]
        rows = []
        for (ident, ext), s in sorted(per_id.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            lat = sorted(s["latencies"])
            label = frames.canopen_name(ident, ext)
            if db is not None:
                try:
                    label = db.get_message_by_frame_id(ident).name
                except KeyError:
                    pass
            rows.append(
                {
                    "id": ident,
                    "extended": ext,
                    "name": label,
                    "frames": s["frames"],
                    "rate_hz": s["frames"] / window,
                    "load": s["bits"] / (bitrate * window),
                    "latency_p50": pct(lat, 0.5),
                    "latency_p99": pct(lat, 0.99),
                    "latency_max": lat[-1] if lat else None,
                }
            )
        out.append(
            {
                "bus": name,
                "spec": spec.canonical(),
                "window": window,
                "bitrate": bitrate,
                "frames": sum(r["frames"] for r in rows),
                "load": sum(r["load"] for r in rows),
                "refused": errors,
                "kernel_drops": drops,
                "ids": rows,
            }
        )
    return out


def us(v):
    return "-" if v is None else f"{v * 1e6:.0f}"


def main(argv):
    ap = common.parser("load", "measured load and latency per bus and frame")
    ap.add_argument("--window", type=common.seconds(0, 3600), default=5.0, metavar="S", help="default 5 s")
    ap.add_argument("--bitrate", default="1M", help="the buses' bitrate for the load: 500k, 1M (default 1M)")
    ap.add_argument("--dbc", default=common.DEFAULT_DBC)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    text = args.bitrate.strip()
    mult = {"k": 1e3, "K": 1e3, "M": 1e6}.get(text[-1:], 1.0)
    try:
        bitrate = float(text[:-1] if mult != 1.0 else text) * mult
    except ValueError:
        bitrate = 0
    if not 10e3 <= bitrate <= 1e6:
        raise common.UsageError(f'--bitrate "{args.bitrate}": accepted: 10k .. 1M bit/s, as 500k, 1M or 125000')
    for _, spec in args.buses:
        from . import spec as specs

        if spec.kind != "udp":
            raise common.UsageError(
                f"load measures udp buses ({spec.canonical()}: use candump/canbusload on SocketCAN)"
            )
        specs.check_usable(spec)
    db = common.load_dbc(args.dbc, required=False) if not args.json else None
    stop = common.Stop()
    results, elapsed = measure(args.buses, args.window, stop)
    rep = report(args.buses, results, elapsed, bitrate, db)
    if args.json:
        print(json.dumps(rep))
        return 0
    for b in rep:
        refused = ", ".join(f"{k} {v}" for k, v in sorted(b["refused"].items())) or "none"
        print(
            f"{b['bus']} ({b['spec']}), {b['window']:g} s at {b['bitrate'] / 1e3:g} kbit/s: {b['frames']} frames, "
            f"load {100 * b['load']:.1f} %, refused datagrams: {refused}, kernel drops: {b['kernel_drops']}"
        )
        print(
            f"  {'id':>8}  {'name':<24} {'frames':>7} {'rate Hz':>8} {'load %':>7} {'p50 us':>7} {'p99 us':>7} {'max us':>7}"
        )
        for r in b["ids"]:
            ident = f"{r['id']:08X}" if r["extended"] else f"{r['id']:03X}"
            print(
                f"  {ident:>8}  {r['name'][:24]:<24} {r['frames']:>7} {r['rate_hz']:>8.1f} {100 * r['load']:>7.2f} "
                f"{us(r['latency_p50']):>7} {us(r['latency_p99']):>7} {us(r['latency_max']):>7}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(common.run_main(main, sys.argv[1:]))
