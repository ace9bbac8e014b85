"""Repository paths. Everything is absolute and independent of the caller's working directory."""

import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = os.path.join(ROOT, "tools")
BUILD = os.path.join(ROOT, "build")
BIN = os.path.join(BUILD, "bin")
VENV = os.path.join(ROOT, ".venv")
VENV_PYTHON = os.path.join(VENV, "bin", "python")
STAMP = os.path.join(VENV, ".asv-stamp.json")
REQUIREMENTS = os.path.join(ROOT, "requirements.txt")
APT_LIST = os.path.join(os.path.dirname(os.path.abspath(__file__)), "apt-packages.txt")
STATE = os.path.join(ROOT, ".asv-state")  # git-ignored: locks, logs of set-up, run state
OUT = os.path.join(ROOT, "out")
SCENARIOS = os.path.join(ROOT, "scenarios")
TESTS_E2E = os.path.join(ROOT, "tests", "e2e")
TESTS_UNIT = os.path.join(ROOT, "tests", "unit")
PYPROJECT = os.path.join(TOOLS, "pyproject.toml")
LCMGEN = os.path.join(BUILD, "lcmgen")  # lcm-gen -p output: the generated package `asv`
LCMGEN_PTH = "asv_lcmgen.pth"  # written by the build into the venv's site-packages


def rel(path):
    """Path for messages: relative to the repository root when inside it."""
    try:
        r = os.path.relpath(path, ROOT)
    except ValueError:
        return path
    return path if r.startswith("..") else r


def binary(name):
    return os.path.join(BIN, name)


def in_venv():
    """Whether this interpreter is the project venv's (stage 2 of ./asv, docs/setup.md)."""
    import sys

    return os.path.realpath(sys.prefix) == os.path.realpath(VENV)


def module_cmd(module, *args):
    """Command line running a module of this package as a program under the venv's python:
    module_cmd("lcm_tools.monitor", "--lcm-url", URL) -> [.venv/bin/python, -m, asvctl.lcm_tools.monitor, ...]."""
    return [VENV_PYTHON, "-m", f"asvctl.{module}", *map(str, args)]
