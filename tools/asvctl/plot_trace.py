#!/usr/bin/env python3
"""Plot an asv_sim trace (top view): body path, footholds per leg, body outline at start and end.

Usage: plot_trace.py TRACE.csv OUT.png [--title T]

Earth x is horizontal, earth y vertical, equal aspect. A foothold of leg i is its earth foot position
(leg{i}_ex, leg{i}_ey) at each touchdown: the first row of each run of consecutive rows with
leg{i}_state == 0 (support); a leg that starts in support has a foothold at the first row. The body
outline is a 3.1 m x 1.0 m rectangle centred on (x, y), turned by yaw. The path line is broken where
the body jumps more than 0.5 m between rows (a scenario reset).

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


def body_outline(x, y, yaw):
    """Corners (closed polygon) of the body rectangle at pose (x, y, yaw)."""
    hl, hw = BODY_LENGTH / 2.0, BODY_WIDTH / 2.0
    c, s = math.cos(yaw), math.sin(yaw)
    pts = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]
    return [x + c * px - s * py for px, py in pts], [y + s * px + c * py for px, py in pts]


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


def plot(trace, out_png, title=None):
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
    args = ap.parse_args(argv)
    try:
        trace = read_trace(args.trace)
    except BadInput as e:
        print(f"plot_trace.py: error: {e}", file=sys.stderr)
        return 2
    print_footholds(trace)
    parent = os.path.dirname(os.path.abspath(args.out))
    try:
        os.makedirs(parent, exist_ok=True)
        plot(trace, args.out, args.title)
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
