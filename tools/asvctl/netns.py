"""Private network namespaces for LCM (UDP multicast must never leave the machine's test sandbox).

Two modes, best first, and an opt-in:
  netns   root: a named namespace `ip netns add asv-ID` (joinable from another terminal through
          /run/netns/asv-ID) with lo up, multicast on, and the route 224.0.0.0/4 dev lo.
  userns  not root, where the kernel allows unprivileged user namespaces: a holder process
          `unshare -rn` (user + network namespace) that sleeps; its /proc/PID/ns/{user,net} are the
          set's namespaces.
  host    only when asked for (`./asv up --host-network`, docs/processes.md): the host network with
          ttl=0 in the LCM URL (datagrams stay on the host, but every LCM program of the machine
          hears the set). Never chosen by itself: without netns or userns choose_mode() fails.

Two boards (`./asv up --boards 2`): two named namespaces joined by a veth pair, addresses in a /30
of 10.x inside those namespaces only, the multicast route via the veth device, and ttl=1 in the URL
(one hop: from one namespace to the other, nowhere else). Needs root.

Every function here only touches namespaces whose names start with PREFIX.
"""

import ctypes
import os
import shutil
import subprocess
import time

from .errors import Failure

PREFIX = "asv-"
NETNS_DIR = "/run/netns"
MCAST_ROUTE = "224.0.0.0/4"
LCM_GROUP = "239.255.76.67:7667"
CLONE_NEWNET = 0x40000000
CLONE_NEWUSER = 0x10000000
VETH_A = "asvb0"  # device names inside the namespaces (each namespace has its own device table)
VETH_B = "asvb1"


# Every process of a set receives every datagram of the group: a 4 MiB socket receive buffer
# (instead of rmem_default, 208 KiB; the kernel doubles it for its bookkeeping and caps the request at
# net.core.rmem_max) rides out a process that is descheduled for a few hundred ms under a flood
# without the kernel dropping its LEG_COMMAND (2 MiB did not, once, in a 1,000,000-message hostile run
# on a loaded machine: docs/security.md).
RECV_BUF_SIZE = 4194304


def lcm_url(ttl=0):
    return f"udpm://{LCM_GROUP}?ttl={ttl}&recv_buf_size={RECV_BUF_SIZE}"


def _ip(*args, check=True):
    r = subprocess.run(["ip", *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise Failure(f"`ip {' '.join(args)}` failed: {r.stderr.strip() or r.returncode}")
    return r


def is_ours(name):
    return bool(name) and name.startswith(PREFIX) and "/" not in name


def path(name):
    return os.path.join(NETNS_DIR, name)


def exists(name):
    return os.path.exists(path(name))


def list_ours():
    try:
        return sorted(n for n in os.listdir(NETNS_DIR) if is_ours(n))
    except OSError:
        return []


def pids_in(name):
    """PIDs of processes inside the named namespace (`ip netns pids`)."""
    r = _ip("netns", "pids", name, check=False)
    if r.returncode != 0:
        return []
    return [int(x) for x in r.stdout.split() if x.isdigit()]


def is_empty(name):
    return not pids_in(name)


def can_netns():
    return os.geteuid() == 0 and shutil.which("ip") is not None


def can_userns():
    """Whether an unprivileged `unshare -rn` works here (tried once, with `ip` on PATH)."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return False
    try:
        r = subprocess.run(["unshare", "-rn", "true"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


NO_NAMESPACE = (
    "no private network namespace is possible here: not root (ip netns) and unprivileged user "
    "namespaces do not work (`unshare -rn true` failed); run as root, or allow user namespaces "
    "(sysctl kernel.unprivileged_userns_clone=1 / user.max_user_namespaces > 0), or opt in to the "
    "host network with ttl=0: ./asv up --host-network (docs/processes.md)"
)


def choose_mode(host_network=False):
    """'netns' (root), 'userns' (unprivileged user namespaces), or 'host' when host_network is True
    (the explicit opt-in); Failure when no private namespace is possible and host_network is False.

    ASV_NETNS_MODE=netns|userns forces one of the private modes (for tests of the userns path)."""
    if host_network:
        return "host"
    forced = os.environ.get("ASV_NETNS_MODE")
    if forced in ("netns", "userns"):
        return forced
    if forced:
        raise Failure(f"ASV_NETNS_MODE={forced!r}: accepted are netns and userns (the host network: --host-network)")
    if can_netns():
        return "netns"
    if can_userns():
        return "userns"
    raise Failure(NO_NAMESPACE)


def describe_mode(mode, namespace=None, holder_pid=None):
    if mode == "netns":
        return f"network namespace {namespace} (ip netns; join with `ip netns exec {namespace} ...`)"
    if mode == "userns":
        return f"unprivileged user+network namespace held by pid {holder_pid} (unshare -rn; not root)"
    return "HOST network with ttl=0 (--host-network: every LCM program on this machine hears the set)"


# ------------------------------------------------------------------------------------ named (root)


def _setup_lo(name):
    _ip("-n", name, "link", "set", "lo", "up")
    _ip("-n", name, "link", "set", "lo", "multicast", "on")


def create(name):
    """A named namespace with lo up, multicast on and the multicast route via lo."""
    if not is_ours(name):
        raise Failure(f"refusing to create namespace {name!r}: not named {PREFIX}*")
    if exists(name):
        raise Failure(f"network namespace {name} already exists")
    _ip("netns", "add", name)
    try:
        _setup_lo(name)
        _ip("-n", name, "route", "add", MCAST_ROUTE, "dev", "lo")
    except Exception:
        delete(name)
        raise
    return name


def delete(name, wait=2.0):
    """Delete one of our named namespaces (no-op when it does not exist). Returns True if gone."""
    if not is_ours(name):
        return False
    if not exists(name):
        return True
    _ip("netns", "delete", name, check=False)
    deadline = time.monotonic() + wait
    while exists(name) and time.monotonic() < deadline:
        time.sleep(0.05)
    return not exists(name)


def create_pair(name_a, name_b, subnet=None):
    """Two namespaces joined by a veth pair (VETH_A in name_a, VETH_B in name_b).

    Addresses 10.S1.S2.1/30 and .2/30 (S from `subnet`, an int, or derived from the names),
    multicast route 224.0.0.0/4 via the veth device in both; lo up for the local unicast.
    Returns (addr_a, addr_b). The caller uses lcm_url(ttl=1)."""
    if subnet is None:
        subnet = sum(ord(c) * (i + 1) for i, c in enumerate(name_a + name_b))
    s1, s2 = 200 + (subnet // 64) % 50, (subnet % 64) * 4
    addr_a, addr_b = f"10.{s1}.{s2 // 256}.{s2 % 256 + 1}", f"10.{s1}.{s2 // 256}.{s2 % 256 + 2}"
    for n in (name_a, name_b):
        if not is_ours(n):
            raise Failure(f"refusing to create namespace {n!r}: not named {PREFIX}*")
        if exists(n):
            raise Failure(f"network namespace {n} already exists")
    made = []
    try:
        for n in (name_a, name_b):
            _ip("netns", "add", n)
            made.append(n)
            _setup_lo(n)
        # created directly inside name_a, its peer directly inside name_b: nothing in the host's table
        _ip("-n", name_a, "link", "add", VETH_A, "type", "veth", "peer", "name", VETH_B, "netns", name_b)
        for n, dev, addr in ((name_a, VETH_A, addr_a), (name_b, VETH_B, addr_b)):
            _ip("-n", n, "addr", "add", addr + "/30", "dev", dev)
            _ip("-n", n, "link", "set", dev, "multicast", "on")
            _ip("-n", n, "link", "set", dev, "up")
            _ip("-n", n, "route", "add", MCAST_ROUTE, "dev", dev)
    except Exception:
        for n in made:
            delete(n)
        raise
    return addr_a, addr_b


# --------------------------------------------------------------------------- unprivileged (userns)


class Holder:
    """`unshare -rn` holder process: its namespaces are the set's; terminate() ends them."""

    def __init__(self):
        script = (
            "ip link set lo up && ip link set lo multicast on && "
            f"ip route add {MCAST_ROUTE} dev lo && echo ready && exec sleep 2147483647"
        )
        kw = {"start_new_session": True}
        try:
            self.proc = subprocess.Popen(
                ["unshare", "-rn", "sh", "-c", script],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                **kw,
            )
        except OSError as e:
            raise Failure(f"cannot start unshare: {e}") from None
        line = self.proc.stdout.readline()
        if line.strip() != b"ready":
            err = self.proc.stderr.read().decode(errors="replace").strip() if self.proc.poll() is not None else ""
            self.terminate()
            raise Failure("could not set up an unprivileged network namespace" + (f": {err}" if err else ""))
        self.pid = self.proc.pid

    def terminate(self):
        if self.proc.poll() is None:
            try:
                self.proc.kill()
            except ProcessLookupError:
                pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass


# ------------------------------------------------------------------------------------------- setns

_libc = None


def _setns(fd, nstype):
    global _libc
    if _libc is None:
        _libc = ctypes.CDLL(None, use_errno=True)
    if _libc.setns(fd, nstype) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e))


def join_path(ns_path, nstype=CLONE_NEWNET):
    fd = os.open(ns_path, os.O_RDONLY | os.O_CLOEXEC)
    try:
        _setns(fd, nstype)
    finally:
        os.close(fd)


def join_named(name):
    try:
        join_path(path(name), CLONE_NEWNET)
    except OSError as e:
        raise Failure(
            f"cannot join network namespace {name}: {e.strerror}"
            + (" (joining a named namespace needs root)" if e.errno == 1 else "")
        ) from None


def join_holder(pid):
    """Join the user and network namespace of a holder process (userns mode)."""
    try:
        user = f"/proc/{pid}/ns/user"
        if os.stat(user).st_ino != os.stat("/proc/self/ns/user").st_ino:
            join_path(user, CLONE_NEWUSER)
        join_path(f"/proc/{pid}/ns/net", CLONE_NEWNET)
    except OSError as e:
        raise Failure(f"cannot join the namespace of holder pid {pid}: {e.strerror}") from None
