"""./asv setup: the set-up alone (apt packages, .venv), without configuring or building."""

from .. import paths, setup_env, ui

NAME = "setup"
ORDER = 5
HELP = "install missing Debian packages and the .venv only (every other command does this too)"
DESCRIPTION = """\
Install the missing Debian packages of tools/asvctl/apt-packages.txt (as root; otherwise print the
apt-get command and exit 2) and make/refresh .venv from requirements.txt (skipped when the stamp
.venv/.asv-stamp.json is current). No configure, no build. See docs/setup.md."""


def add_arguments(p):
    pass


def run(args):
    env = setup_env.ensure(build=False)
    ui.info(f"set-up ok: venv {paths.rel(paths.VENV)}/, LCM prefix {env.lcm_prefix}")
    return 0
