"""./asv sim SCENARIO.json [...]: set-up + build, then run build/bin/asv_sim."""

import os

from .. import paths, proc, setup_env, ui
from ..errors import Failure, UsageError

NAME = "sim"
ORDER = 20
HELP = "run one scenario in the simulator (build/bin/asv_sim)"
DESCRIPTION = """\
Set up and build, then run build/bin/asv_sim SCENARIO.json with the given options. Options this
launcher does not know are passed on to asv_sim unchanged. asv_sim reports progress on stderr and its
summary on stdout; its exit status is this command's (0 ok, 1 failure, 2 bad scenario, 130 Ctrl-C)."""
PASSTHROUGH = True

SIM_BINARY = "asv_sim"


def add_arguments(p):
    p.add_argument("scenario", metavar="SCENARIO.json", help="the scenario file (see README.md)")
    p.add_argument("--trace", metavar="OUT.csv", help="write the per-tick trace CSV here")
    p.add_argument("--log", metavar="OUT.lcmlog", help="write an LCM log here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def check_scenario(path):
    if not os.path.exists(path):
        raise UsageError(f"scenario file not found: {path}")
    if not os.path.isfile(path):
        raise UsageError(f"scenario is not a file: {path}")
    if not os.access(path, os.R_OK):
        raise UsageError(f"scenario file is not readable: {path}")


def sim_binary():
    exe = paths.binary(SIM_BINARY)
    if not os.access(exe, os.X_OK):
        raise Failure(f"{paths.rel(exe)} was not built (the build has no target {SIM_BINARY})")
    return exe


def sim_command(scenario, trace=None, log=None, quiet=False, extra=()):
    cmd = [sim_binary(), scenario]
    for flag, value in (("--trace", trace), ("--log", log)):
        if value:
            parent = os.path.dirname(os.path.abspath(value))
            os.makedirs(parent, exist_ok=True)
            cmd += [flag, value]
    if quiet:
        cmd.append("--quiet")
    return cmd + list(extra)


def run(args):
    check_scenario(args.scenario)
    env = setup_env.ensure()
    cmd = sim_command(args.scenario, args.trace, args.log, args.quiet, args.extra)
    status = proc.run(cmd, env=env.child_env())
    if status in (0, 1, 2, 130):
        return status
    ui.error(f"{SIM_BINARY} ended with {proc.describe_status(status)}")
    return 1
