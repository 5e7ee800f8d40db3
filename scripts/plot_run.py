#!/usr/bin/env python3
"""Figures of a run folder, from its log.csv, timing.csv, prediction.csv and
scenario.yaml, and of a replay folder, from its replay.csv. Each figure is
drawn when its file is there.

    plot_run.py RUN_DIR

response.png -- cart position, pendulum angle and input against time with
                their limits (the paper's Figs. 5 and 6);
timing.png   -- histogram of solve times coloured by SQP iteration count, and
                of cost-function evaluation times (the paper's Fig. 7);
deadline.png -- for a run over UDP (deadline.csv, here or in controller/):
                histograms of the frame-to-command latency and of the frame
                period's deviation from the sample period, misses marked;
prediction.png -- the controller's model against the measurement h samples
                later (prediction.csv): the signed p and theta errors against
                the start sample's time, and their RMS and max against h;
replay.png   -- `testbench replay` (replay.csv): recorded and replayed
                commands against time, and their difference.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def scenario_limits(run_dir):
    """u_max and p_max from the resolved scenario (simple key lookup)."""
    limits = {"u_max": 0.5, "p_max": 0.7, "name": os.path.basename(run_dir.rstrip("/"))}
    try:
        with open(os.path.join(run_dir, "scenario.yaml")) as f:
            section = ""
            for line in f:
                if not line.startswith(" ") and ":" in line:
                    section = line.split(":")[0].strip()
                    if section == "name":
                        limits["name"] = line.split(":", 1)[1].strip()
                key = line.strip().split(":")[0]
                if section == "controller" and key in ("u_max", "p_max"):
                    limits[key] = float(line.split(":", 1)[1])
    except OSError:
        pass
    return limits


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def response(run_dir, rows, lim):
    t = [float(r["t"]) for r in rows]
    p = [float(r["p"]) for r in rows]
    th = [wrap(float(r["theta"])) for r in rows]
    # Break the line where the wrapped angle jumps by a turn.
    th = [float("nan") if i and abs(a - th[i - 1]) > math.pi else a for i, a in enumerate(th)]
    u = [float(r["u_applied"]) for r in rows]
    sp = [float(r["set_point"]) for r in rows]
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    ax[0].plot(t, p, color="tab:blue", label="cart position p")
    if any(abs(s) > 0 for s in sp):
        ax[0].plot(t, sp, color="tab:gray", lw=1, ls="--", label="set-point")
    for s in (-1, 1):
        ax[0].axhline(s * lim["p_max"], color="tab:red", lw=1, ls=":")
    ax[0].set_ylabel("p [m]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, th, color="tab:green", label="pendulum angle (0 upright)")
    ax[1].axhline(0.0, color="tab:gray", lw=0.8)
    ax[1].set_ylabel("theta [rad]")
    ax[1].set_ylim(-math.pi * 1.05, math.pi * 1.05)
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].step(t, u, where="post", color="tab:purple", label="PWM on the motor")
    for s in (-1, 1):
        ax[2].axhline(s * lim["u_max"], color="tab:red", lw=1, ls=":")
    ax[2].set_ylabel("u [PWM]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{lim['name']}: response (dotted: limits)")
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "response.png"), dpi=110)
    plt.close(fig)


def timing(run_dir, rows):
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5))
    by_iter = {}
    for r in rows:
        by_iter.setdefault(int(r["sqp_iterations"]), []).append(1e3 * float(r["solve_time_s"]))
    if by_iter:
        lo = min(min(v) for v in by_iter.values())
        hi = max(max(v) for v in by_iter.values())
        bins = 50 if hi > lo else 1
        keys = sorted(by_iter)
        ax[0].hist([by_iter[k] for k in keys], bins=bins, stacked=True,
                   label=[f"{k} SQP iteration{'s' if k != 1 else ''}" for k in keys])
        ax[0].legend(fontsize=8)
    ax[0].set_xlabel("solve time of one control step [ms]")
    ax[0].set_ylabel("samples")
    ev = [1e6 * float(r["cost_eval_time_s"]) for r in rows if float(r["cost_eval_time_s"]) > 0]
    if ev:
        ax[1].hist(ev, bins=50, color="tab:orange")
    ax[1].set_xlabel("time of one cost-function evaluation (mean in the step) [us]")
    ax[1].set_ylabel("samples")
    fig.suptitle("timing (wall clock; differs from run to run)")
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "timing.png"), dpi=110)
    plt.close(fig)


def deadline(run_dir, rows, sample_s):
    lat = [float(r["latency_s"]) * 1e6 for r in rows if float(r["latency_s"]) > 0]
    jit = [(float(r["period_s"]) - sample_s) * 1e6 for r in rows if float(r["period_s"]) > 0]
    late = sum(int(r["late"]) for r in rows)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].hist(lat, bins=60, color="tab:blue")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("frame received to command sent [us]")
    ax[0].set_ylabel("frames")
    ax[1].hist(jit, bins=60, color="tab:green")
    ax[1].set_yscale("log")
    ax[1].set_xlabel("frame period minus the sample period [us]")
    fig.suptitle(f"deadline monitor: {len(lat)} commands, {late} misses (wall clock)")
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "deadline.png"), dpi=110)
    plt.close(fig)


def number(text):
    return float(text) if text != "" else float("nan")


def prediction(run_dir, rows):
    horizons = [int(k[len("p_err_h"):]) for k in rows[0].keys() if k.startswith("p_err_h")] if rows else []
    t = [float(r["t"]) for r in rows]
    fig, ax = plt.subplots(3, 1, figsize=(9, 9))
    stats = {"p": [], "theta": []}
    for h in horizons:
        for i, q in enumerate(("theta", "p")):
            e = [number(r[f"{q}_err_h{h}"]) for r in rows]
            ax[i].plot(t, e, lw=0.8, label=f"h = {h}")
            v = [abs(x) for x in e if not math.isnan(x)]
            stats[q].append((math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan"),
                             max(v) if v else float("nan")))
    ax[0].set_ylabel("theta error [rad]")
    ax[1].set_ylabel("p error [m]")
    ax[1].set_xlabel("t of the start sample [s]")
    # Symmetric log: the errors span from encoder counts at one sample to
    # a fall at sixty.
    ax[0].set_yscale("symlog", linthresh=1e-3)
    ax[1].set_yscale("symlog", linthresh=1e-4)
    for a in ax[:2]:
        a.axhline(0.0, color="tab:gray", lw=0.8)
        if horizons:
            a.legend(loc="upper right", fontsize=8)
    ax2 = ax[2].twinx()
    if horizons:
        ax[2].plot(horizons, [s[0] for s in stats["theta"]], "o-", color="tab:green", label="theta RMS")
        ax[2].plot(horizons, [s[1] for s in stats["theta"]], "s--", color="tab:green", label="theta max")
        ax2.plot(horizons, [s[0] for s in stats["p"]], "o-", color="tab:blue", label="p RMS")
        ax2.plot(horizons, [s[1] for s in stats["p"]], "s--", color="tab:blue", label="p max")
        ax[2].legend(loc="upper left", fontsize=8)
        ax2.legend(loc="lower right", fontsize=8)
    if any(x > 0 for q in stats.values() for pair in q for x in pair if not math.isnan(x)):
        ax[2].set_yscale("log")
        ax2.set_yscale("log")
    else:  # e.g. an excitation run: the NMPC never stepped, nothing was predicted
        ax[2].text(0.5, 0.5, "no predictions: no sample was planned from", ha="center", va="center",
                   transform=ax[2].transAxes)
    ax[2].set_xlabel("horizon h [samples]")
    ax[2].set_ylabel("theta error [rad]")
    ax2.set_ylabel("p error [m]")
    fig.suptitle("prediction error: the controller's model under the applied inputs, minus the measurement")
    fig.tight_layout()
    fig.savefig(os.path.join(run_dir, "prediction.png"), dpi=110)
    plt.close(fig)


def replay(out_dir, rows):
    t = [float(r["t"]) for r in rows]
    rec = [number(r["u_recorded"]) for r in rows]
    rep = [number(r["u_replayed"]) for r in rows]
    diff = [b - a for a, b in zip(rec, rep)]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].step(t, rec, where="post", color="tab:purple", lw=1.6, label="recorded u")
    ax[0].step(t, rep, where="post", color="tab:orange", lw=0.8, ls="--", label="replayed u")
    ax[0].set_ylabel("u [PWM]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].step(t, diff, where="post", color="tab:red")
    ax[1].set_ylabel("replayed - recorded [PWM]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle("replay: the controller open loop on the recorded measurements")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "replay.png"), dpi=110)
    plt.close(fig)


def sample_period(run_dir):
    try:
        with open(os.path.join(run_dir, "scenario.yaml")) as f:
            section = ""
            for line in f:
                if not line.startswith(" ") and ":" in line:
                    section = line.split(":")[0].strip()
                if section == "controller" and line.strip().startswith("sample_s:"):
                    return float(line.split(":", 1)[1])
    except OSError:
        pass
    return 0.025


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(sys.argv) == 2 else 2
    run_dir = sys.argv[1]
    if os.path.exists(os.path.join(run_dir, "log.csv")):
        response(run_dir, read_csv(os.path.join(run_dir, "log.csv")), scenario_limits(run_dir))
        timing(run_dir, read_csv(os.path.join(run_dir, "timing.csv")))
    if os.path.exists(os.path.join(run_dir, "prediction.csv")):
        prediction(run_dir, read_csv(os.path.join(run_dir, "prediction.csv")))
    if os.path.exists(os.path.join(run_dir, "replay.csv")):
        replay(run_dir, read_csv(os.path.join(run_dir, "replay.csv")))
    for where in ("deadline.csv", os.path.join("controller", "deadline.csv")):
        if os.path.exists(os.path.join(run_dir, where)):
            deadline(run_dir, read_csv(os.path.join(run_dir, where)), sample_period(run_dir))
            break
    return 0


if __name__ == "__main__":
    sys.exit(main())
