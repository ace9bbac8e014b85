"""Bus specs (docs/legbus-transports.md "Bus specs"), the same grammar as the C++ parser
(legbus/transport/include/asv/legbus/bus_spec.hpp):

    inproc | udp | udp:GROUP:PORT[?ttl=0|1&arbiter[=PORT]] | socketcan:IFACE
"""

import ipaddress
import json
import os
import re
import socket
import subprocess
from dataclasses import dataclass

DEFAULT_GROUP = "239.255.65.86"
DEFAULT_PORT = 47300
ARBITER_PORT_OFFSET = 16
ACCEPTED = (
    "accepted: inproc, udp, udp:GROUP:PORT[?ttl=0|1&arbiter[=PORT]] (GROUP an IPv4 multicast address, "
    "PORT 1024..65535), socketcan:IFACE"
)


class SpecError(ValueError):
    pass


@dataclass(frozen=True)
class BusSpec:
    kind: str  # "inproc", "udp", "socketcan"
    group: str = DEFAULT_GROUP
    port: int = DEFAULT_PORT
    ttl: int = 0
    arbiter_port: int | None = None
    iface: str = ""

    def canonical(self):
        if self.kind == "inproc":
            return "inproc"
        if self.kind == "socketcan":
            return f"socketcan:{self.iface}"
        opts = []
        if self.ttl:
            opts.append(f"ttl={self.ttl}")
        if self.arbiter_port is not None:
            opts.append(f"arbiter={self.arbiter_port}")
        return f"udp:{self.group}:{self.port}" + ("?" + "&".join(opts) if opts else "")

    def python_can_kwargs(self):
        """Arguments of can.Bus(...) for this bus: python-can's udp_multicast on our group, port and
        ttl (never its defaults), or socketcan. python-can receives and sends on PORT: a frame it sends
        goes on the bus directly, not through the arbiter."""
        if self.kind == "udp":
            return {"interface": "udp_multicast", "channel": self.group, "port": self.port, "hop_limit": self.ttl}
        if self.kind == "socketcan":
            return {"interface": "socketcan", "channel": self.iface}
        raise SpecError(f'bus spec "inproc": the in-process bus exists only inside asv_sim; {ACCEPTED}')

    def cli_args(self):
        """The same as python-can's command-line bus arguments (-i, -c, --bus-kwargs)."""
        kw = self.python_can_kwargs()
        args = ["-i", kw["interface"], "-c", kw["channel"]]
        if self.kind == "udp":
            args += ["--bus-kwargs", f"port={self.port}", f"hop_limit={self.ttl}"]
        return args


def _fail(text, what):
    raise SpecError(f'bus spec "{text}": {what}; {ACCEPTED}')


def _port(text, s, what):
    if not re.fullmatch(r"\d{1,5}", s):
        _fail(text, f'{what} "{s}" is not a number 1024..65535')
    n = int(s)
    if not 1024 <= n <= 65535:
        _fail(text, f"{what} {s} is outside 1024..65535")
    return n


def parse(text):
    if not text:
        _fail(text, "empty")
    if any(c.isspace() or not c.isprintable() for c in text):
        _fail(text, "contains a space or control character")
    if text == "inproc":
        return BusSpec("inproc")
    if text.startswith("inproc"):
        _fail(text, "inproc takes no address or options")
    if text.startswith("socketcan"):
        if len(text) <= 10 or text[9] != ":":
            _fail(text, "socketcan needs an interface: socketcan:IFACE (vcan0, can0)")
        iface = text[10:]
        if len(iface) > 15:
            _fail(text, f'IFACE "{iface}" is longer than 15 characters')
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", iface):
            _fail(text, f"IFACE \"{iface}\" may hold only letters, digits, '_', '-' and '.'")
        return BusSpec("socketcan", iface=iface)
    if not text.startswith("udp"):
        _fail(text, f'unknown kind "{text.split(":")[0]}"')
    rest, _, query = text[3:].partition("?")
    if "?" in text and not query:
        _fail(text, "'?' without options")
    group, port = DEFAULT_GROUP, DEFAULT_PORT
    if rest:
        if rest[0] != ":":
            _fail(text, "udp is followed by ':GROUP:PORT' or nothing")
        g, colon, p = rest[1:].rpartition(":")
        if not colon or not g:
            _fail(text, "udp: needs both GROUP and PORT (udp:GROUP:PORT)")
        if ":" in g:
            _fail(text, f'GROUP "{g}": IPv6 groups are not supported')
        try:
            addr = ipaddress.IPv4Address(g)
        except ValueError:
            _fail(text, f'GROUP "{g}" is not a dotted IPv4 address')
        if not addr.is_multicast:
            _fail(text, f"GROUP {g} is not an IPv4 multicast address (224.0.0.0 .. 239.255.255.255)")
        if addr in ipaddress.IPv4Network("224.0.0.0/24"):
            _fail(text, f"GROUP {g} is in 224.0.0.0/24, reserved for routing protocols")
        group, port = g, _port(text, p, "PORT")
    if group == "239.74.163.2" or port == 43113:
        _fail(text, "python-can's default group 239.74.163.2 / port 43113 is refused (other programs use it)")
    if (group, port) == ("239.255.76.67", 7667):
        _fail(text, "that is LCM's default group and port")
    ttl, arbiter, seen = 0, None, set()
    for opt in query.split("&") if query else []:
        key, eq, value = opt.partition("=")
        if key in seen:
            _fail(text, f"option {key} given twice")
        seen.add(key)
        if key == "ttl":
            if value not in ("0", "1"):
                _fail(text, f"ttl={value}: accepted are ttl=0 (this host) and ttl=1")
            ttl = int(value)
        elif key == "arbiter":
            if not eq:
                if port > 65535 - ARBITER_PORT_OFFSET:
                    _fail(text, "PORT + 16 (the arbiter's default port) exceeds 65535")
                arbiter = port + ARBITER_PORT_OFFSET
            else:
                arbiter = _port(text, value, "arbiter PORT")
            if arbiter == port:
                _fail(text, "the arbiter's port must differ from the bus port")
        else:
            _fail(text, f'unknown option "{opt}" (options: ttl=0|1, arbiter[=PORT])')
    return BusSpec("udp", group=group, port=port, ttl=ttl, arbiter_port=arbiter)


def _link_kind(dev):
    """'veth', 'loopback', ... of a device in this namespace (`ip -d -j link show DEV`), '' if unknown."""
    try:
        out = subprocess.run(["ip", "-d", "-j", "link", "show", dev], capture_output=True, text=True, timeout=5)
        info = json.loads(out.stdout)[0]
    except (OSError, ValueError, IndexError, subprocess.TimeoutExpired):
        return ""
    if info.get("link_type") == "loopback":
        return "loopback"
    return (info.get("linkinfo") or {}).get("info_kind", "")


def _device_of(addr):
    try:
        out = subprocess.run(["ip", "-j", "-4", "addr", "show"], capture_output=True, text=True, timeout=5)
        for link in json.loads(out.stdout):
            for a in link.get("addr_info", []):
                if a.get("local") == addr:
                    return link.get("ifname", "")
    except (OSError, ValueError, subprocess.TimeoutExpired):
        pass
    return ""


def private_network_problem(spec):
    """'' when a udp bus may be used from this process, else why not -- the rules of the C++
    udp bus (udp_bus.cpp, private_network_problem): not on the host network (pid 1's network
    namespace), and the route to the group through loopback or a veth pair only."""
    where = f"udp bus {spec.canonical()}: "
    fix = "; run it inside the set's private network namespace (./asv up, ./asv can; docs/legbus-transports.md)"
    try:
        if os.stat("/proc/self/ns/net").st_ino == os.stat("/proc/1/ns/net").st_ino:
            return where + "refused on the host network (this process shares pid 1's network namespace)" + fix
    except OSError:
        pass  # pid 1's namespace is unreadable from an unprivileged user namespace: judge by the route
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.connect((spec.group, spec.arbiter_port or spec.port))
        src = s.getsockname()[0]
    except OSError as e:
        return (
            where + f"no route to the group ({e.strerror}): the namespace needs `ip route add 224.0.0.0/4 dev lo`" + fix
        )
    finally:
        s.close()
    if src == "0.0.0.0" or src.startswith("127."):
        return ""
    dev = _device_of(src)
    kind = _link_kind(dev) if dev else ""
    if kind in ("loopback", "veth"):
        return ""
    return (
        where + f"refused: the route to {spec.group} leaves through {dev or '?'} (source {src}"
        f"{', ' + kind if kind else ''}), a device that reaches other machines; accepted are loopback and veth routes"
        + fix
    )


def check_usable(spec):
    """SpecError for inproc, RuntimeError when a udp bus may not be opened here."""
    spec.python_can_kwargs()
    if spec.kind == "udp":
        problem = private_network_problem(spec)
        if problem:
            raise RuntimeError(problem)
