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
(root: `ip netns add asv-ID`; otherwise an unprivileged user namespace, else the host network with
ttl=0): asv_terrain_model, asv_recorder, asv_leg_controller --leg 1..6, asv_supervisor. Waits until
every process has sent a HEARTBEAT, shows progress (simulation time, ticks/s, late leg states,
warnings) and prints EVENTs of severity WARNING/ERROR. At the end it prints the recorder's summary
and, with --trace, writes TRACE.json (run metadata) next to the trace.

Without --scenario the vehicle stands and waits for DRIVER_COMMAND until Ctrl-C (or --duration).
Other terminals join the running set with --run ID (./asv channels, ./asv log record, ...).
Each process's output is in out/up-ID/NAME.log.

--boards 2 emulates two boards: supervisor, terrain model and recorder in one namespace, the six
legs in another, joined by a veth pair (ttl=1). See docs/multi_board.md.

exit status: 0 the run completed, 1 a process failed or did not start, 2 bad flags or scenario,
130 Ctrl-C (every process is stopped; nothing is left running)."""

BINARIES = ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle")
DISPLAY_BINARY = "asv_display"
LEGS = [f"leg{i}" for i in range(1, 7)]
STOP_WAIT = 5.0          # seconds for SIGTERM before SIGKILL
RECORDER_WAIT = 10.0     # seconds for the recorder to finish after the supervisor's last tick
WARN_NAMES = {1: "CWV", 2: "DECEL", 4: "CLAMPED", 8: "LATE", 16: "UNSTABLE", 32: "JOINT_LIMIT", 64: "IK_DOMAIN"}
SEV_NAMES = {0: "INFO", 1: "WARNING", 2: "ERROR"}
MODE_NAMES = {0: "standing", 1: "walking", 2: "safe stop", 3: "fault"}
KIND_RUN_FINISHED = 20
_NEW_GROUP = {"process_group": 0} if sys.version_info >= (3, 11) else {"preexec_fn": os.setpgrp}
MONITOR = os.path.join(paths.TOOLS, "lcm_tools", "monitor.py")


def add_arguments(p):
    p.add_argument("--scenario", metavar="F", help="scenario file (README.md); without it: stand and "
                   "wait for DRIVER_COMMAND")
    clk = p.add_mutually_exclusive_group()
    clk.add_argument("--realtime", action="store_true", help="tick at the wall-clock rate (default)")
    clk.add_argument("--lockstep", action="store_true",
                     help="tick k+1 starts when every reply of tick k is in (deterministic trace)")
    p.add_argument("--rate", type=float, metavar="HZ", help="realtime tick rate (dt = 1/HZ)")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time [s] (shortens a scenario)")
    p.add_argument("--trace", metavar="F", help="trace CSV written by the recorder (+ F.json metadata)")
    p.add_argument("--log", metavar="F", help="LCM event log written by the recorder")
    p.add_argument("--display", action="store_true",
                   help="also start asv_display: realtime, it keeps out/up-ID/latest.png fresh for live "
                        "viewers; lockstep, it acknowledges every tick (lossless frames)")
    p.add_argument("--video", metavar="F.mp4",
                   help="with --display: the display also encodes its frames to this MP4 "
                        "(lossless in lockstep; realtime repeats frames to keep true speed)")
    p.add_argument("--no-rt-priority", action="store_true",
                   help="realtime clock as root: do not run the processes with SCHED_FIFO priority "
                        "(chrt -f 10; see docs/benchmarks.md)")
    p.add_argument("--boards", type=int, choices=(1, 2), default=1,
                   help="1: one namespace; 2: two namespaces joined by veth (multi-board emulation)")
    p.add_argument("--run-id", metavar="ID", help="the set's id (default: random 4 hex digits)")
    p.add_argument("--start-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for every process's first HEARTBEAT (default 10)")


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
        raise Failure("missing executable(s): " + ", ".join(os.path.join(paths.rel(d), b) for b in missing)
                      + " (not built? run ./asv build)")


def _rt_prefix(args):
    """Realtime as root: SCHED_FIFO priority 10 for every process of the set (chrt, util-linux).
    On 2 cores with nine processes the ordinary scheduler wakes a process milliseconds late under
    load; with SCHED_FIFO the 1 kHz late share fell from ~33 % to ~1 % (docs/benchmarks.md)."""
    if args.lockstep or args.no_rt_priority or os.geteuid() != 0:
        return []
    chrt = shutil.which("chrt")
    return [chrt, "-f", "10"] if chrt else []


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
        return None     # --check needs a scenario; the flags are checked by the supervisor at start
    cmd = [os.path.join(_bin_dir(), "asv_supervisor"), "--check", "--scenario", args.scenario]
    cmd += _clock_args(args)
    r = subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       env=env, text=True, start_new_session=True)
    if r.returncode == 2:
        msg = (r.stderr.strip() or r.stdout.strip() or "refused by asv_supervisor --check")
        raise UsageError(msg)
    if r.returncode != 0:
        raise Failure(f"asv_supervisor --check failed ({proc.describe_status(r.returncode if r.returncode >= 0 else 128 - r.returncode)}): "
                      + (r.stderr.strip() or r.stdout.strip()))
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


def _git_version():
    try:
        r = subprocess.run(["git", "-C", paths.ROOT, "describe", "--always", "--dirty"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, timeout=10)
        return r.stdout.strip() or "unknown"
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"


# -------------------------------------------------------------------------------------------- set

class Child:
    def __init__(self, name, cmd, log, popen):
        self.name, self.cmd, self.log, self.p = name, cmd, log, popen
        self.expected_exit = False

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
        if now - self.last < (1.0 if self.tty else 5.0):   # not a terminal: a line every 5 s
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
        self.children = {}          # name -> Child
        self.monitor = None
        self.buf = b""
        self.seen = {}              # heartbeat name -> pid
        self.status = {}
        self.events = {"WARNING": 0, "ERROR": 0}
        self.finished_event = False
        self.line = StatusLine()
        self.signals = []
        self.home_ns = None         # fd of the launcher's own network namespace
        self.rt_prefix = _rt_prefix(args)
        self._event_budget = {}

    # ---------------------------------------------------------------------------- signals
    def on_signal(self, signum, frame):
        self.signals.append(signum)
        if len(self.signals) >= 3:
            self.kill_all(signal.SIGKILL)

    # ---------------------------------------------------------------------------- spawning
    def spawn(self, name, cmd, stdout_path=None):
        if self.rt_prefix:
            cmd = self.rt_prefix + cmd
        log = os.path.join(self.run.out_dir, f"{name}.log")
        logf = open(log, "w")
        logf.write("$ " + " ".join(cmd) + "\n")
        logf.flush()
        out = logf
        if stdout_path:
            out = open(stdout_path, "w")
        try:
            p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=logf, env=self.env,
                                 close_fds=True, **_NEW_GROUP)
        except OSError as e:
            raise Failure(f"cannot start {name} ({cmd[0]}): {e.strerror or e}")
        finally:
            logf.close()
            if out is not logf:
                out.close()
        c = Child(name, cmd, log, p)
        self.children[name] = c
        self.run.pids[name] = p.pid
        return c

    def start_monitor(self):
        cmd = [paths.VENV_PYTHON, MONITOR, "--lcm-url", self.run.lcm_url, "--interval", "0.5"]
        err = open(os.path.join(self.run.out_dir, "monitor.log"), "w")
        try:
            self.monitor = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err,
                                            env=self.env, close_fds=True, **_NEW_GROUP)
        except OSError as e:
            raise Failure(f"cannot start the monitor ({paths.rel(MONITOR)}): {e}")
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
        raise Failure("the LCM monitor did not start (see "
                      f"{paths.rel(os.path.join(self.run.out_dir, 'monitor.log'))}):\n"
                      + _tail(os.path.join(self.run.out_dir, "monitor.log")))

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
        elif k == "status":
            self.status = m
        elif k == "event":
            sev = m.get("severity", 0)
            if m.get("code") == KIND_RUN_FINISHED:
                self.finished_event = True
            if sev >= 1:
                name = SEV_NAMES.get(sev, str(sev))
                self.events[name] = self.events.get(name, 0) + 1
                self.print_event(m, name)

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
        ev = f", events: {self.events['WARNING']} warnings {self.events['ERROR']} errors" \
            if (self.events["WARNING"] or self.events["ERROR"]) else ""
        return (f"{tt}  {s.get('ticks_per_s', 0):6.1f} ticks/s  late leg states {s.get('late_leg_states', 0)}"
                f"  {MODE_NAMES.get(s.get('mode'), '?')}  warnings {','.join(warn) or '-'}{ev}")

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
                _wait([sup], 2.0, self)
            for c in self.alive():
                _signal_group(c.pid, signal.SIGTERM)
            _wait(self.alive(), STOP_WAIT, self)
            for c in self.alive():
                self.line.message(ui.warn, f"{c.name} (pid {c.pid}) did not stop within {STOP_WAIT:g} s "
                                  "of SIGTERM: killing it (SIGKILL)")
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

    mode = netns.choose_mode()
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
    run = runs.Run(run_id, mode=mode, scenario=os.path.abspath(args.scenario) if args.scenario else None,
                   clock=clock, boards=args.boards, out_dir=out_dir)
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
            where = (f"two network namespaces joined by veth: {a} ({addr_a}: supervisor, terrain, recorder) "
                     f"and {b} ({addr_b}: legs 1-6)")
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
            ui.warn("no private network namespace is possible here: using the host network, ttl=0")
        run.save()
        ui.info(f"set {run_id}: {where}; LCM {run.lcm_url}")
        ui.info(f"logs of every process: {paths.rel(out_dir)}/NAME.log  (join with --run {run_id})")
        runs.enter(run)

        # ------------------------------------------------------------ processes
        pset.start_monitor()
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
        veh = [os.path.join(bd, "asv_vehicle"), *url] + ([] if args.lockstep else ["--no-ack"])
        acks = ["recorder", "vehicle"]
        if args.display:
            disp = [os.path.join(bd, DISPLAY_BINARY), *url, "--keep-running", "--quiet",
                    "--latest", os.path.join(out_dir, "latest.png")]
            if args.video:
                disp += ["--mp4", args.video]
            if args.lockstep:
                disp.append("--lockstep")
                acks.append("display")
        if args.lockstep:
            for a in acks:
                sup += ["--ack", a]
        sup += ["--wait-for", ",".join([*LEGS, "recorder", "terrain", "vehicle"] + (["display"] if args.display else []))]

        pset.spawn("terrain", [os.path.join(bd, "asv_terrain_model"), *url])
        pset.spawn("recorder", rec, stdout_path=os.path.join(out_dir, "recorder.out"))
        if legs_ns:
            netns.join_named(legs_ns)
        try:
            for i in range(1, 7):
                pset.spawn(f"leg{i}", [os.path.join(bd, "asv_leg_controller"), "--leg", str(i), *url])
        finally:
            if legs_ns:
                netns.join_named(run.namespace)
        pset.spawn("vehicle", veh)
        if args.display:
            pset.spawn("display", disp)
        pset.spawn("supervisor", sup)
        run.save()

        status = _supervise(pset, args, run)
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


def _supervise(pset, args, run):
    """The main loop: heartbeats at start, progress, events, deaths, the end. Returns the status."""
    t0 = pset.t_start
    expected = ["supervisor", *LEGS, "terrain", "recorder", "vehicle"] + (["display"] if args.display else [])
    all_seen = False
    sup = pset.children["supervisor"]
    rec = pset.children["recorder"]
    finishing_since = None
    while True:
        if pset.signals:
            pset.line.message(ui.info, "interrupted: stopping every process ...")
            pset.stop()
            raise Interrupted("interrupted")
        pset.read_monitor(0.1)
        now = time.monotonic()
        if not all_seen:
            missing = [n for n in expected if n not in pset.seen]
            if not missing:
                all_seen = True
                pset.line.message(ui.info, f"all {len(expected)} processes are up (heartbeats "
                                  f"after {now - t0:.1f} s): " + ", ".join(
                                      f"{n}={pset.children[n].pid}" for n in expected)
                                  + f", monitor={pset.monitor.pid}")
            elif now - t0 > args.start_timeout:
                dead = [c for c in pset.children.values() if c.poll() is not None and c.name != "supervisor"]
                _report_dead(pset, dead)
                raise Failure(f"no HEARTBEAT within {args.start_timeout:g} s from: " + ", ".join(missing))
        # deaths
        if sup.poll() is not None:
            if sup.p.returncode != 0:
                _report_dead(pset, [sup])
                if sup.p.returncode == 2:
                    raise UsageError("asv_supervisor refused its options (see above)")
                raise Failure(f"supervisor ended with {sup.status_text()}")
            if finishing_since is None:
                finishing_since = now
                sup.expected_exit = True
        for c in pset.children.values():
            if c is sup or c.poll() is None:
                continue
            if c is rec and c.p.returncode == 0:
                if finishing_since is not None:
                    continue
                # the recorder ends on the supervisor's KIND_RUN_FINISHED: the supervisor follows
                if _wait([sup], 3.0, pset) and sup.p.returncode == 0:
                    finishing_since = now
                    continue
            _report_dead(pset, [c])
            if c is rec and c.p.returncode == 0:
                raise Failure("the recorder ended before the supervisor's last tick")
            raise Failure(f"{c.name} (pid {c.pid}) died unexpectedly: {c.status_text()}")
        if finishing_since is not None:
            if rec.poll() is not None:
                pset.read_monitor(0.05)
                return 0
            if now - finishing_since > RECORDER_WAIT:
                raise Failure(f"the recorder did not finish within {RECORDER_WAIT:g} s of the supervisor's end")
        if all_seen:
            pset.line.show(pset.progress_text())


def _report_dead(pset, dead):
    for c in dead:
        pset.line.message(ui.error, f"{c.name} (pid {c.pid}) ended with {c.status_text()}; "
                          f"its log {paths.rel(c.log)}:\n" + _tail(c.log))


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
        parts = [f"{stats.get('ticks')} ticks", f"late leg states {stats.get('late_leg_states')}",
                 f"late ticks {stats.get('late_ticks')}"]
        if lat.get("samples"):
            parts.append(f"tick-to-sixth-reply latency p50 {lat.get('p50')} us, p99 {lat.get('p99')} us, "
                         f"max {lat.get('max')} us")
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
            "options": {"trace": args.trace, "log": args.log, "rate": args.rate, "duration": args.duration,
                        "boards": args.boards, "namespace": run.mode, "run_id": run.id},
            "complete": status == 0,
            "summary": summary,
        }
        if stats is not None:
            meta["supervisor_stats"] = stats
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
