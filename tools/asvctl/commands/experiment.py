"""./asv experiment NAME [options]: the thesis's experiments (docs/reproduction.md)."""

import argparse
import shlex
import sys

from .. import setup_env, ui
from ..errors import UsageError

NAME = "experiment"
ORDER = 45
HELP = (
    "run one of the experiments (turning, envelope-dt, wave-grid, sequences, footholds) -> "
    "out/experiments/NAME-VARIANT/"
)
DESCRIPTION = """\
Set up and build, then run an experiment of docs/reproduction.md as a sweep of build/bin/asv_sim runs
(one process per run, --jobs in parallel; each run's figures come from the engine's metrics sink, no
per-tick trace), with a result cache keyed by the scenario's hash and the engine version (a second run
executes nothing; widening a grid runs only the new cells). Writes out/experiments/NAME-VARIANT/ (or
--out DIR): a CSV with one row per run, plots, report.md, and a still per outcome rendered by the display.

experiments:
  turning       the FTL turning envelope: speeds x headings on both sides, per working volume;
                --bisect finds each speed's heading limit to 0.002 rad
  envelope-dt   the envelope at dt 0.02, 0.01 and 0.005 s: the speed limit and the heading limit apart
  wave-grid     the wave gait over >= 100 commands with a change in mid-stride, for both period laws (or
                the one of --period-law): static margin, feet outside the volume, deceleration
  sequences     Table 2.1: the 36 creep placing sequences at a sweep of placing offsets, straight and in a
                gentle turn (runs with a trace; docs/creep.md)
  footholds     probes per metre, search failures, margins and map cells on the terrain courses (level,
                slope up and across, steps, rough; straight and turning) in both gaits (docs/terrain.md)

Exit status: 0 done, 1 a run could not be made (engine missing, a worker refused), 2 bad options,
130 Ctrl-C."""


def _floats(text):
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers, e.g. 0.1,0.5,1.0") from None


def add_arguments(p):
    p.add_argument(
        "name",
        metavar="NAME",
        choices=("turning", "envelope-dt", "wave-grid", "sequences", "footholds"),
        help="turning, envelope-dt, wave-grid, sequences or footholds",
    )
    p.add_argument(
        "--working-volume",
        default=None,
        choices=("constrained", "full", "both"),
        help="the working volume(s) (turning: default both; envelope-dt: default constrained)",
    )
    p.add_argument("--speeds", type=_floats, metavar="V,...", help="steering-point speeds [m/s] (default 0.1..1.0)")
    p.add_argument(
        "--headings",
        type=_floats,
        metavar="H,...",
        help="heading magnitudes [rad], each run on both sides (default 20 from 0.005 to 0.375)",
    )
    p.add_argument("--dt", type=float, default=0.01, help="turning: the tick [s] (default 0.01)")
    p.add_argument("--dts", type=_floats, metavar="DT,...", help="envelope-dt: the ticks [s] (default 0.02,0.01,0.005)")
    p.add_argument(
        "--steering-law",
        default="centroid",
        help="turning: FTL steering law (scenario key steering_law): centroid, minmax",
    )
    p.add_argument(
        "--period-law",
        default=None,
        help="period law (scenario key period_law): listing, stability (turning: default listing; wave-grid: both)",
    )
    p.add_argument("--bisect", action="store_true", help="turning: bisect each speed's heading limit to 0.002 rad")
    p.add_argument("--quick", action="store_true", help="a small grid (for tests)")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="runs in parallel (default: the core count)")
    p.add_argument("--cluster", metavar="ADDRESS", help="run on a Dask distributed cluster, e.g. tcp://HOST:8786")
    p.add_argument("--out", metavar="DIR", help="output directory (default out/experiments/NAME-VARIANT)")
    p.add_argument("--cache", metavar="FILE", help="result cache (default out/experiments/cache.sqlite)")
    p.add_argument("--no-stills", action="store_true", help="turning: no stills rendered by the display")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    # sequences (docs/creep.md)
    p.add_argument(
        "--sequences", type=_floats, metavar="N,...", help="sequences: the placing sequences (default 1..36)"
    )
    p.add_argument("--offsets", type=_floats, metavar="E,...", help="sequences: placing offsets (default 0..0.09)")


def run(args):
    if args.jobs is not None and args.jobs < 1:
        raise UsageError("--jobs must be >= 1")
    setup_env.ensure()
    from ..experiments import experiments, report  # noqa: PLC0415 (pandas, matplotlib: stage 2 only)

    command = (
        "./asv experiment " + " ".join(shlex.quote(a) for a in sys.argv[sys.argv.index(NAME) + 1 :])
        if NAME in sys.argv
        else f"./asv experiment {args.name}"
    )
    if args.name == "sequences":
        from ..experiments import sequences  # noqa: PLC0415

        return sequences.command(args, command)
    run_opts = dict(
        quick=args.quick,
        jobs=args.jobs,
        cluster=args.cluster,
        out=args.out or True,
        cache=args.cache,
        quiet=args.quiet,
        command=command,
    )
    common = dict(speeds=args.speeds, headings=args.headings, **run_opts)
    if args.name == "footholds":
        table = experiments.footholds(**run_opts)
        print(report.runs_line("footholds", table))
        for r in table.attrs["summary"]:
            fails = "" if r["search_failures"] is None else f", search failures {r['search_failures']}"
            print(
                f"  {r['gait']:4s}: {r['probes_per_m']:.2f} probes/m (mean of {r['cells']} runs), rear-leg probes "
                f"{r['rear_probes']}{fails}, touchdown faults {r['touchdown_faults']}, min static margin "
                f"{r['min_static_margin_m']:.3f} m, min energy margin {r['min_energy_margin_m']:.3f} m"
            )
        ui.info(f"report: {table.attrs['out']}/report.md")
        return 0
    if args.name == "wave-grid":
        table = experiments.wave_grid(
            period_laws=(args.period_law,) if args.period_law else ("listing", "stability"), **run_opts
        )
        out = table.attrs["out"]
        print(report.runs_line("wave-grid", table))
        for r in table.attrs["summary"]:
            print(
                f"  {r['period_law']:9s}: min margin {r['min_margin']:.3f} m, cells >= 0.05 m "
                f"{r['cells_margin_ge_0.05']}/{r['cells']}, cells with a foot outside after the change "
                f"{r['cells_cwv_after']}, deceleration ticks {r['decel_ticks']}"
            )
        ui.info(f"report: {out}/report.md")
        return 0
    if args.name == "turning":
        table = experiments.turning(
            working_volume=args.working_volume or "both",
            dt=args.dt,
            steering_law=args.steering_law,
            period_law=args.period_law or "listing",
            bisect=args.bisect,
            stills=not args.no_stills,
            **common,
        )
        out = table.attrs["out"]
        print(report.runs_line("turning", table))
        for _, r in table.attrs["tightest"].iterrows():
            print(
                f"  {r.working_volume:11s} {r.side:5s}: tightest clean radius {r.clean_radius_L:.3g} L, "
                f"tightest stable {r.stable_radius_L:.3g} L"
            )
        if "limits" in table.attrs:
            for _, r in table.attrs["limits"].iterrows():
                print(f"  limit {r.working_volume:11s} {r.speed:4g} m/s {r.side:5s}: {r.limit:.4g} rad")
    else:
        s = experiments.envelope_dt(
            working_volume=args.working_volume or "constrained", dts=args.dts or (0.02, 0.01, 0.005), **common
        )
        out = s.attrs["out"]
        print(
            f"envelope-dt: {s.attrs['executed']} runs executed, {s.attrs['cached']} cached in "
            f"{s.attrs['wall_s']:.0f} s -> {out}/"
        )
        for _, r in s.iterrows():
            print(
                f"  {r.working_volume} dt {r.dt:g} ({r.rule}): speed limit {r.speed_limit:g} m/s"
                f"{'' if r.speed_limit_reached else ' (not reached)'}, heading limit left {r.heading_limit_left:.4g}"
                f" right {r.heading_limit_right:.4g} rad"
            )
    ui.info(f"report: {out}/report.md")
    return 0
