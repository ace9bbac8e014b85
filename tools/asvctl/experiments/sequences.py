"""Table 2.1 runnable (docs/creep.md, docs/reproduction.md "The placing sequences"): every tripod creeping
sequence (1..36) at a sweep of placing offsets, straight and in a gentle turn, each run's figures from its trace.

A run is the creep gait at the driver's full FTL speed (1.0 m/s: the speed reached is then the one the
listing's stroke, period law and deceleration allow), straight for STRAIGHT_S, or straight for STRAIGHT_S and
then the heading TURN_HEADING held for TURN_S. Its figures are taken after SETTLE_S (the start-up from init.c,
standing on three legs, is not the gait): the minimum static stability margin and where it falls (the legs in
support, the leg whose touchdown came last before it), the mean speed of the body, the ticks with a margin
<= 0, and the FTL chain's worst following error (a touchdown of legs 3..6 against where the leg two numbers
ahead last stood). With eps = 0 every sequence is the FTL gait bit for bit, so sequence 1's runs stand for all
(rows with eps = 0 repeat them). The runs are cached like every experiment's (runner.Cache: the scenario's hash and the
engine version)."""

import math
import os
import subprocess
import tempfile
import time

import numpy as np
import pandas as pd

from .. import paths
from ..errors import Failure, UsageError
from . import report, runner

SEQUENCES = tuple(range(1, 37))
EPSILONS = (0.0, 0.01, 0.02, 0.03, 0.05, 0.07, 0.09)  # [cycle]; accepted: 0 <= eps < 0.1
QUICK_SEQUENCES = (1, 13, 25)
QUICK_EPSILONS = (0.0, 0.05)
MAX_EPSILON = 0.1  # exclusive (core: kMaxPlacingOffset)
SPEED = 1.0  # [m/s] the driver's FTL maximum (driver.c)
TURN_HEADING = 0.05  # [rad] the gentle turn of scenarios/ftl_gentle_turn.json
SETTLE_S = 10.0  # [s] figures from here on
STRAIGHT_S = 25.0  # [s]
TURN_S = 25.0  # [s] after STRAIGHT_S
DT = 0.01
PATHS = ("straight", "turn")
TRIPOD1 = (1, 4, 5)

# Table 2.1 by construction (core/src/placing_sequence.cpp does the same; tests/core checks it against the print)
_T1 = ((1, 4, 5), (1, 5, 4))
_T2 = ((2, 3, 6), (2, 6, 3), (3, 2, 6), (3, 6, 2), (6, 2, 3), (6, 3, 2))


def table21(number):
    """(digits, position, tripod1, tripod2) of sequence `number` (1..36), as Table 2.1 prints them."""
    n = number - 1
    pos, t1, t2 = n // 12 + 1, _T1[(n // 6) % 2], _T2[n % 6]
    order = list(t1[:pos]) + list(t2) + list(t1[pos:])
    d = lambda legs: "".join(str(x) for x in legs)  # noqa: E731
    return d(order), pos, d(t1), d(t2)


COLUMNS = [
    "number",
    "sequence",
    "position",
    "tripod1",
    "tripod2",
    "placing_offset",
    "min_margin",
    "stable",
    "min_margin_straight",
    "min_margin_turn",
    "weak_support",
    "weak_placed",
    "weak_path",
    "unstable_share",
    "speed",
    "follow_max",
    "cwv_ticks",
    "key_straight",
    "key_turn",
]


def scenario(number, eps, path):
    """The scenario dict of one run (docs/scenarios.md)."""
    cmds = [{"t": 0, "speed": SPEED, "heading": 0}]
    duration = STRAIGHT_S
    if path == "turn":
        cmds.append({"t": STRAIGHT_S, "speed": SPEED, "heading": TURN_HEADING})
        duration = STRAIGHT_S + TURN_S
    return {
        "name": f"sequences n={number} eps={eps:g} {path}",
        "description": "creep gait of Table 2.1 (docs/creep.md): the placing sequences experiment",
        "gait": "creep",
        "sequence": int(number),
        "placing_offset": float(eps),
        "dt": DT,
        "duration": duration,
        "commands": cmds,
    }


def figures(trace_csv, path):
    """The figures of one run from its trace (docs/trace_format.md)."""
    tr = pd.read_csv(trace_csv)
    t = tr.t.to_numpy()
    start = STRAIGHT_S if path == "turn" else SETTLE_S
    win = t >= start - 1e-9
    margin = tr.margin.to_numpy()
    state = np.stack([tr[f"leg{i}_state"].to_numpy() for i in range(1, 7)])  # 6 x rows
    k = int(np.flatnonzero(win)[np.argmin(margin[win])])
    support = [i + 1 for i in range(6) if state[i, k] == 0]
    # the supporting leg whose touchdown (placement -> support) came last, at or before k
    last_td, placed = -1, 0
    for leg in support:
        td = np.flatnonzero((state[leg - 1, 1 : k + 1] == 0) & (state[leg - 1, :k] == 3))
        if len(td) and td[-1] > last_td:
            last_td, placed = int(td[-1]), leg
    x, y = tr.x.to_numpy(), tr.y.to_numpy()
    idx = np.flatnonzero(win)
    dist = float(np.sum(np.hypot(np.diff(x[idx]), np.diff(y[idx]))))
    dur = float(t[idx[-1]] - t[idx[0]]) if len(idx) > 1 else math.nan
    return {
        "min_margin": float(margin[k]),
        "min_t": float(t[k]),
        "weak_support": "".join(str(leg) for leg in support),
        "weak_placed": placed,
        "unstable_share": float(np.mean(margin[win] <= 0.0)),
        "speed": dist / dur if dur > 0 else math.nan,
        "follow_max": follow_error(tr, state),
        "cwv_ticks": int(np.sum(tr.warn_cwv.to_numpy()[win] != 0)),
        "start_margin": float(margin[0]),
    }


def follow_error(tr, state):
    """Worst distance [m] of a touchdown of legs 3..6 from where the leg two numbers ahead last stood before
    the follower's transfer began (the first following step of each leg uses init.c's old foothold, where
    nobody stood, and is skipped). NaN when nothing followed."""
    worst, count = 0.0, 0
    for leg in (3, 4, 5, 6):
        s, lead = state[leg - 1], state[leg - 3]
        lead_lift = np.flatnonzero((lead[1:] != 0) & (lead[:-1] == 0)) + 1  # first tick off the ground
        starts = np.flatnonzero((s[1:] == 2) & (s[:-1] != 2)) + 1
        downs = np.flatnonzero((s[1:] == 0) & (s[:-1] == 3)) + 1
        first = True
        for d in downs:
            st = starts[starts < d]
            if not len(st):
                continue
            prior = lead_lift[lead_lift <= st[-1]]
            if not len(prior):
                continue
            if first:
                first = False
                continue
            p = prior[-1] - 1  # the leader's last tick on that foothold
            e = [tr[f"leg{leg - 2}_e{a}"].iat[p] - tr[f"leg{leg}_e{a}"].iat[d] for a in "xyz"]
            worst = max(worst, math.sqrt(sum(v * v for v in e)))
            count += 1
    return worst if count else math.nan


def run_one(scenario_dict, binary=None, timeout=runner.RUN_TIMEOUT_S):
    """One run through asv_sim with a trace; its figures (plus exit status and wall time)."""
    binary = binary or runner.sim_binary()
    path = "turn" if len(scenario_dict["commands"]) > 1 else "straight"
    with tempfile.TemporaryDirectory(prefix="asv-seq-") as tmp:
        spath, tpath = os.path.join(tmp, "run.json"), os.path.join(tmp, "trace.csv")
        with open(spath, "w") as f:
            f.write(runner.canonical(scenario_dict))
        t0 = time.monotonic()
        try:
            r = subprocess.run(
                [binary, spath, "--trace", tpath, "--quiet"], capture_output=True, text=True, timeout=timeout
            )
        except subprocess.TimeoutExpired:
            raise Failure(f"asv_sim took more than {timeout:.0f} s on {scenario_dict['name']}") from None
        if r.returncode == 130 or r.returncode < 0:
            raise Failure(f"asv_sim was interrupted on {scenario_dict['name']} (exit {r.returncode})")
        if not os.path.exists(tpath):
            msg = (r.stderr.strip().splitlines() or ["no message"])[-1]
            raise Failure(f"asv_sim wrote no trace for {scenario_dict['name']} (exit {r.returncode}): {msg}")
        row = figures(tpath, path)
    row["exit"] = r.returncode
    row["wall_s"] = round(time.monotonic() - t0, 3)
    return row


class SequenceRunner(runner.Runner):
    """runner.Runner (the cache, the progress bar, --jobs) with runs that write a trace and return figures.
    The figures differ from the metrics sink's, so the cache holds them under the engine key + ':sequences'."""

    def __init__(self, jobs=None, cache_path=None, quiet=False, use_cache=True):
        super().__init__(jobs=jobs, cache_path=cache_path, cluster=None, quiet=quiet, use_cache=use_cache)
        self.engine = runner.engine_key(self.version) + ":sequences"

    def _execute(self, by_key, progress):
        yield from runner.run_threaded(by_key, progress, self.jobs, run_one)


def check(sequences, epsilons):
    seqs = tuple(sorted(set(int(n) for n in sequences)))
    for n in seqs:
        if not 1 <= n <= 36:
            raise UsageError(f"--sequences {n}: a placing sequence of Table 2.1 is 1..36")
    eps = tuple(sorted(set(float(e) for e in epsilons)))
    for e in eps:
        if not (math.isfinite(e) and 0.0 <= e < MAX_EPSILON):
            raise UsageError(f"--offsets {e:g}: a placing offset is a fraction of the cycle, >= 0 and < 0.1")
    if not seqs or not eps:
        raise UsageError("give at least one sequence and one placing offset")
    return seqs, eps


def sweep(run, sequences, epsilons):
    """The table: one row per (sequence, eps), from its straight and its turn run."""
    cells = [(n, e) for n in sequences for e in epsilons]
    # with eps = 0 every sequence is the tripod (FTL) gait bit for bit (tests/e2e/test_creep.py): one run stands
    # for all of them
    scen = [scenario(n if e > 0 else 1, e, p) for n, e in cells for p in PATHS]
    rows = run.run(scen, what="sequences")
    out = []
    for i, (n, e) in enumerate(cells):
        st, tu = rows[2 * i], rows[2 * i + 1]
        digits, pos, t1, t2 = table21(n)
        weak = st if st["min_margin"] <= tu["min_margin"] else tu
        mm = min(st["min_margin"], tu["min_margin"])
        out.append(
            {
                "number": n,
                "sequence": digits,
                "position": pos,
                "tripod1": t1,
                "tripod2": t2,
                "placing_offset": e,
                "min_margin": mm,
                "stable": bool(mm > 0.0),
                "min_margin_straight": st["min_margin"],
                "min_margin_turn": tu["min_margin"],
                "weak_support": weak["weak_support"],
                "weak_placed": weak["weak_placed"],
                "weak_path": "straight" if weak is st else "turn",
                "unstable_share": max(st["unstable_share"], tu["unstable_share"]),
                "speed": st["speed"],
                "follow_max": max(st["follow_max"], tu["follow_max"]),
                "cwv_ticks": st["cwv_ticks"] + tu["cwv_ticks"],
                "key_straight": st["key"],
                "key_turn": tu["key"],
            }
        )
    return pd.DataFrame(out, columns=COLUMNS)


def summary(table):
    """Per sequence: stable at every eps, its margin at the smallest eps > 0 at which no foot left its volume
    (where the gait still walks: the ranking, best first; ties by the mean over every eps > 0), the worst margin and where it fell (the support
    triangle and the leg whose touchdown left it)."""
    out = []
    for n, g in table.groupby("number", sort=True):
        g = g.sort_values("placing_offset")
        pos = g[g.placing_offset > 0]
        walks = pos[pos.cwv_ticks == 0]  # no foot outside its volume: the gait still walks
        small = walks.iloc[0] if len(walks) else (pos.iloc[0] if len(pos) else g.iloc[0])
        worst = g.loc[g.min_margin.idxmin()]
        out.append(
            {
                "number": n,
                "sequence": g.sequence.iat[0],
                "position": int(g.position.iat[0]),
                "stable_every_eps": bool(g.stable.all()),
                "small_eps": float(small.placing_offset),
                "margin_at_small_eps": float(small.min_margin),
                "support_at_small_eps": small.weak_support,
                "placed_at_small_eps": int(small.weak_placed),
                "mean_margin": float(pos.min_margin.mean()) if len(pos) else float(small.min_margin),
                "worst_margin": float(worst.min_margin),
                "worst_eps": float(worst.placing_offset),
                "weak_support": worst.weak_support,
                "weak_placed": int(worst.weak_placed),
                "speed_at_small_eps": float(small.speed),
            }
        )
    return pd.DataFrame(out).sort_values(["margin_at_small_eps", "mean_margin"], ascending=[False, False])


def plot(table, path):
    from .report import _plt  # noqa: PLC0415 (matplotlib only for the plots)

    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharey=True)
    colours = plt.get_cmap("tab20")
    for ax, pos in zip(axes, (1, 2, 3), strict=True):
        g = table[table.position == pos]
        for j, (n, s) in enumerate(g.groupby("number", sort=True)):
            s = s.sort_values("placing_offset")
            ax.plot(
                s.placing_offset,
                s.min_margin,
                marker="o",
                ms=3,
                lw=1,
                color=colours(j % 20),
                label=f"{n}: {s.sequence.iat[0]}",
            )
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(f"tripod 2 inserted at position {pos}")
        ax.set_xlabel("placing offset ε [cycle]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=2, loc="lower left")
    axes[0].set_ylabel("min static stability margin [m] (straight and gentle turn)")
    fig.suptitle(f"Table 2.1 creep gaits at {SPEED:g} m/s: margin vs placing offset")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _md_table(df, cols, fmt=None):
    fmt = fmt or {}
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            cells.append(fmt[c].format(v) if c in fmt else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write(outdir, table, summ, command=None):
    os.makedirs(outdir, exist_ok=True)
    table.to_csv(os.path.join(outdir, "sequences.csv"), index=False)
    summ.to_csv(os.path.join(outdir, "sequences_summary.csv"), index=False)
    plot(table, os.path.join(outdir, "margin_vs_offset.png"))
    eps = sorted(table.placing_offset.unique())
    wide = table.pivot(index="number", columns="placing_offset", values="min_margin")
    wide.columns = [f"ε={e:g}" for e in wide.columns]
    wide.insert(0, "sequence", table.groupby("number").sequence.first())
    wide.insert(1, "pos", table.groupby("number").position.first())
    wide = wide.reset_index()
    fmt = {c: "{:+.3f}" for c in wide.columns if c.startswith("ε=")}
    best, worst = summ.iloc[0], summ.iloc[-1]
    lines = [
        "# Table 2.1 runnable: the placing sequences",
        "",
        f"Command: `{command or './asv experiment sequences'}`. Creep gait (docs/creep.md) at {SPEED:g} m/s, "
        f"straight ({STRAIGHT_S:g} s) and a gentle turn (heading {TURN_HEADING:g} rad after {STRAIGHT_S:g} s); "
        f"figures after {SETTLE_S:g} s (straight) and during the turn. Placing offsets: "
        + ", ".join(f"{e:g}" for e in eps)
        + ".",
        "",
        "## Minimum static stability margin [m] per sequence and placing offset",
        "",
        _md_table(wide, list(wide.columns), fmt),
        "",
        "## Per sequence",
        "",
        _md_table(
            summ,
            [
                "number",
                "sequence",
                "position",
                "stable_every_eps",
                "margin_at_small_eps",
                "support_at_small_eps",
                "placed_at_small_eps",
                "mean_margin",
                "worst_margin",
                "worst_eps",
                "speed_at_small_eps",
            ],
            {
                "margin_at_small_eps": "{:+.3f}",
                "mean_margin": "{:+.3f}",
                "worst_margin": "{:+.3f}",
                "speed_at_small_eps": "{:.3f}",
            },
        ),
        "",
        f"Best at ε = {best.small_eps:g}: sequence {best.number} ({best.sequence}), margin "
        f"{best.margin_at_small_eps:+.3f} m (support {best.support_at_small_eps} after leg {best.placed_at_small_eps} "
        f"came down); worst: sequence {worst.number} ({worst.sequence}), margin {worst.margin_at_small_eps:+.3f} m, "
        f"the weakest support ({worst.support_at_small_eps}) right after leg {worst.placed_at_small_eps} came down.",
        "",
        f"Sequences stable at every offset: {int(summ.stable_every_eps.sum())} of {len(summ)}. "
        f"FTL chain: worst following error {table.follow_max.max() * 1000:.3f} mm over every run.",
        "",
    ]
    with open(os.path.join(outdir, "report.md"), "w") as f:
        f.write("\n".join(lines))


def sequences(sequences=None, offsets=None, quick=False, jobs=None, out=None, cache=None, quiet=True, command=None):
    """Every sequence of Table 2.1 at a sweep of placing offsets (module doc). Returns the table (COLUMNS),
    `.attrs['summary']` per sequence; with `out` (a directory, or True: out/experiments/sequences[-quick]) writes
    sequences.csv, sequences_summary.csv, margin_vs_offset.png and report.md."""
    seqs, eps = check(
        sequences or (QUICK_SEQUENCES if quick else SEQUENCES), offsets or (QUICK_EPSILONS if quick else EPSILONS)
    )
    t0 = time.monotonic()
    with SequenceRunner(jobs=jobs, cache_path=cache, quiet=quiet) as run:
        table = sweep(run, seqs, eps)
        table.attrs["executed"], table.attrs["cached"], table.attrs["engine"] = run.executed, run.cached, run.version
    summ = summary(table)
    table.attrs["summary"] = summ
    table.attrs["wall_s"] = time.monotonic() - t0
    if out:
        outdir = (
            os.path.join(paths.OUT, "experiments", "sequences" + ("-quick" if quick else "")) if out is True else out
        )
        write(outdir, table, summ, command=command)
        table.attrs["out"] = outdir
    return table


def command(args, command_text):
    """./asv experiment sequences: run, write, print the best and worst (exit status 0)."""
    from .. import ui  # noqa: PLC0415

    nums = args.sequences
    if nums is not None and any(n != int(n) for n in nums):
        raise UsageError(f"--sequences {nums}: integers 1..36")
    table = sequences(
        sequences=[int(n) for n in nums] if nums else None,
        offsets=args.offsets,
        quick=args.quick,
        jobs=args.jobs,
        out=args.out or True,
        cache=args.cache,
        quiet=args.quiet,
        command=command_text,
    )
    s = table.attrs["summary"]
    print(report.runs_line("sequences", table))
    for label, r in (("best", s.iloc[0]), ("worst", s.iloc[-1])):
        print(
            f"  {label:5s} sequence {r.number:2d} ({r.sequence}, position {r.position}): margin "
            f"{r.margin_at_small_eps:+.3f} m at eps {r.small_eps:g}; weakest support {r.support_at_small_eps} after leg "
            f"{r.placed_at_small_eps} came down"
        )
    print(f"  stable at every offset: {int(s.stable_every_eps.sum())} of {len(s)} sequences")
    ui.info(f"report: {table.attrs['out']}/report.md")
    return 0
