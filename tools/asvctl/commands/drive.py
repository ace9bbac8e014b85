"""./asv drive [--run ID]: the curses drive console (tools/lcm_tools/drive_console.py) on a running set."""

import os
import sys

from .. import paths, setup_env
from ..errors import Failure, UsageError

NAME = "drive"
ORDER = 55
HELP = "drive a running set (./asv up) from a curses console: keys -> DRIVER_COMMAND, live status"
DESCRIPTION = """\
Join a running set (the one `./asv up` started; --run ID when there are several) and run the drive
console in this terminal: a live status block from BODY_STATE, LEG_STATE_1..6 and EVENT (simulation
time, gait, mode, pose, ordered vs actual rates, period, each leg's sub-phase and foot, warnings, the
last events) and keys that drive the vehicle.

The console starts by watching only; the first driving key takes over and from then on it publishes
DRIVER_COMMAND (source "drive", seq rising) at 20 Hz, always the whole ordered input, clamped to the
driver ranges. A set started with ./asv up --command-key takes DRIVER_COMMAND only signed: give the same key
with --command-key FILE (the console then publishes on DRIVER_COMMAND_SIGNED; docs/security.md).

  wave gait: w/s vx +-0.1 m/s, a/d vy +-0.1 m/s (a = left), q/e wz +-0.05 rad/s (q = left turn)
  FTL:       w/s speed +-0.1 m/s, a/d heading +-0.025 rad (a = left)
  g other gait (sent with reset)   r reset in the current gait   space stop
  ! ESTOP: NMT "stop all nodes" on the set's leg bus (python-can; r releases it)
  x or Esc quit: publishing stops; the vehicle keeps the last command

See docs/drive.md."""


def add_arguments(p):
    from .. import runs  # imported here: ./asv works for every other command even without it

    runs.add_run_arguments(p)
    p.add_argument(
        "--source", default="drive", metavar="NAME", help="source name written into DRIVER_COMMAND (default: drive)"
    )
    p.add_argument("--command-key", metavar="FILE", help="sign DRIVER_COMMAND with the key in FILE (docs/security.md)")


def console_command(lcm_url, title, source="drive", leg_buses=None, command_key=None):
    cmd = paths.module_cmd("lcm_tools.drive_console", "--lcm-url", lcm_url, "--title", title, "--source", source)
    if command_key:
        cmd += ["--command-key", command_key]
    for name, spec in (leg_buses or {}).items():  # the emergency key's buses (docs/drive.md)
        cmd += ["--leg-bus", f"{name}={spec}"]
    return cmd


def leg_buses_of(run_):
    """The set's leg buses from its run file ({NAME: SPEC}; {} when it has none)."""
    import json

    from .. import runs

    try:
        with open(runs.run_file(run_.id)) as f:
            buses = json.load(f).get("leg_buses")
    except (OSError, ValueError):
        return {}
    return {str(k): str(v) for k, v in buses.items()} if isinstance(buses, dict) else {}


def run(args):
    from .. import runs

    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        raise UsageError("./asv drive needs a terminal (run it in a terminal, or under tmux)")
    if not args.source or len(args.source.encode()) > 23:
        raise UsageError("--source must be 1..23 bytes")
    env = setup_env.ensure(build=False)  # before joining the namespace: set-up may need the network
    if not os.path.isdir(os.path.join(paths.BUILD, "lcmgen", "asv")):
        raise Failure(f"{paths.rel(paths.BUILD)}/lcmgen/asv is missing: run ./asv build")
    run_ = runs.select(getattr(args, "run", None))
    key = getattr(args, "command_key", None)
    if key and not getattr(run_, "command_auth", False):
        raise UsageError(
            f"set {run_.id} was started without --command-key: it takes plain DRIVER_COMMAND and nobody hears a "
            "signed one (drop --command-key)"
        )
    if key:
        from ..lcm_tools import command_auth

        try:
            command_auth.load_key(key)
        except command_auth.CommandKeyError as e:
            raise UsageError(str(e)) from None
        key = os.path.abspath(key)
    elif getattr(run_, "command_auth", False):
        raise UsageError(
            f"set {run_.id} was started with --command-key: it takes DRIVER_COMMAND only signed; give the key "
            "with ./asv drive --command-key FILE"
        )
    runs.enter(run_)
    cmd = console_command(run_.lcm_url, f"run {run_.id} ({run_.mode})", args.source, leg_buses_of(run_), key)
    child_env = env.child_env()
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execve(cmd[0], cmd, child_env)
    except OSError as e:
        raise Failure(f"cannot start the drive console ({cmd[0]}): {e.strerror or e}") from None
