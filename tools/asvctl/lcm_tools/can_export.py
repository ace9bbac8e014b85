"""The leg bus's frames of an LCM log (channel CAN_FRAME, docs/legbus.md "The frame log") as a python-can log file:
.blf, .asc, .log (candump's format) or .csv, written by python-can's own writers (can.Logger picks the writer by
the suffix: BLFWriter, ASCWriter, CanutilsLogWriter, CSVWriter). Timestamps are the log's (the frames' delivery
times: wall clock in a set, simulated time in asv_sim), the channel is the bus's name (shared, leg1 .. leg6).
Run with the venv's python (`./asv log export LOG FILE`)."""

import bisect
import os
import statistics

CHANNEL = "CAN_FRAME"
SUFFIXES = (".blf", ".asc", ".log", ".csv")


class ExportError(Exception):
    """A log that cannot be exported: the message names the file and what is wrong."""


def read_frames(log_path):
    """Every CAN_FRAME message of the log as (utime, can_frame_t), in the log's order."""
    import asv
    import lcm

    if not os.path.isfile(log_path):
        raise ExportError(f"log not found: {log_path}")
    try:
        log = lcm.EventLog(log_path, "r")
    except OSError as e:
        raise ExportError(f"{log_path}: not an LCM event log ({e})") from None
    out = []
    try:
        for ev in log:
            if ev.channel != CHANNEL:
                continue
            try:
                f = asv.can_frame_t.decode(ev.data)
            except ValueError as e:
                raise ExportError(f"{log_path}: event {ev.eventnum} on {CHANNEL} is not a can_frame_t ({e})") from None
            out.append((f.utime, f))
    finally:
        log.close()
    return out


def bus_name(f):
    b = bytes((x & 0xFF) for x in f.bus)
    return b.split(b"\0", 1)[0].decode("utf-8", "replace") or "bus"


def to_message(f):
    """The python-can message of one can_frame_t (timestamp in s, channel = the bus's name)."""
    import can

    dlc = max(0, min(8, f.dlc))
    return can.Message(
        timestamp=f.utime * 1e-6,
        arbitration_id=f.id,
        is_extended_id=bool(f.extended),
        is_remote_frame=bool(f.remote),
        dlc=dlc,
        data=b"" if f.remote else bytes((x & 0xFF) for x in f.data[:dlc]),
        channel=bus_name(f),
        check=True,
    )


def export(log_path, out_path, frames=None):
    """Writes the log's frames to out_path (its suffix picks the format), in time order. Returns
    {bus name: frames}. ExportError for a missing or unreadable log, a log without CAN_FRAME messages or an
    unsupported suffix. `frames`: read_frames(log_path) if the caller has it already."""
    import can

    suffix = os.path.splitext(out_path)[1].lower()
    if suffix not in SUFFIXES:
        raise ExportError(f"{out_path}: the suffix {suffix or '(none)'} is not one of {', '.join(SUFFIXES)}")
    frames = list(read_frames(log_path) if frames is None else frames)
    if not frames:
        raise ExportError(
            f"{log_path}: no {CHANNEL} messages: the log has no leg-bus frames (record it with the leg bus on: "
            "./asv sim SCENARIO --leg-bus --log F, or ./asv up --leg-bus --log F)"
        )
    frames.sort(key=lambda uf: uf[0])  # stable: frames of one bus keep their delivery order
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    counts = {}
    with can.Logger(out_path) as writer:
        for _, f in frames:
            m = to_message(f)
            writer.on_message_received(m)
            counts[m.channel] = counts.get(m.channel, 0) + 1
    return counts


def excerpt(log_path, dbc_path, skip_s=1.0, frames=None):
    """Text lines decoding the frames of two stretches of the log (by cantools with the DBC; NMT with its command,
    SYNC, heartbeats with their NMT state and EMCY named by their CANopen service): the power-up (every frame up to
    the first tick's feedback: boot-up heartbeats, the controllers' NMT start, the first setpoints) and one whole
    tick after `skip_s` seconds, one in which the load frames go out if there is one within the next second. A tick is the SYNC period around its SYNC: its setpoints come before it, its feedback after it."""
    import cantools

    from ..can_tools import dump

    db = cantools.database.load_file(dbc_path, strict=True)
    frames = list(read_frames(log_path) if frames is None else frames)
    if not frames:
        raise ExportError(f"{log_path}: no {CHANNEL} messages")
    frames.sort(key=lambda uf: uf[0])
    times = [u * 1e-6 for u, _ in frames]
    sync_frames = [(u * 1e-6, bus_name(f)) for u, f in frames if f.id == 0x080 and not f.extended]
    syncs = [t for t, b in sync_frames if sync_frames and b == sync_frames[0][1]]  # one bus's (per-leg: six)
    if len(syncs) < 2:
        raise ExportError(f"{log_path}: fewer than two SYNC frames: no whole tick to show")
    period = statistics.median(b - a for a, b in zip(syncs, syncs[1:]))

    def window(lo, hi):  # only the frames shown become python-can messages
        return [to_message(f) for _, f in frames[bisect.bisect_left(times, lo) : bisect.bisect_left(times, hi)]]

    def rich(ms):  # a tick with load frames (every 0.1 s)
        return any(0x281 <= m.arbitration_id <= 0x286 for m in ms)

    later = [s for s in syncs if s - times[0] >= skip_s] or syncs[-1:]
    tick = next(
        (s for s in later[: int(round(1.0 / period))] if rich(window(s - period / 2, s + period / 2))), later[0]
    )
    parts = [
        ("power-up and the first tick", times[0], syncs[0] + period / 2),
        (f"one tick while walking (SYNC at {tick:.6f} s)", tick - period / 2, tick + period / 2),
    ]
    lines = [
        f"# the leg bus in {os.path.basename(log_path)}, decoded with {os.path.basename(dbc_path)} "
        f"(SYNC period {period * 1e3:.3g} ms)",
        "#    TIME[s] BUS ID [DLC] DATA                     NAME (CANopen service) signal=value ...",
    ]
    for title, lo, hi in parts:
        lines.append(f"## {title}: frames delivered in [{lo:.6f}, {hi:.6f}) s")
        for m in window(lo, hi):
            name, signals = dump.describe(db, m)
            service = _service_name(m)
            if service and service != name:
                name = f"{name} ({service})" if name else service
            lines.append(dump.line(m.timestamp, m.channel, m, name, signals))
    return lines


def _service_name(m):
    """NMT with its command, SYNC, heartbeat with its state, EMCY: what CiA 301 calls the frame."""
    from ..can_tools import frames as names

    base = names.canopen_name(m.arbitration_id, m.is_extended_id)
    if m.arbitration_id == 0x000 and len(m.data) == 2:
        cmd = {0x01: "start", 0x02: "stop", 0x80: "enter pre-operational", 0x81: "reset node", 0x82: "reset comm"}
        what = cmd.get(m.data[0], f"command 0x{m.data[0]:02X}")
        node = "all nodes" if m.data[1] == 0 else f"node {m.data[1]}"
        return f"NMT {what} {node}" + (" = ESTOP" if m.data[0] == 0x02 and m.data[1] == 0 else "")
    if base.startswith("heartbeat") and len(m.data) == 1:
        states = {0x00: "boot-up", 0x04: "stopped", 0x05: "operational", 0x7F: "pre-operational"}
        return f"{base}: {states.get(m.data[0], hex(m.data[0]))}"
    return base
