#!/usr/bin/env python3
"""Plot an asv_sim trace (top view): body path, footholds per leg, body outline at start and end.

Usage: plot_trace.py TRACE.csv OUT.png [--title T] [--no-terrain]

Earth x is horizontal, earth y vertical, equal aspect. A foothold of leg i is its earth foot position
(leg{i}_ex, leg{i}_ey) at each touchdown: the first row of each run of consecutive rows with
leg{i}_state == 0 (support); a leg that starts in support has a foothold at the first row. The body
outline is a 3.1 m x 1.0 m rectangle centred on (x, y), turned by yaw. The path line is broken where
the body jumps more than 0.5 m between rows (a scenario reset).

With a terrain (the run's metadata TRACE.csv.json has the scenario's "terrain" object, docs/terrain.md) the plot
also shows the true terrain's height contours under the path, every 0.01 m or more (about twelve levels over the
plot's extent), labelled in metres. The heights come from core's Terrain through build/bin/asv_terrain_heights
(--metadata TRACE.csv.json): never from a second implementation here. A run without a terrain (no metadata, or no
"terrain" in it) gives the plot as before; --no-terrain leaves the contours out.

Also prints the footholds on stdout: per leg the count and the first and last positions.
Exit status: 0 ok, 1 cannot write the plot, 2 bad input (missing file/columns, no rows, bad numbers).
Needs only numpy and matplotlib (the project venv: .venv/bin/python -m asvctl.plot_trace ...).
"""

import argparse
import csv
import math
import os
import sys

NUM_LEGS = 6
BODY_LENGTH = 3.1  # m, along body x
BODY_WIDTH = 1.0  # m
STATE_SUPPORT = 0
PATH_JUMP = 0.5  # m between two rows: a reset, not walking; the path line is broken there
TERRAIN_MARGIN = 3.0  # m around the path and the footholds: the contours' extent
TERRAIN_POINTS = 240  # grid points along the longer side of that extent (at most; the step at least 0.05 m)
HEIGHTS_BINARY = "asv_terrain_heights"


class BadInput(Exception):
    pass


def read_trace(path):
    """Return a dict column -> numpy array for the columns the plot needs."""
    import numpy as np

    needed = ["t", "x", "y", "yaw"]
    for i in range(1, NUM_LEGS + 1):
        needed += [f"leg{i}_state", f"leg{i}_ex", f"leg{i}_ey"]
    try:
        f = open(path, newline="")
    except OSError as e:
        raise BadInput(f"cannot read {path}: {e.strerror}") from None
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise BadInput(f"{path} is empty") from None
        header = [h.strip() for h in header]
        index = {name: k for k, name in enumerate(header)}
        missing = [c for c in needed if c not in index]
        if missing:
            raise BadInput(f"{path}: missing column(s): {', '.join(missing)}")
        cols = {c: [] for c in needed}
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            for c in needed:
                k = index[c]
                if k >= len(row):
                    raise BadInput(f"{path}:{lineno}: row has {len(row)} fields, expected at least {k + 1}")
                try:
                    cols[c].append(float(row[k]))
                except ValueError:
                    raise BadInput(f"{path}:{lineno}: column {c}: not a number: {row[k]!r}") from None
    if not cols["t"]:
        raise BadInput(f"{path}: no data rows")
    return {c: np.asarray(v, dtype=float) for c, v in cols.items()}


def footholds(trace, leg):
    """(rows, ex, ey) of the touchdowns of leg (1..6)."""
    import numpy as np

    support = np.rint(trace[f"leg{leg}_state"]).astype(int) == STATE_SUPPORT
    starts = support.copy()
    starts[1:] &= ~support[:-1]
    rows = np.flatnonzero(starts)
    return rows, trace[f"leg{leg}_ex"][rows], trace[f"leg{leg}_ey"][rows]


def plot_extent(trace):
    """x0, x1, y0, y1 of the path and the footholds, TERRAIN_MARGIN around them."""
    import numpy as np

    xs = [trace["x"]] + [trace[f"leg{i}_ex"] for i in range(1, NUM_LEGS + 1)]
    ys = [trace["y"]] + [trace[f"leg{i}_ey"] for i in range(1, NUM_LEGS + 1)]
    x, y = np.concatenate(xs), np.concatenate(ys)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    m = TERRAIN_MARGIN
    return float(x.min()) - m, float(x.max()) + m, float(y.min()) - m, float(y.max()) + m


def body_outline(x, y, yaw):
    """Corners (closed polygon) of the body rectangle at pose (x, y, yaw)."""
    hl, hw = BODY_LENGTH / 2.0, BODY_WIDTH / 2.0
    c, s = math.cos(yaw), math.sin(yaw)
    pts = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]
    return [x + c * px - s * py for px, py in pts], [y + s * px + c * py for px, py in pts]


def terrain_metadata(trace_path):
    """The run's terrain object from TRACE.csv.json (None without metadata or without a terrain)."""
    import json

    meta = trace_path + ".json"
    if not os.path.exists(meta):
        return None
    try:
        with open(meta) as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        raise BadInput(f"{meta}: cannot read the metadata: {e}") from None
    for key in ("scenario", "options"):  # the scenario's options (docs/trace_format.md)
        opts = m.get(key)
        if isinstance(opts, dict) and isinstance(opts.get("terrain"), dict):
            return opts["terrain"]
    return None


def terrain_heights(trace_path, x0, x1, y0, y1, binary=None):
    """(xs, ys, Z) of the true terrain over [x0, x1] x [y0, y1] from asv_terrain_heights --metadata (core's
    Terrain), or None when the run had no terrain."""
    import subprocess

    import numpy as np

    if binary is None:
        from asvctl import paths  # noqa: PLC0415

        binary = paths.binary(HEIGHTS_BINARY)
    if not os.access(binary, os.X_OK):
        raise BadInput(f"{binary} is missing: build it (./asv build) to draw the terrain's contours")
    step = max(0.05, max(x1 - x0, y1 - y0) / TERRAIN_POINTS)
    cmd = [binary, "--metadata", trace_path + ".json", "--step", repr(step)]
    cmd += ["--x0", repr(x0), "--x1", repr(x1), "--y0", repr(y0), "--y1", repr(y1)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise BadInput(f"{r.stderr.strip() or 'exit ' + str(r.returncode)}")
    lines = r.stdout.splitlines()
    if not lines or lines[0] == "kind none":
        return None
    _, nx, ny, gx, gy, gs = lines[1].split()
    nx, ny, gx, gy, gs = int(nx), int(ny), float(gx), float(gy), float(gs)
    z = np.array([[float(v) for v in line.split()] for line in lines[2 : 2 + ny]], dtype=float)
    if z.shape != (ny, nx):
        raise BadInput(f"{HEIGHTS_BINARY}: expected {ny} x {nx} heights, got {z.shape}")
    return gx + gs * np.arange(nx), gy + gs * np.arange(ny), z


def contour_levels(z):
    """About twelve round levels over the heights, at least 0.01 m apart (None: a level ground, no contour)."""
    import numpy as np

    lo, hi = float(np.min(z)), float(np.max(z))
    if hi - lo < 1e-6:
        return None
    raw = (hi - lo) / 12.0
    step = 0.01
    for s in (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0):
        step = s
        if s >= raw:
            break
    return np.arange(math.floor(lo / step) * step, hi + step, step)


def print_footholds(trace, out=sys.stdout):
    t = trace["t"]
    print("footholds (earth frame, m): leg, count, first (t, x, y), last (t, x, y)", file=out)
    for leg in range(1, NUM_LEGS + 1):
        rows, ex, ey = footholds(trace, leg)
        if len(rows) == 0:
            print(f"  leg {leg}: 0 footholds", file=out)
            continue
        first = f"t={t[rows[0]]:.3f} ({ex[0]:.3f}, {ey[0]:.3f})"
        last = f"t={t[rows[-1]]:.3f} ({ex[-1]:.3f}, {ey[-1]:.3f})"
        print(f"  leg {leg}: {len(rows)} footholds, first {first}, last {last}", file=out)


def plot(trace, out_png, title=None, terrain=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x, y, yaw = trace["x"], trace["y"], trace["yaw"]
    fig, ax = plt.subplots(figsize=(10, 7), dpi=110)
    # Break the path line where the pose jumps (a scenario "reset" puts the body back at the origin).
    px, py = x.copy(), y.copy()
    jumps = np.flatnonzero(np.hypot(np.diff(x), np.diff(y)) > PATH_JUMP) + 1
    px, py = np.insert(px, jumps, np.nan), np.insert(py, jumps, np.nan)
    ax.plot(px, py, color="0.25", linewidth=1.4, label="body path", zorder=3)

    for k, style, _name in ((0, "--", "start"), (-1, "-", "end")):
        bx, by = body_outline(x[k], y[k], yaw[k])
        ax.plot(bx, by, style, color="0.45", linewidth=1.0, zorder=2)
    ax.plot(
        [x[0]],
        [y[0]],
        marker="o",
        color="tab:green",
        markersize=9,
        linestyle="none",
        markeredgecolor="black",
        label="start",
        zorder=5,
    )
    ax.plot(
        [x[-1]],
        [y[-1]],
        marker="s",
        color="tab:red",
        markersize=9,
        linestyle="none",
        markeredgecolor="black",
        label="end",
        zorder=5,
    )
    # Body heading at start and end: a short line from the centre toward the front.
    for k in (0, -1):
        hl = BODY_LENGTH / 2.0
        ax.plot(
            [x[k], x[k] + hl * math.cos(yaw[k])],
            [y[k], y[k] + hl * math.sin(yaw[k])],
            color="0.45",
            linewidth=1.0,
            zorder=2,
        )

    if terrain is not None:  # the true terrain's contours under everything
        tx, ty, tz = terrain
        levels = contour_levels(tz)
        if levels is not None:
            ax.contourf(tx, ty, tz, levels=levels, cmap="terrain", alpha=0.35, zorder=0)
            cs = ax.contour(tx, ty, tz, levels=levels, colors="0.35", linewidths=0.6, zorder=1)
            ax.clabel(cs, fmt="%.2f m", fontsize=7)
        else:
            ax.text(
                0.99,
                0.01,
                f"level terrain at {tz.flat[0]:.2f} m",
                transform=ax.transAxes,
                fontsize=8,
                ha="right",
                va="bottom",
                color="0.3",
            )

    colors = plt.get_cmap("tab10").colors
    leg_colors = [colors[i] for i in (0, 1, 2, 4, 6, 9)]
    for leg in range(1, NUM_LEGS + 1):
        _, ex, ey = footholds(trace, leg)
        ax.scatter(
            ex, ey, s=22, color=leg_colors[leg - 1], edgecolors="black", linewidths=0.3, label=f"leg {leg}", zorder=4
        )

    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("earth x [m]")
    ax.set_ylabel("earth y [m]")
    ax.grid(True, linewidth=0.4, alpha=0.6)
    t = trace["t"]
    ax.set_title(title or "ASV trace (top view)")
    ax.text(
        0.01,
        0.01,
        f"t = {t[0]:.2f} .. {t[-1]:.2f} s, {len(t)} rows; outline dashed = start, solid = end",
        transform=ax.transAxes,
        fontsize=8,
        color="0.3",
        va="bottom",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="plot_trace.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("trace", metavar="TRACE.csv")
    ap.add_argument("out", metavar="OUT.png")
    ap.add_argument("--title", metavar="T", help="plot title (default: a generic one)")
    ap.add_argument("--no-terrain", action="store_true", help="no terrain contours even when the run had a terrain")
    args = ap.parse_args(argv)
    terrain = None
    try:
        trace = read_trace(args.trace)
        if not args.no_terrain and terrain_metadata(args.trace) is not None:
            terrain = terrain_heights(args.trace, *plot_extent(trace))
    except BadInput as e:
        print(f"plot_trace.py: error: {e}", file=sys.stderr)
        return 2
    print_footholds(trace)
    parent = os.path.dirname(os.path.abspath(args.out))
    try:
        os.makedirs(parent, exist_ok=True)
        plot(trace, args.out, args.title, terrain)
    except (OSError, ValueError) as e:
        print(f"plot_trace.py: error: cannot write {args.out}: {e}", file=sys.stderr)
        return 1
    print(f"plot written to {args.out}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
