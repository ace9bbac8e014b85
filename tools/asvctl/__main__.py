"""Entry point: `python -m asvctl ARGS` (what ./asv runs: stage 1 under python3 with tools/ on
PYTHONPATH, stage 2 under .venv/bin/python where the package is installed editable)."""

import sys

from asvctl.cli import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
