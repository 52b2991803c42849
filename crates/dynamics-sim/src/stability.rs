//! The stability (CFL) limit of position Verlet for the configured arm:
//! `Δt < 2/ω_max`, `ω_max² = λ_max(M^{-1/2} K M^{-1/2})`, with `K = ∂²V_h/∂q²` at a
//! configuration (the linearised arm).
//!
//! `ω_max²` comes from Lanczos with full reorthogonalisation on `M^{-1/2} K M^{-1/2}`,
//! `K u` by central differences of the nodal forces (exact for the quadratic part of
//! `V_h`, `O(ε²)` otherwise); the largest Ritz value of the tridiagonal matrix is the
//! estimate. Damping is not counted: the exact damped kick only shrinks the
//! amplification, so the undamped limit is the conservative one.

use crate::forces::Forces;
use crate::state::{LumpedMass, State};
use nalgebra::{DMatrix, SymmetricEigen};

/// Most Lanczos steps taken (fewer when the arm has fewer unknowns).
pub const LANCZOS_STEPS: usize = 120;

/// The estimated stability limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityEstimate {
    /// Highest undamped angular frequency `ω_max` of the linearised arm, rad/s.
    pub max_frequency: f64,
    /// Largest stable time step of position Verlet, `2/ω_max`, s.
    pub max_time_step: f64,
    /// Lanczos steps used.
    pub lanczos_steps: usize,
}

/// `ω_max` of the arm linearised about `state`, with the stresses of `forces`'s current
/// activations.
pub(crate) fn max_frequency(forces: &mut Forces, state: &State, mass: &LumpedMass) -> (f64, usize) {
    let n = state.elements();
    let dim = 3 * n;
    let steps = dim.min(LANCZOS_STEPS);
    // Mass-weighted coordinates: unknown k of node i = k / 3 + 1, component k % 3.
    let inv_sqrt_m: Vec<f64> = (0..dim)
        .map(|k| {
            let i = k / 3 + 1;
            let m = if k % 3 == 2 { mass.rotational[i] } else { mass.translational[i] };
            1.0 / m.sqrt()
        })
        .collect();
    let l = state.element_length;
    let mut work = state.clone();
    let mut plus = vec![0.0; dim];
    let mut apply = |w: &[f64], out: &mut [f64]| {
        let u: Vec<f64> = w.iter().zip(&inv_sqrt_m).map(|(a, b)| a * b).collect();
        let scale = u
            .chunks(3)
            .map(|c| (c[0].abs() / l).max(c[1].abs() / l).max(c[2].abs()))
            .fold(0.0, f64::max);
        let eps = 1e-7 / scale.max(f64::MIN_POSITIVE);
        for (sign, target) in [(1.0, 0usize), (-1.0, 1usize)] {
            for i in 1..=n {
                let c = &u[3 * (i - 1)..3 * i];
                work.ux[i] = state.ux[i] + sign * eps * c[0];
                work.y[i] = state.y[i] + sign * eps * c[1];
                work.theta[i] = state.theta[i] + sign * eps * c[2];
            }
            forces.evaluate(&work.ux, &work.y, &work.theta);
            for i in 1..=n {
                let f = forces.node(i);
                for k in 0..3 {
                    if target == 0 {
                        plus[3 * (i - 1) + k] = f[k];
                    } else {
                        // K u = −∂f/∂q · u.
                        let o = 3 * (i - 1) + k;
                        out[o] = -(plus[o] - f[k]) / (2.0 * eps) * inv_sqrt_m[o];
                    }
                }
            }
        }
    };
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
