"""A COOMM-style control loop on ArmEnvironment: the controller observes the state every
millisecond (100 steps of 10 µs, stepped inside Rust per call) and moves on to the next
target once the tip has come within 2 mm of the current one and nearly stopped — the
paper's sequential reach with switch times chosen by feedback instead of fixed ones.

    pip install ./python && python python/examples/feedback.py
"""

import numpy as np

import octoarm

arm = octoarm.Arm()
plans = [octoarm.optimize_reach(arm, t) for t in octoarm.PAPER_TARGETS]  # constant activations per target
env = octoarm.ArmEnvironment(final_time=8.0, time_step=1e-5, arm=arm)
total_steps, state = env.reset()
time, k, done = 0.0, 0, False
for _ in range(total_steps // 100):
    tip = state["position"][:, -1]
    speed = np.hypot(*state["velocity"][:, -1])
    if np.hypot(*(tip - plans[k].target)) < 2e-3 and speed < 5e-3:
        print(f"t = {time:.3f} s: target {k + 1} {plans[k].target} m reached; tip {np.round(tip, 4)} m")
        if k + 1 == len(plans):
            break
        k += 1
    time, state, done = env.step(time, plans[k].activations, n_steps=100)
    if done:
        raise SystemExit(f"diverged: {env.error}")
else:
    print(f"t = {time:.3f} s: target {k + 1} not reached; tip {np.round(state['position'][:, -1], 4)} m")
rec = env.recording()
print(f"{len(rec.time)} samples at 30 per simulated second; H from {rec.energy['total'][0]:.3e} J to {rec.energy['total'][-1]:.3e} J")
