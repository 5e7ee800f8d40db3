#!/usr/bin/env python3
"""Success rate of the swing-up over a grid of conditions (docs/controller.md,
"Robustness").

Each run is a scenario file written into a temporary folder and run with
`testbench run`, judged by its own expectations (upright within 7 s and held
3 s, |u| <= 0.5, |p| <= 0.72 m, position violation <= 0.02 m, no deadline
misses). The grid is drawn from a fixed seed, so the same arguments give the
same runs: compute delay uniform in [0, 5] ms, start position in
[-0.4, 0.4] m, start angle pi +- 0.3 rad, start velocities within
+-0.1 m/s and +-0.5 rad/s, a noise seed 1..10 (1 count of Gaussian noise on
each encoder, --noise-counts), and the plant alternating between bullet and reference.
With --mismatch the plant's parameters (the controller keeps the nominal
file's) are drawn from the box (pendulum mass x0.7-1.3, friction x0.5-2,
torque constant x0.85-1.15) or taken at its corners. goal2-box and
goal2-corners add the issue's two other axes: belt stiffness x0.5-2 (the
Bullet plant's belt; the reference plant's drive is rigid) and a link delay
of 0-10 ms (half on the uplink, half on the downlink, on top of the compute
delay); goal2-corners runs each of the 32 corners on both plants.
--true-model gives the controller the plant's parameters instead (a file
with the mismatched values for both) and compensates the whole loop delay
(link plus compute): where a run fails even so, the corner is beyond
what the model can know, not a fault of the controller.
--task push runs the tip push while balancing instead of the swing-up:
upright at rest at the centre, a --push-force N x 50 ms push
at the tip towards -x at 1 s, upright again within 4 s and held to the
end of the 8 s run (3 s at least), within the limits,
every run on the Bullet plant (the reference plant has no tip to push).

    scripts/swing_grid.py --runs 40 [--set controller.max_sqp_iterations=10] [--jobs 2]

Prints the success rate by plant and the failed runs; --json FILE writes
every run's outcome, --write DIR keeps the scenario files, --write-only DIR
writes them without running (for tools/iterations_study.cpp).
"""

import argparse
import concurrent.futures
import itertools
import json
import math
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PARAMS = os.path.join(ROOT, "scenarios", "params", "rig.yaml")

# The nominal values the mismatch factors scale (scenarios/params/rig.yaml).
NOMINAL = {
    "pendulum.rod_mass_kg": 0.12,
    "pendulum.tip_mass_kg": 0.03,
    "cart.viscous_friction_Ns_per_m": 0.6,
    "cart.coulomb_friction_N": 0.2,
    "pendulum.viscous_friction_Nms_per_rad": 0.0015,
    "pendulum.coulomb_friction_Nm": 0.0005,
    "motor.torque_constant_Nm_per_A": 0.06,
}
MASS_RANGE = (0.7, 1.3)
FRICTION_RANGE = (0.5, 2.0)
TORQUE_RANGE = (0.85, 1.15)
BELT_NOMINAL = 8000.0  # drive.belt_stiffness_N_per_m
BELT_RANGE = (0.5, 2.0)
LINK_DELAY_RANGE = (0.0, 0.010)  # s, uplink plus downlink


def overrides_for(mass, friction, torque, belt=1.0):
    o = {}
    for k in ("pendulum.rod_mass_kg", "pendulum.tip_mass_kg"):
        o[k] = NOMINAL[k] * mass
    for k in ("cart.viscous_friction_Ns_per_m", "cart.coulomb_friction_N",
              "pendulum.viscous_friction_Nms_per_rad", "pendulum.coulomb_friction_Nm"):
        o[k] = NOMINAL[k] * friction
    # The back-EMF constant equals the torque constant in SI units.
    o["motor.torque_constant_Nm_per_A"] = NOMINAL["motor.torque_constant_Nm_per_A"] * torque
    o["motor.back_emf_constant_Vs_per_rad"] = NOMINAL["motor.torque_constant_Nm_per_A"] * torque
    if belt != 1.0:
        o["drive.belt_stiffness_N_per_m"] = BELT_NOMINAL * belt
    return o


def true_parameters_text(run):
    """rig.yaml with the run's mismatched values, for --true-model."""
    o = overrides_for(run["mass"], run["friction"], run["torque"], run["belt"])
    out, section = [], None
    with open(PARAMS) as f:
        for line in f:
            stripped = line.strip()
            if stripped and not line.startswith(" ") and stripped.endswith(":"):
                section = stripped[:-1]
            elif line.startswith("  ") and ":" in stripped and section:
                key = f"{section}.{stripped.split(':')[0]}"
                if key in o:
                    line = f"  {stripped.split(':')[0]}: {o[key]:.6g}\n"
            out.append(line)
    return "".join(out)


def draw_runs(count, seed, mismatch, task="swing"):
    rng = random.Random(seed)
    corners = list(itertools.product(MASS_RANGE, FRICTION_RANGE, TORQUE_RANGE))
    corners5 = list(itertools.product(MASS_RANGE, FRICTION_RANGE, TORQUE_RANGE, BELT_RANGE, LINK_DELAY_RANGE))
    runs = []
    for i in range(count):
        run = {
            "index": i,
            # The tip push is a Bullet plant event: every push run is on it.
            "plant": "bullet" if i % 2 == 0 or task == "push" else "reference",
            "delay_s": round(rng.uniform(0.0, 0.005), 5),
            "p_m": round(rng.uniform(-0.4, 0.4), 4),
            "theta_rad": round(math.pi + rng.uniform(-0.3, 0.3), 4),
            "v_m_per_s": round(rng.uniform(-0.1, 0.1), 4),
            "omega_rad_per_s": round(rng.uniform(-0.5, 0.5), 4),
            "noise_seed": 1 + i % 10,
            "mass": 1.0, "friction": 1.0, "torque": 1.0, "belt": 1.0, "link_s": 0.0,
        }
        if mismatch in ("box", "goal2-box"):
            run["mass"] = round(rng.uniform(*MASS_RANGE), 3)
            run["friction"] = round(math.exp(rng.uniform(math.log(FRICTION_RANGE[0]), math.log(FRICTION_RANGE[1]))), 3)
            run["torque"] = round(rng.uniform(*TORQUE_RANGE), 3)
        elif mismatch == "corners":
            run["mass"], run["friction"], run["torque"] = corners[(i // 2) % len(corners)]
        if mismatch == "goal2-box":
            # Drawn after the first three, so that their values are box's.
            run["belt"] = round(math.exp(rng.uniform(math.log(BELT_RANGE[0]), math.log(BELT_RANGE[1]))), 3)
            run["link_s"] = round(rng.uniform(*LINK_DELAY_RANGE), 5)
        elif mismatch == "goal2-corners":
            (run["mass"], run["friction"], run["torque"], run["belt"],
             run["link_s"]) = corners5[(i // 2) % len(corners5)]
        runs.append(run)
    return runs


def scenario_text(run, params_path, controller, noise_counts=1.0, true_model=False, task="swing", push_n=1.4):
    goal2 = (run["belt"], run["link_s"]) != (1.0, 0.0)
    what = "Swing-up" if task == "swing" else "Tip push"
    lines = [
        f"# {what} grid run {run['index']} (scripts/swing_grid.py): {run['plant']} plant,",
        f"# mass x{run['mass']}, friction x{run['friction']}, torque constant x{run['torque']}"
        + (f", belt stiffness x{run['belt']}, link delay {1000 * run['link_s']:.2f} ms." if goal2 else "."),
    ]
    if true_model:
        lines.append("# The controller is given the plant's parameters and the whole loop delay.")
    lines += [
        f"name: grid_{run['index']:03d}",
        "description: " + ("swing-up from near hanging" if task == "swing" else "tip push while balancing")
        + ", judged by its expectations",
        f"seed: {run['noise_seed']}",
        "plant:",
        f"  model: {run['plant']}",
        f"  parameters: {params_path}",
    ]
    if not true_model and (run["mass"], run["friction"], run["torque"], run["belt"]) != (1.0, 1.0, 1.0, 1.0):
        lines.append("  overrides:")
        for k, v in overrides_for(run["mass"], run["friction"], run["torque"], run["belt"]).items():
            lines.append(f"    {k}: {v:.6g}")
    controller = dict(controller)
    if true_model and run["link_s"] + run["delay_s"] > 0.0:
        controller["delay_compensation_s"] = round(run["link_s"] + run["delay_s"], 6)
    if controller:
        lines.append("controller:")
        for k, v in controller.items():
            lines.append(f"  {k}: {v}")
    if task == "swing":
        lines += [
            "duration_s: 10",
            "initial_state:",
            f"  p_m: {run['p_m']}",
            f"  theta_rad: {run['theta_rad']}",
            f"  v_m_per_s: {run['v_m_per_s']}",
            f"  omega_rad_per_s: {run['omega_rad_per_s']}",
        ]
    else:
        lines += [
            "duration_s: 8",
            "initial_state:",
            "  p_m: 0.0",
            "  theta_rad: 0.0",
        ]
    lines += [
        "timing:",
        "  compute_delay: fixed",
        f"  compute_delay_s: {run['delay_s']}",
    ]
    if run["link_s"] > 0.0:
        half = round(run["link_s"] / 2.0, 6)
        lines += [
            "link:",
            f"  uplink: {{latency_s: {half}}}",
            f"  downlink: {{latency_s: {half}}}",
        ]
    lines += [
        "sensors:",
        f"  noise: {'true' if noise_counts > 0 else 'false'}",
        f"  p_noise_counts: {noise_counts}",
        f"  theta_noise_counts: {noise_counts}",
    ]
    if task == "push":
        lines += [
            "events:",
            f"  - {{type: tip_impulse, t_s: 1.0, force_N: {push_n}, duration_s: 0.05, direction_deg: 180}}",
        ]
    lines.append("expect:")
    if task == "swing":
        lines += [
            "  upright_within_s: 7.0",
            "  hold_upright_s: 3.0",
            "  upright_tolerance_rad: 0.05",
        ]
    else:
        lines.append("  hold_upright_s: 3.0")
    lines += [
        "  max_abs_u: 0.5",
        "  max_abs_p: 0.72",
        "  max_position_violation: 0.02",
        "  max_deadline_misses: 0",
    ]
    return "\n".join(lines) + "\n"


def run_one(testbench, folder, run, sets):
    path = os.path.join(folder, f"grid_{run['index']:03d}.yaml")
    out = os.path.join(folder, f"run_{run['index']:03d}")
    cmd = ["nice", "-n", "10", testbench, "run", path, "--out", out, "--no-figures"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    result = dict(run)
    result["exit"] = proc.returncode
    if proc.returncode not in (0, 1):
        result["error"] = proc.stderr.strip()
        result["pass"] = False
        return result
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    result["pass"] = bool(summary["pass"])
    result["failed"] = [e["name"] for e in summary["expectations"] if not e["pass"]]
    for e in summary["expectations"]:
        if e["name"] == "upright_within_s":
            result["upright_s"] = e["value"]
    result["p99_ms"] = summary["metrics"]["solve_time_ms"]["p99"]
    result["max_ms"] = summary["metrics"]["solve_time_ms"]["max"]
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--testbench", default=os.path.join(ROOT, "build", "src", "testbench"))
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--mismatch", choices=("none", "box", "corners", "goal2-box", "goal2-corners"), default="none")
    ap.add_argument("--true-model", action="store_true",
                    help="give the controller the plant's parameters and the loop delay")
    ap.add_argument("--task", choices=("swing", "push"), default="swing")
    ap.add_argument("--push-force", type=float, default=1.4, help="N, with --task push")
    ap.add_argument("--set", action="append", default=[], help="passed to testbench run")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--noise-counts", type=float, default=1.0, help="encoder noise standard deviation")
    ap.add_argument("--json", help="write every run's outcome here")
    ap.add_argument("--write", help="keep the scenario files in this folder")
    ap.add_argument("--label", default="", help="printed with the figures")
    ap.add_argument("--keep-runs", help="write the run folders here instead of a temporary folder")
    ap.add_argument("--write-only", help="write the scenario files into this folder and exit, without running")
    args = ap.parse_args()

    runs = draw_runs(args.runs, args.seed, args.mismatch, args.task)
    if args.write_only:
        os.makedirs(args.write_only, exist_ok=True)
        for run in runs:
            with open(os.path.join(args.write_only, f"grid_{run['index']:03d}.yaml"), "w") as f:
                f.write(scenario_text(run, os.path.relpath(PARAMS, args.write_only), {}, args.noise_counts,
                                      args.true_model, args.task))
        return 0
    with tempfile.TemporaryDirectory(prefix="swing_grid_") as scratch:
        folder = args.keep_runs or scratch
        os.makedirs(folder, exist_ok=True)
        for run in runs:
            params = PARAMS
            if args.true_model:
                params = os.path.join(folder, f"params_{run['index']:03d}.yaml")
                with open(params, "w") as f:
                    f.write(true_parameters_text(run))
            with open(os.path.join(folder, f"grid_{run['index']:03d}.yaml"), "w") as f:
                f.write(scenario_text(run, params, {}, args.noise_counts, args.true_model, args.task,
                                      args.push_force))
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            results = list(pool.map(lambda r: run_one(args.testbench, folder, r, args.set), runs))
    if args.write:
        os.makedirs(args.write, exist_ok=True)
        for run in runs:
            with open(os.path.join(args.write, f"grid_{run['index']:03d}.yaml"), "w") as f:
                f.write(scenario_text(run, "../params/rig.yaml", {}, args.noise_counts, False, args.task,
                                      args.push_force))

    errors = [r for r in results if "error" in r]
    for r in errors:
        print(f"run {r['index']}: {r['error']}", file=sys.stderr)
    label = args.label or " ".join(args.set) or "defaults"
    total = sum(r["pass"] for r in results)
    parts = []
    for plant in ("bullet", "reference"):
        rs = [r for r in results if r["plant"] == plant]
        parts.append(f"{plant} {sum(r['pass'] for r in rs)}/{len(rs)}")
    p99 = sorted(r.get("p99_ms", 0.0) for r in results)
    worst = max(r.get("max_ms", 0.0) for r in results)
    print(f"{label} [{args.mismatch}]: {total}/{len(results)} ({100.0 * total / len(results):.1f} %); "
          f"{', '.join(parts)}; median run p99 {p99[len(p99) // 2]:.2f} ms, worst step {worst:.2f} ms")
    for r in results:
        if not r["pass"]:
            print(f"  fail {r['index']:3d} {r['plant']:9s} delay {1000 * r['delay_s']:.2f} ms p {r['p_m']:+.3f} "
                  f"th {r['theta_rad']:.3f} v {r['v_m_per_s']:+.3f} w {r['omega_rad_per_s']:+.3f} seed "
                  f"{r['noise_seed']} m{r['mass']} f{r['friction']} k{r['torque']} b{r['belt']} "
                  f"l{1000 * r['link_s']:.1f}ms upright {r.get('upright_s', 0):.2f} "
                  f"{','.join(r.get('failed', []))}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return 2 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
