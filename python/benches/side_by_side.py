"""octoarm from Python beside PyElastica, in one process on the same arm: N = 100,
Δt = 1e-5 s, uniform LM_t = 0.3 held constant from rest, mass-proportional damping 6 1/s,
one thread each. PyElastica runs twice:

- with the paper's muscles as a forcing class written from our stored energy and applied
  as COOMM applies loads (benches/pyelastica/compare.py, the rod and muscle forcing of
  `cargo xtask bench-compare`): the same physics, so the tips agree;
- with COOMM 0.1.1's own muscles (`LongitudinalMuscle` at 0 and π from d1 for LM_t and
  LM_b, `TransverseMuscle`, its cubic force-length weight, `ApplyMuscles`) on PyElastica's
  stock rod: what a COOMM user runs. Its loads are COOMM's (rest lengths taken from the
  straight arm, not conservative), so its tip is reported as information.

    benches/pyelastica/.venv/bin/pip install ./python
    benches/pyelastica/.venv/bin/pip install --no-deps --ignore-requires-python coomm==0.1.1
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
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

import octoarm

REPO = Path(__file__).resolve().parents[2]


def load_compare():
    spec = importlib.util.spec_from_file_location("compare", REPO / "benches/pyelastica/compare.py")
    module = importlib.util.module_from_spec(spec)
    # numba's on-disk cache (cache=True) re-imports the module by name in later runs
    sys.modules["compare"] = module
    spec.loader.exec_module(module)
    return module


def run_coomm(compare, n, dt, steps, u_top, u_bottom, u_tm):
    """PyElastica's stock rod of compare.py with COOMM 0.1.1's muscles; steps/s and the tip."""
    import elastica as ea
    from coomm.actuations.muscles import (
        ApplyMuscles,
        LongitudinalMuscle,
        TransverseMuscle,
        force_length_weight_poly,
    )

    sim = compare.Arm()
    radius = compare.element_radius(n)
    position = np.zeros((3, n + 1))
    position[0] = compare.node_arclength(n)
    rod = ea.CosseratRod.straight_rod(
        n, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), compare.L0,
        radius, compare.RHO, youngs_modulus=compare.E, shear_modulus=compare.G, position=position,
    )
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    area = np.pi * radius**2
    lever = np.zeros((3, n))
    lever[0] = 2.0 / 3.0  # φ_LM = 2φ/3 along d1 = +y (the top), rotated by the muscle angle
    muscles = [
        LongitudinalMuscle(
            muscle_init_angle=angle, ratio_muscle_position=lever, rest_muscle_area=area / 9.0,
            max_muscle_stress=compare.N_MAX_LM, force_length_weight=force_length_weight_poly,
        )
        for angle in (0.0, np.pi)
    ]
    muscles.append(
        TransverseMuscle(
            rest_muscle_area=area / 12.0, max_muscle_stress=compare.N_MAX_TM,
            force_length_weight=force_length_weight_poly,
        )
    )
    for muscle, u in zip(muscles, (u_top, u_bottom, u_tm)):
        muscle.set_current_length_as_rest_length(rod)
        muscle.apply_activation(u)
    sim.add_forcing_to(rod).using(
        ApplyMuscles, muscles=muscles, step_skip=steps + 1,
        callback_params_list=[defaultdict(list) for _ in muscles],
    )
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=compare.DAMPING_RATE, time_step=dt
    )
    sim.finalize()
    stepper, t, dt64 = ea.PositionVerlet(), np.float64(0.0), np.float64(dt)
    clock = time.perf_counter()
    for _ in range(steps):
        t = stepper.step(sim, t, dt64)
    wall = time.perf_counter() - clock
    if not np.all(np.isfinite(rod.position_collection)):
        raise RuntimeError("PyElastica + COOMM state is not finite")
    return steps / wall, rod.position_collection[:2, -1].copy()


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
    run_coomm(compare, n, dt, 200, u_top, u_bottom, u_tm)  # numba warm-up of COOMM's kernels
    coomm_rate, coomm_tip = run_coomm(compare, n, dt, steps, u_top, u_bottom, u_tm)

    arm = octoarm.Arm()
    a = np.array([u_top, u_bottom, u_tm])
    rows = [
        ("PyElastica + our muscles (COOMM-style loads)", pe["steps_per_s"], np.array(pe["tip_position_m"][:2])),
        ("PyElastica + COOMM 0.1.1 muscles", coomm_rate, coomm_tip),
    ]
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
    print(f"{'':52s} {'steps/s':>12s} {'× row 1':>13s}  tip x, y (m)")
    for name, rate, tip in rows:
        print(f"{name:52s} {rate:12.0f} {rate / base:13.1f}  {tip[0]:.6f}, {tip[1]:.6f}")
    gap = np.hypot(*(rows[-1][2] - rows[0][2]))
    gap_coomm = np.hypot(*(rows[-1][2] - rows[1][2]))
    print(f"tip distance after {steps * dt} s, octoarm vs PyElastica + our muscles: {gap * 1e3:.3f} mm; "
          f"vs PyElastica + COOMM's muscles: {gap_coomm * 1e3:.3f} mm; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
