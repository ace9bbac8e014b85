"""./asv channels: the channels of a running set (type, count, rate, size)."""

from .. import paths, proc, runs
from ..errors import UsageError

NAME = "channels"
ORDER = 27
HELP = "list the LCM channels of a running set (type, count, rate, size)"
DESCRIPTION = """\
Join a running set (./asv up; --run ID when two or more are running), listen for --seconds
(default 2) and print a table sorted by channel: channel, message type (matched by the 8-byte
fingerprint against the generated types; '?HEX' when unknown), count, rate [Hz], mean size [bytes],
kB/s."""


def add_arguments(p):
    runs.add_run_arguments(p)
    p.add_argument("--seconds", type=float, default=2.0, metavar="S", help="listening time (default 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def run(args):
    if not (args.seconds > 0 and args.seconds <= 3600):
        raise UsageError(f"--seconds must be in (0, 3600], not {args.seconds:g}")
    env = runs.quick_env()
    run_ = runs.select(args.run)
    runs.enter(run_)
    cmd = paths.module_cmd("lcm_tools.channels", "--lcm-url", run_.lcm_url, "--seconds", repr(args.seconds))
    if args.json:
        cmd.append("--json")
    return proc.run(cmd, env=env.child_env())
