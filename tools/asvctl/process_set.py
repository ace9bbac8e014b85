"""The processes of a set (docs/processes.md): their command lines, spawning, restarting a dead leg
with back-off, and stopping. Used by ./asv up (commands/up.py) and bench/process_set.py.

Every child is started as the leader of its own process group (so that a signal reaches whatever it
starts in turn), optionally inside another network namespace (--boards 2: the legs' board), with its
output in a log file. Stopping goes through procstat (the one way to stop a process group, the one
liveness check). Nothing here speaks LCM: the launcher's LCM monitor is lcm_tools/monitor_client.py.
"""

import contextlib
import os
import re
import shutil
import signal
import subprocess
import time

from . import netns, procstat
from .errors import Failure, UsageError

LEGS = [f"leg{i}" for i in range(1, 7)]
BINARIES = ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle")
DISPLAY_BINARY = "asv_display"
# the leg bus (docs/legbus.md "In the process set"): one arbiter per udp bus, the timing model's check
LEG_BUS_BINARIES = ("asv_can_arbiter", "asv_legbus_timing")
STOP_WAIT = 5.0  # seconds for SIGTERM before SIGKILL
RESTART_BACKOFF = 0.2  # first restart delay [s]; doubled for each further try of a leg
# A process that ran this long before it died was not crash-looping: its restart count (and so its
# back-off) starts afresh, as Kubernetes' CrashLoopBackOff and systemd's start limit interval do.
# --restart-tries counts restarts in a row (docs/fault_tolerance.md).
RESTART_STABLE_S = 10.0

# SCHED_FIFO priorities of a realtime set: the control loop (supervisor and legs) above the
# observers (recorder, vehicle, terrain, display), so that logging and rendering never delay a leg
RT_PRIORITY_CONTROL = 20
RT_PRIORITY_OTHER = 10


def is_control(name, leg_bus=False, terrain=False):
    """Whether `name` is on the control path: the supervisor and the leg controllers; with the leg bus
    on also the vehicle (its actuator boards answer every setpoint) and the buses' arbiters (they
    carry every frame and send SYNC); on a terrain also the vehicle (the legs touch down by its
    GROUND_CONTACT, docs/terrain.md)."""
    if name is None:
        return False
    if name == "supervisor" or name.startswith("leg"):
        return True
    if terrain and name == "vehicle":
        return True
    return leg_bus and (name == "vehicle" or name.startswith("arbiter"))


def rt_prefix(name, enabled, leg_bus=False, terrain=False):
    """`chrt -f N` for a realtime set run as root (enabled), else []: SCHED_FIFO for every process,
    the control processes (is_control) at RT_PRIORITY_CONTROL, the others at RT_PRIORITY_OTHER.
    On 2 cores with nine processes the ordinary scheduler wakes a process milliseconds late under
    load; with SCHED_FIFO the 1 kHz late share fell from ~33 % to ~1 % (docs/benchmarks.md)."""
    if not enabled:
        return []
    chrt = shutil.which("chrt")
    if not chrt:
        return []
    return [chrt, "-f", str(RT_PRIORITY_CONTROL if is_control(name, leg_bus, terrain) else RT_PRIORITY_OTHER)]


def set_commands(bin_dir, url, *, terrain=(), recorder=(), legs=(), vehicle=None, display=None, supervisor=()):
    """The command lines of a set, in start order: [(name, cmd)] for terrain, recorder, leg1..6,
    the vehicle and the display (when their extra arguments are given, None: not started) and the
    supervisor last (it waits for the others' heartbeats). `legs` are the extra arguments of every leg."""
    url_args = ["--lcm-url", url]
    out = [
        ("terrain", [os.path.join(bin_dir, "asv_terrain_model"), *url_args, *terrain]),
        ("recorder", [os.path.join(bin_dir, "asv_recorder"), *url_args, *recorder]),
    ]
    out += [(f"leg{i}", leg_command(bin_dir, url, i, legs)) for i in range(1, 7)]
    if vehicle is not None:
        out.append(("vehicle", [os.path.join(bin_dir, "asv_vehicle"), *url_args, *vehicle]))
    if display is not None:
        out.append(("display", [os.path.join(bin_dir, DISPLAY_BINARY), *url_args, *display]))
    out.append(("supervisor", [os.path.join(bin_dir, "asv_supervisor"), *url_args, *supervisor]))
    return [(n, [str(c) for c in cmd]) for n, cmd in out]


def leg_command(bin_dir, url, leg, extra=()):
    return [os.path.join(bin_dir, "asv_leg_controller"), "--leg", str(leg), "--lcm-url", url, *map(str, extra)]


# ------------------------------------------------------------------------------------ the leg bus

TOPOLOGIES = ("shared", "per-leg")
BITRATES = ("500k", "1M")
ARBITER_PORT_OFFSET = 16  # a udp bus's arbiter input: PORT + 16 (docs/legbus-transports.md)
MIRROR_PORT_OFFSET = 32  # --boards 2: the main board's copy of bus PORT on PORT + 32, ttl 1


class LegBuses:
    """The leg buses of a set (docs/legbus.md "In the process set"), planned as the C++ programs plan
    them from the same three options (legbus/transport/include/asv/legbus/leg_bus_plan.hpp): one bus
    (shared) or six (per-leg: PORT + n - 1, ARBITER + n - 1; socketcan vcan0 .. vcan5).

    A udp bus always has an arbiter (asv_can_arbiter, one per bus: CAN timing and the SYNC). With
    two boards the buses stay on the legs' board at ttl 0; each arbiter mirrors its frames at ttl 1
    to MIRROR = PORT + 32 for the main board, whose nodes (the supervisor's ESTOP) send at ttl 1 to
    the arbiter's input: the main board's view is udp:GROUP:MIRROR?ttl=1&arbiter=ARBITER.
    UsageError for a spec, topology or bitrate that is refused, with what is accepted."""

    def __init__(self, spec_text, topology="shared", bitrate="1M", boards=1):
        from .can_tools import spec as specs

        if topology not in TOPOLOGIES:
            raise UsageError(f"--leg-bus-topology {topology}: accepted are {', '.join(TOPOLOGIES)}")
        if bitrate not in BITRATES:
            raise UsageError(f"--leg-bus-bitrate {bitrate}: accepted are {', '.join(BITRATES)}")
        try:
            first = specs.parse(spec_text)
            if first.kind == "inproc":
                raise UsageError(
                    f"--leg-bus {spec_text}: inproc is the simulator's in-process bus (./asv sim --leg-bus); "
                    "the process set takes udp (default: udp with an arbiter per bus) or socketcan:IFACE"
                )
            if first.kind == "udp" and first.arbiter_port is None:
                first = specs.parse(first.canonical() + ("&" if first.ttl else "?") + "arbiter")
        except specs.SpecError as e:
            raise UsageError(f"--leg-bus: {e}") from None
        if first.kind == "socketcan":
            # a SocketCAN bus arbitrates by itself; asv_can_arbiter is then only its SYNC node (docs/legbus.md
            # "In the process set"). An interface lives in one network namespace: two boards cannot share it here.
            if boards == 2:
                raise UsageError(
                    f"--leg-bus {spec_text}: with --boards 2 the main board reaches the bus through the udp arbiter's "
                    "mirror; a SocketCAN interface lives in one namespace: use --leg-bus udp or --boards 1"
                )
            why = socketcan_missing()
            if why:
                raise UsageError(f"--leg-bus {spec_text}: this kernel has no SocketCAN ({why}): use --leg-bus udp")
        self.topology, self.bitrate, self.boards, self.first = topology, bitrate, boards, first
        n = 1 if topology == "shared" else 6
        self.names = ["shared"] if n == 1 else [f"leg{i}" for i in range(1, 7)]
        self.legs = [list(range(1, 7))] if n == 1 else [[i] for i in range(1, 7)]
        self.mirror_first = None
        if first.kind == "udp":
            ports = {"PORT": first.port, "arbiter PORT": first.arbiter_port}
            if boards == 2:
                ports["mirror PORT (PORT + 32)"] = first.port + MIRROR_PORT_OFFSET
            used = {}
            for what, p in ports.items():
                if p + n - 1 > 65535:
                    raise UsageError(f"--leg-bus {spec_text}: {what} {p} + {n - 1} exceeds 65535; give a lower PORT")
                for q in range(p, p + n):
                    if q in used:
                        raise UsageError(
                            f"--leg-bus {spec_text}: port {q} would be both {used[q]} and {what} "
                            f"({n} bus(es)); give another arbiter PORT"
                        )
                    used[q] = what
            if boards == 2:
                self.mirror_first = specs.BusSpec(
                    "udp",
                    group=first.group,
                    port=first.port + MIRROR_PORT_OFFSET,
                    ttl=1,
                    arbiter_port=first.arbiter_port,
                )
        if n == 1:
            self.specs = [first]
            self.mirrors = [self.mirror_first] if self.mirror_first else None
        else:
            self.specs = [self._nth(first, i) for i in range(n)]
            self.mirrors = [self._nth(self.mirror_first, i) for i in range(n)] if self.mirror_first else None

    @staticmethod
    def _nth(first, i):
        from dataclasses import replace

        if first.kind == "udp":
            return replace(first, port=first.port + i, arbiter_port=first.arbiter_port + i)
        if first.kind == "socketcan":
            head = first.iface.rstrip("0123456789")
            tail = first.iface[len(head) :]
            base = int(tail) if tail else 1
            return replace(first, iface=f"{head}{base + i}")
        return first

    @property
    def arbitrated(self):
        return self.first.kind == "udp"

    def options(self, main_board=False):
        """The three options of every program on the bus; main_board: the main board's view (--boards 2)."""
        first = self.mirror_first if (main_board and self.mirror_first) else self.first
        return ["--leg-bus", first.canonical(), "--leg-bus-topology", self.topology, "--leg-bus-bitrate", self.bitrate]

    def canonical(self):
        """{NAME: SPEC} of the buses on the legs' board (the only board with --boards 1)."""
        return {name: s.canonical() for name, s in zip(self.names, self.specs)}

    def record(self):
        """{NAME: SPEC} as the tools reach the buses from the set's main namespace (the run file's
        "leg_buses"): the buses themselves, or with --boards 2 their mirrors."""
        specs_ = self.mirrors if self.mirrors else self.specs
        return {name: s.canonical() for name, s in zip(self.names, specs_)}

    def arbiter_commands(self, bin_dir, lockstep, sync_wait_ms, rate):
        """[(name, cmd)] of the arbiters: "arbiter" (shared) or "arbiter1" .. "arbiter6"; each the SYNC
        producer of its bus (lockstep: --sync-wait-ms; realtime: at half the tick of `rate` Hz); on a SocketCAN
        bus only that (the bus arbitrates)."""
        out = []  # on a SocketCAN bus the same program is only the SYNC node (the bus arbitrates)
        for i, (name, spec, legs) in enumerate(zip(self.names, self.specs, self.legs)):
            cmd = [os.path.join(bin_dir, "asv_can_arbiter"), "--bus", spec.canonical()]
            cmd += ["--bitrate", self.bitrate] if self.arbitrated else []
            cmd += ["--sync", "lockstep" if lockstep else "realtime", "--sync-legs", ",".join(map(str, legs))]
            cmd += ["--sync-wait-ms", f"{sync_wait_ms:g}"] if lockstep else ["--tick-rate", f"{rate:g}"]
            if self.mirrors:
                cmd += ["--mirror", self.mirrors[i].canonical()]
            out.append(("arbiter" if name == "shared" else f"arbiter{name[3:]}", [str(c) for c in cmd]))
        return out


def socketcan_missing():
    """Why this kernel cannot open a raw SocketCAN socket (no AF_CAN, no can-raw), or "" when it can."""
    import socket

    if not hasattr(socket, "AF_CAN"):
        return "this Python has no socket.AF_CAN"
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as e:
        return f"socket(AF_CAN, SOCK_RAW, CAN_RAW): {e.strerror or e}"
    return ""


def timing_check(bin_dir, topology, bitrate, rate, env=None):
    """The timing model's verdict on the configuration (asv_legbus_timing, the table asv_sim prints):
    None when accepted, else the refusal with the figures (the table and the reasons)."""
    exe = os.path.join(bin_dir, "asv_legbus_timing")
    cmd = [exe, "--topology", topology, "--bitrate", bitrate, "--rate", repr(float(rate))]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=30)
    if r.returncode == 0:
        return None
    if r.returncode == 1:
        return (r.stdout.strip() + "\n" + r.stderr.strip()).strip()
    raise Failure(f"{' '.join(cmd)} failed (exit status {r.returncode}): {r.stderr.strip() or r.stdout.strip()}")


def missing_binaries(bin_dir, names):
    """The executables of `names` that are not in bin_dir."""
    return [b for b in names if not os.access(os.path.join(bin_dir, b), os.X_OK)]


# ------------------------------------------------------------------------------------- restarts


def restarts_in_a_row(used, ran_s, stable_s=RESTART_STABLE_S):
    """The restarts that count for the next back-off: `used` so far, or 0 when the process that just
    died had run `ran_s` >= `stable_s` seconds (it was not crash-looping)."""
    return 0 if ran_s is not None and ran_s >= stable_s else used


def backoff_delay(used, base=RESTART_BACKOFF):
    """Delay before a leg's restart after `used` automatic restarts of it: base, 2 base, 4 base, ..."""
    return base * (2**used)


# The recorder's files after a restart (docs/reliability.md "Recordings that survive"): part 1 is F
# itself, part N >= 2 is F.partNNN beside it, so that the parts of one file sort in order.
PART_OPTIONS = ("--trace", "--log")


def part_path(path, part):
    """F for part 1, F.part002 for part 2, ..."""
    base = re.sub(r"\.part\d{3}$", "", str(path))
    return base if part <= 1 else f"{base}.part{part:03d}"


def with_part(cmd, part):
    """The recorder's command line writing part `part` of its --trace and --log files."""
    out = list(cmd)
    for i, a in enumerate(out[:-1]):
        if a in PART_OPTIONS:
            out[i + 1] = part_path(out[i + 1], part)
    return out


def part_files(cmd):
    """The --trace and --log files of a recorder's command line."""
    return [cmd[i + 1] for i, a in enumerate(cmd[:-1]) if a in PART_OPTIONS]


class LegRestarts:
    """When a dead leg is started again: after backoff_delay(tries so far), at most `tries` times per
    leg; with auto_restart False it stays down (the operator restarts it). Pure bookkeeping on the
    monotonic clock `now` passed in; the launcher does the spawning."""

    def __init__(self, tries, auto_restart=True, base=RESTART_BACKOFF):
        self.max_tries, self.auto_restart, self.base = tries, auto_restart, base
        self.used = {}  # leg -> automatic restarts used
        self.due_at = {}  # leg -> monotonic time of the planned restart
        self.down = set()  # legs whose process is dead and not (yet) restarted

    def died(self, leg, now, ran_s=None):
        """A leg's process ended (after `ran_s` seconds of running, when known). Returns ("restart",
        delay) or ("down", None) (no automatic restart); ("exhausted", used) when its restarts in a row
        are used up (the run fails)."""
        self.down.add(leg)
        self.due_at.pop(leg, None)
        used = self.used[leg] = restarts_in_a_row(self.used.get(leg, 0), ran_s)
        if not self.auto_restart:
            return "down", None
        if used >= self.max_tries:
            return "exhausted", used
        delay = backoff_delay(used, self.base)
        self.due_at[leg] = now + delay
        return "restart", delay

    def due(self, now):
        """Legs whose planned restart time has come, in leg order."""
        return [leg for leg, t in sorted(self.due_at.items()) if now >= t]

    def restarted(self, leg, auto):
        """A leg was started again (auto: a planned restart, counted against its tries)."""
        if auto:
            self.used[leg] = self.used.get(leg, 0) + 1
        self.due_at.pop(leg, None)
        self.down.discard(leg)
        return self.used.get(leg, 0)

    def cancel(self):
        self.due_at.clear()


# -------------------------------------------------------------------------------------- children


class Child:
    def __init__(self, name, cmd, log, popen):
        self.name, self.cmd, self.log, self.p = name, cmd, log, popen
        self.expected_exit = False
        self.handled = False  # its death has been dealt with (reported, restart planned)
        self.started_at = time.monotonic()

    @property
    def pid(self):
        return self.p.pid

    def poll(self):
        return self.p.poll()

    def status_text(self):
        return status_text(self.p.returncode)


def status_text(rc):
    """'running', 'exit status N' or 'killed by SIGNAME' of a Popen returncode."""
    if rc is None:
        return "running"
    if rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exit status {rc}"


@contextlib.contextmanager
def inside(namespace, back):
    """This thread in the named network namespace `namespace` (None: stay), then back to the
    namespace file `back` (a /run/netns path or /proc/self/fd/N of the one we came from)."""
    if not namespace:
        yield
        return
    netns.join_named(namespace)
    try:
        yield
    finally:
        netns.join_path(back)


class Processes:
    """The children of a set by name. spawn() starts one (logs in out_dir/NAME.log unless given
    stdout/stderr), stop() ends them all, alive() lists the running ones."""

    def __init__(self, out_dir, env=None, prefix=None, home=None):
        self.out_dir, self.env = out_dir, env
        self.prefix = prefix or (lambda name: [])  # name -> command prefix (chrt for a realtime set)
        self.home = home  # namespace file to come back to after a spawn in another namespace
        self.children = {}  # name -> Child
        self.base_cmds = {}  # name -> command line without the prefix (for restarts)
        self.namespaces = {}  # name -> namespace it was started in (None: ours)

    def spawn(self, name, cmd, *, stdout_path=None, append=False, namespace=None, stdout=None, stderr=None):
        """Start `name` (its own process group). Output: stdout/stderr file objects when given, else
        out_dir/NAME.log (appended on a restart; stdout to stdout_path when given). Failure when the
        program cannot be started."""
        cmd = [str(c) for c in cmd]
        self.base_cmds[name] = list(cmd)
        self.namespaces[name] = namespace
        full = self.prefix(name) + cmd
        opened = []
        log = None
        try:
            if stderr is None:
                log = os.path.join(self.out_dir, f"{name}.log")
                logf = open(log, "a" if append else "w")
                opened.append(logf)
                logf.write(("$ (restart) " if append else "$ ") + " ".join(full) + "\n")
                logf.flush()
                stderr = logf
                if stdout is None:
                    stdout = open(stdout_path, "a" if append else "w") if stdout_path else logf
                    if stdout is not logf:
                        opened.append(stdout)
            elif stdout is None:
                stdout = subprocess.DEVNULL
            with inside(namespace, self.home):
                p = subprocess.Popen(
                    full,
                    stdin=subprocess.DEVNULL,
                    stdout=stdout,
                    stderr=stderr,
                    env=self.env,
                    close_fds=True,
                    process_group=0,
                )
        except OSError as e:
            raise Failure(f"cannot start {name} ({cmd[0]}): {e.strerror or e}") from None
        finally:
            for f in opened:
                f.close()
        c = Child(name, full, log, p)
        self.children[name] = c
        return c

    def respawn(self, name, append=True):
        """The same command line again, in the same namespace (a restart)."""
        return self.spawn(name, self.base_cmds[name], append=append, namespace=self.namespaces.get(name))

    def get(self, name):
        return self.children.get(name)

    def alive(self):
        return [c for c in self.children.values() if c.poll() is None]

    def send_signal(self, name, sig):
        c = self.children.get(name)
        return c is not None and c.poll() is None and procstat.signal_group(c.pid, sig)

    def kill_all(self, sig=signal.SIGKILL):
        for c in self.alive():
            procstat.signal_group(c.pid, sig)

    def stop(self, first=("supervisor",), wait=STOP_WAIT, on_kill=None, interrupted=None):
        """SIGTERM (and SIGCONT, for a frozen process) to every live process, those in `first` before
        the others (waiting up to 2 s for them), then up to `wait` s for all; SIGKILL to what is left
        (on_kill(child) is told), and to every group (a child's own children)."""
        for name in first:
            c = self.children.get(name)
            if c is not None and c.poll() is None:
                procstat.signal_group(c.pid, signal.SIGTERM)
                procstat.signal_group(c.pid, signal.SIGCONT)
                wait_for([c], 2.0, interrupted)
        for c in self.alive():
            procstat.signal_group(c.pid, signal.SIGTERM)
            procstat.signal_group(c.pid, signal.SIGCONT)
        wait_for(self.alive(), wait, interrupted)
        for c in self.alive():
            if on_kill is not None:
                on_kill(c)
            procstat.signal_group(c.pid, signal.SIGKILL)
        wait_for(self.alive(), 5.0, None)
        for c in self.children.values():
            procstat.signal_group(c.pid, signal.SIGKILL)

    def stop_one(self, name, timeout=STOP_WAIT):
        """End one child (SIGTERM, then SIGKILL after timeout); its exit status."""
        c = self.children.get(name)
        return None if c is None else procstat.stop_group(c.p, timeout)


def wait_for(children, timeout, interrupted=None):
    """Wait up to timeout s until every child has ended; False early when interrupted() says so."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(c.poll() is not None for c in children):
            return True
        if interrupted is not None and interrupted():
            return False
        time.sleep(0.05)
    return all(c.poll() is not None for c in children)


def tail(path, n=15):
    """The last n lines of a log, indented, for a message."""
    try:
        with open(path, errors="replace") as f:
            lines = f.readlines()
    except (OSError, TypeError):
        return ""
    return "".join("    " + ln for ln in lines[-n:]).rstrip("\n")
