"""./asv up: run the process set (one process per board, talking LCM udpm://) in a private namespace."""

import hashlib
import json
import os
import selectors
import shutil
import signal
import subprocess
import sys
import time

from .. import netns, paths, proc, runs, setup_env, ui
from ..errors import Failure, Interrupted, UsageError

NAME = "up"
ORDER = 25
HELP = "run the process set (supervisor, 6 leg controllers, terrain model, recorder) over LCM"
DESCRIPTION = """\
Set up and build, then start the process set of docs/processes.md in a private network namespace
(root: `ip netns add asv-ID`; otherwise an unprivileged user namespace; when neither is possible it
stops with exit 1, unless --host-network opts in to the host network with ttl=0): asv_terrain_model, asv_recorder, asv_leg_controller --leg 1..6, asv_supervisor. Waits until
every process has sent a HEARTBEAT, shows progress (simulation time, ticks/s, late leg states,
warnings) and prints EVENTs of severity WARNING/ERROR. At the end it prints the recorder's summary
and, with --trace, writes TRACE.json (run metadata) next to the trace.

Without --scenario the vehicle stands and waits for DRIVER_COMMAND until Ctrl-C (or --duration).
Other terminals join the running set with --run ID (./asv channels, ./asv log record, ...).
Each process's output is in out/up-ID/NAME.log.

--boards 2 emulates two boards: supervisor, terrain model and recorder in one namespace, the six
legs in another, joined by a veth pair (ttl=1). See docs/multi_board.md.

Faults (docs/fault_tolerance.md): a leg process that dies is restarted (same command line, its log
appended) after 0.2, 0.4, 0.8 s, at most --restart-tries times per leg, each an EVENT
(KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED, process "launcher"); --no-restart leaves it to the
operator (./asv fault restart LEG). If the supervisor dies, the launcher waits (at most 3 s) until
every live leg reports holding, then stops the set and exits 1. A scenario's "faults" list is
executed at its simulated times (signals to the leg processes, FAULT_INJECT through the LCM
monitor), each announced by an EVENT KIND_FAULT_INJECTED. ./asv fault injects by hand.

exit status: 0 the run completed (every fault recovered), 1 a process failed or did not start, a leg
could not be restarted or was still faulty at the end, or the supervisor died; 2 bad flags or
scenario; 130 Ctrl-C (every process is stopped; nothing is left running)."""

BINARIES = ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle")
DISPLAY_BINARY = "asv_display"
LEGS = [f"leg{i}" for i in range(1, 7)]
STOP_WAIT = 5.0  # seconds for SIGTERM before SIGKILL
RECORDER_WAIT = 10.0  # seconds for the recorder to finish after the supervisor's last tick
WARN_NAMES = {1: "CWV", 2: "DECEL", 4: "CLAMPED", 8: "LATE", 16: "UNSTABLE", 32: "JOINT_LIMIT", 64: "IK_DOMAIN"}
SEV_NAMES = {0: "INFO", 1: "WARNING", 2: "ERROR"}
MODE_NAMES = {0: "standing", 1: "walking", 2: "safe stop", 3: "fault"}
KIND_LEG_FAULT = 8
KIND_LEG_RECOVERED = 9
KIND_PROCESS_DIED = 10
KIND_PROCESS_RESTARTED = 11
KIND_FAULT_INJECTED = 12
KIND_RUN_FINISHED = 20
KIND_LEG_HOLDING = 21  # a leg holds by itself (WARNING) / ends that hold (INFO)
SEV_INFO, SEV_WARNING, SEV_ERROR = 0, 1, 2
STATE_HOLDING = 2  # heartbeat_t.STATE_HOLDING
RESTART_BACKOFF = 0.2  # first restart delay [s]; doubled for each further try of a leg
HOLD_WAIT = 3.0  # seconds to wait for every leg to hold after the supervisor died
FAULT_KINDS = ("kill", "freeze", "thaw", "delay", "drop", "garble", "clear", "restart")
INJECT_KINDS = {"clear": 0, "delay": 1, "drop": 2, "garble": 3}  # fault_inject_t.KIND_*
_NEW_GROUP = {"process_group": 0} if sys.version_info >= (3, 11) else {"preexec_fn": os.setpgrp}


def add_arguments(p):
    p.add_argument(
        "--scenario", metavar="F", help="scenario file (README.md); without it: stand and wait for DRIVER_COMMAND"
    )
    clk = p.add_mutually_exclusive_group()
    clk.add_argument("--realtime", action="store_true", help="tick at the wall-clock rate (default)")
    clk.add_argument(
        "--lockstep", action="store_true", help="tick k+1 starts when every reply of tick k is in (deterministic trace)"
    )
    p.add_argument("--rate", type=float, metavar="HZ", help="realtime tick rate (dt = 1/HZ)")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time [s] (shortens a scenario)")
    p.add_argument("--trace", metavar="F", help="trace CSV written by the recorder (+ F.json metadata)")
    p.add_argument("--log", metavar="F", help="LCM event log written by the recorder")
    p.add_argument(
        "--display",
        action="store_true",
        help="also start asv_display: realtime, it keeps out/up-ID/latest.png fresh for live "
        "viewers; lockstep, it acknowledges every tick (lossless frames)",
    )
    p.add_argument(
        "--video",
        metavar="F.mp4",
        help="with --display: the display also encodes its frames to this MP4 "
        "(lossless in lockstep; realtime repeats frames to keep true speed)",
    )
    p.add_argument(
        "--no-rt-priority",
        action="store_true",
        help="realtime clock as root: do not run the processes with SCHED_FIFO priority "
        "(chrt -f 20 for the supervisor and legs, 10 for the others; see docs/processes.md)",
    )
    p.add_argument(
        "--boards",
        type=int,
        choices=(1, 2),
        default=1,
        help="1: one namespace; 2: two namespaces joined by veth (multi-board emulation)",
    )
    p.add_argument("--run-id", metavar="ID", help="the set's id (default: random 4 hex digits)")
    p.add_argument(
        "--host-network",
        action="store_true",
        help="run the set on the host network with ttl=0 instead of a private namespace (only where "
        "neither root nor user namespaces are available; every LCM program on the machine hears it; "
        "docs/processes.md)",
    )
    p.add_argument(
        "--start-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds to wait for every process's first HEARTBEAT (default 10)",
    )
    f = p.add_argument_group("faults (docs/fault_tolerance.md)")
    f.add_argument(
        "--allow-fault-injection",
        action="store_true",
        help="the leg controllers obey FAULT_INJECT (delay/drop/garble/clear from ./asv fault "
        "or the scenario's faults; implied by such scenario faults)",
    )
    f.add_argument(
        "--auto-resume",
        action="store_true",
        help="the supervisor resumes walking as soon as every faulty leg has recovered "
        "(default: wait for the next motion command)",
    )
    f.add_argument(
        "--no-restart",
        action="store_true",
        help="do not restart a dead leg process: it is reported and the set keeps running "
        "(restart it with ./asv fault restart LEG)",
    )
    f.add_argument(
        "--restart-tries",
        type=int,
        default=3,
        metavar="N",
        help="restarts per leg before a dead leg is a failure (default 3; back-off 0.2, 0.4, 0.8 s, ...)",
    )
    f.add_argument(
        "--miss-limit",
        type=int,
        default=2,
        metavar="N",
        help="a leg is faulty at its N-th consecutive missed state (default 2: a kill is caught "
        "within 3 ticks); raise it on a machine whose processes stall for two ticks "
        "(docs/reliability.md)",
    )
    f.add_argument(
        "--no-containment",
        action="store_true",
        help="TESTS ONLY: the supervisor detects faults but keeps walking as ordered (a locked "
        "foot is dragged); never use it to run a vehicle",
    )


# ------------------------------------------------------------------------------------------ checks


def _bin_dir():
    # ASV_UP_BIN_DIR: test hook (a copy of build/bin with a binary missing)
    return os.environ.get("ASV_UP_BIN_DIR") or paths.BIN


def _check_flags(args):
    if args.rate is not None:
        if args.lockstep:
            raise UsageError("--rate goes with --realtime, not --lockstep")
        if not (args.rate > 0 and args.rate <= 10000):
            raise UsageError(f"--rate must be in (0, 10000] Hz, not {args.rate:g}")
    if args.duration is not None and not (args.duration > 0 and args.duration < 1e7):
        raise UsageError(f"--duration must be a positive number of seconds, not {args.duration:g}")
    if not (args.start_timeout > 0 and args.start_timeout < 3600):
        raise UsageError(f"--start-timeout must be in (0, 3600) s, not {args.start_timeout:g}")
    if not 1 <= args.miss_limit <= 1000:
        raise UsageError(f"--miss-limit must be 1 .. 1000, not {args.miss_limit}")
    if not 0 <= args.restart_tries <= 100:
        raise UsageError(f"--restart-tries must be 0 .. 100, not {args.restart_tries}")
    if args.run_id is not None:
        if not runs.valid_id(args.run_id):
            raise UsageError(f"--run-id {args.run_id!r}: up to 11 letters, digits, '-' or '_'")
        existing = runs.load(args.run_id)
        if existing is not None and existing.alive():
            raise UsageError(f"a set with id {args.run_id} is already running")
        if netns.exists(netns.PREFIX + args.run_id):
            raise UsageError(f"network namespace {netns.PREFIX + args.run_id} already exists")
    if args.scenario is not None:
        if not os.path.isfile(args.scenario):
            raise UsageError(f"scenario file not found: {args.scenario}")
        if not os.access(args.scenario, os.R_OK):
            raise UsageError(f"scenario file is not readable: {args.scenario}")
    for flag, value in (("--trace", args.trace), ("--log", args.log)):
        if value:
            parent = os.path.dirname(os.path.abspath(value))
            if os.path.exists(parent) and not os.path.isdir(parent):
                raise UsageError(f"{flag} {value}: {parent} is not a directory")
            if os.path.isdir(value):
                raise UsageError(f"{flag} {value} is a directory")
    if args.trace and args.log and os.path.abspath(args.trace) == os.path.abspath(args.log):
        raise UsageError("--trace and --log are the same file")
    if args.video and not args.display:
        raise UsageError("--video needs --display")
    if args.video and os.path.isdir(args.video):
        raise UsageError(f"--video {args.video} is a directory")


def _check_binaries(args):
    d = _bin_dir()
    needed = BINARIES + ((DISPLAY_BINARY,) if args.display else ())
    missing = [b for b in needed if not os.access(os.path.join(d, b), os.X_OK)]
    if missing:
        raise Failure(
            "missing executable(s): "
            + ", ".join(os.path.join(paths.rel(d), b) for b in missing)
            + " (not built? run ./asv build)"
        )


# SCHED_FIFO priorities of a realtime set: the control loop (supervisor and legs) above the
# observers (recorder, vehicle, terrain, display), so that logging and rendering never delay a leg
RT_PRIORITY_CONTROL = 20
RT_PRIORITY_OTHER = 10


def _rt_prefix(args, name=None):
    """Realtime as root: SCHED_FIFO for every process of the set (chrt, util-linux), the supervisor
    and the leg controllers at RT_PRIORITY_CONTROL, the others at RT_PRIORITY_OTHER. On 2 cores
    with nine processes the ordinary scheduler wakes a process milliseconds late under load; with
    SCHED_FIFO the 1 kHz late share fell from ~33 % to ~1 % (docs/benchmarks.md)."""
    if args.lockstep or args.no_rt_priority or os.geteuid() != 0:
        return []
    chrt = shutil.which("chrt")
    if not chrt:
        return []
    control = name is not None and (name == "supervisor" or name.startswith("leg"))
    return [chrt, "-f", str(RT_PRIORITY_CONTROL if control else RT_PRIORITY_OTHER)]


def _clock_args(args):
    out = ["--lockstep"] if args.lockstep else ["--realtime"]
    if args.rate is not None:
        out += ["--rate", repr(args.rate)]
    if args.duration is not None:
        out += ["--duration", repr(args.duration)]
    return out


def _check_scenario(args, env):
    """asv_supervisor --check: exit 2 with its message when the scenario/flags are refused.
    Returns the scenario options (its JSON output, or our own description)."""
    if not args.scenario:
        return None  # --check needs a scenario; the flags are checked by the supervisor at start
    cmd = [os.path.join(_bin_dir(), "asv_supervisor"), "--check", "--scenario", args.scenario]
    cmd += _clock_args(args)
    r = subprocess.run(
        cmd,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        env=env,
        text=True,
        start_new_session=True,
    )
    if r.returncode == 2:
        msg = r.stderr.strip() or r.stdout.strip() or "refused by asv_supervisor --check"
        raise UsageError(msg)
    if r.returncode != 0:
        raise Failure(
            f"asv_supervisor --check failed ({proc.describe_status(r.returncode if r.returncode >= 0 else 128 - r.returncode)}): "
            + (r.stderr.strip() or r.stdout.strip())
        )
    options = None
    text = r.stdout.strip()
    if text:
        try:
            options = json.loads(text.splitlines()[-1] if not text.startswith("{") else text)
        except ValueError:
            options = None
    if options is None and args.scenario:
        with open(args.scenario, "rb") as f:
            raw = f.read()
        options = {"scenario": args.scenario, "sha256": hashlib.sha256(raw).hexdigest()}
        try:
            options["json"] = json.loads(raw)
        except ValueError:
            pass
        if args.duration is not None:
            options["duration"] = args.duration
    return options


def _scenario_faults(options, args):
    """The scenario's faults (asv_supervisor --check's "faults", else the file's own list), normalised
    and sorted by t; applies "auto_resume": true / "auto_restart": false and implies
    --allow-fault-injection for delay/drop/garble/clear. Returns the list."""
    if not args.scenario:
        return []
    faults = options.get("faults") if isinstance(options, dict) else None
    scen = None
    if faults is None or not isinstance(options, dict) or "auto_resume" not in options:
        try:
            with open(args.scenario) as f:
                scen = json.load(f)
        except (OSError, ValueError):
            scen = None
    src = options if isinstance(options, dict) and "faults" in options else (scen if isinstance(scen, dict) else {})
    if faults is None:
        faults = src.get("faults") or []
    if not isinstance(faults, list):
        raise UsageError(f"{args.scenario}: \"faults\" must be a list")
    out = []
    for i, f in enumerate(faults):
        where = f"{args.scenario}: faults[{i}]"
        if not isinstance(f, dict):
            raise UsageError(f"{where}: an object expected")
        kind = f.get("fault")
        if kind not in FAULT_KINDS:
            raise UsageError(f"{where}: fault {kind!r}; accepted: {', '.join(FAULT_KINDS)}")
        try:
            t = float(f.get("t"))
        except (TypeError, ValueError):
            raise UsageError(f"{where}: t must be a number") from None
        target = f.get("target")
        sup = target == "supervisor"
        if sup and kind != "kill":
            raise UsageError(f"{where}: target \"supervisor\" only with fault \"kill\"")
        leg = f.get("leg")
        if not sup and not (isinstance(leg, int) and 1 <= leg <= 6):
            raise UsageError(f"{where}: leg must be 1..6, not {leg!r}")
        out.append(
            {
                "i": i,
                "t": t,
                "fault": kind,
                "leg": 0 if sup else leg,
                "supervisor": sup,
                "ms": f.get("ms"),
                "fraction": f.get("fraction"),
                "seed": f.get("seed"),
            }
        )
    out.sort(key=lambda f: (f["t"], f["i"]))
    src = options if isinstance(options, dict) and "auto_resume" in options else (scen or {})
    if src.get("auto_resume") is True and not args.auto_resume:
        args.auto_resume = True
        ui.info("the scenario says \"auto_resume\": true: --auto-resume")
    if src.get("auto_restart") is False and not args.no_restart:
        args.no_restart = True
        ui.info("the scenario says \"auto_restart\": false: --no-restart")
    if any(f["fault"] in INJECT_KINDS for f in out) and not args.allow_fault_injection:
        args.allow_fault_injection = True
        ui.info("the scenario injects delay/drop/garble/clear faults: implying --allow-fault-injection")
    if out:
        ui.info(
            f"scenario faults ({len(out)}), executed at simulated time: "
            + "; ".join(f"t={f['t']:g} {_fault_text(f)}" for f in out)
        )
    return out


def _fault_text(f):
    k = f["fault"]
    if f.get("supervisor"):
        return "kill supervisor (SIGKILL)"
    what = f"{k} leg {f['leg']}"
    if k == "kill":
        return what + " (SIGKILL)"
    if k == "freeze":
        return what + " (SIGSTOP)"
    if k == "thaw":
        return what + " (SIGCONT)"
    if k == "delay":
        return what + f" {f.get('ms') or 0:g} ms"
    if k == "drop":
        return what + f" fraction {f.get('fraction') or 0:g} seed {f.get('seed') or 0}"
    return what


def _git_version():
    try:
        r = subprocess.run(
            ["git", "-C", paths.ROOT, "describe", "--always", "--dirty"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            timeout=10,
        )
        return r.stdout.strip() or "unknown"
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"


# -------------------------------------------------------------------------------------------- set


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
        rc = self.p.returncode
        if rc is None:
            return "running"
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exit status {rc}"


class StatusLine:
    def __init__(self):
        self.tty = sys.stderr.isatty()
        self.shown = False
        self.last = 0.0

    def show(self, text):
        now = time.monotonic()
        if now - self.last < (1.0 if self.tty else 5.0):  # not a terminal: a line every 5 s
            return
        self.last = now
        if self.tty:
            width = shutil.get_terminal_size((100, 24)).columns - 1
            sys.stderr.write("\r\033[K" + ("asv: " + text)[:width])
            self.shown = True
        else:
            sys.stderr.write("asv: " + text + "\n")
        sys.stderr.flush()

    def clear(self):
        if self.shown:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            self.shown = False

    def message(self, fn, text):
        self.clear()
        fn(text)


class ProcessSet:
    def __init__(self, args, env, run):
        self.args, self.env, self.run = args, env, run
        self.children = {}  # name -> Child
        self.monitor = None
        self.buf = b""
        self.seen = {}  # heartbeat name -> pid
        self.status = {}
        self.events = {"WARNING": 0, "ERROR": 0}
        self.finished_event = False
        self.line = StatusLine()
        self.signals = []
        self.home_ns = None  # fd of the launcher's own network namespace
        self.rt_prefix = _rt_prefix(args)
        self._event_budget = {}
        # faults
        self.base_cmds = {}  # name -> command line without the rt prefix (for restarts)
        self.legs_ns = None  # --boards 2: the legs' namespace
        self.hb = {}  # heartbeat name -> {"pid", "state", "at"} (latest change)
        self.faulty = set()  # legs declared faulty (KIND_LEG_FAULT) and not yet recovered
        self.self_holding = {}  # leg -> monotonic time its KIND_LEG_HOLDING (hold on silence) came
        self.down = set()  # legs whose process is dead and not (yet) restarted
        self.restart_due = {}  # leg -> monotonic time of the planned restart
        self.tries = {}  # leg -> automatic restarts used
        self.time_marks = []  # simulated times reported by the monitor ({"kind": "time"})
        self.acks = set()  # ids of monitor commands that were published
        self._next_id = 0
        self.launcher_events = []  # what the launcher did about faults (TRACE.json)
        self.leg_cmd = None  # leg number -> command line (set by run())
        self.t_start = None
        self.sim_t = None  # newest simulated time seen (status or time notification)
        self.sup_gone = False  # the supervisor has ended (no more restarts or faults)

    # ---------------------------------------------------------------------------- signals
    def on_signal(self, signum, frame):
        self.signals.append(signum)
        if len(self.signals) >= 3:
            self.kill_all(signal.SIGKILL)

    # ---------------------------------------------------------------------------- spawning
    def spawn(self, name, cmd, stdout_path=None, append=False):
        self.base_cmds[name] = list(cmd)
        if self.rt_prefix:
            cmd = _rt_prefix(self.args, name) + cmd
        log = os.path.join(self.run.out_dir, f"{name}.log")
        logf = open(log, "a" if append else "w")
        logf.write(("$ (restart) " if append else "$ ") + " ".join(cmd) + "\n")
        logf.flush()
        out = logf
        if stdout_path:
            out = open(stdout_path, "a" if append else "w")
        try:
            p = subprocess.Popen(
                cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=logf, env=self.env, close_fds=True, **_NEW_GROUP
            )
        except OSError as e:
            raise Failure(f"cannot start {name} ({cmd[0]}): {e.strerror or e}") from None
        finally:
            logf.close()
            if out is not logf:
                out.close()
        c = Child(name, cmd, log, p)
        self.children[name] = c
        self.run.pids[name] = p.pid
        self.run.pid_starts[name] = runs.proc_start(p.pid)
        return c

    def spawn_leg(self, leg, append=False):
        """asv_leg_controller --leg N, in the legs' namespace (--boards 2) or the set's."""
        name = f"leg{leg}"
        cmd = self.base_cmds.get(name) or self.leg_cmd(leg)
        if self.legs_ns:
            netns.join_named(self.legs_ns)
        try:
            return self.spawn(name, cmd, append=append)
        finally:
            if self.legs_ns:
                netns.join_named(self.run.namespace)

    def start_monitor(self, at=()):
        cmd = paths.module_cmd("lcm_tools.monitor", "--lcm-url", self.run.lcm_url, "--interval", "0.5")
        if at:
            cmd += ["--at", ",".join(repr(float(t)) for t in sorted(set(at)))]
        err = open(os.path.join(self.run.out_dir, "monitor.log"), "w")
        try:
            self.monitor = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=err,
                env=self.env,
                close_fds=True,
                **_NEW_GROUP,
            )
        except OSError as e:
            raise Failure(f"cannot start the monitor (asvctl.lcm_tools.monitor): {e}") from None
        finally:
            err.close()
        self.run.pids["monitor"] = self.monitor.pid
        self.sel = selectors.DefaultSelector()
        os.set_blocking(self.monitor.stdout.fileno(), False)
        self.sel.register(self.monitor.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not self.signals:
            for msg in self.read_monitor(0.2):
                if msg.get("kind") == "ready":
                    return
            if self.monitor.poll() is not None:
                break
        if self.signals:
            raise Interrupted("interrupted while starting")
        raise Failure(
            "the LCM monitor did not start (see "
            f"{paths.rel(os.path.join(self.run.out_dir, 'monitor.log'))}):\n"
            + _tail(os.path.join(self.run.out_dir, "monitor.log"))
        )

    def read_monitor(self, timeout):
        msgs = []
        if self.monitor is None or self.monitor.stdout is None:
            time.sleep(timeout)
            return msgs
        try:
            ready = self.sel.select(timeout)
        except InterruptedError:
            ready = []
        if ready:
            try:
                data = os.read(self.monitor.stdout.fileno(), 65536)
            except (BlockingIOError, InterruptedError):
                data = None
            if data == b"":
                self.sel.unregister(self.monitor.stdout)
                self.monitor.stdout.close()
                self.monitor.stdout = None
            elif data:
                self.buf += data
                *lines, self.buf = self.buf.split(b"\n")
                for ln in lines:
                    try:
                        msgs.append(json.loads(ln))
                    except ValueError:
                        pass
        for m in msgs:
            self.handle(m)
        return msgs

    # ---------------------------------------------------------------------------- messages
    def handle(self, m):
        k = m.get("kind")
        if k == "heartbeat":
            self.seen.setdefault(m.get("name"), m.get("pid"))
            self.hb[m.get("name")] = {"pid": m.get("pid"), "state": m.get("state"), "at": time.monotonic()}
        elif k == "status":
            self.status = m
            if isinstance(m.get("t"), (int, float)):
                self.sim_t = max(self.sim_t or 0.0, m["t"])
        elif k == "event":
            sev = m.get("severity", 0)
            code = m.get("code")
            if code == KIND_RUN_FINISHED:
                self.finished_event = True
            elif code == KIND_LEG_FAULT and m.get("leg"):
                self.faulty.add(m["leg"])
            elif code == KIND_LEG_RECOVERED and m.get("leg"):
                self.faulty.discard(m["leg"])
            elif code == KIND_LEG_HOLDING and m.get("leg"):
                if sev >= SEV_WARNING:
                    self.self_holding[m["leg"]] = time.monotonic()
                else:
                    self.self_holding.pop(m["leg"], None)
            if sev >= 1:
                name = SEV_NAMES.get(sev, str(sev))
                self.events[name] = self.events.get(name, 0) + 1
                if m.get("process") != "launcher":  # our own: already printed when sent
                    self.print_event(m, name)
        elif k == "time":
            self.time_marks.append(m.get("t"))
            if isinstance(m.get("body_t"), (int, float)):
                self.sim_t = m["body_t"]
        elif k == "published":
            self.acks.add(m.get("id"))
        elif k == "error":
            self.line.message(ui.warn, f"LCM monitor: {m.get('text')}")

    # ---------------------------------------------------------------------------- publishing
    def send(self, cmd, wait=1.0):
        """A command to the monitor (it publishes on LCM); waits up to `wait` s until it is out.
        Returns True when the monitor confirmed it."""
        m = self.monitor
        if m is None or m.poll() is not None:
            self.line.message(ui.warn, f"LCM monitor is gone: cannot publish {cmd.get('cmd')}")
            return False
        self._next_id += 1
        cmd = dict(cmd, id=self._next_id)
        try:
            m.stdin.write((json.dumps(cmd) + "\n").encode())
            m.stdin.flush()
        except (OSError, ValueError):
            self.line.message(ui.warn, f"LCM monitor is gone: cannot publish {cmd.get('cmd')}")
            return False
        deadline = time.monotonic() + wait
        while cmd["id"] not in self.acks and time.monotonic() < deadline:
            self.read_monitor(0.02)
        ok = cmd["id"] in self.acks
        self.acks.discard(cmd["id"])
        if not ok:
            self.line.message(ui.warn, f"LCM monitor did not confirm {cmd.get('cmd')} within {wait:g} s")
        return ok

    def event(self, kind, severity, leg, text, process="launcher"):
        """EVENT on LCM (through the monitor) and a note for TRACE.json."""
        self.launcher_events.append(
            {
                "wall_s": round(time.monotonic() - (self.t_start or time.monotonic()), 3),
                "t": self.sim_t,
                "kind": kind,
                "leg": leg,
                "text": text,
            }
        )
        return self.send(
            {"cmd": "event", "severity": severity, "kind": kind, "leg": leg, "process": process, "text": text}
        )

    def print_event(self, m, sev):
        # at most 5 lines per event kind and second (late-leg events can come every tick)
        now = int(time.monotonic())
        key = (m.get("code"), now)
        n = self._event_budget.get(key, 0) + 1
        self._event_budget = {k: v for k, v in self._event_budget.items() if k[1] >= now - 1}
        self._event_budget[key] = n
        if n > 5:
            return
        where = m.get("process") or "?"
        t = m.get("t")
        at = f" t={t:.2f}" if isinstance(t, (int, float)) else ""
        leg = f" leg {m['leg']}" if m.get("leg") else ""
        more = " (more of this kind this second are not shown)" if n == 5 else ""
        self.line.message(ui.info, f"EVENT {sev} from {where}{at}{leg}: {m.get('text', '')}{more}")

    def progress_text(self):
        s = self.status
        if "tick" not in s:
            return "waiting for the first BODY_STATE ..."
        total = (s.get("run_ticks") or 0) * (s.get("dt") or 0)
        t = s.get("t") or 0.0
        tt = f"t {t:7.2f} / {total:.2f} s" if total > 0 else f"t {t:7.2f} s"
        warn = [n for b, n in WARN_NAMES.items() if (s.get("warnings") or 0) & b]
        ev = (
            f", events: {self.events['WARNING']} warnings {self.events['ERROR']} errors"
            if (self.events["WARNING"] or self.events["ERROR"])
            else ""
        )
        if self.faulty:
            ev += ", faulty legs " + ",".join(map(str, sorted(self.faulty)))
        if self.down:
            ev += ", DOWN legs " + ",".join(map(str, sorted(self.down)))
        return (
            f"{tt}  {s.get('ticks_per_s', 0):6.1f} ticks/s  late leg states {s.get('late_leg_states', 0)}"
            f"  {MODE_NAMES.get(s.get('mode'), '?')}  warnings {','.join(warn) or '-'}{ev}"
        )

    # ---------------------------------------------------------------------------- faults
    def leg_died(self, c):
        """A leg process ended while the set runs: report it (EVENT KIND_PROCESS_DIED), then plan its
        restart, or leave it down (--no-restart), or fail when its restarts are used up."""
        leg = int(c.name[3:])
        c.handled = True
        st = c.status_text()
        self.down.add(leg)
        self.restart_due.pop(leg, None)
        self.line.message(
            ui.error, f"{c.name} (pid {c.pid}) died: {st}; its log {paths.rel(c.log)}:\n" + _tail(c.log, 5)
        )
        self.event(KIND_PROCESS_DIED, SEV_ERROR, leg, f"{c.name} (pid {c.pid}) died: {st}")
        used = self.tries.get(leg, 0)
        if self.args.no_restart:
            self.line.message(
                ui.warn,
                f"{c.name} stays down (--no-restart); restart it with ./asv fault --run {self.run.id} restart {leg}",
            )
        elif used < self.args.restart_tries:
            delay = RESTART_BACKOFF * (2**used)
            self.restart_due[leg] = time.monotonic() + delay
            self.line.message(
                ui.info, f"restarting {c.name} in {delay:g} s (try {used + 1} of {self.args.restart_tries})"
            )
        else:
            raise Failure(
                f"{c.name} (pid {c.pid}) died unexpectedly: {st}"
                + (
                    f"; its {used} restart(s) (--restart-tries {self.args.restart_tries}) are used up"
                    if self.args.restart_tries
                    else " (--restart-tries 0)"
                )
            )

    def restart_leg(self, leg, why, auto=False):
        """Start leg N again (killing a live process of it first: a fresh process). EVENT
        KIND_PROCESS_RESTARTED right after the spawn. Returns the message."""
        name = f"leg{leg}"
        old = self.children.get(name)
        if old is not None and old.poll() is None:
            old.handled = True
            _signal_group(old.pid, signal.SIGKILL)
            _wait([old], 2.0, None)
            self.line.message(ui.info, f"{name} (pid {old.pid}) killed (SIGKILL) for a fresh process")
        if auto:
            self.tries[leg] = self.tries.get(leg, 0) + 1
        self.restart_due.pop(leg, None)
        c = self.spawn_leg(leg, append=True)
        self.down.discard(leg)
        self.self_holding.pop(leg, None)
        self.run.save()
        n = self.tries.get(leg, 0)
        how = f"try {n} of {self.args.restart_tries}" if auto else why
        msg = f"{name} restarted: pid {c.pid} ({how})"
        self.event(KIND_PROCESS_RESTARTED, SEV_INFO, leg, msg)
        self.line.message(ui.info, msg)
        return msg

    def due_restarts(self):
        now = time.monotonic()
        for leg, due in sorted(self.restart_due.items()):
            if now >= due and not self.sup_gone:
                self.restart_leg(leg, "automatic", auto=True)

    def inject(self, f, source):
        """Carry out one fault (a scenario's, or a request): EVENT KIND_FAULT_INJECTED first, then the
        action. Returns a line saying what was done."""
        text = _fault_text(f)
        where = f" ({source})" if source else ""
        if f.get("supervisor"):
            sup = self.children.get("supervisor")
            if sup is None or sup.poll() is not None:
                return f"kill supervisor{where}: it is not running; nothing done"
            self.event(KIND_FAULT_INJECTED, SEV_WARNING, 0, f"{text}{where}")
            _signal_group(sup.pid, signal.SIGKILL)
            return f"{text}{where}: SIGKILL sent to pid {sup.pid}"
        leg, kind = f["leg"], f["fault"]
        name = f"leg{leg}"
        c = self.children.get(name)
        running = c is not None and c.poll() is None
        if kind == "restart":
            self.event(KIND_FAULT_INJECTED, SEV_WARNING, leg, f"{text}{where}")
            self.restart_leg(leg, f"restart{where}")  # prints its own line
            return None
        if kind in ("kill", "freeze", "thaw") and not running:
            return f"{text}{where}: {name} is not running; nothing done"
        self.event(KIND_FAULT_INJECTED, SEV_WARNING, leg, f"{text}{where}")
        if kind in ("kill", "freeze", "thaw"):
            sig = {"kill": signal.SIGKILL, "freeze": signal.SIGSTOP, "thaw": signal.SIGCONT}[kind]
            _signal_group(c.pid, sig)
            return f"{text}{where}: {sig.name} sent to {name} (pid {c.pid})"
        cmd = {
            "cmd": "fault_inject",
            "leg": leg,
            "kind": INJECT_KINDS[kind],
            "source": "launcher",
            "delay_s": float(f.get("ms") or 0) / 1000.0,
            "fraction": float(f.get("fraction") or 0.0),
            "seed": int(f.get("seed") or 0),
        }
        ok = self.send(cmd)
        return f"{text}{where}: FAULT_INJECT " + ("published" if ok else "NOT confirmed by the monitor")

    def run_scenario_faults(self, faults):
        """Every scenario fault whose time the monitor has reported (BODY_STATE t >= fault t)."""
        while self.time_marks:
            t = self.time_marks.pop(0)
            while faults and faults[0]["t"] <= (t if t is not None else -1) + 1e-9:
                f = faults.pop(0)
                if self.sup_gone:
                    continue
                msg = self.inject(f, f"scenario t={f['t']:g}")
                if msg:
                    self.line.message(ui.info, msg)

    def handle_requests(self):
        """./asv fault restart LEG: requests in .asv-state/runs/ID.requests/ (runs.submit_request)."""
        for rid, req in runs.take_requests(self.run.id):
            action, leg = req.get("action"), req.get("leg")
            try:
                if action != "restart" or not (isinstance(leg, int) and 1 <= leg <= 6):
                    reply = {"ok": False, "text": f"unknown request {action!r} (leg {leg!r})"}
                elif self.sup_gone:
                    reply = {"ok": False, "text": "the supervisor has ended: the set is stopping"}
                else:
                    who = req.get("who") or "asv fault"
                    reply = {"ok": True, "text": self.restart_leg(leg, f"requested by {who}")}
            except Failure as e:
                reply = {"ok": False, "text": str(e)}
            runs.answer_request(self.run.id, rid, reply)

    def wait_for_hold(self, t_death):
        """The supervisor died: wait (at most HOLD_WAIT s) until every live leg holds by itself (its
        KIND_LEG_HOLDING event, or its heartbeat turning to STATE_HOLDING after the death: a heartbeat
        that said HOLDING before only reflected ORDER_HOLD); print which legs hold and when."""
        self.sup_gone = True
        self.restart_due.clear()
        t0 = time.monotonic()
        legs = [self.children[n] for n in LEGS if n in self.children and self.children[n].poll() is None]

        def holding(c):
            if int(c.name[3:]) in self.self_holding:
                return True
            h = self.hb.get(c.name)
            return (
                h is not None
                and h["state"] == STATE_HOLDING
                and h["at"] >= t_death
                and (h["pid"] == c.pid or h["at"] >= c.started_at)
            )

        while time.monotonic() - t0 < HOLD_WAIT and not all(holding(c) for c in legs) and not self.signals:
            self.read_monitor(0.05)
        dt = time.monotonic() - t0
        hold = [c.name for c in legs if holding(c)]
        not_hold = [c.name for c in legs if not holding(c)]
        dead = [n for n in LEGS if n not in [c.name for c in legs]]
        if not not_hold:
            msg = f"every live leg holds ({', '.join(hold) or 'none'}) {dt:.2f} s after the supervisor's death"
            fn = ui.info
        else:
            msg = f"after {dt:.2f} s: holding {', '.join(hold) or 'none'}; NOT holding " + ", ".join(
                f"{n} (heartbeat state {self.hb.get(n, {}).get('state', 'none')})" for n in not_hold
            )
            fn = ui.warn
        if dead:
            msg += f"; not running: {', '.join(dead)}"
        self.line.message(fn, msg)
        self.launcher_events.append(
            {
                "wall_s": round(time.monotonic() - (self.t_start or t0), 3),
                "kind": "supervisor_died",
                "holding": hold,
                "not_holding": not_hold,
                "hold_wait_s": round(dt, 3),
            }
        )
        return not not_hold

    # ---------------------------------------------------------------------------- stopping
    def alive(self):
        return [c for c in self.children.values() if c.poll() is None]

    def kill_all(self, sig):
        for c in self.children.values():
            if c.poll() is None:
                try:
                    os.killpg(c.pid, sig)
                except (ProcessLookupError, PermissionError):
                    pass

    def stop(self, reason=None):
        """SIGTERM every process still running (the supervisor first), wait up to STOP_WAIT,
        then SIGKILL with a message. Also ends the monitor."""
        live = self.alive()
        if live:
            if reason:
                self.line.message(ui.info, f"stopping the set ({reason}) ...")
            sup = self.children.get("supervisor")
            if sup is not None and sup.poll() is None:
                _signal_group(sup.pid, signal.SIGTERM)
                _signal_group(sup.pid, signal.SIGCONT)
                _wait([sup], 2.0, self)
            for c in self.alive():
                _signal_group(c.pid, signal.SIGTERM)
                _signal_group(c.pid, signal.SIGCONT)  # a frozen process (./asv fault freeze) too
            _wait(self.alive(), STOP_WAIT, self)
            for c in self.alive():
                self.line.message(
                    ui.warn,
                    f"{c.name} (pid {c.pid}) did not stop within {STOP_WAIT:g} s of SIGTERM: killing it (SIGKILL)",
                )
                _signal_group(c.pid, signal.SIGKILL)
            _wait(self.alive(), 5.0, None)
        # reap stragglers in the process groups (a child's own children)
        for c in self.children.values():
            _signal_group(c.pid, signal.SIGKILL)
        self.stop_monitor()

    def stop_monitor(self):
        m = self.monitor
        if m is None:
            return
        try:
            m.stdin.close()
        except OSError:
            pass
        if m.poll() is None:
            _signal_group(m.pid, signal.SIGTERM)
            try:
                m.wait(timeout=3)
            except subprocess.TimeoutExpired:
                _signal_group(m.pid, signal.SIGKILL)
                m.wait()
        _signal_group(m.pid, signal.SIGKILL)
        if m.stdout is not None:
            try:
                self.sel.unregister(m.stdout)
            except (KeyError, ValueError):
                pass
            m.stdout.close()
            m.stdout = None


def _signal_group(pid, sig):
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _wait(children, timeout, pset):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(c.poll() is not None for c in children):
            return True
        if pset is not None and len(pset.signals) >= 3:
            return False
        time.sleep(0.05)
    return all(c.poll() is not None for c in children)


def _tail(path, n=15):
    try:
        with open(path, errors="replace") as f:
            lines = f.readlines()
    except OSError:
        return ""
    return "".join("    " + ln for ln in lines[-n:]).rstrip("\n")


# ------------------------------------------------------------------------------------------- run()


def run(args):
    _check_flags(args)
    # ASV_UP_NO_BUILD=1 (tests, after ./asv test has built): use the binaries as they are
    env = runs.quick_env() if os.environ.get("ASV_UP_NO_BUILD") == "1" else setup_env.ensure()
    child_env = env.child_env()
    _check_binaries(args)
    options = _check_scenario(args, child_env)
    faults = _scenario_faults(options, args)

    mode = netns.choose_mode(host_network=args.host_network)
    if args.boards == 2 and mode != "netns":
        raise UsageError("--boards 2 needs root (two named network namespaces joined by veth)")
    run_id = args.run_id or runs.new_id()
    out_dir = os.path.join(paths.OUT, f"up-{run_id}")
    if os.path.isdir(out_dir):
        shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir, exist_ok=True)
    for v in (args.trace, args.log):
        if v:
            os.makedirs(os.path.dirname(os.path.abspath(v)), exist_ok=True)
    clock = "lockstep" if args.lockstep else "realtime"
    run = runs.Run(
        run_id,
        mode=mode,
        scenario=os.path.abspath(args.scenario) if args.scenario else None,
        clock=clock,
        boards=args.boards,
        out_dir=out_dir,
        allow_fault_injection=args.allow_fault_injection,
        auto_restart=not args.no_restart,
    )
    pset = ProcessSet(args, child_env, run)
    holder = None
    old_handlers = {}
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        old_handlers[s] = signal.signal(s, pset.on_signal)
    pset.home_ns = os.open("/proc/self/ns/net", os.O_RDONLY | os.O_CLOEXEC)
    status = 1
    try:
        # ------------------------------------------------------------ namespace(s) + run file
        legs_ns = None
        if mode == "netns" and args.boards == 2:
            a, b = netns.PREFIX + run_id + "a", netns.PREFIX + run_id + "b"
            run.namespaces = {"main": a, "legs": b}
            run.namespace = a
            addr_a, addr_b = netns.create_pair(a, b)
            run.lcm_url = netns.lcm_url(ttl=1)
            legs_ns = b
            where = (
                f"two network namespaces joined by veth: {a} ({addr_a}: supervisor, terrain, recorder) "
                f"and {b} ({addr_b}: legs 1-6)"
            )
        elif mode == "netns":
            run.namespace = netns.PREFIX + run_id
            run.namespaces = {"main": run.namespace}
            netns.create(run.namespace)
            where = netns.describe_mode(mode, run.namespace)
        elif mode == "userns":
            holder = netns.Holder()
            run.holder_pid = holder.pid
            run.pids["holder"] = holder.pid
            where = netns.describe_mode(mode, holder_pid=holder.pid)
        else:
            where = netns.describe_mode(mode)
            ui.warn("--host-network: the set runs on the host network (ttl=0), not in a private namespace")
        os.makedirs(runs.requests_dir(run_id), exist_ok=True)
        run.save()
        ui.info(f"set {run_id}: {where}; LCM {run.lcm_url}")
        ui.info(f"logs of every process: {paths.rel(out_dir)}/NAME.log  (join with --run {run_id})")
        runs.enter(run)

        # ------------------------------------------------------------ processes
        pset.start_monitor(at=[f["t"] for f in faults])
        pset.t_start = time.monotonic()
        url = ["--lcm-url", run.lcm_url]
        bd = _bin_dir()
        rec = [os.path.join(bd, "asv_recorder"), *url]
        if args.trace:
            rec += ["--trace", args.trace]
        if args.log:
            rec += ["--log", args.log]
        if not args.lockstep:
            rec.append("--no-ack")
        summary_json = os.path.join(out_dir, "recorder_summary.json")
        rec += ["--summary-json", summary_json]
        stats_json = os.path.join(out_dir, "supervisor_stats.json")
        sup = [os.path.join(bd, "asv_supervisor"), *url]
        if args.scenario:
            sup += ["--scenario", args.scenario]
        sup += _clock_args(args) + ["--start-timeout", repr(args.start_timeout + 5), "--stats-json", stats_json]
        if args.auto_resume:
            sup.append("--auto-resume")
        if args.miss_limit != 2:
            sup += ["--miss-limit", str(args.miss_limit)]
        if args.no_containment:
            sup.append("--no-containment")
            ui.warn("--no-containment: faults are detected but the vehicle keeps walking (tests only)")
        veh = [os.path.join(bd, "asv_vehicle"), *url] + ([] if args.lockstep else ["--no-ack"])
        acks = ["recorder", "vehicle"]
        if args.display:
            disp = [
                os.path.join(bd, DISPLAY_BINARY),
                *url,
                "--keep-running",
                "--quiet",
                "--latest",
                os.path.join(out_dir, "latest.png"),
            ]
            if args.video:
                disp += ["--mp4", args.video]
            if args.lockstep:
                disp.append("--lockstep")
                acks.append("display")
        if args.lockstep:
            for a in acks:
                sup += ["--ack", a]
        sup += [
            "--wait-for",
            ",".join([*LEGS, "recorder", "terrain", "vehicle"] + (["display"] if args.display else [])),
        ]

        pset.spawn("terrain", [os.path.join(bd, "asv_terrain_model"), *url])
        pset.spawn("recorder", rec, stdout_path=os.path.join(out_dir, "recorder.out"))
        leg_extra = ["--allow-fault-injection"] if args.allow_fault_injection else []
        if args.miss_limit != 2:
            leg_extra += ["--miss-limit", str(args.miss_limit)]
        pset.leg_cmd = lambda i: [os.path.join(bd, "asv_leg_controller"), "--leg", str(i), *url, *leg_extra]
        pset.legs_ns = legs_ns
        for i in range(1, 7):
            pset.spawn_leg(i)
        pset.spawn("vehicle", veh)
        if args.display:
            pset.spawn("display", disp)
        pset.spawn("supervisor", sup)
        run.save()

        status = _supervise(pset, args, run, faults)
        return status
    except Interrupted:
        status = 130
        raise
    finally:
        try:
            pset.line.clear()
            pset.stop("SIGTERM to the remaining processes" if pset.alive() else None)
            if holder is not None:
                holder.terminate()
            try:
                netns.join_path(f"/proc/self/fd/{pset.home_ns}")
            except OSError:
                pass
            os.close(pset.home_ns)
            for ns in run.all_namespaces():
                if not netns.delete(ns):
                    ui.warn(f"could not delete network namespace {ns}")
            run.remove()
        finally:
            for s, h in old_handlers.items():
                signal.signal(s, h)
        _finish(pset, args, run, options, status)


def _supervise(pset, args, run, faults=()):
    """The main loop: heartbeats at start, progress, events, deaths and restarts, scenario faults,
    requests (./asv fault restart), the end. Returns the status."""
    faults = list(faults)
    t0 = pset.t_start
    expected = ["supervisor", *LEGS, "terrain", "recorder", "vehicle"] + (["display"] if args.display else [])
    all_seen = False
    sup = pset.children["supervisor"]
    rec = pset.children["recorder"]
    finishing_since = None
    sup_failure = None  # the supervisor finished its run (KIND_RUN_FINISHED) but exited 1: why
    while True:
        if pset.signals:
            pset.line.message(ui.info, "interrupted: stopping every process ...")
            pset.stop()
            raise Interrupted("interrupted")
        pset.read_monitor(0.05)
        now = time.monotonic()
        if not all_seen:
            missing = [n for n in expected if n not in pset.seen]
            if not missing:
                all_seen = True
                pset.line.message(
                    ui.info,
                    f"all {len(expected)} processes are up (heartbeats "
                    f"after {now - t0:.1f} s): "
                    + ", ".join(f"{n}={pset.children[n].pid}" for n in expected)
                    + f", monitor={pset.monitor.pid}",
                )
            elif now - t0 > args.start_timeout:
                dead = [c for c in pset.children.values() if c.poll() is not None and c.name != "supervisor"]
                _report_dead(pset, dead)
                raise Failure(f"no HEARTBEAT within {args.start_timeout:g} s from: " + ", ".join(missing))
        # deaths
        if (
            sup.poll() is not None
            and finishing_since is None
            and sup.p.returncode == 1
            and all_seen
            and _finished_run(pset)
        ):
            # not a death: the run finished, the supervisor reports a failure (a leg still faulty, ...)
            sup_failure = _sup_failure(sup)
            finishing_since = now
            sup.expected_exit = True
            pset.sup_gone = True
            pset.line.message(ui.error, f"the supervisor finished its run but reports a failure: {sup_failure}")
        if sup.poll() is not None and finishing_since is None:
            if sup.p.returncode != 0:
                t_death = now
                pset.sup_gone = True
                _report_dead(pset, [sup])
                if sup.p.returncode == 2:
                    raise UsageError("asv_supervisor refused its options (see above)")
                if all_seen:
                    pset.event(KIND_PROCESS_DIED, SEV_ERROR, 0, f"supervisor (pid {sup.pid}) died: {sup.status_text()}")
                    pset.line.message(
                        ui.info, f"the supervisor died: waiting (at most {HOLD_WAIT:g} s) for every leg to hold ..."
                    )
                    pset.wait_for_hold(t_death)
                raise Failure(f"supervisor ended with {sup.status_text()}")
            if finishing_since is None:
                finishing_since = now
                sup.expected_exit = True
                pset.sup_gone = True
        for c in list(pset.children.values()):
            if c is sup or c.poll() is None or c.handled:
                continue
            if c.name in LEGS and finishing_since is None and all_seen:
                pset.leg_died(c)
                continue
            if c is rec and c.p.returncode == 0:
                if finishing_since is not None:
                    continue
                # the recorder ends on the supervisor's KIND_RUN_FINISHED: the supervisor follows
                if _wait([sup], 3.0, pset) and sup.p.returncode == 0:
                    finishing_since = now
                    continue
                if sup.poll() == 1 and _finished_run(pset):
                    continue  # handled at the top of the next round (the run finished)
            _report_dead(pset, [c])
            if c is rec and c.p.returncode == 0:
                raise Failure("the recorder ended before the supervisor's last tick")
            raise Failure(f"{c.name} (pid {c.pid}) died unexpectedly: {c.status_text()}")
        if finishing_since is None:
            pset.due_restarts()
            pset.run_scenario_faults(faults)
            pset.handle_requests()
        if finishing_since is not None:
            if rec.poll() is not None:
                pset.read_monitor(0.05)
                deadline = time.monotonic() + 0.5
                while pset.faulty and time.monotonic() < deadline:  # a late KIND_LEG_RECOVERED
                    pset.read_monitor(0.05)
                if pset.down:
                    raise Failure(
                        "the run ended with leg(s) "
                        + ", ".join(map(str, sorted(pset.down)))
                        + " still down (not restarted)"
                    )
                if pset.faulty:
                    raise Failure(
                        "the run ended with leg(s) "
                        + ", ".join(map(str, sorted(pset.faulty)))
                        + " still faulty (KIND_LEG_FAULT without KIND_LEG_RECOVERED)"
                    )
                if sup_failure:
                    raise Failure(f"asv_supervisor ended with exit status 1 after its last tick: {sup_failure}")
                return 0
            if now - finishing_since > RECORDER_WAIT:
                raise Failure(f"the recorder did not finish within {RECORDER_WAIT:g} s of the supervisor's end")
        if all_seen:
            pset.line.show(pset.progress_text())


def _finished_run(pset, wait=0.3):
    """Whether the supervisor's KIND_RUN_FINISHED has come (waits up to `wait` s for the monitor)."""
    deadline = time.monotonic() + wait
    while not pset.finished_event and time.monotonic() < deadline:
        pset.read_monitor(0.05)
    return pset.finished_event


def _sup_failure(sup):
    """The supervisor's own words for its failure (its log's last FAILED line), or its status."""
    try:
        with open(sup.log, errors="replace") as f:
            lines = [ln.strip() for ln in f if "FAILED" in ln]
    except OSError:
        lines = []
    return lines[-1] if lines else sup.status_text()


def _report_dead(pset, dead):
    for c in dead:
        pset.line.message(
            ui.error,
            f"{c.name} (pid {c.pid}) ended with {c.status_text()}; its log {paths.rel(c.log)}:\n" + _tail(c.log),
        )


def _finish(pset, args, run, options, status):
    """Recorder summary to stdout, supervisor statistics, TRACE.json."""
    out = os.path.join(run.out_dir, "recorder.out")
    try:
        with open(out, errors="replace") as f:
            text = f.read()
    except OSError:
        text = ""
    if text:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
        sys.stdout.flush()
    stats = _load_json(os.path.join(run.out_dir, "supervisor_stats.json"))
    if stats:
        lat = stats.get("reply_latency_us") or {}
        parts = [
            f"{stats.get('ticks')} ticks",
            f"late leg states {stats.get('late_leg_states')}",
            f"late ticks {stats.get('late_ticks')}",
        ]
        if lat.get("samples"):
            parts.append(
                f"tick-to-sixth-reply latency p50 {lat.get('p50')} us, p99 {lat.get('p99')} us, max {lat.get('max')} us"
            )
        if stats.get("failure"):
            parts.append(f"failure: {stats['failure']}")
        ui.info("supervisor: " + ", ".join(parts))
    summary = _load_json(os.path.join(run.out_dir, "recorder_summary.json"))
    if args.trace:
        meta = {
            "version": _git_version(),
            "program": "asv up",
            "transport": run.lcm_url,
            "clock": run.clock,
            "scenario": options,
            "options": {
                "trace": args.trace,
                "log": args.log,
                "rate": args.rate,
                "duration": args.duration,
                "boards": args.boards,
                "namespace": run.mode,
                "run_id": run.id,
                "allow_fault_injection": args.allow_fault_injection,
                "auto_resume": args.auto_resume,
                "no_restart": args.no_restart,
                "restart_tries": args.restart_tries,
                "no_containment": args.no_containment,
            },
            "complete": status == 0,
            "summary": summary,
        }
        if stats is not None:
            meta["supervisor_stats"] = stats
        if pset.launcher_events:
            meta["launcher_faults"] = pset.launcher_events
        try:
            with open(args.trace + ".json", "w") as f:
                json.dump(meta, f, indent=2)
                f.write("\n")
        except OSError as e:
            ui.warn(f"cannot write {args.trace}.json: {e}")
    ui.info(f"set {run.id} stopped; logs in {paths.rel(run.out_dir)}/")


def _load_json(p):
    try:
        with open(p) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None
