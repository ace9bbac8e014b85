"""Launcher messages. They all go to stderr so that stdout carries only the children's results."""

import sys

VERBOSE = False


def info(msg):
    print(f"asv: {msg}", file=sys.stderr, flush=True)


def warn(msg):
    print(f"asv: warning: {msg}", file=sys.stderr, flush=True)


def error(msg):
    print(f"asv: error: {msg}", file=sys.stderr, flush=True)


def show_log(path, max_lines=200):
    """Print (the tail of) a captured log to stderr."""
    try:
        with open(path, errors="replace") as f:
            lines = f.readlines()
    except OSError as e:
        error(f"cannot read {path}: {e}")
        return
    if len(lines) > max_lines:
        print(f"... ({len(lines) - max_lines} earlier lines in {path})", file=sys.stderr)
        lines = lines[-max_lines:]
    sys.stderr.write("".join(lines))
    if lines and not lines[-1].endswith("\n"):
        sys.stderr.write("\n")
    sys.stderr.flush()
