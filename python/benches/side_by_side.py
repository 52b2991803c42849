"""octoarm from Python beside PyElastica with the paper's muscles applied as COOMM applies
them (benches/pyelastica/compare.py, the rod and muscle forcing of `cargo xtask
bench-compare`), in one process on the same arm: N = 100, Δt = 1e-5 s, uniform LM_t = 0.3
held constant from rest, mass-proportional damping 6 1/s, one thread each.

    benches/pyelastica/.venv/bin/pip install ./python
    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 RAYON_NUM_THREADS=1 \\
        benches/pyelastica/.venv/bin/python python/benches/side_by_side.py [--steps 50000]

Reported: steps per second of PyElastica's stepper driven from Python (one
`PositionVerlet.step` call per step, as a COOMM controller loop does; numba warm-up
excluded), of `ArmEnvironment.step` called once per step, of `ArmEnvironment.step` with
1000 steps per call, and of `simulate` (the whole run inside Rust); and the tips after
the same time, against each other.
"""

import argparse
import importlib.util
import os
import time
from pathlib import Path

import numpy as np

import octoarm

REPO = Path(__file__).resolve().parents[2]


def load_compare():
    spec = importlib.util.spec_from_file_location("compare", REPO / "benches/pyelastica/compare.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=50_000)
    args = parser.parse_args()
    n, dt, steps = 100, 1e-5, args.steps
    u_top, u_bottom, u_tm = np.full(n, 0.3), np.zeros(n), np.zeros(n)
    print(f"N = {n}, dt = {dt} s, {steps} steps ({steps * dt} s); load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    compare = load_compare()
    sign = compare.kappa_sign_check()
    clock = time.perf_counter()
    compare.run_case(n, dt, 200, u_top, u_bottom, u_tm, "model", sign)
    print(f"PyElastica numba warm-up: {time.perf_counter() - clock:.1f} s (excluded)")
    pe = compare.run_case(n, dt, steps, u_top, u_bottom, u_tm, "model", sign)

    arm = octoarm.Arm()
    a = np.array([u_top, u_bottom, u_tm])
    rows = [("PyElastica + muscles (COOMM style), Python loop", pe["steps_per_s"], np.array(pe["tip_position_m"][:2]))]
    for per_call in (1, 1000):
        env = octoarm.ArmEnvironment(steps * dt, time_step=dt, arm=arm)
        env.reset()
        t, taken = 0.0, 0
        clock = time.perf_counter()
        while taken < steps:
            k = min(per_call, steps - taken)
            t, state, done = env.step(t, a, n_steps=k)
            taken += k
        wall = time.perf_counter() - clock
        rows.append((f"octoarm ArmEnvironment.step, n_steps={per_call}", steps / wall, state["position"][:, -1]))
    clock = time.perf_counter()
    rec = octoarm.simulate(arm, a, final_time=steps * dt, dt=dt, record_fps=10.0)
    rows.append(("octoarm simulate (loop in Rust)", steps / (time.perf_counter() - clock), rec.tip[-1, :2]))

    base = rows[0][1]
    print(f"{'':52s} {'steps/s':>12s} {'× PyElastica':>13s}  tip x, y (m)")
    for name, rate, tip in rows:
        print(f"{name:52s} {rate:12.0f} {rate / base:13.1f}  {tip[0]:.6f}, {tip[1]:.6f}")
    gap = np.hypot(*(rows[-1][2] - rows[0][2]))
    print(f"tip distance octoarm vs PyElastica after {steps * dt} s: {gap * 1e3:.3f} mm; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
