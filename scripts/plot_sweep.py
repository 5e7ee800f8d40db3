#!/usr/bin/env python3
"""The map of a sweep folder, from its results.csv and summary.json.

    plot_sweep.py SWEEP_DIR

map.png -- what summary.json's "map" names ("pass": the pass rate, or a
           results.csv column) over its two axes (x, y), one marker a
           point of the design, its colour the mean over the runs there
           (the pass rate, for "pass"); failing points ringed in red. With
           more than two axes, a panel for every pair. With one axis, the
           value against it. Non-numeric axis values are spaced evenly in
           the order they first appear; log-uniform axes on a log scale.
"""
import csv
import itertools
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402


def numeric(values):
    try:
        return [float(v) for v in values], None
    except ValueError:
        order = list(dict.fromkeys(values))
        return [float(order.index(v)) for v in values], order


def cells(xs, ys, zs, fails):
    """Mean of z and whether any run failed, per distinct (x, y)."""
    acc = {}
    for x, y, z, f in zip(xs, ys, zs, fails):
        s = acc.setdefault((x, y), [0.0, 0, False])
        s[0] += z
        s[1] += 1
        s[2] = s[2] or f
    keys = sorted(acc)
    return ([k[0] for k in keys], [k[1] for k in keys], [acc[k][0] / acc[k][1] for k in keys],
            [acc[k][2] for k in keys])


def log_scale(axis):
    """A log scale with plain numbers (0.6, 1, 2) on its ticks."""
    axis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    axis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%g"))


def panel(ax, rows, xname, yname, metric, norm, cmap, log_axes):
    xs, xlabels = numeric([r[xname] for r in rows])
    ys, ylabels = numeric([r[yname] for r in rows])
    zs = [float(r["pass"]) if metric == "pass" else float(r[metric] or "nan") for r in rows]
    fails = [r["pass"] != "1" for r in rows]
    cx, cy, cz, cf = cells(xs, ys, zs, fails)
    sc = ax.scatter(cx, cy, c=cz, cmap=cmap, norm=norm, s=36, edgecolors="none")
    bad = [(x, y) for x, y, f in zip(cx, cy, cf) if f]
    if bad:
        ax.scatter([b[0] for b in bad], [b[1] for b in bad], s=90, facecolors="none", edgecolors="red",
                   linewidths=0.8)
    if xlabels:
        ax.set_xticks(range(len(xlabels)), xlabels)
    if ylabels:
        ax.set_yticks(range(len(ylabels)), ylabels)
    if xname in log_axes:
        ax.set_xscale("log")
        log_scale(ax.xaxis)
    if yname in log_axes:
        ax.set_yscale("log")
        log_scale(ax.yaxis)
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    return sc


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_sweep.py SWEEP_DIR")
    folder = sys.argv[1]
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(folder, "results.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    axes = summary["axes"]
    m = summary["map"]
    metric = m.get("metric", "pass")
    log_axes = m.get("log_axes", [])
    label = "pass rate" if metric == "pass" else metric
    cmap = "RdYlGn" if metric == "pass" else "viridis"
    if metric == "pass":
        norm = matplotlib.colors.Normalize(0.0, 1.0)
    else:
        vals = [float(r[metric]) for r in rows if r[metric] != ""]
        lo, hi = (min(vals), max(vals)) if vals else (0.0, 1.0)
        norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    title = (f"{summary['sweep']}: {summary['passed']}/{summary['runs']} passed "
             f"(95 % [{summary['pass_rate_wilson95']['lo']:.3f}, {summary['pass_rate_wilson95']['hi']:.3f}])")
    if len(axes) == 1:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        xs, xlabels = numeric([r[axes[0]] for r in rows])
        zs = [float(r["pass"]) if metric == "pass" else float(r[metric] or "nan") for r in rows]
        ok = [r["pass"] == "1" for r in rows]
        ax.scatter([x for x, o in zip(xs, ok) if o], [z for z, o in zip(zs, ok) if o], s=20, c="tab:green",
                   label="pass")
        ax.scatter([x for x, o in zip(xs, ok) if not o], [z for z, o in zip(zs, ok) if not o], s=20,
                   c="tab:red", label="fail")
        if xlabels:
            ax.set_xticks(range(len(xlabels)), xlabels)
        if axes[0] in log_axes:
            ax.set_xscale("log")
            log_scale(ax.xaxis)
        ax.set_xlabel(axes[0])
        ax.set_ylabel(label)
        ax.legend(loc="best")
        fig.suptitle(title, fontsize=10)
    elif len(axes) == 2:
        fig, ax = plt.subplots(figsize=(7, 5.5))
        sc = panel(ax, rows, m["x"], m["y"], metric, norm, cmap, log_axes)
        fig.colorbar(sc, ax=ax, label=label)
        fig.suptitle(title, fontsize=10)
    else:
        # Every pair, x on the columns, y on the rows (lower triangle).
        n = len(axes)
        fig, grid = plt.subplots(n - 1, n - 1, figsize=(3.2 * (n - 1) + 1.5, 3.0 * (n - 1)), squeeze=False)
        sc = None
        for i, j in itertools.product(range(n - 1), range(n - 1)):
            ax = grid[i][j]
            if j > i:
                ax.axis("off")
                continue
            sc = panel(ax, rows, axes[j], axes[i + 1], metric, norm, cmap, log_axes)
        fig.colorbar(sc, ax=grid, label=label)
        fig.suptitle(title, fontsize=10)
    fig.savefig(os.path.join(folder, "map.png"), dpi=110, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    main()
