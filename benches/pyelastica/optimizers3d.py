#!/usr/bin/env python3
"""COOMM's own optimiser on its journal reach, for `cargo xtask bench-optimizers-3d`.

    python optimizers3d.py --output coomm.json [--max-iterations K] [--time-cap S]

What runs is COOMM 0.1.1's code as its journal-reach example sets it up
(examples/journal_reach in COOMM's repository): PyElastica's `CosseratRod.straight_rod`
(N = 100 along +x, normal -z, node radii linspace(0.012, 0.0012) averaged per element,
rho = 1050 kg/m^3, E = 1e4 Pa, G = E/3), its seven muscle groups (TM; LM at k pi/2,
k = 0..3; OM with +6 and -6 turns, four fibres each; the cubic force-length weight),
a `PointTarget` at (0.01, 0.15, 0.06) m with COOMM's weights (position 1e6 on the last
element's centre, director 1e3) and its target frame (built from the base-to-target and
tip-to-target directions as the example does), and `ForwardBackwardMuscle` with
stepsize 1e-8 and activation_diff_tolerance 1e-12, from zero activations.

The iterations are COOMM's `update` called in a loop (its `run` does the same under
tqdm), stopped by its own tolerance, `--max-iterations`, or `--time-cap` (wall seconds,
checked every iteration). The first iteration includes numba's compilation and is timed
apart. Written: the iterations, wall time, how it stopped, the activations per group
(COOMM's group order = octoarm's: tm, lm1..lm4, om_right, om_left), and COOMM's own static
tip. Every parameter is written to the output.
"""

import argparse
import importlib.metadata
import json
import os
import platform
import sys
import time

import numpy as np

import elastica as ea
from coomm.actuations.muscles import (
    LongitudinalMuscle,
    MuscleGroup,
    ObliqueMuscle,
    TransverseMuscle,
    force_length_weight_poly,
)
from coomm.algorithms import ForwardBackwardMuscle
from coomm.objects import PointTarget

GROUPS = ("tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left")
TARGET = np.array([0.01, 0.15, 0.06])  # m
WEIGHTS = {"position": 1e6, "director": 1e3}  # COOMM's target_cost_weight
STEPSIZE = 1e-8
DIFF_TOLERANCE = 1e-12


def arm():
    """COOMM's journal arm (examples/set_arm_environment.py: set_rod, set_muscles)."""
    n, length, r_base, r_tip = 100, 0.2, 0.012, 0.0012
    radius = np.linspace(r_base, r_tip, n + 1)
    radius_mean = 0.5 * (radius[:-1] + radius[1:])
    rod = ea.CosseratRod.straight_rod(
        n_elements=n,
        start=np.zeros(3),
        direction=np.array([1.0, 0.0, 0.0]),
        normal=np.array([0.0, 0.0, -1.0]),
        base_length=length,
        base_radius=radius_mean.copy(),
        density=1050,
        youngs_modulus=10_000,
        shear_modulus=10_000 / (2 * (1 + 0.5)),
    )
    base = radius[0]
    area = np.pi * rod.radius**2
    tm_area = area * ((0.0045 / base) ** 2 - (0.002 / base) ** 2)
    lm_area = area * (0.003 / base) ** 2
    om_area = area * (0.00075 / base) ** 2
    fl = dict(force_length_weight=force_length_weight_poly)
    groups = [
        MuscleGroup(
            muscles=[TransverseMuscle(rest_muscle_area=tm_area, max_muscle_stress=15_000.0, **fl)],
            type_name="TM",
        )
    ]
    for k in range(4):
        groups.append(
            MuscleGroup(
                muscles=[
                    LongitudinalMuscle(
                        muscle_init_angle=np.pi * 0.5 * k,
                        ratio_muscle_position=0.0075 / base,
                        rest_muscle_area=lm_area,
                        max_muscle_stress=10_000.0,
                        **fl,
                    )
                ],
                type_name="LM",
            )
        )
    for turns in (6, -6):
        groups.append(
            MuscleGroup(
                muscles=[
                    ObliqueMuscle(
                        muscle_init_angle=np.pi * 0.5 * m,
                        ratio_muscle_position=0.01125 / base,
                        rotation_number=turns,
                        rest_muscle_area=om_area,
                        max_muscle_stress=100_000.0,
                        **fl,
                    )
                    for m in range(4)
                ],
                type_name="OM",
            )
        )
    for g in groups:
        g.set_current_length_as_rest_length(rod)
    return rod, groups


def algorithm(rod, groups):
    """COOMM's journal reach (examples/journal_reach/run_simulation.py: get_algo)."""
    target = PointTarget(
        TARGET.copy(),
        np.eye(3),
        n_elements=1,
        cost_weight=dict(position=0, director=0),
        target_cost_weight=dict(WEIGHTS),
        director_cost_flag=True,
    )
    algo = ForwardBackwardMuscle(
        rod=rod,
        muscles=groups,
        algo_config=dict(stepsize=STEPSIZE, activation_diff_tolerance=DIFF_TOLERANCE),
        object=target,
    )
    director = np.eye(3)
    base_to_target = TARGET - rod.position_collection[:, 0]
    tip_to_target = TARGET - rod.position_collection[:, -1]
    base_to_target /= np.linalg.norm(base_to_target)
    tip_to_target /= np.linalg.norm(tip_to_target)
    director[1, :] = np.cross(base_to_target, tip_to_target)
    director[0, :] = np.cross(director[1, :], tip_to_target)
    director[2, :] = np.cross(director[0, :], director[1, :])
    algo.objects.director = director.copy()
    return algo, director


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--output", required=True)
    ap.add_argument("--max-iterations", type=int, default=100_000)
    ap.add_argument("--time-cap", type=float, default=120.0, help="wall seconds")
    args = ap.parse_args()

    rod, groups = arm()
    algo, director = algorithm(rod, groups)
    start = time.perf_counter()
    algo.iteration = algo.update(algo.iteration)
    first = time.perf_counter() - start
    stopped_by = "tolerance" if algo.done else None
    start = time.perf_counter()
    while stopped_by is None:
        if algo.iteration >= args.max_iterations:
            stopped_by = "max_iterations"
            break
        if time.perf_counter() - start >= args.time_cap:
            stopped_by = "time_cap"
            break
        algo.iteration = algo.update(algo.iteration)
        if algo.done:
            stopped_by = "tolerance"
    rest = time.perf_counter() - start
    # The static rod holds the equilibrium of the activations before the last update:
    # solve it once more for the final activations (COOMM's forward pass, no update).
    algo.find_equilibrium_strain(
        algo.static_rod.sigma, algo.static_rod.kappa,
        algo.static_rod.shear_matrix, algo.static_rod.bend_matrix,
        algo.static_rod.dilatation, algo.static_rod.voronoi_dilatation,
        *algo.calculate_total_muscle_forces_couples(),
    )
    algo.static_rod.update_from_strain(algo.static_rod.sigma, algo.static_rod.kappa)
    position = algo.static_rod.position_collection
    tip = position[:, -1]
    centre = 0.5 * (position[:, -1] + position[:, -2])
    iterations = int(algo.iteration)
    out = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "pyelastica_version": importlib.metadata.version("pyelastica"),
        "coomm_version": importlib.metadata.version("coomm"),
        "numba_version": importlib.metadata.version("numba"),
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS"),
        "target_m": TARGET.tolist(),
        "target_director_rows": director.tolist(),
        "target_cost_weight": WEIGHTS,
        "stepsize": STEPSIZE,
        "activation_diff_tolerance": DIFF_TOLERANCE,
        "max_iterations": args.max_iterations,
        "time_cap_seconds": args.time_cap,
        "iterations": iterations,
        "stopped_by": stopped_by,
        "converged": stopped_by == "tolerance",
        "first_iteration_seconds": first,
        "seconds": first + rest,
        "seconds_after_first": rest,
        "seconds_per_iteration": rest / max(iterations - 1, 1),
        "activations": {name: a.tolist() for name, a in zip(GROUPS, algo.activations)},
        "coomm_static_tip_m": tip.tolist(),
        "coomm_static_tip_error_m": float(np.linalg.norm(tip - TARGET)),
        "coomm_last_element_centre_error_m": float(np.linalg.norm(centre - TARGET)),
    }
    with open(args.output, "w") as f:
        json.dump(out, f, indent=1)
    print(
        f"COOMM forward-backward: {iterations} iterations in {first + rest:.2f} s "
        f"(first, with numba compilation: {first:.2f} s; stopped by {stopped_by}); "
        f"its static tip {1e3 * out['coomm_static_tip_error_m']:.3f} mm from the target"
    )


if __name__ == "__main__":
    main()
