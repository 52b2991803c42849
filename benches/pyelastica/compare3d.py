#!/usr/bin/env python3
"""The spatial arm (COOMM's journal arm) in PyElastica, for the 3D side-by-side cross-check.

The model is docs/model.md, "The arm in 3D" (preset `coomm`).

    python compare3d.py --input cases.json --output results.json [--muscles ours|coomm]
                        [--law model|stock] [--drag off|coomm] [--elements N]
                        [--final-time T] [--dt DT]

`cases.json`: {"cases": [{"name": "...", "activations": {"tm": [...], "lm1": [...], ...,
"om_right": [...], "om_left": [...]}}, ...]}, one value per element of each group (any count:
the profiles are piecewise constant on [0, L0] and are resampled at the element midpoints).

What is built (every value is printed at start and written to the output):

- `CosseratRod.straight_rod`, N elements along +x with normal -z, so d1 = -z, d2 = +y,
  d3 = +x (the rest frame of docs/model.md). Radius linear from 0.012 m to 0.0012 m at the
  element midpoints, E = 1e4 Pa, G = E/3, rho = 1050 kg/m^3, PyElastica's shear factor 27/28.
- Base clamped with `OneEndFixedBC` (node 0 and the director of element 0), tip free.
- `--muscles ours` (default): the seven groups as one forcing class written from the stored
  energy of docs/model.md: fibres at x = offset phi (cos psi, sin psi, 0), psi = theta0 +
  2 pi turns s/L0, their strain nu_m = nu + kappa x x + d_s x (x and d_s x exact at the
  element midpoint), W_m = sigma A_m z0 F_l(|nu_m| / z0), F_l' = COOMM's cubic; TM
  W = 2 sigma A_TM int_1^{|nu|^(-1/2)} f_l(z) z^-3 dz. Internal force n = dW/dnu (elements)
  and couple m = dW/dkappa (Voronoi points, kappa averaged from them to the elements, zero
  beyond the ends), applied as COOMM applies loads (PyElastica's own discrete divergence).
  `--law model` (default) also replaces PyElastica's dilatation-divided elastic loads by
  the quadratic energy's (n = S sigma, m = B kappa), as the planar compare.py does.
- `--muscles coomm`: COOMM 0.1.1's own muscles on the same rod (its `LongitudinalMuscle`
  x4, `ObliqueMuscle` x4 per hand with +-6 turns, `TransverseMuscle`, cubic weight,
  `ApplyMuscles`), with PyElastica's stock elastic law: what a COOMM user runs. Its loads
  are not the gradient of a stored energy (docs/model.md), so its tip is information.
- `--drag coomm`: COOMM's `DragForce`, scaled so that per element F1,2 = -0.41 (phi l_j /
  (phi_bar l)) |v| v and F3 = -0.033 (...) |v3| v3 in the material frame, phi_bar = 0.0066 m.
- Damping: `AnalyticalLinearDamper(uniform_damping_constant=6)`: mass-proportional 6 1/s
  on both velocities, octoarm's default. `PositionVerlet`, constant activations.

Timing: a throwaway 200-step run absorbs numba's compilation (excluded); steps/s times the
stepping loop only.
"""

import argparse
import importlib.metadata
import json
import os
import platform
import sys
import time
from collections import defaultdict

import numpy as np

import elastica as ea
import numba
from numba import njit
from elastica._calculus import difference_kernel, quadrature_kernel
from elastica._linalg import _batch_cross, _batch_matvec

# ---- parameters (docs/model.md, "The arm in 3D", preset coomm), SI ----------------------
L0 = 0.2  # m
PHI_BASE = 0.012  # m
PHI_TIP = 0.0012  # m
E = 1.0e4  # Pa
G = E / 3.0  # Pa
RHO = 1050.0  # kg/m^3
DAMPING_RATE = 6.0  # 1/s
GROUPS = ("tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left")
TM_STRESS, TM_AREA = 15e3, (0.0045**2 - 0.002**2) / 0.012**2  # Pa, fraction of A
LM_STRESS, LM_AREA, LM_OFFSET = 10e3, 1.0 / 16.0, 0.625  # Pa, of A, of phi
OM_STRESS, OM_AREA, OM_OFFSET, OM_TURNS = 100e3, 1.0 / 256.0, 0.9375, 6.0
FL = (3.06, -13.64, 18.01, -6.44)  # f_l(z) = a z^3 + b z^2 + c z + d where >= 0
_roots = np.sort(np.roots(FL).real)
FL_SUPPORT = (float(_roots[0]), float(_roots[1]))  # 0.577292 < z < 1.595965
DRAG_PHI_BAR = 0.0066  # m
DRAG_NORMAL, DRAG_TANGENT = 0.41, 0.033


@njit(cache=True)
def force_length(z, lo, hi):
    if z <= lo or z >= hi:
        return 0.0
    f = ((3.06 * z - 13.64) * z + 18.01) * z - 6.44
    return f if f > 0.0 else 0.0


@njit(cache=True)
def muscle_loads(
    sigma, kappa, dilatation, voronoi_dilatation, directors, tangents, rest_lengths,
    rest_voronoi_lengths, shear_matrix, bend_matrix, fibre_group, fibre_x, fibre_dx,
    fibre_rest, fibre_scale, tm_scale, activation, lo, hi, model_law,
    external_forces, external_torques,
):
    """Adds the muscle loads (and, if `model_law`, the elastic-law correction).

    sigma (3, N) = nu - e3 and kappa (3, N-1) are PyElastica's material strains;
    fibre_x, fibre_dx (F, 3, N) the fibres' section positions and their arc-length
    derivatives (m, 1); fibre_rest (F, N) the rest stretch z0; fibre_scale (F, N) and
    tm_scale (N) sigma A (N); activation (7, N) in GROUPS order.
    """
    n = sigma.shape[1]
    n_int = np.zeros((3, n))
    m_int = np.zeros((3, n - 1))
    m_elem = np.zeros((3, n))
    for j in range(n):
        k0 = 0.0
        k1 = 0.0
        k2 = 0.0
        if j > 0:
            k0 += 0.5 * kappa[0, j - 1]
            k1 += 0.5 * kappa[1, j - 1]
            k2 += 0.5 * kappa[2, j - 1]
        if j < n - 1:
            k0 += 0.5 * kappa[0, j]
            k1 += 0.5 * kappa[1, j]
            k2 += 0.5 * kappa[2, j]
        v0 = sigma[0, j]
        v1 = sigma[1, j]
        v2 = sigma[2, j] + 1.0
        for f in range(fibre_group.shape[0]):
            u = activation[fibre_group[f], j]
            if u == 0.0:
                continue
            x0 = fibre_x[f, 0, j]
            x1 = fibre_x[f, 1, j]
            x2 = fibre_x[f, 2, j]
            w0 = v0 + k1 * x2 - k2 * x1 + fibre_dx[f, 0, j]
            w1 = v1 + k2 * x0 - k0 * x2 + fibre_dx[f, 1, j]
            w2 = v2 + k0 * x1 - k1 * x0 + fibre_dx[f, 2, j]
            length = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            fl = force_length(length / fibre_rest[f, j], lo, hi)
            if fl == 0.0:
                continue
            t = u * fibre_scale[f, j] * fl / length
            a0 = t * w0
            a1 = t * w1
            a2 = t * w2
            n_int[0, j] += a0
            n_int[1, j] += a1
            n_int[2, j] += a2
            m_elem[0, j] += x1 * a2 - x2 * a1
            m_elem[1, j] += x2 * a0 - x0 * a2
            m_elem[2, j] += x0 * a1 - x1 * a0
        u = activation[0, j]
        if u != 0.0:
            length = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            fl = force_length(1.0 / np.sqrt(length), lo, hi)
            t = -u * tm_scale[j] * fl / length
            n_int[0, j] += t * v0
            n_int[1, j] += t * v1
            n_int[2, j] += t * v2
    for k in range(n - 1):
        for i in range(3):
            m_int[i, k] = (
                0.5 * (rest_lengths[k] * m_elem[i, k] + rest_lengths[k + 1] * m_elem[i, k + 1])
                / rest_voronoi_lengths[k]
            )
    if model_law:
        for j in range(n):
            c = 1.0 - 1.0 / dilatation[j]
            for i in range(3):
                n_int[i, j] += shear_matrix[i, i, j] * sigma[i, j] * c
        for k in range(n - 1):
            c = 1.0 - 1.0 / voronoi_dilatation[k] ** 3
            for i in range(3):
                m_int[i, k] += bend_matrix[i, i, k] * kappa[i, k] * c
    n_lab = np.zeros((3, n))
    for i in range(3):
        for j in range(3):
            for k in range(n):
                n_lab[i, k] += directors[j, i, k] * n_int[j, k]
    external_forces += difference_kernel(n_lab)
    external_torques += (
        difference_kernel(m_int)
        + quadrature_kernel(_batch_cross(kappa, m_int) * rest_voronoi_lengths)
        + _batch_cross(_batch_matvec(directors, tangents * dilatation), n_int) * rest_lengths
    )


def element_midpoints(n):
    return (np.arange(n) + 0.5) * L0 / n


def element_radius(n):
    s = element_midpoints(n)
    return (PHI_TIP * s + PHI_BASE * (L0 - s)) / L0


def helical_fibres():
    """(group index, theta0 rad, offset fraction of phi, turns, stress Pa, area fraction of A)."""
    fibres = [(1 + k, k * np.pi / 2, LM_OFFSET, 0.0, LM_STRESS, LM_AREA) for k in range(4)]
    for g, turns in ((5, OM_TURNS), (6, -OM_TURNS)):
        fibres += [(g, m * np.pi / 2, OM_OFFSET, turns, OM_STRESS, OM_AREA) for m in range(4)]
    return fibres


class MuscleForcing(ea.NoForces):
    """The seven groups of docs/model.md (the arm in 3D) under constant activations."""

    def __init__(self, activation, model_law):
        super().__init__()
        n = activation.shape[1]
        s, phi = element_midpoints(n), element_radius(n)
        dphi = (PHI_TIP - PHI_BASE) / L0
        area = np.pi * phi**2
        fibres = helical_fibres()
        f_count = len(fibres)
        self.group = np.array([f[0] for f in fibres], dtype=np.int64)
        self.x = np.zeros((f_count, 3, n))
        self.dx = np.zeros((f_count, 3, n))
        self.rest = np.zeros((f_count, n))
        self.scale = np.zeros((f_count, n))
        for i, (_, theta0, offset, turns, stress, area_fraction) in enumerate(fibres):
            rate = 2 * np.pi * turns / L0
            psi = theta0 + rate * s
            c, sn = np.cos(psi), np.sin(psi)
            self.x[i, 0], self.x[i, 1] = offset * phi * c, offset * phi * sn
            self.dx[i, 0] = offset * (dphi * c - phi * rate * sn)
            self.dx[i, 1] = offset * (dphi * sn + phi * rate * c)
            self.rest[i] = np.sqrt(1.0 + self.dx[i, 0] ** 2 + self.dx[i, 1] ** 2)
            self.scale[i] = stress * area_fraction * area
        self.tm_scale = TM_STRESS * TM_AREA * area
        self.activation = np.ascontiguousarray(activation, dtype=np.float64)
        self.model_law = bool(model_law)

    def apply_forces(self, system, time=np.float64(0.0)):
        muscle_loads(
            system.sigma, system.kappa, system.dilatation, system.voronoi_dilatation,
            system.director_collection, system.tangents, system.rest_lengths,
            system.rest_voronoi_lengths, system.shear_matrix, system.bend_matrix,
            self.group, self.x, self.dx, self.rest, self.scale, self.tm_scale,
            self.activation, FL_SUPPORT[0], FL_SUPPORT[1], self.model_law,
            system.external_forces, system.external_torques,
        )

    def apply_torques(self, system, time=np.float64(0.0)):
        pass  # both are added in apply_forces


def coomm_muscles(rod, activation):
    """COOMM 0.1.1's own muscles for the seven groups, activations applied."""
    from coomm.actuations.muscles import (
        LongitudinalMuscle,
        ObliqueMuscle,
        TransverseMuscle,
        force_length_weight_poly,
    )

    n = activation.shape[1]
    area = np.pi * element_radius(n) ** 2
    muscles, groups = [], []
    muscles.append(
        TransverseMuscle(rest_muscle_area=TM_AREA * area, max_muscle_stress=TM_STRESS,
                         force_length_weight=force_length_weight_poly)
    )
    groups.append(0)
    for g, theta0, offset, turns, stress, area_fraction in helical_fibres():
        ratio = np.zeros((3, n))
        ratio[:2] = offset  # COOMM multiplies this by (cos, sin, 0) of the fibre's angle
        kw = dict(ratio_muscle_position=ratio, rest_muscle_area=area_fraction * area,
                  max_muscle_stress=stress, force_length_weight=force_length_weight_poly)
        if turns == 0.0:
            muscles.append(LongitudinalMuscle(muscle_init_angle=theta0, **kw))
        else:
            muscles.append(ObliqueMuscle(muscle_init_angle=theta0, rotation_number=turns, **kw))
        groups.append(g)
    for muscle, g in zip(muscles, groups):
        muscle.set_current_length_as_rest_length(rod)
        muscle.apply_activation(activation[g])
    return muscles


class Arm(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


def build(activation, dt, muscles, law, drag, steps):
    n = activation.shape[1]
    sim = Arm()
    position = np.zeros((3, n + 1))
    position[0] = np.arange(n + 1) * L0 / n
    rod = ea.CosseratRod.straight_rod(
        n, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), L0,
        element_radius(n), RHO, youngs_modulus=E, shear_modulus=G, position=position,
    )
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    if muscles == "ours":
        sim.add_forcing_to(rod).using(MuscleForcing, activation=activation, model_law=(law == "model"))
    else:
        from coomm.actuations.muscles import ApplyMuscles

        group = coomm_muscles(rod, activation)
        sim.add_forcing_to(rod).using(
            ApplyMuscles, muscles=group, step_skip=steps + 1,
            callback_params_list=[defaultdict(list) for _ in group],
        )
    if drag == "coomm":
        from coomm.forces import DragForce

        # DragForce: F1,2 = -1/2 rho c_per (2 phi l_j) |v|v, F3 = -1/2 rho c_tan (2 pi phi l_j) |v3|v3
        h = L0 / n
        sim.add_forcing_to(rod).using(
            DragForce, rho_environment=1.0, c_per=DRAG_NORMAL / (DRAG_PHI_BAR * h),
            c_tan=DRAG_TANGENT / (np.pi * DRAG_PHI_BAR * h), system=rod,
            step_skip=steps + 1, callback_params=defaultdict(list),
        )
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=DAMPING_RATE, time_step=dt)
    sim.finalize()
    return sim, rod


def run_case(activation, dt, steps, muscles, law, drag):
    sim, rod = build(activation, dt, muscles, law, drag, steps)
    stepper, t, dt64 = ea.PositionVerlet(), np.float64(0.0), np.float64(dt)
    start = time.perf_counter()
    for _ in range(steps):
        t = stepper.step(sim, t, dt64)
    wall = time.perf_counter() - start
    if not np.all(np.isfinite(rod.position_collection)):
        raise RuntimeError("PyElastica state is not finite")
    return {
        "steps": steps,
        "final_time_s": float(t),
        "wall_seconds": wall,
        "steps_per_s": steps / wall,
        "us_per_step": 1e6 * wall / steps,
        "tip_position_m": [float(v) for v in rod.position_collection[:, -1]],
        "max_node_speed_m_per_s": float(np.max(np.linalg.norm(rod.velocity_collection, axis=0))),
        "arm_length_m": float(np.sum(rod.lengths)),
    }


def resample(profile, n):
    p = np.asarray(profile, dtype=np.float64).reshape(-1)
    if p.shape[0] == n:
        return p.copy()
    s = element_midpoints(n) / L0
    return p[np.minimum((s * p.shape[0]).astype(int), p.shape[0] - 1)]


def activations(case, n):
    unknown = set(case["activations"]) - set(GROUPS)
    if unknown:
        raise SystemExit(f"case {case['name']!r}: unknown group(s) {sorted(unknown)}; allowed {GROUPS}")
    return np.array([resample(case["activations"].get(g, [0.0]), n) for g in GROUPS])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--muscles", choices=["ours", "coomm"], default="ours")
    ap.add_argument("--law", choices=["model", "stock"], default="model")
    ap.add_argument("--drag", choices=["off", "coomm"], default="off")
    ap.add_argument("--elements", type=int, default=100)
    ap.add_argument("--final-time", type=float, default=5.0)
    ap.add_argument("--dt", type=float, default=1.0e-5)
    args = ap.parse_args()
    if args.muscles == "coomm" and args.law == "model":
        args.law = "stock"  # COOMM's muscles come with PyElastica's own rod
    with open(args.input) as f:
        cases = json.load(f)["cases"]
    n, dt = args.elements, args.dt
    steps = int(round(args.final_time / dt))
    params = {
        "pyelastica_version": importlib.metadata.version("pyelastica"),
        "coomm_version": importlib.metadata.version("coomm") if args.muscles == "coomm" or args.drag == "coomm" else None,
        "numba_version": numba.__version__,
        "python_version": platform.python_version(),
        "elements": n, "length_m": L0, "radius_base_m": PHI_BASE, "radius_tip_m": PHI_TIP,
        "youngs_modulus_pa": E, "shear_modulus_pa": G, "shear_coefficient_alpha_c": 27.0 / 28.0,
        "density_kg_per_m3": RHO, "groups": list(GROUPS), "muscles": args.muscles,
        "elastic_law": args.law, "drag": args.drag, "force_length_support": list(FL_SUPPORT),
        "directors": "d1 = -z, d2 = +y, d3 = +x (straight_rod normal -z)",
        "boundary": "OneEndFixedBC(node 0, element 0 director); tip free",
        "damping": f"AnalyticalLinearDamper(uniform_damping_constant={DAMPING_RATE})",
        "time_stepper": "PositionVerlet", "time_step_s": dt, "final_time_s": steps * dt,
        "steps": steps,
        "threads_env": {k: os.environ.get(k) for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")},
    }
    print("PyElastica 3D arm parameters:")
    for k, v in params.items():
        print(f"  {k} = {v}")
    sys.stdout.flush()
    w0 = time.perf_counter()
    run_case(np.full((len(GROUPS), n), 0.1), dt, 200, args.muscles, args.law, args.drag)
    warmup = time.perf_counter() - w0
    print(f"numba warm-up (200 steps, compilation included): {warmup:.2f} s, excluded")
    results = []
    for case in cases:
        r = run_case(activations(case, n), dt, steps, args.muscles, args.law, args.drag)
        r["name"] = case["name"]
        results.append(r)
        tip = r["tip_position_m"]
        print(f"  {case['name']:<24} {r['us_per_step']:8.1f} us/step  tip ({tip[0]:.6f}, {tip[1]:.6f}, "
              f"{tip[2]:.6f}) m  max speed {r['max_node_speed_m_per_s']:.1e} m/s")
        sys.stdout.flush()
    with open(args.output, "w") as f:
        json.dump({"parameters": params, "warmup_seconds": warmup, "cases": results}, f, indent=1)


if __name__ == "__main__":
    main()
