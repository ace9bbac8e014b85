"""Entry point: `python3 tools/asvctl ARGS` (what ./asv runs) or `python3 -m asvctl` with tools/ on sys.path."""

import os
import sys

if __package__ in (None, ""):
    # Run as a directory: sys.path[0] is tools/asvctl itself; import the package from tools/ instead so
    # that our module names never shadow anything.
    _here = os.path.dirname(os.path.abspath(__file__))
    if sys.path and os.path.abspath(sys.path[0] or ".") == _here:
        sys.path.pop(0)
    sys.path.insert(0, os.path.dirname(_here))

from asvctl.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
