"""Decoded text of a leg bus, one frame a line (./asv can dump), bounded by --count and --duration.

    TIME[s] BUS ID [DLC] DATA  NAME signal=value ...
TIME from the first line; NAME is the DBC's message name (its signals decoded by cantools) or, for
identifiers the DBC does not define, the CANopen service (NMT, SYNC, EMCY node 3, heartbeat node 1).
"""

import json
import queue
import sys
import time

from . import common, frames, receivers


def describe(db, msg):
    """(name, {signal: value}) of a python-can message; signals empty when not in the DBC."""
    name = frames.canopen_name(msg.arbitration_id, msg.is_extended_id)
    if db is None:
        return name, {}
    try:
        m = db.get_message_by_frame_id(msg.arbitration_id)
    except KeyError:
        return name, {}
    if m.is_extended_frame != msg.is_extended_id:
        return name, {}
    try:
        sig = m.decode(bytes(msg.data), decode_choices=True)
    except Exception as e:  # noqa: BLE001 -- a frame the DBC cannot decode is shown as such
        return m.name, {"error": str(e)}
    return m.name, {k: (v if isinstance(v, (int, float)) else str(v)) for k, v in sig.items()}


def line(t, bus, msg, name, signals):
    ident = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
    data = "R" if msg.is_remote_frame else msg.data.hex(" ").upper()
    sig = " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in signals.items())
    return f"{t:11.6f} {bus} {ident} [{msg.dlc}] {data:<23}  {name}{(' ' + sig) if sig else ''}"


def main(argv):
    ap = common.parser("dump", "decoded text of the leg bus, one frame a line")
    ap.add_argument("--dbc", default=common.DEFAULT_DBC)
    ap.add_argument("--count", type=int, default=0, metavar="N", help="stop after N frames (0: at --duration)")
    ap.add_argument("--duration", type=common.seconds(), default=10.0, metavar="S", help="stop after S s (default 10)")
    ap.add_argument("--json", action="store_true", help="one JSON object per frame instead of text")
    args = ap.parse_args(argv)
    if args.count < 0:
        raise common.UsageError("--count must be >= 0")
    import can

    db = common.load_dbc(args.dbc, required=False)
    stop = common.Stop()
    q = queue.Queue()
    opened = []
    try:
        for name, spec in args.buses:
            bus = common.open_bus(spec)
            receivers.set_receive_buffer(receivers.udp_socket_of(bus))
            counting = receivers.Counting(on_message=lambda m, n=name: q.put((n, m)))
            opened.append((name, bus, counting, can.Notifier(bus, [counting], timeout=0.1)))
            common.listening(name, spec)
        deadline = time.monotonic() + args.duration
        shown, t0 = 0, None
        while not stop.event.is_set() and (args.count == 0 or shown < args.count):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                bus_name, msg = q.get(timeout=min(left, 0.1))
            except queue.Empty:
                continue
            t0 = msg.timestamp if t0 is None else t0
            name, signals = describe(db, msg)
            if args.json:
                print(
                    json.dumps(
                        {
                            "t": round(msg.timestamp - t0, 6),
                            "bus": bus_name,
                            "id": msg.arbitration_id,
                            "extended": msg.is_extended_id,
                            "remote": msg.is_remote_frame,
                            "dlc": msg.dlc,
                            "data": msg.data.hex(),
                            "name": name,
                            "signals": signals,
                        }
                    ),
                    flush=True,
                )
            else:
                print(line(msg.timestamp - t0, bus_name, msg, name, signals), flush=True)
            shown += 1
    finally:
        for name, bus, counting, notifier in opened:
            notifier.stop()
            bus.shutdown()
            if counting.errors:
                refused = ", ".join(f"{k} {v}" for k, v in sorted(counting.errors.items()))
                print(f"{name}: refused datagrams: {refused}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(common.run_main(main, sys.argv[1:]))
