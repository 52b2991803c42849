"""Cost of calling octoarm from Python, against the Rust criterion benches of the same
work (benches/statics.rs, benches/reach.rs, benches/dynamics.rs).

    python python/benches/overhead.py            # prints medians (µs) and the load average

- solve_statics: the paper's arm (N = 100) at the statics bench's random activations
  (benches/src: xorshift64, seed 42), against `statics_solve_n100_random`.
- optimize_reach: the paper's first target (0.12, 0.14) m, default options, against
  `reach_optimize_n100_default`.
- ArmEnvironment.step: per simulated step with n_steps = 1000 (the loop inside Rust) and
  n_steps = 1 (one Python call per step: what a COOMM-style controller pays), against
  `dynamics_step_n100_all_muscles`.
Each figure is the median over repeats of the mean over a batch of calls.
"""

import os
import statistics
import time

import numpy as np

import octoarm


def random_activations(groups, n, seed):
    """benches/src's `random_activations`: xorshift64, element-major values in [0, 1)."""
    x = max(seed, 1)
    mask = (1 << 64) - 1
    values = []
    for _ in range(groups * n):
        x ^= (x << 13) & mask
        x ^= x >> 7
        x ^= (x << 17) & mask
        values.append((x >> 11) / float(1 << 53))
    return np.array(values).reshape(n, groups).T.copy()


def median_us(call, batch, repeats=15):
    call()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(batch):
            call()
        samples.append((time.perf_counter() - start) / batch * 1e6)
    return statistics.median(samples), min(samples)


def main():
    arm = octoarm.Arm()
    a = random_activations(3, 100, 42)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} on {os.cpu_count()} cores")
    med, low = median_us(lambda: octoarm.solve_statics(arm, a[0], a[1], a[2]), 500)
    print(f"solve_statics N=100 random: median {med:.2f} µs (min {low:.2f})")
    med, low = median_us(lambda: octoarm.optimize_reach(arm, (0.12, 0.14)), 20)
    print(f"optimize_reach (0.12, 0.14): median {med:.1f} µs (min {low:.1f})")
    env = octoarm.ArmEnvironment(100.0, arm=arm)
    env.reset()
    u = np.zeros((3, 100))
    u[0], u[2] = 0.3, 0.1  # a moving arm
    env.step(0.0, u, n_steps=20_000)
    for n_steps, batch in [(1000, 20), (1, 5000)]:
        med, low = median_us(lambda: env.step(0.0, u, n_steps=n_steps), batch)
        print(f"ArmEnvironment.step n_steps={n_steps}: median {med / n_steps:.3f} µs/step (min {low / n_steps:.3f})")
    print(f"load average {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
