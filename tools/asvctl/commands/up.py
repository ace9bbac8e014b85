"""./asv up: run the process set (one process per board, talking LCM udpm://) in a private namespace."""

import json
import os
import shutil
import signal
import time

from .. import faults as faultlib
from .. import netns, paths, process_set, run_report, runs, setup_env, ui
from ..errors import Failure, Interrupted, UsageError
from ..launcher import Launcher
from ..process_set import DISPLAY_BINARY, LEGS

NAME = "up"
ORDER = 25
HELP = "run the process set (supervisor, 6 leg controllers, terrain model, recorder) over LCM"
DESCRIPTION = """\
Set up and build, then start the process set of docs/processes.md in a private network namespace
(root: `ip netns add asv-ID`; otherwise an unprivileged user namespace; when neither is possible
it stops with exit 1, unless --host-network opts in to the host network with ttl=0):
asv_terrain_model, asv_recorder, asv_leg_controller --leg 1..6, asv_supervisor. Waits until every process has sent a HEARTBEAT, shows progress (simulation time, ticks/s, late leg states,
warnings) and prints EVENTs of severity WARNING/ERROR. At the end it prints the recorder's summary
and, with --trace, writes TRACE.json (run metadata) next to the trace.

Without --scenario the vehicle stands and waits for DRIVER_COMMAND until Ctrl-C (or --duration).
Other terminals join the running set with --run ID (./asv channels, ./asv log record, ...).
Each process's output is in out/up-ID/NAME.log.

--boards 2 emulates two boards: supervisor, terrain model and recorder in one namespace, the six
legs in another, joined by a veth pair (ttl=1). See docs/multi_board.md.

--leg-bus [SPEC] puts the CAN leg bus between the leg controllers and the vehicle's six actuator
boards (docs/legbus.md "In the process set"): SPEC udp (the default: the project's group and port
inside the set's namespace, ttl 0) or udp:GROUP:PORT; one asv_can_arbiter per udp bus (CAN timing,
the SYNC); or socketcan:IFACE where the kernel has SocketCAN (asv_can_arbiter only as the SYNC node:
the bus arbitrates; per-leg: IFACE, IFACE+1, ..., e.g. vcan0 .. vcan5). --leg-bus-topology
shared|per-leg, --leg-bus-bitrate 500k|1M (defaults shared, 1M); a scenario's "leg_bus":
{"topology": ..., "bitrate": ...} turns it on as well. A configuration the timing model refuses is
refused with its figures. Every bus's spec is printed and recorded in the run file ("leg_buses",
what ./asv can reads). With --boards 2 the vehicle and the arbiters run on the legs' board; the
supervisor and recorder reach the bus through each arbiter's ttl-1 mirror.

Faults (docs/fault_tolerance.md): a leg process that dies is restarted (same command line, its log
appended) after 0.2, 0.4, 0.8 s, at most --restart-tries times in a row per leg (a process that ran
10 s before it died starts its count afresh), each an EVENT
(KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED, process "launcher"); --no-restart leaves it to the
operator (./asv fault restart LEG). If the supervisor dies, the launcher waits (at most 3 s) until
every live leg reports holding, then restarts it the same way with --rebuild (it rebuilds from the
recorder's held BODY_STATE / LEG_COMMAND and the legs' states and walks on); with --no-restart (or its
tries used up) it stops the set and exits 1. A recorder that dies is restarted writing the next file
part (F.part002, ...: ./asv log export F --join). A scenario's "faults" list is
executed at its simulated times (signals to the leg processes, FAULT_INJECT through the LCM
monitor), each announced by an EVENT KIND_FAULT_INJECTED. ./asv fault injects by hand.

exit status: 0 the run completed (every fault recovered), 1 a process failed or did not start, a leg
could not be restarted or was still faulty at the end, or the supervisor died and was not restarted; 2 bad flags or
scenario; 130 Ctrl-C (every process is stopped; nothing is left running)."""

RECORDER_WAIT = 10.0  # seconds for the recorder to finish after the supervisor's last tick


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
    p.add_argument(
        "--max-tick-rate",
        type=float,
        metavar="HZ",
        help="lockstep: begin at most HZ ticks per second of wall clock (to watch it, or to let an outside tool "
        "keep up; the trace is the same)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="simulated time [s] (shortens a scenario)")
    p.add_argument("--trace", metavar="F", help="trace CSV written by the recorder (+ F.json metadata)")
    p.add_argument("--log", metavar="F", help="LCM event log written by the recorder")
    p.add_argument(
        "--plant",
        choices=("kinematic", "mujoco"),
        default="kinematic",
        help="mujoco: asv_vehicle also runs the physical plant (PLANT_STATE; the trace's plant group; "
        "docs/dynamics.md)",
    )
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
        "--display-arg",
        action="append",
        metavar="ARGS",
        help="with --display: more asv_display options, e.g. --display-arg '--map height --probes' (docs/display.md)",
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
    b = p.add_argument_group("the leg bus (docs/legbus.md)")
    b.add_argument(
        "--leg-bus",
        nargs="?",
        const="udp",
        metavar="SPEC",
        help="the CAN leg bus between the leg controllers and the actuator boards: udp (default: the "
        "project's group and port in the set's namespace, ttl 0, with an arbiter per bus) or udp:GROUP:PORT "
        "or socketcan:IFACE (where the kernel has SocketCAN)",
    )
    b.add_argument(
        "--leg-bus-topology",
        metavar="T",
        help="shared (default: one bus for the six legs) or per-leg (six buses, PORT .. PORT + 5)",
    )
    b.add_argument("--leg-bus-bitrate", metavar="R", help="500k or 1M (default 1M)")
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
        help="restarts in a row per process before a death is a failure (default 3; back-off 0.2, 0.4, 0.8 s, ...; "
        "a process that ran 10 s or more starts its count afresh)",
    )
    f.add_argument(
        "--reply-timeout-ms",
        type=int,
        default=None,
        metavar="MS",
        help="lockstep: how long a leg's state or an acknowledgement may take before the leg is faulty or the run "
        "fails (default 250); the legs' hold on silence and the heartbeat timeout are raised with it. Raise it on a "
        "machine so loaded that a process stalls for longer (the trace does not depend on it)",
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
        "--command-key",
        metavar="FILE",
        help="authenticated commands: the supervisor takes DRIVER_COMMAND, the legs FAULT_INJECT and the vehicle "
        "CAN_FAULT_INJECT only signed with the key in FILE (mode 0600; ./asv keygen FILE writes one); ./asv drive "
        "and ./asv fault sign with --command-key FILE, the scenario's faults are signed (docs/security.md)",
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
    mtr = getattr(args, "max_tick_rate", None)
    if mtr is not None:
        if not args.lockstep:
            raise UsageError("--max-tick-rate goes with --lockstep (a realtime set ticks at --rate)")
        if not (mtr >= 0.01 and mtr <= 100000):
            raise UsageError(f"--max-tick-rate must be in [0.01, 100000] Hz, not {mtr:g}")
    if args.duration is not None and not (args.duration > 0 and args.duration < 1e7):
        raise UsageError(f"--duration must be a positive number of seconds, not {args.duration:g}")
    if not (args.start_timeout > 0 and args.start_timeout < 3600):
        raise UsageError(f"--start-timeout must be in (0, 3600) s, not {args.start_timeout:g}")
    rto = getattr(args, "reply_timeout_ms", None)
    if rto is not None:
        if not args.lockstep:
            raise UsageError("--reply-timeout-ms goes with --lockstep (a realtime set misses ticks instead)")
        if not 1 <= rto <= 600000:
            raise UsageError(f"--reply-timeout-ms must be 1 .. 600000, not {rto}")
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
    if getattr(args, "command_key", None):
        from ..lcm_tools import command_auth

        try:
            command_auth.load_key(args.command_key)
        except command_auth.CommandKeyError as e:
            raise UsageError(str(e)) from None
        args.command_key = os.path.abspath(args.command_key)
    if args.video and not args.display:
        raise UsageError("--video needs --display")
    if args.display_arg and not args.display:
        raise UsageError("--display-arg needs --display")
    if args.video and os.path.isdir(args.video):
        raise UsageError(f"--video {args.video} is a directory")


def _check_binaries(args, leg_bus=False):
    d = _bin_dir()
    names = process_set.BINARIES + ((DISPLAY_BINARY,) if args.display else ())
    names += process_set.LEG_BUS_BINARIES if leg_bus else ()
    missing = process_set.missing_binaries(d, names)
    if missing:
        raise Failure(
            "missing executable(s): "
            + ", ".join(os.path.join(paths.rel(d), b) for b in missing)
            + " (not built? run ./asv build)"
        )


def _clock_args(args):
    out = ["--lockstep"] if args.lockstep else ["--realtime"]
    if args.rate is not None:
        out += ["--rate", repr(args.rate)]
    if getattr(args, "max_tick_rate", None) is not None:
        out += ["--max-tick-rate", repr(args.max_tick_rate)]
    if args.duration is not None:
        out += ["--duration", repr(args.duration)]
    return out


def _scenario(args, env):
    """The scenario as asv_supervisor --check parsed it (None without --scenario), its faults
    (faults.scenario_faults) and the vocabulary; applies the scenario's "auto_resume": true and
    "auto_restart": false, and implies --allow-fault-injection for faults carried by FAULT_INJECT."""
    vocab = faultlib.vocabulary(_bin_dir(), env)
    if not args.scenario:
        return None, [], vocab
    options = faultlib.check_scenario(args.scenario, _clock_args(args), _bin_dir(), env)
    faults = faultlib.scenario_faults(options, vocab)
    for note in apply_scenario_options(args, options, faults, vocab):
        ui.info(note)
    if faults:
        ui.info(
            f"scenario faults ({len(faults)}), executed at simulated time: "
            + "; ".join(f"t={f['t']:g} {faultlib.describe(f, vocab)}" for f in faults)
        )
    return options, faults, vocab


def apply_scenario_options(args, options, faults, vocab):
    """The options a scenario sets for ./asv up (args changed in place); returns what was applied."""
    notes = []
    if options.get("auto_resume") is True and not args.auto_resume:
        args.auto_resume = True
        notes.append('the scenario says "auto_resume": true: --auto-resume')
    if options.get("auto_restart") is False and not args.no_restart:
        args.no_restart = True
        notes.append('the scenario says "auto_restart": false: --no-restart')
    if faultlib.needs_injection(faults, vocab) and not args.allow_fault_injection:
        args.allow_fault_injection = True
        kinds = "/".join(k.name for k in vocab.injected())
        notes.append(f"the scenario injects {kinds} faults: implying --allow-fault-injection")
    return notes


# ------------------------------------------------------------------------------------------ leg bus

REPLY_TIMEOUT_MS = 250.0  # the supervisor's --reply-timeout-ms (its default; ./asv up does not change it)


def scenario_leg_bus(args, options):
    """The scenario's "leg_bus" object ({"topology": ..., "bitrate": ...}) or None: as asv_supervisor --check
    printed it, else from the scenario file itself. UsageError naming the file and field when it is not an
    object of those keys."""
    if not args.scenario:
        return None
    lb = (options or {}).get("leg_bus")
    if lb is None:
        try:
            with open(args.scenario) as f:
                lb = json.load(f).get("leg_bus")
        except (OSError, ValueError, AttributeError):
            lb = None  # asv_supervisor --check has read the file; what it did not print is not there
    if lb is None:
        return None
    where = f'{args.scenario}: "leg_bus"'
    if not isinstance(lb, dict):
        raise UsageError(f'{where} must be an object {{"topology": "shared"|"per-leg", "bitrate": "500k"|"1M"}}')
    for key, value in lb.items():
        accepted = {"topology": process_set.TOPOLOGIES, "bitrate": process_set.BITRATES}.get(key)
        if accepted is None:
            raise UsageError(f'{where}: unknown key "{key}" (accepted: topology, bitrate)')
        if value not in accepted:
            raise UsageError(f'{where}.{key} {json.dumps(value)}: accepted are {", ".join(accepted)}')
    return lb


def tick_of(args, options):
    """The set's tick [s]: 1/--rate, else the scenario's dt, else the supervisor's default 0.01 s."""
    if args.rate is not None:
        return 1.0 / args.rate
    dt = (options or {}).get("dt")
    return float(dt) if isinstance(dt, (int, float)) and dt > 0 else 0.01


def leg_bus_plan(args, options, env):
    """The set's leg buses (process_set.LegBuses) or None: from --leg-bus or the scenario's "leg_bus"; the
    timing model's refusal (with its figures) is a UsageError."""
    lb = scenario_leg_bus(args, options)
    if args.leg_bus is None and lb is None:
        for flag, value in (("--leg-bus-topology", args.leg_bus_topology), ("--leg-bus-bitrate", args.leg_bus_bitrate)):
            if value is not None:
                raise UsageError(f"{flag} goes with --leg-bus (or a scenario with \"leg_bus\")")
        return None
    lb = lb or {}
    topology = args.leg_bus_topology or lb.get("topology") or "shared"
    bitrate = args.leg_bus_bitrate or lb.get("bitrate") or "1M"
    buses = process_set.LegBuses(args.leg_bus or "udp", topology, bitrate, args.boards)
    rate = 1.0 / tick_of(args, options)
    refusal = process_set.timing_check(_bin_dir(), topology, bitrate, rate, env)
    if refusal:
        raise UsageError(
            f"the leg bus is refused by its timing model (topology {topology}, {bitrate}, {rate:g} Hz tick; "
            f"docs/legbus.md \"Timing model\"):\n{refusal}"
        )
    return buses


# ------------------------------------------------------------------------------------------- run()


def run(args):
    _check_flags(args)
    # ASV_UP_NO_BUILD=1 (tests, after ./asv test has built): use the binaries as they are
    env = runs.quick_env() if os.environ.get("ASV_UP_NO_BUILD") == "1" else setup_env.ensure()
    child_env = env.child_env()
    _check_binaries(args, leg_bus=args.leg_bus is not None)
    options, faults, vocab = _scenario(args, child_env)
    if args.leg_bus is None and scenario_leg_bus(args, options) is not None:
        _check_binaries(args, leg_bus=True)
    buses = leg_bus_plan(args, options, child_env)
    args.leg_bus_on = buses is not None  # the vehicle and the arbiters are control processes (rt_prefix)
    args.terrain_on = bool((options or {}).get("terrain"))  # the vehicle is a control process (docs/terrain.md)
    if buses is None:
        on_bus = [f for f in faults if vocab.kinds[f["fault"]].leg_bus]
        if on_bus:
            f = on_bus[0]
            raise UsageError(
                f"{args.scenario}: faults[{f['i']}]: {f['fault']} acts on the leg bus, and this set has none "
                '(start it with ./asv up --leg-bus, or give the scenario a "leg_bus" key)'
            )

    mode = netns.choose_mode(host_network=args.host_network)
    if args.boards == 2 and mode != "netns":
        raise UsageError("--boards 2 needs root (two named network namespaces joined by veth)")
    if buses is not None and mode == "host" and buses.arbitrated:
        raise UsageError(
            "--leg-bus over udp needs the set's private network namespace: a udp leg bus is refused on the "
            "host network (drop --host-network)"
        )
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
        leg_buses=buses.record() if buses else None,
        command_auth=bool(getattr(args, "command_key", None)),
    )
    pset = Launcher(args, child_env, run, vocab)
    holder = None
    old_handlers = {}
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        old_handlers[s] = signal.signal(s, pset.on_signal)
    home_ns = os.open("/proc/self/ns/net", os.O_RDONLY | os.O_CLOEXEC)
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
        if buses is not None:
            _announce_buses(buses)
        runs.enter(run)
        if legs_ns:
            pset.procs.home = netns.path(run.namespace)  # back to the main board after a leg's spawn

        # ------------------------------------------------------------ processes
        pset.start_monitor(at=[f["t"] for f in faults])
        pset.t_start = time.monotonic()
        rec = []
        if args.trace:
            rec += ["--trace", args.trace]
        if args.log:
            rec += ["--log", args.log]
        if not args.lockstep:
            rec.append("--no-ack")
        rec += ["--summary-json", os.path.join(out_dir, "recorder_summary.json")]
        if (options or {}).get("period_law", "listing") != "listing" or (options or {}).get("steering_law"):
            rec.append("--law-group")  # the trace's law group (docs/trace_format.md)
        if (options or {}).get("dynamics"):
            rec.append("--dynamics")  # the trace's dyn group (docs/trace_format.md; the supervisor reads the key)
            veh_dynamics = ["--dynamics"]  # with the leg bus: the load frames from DYNAMICS (docs/dynamics.md)
        else:
            veh_dynamics = []
        sup = ["--scenario", args.scenario] if args.scenario else []
        sup += _clock_args(args)
        sup += [
            "--start-timeout",
            repr(args.start_timeout + 5),
            "--stats-json",
            os.path.join(out_dir, "supervisor_stats.json"),
        ]
        if args.auto_resume:
            sup.append("--auto-resume")
        if args.miss_limit != 2:
            sup += ["--miss-limit", str(args.miss_limit)]
        if getattr(args, "reply_timeout_ms", None) is not None:  # lockstep only (_check_flags)
            sup += ["--reply-timeout-ms", str(args.reply_timeout_ms)]
            sup += ["--heartbeat-timeout-ms", str(max(350, args.reply_timeout_ms + 100))]
        if args.no_containment:
            sup.append("--no-containment")
            ui.warn("--no-containment: faults are detected but the vehicle keeps walking (tests only)")
        veh = ([] if args.lockstep else ["--no-ack"]) + veh_dynamics
        leg_bus_extra = []
        arbiters = []
        if buses is not None:
            dt = tick_of(args, options)
            # lockstep: the legs wait for feedback at most half the supervisor's reply timeout, the arbiter's
            # SYNC at most 0.4 of it (the rest is the SYNC's, the servo's and the feedback's); realtime: SYNC at
            # half the tick, the legs wait at most 0.9 of the tick
            wait_ms = REPLY_TIMEOUT_MS / 2 if args.lockstep else 0.9 * dt * 1000
            # --dt: the corrupt-feedback rule's N (docs/legbus.md "Faults"), as asv_sim derives it
            leg_bus_extra = buses.options() + ["--feedback-wait-ms", f"{wait_ms:g}", "--dt", repr(dt)]
            veh += buses.options() + ["--dt", repr(dt)]
            if args.allow_fault_injection:
                veh.append("--allow-fault-injection")  # asv_vehicle runs the boards: it obeys CAN_FAULT_INJECT
            arbiters = buses.arbiter_commands(_bin_dir(), args.lockstep, 0.4 * REPLY_TIMEOUT_MS, 1.0 / dt)
            # the supervisor hears the buses (the ESTOP), the recorder logs their frames and writes the trace's bus group
            for extra in (sup, rec):
                extra += buses.options(main_board=legs_ns is not None)
        if args.plant == "mujoco":  # the physical plant (docs/dynamics.md): it steps one tick per BODY_STATE
            veh += ["--plant", "mujoco"] + ([] if "--dt" in veh else ["--dt", repr(tick_of(args, options))])
            rec += ["--plant", "mujoco"]
        acks = ["recorder", "vehicle"]
        ter = []
        if (options or {}).get("terrain"):  # the true terrain (docs/terrain.md): the vehicle's ground, the map's source
            ter = ["--scenario", args.scenario] + ([] if args.lockstep else ["--no-ack"])
            veh += ["--scenario", args.scenario]
            acks.append("terrain")  # lockstep: the map of tick k is out before LEG_COMMAND k+1
            # the legs keep the map and touch down by the vehicle's GROUND_CONTACT k (before its TICK_ACK k, so before
            # LEG_COMMAND k+1: the vehicle is in the wait list already)
            leg_terrain = ["--terrain"]
        else:
            leg_terrain = []
        disp = None
        if args.display:
            disp = ["--keep-running", "--quiet", "--latest", os.path.join(out_dir, "latest.png")]
            if args.video:
                disp += ["--mp4", args.video]
            # the scenario's terrain as the ground, the dynamics estimate's forces live (docs/display.md)
            if (options or {}).get("terrain"):
                disp += ["--scenario", args.scenario]
            if (options or {}).get("dynamics"):
                disp.append("--forces")
            for extra in args.display_arg or []:
                disp += extra.split()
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
        leg_extra = ["--allow-fault-injection"] if args.allow_fault_injection else []
        leg_extra += leg_terrain
        if (options or {}).get("swing_profile", "listing") != "listing":  # docs/dynamics.md "A smooth swing"
            leg_extra += ["--swing-profile", options["swing_profile"]]
        if args.miss_limit != 2:
            leg_extra += ["--miss-limit", str(args.miss_limit)]
        if getattr(args, "reply_timeout_ms", None) is not None:
            leg_extra += ["--hold-timeout-ms", str(args.reply_timeout_ms)]
        leg_extra += leg_bus_extra
        if getattr(args, "command_key", None):  # authenticated commands (docs/security.md)
            for extra in (sup, leg_extra, veh):
                extra += ["--command-key", args.command_key]
        commands = process_set.set_commands(
            _bin_dir(),
            run.lcm_url,
            terrain=ter,
            recorder=rec,
            legs=leg_extra,
            vehicle=veh,
            display=disp,
            supervisor=sup,
        )
        # the arbiters first (the actuator boards' boot-up heartbeats go through them); with --boards 2 they
        # and the vehicle (the actuator boards) run on the legs' board, so the actuator traffic stays there
        on_legs_board = set(LEGS) | ({"vehicle"} if buses is not None else set())
        for name, cmd in arbiters:
            pset.spawn(name, cmd, namespace=legs_ns)
        for name, cmd in commands:
            if name == "recorder":
                pset.spawn(name, cmd, stdout_path=os.path.join(out_dir, "recorder.out"))
            else:
                pset.spawn(name, cmd, namespace=legs_ns if name in on_legs_board else None)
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
                netns.join_path(f"/proc/self/fd/{home_ns}")
            except OSError:
                pass
            os.close(home_ns)
            for ns in run.all_namespaces():
                if not netns.delete(ns):
                    ui.warn(f"could not delete network namespace {ns}")
            run.remove()
        finally:
            for s, h in old_handlers.items():
                signal.signal(s, h)
        run_report.finish(args, run, options, status, pset.launcher_events)


def _announce_buses(buses):
    """Every bus's full spec (BusSpec::canonical()), as the run file records it."""
    for name, spec in buses.canonical().items():
        ui.info(
            f"leg bus {name}: {spec} ({buses.topology}, {buses.bitrate}bit/s"
            + (", through asv_can_arbiter" if buses.arbitrated else "")
            + ")"
        )
    if buses.mirrors:
        for name, spec in buses.record().items():
            ui.info(f"leg bus {name} on the main board (the arbiter's ttl-1 mirror): {spec}")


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
                if all_seen and pset.supervisor_died(sup, t_death):  # restarted, rebuilding (launcher.py)
                    sup.handled = True
                    sup = pset.children["supervisor"]
                    pset.sup_gone = False
                    continue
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
            if c is rec and c.p.returncode != 0 and finishing_since is None and all_seen and pset.recorder_died(c):
                rec = pset.children["recorder"]  # restarted, writing the next part (launcher.py)
                continue
            if c is rec and c.p.returncode == 0:
                if finishing_since is not None:
                    continue
                # the recorder ends on the supervisor's KIND_RUN_FINISHED: the supervisor follows
                if process_set.wait_for([sup], 3.0, pset.interrupted) and sup.p.returncode == 0:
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
            f"{c.name} (pid {c.pid}) ended with {c.status_text()}; its log {paths.rel(c.log)}:\n"
            + process_set.tail(c.log),
        )
