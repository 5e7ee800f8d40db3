#!/usr/bin/env python3
"""The tip push under 30 % loss each way: why a run fails its hold.

    plot_loss_push.py OUT.png FAILED_RUN PASSED_RUN RUN...

FAILED_RUN and PASSED_RUN are run folders of scenarios/independent_loss.yaml
drawn against time (theta, p and the duty on the motor, with the samples
whose frame or command was lost marked); every RUN (the seeds of one loss
rate) is a point of the second panel: when full drive (|u_applied| > 0.4)
first reached the motor after the push, against the time from which the
pendulum stayed upright. docs/controller.md, "Lost commands", has the
commands that made the figure.
"""

import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PUSH_S = 1.0          # the scenario's tip_impulse
FULL_DRIVE = 0.4      # |u_applied| above this: the catch has reached the motor


def load(run):
    with open(os.path.join(run, "log.csv")) as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(run, "summary.json")) as f:
        summary = json.load(f)
    return rows, summary


def first_full_drive_ms(rows):
    for r in rows:
        t = float(r["t"])
        if t >= PUSH_S - 1e-9 and abs(float(r["u_applied"])) > FULL_DRIVE:
            return 1000.0 * (t - PUSH_S)
    return float("nan")


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    out, failed, passed, runs = argv[0], argv[1], argv[2], argv[3:]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, run, label in ((axes[0], failed, "fails"), (axes[1], passed, "passes")):
        rows, summary = load(run)
        t = [float(r["t"]) for r in rows]
        theta = [math.remainder(float(r["theta"]), 2 * math.pi) for r in rows]
        p = [float(r["p"]) for r in rows]
        u = [float(r["u_applied"]) for r in rows]
        ax.plot(t, theta, label="θ (rad)")
        ax.plot(t, p, label="p (m)")
        ax.step(t, u, where="post", label="u on the motor", alpha=0.7)
        for ti, r in zip(t, rows):
            if r["command_lost"] == "1" or r["frame_lost"] == "1":
                ax.axvspan(ti, ti + 0.025, color="0.85", lw=0)
        ax.axvline(PUSH_S, color="k", ls=":", lw=1)
        ax.axhline(0.72, color="r", ls="--", lw=0.8)
        ax.set_xlim(0.9, 4.0)
        ax.set_ylim(-0.6, 0.8)
        ax.set_xlabel("t (s)")
        ax.set_title(f"seed {summary['seed']} {label}: upright from {summary['metrics']['upright_since_s']:.2f} s"
                     f", full drive at +{first_full_drive_ms(rows):.0f} ms")
        ax.legend(loc="lower right", fontsize=8)
    ax = axes[2]
    for run in runs:
        rows, summary = load(run)
        x = first_full_drive_ms(rows)
        y = summary["metrics"]["upright_since_s"]
        ax.plot(x, y, "o" if summary["pass"] else "x", color="C2" if summary["pass"] else "C3", ms=8)
        ax.annotate(str(summary["seed"]), (x, y), textcoords="offset points", xytext=(5, 3), fontsize=8)
    ax.axhline(3.0, color="r", ls="--", lw=0.8, label="hold 3 s of 6: upright by 3.0 s")
    ax.set_xlabel("full drive first on the motor, ms after the push")
    ax.set_ylabel("upright from (s)")
    ax.set_title("12 seeds, 30 % loss each way, K = 8")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
