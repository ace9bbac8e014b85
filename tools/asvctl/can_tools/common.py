"""What the tool modules share: their bus arguments, opening a python-can bus, the DBC, stopping."""

import argparse
import os
import signal
import sys
import threading

from .. import paths
from . import spec as specs

DEFAULT_DBC = os.path.join(paths.ROOT, "legbus", "asv_legbus.dbc")
MAX_SECONDS = 24 * 3600


class UsageError(Exception):
    """Bad arguments: exit status 2."""


def bus_arg(text):
    """NAME=SPEC (the names of a run's buses: shared, leg1..leg6) or a bare SPEC (named "bus")."""
    name, eq, spec_text = text.partition("=")
    if not eq:
        name, spec_text = "bus", text
    if not name or not all(c.isalnum() or c in "-_" for c in name):
        raise argparse.ArgumentTypeError(f"--bus {text!r}: NAME=SPEC with NAME letters, digits, '-' or '_'")
    try:
        return name, specs.parse(spec_text)
    except specs.SpecError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def seconds(lo=0.0, hi=MAX_SECONDS, what="seconds"):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: not a number of {what}") from None
        if not lo < v <= hi:
            raise argparse.ArgumentTypeError(f"{text}: accepted are {what} in ({lo:g}, {hi:g}]")
        return v

    return conv


def parser(prog, description):
    ap = argparse.ArgumentParser(prog=f"python -m asvctl.can_tools.{prog}", description=description)
    ap.add_argument("--bus", dest="buses", action="append", type=bus_arg, required=True, metavar="NAME=SPEC")
    return ap


def open_bus(spec, **extra):
    """A python-can bus on `spec` after the private-network check (RuntimeError: refused)."""
    import can

    specs.check_usable(spec)
    return can.Bus(**spec.python_can_kwargs(), **extra)


def load_dbc(path, required):
    """cantools' database of the leg bus, or None when it is missing and not required."""
    import cantools

    if not os.path.isfile(path):
        if required:
            raise UsageError(f"DBC {path} is missing (the leg bus's frames: legbus/asv_legbus.dbc, or give --dbc FILE)")
        print(f"note: no DBC at {paths.rel(path)}: frames are named by their CANopen service only", file=sys.stderr)
        return None
    try:
        return cantools.database.load_file(path, strict=True)
    except Exception as e:  # noqa: BLE001 -- cantools raises several kinds for a bad file
        raise UsageError(f"DBC {path}: {e}") from None


def listening(name, spec):
    """The line on stderr that says a tool's receiver is open (tests wait for it)."""
    print(f"listening: {name} {spec.canonical()}", file=sys.stderr, flush=True)


class Stop:
    """Set by SIGINT/SIGTERM or at a deadline; wait() sleeps until either."""

    def __init__(self):
        self.event = threading.Event()
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, lambda *_: self.event.set())

    def wait(self, timeout):
        return self.event.wait(timeout)


def run_main(fn, argv):
    try:
        return fn(argv)
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
