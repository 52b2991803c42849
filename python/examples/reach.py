"""The paper's sequential reach (Sec. V-B.1, Fig. 4): the optimal activations for each of
the three targets, the static arms they hold, and the simulated arm switching between
them every 2 s, drawn with matplotlib into reach.png.

    pip install ./python matplotlib && python python/examples/reach.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import octoarm

arm = octoarm.Arm()  # the paper's arm: N = 100, L0 = 0.2 m, Table I
solutions = [octoarm.optimize_reach(arm, t) for t in octoarm.PAPER_TARGETS]
for t, sol in zip(octoarm.PAPER_TARGETS, solutions):
    print(f"target {t} m: tip error {sol.tip_error * 1e3:.3f} mm, J = {sol.cost['total']:.3e} m, "
          f"{sol.iterations} iterations in {sol.seconds * 1e3:.1f} ms")

recording = octoarm.simulate(
    arm, [s.activations for s in solutions], switch_times=(0.0, 2.0, 4.0), final_time=6.0
)
recording.save_npz("reach-shapes.npz")  # PyElastica's layout, as `cargo xtask reach` writes it

fig, (ax_arm, ax_act) = plt.subplots(1, 2, figsize=(11, 4.5))
for k in range(0, len(recording.time), 20):
    x, y, _ = recording.position_collection[k]
    ax_arm.plot(x, y, color="0.85", lw=0.8)
colors = ["tab:red", "tab:blue", "tab:green"]
for t, sol, c in zip(octoarm.PAPER_TARGETS, solutions, colors):
    ax_arm.plot(*sol.equilibrium.position, color=c, lw=2)
    ax_arm.plot(*t, "x", color=c, ms=10, mew=2)
ax_arm.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title="static arms, targets and the simulated motion")
for sol, c in zip(solutions, colors):
    for row, style in zip(sol.activations, ["-", "--", ":"]):
        ax_act.plot(arm.s, row, style, color=c)
ax_act.set(xlabel="s (m)", ylabel="activation", title="LM_t (—), LM_b (– –), TM (··) per target")
fig.tight_layout()
fig.savefig("reach.png", dpi=120)
print("wrote reach.png and reach-shapes.npz; settled tip", np.round(recording.tip[-1, :2], 4), "m")
