"""Receivers that survive stray datagrams (docs/legbus-transports.md "Tools").

python-can's udp_multicast bus raises CanOperationError for every datagram it cannot unpack, and a
can.Notifier thread ends at the first exception that no listener's on_error() takes. Every tool
here adds a Counting listener, which takes them all and counts them by reason.
"""

import os
import select
import socket
import struct
import threading
import time

import can
from can.interfaces.udp_multicast.utils import unpack_message

SO_TIMESTAMPNS = 35  # Linux (python-can uses the same number)
MAX_DATAGRAM = 4096  # python-can's receive buffer


def reason_of(exc):
    """Our name of why python-can refused a datagram (the reasons of the C++ receiver where they
    coincide: malformed, not_a_map, bad_key, bad_type, bad_value), from the exception's cause."""
    cause = exc.__cause__ if exc.__cause__ is not None else exc
    mod = type(cause).__module__ or ""
    if mod.startswith("msgpack") or isinstance(cause, UnicodeDecodeError):
        return "malformed"
    text = str(cause)
    if isinstance(cause, AttributeError) and "update" in text:
        return "not_a_map"  # python-can's bus does as_dict.update(timestamp=...) on what it unpacked
    if isinstance(cause, TypeError):
        if "must be a mapping" in text:
            return "not_a_map"
        if "unexpected keyword" in text or "keywords must be strings" in text:
            return "bad_key"
        return "bad_type"
    if isinstance(cause, ValueError):
        if "map key" in text:
            return "bad_key"
        if "DLC" in text or "ID" in text or "frame" in text or "timestamp" in text:
            return "bad_value"
        return "malformed"
    return type(cause).__name__


def plausible(msg):
    """Whether a message python-can took has the field types python-can itself writes. Its check
    passes some by truthiness (is_extended_id "true", arbitration_id 1.5), which would break the
    formatting of loggers and displays: such messages are refused here as bad_type."""
    return (
        type(msg.arbitration_id) is int
        and type(msg.dlc) is int
        and isinstance(msg.data, (bytes, bytearray))
        and all(
            type(getattr(msg, f)) is bool
            for f in ("is_extended_id", "is_remote_frame", "is_error_frame", "is_fd", "bitrate_switch")
        )
        and type(msg.error_state_indicator) is bool
        and isinstance(msg.timestamp, float)
        and (msg.channel is None or type(msg.channel) in (str, int))
    )


class Counting(can.Listener):
    """Counts frames and refused datagrams (on_error takes every exception, so the Notifier lives on);
    passes the plausible() messages on to `forward` (listeners) and `on_message` (a callable)."""

    def __init__(self, on_message=None, forward=()):
        self.lock = threading.Lock()
        self.received = 0
        self.errors = {}
        self.on_message = on_message
        self.forward = list(forward)

    def on_message_received(self, msg):
        if not plausible(msg):
            with self.lock:
                self.errors["bad_type"] = self.errors.get("bad_type", 0) + 1
            return
        with self.lock:
            self.received += 1
        for listener in self.forward:
            listener.on_message_received(msg)
        if self.on_message is not None:
            self.on_message(msg)

    def on_error(self, exc):
        r = reason_of(exc)
        with self.lock:
            self.errors[r] = self.errors.get(r, 0) + 1

    @property
    def error_total(self):
        with self.lock:
            return sum(self.errors.values())


def udp_socket_of(bus):
    """The socket of a python-can udp_multicast bus (python-can keeps it in a private attribute)."""
    mc = getattr(bus, "_multicast", None)
    return getattr(mc, "_socket", None)


def _proc_udp(sock):
    """The columns of /proc/net/udp for this socket (by inode, in this network namespace), or None."""
    if sock is None:
        return None
    inode = os.fstat(sock.fileno()).st_ino
    try:
        with open("/proc/net/udp") as f:
            next(f)
            for line in f:
                cols = line.split()
                if len(cols) >= 13 and cols[9] == str(inode):
                    return cols
    except OSError:
        return None
    return None


def kernel_drops(sock):
    """Datagrams the kernel dropped for this UDP socket on a full receive buffer (the `drops` column
    of /proc/net/udp); None when not found."""
    cols = _proc_udp(sock)
    return int(cols[12]) if cols else None


def queued_bytes(sock):
    """Bytes waiting in the socket's receive queue (rx_queue of /proc/net/udp); 0 when unknown."""
    cols = _proc_udp(sock)
    return int(cols[4].split(":")[1], 16) if cols else 0


def drain(sock, limit=5.0):
    """Waits (at most `limit` s) until the receiver has taken what waits in the socket, so that a
    tool stopped by a signal reports every datagram that reached it: taken, refused or dropped."""
    deadline = time.monotonic() + limit
    while queued_bytes(sock) > 0 and time.monotonic() < deadline:
        time.sleep(0.05)


def set_receive_buffer(sock, size=2 * 1024 * 1024):
    """A larger receive buffer (SO_RCVBUFFORCE as root, else SO_RCVBUF capped at rmem_max)."""
    if sock is None:
        return
    try:
        sock.setsockopt(socket.SOL_SOCKET, 33, size)  # SO_RCVBUFFORCE
    except OSError:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)


class RawReceiver:
    """A udp bus read datagram by datagram, parsed with python-can's own unpack_message(check=True),
    keeping what python-can's bus replaces: the sender's timestamp (the frame's release, which the
    arbiter preserves), beside the kernel's receive time. For the latencies of `./asv can load`."""

    def __init__(self, spec, receive_buffer=4 * 1024 * 1024):
        self.spec = spec
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        set_receive_buffer(s, receive_buffer)
        s.bind((spec.group, spec.port))  # bound to the group: datagrams of other groups stay out
        mreq = socket.inet_aton(spec.group) + struct.pack("=I", socket.INADDR_ANY)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        s.setblocking(False)
        self.sock = s
        self.received = 0
        self.errors = {}

    def fileno(self):
        return self.sock.fileno()

    def read_all(self):
        """[(message with the sender's timestamp, receive time)] of what is waiting."""
        out = []
        while True:
            try:
                data, anc, flags, _ = self.sock.recvmsg(MAX_DATAGRAM + 1, socket.CMSG_SPACE(16))
            except BlockingIOError:
                return out
            rx = time.time()
            for level, kind, cdata in anc:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(cdata) >= 16:
                    sec, nsec = struct.unpack("@ll", cdata[:16])
                    rx = sec + nsec * 1e-9
            if len(data) > MAX_DATAGRAM:
                self.errors["oversize"] = self.errors.get("oversize", 0) + 1
                continue
            try:
                msg = unpack_message(data, check=True)
            except Exception as e:  # noqa: BLE001 -- every refusal is counted, none ends the tool
                wrapped = can.CanOperationError("could not unpack received message")
                wrapped.__cause__ = e
                r = reason_of(wrapped)
                self.errors[r] = self.errors.get(r, 0) + 1
                continue
            if not plausible(msg):
                self.errors["bad_type"] = self.errors.get("bad_type", 0) + 1
                continue
            self.received += 1
            out.append((msg, rx))

    def kernel_drops(self):
        return kernel_drops(self.sock)

    def drain(self, limit=5.0):
        """Reads until nothing waits (at most `limit` s); returns what it read, as read_all()."""
        out, deadline = [], time.monotonic() + limit
        while time.monotonic() < deadline:
            got = self.read_all()
            if not got and queued_bytes(self.sock) == 0:
                break
            out += got
        return out

    def close(self):
        self.sock.close()


def wait_any(receivers, timeout):
    """The receivers with something to read within `timeout` s."""
    if not receivers:
        time.sleep(timeout)
        return []
    ready, _, _ = select.select(receivers, [], [], max(0.0, timeout))
    return ready
