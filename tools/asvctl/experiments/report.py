"""The outputs of an experiment: CSV, plots (matplotlib, titled, units), report.md with the thesis's words
next to our numbers and the command, and a still per outcome rendered by the display (a representative run
re-run with a log for that; the failing foot is outlined by the display's --volumes overlay and named)."""

import json
import math
import os
import shutil
import subprocess
import tempfile

import numpy as np
import pandas as pd

from .. import paths, ui
from . import runner
from . import turning as tr
from . import wave_grid as wg

THESIS_TURNING = (
    "Preliminary investigations indicate a mininum turning radius of 18 times the body length, using the "
    "constrained working volumes depicted in Figure 2.4. [...] Steering commands falling outside of this "
    "envelope result in faults within the foot trajectory planning algorithms. These faults usually occur "
    "within the first four degrees of the turn attempt."
)
THESIS_FULL = (
    "Expanding the constrained working volume to the full working volume has a remarkable effect on the "
    "maneuverability of the vehicle, while operating in the follow-the-leader gait mode. By doing so, the "
    "minimum turning radius improves to approximately five times the body length."
)
THESIS_SHAPE = (
    "The shape of the steering envelope is rather unexpected, and as of yet, unexplained. Factors likely to "
    "have the greatest influence on the envelope are the geometry of the leg's constrained working volume and "
    "the implementation of the optimum period and foot trajectory planning algorithms."
)
THESIS_DT = (
    "Decreasing the display time interval extends the maximum magnitude of the command envelope, but only "
    "marginally improves the permitted relative direction command input."
)
THESIS_RADIUS = {"constrained": 18.0, "full": 5.0}  # [body lengths], the thesis, ch. V

STYLE = {
    "clean": ("o", "tab:green"),
    "decel": ("s", "tab:olive"),
    "stable": ("o", "tab:green"),
    "fail:cwv": ("x", "tab:red"),
    "fail:decel_lock": ("v", "tab:orange"),
    "fail:planning": ("X", "tab:purple"),
    "fail": ("X", "tab:purple"),
}


def runs_line(name, table):
    """The line an experiment prints when it is done: rows, runs executed and cached, time, output folder."""
    a = table.attrs
    return (
        f"{name}: {len(table)} rows ({a['executed']} runs executed, {a['cached']} cached) in "
        f"{a['wall_s']:.0f} s -> {a['out']}/"
    )


def _plt():
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def _fmt(v, nd=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    if isinstance(v, float):
        return f"{v:.{nd}g}"
    return str(v)


def md_table(df, columns=None, nd=3):
    columns = list(columns or df.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_fmt(r[c], nd) for c in columns) + " |")
    return "\n".join(lines)


def _label(r, rule):
    if rule == "thesis":
        return "stable" if r.thesis_outcome == "stable" else "fail"
    return r.outcome if r.outcome != "fail" else f"fail:{r.fail_kind}"


def plot_envelope(table, path, rule, title):
    plt = _plt()
    volumes = list(dict.fromkeys(table.working_volume))
    fig, axes = plt.subplots(1, len(volumes), figsize=(6.5 * len(volumes), 4.8), squeeze=False, sharey=True)
    for ax, wv in zip(axes[0], volumes, strict=True):
        g = table[table.working_volume == wv]
        labels = [_label(r, rule) for _, r in g.iterrows()]
        for lab in sorted(set(labels)):
            m, c = STYLE.get(lab, ("o", "k"))
            sel = np.array(labels) == lab
            ax.scatter(g.heading[sel], g.speed[sel], marker=m, color=c, label=lab, s=28)
        ax.set_xscale("symlog", linthresh=0.005)
        ax.set_xlabel("heading command [rad] (+ left)")
        ax.set_title(f"{wv} working volume")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0][0].set_ylabel("steering-point speed [m/s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_radius(table, path):
    plt = _plt()
    volumes = list(dict.fromkeys(table.working_volume))
    fig, axes = plt.subplots(1, len(volumes), figsize=(6.5 * len(volumes), 4.8), squeeze=False, sharey=True)
    for ax, wv in zip(axes[0], volumes, strict=True):
        g = table[(table.working_volume == wv) & np.isfinite(table.radius_L)]
        for i, (v, gv) in enumerate(g.groupby("speed")):
            color = f"C{i}"
            for side, ls in (("left", "-"), ("right", "--")):
                s = gv[(gv.side == side) & gv.outcome.isin(tr.STABLE)].assign(m=lambda d: d.heading.abs())
                s = s.sort_values("m")
                ax.plot(s.m, s.radius_L, ls, color=color, marker=".", label=f"{v:g} m/s {side}")
            f = gv[gv.outcome == "fail"]
            ax.scatter(f.heading.abs(), f.radius_L, marker="x", color=color, s=20)
        thesis = THESIS_RADIUS[wv]
        ax.axhline(thesis, color="k", ls=":", lw=1)
        ax.text(0.0052, thesis, f" thesis: {thesis:g} L", va="bottom", fontsize=8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("heading command magnitude [rad] (solid: left turns, dashed: right)")
        ax.set_title(f"{wv} working volume")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    axes[0][0].set_ylabel("turning radius of the body centre [body lengths, 3.10 m]")
    fig.suptitle("FTL turning radius vs heading (stable runs; x: runs that failed after 20 s of turning)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _representatives(table):
    """One run per outcome: the clean run with the tightest radius, the decel run with the tightest
    radius, and the failing run with the smallest heading magnitude (the envelope's edge)."""
    reps = {}
    for outcome in ("clean", "decel"):
        g = table[(table.outcome == outcome) & np.isfinite(table.radius_L)]
        if len(g):
            reps[outcome] = g.loc[g.radius_L.idxmin()]
    f = table[table.outcome == "fail"]
    if len(f):
        reps["fail"] = f.loc[f.heading.abs().idxmin()]
    return reps


def render_still(r, path, quiet=True):
    """Re-runs one cell with an LCM log, cut at the tick of its failure (or 30 s into its turn), and renders its
    last frame with the display (top view, working volumes and footholds shown). False when it cannot."""
    display = paths.binary("asv_display")
    sim = runner.sim_binary()
    if not os.access(display, os.X_OK):
        ui.warn(f"no still: {paths.rel(display)} was not built")
        return False
    sc = tr.scenario(r.working_volume, r.speed, r.heading, r["dt"], r.steering_law, r.period_law)
    t0 = sc["commands"][1]["t"]
    end = r.fail_t if r.outcome == "fail" and math.isfinite(r.fail_t) else t0 + 30.0
    sc["duration"] = round(max(end, t0 + 1.0), 6)
    with tempfile.TemporaryDirectory(prefix="asv-still-") as tmp:
        sp, log, frames = os.path.join(tmp, "s.json"), os.path.join(tmp, "s.lcmlog"), os.path.join(tmp, "f")
        with open(sp, "w") as f:
            json.dump(sc, f)
        r1 = subprocess.run([sim, sp, "--log", log, "--quiet"], capture_output=True, text=True, timeout=600)
        if not os.path.exists(log):
            ui.warn(f"no still: asv_sim exit {r1.returncode}: {r1.stderr.strip()[-300:]}")
            return False
        # three frames: the start, the middle and the end of the log (the failure, or 30 s into the turn)
        fps = 2.0 / float(sc["duration"])
        cmd = [
            display,
            "--from-log",
            log,
            "--png-dir",
            frames,
            "--fps",
            repr(fps),
            "--size",
            "960x720",
            "--view",
            "top",
            "--volumes",
            "--footholds",
            "--quiet",
        ]
        r2 = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        pngs = sorted(os.listdir(frames)) if os.path.isdir(frames) else []
        if r2.returncode != 0 or not pngs:
            ui.warn(f"no still: asv_display exit {r2.returncode}: {r2.stderr.strip()[-300:]}")
            return False
        shutil.copyfile(os.path.join(frames, pngs[-1]), path)
    return True


def _caption(r):
    s = f"{r.working_volume}, {r.speed:g} m/s, heading {r.heading:+g} rad: {r.outcome}"
    if r.outcome == "fail":
        s += f" ({r.fail_kind}" + (f", leg {int(r.fail_leg)}" if r.fail_leg else "") + f" at {r.fail_deg:.1f}° of turn)"
        s += f": {r.fail_detail}"
    elif math.isfinite(r.radius_L):
        s += f", radius {r.radius_L:.3g} L"
    return s


def write_turning(outdir, table, command=None, stills=True, quiet=True):
    os.makedirs(outdir, exist_ok=True)
    table.to_csv(os.path.join(outdir, "turning.csv"), index=False)
    plot_envelope(
        table,
        os.path.join(outdir, "envelope_thesis.png"),
        "thesis",
        "FTL steering envelope, the thesis's definition (planning faults only)",
    )
    plot_envelope(
        table,
        os.path.join(outdir, "envelope_strict.png"),
        "strict",
        "FTL steering envelope, strict (working volume, deceleration, planning)",
    )
    plot_radius(table, os.path.join(outdir, "radius.png"))
    limits = table.attrs.get("limits")
    if limits is not None:
        limits.to_csv(os.path.join(outdir, "limits.csv"), index=False)
    model_df = table.attrs.get("model")
    still_lines = []
    if stills:
        for outcome, r in _representatives(table).items():
            name = f"still_{outcome}.png"
            if render_still(r, os.path.join(outdir, name), quiet):
                still_lines.append(f"![{outcome}]({name})\n\n*{_caption(r)}*\n")
    tight = table.attrs.get("tightest")
    fails = table.attrs.get("failures")
    lines = [
        "# FTL turning envelope",
        "",
        f"Command: `{command or './asv experiment turning'}`  ",
        f"Engine: {table.attrs['engine']['git']} (asv_sim sha256 {table.attrs['engine']['sha256'][:12]}); "
        f"{len(table)} grid runs; of all runs {table.attrs['executed']} executed, {table.attrs['cached']} from the cache, "
        f"{table.attrs['wall_s']:.0f} s.",
        "",
        "Each run: straight for max(20 s, 6 m / speed), then the heading held until the body has turned 2π or "
        "600 s have passed; the rules of outcome and radius are in docs/reproduction.md.",
        "",
        "## The thesis (ch. V)",
        "",
        f"> {THESIS_TURNING}",
        "",
        f"> {THESIS_FULL}",
        "",
        f"> {THESIS_SHAPE}",
        "",
        "## Tightest radii (body lengths, 3.10 m; over the grid and, with --bisect, the bisection runs)",
        "",
    ]
    if tight is not None and len(tight):
        t = tight.copy()
        t["thesis_radius_L"] = [THESIS_RADIUS.get(w, math.nan) for w in t.working_volume]
        lines += [md_table(t), ""]
    if limits is not None:
        lines += ["## Heading limits (bisected to 0.002 rad, strict rule)", "", md_table(limits), ""]
    if model_df is not None and len(model_df):
        lines += [
            "## The envelope model's heading limits (docs/reproduction.md, section 3)",
            "",
            md_table(model_df),
            "",
        ]
    if fails is not None and len(fails):
        lines += [
            "## Where and why runs fail",
            "",
            md_table(fails),
            "",
            "`within_4_deg`: failures within the first four degrees of the turn (the thesis's words).",
            "",
        ]
    lines += [
        "## Plots",
        "",
        "![envelope, thesis's definition](envelope_thesis.png)",
        "",
        "![envelope, strict](envelope_strict.png)",
        "",
        "![radius](radius.png)",
        "",
    ]
    if still_lines:
        lines += ["## One run per outcome (the display, top view; red volume: the foot outside it)", ""] + still_lines
    lines += [
        "## Every run",
        "",
        md_table(
            table,
            [
                "working_volume",
                "speed",
                "heading",
                "outcome",
                "radius_L",
                "decel_duty",
                "fail_kind",
                "fail_leg",
                "fail_deg",
                "thesis_outcome",
            ],
        ),
        "",
    ]
    with open(os.path.join(outdir, "report.md"), "w") as f:
        f.write("\n".join(lines))


def plot_dt(summary, limits, path):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for (wv, rule), g in summary.groupby(["working_volume", "rule"]):
        g = g.sort_values("dt")
        axes[0].plot(g["dt"], g.speed_limit, "o-", label=f"{wv}, {rule}")
        axes[1].plot(g["dt"], g.heading_limit_left, "o-", label=f"{wv}, {rule}, left")
        axes[1].plot(g["dt"], g.heading_limit_right, "s--", label=f"{wv}, {rule}, right")
    axes[0].set_xlabel("tick dt [s]")
    axes[0].set_ylabel("speed limit [m/s]")
    axes[0].set_title("speed limit (straightest turn of the grid stable)")
    axes[1].set_xlabel("tick dt [s]")
    axes[1].set_ylabel("heading limit, max over speeds [rad]")
    axes[1].set_title("heading limit (bisected to 0.002 rad)")
    for ax in axes:
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("FTL envelope vs tick length")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_envelope_dt(outdir, summary, command=None, quiet=True):
    os.makedirs(outdir, exist_ok=True)
    table, limits = summary.attrs["table"], summary.attrs["limits"]
    summary.to_csv(os.path.join(outdir, "envelope_dt.csv"), index=False)
    table.to_csv(os.path.join(outdir, "runs.csv"), index=False)
    limits.to_csv(os.path.join(outdir, "limits.csv"), index=False)
    plot_dt(summary, limits, os.path.join(outdir, "envelope_dt.png"))
    lines = [
        "# The envelope vs the tick (display time interval)",
        "",
        f"Command: `{command or './asv experiment envelope-dt'}`  ",
        f"Engine: {summary.attrs['engine']['git']}; {summary.attrs['executed']} runs executed, "
        f"{summary.attrs['cached']} from the cache, {summary.attrs['wall_s']:.0f} s.",
        "",
        f"> {THESIS_DT} (the thesis, ch. V)",
        "",
        md_table(summary),
        "",
        "![envelope vs dt](envelope_dt.png)",
        "",
        "## Heading limits per speed",
        "",
        md_table(limits[["working_volume", "dt", "rule", "speed", "side", "limit", "outcome_at_limit"]]),
        "",
    ]
    with open(os.path.join(outdir, "report.md"), "w") as f:
        f.write("\n".join(lines))


def plot_wave_grid(table, path):
    """The smallest static margin of every cell, the stability law's against the listing's."""
    plt = _plt()
    lst = table[table.period_law == "listing"].set_index(["vx", "vy", "wz"])
    stb = table[table.period_law == "stability"].set_index(["vx", "vy", "wz"])
    both = lst.join(stb, lsuffix="_l", rsuffix="_s", how="inner")
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    if len(both):
        sc = ax.scatter(both.min_margin_l, both.min_margin_s, c=both.speed_l, cmap="viridis", s=22)
        fig.colorbar(sc, ax=ax, label="|v| [m/s]")
        lo = float(min(both.min_margin_l.min(), both.min_margin_s.min(), 0.0)) - 0.02
        hi = float(max(both.min_margin_l.max(), both.min_margin_s.max())) + 0.02
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=0.8, label="equal")
        ax.axhline(wg.MIN_MARGIN_GOAL, color="tab:green", lw=0.8, ls="--", label="0.05 m")
        ax.axvline(0.0, color="tab:red", lw=0.8, ls=":", label="listing's margin 0")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel("smallest static margin, listing's period law [m]")
    ax.set_ylabel("smallest static margin, stability period law [m]")
    ax.set_title("Wave gait over the command grid: static margin per cell")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_wave_grid(outdir, table, command=None):
    os.makedirs(outdir, exist_ok=True)
    table.to_csv(os.path.join(outdir, "wave_grid.csv"), index=False)
    have_both = set(wg.PERIOD_LAWS) <= set(table.period_law)
    if have_both:
        plot_wave_grid(table, os.path.join(outdir, "margins.png"))
    cells = len(table) // max(1, table.period_law.nunique())
    lines = [
        "# The wave gait over a grid of commands, both period laws",
        "",
        f"Command: `{command or './asv experiment wave-grid'}`  ",
        f"Engine: {table.attrs['engine']['git']} (asv_sim sha256 {table.attrs['engine']['sha256'][:12]}); "
        f"{cells} cells per law; {table.attrs['executed']} runs executed, {table.attrs['cached']} from the cache, "
        f"{table.attrs['wall_s']:.0f} s.",
        "",
        f"Each run: vx {wg.PRIOR_VX:g} m/s from rest, at t = {wg.CHANGE_T:g} s (mid-stride) the cell's command, "
        f"held {wg.HOLD_S:g} s; the constrained working volume. Figures over the whole run (docs/reproduction.md, "
        "\"The wave grid\").",
        "",
        "## Per period law",
        "",
        md_table(pd.DataFrame(table.attrs["summary"])),
        "",
    ]
    goals = table.attrs.get("goals")
    if goals:
        lines += [
            "## The goals (stability law against the listing's)",
            "",
            f"- minimum static margin >= 0.05 m wherever the listing's law keeps it >= 0: "
            f"{goals['stability_margin_ge_0.05_there']} of {goals['listing_margin_ge_0']} cells (smallest "
            f"{_fmt(goals['stability_min_margin_there'])} m): {'met' if goals['margin_goal_met'] else 'missed'}",
            f"- no foot outside its volume after the change: {goals['stability_cells_cwv_after']} cells with one "
            f"(listing's law: {goals['listing_cells_cwv_after']}): {'met' if goals['cwv_goal_met'] else 'missed'}",
            f"- fewer deceleration ticks: {goals['decel_ticks_stability']} against {goals['decel_ticks_listing']}: "
            f"{'met' if goals['decel_goal_met'] else 'missed'}",
            "",
            "![margins](margins.png)",
            "",
        ]
    lines += [
        "## Every run",
        "",
        md_table(table, [c for c in wg.COLUMNS if c not in ("key", "planning")]),
        "",
    ]
    with open(os.path.join(outdir, "report.md"), "w") as f:
        f.write("\n".join(lines))
