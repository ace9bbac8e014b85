"""The experiments as functions: what `./asv experiment NAME` and `asvctl.experiment.NAME(...)` call.

Each returns a pandas DataFrame (one row per run; the limits and summaries in `.attrs`) and, with `out`,
writes the experiment's directory: the CSV, the plots, report.md and the stills (docs/reproduction.md)."""

import math
import os
import time

import pandas as pd

from .. import paths
from ..errors import UsageError
from . import envelope_dt as edt
from . import footholds as fh
from . import model, report, runner
from . import turning as tr
from . import wave_grid as wg

STEERING_LAWS = ("centroid", "minmax")
PERIOD_LAWS = ("listing", "stability")


def _check_laws(steering_law, period_law):
    if steering_law not in STEERING_LAWS:
        raise UsageError(f"--steering-law {steering_law}: accepted: {', '.join(STEERING_LAWS)}")
    if period_law not in PERIOD_LAWS:
        raise UsageError(f"--period-law {period_law}: accepted: {', '.join(PERIOD_LAWS)}")


def _volumes(working_volume):
    if working_volume in (None, "both"):
        return tr.VOLUMES
    if working_volume not in tr.VOLUMES:
        raise UsageError(f"--working-volume {working_volume}: accepted: constrained, full, both")
    return (working_volume,)


def _positive(name, values, upper=None):
    out = []
    for v in values:
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0) or (upper is not None and v > upper):
            raise UsageError(f"{name} {v!r}: expected numbers > 0" + (f" and <= {upper}" if upper else ""))
        out.append(float(v))
    if not out:
        raise UsageError(f"{name}: give at least one value")
    return tuple(sorted(set(out)))


def variant_name(parts):
    return "-".join(str(p) for p in parts if p not in (None, ""))


def default_out(name, variant):
    return os.path.join(paths.OUT, "experiments", f"{name}-{variant}")


def turning(
    working_volume="both",
    speeds=None,
    headings=None,
    dt=0.01,
    steering_law="centroid",
    period_law="listing",
    quick=False,
    bisect=False,
    jobs=None,
    cluster=None,
    out=None,
    cache=None,
    stills=True,
    quiet=True,
    command=None,
):
    """The FTL turning envelope. headings: magnitudes [rad] run on both sides (default the 20 of
    turning.MAGNITUDES; --quick: turning.QUICK_*). Returns the table (turning.COLUMNS); with `bisect`
    `.attrs['limits']` (turning.bisect) and `.attrs['model']` (model.limits: the same speeds and grid); `.attrs['tightest']`,
    `.attrs['failures']`. With `out` (a directory, or True for out/experiments/turning-VARIANT) writes
    turning.csv, the plots, report.md and the stills there."""
    _check_laws(steering_law, period_law)
    volumes = _volumes(working_volume)
    speeds = _positive("--speeds", speeds, 1.0) if speeds else (tr.QUICK_SPEEDS if quick else tr.SPEEDS)
    mags = _positive("--headings", headings, 0.375) if headings else (tr.QUICK_MAGNITUDES if quick else tr.MAGNITUDES)
    if not (isinstance(dt, (int, float)) and 0 < dt <= 0.1):
        raise UsageError(f"--dt {dt!r}: the tick [s], a number > 0 and <= 0.1")
    t0 = time.monotonic()
    with runner.Runner(jobs=jobs, cluster=cluster, cache_path=cache, quiet=quiet) as run:
        table = tr.run_cells(run, tr.cells(volumes, speeds, mags, dt, steering_law, period_law), what="turning")
        limits = None
        if bisect:
            limits, extra = tr.bisect(run, table, rule="strict", what="turning --bisect")
            table.attrs["bisect_runs"] = extra
        executed, cached, version = run.executed, run.cached, run.version
    every = table if limits is None else pd.concat([table, table.attrs["bisect_runs"]], ignore_index=True)
    table.attrs["tightest"] = tr.tightest(every)  # over the grid and the bisection runs
    table.attrs["failures"] = tr.failure_summary(table)
    if limits is not None:
        table.attrs["limits"] = limits
        if steering_law == "centroid" and period_law == "listing":  # the model is of the listing's laws
            table.attrs["model"] = model.limits(volumes, speeds, grid=mags)  # the model's limits, found alike
    table.attrs["executed"], table.attrs["cached"] = executed, cached
    table.attrs["engine"] = version
    table.attrs["wall_s"] = time.monotonic() - t0
    if out:
        variant = variant_name(
            [
                working_volume or "both",
                f"dt{dt:g}",
                "quick" if quick else "",
                "bisect" if bisect else "",
                steering_law if steering_law != "centroid" else "",
                period_law if period_law != "listing" else "",
            ]
        )
        outdir = default_out("turning", variant) if out is True else out
        report.write_turning(outdir, table, command=command, stills=stills, quiet=quiet)
        table.attrs["out"] = outdir
    return table


def envelope_dt(
    working_volume="constrained",
    dts=edt.DTS,
    speeds=None,
    headings=None,
    quick=False,
    jobs=None,
    cluster=None,
    out=None,
    cache=None,
    quiet=True,
    command=None,
):
    """The envelope at each tick of `dts`: per dt the speed limit and the heading limit (envelope_dt.py).
    Returns the per-dt summary; `.attrs['table']` every run, `.attrs['limits']` the bisected limits."""
    volumes = _volumes(working_volume)
    dts = _positive("--dts", dts, 0.1)
    speeds = _positive("--speeds", speeds, 1.0) if speeds else (tr.QUICK_SPEEDS if quick else tr.SPEEDS)
    mags = _positive("--headings", headings, 0.375) if headings else (edt.QUICK_MAGNITUDES if quick else edt.MAGNITUDES)
    t0 = time.monotonic()
    with runner.Runner(jobs=jobs, cluster=cluster, cache_path=cache, quiet=quiet) as run:
        summary, table, limits = edt.study(run, volumes, dts, speeds, mags)
        summary.attrs["executed"], summary.attrs["cached"] = run.executed, run.cached
        summary.attrs["engine"] = run.version
    summary.attrs["table"], summary.attrs["limits"] = table, limits
    summary.attrs["wall_s"] = time.monotonic() - t0
    if out:
        variant = variant_name([working_volume or "both", "quick" if quick else ""])
        outdir = default_out("envelope-dt", variant) if out is True else out
        report.write_envelope_dt(outdir, summary, command=command, quiet=quiet)
        summary.attrs["out"] = outdir
    return summary


def wave_grid(
    quick=False,
    period_laws=wg.PERIOD_LAWS,
    jobs=None,
    cluster=None,
    out=None,
    cache=None,
    quiet=True,
    command=None,
):
    """The wave gait over a grid of commands with a change in mid-stride, for each period law (wave_grid.py).
    Returns the table (wave_grid.COLUMNS); `.attrs['summary']` per law (records), `.attrs['goals']` the stability law
    against the listing's (when both ran)."""
    for law in period_laws:
        if law not in PERIOD_LAWS:
            raise UsageError(f"--period-law {law}: accepted: {', '.join(PERIOD_LAWS)}")
    t0 = time.monotonic()
    with runner.Runner(jobs=jobs, cluster=cluster, cache_path=cache, quiet=quiet) as run:
        table = wg.run_grid(run, wg.grid(quick), tuple(period_laws))
        table.attrs["executed"], table.attrs["cached"] = run.executed, run.cached
        table.attrs["engine"] = run.version
    table.attrs["summary"] = wg.summary(table).to_dict("records")  # records: pandas compares attrs in concat
    if set(wg.PERIOD_LAWS) <= set(period_laws):
        table.attrs["goals"] = wg.goals(table)
    table.attrs["wall_s"] = time.monotonic() - t0
    if out:
        outdir = default_out("wave-grid", variant_name(["quick" if quick else "full"])) if out is True else out
        report.write_wave_grid(outdir, table, command=command)
        table.attrs["out"] = outdir
    return table


def footholds(quick=False, jobs=None, cluster=None, out=None, cache=None, quiet=True, command=None):
    """The footholds experiment (footholds.py; docs/terrain.md "The footholds experiment"): every course, path and
    gait, or with `quick` the level and rough courses straight ahead for footholds.QUICK_DURATION_S. Returns the
    table (footholds.COLUMNS); `.attrs['summary']` per gait (records)."""
    duration = fh.QUICK_DURATION_S if quick else fh.DURATION_S
    t0 = time.monotonic()
    with runner.Runner(jobs=jobs, cluster=cluster, cache_path=cache, quiet=quiet) as run:
        table = fh.run_cells(run, fh.cells(quick), duration=duration)
        table.attrs["executed"], table.attrs["cached"] = run.executed, run.cached
        table.attrs["engine"] = run.version
    table.attrs["summary"] = fh.summary(table)
    table.attrs["duration_s"] = duration
    table.attrs["wall_s"] = time.monotonic() - t0
    if out:
        outdir = default_out("footholds", "quick" if quick else "full") if out is True else out
        fh.write_report(outdir, table, command=command)
        table.attrs["out"] = outdir
    return table


EXPERIMENTS = {"turning": turning, "envelope-dt": envelope_dt, "wave-grid": wave_grid, "footholds": footholds}
