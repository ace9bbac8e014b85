"""The leg bus's frames of an LCM log (channel CAN_FRAME, docs/legbus.md "The frame log") as a python-can log file:
.blf, .asc, .log (candump's format) or .csv, written by python-can's own writers (can.Logger picks the writer by
the suffix: BLFWriter, ASCWriter, CanutilsLogWriter, CSVWriter). Timestamps are the log's (the frames' delivery
times: wall clock in a set, simulated time in asv_sim), the channel is the bus's name (shared, leg1 .. leg6).
Run with the venv's python (`./asv log export LOG FILE`)."""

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


def export(log_path, out_path):
    """Writes the log's frames to out_path (its suffix picks the format), in time order. Returns
    {bus name: frames}. ExportError for a missing or unreadable log, a log without CAN_FRAME messages or an
    unsupported suffix."""
    import can

    suffix = os.path.splitext(out_path)[1].lower()
    if suffix not in SUFFIXES:
        raise ExportError(f"{out_path}: the suffix {suffix or '(none)'} is not one of {', '.join(SUFFIXES)}")
    frames = read_frames(log_path)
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


def excerpt(log_path, dbc_path, ticks=1, skip_s=1.0):
    """Text lines decoding every frame of `ticks` whole ticks of the log (by cantools with the DBC; NMT, SYNC,
    heartbeats and EMCY named by their CANopen service): the first tick whose SYNC comes after
    `skip_s` seconds of the log: the SYNC period centred on that SYNC (its setpoints come before it, its feedback
    and the tick's heartbeats and load frames around it)."""
    import cantools

    from ..can_tools import dump

    db = cantools.database.load_file(dbc_path, strict=True)
    frames = read_frames(log_path)
    if not frames:
        raise ExportError(f"{log_path}: no {CHANNEL} messages")
    frames.sort(key=lambda uf: uf[0])
    t0 = frames[0][0]
    msgs = [to_message(f) for _, f in frames]
    # a tick is the SYNC period around one SYNC: its setpoints come before it, its feedback after it
    sync_frames = [m for m in msgs if m.arbitration_id == 0x080 and not m.is_extended_id]
    syncs = [m.timestamp for m in sync_frames if m.channel == sync_frames[0].channel]  # one bus's (per-leg: six)
    if len(syncs) < 2:
        raise ExportError(f"{log_path}: fewer than two SYNC frames: no whole tick to show")
    period = statistics.median(b - a for a, b in zip(syncs, syncs[1:]))
    start_sync = next((s for s in syncs if s - t0 * 1e-6 >= skip_s), syncs[0])
    lo, hi = start_sync - period / 2, start_sync - period / 2 + ticks * period
    lines = [
        f"# {ticks} tick(s) of the leg bus from {os.path.basename(log_path)}: frames delivered in "
        f"[{lo:.6f}, {hi:.6f}) s (SYNC period {period * 1e3:.3g} ms), decoded with {os.path.basename(dbc_path)}",
        "#    TIME[s] BUS ID [DLC] DATA                     NAME signal=value ...",
    ]
    for m in msgs:
        if lo <= m.timestamp < hi:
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
