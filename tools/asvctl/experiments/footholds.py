"""The footholds experiment (docs/terrain.md, "The footholds experiment"): the thesis's argument for the
follow-the-leader gait, measured. In the wave gait "a foothold must be found and tested for each time a leg is
placed on the ground", while FTL "requires probing and testing only for the forward two legs" (the thesis, ch. III.C.1, "Gaits").

Every cell is one asv_sim run (the runner's metrics, run to its end) of a course (level, a 10 deg slope walked up
and across, 0.2 m steps, rough ground), a path (straight, or a gentle left turn from the start) and a gait (wave,
FTL), at 0.5 m/s for DURATION_S seconds. The figures come from the run's "terrain" metrics (asv_sim with a
terrain: leg_controller's FootholdStats) and the metrics sink:

  probes              foothold searches on the elevation map, all legs (FOOTHOLD_PROBE)
  probes_per_m        probes per metre walked
  probes_legs         probes per leg, legs 1..6
  none_acceptable     probes that found no acceptable point within the search radius
  rear_probes         probes of legs 3..6 (FTL: must be 0)
  follower_touchdowns FTL: touchdowns of legs 3..6 checked against the foothold the leg ahead abandoned
  search_failures     FTL: those more than 1 cm from it (3-D)
  max_follower_offset_m   FTL: the largest such distance [m]
  touchdown_faults    placements that found no ground down to the search depth
  distance_m, speed_m_s   the body's path over the ground and its mean speed
  min_static_margin_m, min_energy_margin_m   the smallest margins of the run (projected static; Messuri-Klein)
  map_cells           distinct 0.1 m map cells inside the 5 x 5 quality windows of every probe's nominal and
                      chosen points: the ground that had to be known for the footholds searched
  max_support_clearance_m   the largest |height above the true ground| of a supporting foot [m]
  max_slip_m          the plant's largest slip of a foot in contact (horizontal, from its touchdown point) [m]
"""

import math

import pandas as pd

SPEED = 0.5  # [m/s]
TURN_WZ = 0.05  # wave gait, the turning path: yaw rate [rad/s]
TURN_HEADING = 0.05  # FTL, the turning path: the steering command's heading [rad]
DURATION_S = 20.0
QUICK_DURATION_S = 10.0
TEN_DEG = math.radians(10.0)

COURSES = {
    "level": {"kind": "level"},
    "slope up": {"kind": "slope", "pitch": TEN_DEG, "roll": 0.0},
    "slope across": {"kind": "slope", "pitch": 0.0, "roll": TEN_DEG},
    "steps": {"kind": "steps", "height": 0.2, "spacing": 1.5, "start": 3, "count": 5},
    "rough": {"kind": "rough", "amplitude": 0.08, "correlation_length": 1.5, "seed": 4},
}
PATHS = ("straight", "turning")
GAITS = ("wave", "ftl")
QUICK_COURSES = ("level", "rough")
QUICK_PATHS = ("straight",)
FOLLOWER_TOLERANCE_M = 0.01  # leg_controller/include/asv/foothold_stats.hpp kFollowerTolerance

COLUMNS = [
    "course",
    "path",
    "gait",
    "distance_m",
    "speed_m_s",
    "probes",
    "probes_per_m",
    "probes_legs",
    "rear_probes",
    "none_acceptable",
    "follower_touchdowns",
    "search_failures",
    "max_follower_offset_m",
    "touchdown_faults",
    "min_static_margin_m",
    "min_energy_margin_m",
    "map_cells",
    "map_cells_per_m",
    "max_support_clearance_m",
    "max_slip_m",
    "complete",
    "key",
]


def cells(quick=False):
    """(course, path, gait) of every run."""
    courses = QUICK_COURSES if quick else tuple(COURSES)
    paths = QUICK_PATHS if quick else PATHS
    return [(c, p, g) for c in courses for p in paths for g in GAITS]


def scenario(course, path, gait, duration=DURATION_S):
    """The scenario dict of one cell (docs/scenarios.md), run to its end."""
    turning = path == "turning"
    if gait == "wave":
        command = {"t": 0, "vx": SPEED, "vy": 0, "wz": TURN_WZ if turning else 0}
    else:
        command = {"t": 0, "speed": SPEED, "heading": TURN_HEADING if turning else 0}
    return {
        "name": f"footholds {course} {path} {gait}",
        "description": "footholds experiment cell (docs/terrain.md, \"The footholds experiment\")",
        "gait": gait,
        "dt": 0.01,
        "duration": duration,
        "commands": [command],
        "terrain": dict(COURSES[course]),
        "_run": {"metrics_stop": False},
    }


def row(cell, m):
    course, path, gait = cell
    nan = float("nan")
    terrain = m.get("terrain") or {}
    f = terrain.get("footholds") or {}
    probes = f.get("probes") or [0] * 6
    dist = f.get("distance_m") or 0.0
    dur = f.get("duration_s") or 0.0
    n = sum(probes)
    ftl = gait == "ftl"

    def num(v):
        return nan if v is None else float(v)

    return {
        "course": course,
        "path": path,
        "gait": gait,
        "distance_m": dist,
        "speed_m_s": dist / dur if dur > 0 else nan,
        "probes": n,
        "probes_per_m": n / dist if dist > 0 else nan,
        "probes_legs": " ".join(str(p) for p in probes),
        "rear_probes": sum(probes[2:]),
        "none_acceptable": sum(f.get("not_found") or []),
        "follower_touchdowns": sum(f.get("follower_touchdowns") or []) if ftl else nan,
        "search_failures": sum(f.get("search_failures") or []) if ftl else nan,
        "max_follower_offset_m": max(f.get("max_follower_offset_m") or [0.0]) if ftl else nan,
        "touchdown_faults": sum(f.get("touchdown_faults") or []),
        "min_static_margin_m": num(m.get("run_min_margin")),
        "min_energy_margin_m": num(f.get("min_energy_margin_m")),
        "map_cells": f.get("map_cells", 0),
        "map_cells_per_m": f.get("map_cells", 0) / dist if dist > 0 else nan,
        "max_support_clearance_m": num(f.get("max_support_clearance_m")),
        "max_slip_m": num(terrain.get("max_slip_m")),
        "complete": m.get("exit") == 0 and bool(f),
        "key": m.get("key", ""),
    }


def run_cells(runner, specs, duration=DURATION_S):
    metrics = runner.run([scenario(*c, duration=duration) for c in specs], what="footholds")
    df = pd.DataFrame([row(c, m) for c, m in zip(specs, metrics, strict=True)])
    return df[COLUMNS] if len(df) else pd.DataFrame(columns=COLUMNS)


def summary(table):
    """Per gait, over every cell (records): probes per metre (mean), rear-leg probes, search failures (FTL; None in
    the wave gait, where every leg probes), touchdown faults, map cells per metre (mean), the smallest margins."""
    out = []
    for gait, g in table.groupby("gait", sort=False):
        out.append(
            {
                "gait": gait,
                "cells": len(g),
                "probes_per_m": float(g.probes_per_m.mean()),
                "rear_probes": int(g.rear_probes.sum()),
                "search_failures": int(g.search_failures.sum()) if gait == "ftl" else None,
                "touchdown_faults": int(g.touchdown_faults.sum()),
                "map_cells_per_m": float(g.map_cells_per_m.mean()),
                "min_static_margin_m": float(g.min_static_margin_m.min()),
                "min_energy_margin_m": float(g.min_energy_margin_m.min()),
            }
        )
    return out


THESIS = (
    "The price for this freedom of choice for leg placement is that a foothold must be found and tested for each "
    "time a leg is placed on the ground. [...] The follow-the-leader gait requires probing and testing only for the "
    "forward two legs. Since the following legs step precisely where the leading legs have gone, no further "
    "searching is needed."
)
TABLE_COLUMNS = [
    "course",
    "path",
    "gait",
    "distance_m",
    "speed_m_s",
    "probes_per_m",
    "probes_legs",
    "none_acceptable",
    "search_failures",
    "touchdown_faults",
    "min_static_margin_m",
    "min_energy_margin_m",
    "map_cells",
    "max_support_clearance_m",
    "max_slip_m",
]


def markdown(table):
    """The table of every cell, Markdown (what docs/terrain.md shows)."""
    from .report import md_table  # noqa: PLC0415 (matplotlib only when a report is written)

    return md_table(table, TABLE_COLUMNS)


def write_report(outdir, table, command=None):
    """footholds.csv (every column), table.md (the table) and report.md in outdir."""
    import os  # noqa: PLC0415

    from .report import md_table  # noqa: PLC0415

    os.makedirs(outdir, exist_ok=True)
    table.to_csv(os.path.join(outdir, "footholds.csv"), index=False)
    with open(os.path.join(outdir, "table.md"), "w") as f:
        f.write(markdown(table) + "\n")
    dur = table.attrs.get("duration_s", DURATION_S)
    lines = [
        "# The footholds experiment: probes per metre in the wave gait and follow-the-leader",
        "",
        f"Command: `{command or './asv experiment footholds'}`  ",
        f"Engine: {table.attrs['engine']['git']} (asv_sim sha256 {table.attrs['engine']['sha256'][:12]}); "
        f"{len(table)} runs; {table.attrs['executed']} executed, {table.attrs['cached']} from the cache, "
        f"{table.attrs['wall_s']:.0f} s.",
        "",
        f"> {THESIS}",
        "",
        f"Each run: {dur:g} s at {SPEED:g} m/s from rest (wave: vx; FTL: speed), straight or turning from the start "
        f"(wave: wz {TURN_WZ:g} rad/s; FTL: heading {TURN_HEADING:g} rad); the courses and every column: "
        "docs/terrain.md, \"The footholds experiment\". A search failure is an FTL follower (legs 3..6) whose "
        f"touchdown is more than {FOLLOWER_TOLERANCE_M * 100:g} cm from the foothold its leader abandoned.",
        "",
        "## Per gait",
        "",
        md_table(pd.DataFrame(summary(table))),
        "",
        "## Every run",
        "",
        markdown(table),
        "",
    ]
    with open(os.path.join(outdir, "report.md"), "w") as f:
        f.write("\n".join(lines))
