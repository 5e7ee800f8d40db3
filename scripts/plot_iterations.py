#!/usr/bin/env python3
"""Figures and tables of the iterations study (docs/iterations.md), from the
CSV files tools/iterations_study writes (every shard's).

    plot_iterations.py STUDY_DIR [--figures DIR]

iterations_success.png -- success rate and closed-loop cost against the cap;
iterations_gap.png     -- the returned plan's optimality gap against Ipopt,
                          samples away from upright and near it apart;
iterations_time.png    -- the step's solve time (p50, p99, max) and SQP
                          iterations against the cap;
iterations_trace.png   -- one run's angle and input for caps 4 and converged,
                          both profiles (the paper's limit cycle).
Prints the tables docs/iterations.md quotes.
"""
import argparse
import csv
import glob
import math
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"default": "tab:blue", "paper": "tab:red"}


def read_all(folder, prefix):
    rows = []
    for path in sorted(glob.glob(os.path.join(folder, f"{prefix}-*.csv"))):
        with open(path, newline="") as f:
            rows += list(csv.DictReader(f))
    return rows


def quantile(values, q):
    if not values:
        return float("nan")
    v = sorted(values)
    i = min(len(v) - 1, max(0, int(math.floor(q * (len(v) - 1) + 0.5))))
    return v[i]


def cap_label(cap, caps):
    return "conv." if cap == max(caps) and cap >= 20 else str(cap)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study")
    ap.add_argument("--figures", default=None, help="where the PNGs go (default: the study folder)")
    args = ap.parse_args()
    out = args.figures or args.study
    os.makedirs(out, exist_ok=True)
    runs = read_all(args.study, "runs")
    gaps = read_all(args.study, "gaps")
    traces = read_all(args.study, "traces")
    profiles = [p for p in ("default", "paper") if any(r["profile"] == p for r in runs)]
    caps = sorted({int(r["cap"]) for r in runs})
    labels = [cap_label(c, caps) for c in caps]
    xs = list(range(len(caps)))

    # Success and closed-loop cost.
    print("| cap | " + " | ".join(f"{p} success | {p} median cost" for p in profiles) + " |")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for p in profiles:
        rates, costs, lo, hi = [], [], [], []
        for c in caps:
            rs = [r for r in runs if r["profile"] == p and int(r["cap"]) == c]
            ok = sum(int(r["pass"]) for r in rs)
            rates.append(100.0 * ok / max(1, len(rs)))
            cl = [float(r["closed_loop_cost"]) for r in rs]
            costs.append(statistics.median(cl) if cl else float("nan"))
            lo.append(quantile(cl, 0.25))
            hi.append(quantile(cl, 0.75))
        ax1.plot(xs, rates, "o-", color=COLOURS[p], label=p)
        ax2.plot(xs, costs, "o-", color=COLOURS[p], label=f"{p} (median, IQR)")
        ax2.fill_between(xs, lo, hi, color=COLOURS[p], alpha=0.2)
    for i, c in enumerate(caps):
        row = [labels[i]]
        for p in profiles:
            rs = [r for r in runs if r["profile"] == p and int(r["cap"]) == c]
            ok = sum(int(r["pass"]) for r in rs)
            cl = [float(r["closed_loop_cost"]) for r in rs]
            row += [f"{ok}/{len(rs)}", f"{statistics.median(cl):.0f}" if cl else "-"]
        print("| " + " | ".join(row) + " |")
    ax1.set_xticks(xs, labels)
    ax1.set_xlabel("SQP iteration cap")
    ax1.set_ylabel("swing-ups that pass (%)")
    ax1.set_ylim(-5, 105)
    ax1.grid(alpha=0.3)
    ax1.legend()
    ax2.set_xticks(xs, labels)
    ax2.set_xlabel("SQP iteration cap")
    ax2.set_ylabel("closed-loop cost  Σ xᵀQx + Ru² (paper's Q, R)")
    ax2.set_yscale("log")
    ax2.grid(alpha=0.3, which="both")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "iterations_success.png"), dpi=110)
    plt.close(fig)

    # Optimality gap, samples away from upright (|theta| > 0.6 rad at x0)
    # and near it apart: relative away from upright (the optimum is ~1e3),
    # absolute near it (balancing, the optimum is ~1e-3..1, and a relative
    # gap of a tiny optimum says little; floored at 1e-8 for the log scale).
    if gaps:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        print("\n| cap | " + " | ".join(f"{p} away: median / p90 relative | {p} near upright: median / p90 absolute"
                                       for p in profiles) + " |")
        table = {}
        regimes = (("away from upright (|θ| > 0.6 rad)", lambda th: abs(th) > 0.6, True),
                   ("near upright (|θ| ≤ 0.6 rad)", lambda th: abs(th) <= 0.6, False))
        for ai, (regime, test, relative) in enumerate(regimes):
            ax = axes[ai]
            for p in profiles:
                med, p90, p10 = [], [], []
                for c in caps:
                    gs = [g for g in gaps if g["profile"] == p and int(g["cap"]) == c and test(
                        math.remainder(float(g["theta"]), 2 * math.pi)) and g["best"] not in ("inf", "")]
                    d = [float(g["plan_merit"]) - float(g["best"]) for g in gs]
                    if relative:
                        d = [x / abs(float(g["best"])) for x, g in zip(d, gs)]
                    floor = 1e-6 if relative else 1e-8
                    d = [max(x, floor) for x in d]
                    med.append(quantile(d, 0.5))
                    p90.append(quantile(d, 0.9))
                    p10.append(quantile(d, 0.1))
                    table[(p, c, ai)] = (quantile(d, 0.5), quantile(d, 0.9), len(d))
                ax.plot(xs, med, "o-", color=COLOURS[p], label=f"{p} median")
                ax.fill_between(xs, p10, p90, color=COLOURS[p], alpha=0.2, label=f"{p} p10–p90")
            ax.set_yscale("log")
            ax.set_xticks(xs, labels)
            ax.set_xlabel("SQP iteration cap")
            ax.set_title(regime)
            ax.grid(alpha=0.3, which="both")
        axes[0].set_ylabel("plan merit / Ipopt's best − 1")
        axes[1].set_ylabel("plan merit − Ipopt's best")
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "iterations_gap.png"), dpi=110)
        plt.close(fig)
        for i, c in enumerate(caps):
            row = [labels[i]]
            for p in profiles:
                m, q9, n = table[(p, c, 0)]
                row.append(f"{100 * m:.2g} % / {100 * q9:.2g} % ({n})")
                m, q9, n = table[(p, c, 1)]
                row.append(f"{m:.2g} / {q9:.2g} ({n})")
            print("| " + " | ".join(row) + " |")
        # The first input's sign against Ipopt's best, swinging samples.
        print("\nfirst input of the opposite sign to Ipopt's best (|u0| > 0.05 in both), away from upright:")
        for p in profiles:
            cells = []
            for c in caps:
                gs = [g for g in gaps if g["profile"] == p and int(g["cap"]) == c
                      and abs(math.remainder(float(g["theta"]), 2 * math.pi)) > 0.6
                      and abs(float(g["u0_plan"])) > 0.05 and abs(float(g["u0_best"])) > 0.05]
                opp = sum(float(g["u0_plan"]) * float(g["u0_best"]) < 0 for g in gs)
                cells.append(f"{cap_label(c, caps)}: {opp}/{len(gs)}")
            print(f"  {p}: " + ", ".join(cells))
        secs = [float(g["ipopt_s"]) for g in gaps]
        print(f"\n{len(gaps)} gap samples, Ipopt (3 starts) median {statistics.median(secs):.2f} s a sample")

    # Solve times, and the SQP iterations a step takes (the machine-independent work).
    fig, (ax, axi) = plt.subplots(1, 2, figsize=(10, 4))
    for p in profiles:
        ys = []
        for c in caps:
            rs = [float(r["mean_sqp_iterations"]) for r in runs if r["profile"] == p and int(r["cap"]) == c]
            ys.append(statistics.mean(rs) if rs else float("nan"))
        axi.plot(xs, ys, "o-", color=COLOURS[p], label=p)
    axi.set_xticks(xs, labels)
    axi.set_xlabel("SQP iteration cap")
    axi.set_ylabel("SQP iterations a step (mean over the runs' steps)")
    axi.set_yscale("log")
    axi.grid(alpha=0.3, which="both")
    axi.legend()
    print("\n| cap | " + " | ".join(f"{p} iterations a step | {p} p50 / p99 / max (ms)" for p in profiles) + " |")
    for p in profiles:
        for key, style in (("step_p50_ms", "o-"), ("step_p99_ms", "s--"), ("step_max_ms", "^:")):
            ys = []
            for c in caps:
                rs = [float(r[key]) for r in runs if r["profile"] == p and int(r["cap"]) == c]
                ys.append(float("nan") if not rs else statistics.median(rs) if key != "step_max_ms" else max(rs))
            ax.plot(xs, ys, style, color=COLOURS[p], label=f"{p} {key.split('_')[1]}")
    for i, c in enumerate(caps):
        row = [labels[i]]
        for p in profiles:
            rs = [r for r in runs if r["profile"] == p and int(r["cap"]) == c]
            if not rs:
                row += ["-", "-"]
                continue
            row.append(f"{statistics.mean(float(r['mean_sqp_iterations']) for r in rs):.2f}")
            row.append(f"{statistics.median(float(r['step_p50_ms']) for r in rs):.2f} / "
                       f"{statistics.median(float(r['step_p99_ms']) for r in rs):.2f} / "
                       f"{max(float(r['step_max_ms']) for r in rs):.2f}")
        print("| " + " | ".join(row) + " |")
    ax.set_yscale("log")
    ax.set_xticks(xs, labels)
    ax.set_xlabel("SQP iteration cap")
    ax.set_ylabel("control step (ms): median run's p50, p99; max of all")
    ax.axhline(25.0, color="k", lw=0.8)
    ax.text(0, 27, "25 ms budget", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "iterations_time.png"), dpi=110)
    plt.close(fig)

    # One run's trajectories: cap 4 against converged, both profiles.
    if traces:
        run = traces[0]["run"]
        shown = [4, max(caps)]
        fig, axes = plt.subplots(2, len(profiles), figsize=(5 * len(profiles), 5.5), sharex=True, squeeze=False)
        for j, p in enumerate(profiles):
            for c, colour in zip(shown, ("tab:green", "tab:purple")):
                rs = [r for r in traces if r["run"] == run and r["profile"] == p and int(r["cap"]) == c]
                if not rs:
                    continue
                t = [float(r["t"]) for r in rs]
                th = [float(r["theta"]) for r in rs]
                u = [float(r["u"]) for r in rs]
                axes[0][j].plot(t, th, color=colour, lw=1, label=f"cap {cap_label(c, caps)}")
                axes[1][j].plot(t, u, color=colour, lw=0.8)
            axes[0][j].set_title(f"{p}: run {run}")
            axes[0][j].axhline(math.pi, color="k", lw=0.5, ls=":")
            axes[0][j].axhline(-math.pi, color="k", lw=0.5, ls=":")
            axes[0][j].set_ylabel("θ (rad; 0 and 2π upright, π hanging)")
            axes[1][j].set_ylabel("u (PWM)")
            axes[1][j].set_xlabel("t (s)")
            axes[0][j].legend(fontsize=8)
            for a in axes[:, j]:
                a.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "iterations_trace.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
