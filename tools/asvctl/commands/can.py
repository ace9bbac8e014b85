"""./asv can monitor|log|dump|load|nodes: the CAN tools on a leg bus (docs/legbus-transports.md)."""

import json
import os

from .. import paths, proc, runs
from ..errors import Failure, UsageError

NAME = "can"
ORDER = 29
HELP = "CAN tools on the leg bus: monitor, log, dump, load, nodes (python-can, cantools, canopen)"
DESCRIPTION = """\
The CAN tools on a leg bus, inside a running set's network namespace (--run ID when several run;
the buses are those its run file records) or on a bus given with --bus-spec SPEC (then this command
must itself run inside a private network namespace: udp buses are refused on the host network).

  ./asv can monitor [--bus NAME]               cantools monitor, decoded with the DBC (curses; q quits)
  ./asv can log FILE.{asc,blf,log} --duration S [--bus NAME]   python-can's logger
  ./asv can dump [--bus NAME] [--count N] [--duration S] [--json]   decoded text, one frame a line
  ./asv can load [--bus NAME] [--window S] [--bitrate 1M] [--json]  load and latency per bus and frame
  ./asv can nodes [--bus NAME] [--duration S] [--json]   canopen: nodes by heartbeat, NMT state, EMCY

NAME is one of the run's buses (shared, or leg1 .. leg6 per leg); dump, load and nodes take every bus
of the run without --bus. --dbc FILE replaces legbus/asv_legbus.dbc. Every receiver counts the
datagrams python-can refuses ("refused datagrams: malformed N, ...") and keeps going."""

ACTIONS = ("monitor", "log", "dump", "load", "nodes")
# The run file's record of the leg buses (written by ./asv up): {"leg_buses": {NAME: SPEC, ...}}.
RUN_KEY = "leg_buses"


def add_arguments(p):
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    parsers = {}
    for action, help_ in (
        ("monitor", "cantools monitor on one bus"),
        ("log", "python-can's logger to FILE.asc / .blf / .log"),
        ("dump", "decoded text, one frame a line"),
        ("load", "measured load and latency per bus and frame"),
        ("nodes", "the canopen package's view: nodes, NMT states, EMCY history"),
    ):
        a = sub.add_parser(action, help=help_)
        runs.add_run_arguments(a)
        a.add_argument("--bus-spec", metavar="SPEC", help="a bus spec instead of a running set's bus")
        a.add_argument("--bus", metavar="NAME", help="one of the run's buses: shared, leg1 .. leg6")
        a.add_argument("--dbc", metavar="FILE", help="the DBC (default legbus/asv_legbus.dbc)")
        parsers[action] = a
    parsers["log"].add_argument("file", metavar="FILE")
    parsers["log"].add_argument("--duration", required=True, metavar="S", help="seconds to log")
    parsers["log"].add_argument("--force", action="store_true", help="overwrite FILE")
    parsers["dump"].add_argument("--count", metavar="N", help="stop after N frames")
    parsers["dump"].add_argument("--duration", metavar="S", help="stop after S seconds (default 10)")
    parsers["load"].add_argument("--window", metavar="S", help="measuring window (default 5 s)")
    parsers["load"].add_argument("--bitrate", metavar="RATE", help="500k or 1M (default 1M)")
    parsers["nodes"].add_argument("--duration", metavar="S", help="listening time (default 3 s)")
    for action in ("dump", "load", "nodes", "log"):
        parsers[action].add_argument("--json", action="store_true", help="JSON output")


def buses_of_run(run_):
    """{NAME: SPEC} from the run file (RUN_KEY); UsageError when it records none."""
    try:
        with open(runs.run_file(run_.id)) as f:
            record = json.load(f)
    except (OSError, ValueError) as e:
        raise Failure(f"run {run_.id}: cannot read its run file: {e}") from None
    buses = record.get(RUN_KEY)
    if not isinstance(buses, dict) or not buses:
        raise UsageError(
            f"run {run_.id} records no leg bus (started without --leg-bus?): give the bus with --bus-spec SPEC"
        )
    return {str(k): str(v) for k, v in buses.items()}


def choose(buses, name, action):
    if name:
        if name not in buses:
            raise UsageError(f"--bus {name}: the buses are {', '.join(sorted(buses))}")
        return {name: buses[name]}
    if action in ("monitor", "log") and len(buses) > 1:
        raise UsageError(f"{action} takes one bus: choose --bus from {', '.join(sorted(buses))}")
    return buses


def run(args):
    from ..can_tools import spec as specs

    if args.bus_spec:
        if args.run:
            raise UsageError("give either --run or --bus-spec, not both")
        if args.bus:
            raise UsageError("--bus names one of a running set's buses; with --bus-spec there is one bus")
        try:
            specs.parse(args.bus_spec)
        except specs.SpecError as e:
            raise UsageError(str(e)) from None
        buses = {"bus": args.bus_spec}
        env = runs.quick_env()
    else:
        env = runs.quick_env()
        run_ = runs.select(args.run)
        buses = choose(buses_of_run(run_), args.bus, args.action)
        runs.enter(run_)  # before any thread; the tool (a child) starts inside the namespace
    cmd = paths.module_cmd(f"can_tools.{args.action}")
    for name, spec in buses.items():
        cmd += ["--bus", f"{name}={spec}"]
    if args.dbc:
        if not os.path.isfile(args.dbc):
            raise UsageError(f"--dbc {args.dbc}: no such file")
        if args.action in ("monitor", "dump", "load"):
            cmd += ["--dbc", os.path.abspath(args.dbc)]
    if args.action == "log":
        path = os.path.abspath(args.file)
        if os.path.exists(path) and not args.force:
            raise UsageError(f"{paths.rel(path)} exists (--force overwrites it)")
        if not os.path.isdir(os.path.dirname(path)):
            raise UsageError(f"directory of {args.file} does not exist")
        cmd += [path, "--duration", args.duration]
    for opt in ("count", "duration", "window", "bitrate"):
        value = getattr(args, opt, None)
        if value is not None and not (args.action == "log" and opt == "duration"):
            cmd += [f"--{opt}", value]
    if getattr(args, "json", False):
        cmd.append("--json")
    # monitor reads the terminal (curses): it stays in the terminal's foreground process group
    return proc.run(cmd, env=env.child_env(), own_group=args.action != "monitor")
