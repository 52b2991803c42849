#!/usr/bin/env python3
"""The paper's muscular arm in PyElastica, for the side-by-side cross-check.

Chang et al., "Controlling a CyberOctopus Soft Arm with Muscle-like Actuation"
(CDC 2021), Sec. III and Table I; the model as fixed in docs/model.md.

    python compare.py --input cases.json --output results.json [--law model|stock]
                      [--elements N] [--final-time T] [--dt DT]

`cases.json` (written by `cargo xtask bench-compare`):

    {"cases": [{"name": "...", "lm_top": [...], "lm_bottom": [...], "tm": [...]}, ...]}

with one activation per element (any count: the profiles are piecewise constant on
[0, L0] and are resampled at the element midpoints when --elements differs).

What is built (every value is printed at start and written to the output):

- `CosseratRod.straight_rod`, N elements along +x, normal +y, so the directors are
  d1 = +y (the model's b), d2 = +z, d3 = +x (the model's a). Radius at element
  midpoints phi(s) = (phi_tip s + phi_base (L0 - s)) / L0, E, G, rho of Table I.
- Base clamped with `OneEndFixedBC` (node 0 and the director of element 0), tip free.
- The three muscles are one forcing class (`MuscleForcing`) written from docs/model.md
  section 1: stored energies W^m = n_max A^m F_l(nu^m), nu^{LM_t} = nu1 - phi_LM kappa,
  nu^{LM_b} = nu1 + phi_LM kappa, nu^{TM} = 2 - nu1, phi_LM = 2 phi / 3, A^LM = A/9,
  A^TM = A/12, f_l the cubic clipped to [0.6, 1.6] and to f_l >= 0. Their internal
  force (elements, material frame) and couple (Voronoi points, material frame) are the
  exact derivatives of sum_j l_j u_j W^m_j, with kappa averaged from the Voronoi points
  to the elements (zero beyond the ends, as COOMM's quadrature kernel), and are applied
  as COOMM does: external force = Delta(Q^T n), external couple = Delta(m) +
  A(kappa x m l_v) + (Q t e x n) l (PyElastica's own discrete divergence).
- `--law model` (default) also makes PyElastica's elastic law the model's:
  PyElastica's rod carries n = S sigma / e and m = B kappa / eps^3 (its
  volume-conserving law); docs/model.md's W^e = 1/2 (EA (nu1-1)^2 + GA nu2^2 + EI kappa^2)
  carries n = S sigma and m = B kappa. The difference, S sigma (1 - 1/e) and
  B kappa (1 - 1/eps^3), is added through the same divergence. The shear stiffness is
  set to G A (PyElastica's default is alpha_c G A with alpha_c = 27/28). `--law stock`
  keeps PyElastica's own elastic law and alpha_c: what a PyElastica user gets.
- Damping: `AnalyticalLinearDamper(uniform_damping_constant=6, time_step=dt)`:
  v <- exp(-6 dt) v and omega <- exp(-6 dt) omega every step, i.e. mass-proportional
  damping, force density -c rho A rdot, couple density -c rho I thetadot, c = 6 1/s.
  (The deprecated `damping_constant=` protocol scales the rotational rate by
  element mass / J, which is not mass-proportional.)
- `PositionVerlet`, dt = 1e-5 s, constant activations, run to --final-time.

Timing: numba compiles every kernel on first call; a throwaway 200-step run before the
cases absorbs it ("warm-up", reported separately and excluded from steps/s). Steps/s
is the number of steps of a case over the wall time of its stepping loop only.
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
import numba
from numba import njit
from elastica._calculus import difference_kernel, quadrature_kernel
from elastica._linalg import _batch_cross, _batch_matvec

# ---- parameters (Table I, docs/model.md), SI ------------------------------------
L0 = 0.2  # m
PHI_BASE = 0.012  # m
PHI_TIP = 0.0012  # m
E = 1.0e4  # Pa
G = 40.0e3 / 9.0  # Pa
RHO = 1050.0  # kg/m^3
N_MAX_LM = 19.89e3  # Pa
N_MAX_TM = 13.26e3  # Pa
DAMPING_RATE = 6.0  # 1/s
FL_COEFFS = (3.06, -13.64, 18.01, -6.44)  # f_l(z) = a z^3 + b z^2 + c z + d
FL_RANGE = (0.6, 1.6)


@njit(cache=True)
def force_length(z):
    """f_l(z): the cubic on [0.6, 1.6], clipped at 0, and 0 outside."""
    if z < 0.6 or z > 1.6:
        return 0.0
    f = ((3.06 * z - 13.64) * z + 18.01) * z - 6.44
    return f if f > 0.0 else 0.0


@njit(cache=True)
def muscle_loads(
    sigma,
    kappa,
    dilatation,
    voronoi_dilatation,
    directors,
    tangents,
    rest_lengths,
    rest_voronoi_lengths,
    shear_matrix,
    bend_matrix,
    u_top,
    u_bottom,
    u_tm,
    phi_lm,
    lm_force_scale,
    tm_force_scale,
    kappa_sign,
    model_law,
    external_forces,
    external_torques,
):
    """Adds the muscle loads (and, if `model_law`, the elastic-law correction).

    sigma (3, N), kappa (3, N-1): PyElastica's material-frame strains; nu1 = sigma[2] + 1,
    nu2 = sigma[0]; the model's curvature kappa = kappa_sign * kappa[1] (rotation about
    d2 = +z). lm_force_scale = n_max A/9 (N), tm_force_scale = n_max A/12 (N), per element.
    """
    n = sigma.shape[1]
    # internal force (material frame, elements) and couple (material frame, Voronoi)
    n_int = np.zeros((3, n))
    m_int = np.zeros((3, n - 1))
    kv = np.empty(n - 1)
    for k in range(n - 1):
        kv[k] = kappa_sign * kappa[1, k]
    # element curvature: average of the neighbouring Voronoi values, 0 beyond the ends
    m_elem = np.zeros(n)
    for j in range(n):
        ke = 0.0
        if j > 0:
            ke += 0.5 * kv[j - 1]
        if j < n - 1:
            ke += 0.5 * kv[j]
        nu1 = sigma[2, j] + 1.0
        f_top = u_top[j] * lm_force_scale[j] * force_length(nu1 - phi_lm[j] * ke)
        f_bot = u_bottom[j] * lm_force_scale[j] * force_length(nu1 + phi_lm[j] * ke)
        f_tm = u_tm[j] * tm_force_scale[j] * force_length(2.0 - nu1)
        # dW/dnu1 and dW/dkappa (the model's sign of kappa)
        n_int[2, j] = f_top + f_bot - f_tm
        m_elem[j] = phi_lm[j] * (f_bot - f_top)
    for k in range(n - 1):
        # adjoint of the averaging: per unit Voronoi length
        m_v = 0.5 * (rest_lengths[k] * m_elem[k] + rest_lengths[k + 1] * m_elem[k + 1])
        m_int[1, k] = kappa_sign * m_v / rest_voronoi_lengths[k]
    if model_law:
        for j in range(n):
            c = 1.0 - 1.0 / dilatation[j]
            for i in range(3):
                n_int[i, j] += shear_matrix[i, i, j] * sigma[i, j] * c
        for k in range(n - 1):
            c = 1.0 - 1.0 / voronoi_dilatation[k] ** 3
            for i in range(3):
                m_int[i, k] += bend_matrix[i, i, k] * kappa[i, k] * c
    # lab-frame internal force Q^T n
    n_lab = np.zeros((3, n))
    for i in range(3):
        for j in range(3):
            for k in range(n):
                n_lab[i, k] += directors[j, i, k] * n_int[j, k]
    external_forces += difference_kernel(n_lab)
    external_torques += (
        difference_kernel(m_int)
        + quadrature_kernel(_batch_cross(kappa, m_int) * rest_voronoi_lengths)
        + _batch_cross(_batch_matvec(directors, tangents * dilatation), n_int)
        * rest_lengths
    )


class MuscleForcing(ea.NoForces):
    """LM_t, LM_b and TM of docs/model.md (Stored energy) under constant activations."""

    def __init__(self, u_top, u_bottom, u_tm, radius, rest_lengths, kappa_sign, model_law):
        super().__init__()
        area = np.pi * radius**2
        self.u_top = np.ascontiguousarray(u_top, dtype=np.float64)
        self.u_bottom = np.ascontiguousarray(u_bottom, dtype=np.float64)
        self.u_tm = np.ascontiguousarray(u_tm, dtype=np.float64)
        self.phi_lm = 2.0 * radius / 3.0
        self.lm_scale = N_MAX_LM * area / 9.0
        self.tm_scale = N_MAX_TM * area / 12.0
        self.kappa_sign = float(kappa_sign)
        self.model_law = bool(model_law)

    def apply_forces(self, system, time=np.float64(0.0)):
        muscle_loads(
            system.sigma,
            system.kappa,
            system.dilatation,
            system.voronoi_dilatation,
            system.director_collection,
            system.tangents,
            system.rest_lengths,
            system.rest_voronoi_lengths,
            system.shear_matrix,
            system.bend_matrix,
            self.u_top,
            self.u_bottom,
            self.u_tm,
            self.phi_lm,
            self.lm_scale,
            self.tm_scale,
            self.kappa_sign,
            self.model_law,
            system.external_forces,
            system.external_torques,
        )

    def apply_torques(self, system, time=np.float64(0.0)):
        pass  # both are added in apply_forces


class Arm(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


# Length of element 0 as a fraction of L0 / N (--first-element-fraction; 1 = the uniform
# mesh). A diagnostic of the clamp: the other N - 1 elements share the rest equally.
FIRST_FRACTION = 1.0


def node_arclength(n):
    """Arc length of the n + 1 nodes, m."""
    h = L0 / n
    if FIRST_FRACTION == 1.0:
        return np.arange(n + 1) * h
    first = FIRST_FRACTION * h
    return np.concatenate(([0.0], first + np.arange(n) * (L0 - first) / (n - 1)))


def element_midpoints(n):
    s = node_arclength(n)
    return 0.5 * (s[1:] + s[:-1])


def element_radius(n):
    s = element_midpoints(n)
    return (PHI_TIP * s + PHI_BASE * (L0 - s)) / L0


def resample(profile, n):
    """Piecewise-constant profile on [0, L0] sampled at the midpoints of n elements."""
    p = np.asarray(profile, dtype=np.float64)
    if p.shape[0] == n and FIRST_FRACTION == 1.0:
        return p.copy()
    s = element_midpoints(n) / L0
    return p[np.minimum((s * p.shape[0]).astype(int), p.shape[0] - 1)]


def build(n, dt, u_top, u_bottom, u_tm, law, kappa_sign):
    sim = Arm()
    radius = element_radius(n)
    position = np.zeros((3, n + 1))
    position[0] = node_arclength(n)
    rod = ea.CosseratRod.straight_rod(
        n,
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        L0,
        radius,
        RHO,
        youngs_modulus=E,
        shear_modulus=G,
        position=position,
    )
    if law == "model":
        area = np.pi * radius**2
        rod.shear_matrix[0, 0, :] = G * area
        rod.shear_matrix[1, 1, :] = G * area
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.add_forcing_to(rod).using(
        MuscleForcing,
        u_top=u_top,
        u_bottom=u_bottom,
        u_tm=u_tm,
        radius=radius,
        rest_lengths=rod.rest_lengths.copy(),
        kappa_sign=kappa_sign,
        model_law=(law == "model"),
    )
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=DAMPING_RATE, time_step=dt
    )
    sim.finalize()
    return sim, rod


def kappa_sign_check():
    """PyElastica's kappa[1] against d(theta)/ds of directors rotated about +z.

    Returns +1 if kappa[1] = +dtheta/ds (theta counter-clockwise from +x toward +y).
    """
    n = 10
    rod = ea.CosseratRod.straight_rod(
        n, np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), L0,
        np.full(n, 0.01), RHO, youngs_modulus=E, shear_modulus=G,
    )
    theta = 0.05 * np.arange(n) ** 2
    for j in range(n):
        c, s = np.cos(theta[j]), np.sin(theta[j])
        rod.director_collection[0, :, j] = [-s, c, 0.0]  # d1 = b
        rod.director_collection[1, :, j] = [0.0, 0.0, 1.0]  # d2 = z
        rod.director_collection[2, :, j] = [c, s, 0.0]  # d3 = a
    from elastica.rod.cosserat_rod import _compute_bending_twist_strains

    _compute_bending_twist_strains(rod.director_collection, rod.rest_voronoi_lengths, rod.kappa)
    expected = np.diff(theta) / rod.rest_voronoi_lengths
    ratio = rod.kappa[1] / expected
    assert np.allclose(np.abs(ratio), 1.0, rtol=1e-9), ratio
    assert np.allclose(rod.kappa[[0, 2]], 0.0)
    return 1.0 if ratio[0] > 0 else -1.0


def run_case(n, dt, steps, u_top, u_bottom, u_tm, law, kappa_sign):
    sim, rod = build(n, dt, u_top, u_bottom, u_tm, law, kappa_sign)
    stepper = ea.PositionVerlet()
    t = np.float64(0.0)
    dt64 = np.float64(dt)
    start = time.perf_counter()
    for _ in range(steps):
        t = stepper.step(sim, t, dt64)
    wall = time.perf_counter() - start
    tip = rod.position_collection[:, -1].copy()
    d3 = rod.director_collection[2, :, -1]
    if not np.all(np.isfinite(rod.position_collection)):
        raise RuntimeError("PyElastica state is not finite")
    # Diagnostic of the clamp: OneEndFixedBC holds element 0's director, i.e. the angle
    # at s = l/2, where the continuum arm has already turned by about kappa(0) l / 2.
    # The tip rotated about the base by that lag estimates PyElastica's tip without it.
    lag = float(kappa_sign * rod.kappa[1, 0] * rod.rest_lengths[0] / 2.0)
    c, s = np.cos(lag), np.sin(lag)
    rotated = [float(c * tip[0] - s * tip[1]), float(s * tip[0] + c * tip[1])]
    return {
        "base_clamp_lag_rad": lag,
        "tip_rotated_by_lag_m": rotated,
        "steps": steps,
        "final_time_s": float(t),
        "wall_seconds": wall,
        "steps_per_s": steps / wall,
        "tip_position_m": [float(tip[0]), float(tip[1]), float(tip[2])],
        # angle of the last element's tangent (at its midpoint), rad, unwrapped by
        # summing the curvature: the last element director alone is modulo 2 pi
        "tip_angle_rad": float(
            np.arctan2(d3[1], d3[0])
            + 2 * np.pi * np.round(
                (kappa_sign * np.sum(rod.kappa[1] * rod.rest_voronoi_lengths)
                 - np.arctan2(d3[1], d3[0])) / (2 * np.pi)
            )
        ),
        "max_node_speed_m_per_s": float(np.max(np.linalg.norm(rod.velocity_collection, axis=0))),
        "max_out_of_plane_m": float(np.max(np.abs(rod.position_collection[2]))),
        "arm_length_m": float(np.sum(rod.lengths)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--law", choices=["model", "stock"], default="model")
    ap.add_argument("--elements", type=int, default=100)
    ap.add_argument("--final-time", type=float, default=3.0)
    ap.add_argument("--dt", type=float, default=1.0e-5)
    ap.add_argument(
        "--first-element-fraction", type=float, default=1.0,
        help="length of element 0 over L0/N (diagnostic of the clamp; default 1, uniform)",
    )
    args = ap.parse_args()
    global FIRST_FRACTION
    FIRST_FRACTION = args.first_element_fraction

    with open(args.input) as f:
        cases = json.load(f)["cases"]
    n = args.elements
    dt = args.dt
    steps = int(round(args.final_time / dt))
    kappa_sign = kappa_sign_check()
    radius = element_radius(n)
    params = {
        "pyelastica_version": importlib.metadata.version("pyelastica"),
        "numba_version": numba.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "elements": n,
        "length_m": L0,
        "radius_base_m": PHI_BASE,
        "radius_tip_m": PHI_TIP,
        "radius_law": "phi(s) = (phi_tip s + phi_base (L0 - s)) / L0 at element midpoints",
        "radius_first_element_m": float(radius[0]),
        "radius_last_element_m": float(radius[-1]),
        "youngs_modulus_pa": E,
        "shear_modulus_pa": G,
        "shear_coefficient_alpha_c": 1.0 if args.law == "model" else 27.0 / 28.0,
        "density_kg_per_m3": RHO,
        "lm_max_stress_pa": N_MAX_LM,
        "tm_max_stress_pa": N_MAX_TM,
        "lm_area_fraction": 1.0 / 9.0,
        "tm_area_fraction": 1.0 / 12.0,
        "lm_lever_fraction_of_radius": 2.0 / 3.0,
        "force_length_cubic": list(FL_COEFFS),
        "force_length_range": list(FL_RANGE),
        "elastic_law": args.law,
        "boundary": "OneEndFixedBC(node 0, element 0 director); tip free",
        "directors": "d1 = +y, d2 = +z, d3 = +x (straight_rod normal +y)",
        "kappa_sign_model_vs_pyelastica_kappa1": kappa_sign,
        "damping": f"AnalyticalLinearDamper(uniform_damping_constant={DAMPING_RATE}, time_step={dt})",
        "damping_rate_per_s": DAMPING_RATE,
        "time_stepper": "PositionVerlet",
        "time_step_s": dt,
        "final_time_s": steps * dt,
        "steps": steps,
        "numba_num_threads": numba.config.NUMBA_NUM_THREADS,
        "threads_env": {
            k: os.environ.get(k)
            for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
        },
        "activation_resampling": "piecewise constant on [0, L0] at element midpoints",
        "first_element_fraction": FIRST_FRACTION,
    }
    print("PyElastica arm parameters:")
    for k, v in params.items():
        print(f"  {k} = {v}")
    sys.stdout.flush()

    # numba warm-up: compile every kernel once (excluded from steps/s)
    w0 = time.perf_counter()
    zeros = np.zeros(n)
    run_case(n, dt, 200, zeros + 0.1, zeros, zeros + 0.1, args.law, kappa_sign)
    warmup = time.perf_counter() - w0
    print(f"numba warm-up (200 steps, compilation included): {warmup:.2f} s, excluded from steps/s")
    sys.stdout.flush()

    results = []
    for case in cases:
        u = [resample(case[k], n) for k in ("lm_top", "lm_bottom", "tm")]
        r = run_case(n, dt, steps, u[0], u[1], u[2], args.law, kappa_sign)
        r["name"] = case["name"]
        results.append(r)
        print(
            f"  {case['name']:<28} {r['steps_per_s']:10.0f} steps/s  tip "
            f"({r['tip_position_m'][0]:.6f}, {r['tip_position_m'][1]:.6f}) m  "
            f"theta {r['tip_angle_rad']:.4f} rad  max speed {r['max_node_speed_m_per_s']:.2e} m/s"
        )
        sys.stdout.flush()
    with open(args.output, "w") as f:
        json.dump({"parameters": params, "warmup_seconds": warmup, "cases": results}, f, indent=1)


if __name__ == "__main__":
    main()
