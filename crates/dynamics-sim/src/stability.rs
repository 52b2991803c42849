//! The stability (CFL) limit of position Verlet for the configured arm:
//! `Δt < 2/ω_max`, `ω_max² = λ_max(M^{-1/2} K M^{-1/2})`, with `K = ∂²V_h/∂q²` at a
//! configuration (the linearised arm).
//!
//! `ω_max²` comes from Lanczos with full reorthogonalisation on `M^{-1/2} K M^{-1/2}`,
//! `K u` by central differences of the nodal forces (exact for the quadratic part of
//! `V_h`, `O(ε²)` otherwise); the largest Ritz value of the tridiagonal matrix is the
//! estimate. The arm stiffens as its fibres shorten toward the steep end of `f_l`, so
//! a second estimate replaces each element's tangent by the bound `Q̂` (every fibre at
//! its steepest slope), and the larger frequency is used. Damping is not counted: the exact damped kick only shrinks the
//! amplification, so the undamped limit is the conservative one.

use crate::forces::Forces;
use crate::state::{LumpedMass, State};
use muscle_energy::StoredEnergy;
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};

/// Most Lanczos steps taken (fewer when the arm has fewer unknowns).
pub const LANCZOS_STEPS: usize = 120;

/// The estimated stability limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityEstimate {
    /// Highest undamped angular frequency of the arm linearised about its state,
    /// rad/s (`K` the exact Hessian of `V_h` there).
    pub linearised_frequency: f64,
    /// The same with every muscle at the steepest slope of its force–length curve
    /// (`Q̂` of [`muscle_energy::ElementEnergy::stiffness_bound`]), rad/s: the arm stiffens
    /// as fibres shorten toward `z = 0.6`, and this bounds that stiffening.
    pub stiffest_frequency: f64,
    /// `ω_max`, the larger of the two, rad/s.
    pub max_frequency: f64,
    /// Largest stable time step of position Verlet, `2/ω_max`, s.
    pub max_time_step: f64,
    /// Lanczos steps used.
    pub lanczos_steps: usize,
}

/// Mass-weighted coordinates: unknown `k` of node `k / 3 + 1`, component `k % 3`.
fn inverse_sqrt_masses(mass: &LumpedMass, n: usize) -> Vec<f64> {
    (0..3 * n)
        .map(|k| {
            let i = k / 3 + 1;
            let m = if k % 3 == 2 { mass.rotational[i] } else { mass.translational[i] };
            1.0 / m.sqrt()
        })
        .collect()
}

/// `ω_max` of the arm linearised about `state`, with the stresses of `forces`'s current
/// activations: `K u` by central differences of the nodal forces.
pub(crate) fn linearised_frequency(
    forces: &mut Forces,
    state: &State,
    mass: &LumpedMass,
) -> (f64, usize) {
    let n = state.elements();
    let dim = 3 * n;
    let inv_sqrt_m = inverse_sqrt_masses(mass, n);
    let l = state.element_length;
    let mut work = state.clone();
    let mut plus = vec![0.0; dim];
    let apply = |w: &[f64], out: &mut [f64]| {
        let u: Vec<f64> = w.iter().zip(&inv_sqrt_m).map(|(a, b)| a * b).collect();
        let scale = u
            .chunks(3)
            .map(|c| (c[0].abs() / l).max(c[1].abs() / l).max(c[2].abs()))
            .fold(0.0, f64::max);
        let eps = 1e-7 / scale.max(f64::MIN_POSITIVE);
        for sign in [1.0, -1.0] {
            for i in 1..=n {
                let c = &u[3 * (i - 1)..3 * i];
                work.ux[i] = state.ux[i] + sign * eps * c[0];
                work.y[i] = state.y[i] + sign * eps * c[1];
                work.theta[i] = state.theta[i] + sign * eps * c[2];
            }
            forces.evaluate(&work.ux, &work.y, &work.theta);
            for i in 1..=n {
                for (k, fk) in forces.node(i).into_iter().enumerate() {
                    let o = 3 * (i - 1) + k;
                    if sign > 0.0 {
                        plus[o] = fk;
                    } else {
                        // K u = −∂f/∂q · u.
                        out[o] = -(plus[o] - fk) / (2.0 * eps) * inv_sqrt_m[o];
                    }
                }
            }
        }
    };
    lanczos_top(dim, apply)
}

/// `ω_max` of `K̂ = Σ_j ℓ B_jᵀ Q̂_j B_j`, the material stiffness of the arm about `state`
/// with each element's tangent replaced by its bound `Q̂_j` for the activations
/// `activations` (element-major); `B_j` is the linearised strain map,
/// `δν1 = R(θ̄)ᵀ₁ δ(Δr)/ℓ + ν2 δθ̄`, `δν2 = R(θ̄)ᵀ₂ δ(Δr)/ℓ − ν1 δθ̄`, `δκ = δ(Δθ)/ℓ`.
pub(crate) fn stiffest_frequency(
    forces: &mut Forces,
    energy: &StoredEnergy,
    state: &State,
    mass: &LumpedMass,
    activations: &[f64],
) -> (f64, usize) {
    let n = state.elements();
    let muscles = energy.muscle_count();
    let l = state.element_length;
    forces.strains_of(&state.ux, &state.y, &state.theta);
    let q: Vec<Matrix3<f64>> = (0..n)
        .map(|j| {
            energy.element(j).stiffness_bound(&activations[j * muscles..(j + 1) * muscles]) * l
        })
        .collect();
    let (sin, cos) = (forces.sin.clone(), forces.cos.clone());
    let (nu1, nu2) = (forces.strains.nu1.clone(), forces.strains.nu2.clone());
    let inv_sqrt_m = inverse_sqrt_masses(mass, n);
    let apply = |w: &[f64], out: &mut [f64]| {
        let u = |i: usize, k: usize| {
            if i == 0 { 0.0 } else { w[3 * (i - 1) + k] * inv_sqrt_m[3 * (i - 1) + k] }
        };
        out.iter_mut().for_each(|o| *o = 0.0);
        for j in 0..n {
            let (dx, dy) = ((u(j + 1, 0) - u(j, 0)) / l, (u(j + 1, 1) - u(j, 1)) / l);
            let mean_theta = 0.5 * (u(j, 2) + u(j + 1, 2));
            let (s, c) = (sin[j], cos[j]);
            let dw = Vector3::new(
                c * dx + s * dy + nu2[j] * mean_theta,
                -s * dx + c * dy - nu1[j] * mean_theta,
                (u(j + 1, 2) - u(j, 2)) / l,
            );
            let g = q[j] * dw;
            // Bᵀ g, spread to the two nodes.
            let fx = (c * g.x - s * g.y) / l;
            let fy = (s * g.x + c * g.y) / l;
            let ft = 0.5 * (nu2[j] * g.x - nu1[j] * g.y);
            for (node, sign) in [(j, -1.0), (j + 1, 1.0)] {
                if node > 0 {
                    let o = 3 * (node - 1);
                    out[o] += sign * fx;
                    out[o + 1] += sign * fy;
                    out[o + 2] += ft + sign * g.z / l;
                }
            }
        }
        out.iter_mut().zip(&inv_sqrt_m).for_each(|(o, m)| *o *= m);
    };
    let (omega, steps) = lanczos_top(3 * n, apply);
    // λ_max(A + C) ≤ λ_max(A) + λ_max(C), and the obstacle's spring is at most k ℓ_i.
    let contact = forces.contact.as_ref().map_or(0.0, |c| c.max_rate_squared(&mass.translational));
    ((omega * omega + contact).sqrt(), steps)
}

/// The largest eigenvalue's square root of the symmetric operator `apply` of dimension
/// `dim`, by Lanczos with full reorthogonalisation, and the steps used.
fn lanczos_top(dim: usize, mut apply: impl FnMut(&[f64], &mut [f64])) -> (f64, usize) {
    let steps = dim.min(LANCZOS_STEPS);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(steps);
    let mut alpha = Vec::with_capacity(steps);
    let mut beta: Vec<f64> = Vec::with_capacity(steps);
    let mut q: Vec<f64> = (0..dim).map(|k| 1.0 + 0.5 * (0.7 * k as f64).sin()).collect();
    normalise(&mut q);
    let mut w = vec![0.0; dim];
    for step in 0..steps {
        apply(&q, &mut w);
        let a = dot(&w, &q);
        alpha.push(a);
        basis.push(q.clone());
        for _ in 0..2 {
            for b in &basis {
                let c = dot(&w, b);
                w.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
            }
        }
        let norm = dot(&w, &w).sqrt();
        if step + 1 == steps || norm <= 1e-12 * a.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        beta.push(norm);
        q.iter_mut().zip(&w).for_each(|(x, y)| *x = y / norm);
    }
    let k = alpha.len();
    let t = DMatrix::from_fn(k, k, |r, c| {
        if r == c {
            alpha[r]
        } else if r + 1 == c {
            beta[r]
        } else if c + 1 == r {
            beta[c]
        } else {
            0.0
        }
    });
    let top = SymmetricEigen::new(t).eigenvalues.iter().copied().fold(0.0, f64::max);
    (top.sqrt(), k)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn normalise(v: &mut [f64]) {
    let n = dot(v, v).sqrt();
    v.iter_mut().for_each(|x| *x /= n);
}
