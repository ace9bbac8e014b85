"""python-can's logger on a leg bus (./asv can log FILE.{asc,blf,log}): can.Logger picks the
format by the suffix (ASCWriter, BLFWriter, CanutilsLogWriter); bounded by --duration."""

import json
import os
import sys
import time

from . import common, receivers

FORMATS = (".asc", ".blf", ".log")


def main(argv):
    ap = common.parser("log", "log one leg bus's frames to FILE.asc, .blf or .log")
    ap.add_argument("file")
    ap.add_argument("--duration", type=common.seconds(), required=True, metavar="S")
    ap.add_argument("--json", action="store_true", help="the summary as one JSON object")
    args = ap.parse_args(argv)
    if len(args.buses) != 1:
        raise common.UsageError("log records one bus: give one --bus")
    name, spec = args.buses[0]
    if os.path.splitext(args.file)[1].lower() not in FORMATS:
        raise common.UsageError(f"{args.file}: accepted are files ending in {', '.join(FORMATS)}")
    import can

    stop = common.Stop()
    bus = common.open_bus(spec)
    receivers.set_receive_buffer(receivers.udp_socket_of(bus))
    writer = can.Logger(args.file)
    counting = receivers.Counting(forward=[writer])  # the writer gets only plausible frames
    notifier = can.Notifier(bus, [counting], timeout=0.1)
    common.listening(name, spec)
    t0 = time.monotonic()
    try:
        stop.wait(args.duration)
    finally:
        receivers.drain(receivers.udp_socket_of(bus))
        notifier.stop()
        writer.stop()
        drops = receivers.kernel_drops(receivers.udp_socket_of(bus))
        bus.shutdown()
    summary = {
        "bus": name,
        "spec": spec.canonical(),
        "file": args.file,
        "seconds": round(time.monotonic() - t0, 3),
        "frames": counting.received,
        "refused": dict(counting.errors),
        "kernel_drops": drops,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        refused = ", ".join(f"{k} {v}" for k, v in sorted(counting.errors.items())) or "none"
        print(
            f"{args.file}: {counting.received} frames from {name} ({spec.canonical()}) in {summary['seconds']:g} s; "
            f"refused datagrams: {refused}; kernel drops: {drops if drops is not None else '?'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(common.run_main(main, sys.argv[1:]))
