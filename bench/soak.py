#!/usr/bin/env python3
"""The soak (docs/reliability.md "Soak"), not in CI: one hour of the lockstep process set walking a
looping mission, a fault every minute (cycling kinds and legs) and recovered, each process's RSS,
open file descriptors and CPU every 10 s. Run with the venv's python after ./asv build:

    .venv/bin/python bench/soak.py [--duration 3600] [--every 60] [--out out/soak]

The logic is asvctl.reliability.soak (also ./asv reliability --soak 300, the 5-minute version).
"""

import sys

from asvctl.reliability import soak

if __name__ == "__main__":
    sys.exit(soak.main())
