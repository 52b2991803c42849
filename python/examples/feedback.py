"""A COOMM-style control loop on ArmEnvironment: a proportional law on the tip's height
drives the longitudinal muscles, the arm is stepped 100 steps (1 ms) per call inside
Rust, and the tip settles near the height asked for.

    pip install ./python && python python/examples/feedback.py
"""

import numpy as np

import octoarm

TARGET_Y = 0.08  # m: the tip height the law holds
GAIN = 20.0  # activation per m of error

env = octoarm.ArmEnvironment(final_time=4.0, time_step=1e-5)
total_steps, state = env.reset()
n = env.arm.elements
time, done = 0.0, False
for _ in range(total_steps // 100):
    error = TARGET_Y - state["position"][1, -1]
    u = np.zeros((3, n))
    u[0 if error > 0 else 1] = min(1.0, GAIN * abs(error))  # LM_t lifts, LM_b lowers
    time, state, done = env.step(time, u, n_steps=100)
    if done:
        raise SystemExit(f"diverged: {env.error}")
print(f"t = {time:.2f} s: tip at y = {state['position'][1, -1]:.4f} m (asked {TARGET_Y} m)")
rec = env.recording()
print(f"{len(rec.time)} samples recorded; H fell from {rec.energy['total'][1]:.3e} J to {rec.energy['total'][-1]:.3e} J")
