"""The goals of the shipped terrain scenarios (docs/scenarios.md "Terrain scenarios", docs/terrain.md), read from a
run's metadata (asv_sim --trace T: T.json). `./asv demo` prints a line per scenario with them; the tests assert them.

  supporting feet on the true terrain  vehicle.footholds.max_support_clearance_m <= 5 mm: every foot the leg
                                       reports in support (LEG_STATE_n) is within 5 mm of the plant's ground under it
                                       (GROUND_CONTACT clearance), over every tick
  slip                                 vehicle.max_slip_m <= 5 mm: the plant's largest horizontal motion of a foot in
                                       contact from its touchdown point, i.e. of a supporting foot on the ground from
                                       touchdown to lift-off (docs/vehicle.md)
  static margin                        summary.min_stability_margin_m > 0
  energy margin                        vehicle.footholds.min_energy_margin_m > 0 (Messuri and Klein)
  touchdown faults                     none
  FTL                                  only legs 1 and 2 probe; no follower search failure

    python -m asvctl.terrain_goals TRACE.csv.json ...   prints the line per run; exit 1 when a goal is missed
"""

import contextlib
import json
import os
import sys

MAX_SUPPORT_CLEARANCE_M = 0.005
MAX_SLIP_M = 0.005


def check(meta):
    """{goal: (value, met)} of one run's metadata dict; KeyError when the run had no terrain."""
    f = meta["vehicle"]["footholds"]
    s = meta["summary"]
    goals = {
        "support_clearance_m": (f["max_support_clearance_m"], f["max_support_clearance_m"] <= MAX_SUPPORT_CLEARANCE_M),
        "slip_m": (meta["vehicle"]["max_slip_m"], meta["vehicle"]["max_slip_m"] <= MAX_SLIP_M),
        "min_static_margin_m": (s["min_stability_margin_m"], s["min_stability_margin_m"] > 0.0),
        "min_energy_margin_m": (
            f["min_energy_margin_m"],
            f["min_energy_margin_m"] is not None and f["min_energy_margin_m"] > 0.0,
        ),
        "touchdown_faults": (sum(f["touchdown_faults"]), sum(f["touchdown_faults"]) == 0),
        "complete": (bool(meta.get("complete")), bool(meta.get("complete"))),
    }
    if meta["scenario"].get("gait") == "ftl":
        rear = sum(f["probes"][2:])
        goals["rear_probes"] = (rear, rear == 0)
        fails = sum(f.get("search_failures") or [0])
        goals["search_failures"] = (fails, fails == 0)
    return goals


def met(goals):
    return all(ok for _, ok in goals.values())


def line(meta):
    """The demo's text of one run: the goals' values, and which were missed."""
    g = check(meta)
    f = meta["vehicle"]["footholds"]
    probes = " ".join(str(p) for p in f["probes"])
    text = (
        f"supporting feet within {g['support_clearance_m'][0] * 1e3:.3f} mm of the ground, slip "
        f"{g['slip_m'][0] * 1e3:.3f} mm, min static margin {g['min_static_margin_m'][0]:.3f} m, min energy margin "
        f"{g['min_energy_margin_m'][0]:.3f} m, probes {probes}, touchdown faults {g['touchdown_faults'][0]}"
    )
    if "search_failures" in g:
        text += f", follower search failures {g['search_failures'][0]}"
    missed = [k for k, (_, ok) in g.items() if not ok]
    return text + ("; goals met" if not missed else f"; goals MISSED: {', '.join(missed)}")


def demo_run(scenario, out_dir, run_one):
    """`./asv demo`'s run of one terrain scenario: run_one(scenario, stem, csv, png, log) (the demo's asv_sim run and
    plot, into out_dir/terrain/), then the goals from the trace's metadata. Returns (ok, text, stem)."""
    name = os.path.splitext(os.path.basename(scenario))[0]
    stem = "terrain/" + name
    base = os.path.join(out_dir, "terrain", name)
    os.makedirs(os.path.dirname(base), exist_ok=True)
    for stale in (base + ".csv", base + ".csv.json", base + ".png"):
        with contextlib.suppress(OSError):
            os.remove(stale)
    ok, text = run_one(scenario, stem, base + ".csv", base + ".png", base + ".log")
    try:
        with open(base + ".csv.json") as fh:
            meta = json.load(fh)
        goals = check(meta)
    except (OSError, ValueError, KeyError) as e:
        return False, f"{text}; no terrain figures in {base}.csv.json ({e})", stem
    return ok and met(goals), f"{line(meta)} -- {text}", stem


def main(argv=None):
    bad = 0
    for path in argv if argv is not None else sys.argv[1:]:
        with open(path) as fh:
            meta = json.load(fh)
        print(f"{path}: {line(meta)}")
        bad += not met(check(meta))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
