"""The physical plant's line of asv_sim's summary (`asv_sim --plant mujoco`, docs/dynamics.md) and the plant's goals:
one reader for ./asv demo and the bench scripts (bench/plant_goals.py, bench/plant_laws.py).

The line reads: "physical plant (MuJoCo, N steps per tick, U us CPU per tick): pose error up to P m and A deg, max
slip in contact S m, ground load L-H of the weight, no tipping|TIPPED".
"""

import re

# The goals on the shipped scenarios (docs/dynamics.md "Goals on the shipped scenarios, measured"): the true pose
# within 2 cm and 1 deg of the supervisor's, no foot in contact sliding more than 5 mm, nothing tips.
GOALS = {"position_m": 0.02, "attitude_deg": 1.0, "slip_m": 0.005}

_NUM = r"(-?[\d.]+(?:e[+-]?\d+)?)"
_LINE = re.compile(
    r"physical plant \(MuJoCo, (\d+) steps per tick, (\d+) us CPU per tick\): pose error up to "
    + _NUM
    + r" m and "
    + _NUM
    + r" deg, max slip in contact "
    + _NUM
    + r" m, ground load "
    + _NUM
    + "-"
    + _NUM
    + r" of the weight, (no tipping|TIPPED)"
)


def parse(stdout):
    """The figures of the plant line in asv_sim's stdout, or None when it has none: substeps, us_per_tick,
    position_m, attitude_deg, slip_m, load_min, load_max (shares of the weight), tipped."""
    m = _LINE.search(stdout)
    if not m:
        return None
    return {
        "substeps": int(m.group(1)),
        "us_per_tick": int(m.group(2)),
        "position_m": float(m.group(3)),
        "attitude_deg": float(m.group(4)),
        "slip_m": float(m.group(5)),
        "load_min": float(m.group(6)),
        "load_max": float(m.group(7)),
        "tipped": m.group(8) == "TIPPED",
    }


def missed(figures):
    """The goals that `figures` (position_m, attitude_deg, slip_m, tipped) miss, by name; [] when all are met."""
    out = [k.split("_")[0] for k, limit in GOALS.items() if figures[k] > limit]
    return out + (["tipping"] if figures["tipped"] else [])
