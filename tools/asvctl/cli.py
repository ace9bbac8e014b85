"""./asv front end: argparse over the subcommand registry, exit statuses 0/1/2/130."""

import argparse
import os
import sys

from . import paths, ui
from .errors import EXIT_INTERRUPTED, EXIT_USAGE, AsvError, Failure, Interrupted

REEXEC_MARK = "ASV_STAGE2"  # set on the re-executed launcher: a second re-execution is a bug

DESCRIPTION = """\
ASV Walker launcher: set-up (Debian packages, .venv), build (CMake + Ninja in build/), and running
the simulator, demo and tests. Every command that needs a built tree sets up and builds first; a
second run with nothing changed skips straight to the work.

exit status: 0 success, 1 run-time failure, 2 bad input or usage, 130 interrupted (Ctrl-C)"""

EPILOG = "See README.md and docs/setup.md. `./asv COMMAND --help` describes one command."


def build_parser():
    from . import commands

    parser = argparse.ArgumentParser(
        prog="asv", description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="show the output of apt-get, pip, cmake and the build as it happens",
    )
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        default=argparse.SUPPRESS,
        help="show the output of apt-get, pip, cmake and the build as it happens",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in commands.discover():
        p = sub.add_parser(
            mod.NAME,
            help=mod.HELP,
            parents=[common],
            description=getattr(mod, "DESCRIPTION", mod.HELP),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        mod.add_arguments(p)
        p.set_defaults(_module=mod, _parser=p)
    return parser


def reexec_in_venv(argv):
    """Stage 1 -> stage 2 (docs/setup.md): set up (apt, .venv, pip, the editable package) on the
    standard-library python3, then replace this process by `.venv/bin/python -m asvctl ARGV`."""
    from . import setup_env

    if os.environ.get(REEXEC_MARK):
        raise Failure(f"re-executed under {sys.executable}, which is not the venv's python {paths.VENV_PYTHON}")
    ui.VERBOSE = "-v" in argv or "--verbose" in argv
    setup_env.ensure_setup()
    env = dict(os.environ, **{REEXEC_MARK: "1"})
    # tools/ was on PYTHONPATH only for stage 1; the venv has the package installed
    rest = [
        p
        for p in env.get("PYTHONPATH", "").split(os.pathsep)
        if p and os.path.realpath(p) != os.path.realpath(paths.TOOLS)
    ]
    if rest:
        env["PYTHONPATH"] = os.pathsep.join(rest)
    else:
        env.pop("PYTHONPATH", None)
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(paths.VENV_PYTHON, [paths.VENV_PYTHON, "-m", "asvctl", *argv], env)


def main(argv):
    try:
        if not paths.in_venv():
            reexec_in_venv(argv)
        os.environ.pop(REEXEC_MARK, None)  # children that run ./asv start at stage 1 again
        parser = build_parser()
        args, extra = parser.parse_known_args(argv)
        mod = getattr(args, "_module", None)
        if mod is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        if extra and not getattr(mod, "PASSTHROUGH", False):
            args._parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.extra = extra
        ui.VERBOSE = bool(args.verbose)
        status = mod.run(args)
        return 0 if status is None else int(status)
    except Interrupted as e:
        ui.info(f"{e}; stopped")
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print(file=sys.stderr)
        ui.info("interrupted; stopped")
        return EXIT_INTERRUPTED
    except AsvError as e:
        ui.error(str(e))
        return e.exit_code
    except BrokenPipeError:
        return 1
