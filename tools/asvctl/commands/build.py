"""./asv build: set-up + configure + build, nothing else."""

from .. import paths, setup_env, ui

NAME = "build"
ORDER = 10
HELP = "set up (apt packages, .venv) and build build/ (nothing else)"
DESCRIPTION = """\
Set up (missing Debian packages, .venv with requirements.txt) and build the CMake tree in build/
with Ninja. Configures only when build/build.ninja is missing or the LCM prefix changed; the
output of each step is kept in .asv-state/logs/ and shown only when the step fails (or with -v).
See docs/setup.md."""


def add_arguments(p):
    pass


def run(args):
    setup_env.ensure()
    ui.info(f"build ok: binaries in {paths.rel(paths.BIN)}/")
    return 0
