#!/usr/bin/env python3
"""The largest tip push the controller recovers in the testbench
(docs/controller.md, "Disturbance rejection").

Runs scenarios/tip_disturbance.yaml (balancing at the centre, a 50 ms push
at the tip at t = 1 s, Bullet plant) with `--set events.0.force_N=F`, judged
by its own expectations (upright held the last 3 s, |u| <= 0.5,
|p| <= 0.72 m, position violation <= 0.02 m, no deadline misses), and
a catch: the pendulum never falls past --catch-limit (pi/2 rad from upright;
the expectations alone also pass a pendulum that falls through hanging and
is swung up again within the run). It bisects on F between --low (recovered)
and --high (not); --no-catch judges by the expectations alone. --scan STEP also
runs F = low, low + STEP, ... high, to show whether the outcome is monotone
in F (bisection assumes it).

    scripts/tip_push_bisect.py [--set controller.profile=paper] [--scan 0.05]
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def largest_angle(run_dir):
    """The largest |theta| from upright (wrapped) in the run's log.csv."""
    with open(os.path.join(run_dir, "log.csv"), newline="") as f:
        return max(abs(math.remainder(float(r["theta"]), 2 * math.pi)) for r in csv.DictReader(f))


def recovered(testbench, scenario, force, sets, folder, catch_limit):
    out = os.path.join(folder, f"push_{force:.4f}")
    cmd = [testbench, "run", scenario, "--out", out, "--no-figures", "--set", f"events.0.force_N={force:.6g}"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode not in (0, 1):
        sys.exit(f"testbench failed ({proc.returncode}): {proc.stderr.strip()}")
    return proc.returncode == 0 and (catch_limit <= 0 or largest_angle(out) < catch_limit)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--testbench", default=os.path.join(ROOT, "build", "src", "testbench"))
    ap.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "tip_disturbance.yaml"))
    ap.add_argument("--set", action="append", default=[], help="passed to testbench run")
    ap.add_argument("--low", type=float, default=0.5)
    ap.add_argument("--high", type=float, default=3.0)
    ap.add_argument("--resolution", type=float, default=0.005)
    ap.add_argument("--catch-limit", type=float, default=math.pi / 2, help="largest |theta| of a catch (rad)")
    ap.add_argument("--no-catch", action="store_true", help="judge by the expectations alone")
    ap.add_argument("--scan", type=float, default=0.0, help="also run every STEP newtons from low to high")
    args = ap.parse_args()
    label = (" ".join(args.set) or "defaults") + (" (expectations only)" if args.no_catch else " (caught)")
    limit = 0.0 if args.no_catch else args.catch_limit
    with tempfile.TemporaryDirectory(prefix="tip_push_") as folder:
        if args.scan > 0:
            f, cells = args.low, []
            while f <= args.high + 1e-9:
                cells.append(f"{f:.2f}:{'ok' if recovered(args.testbench, args.scenario, f, args.set, folder, limit) else 'FAIL'}")
                f += args.scan
            print(f"{label} scan: " + " ".join(cells))
        lo, hi = args.low, args.high
        if not recovered(args.testbench, args.scenario, lo, args.set, folder, limit):
            sys.exit(f"{label}: F = {lo} N is not recovered; lower --low")
        if recovered(args.testbench, args.scenario, hi, args.set, folder, limit):
            sys.exit(f"{label}: F = {hi} N is recovered; raise --high")
        while hi - lo > args.resolution:
            mid = 0.5 * (lo + hi)
            if recovered(args.testbench, args.scenario, mid, args.set, folder, limit):
                lo = mid
            else:
                hi = mid
        print(f"{label}: largest recovered push {lo:.3f} N (between {lo:.4f} and {hi:.4f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
