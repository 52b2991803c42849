//! The stability (CFL) limit of position Verlet for the configured arm, bounded once for
//! every activation: `Δt < 2/ω_max`, `ω_max² = λ_max(M^{-1/2} K M^{-1/2})`, with
//! `K = ∂²V_h/∂q²` (the linearised arm).
//!
//! # What is bounded
//!
//! Element `j` stores `ℓ W(w_j(q); α_j)`. In the coordinates
//! `y = (δν1, δν2, δκ, δθ̄)` of its two nodes' motion (strain changes and the mean angle;
//! `δν = R(θ̄)ᵀ δΔr/ℓ + (ν2, −ν1) δθ̄`, `δκ = δΔθ/ℓ`: an invertible map of the nodal
//! differences `z = (Δx, Δy, θ̄, Δθ)`) its Hessian is
//!
//! `ℓ [δwᵀ Q δw + 2 δθ̄ pᵀ δν + t δθ̄²]`, `p = (−n2, n1)`, `t = n1 ν1 + n2 ν2`,
//!
//! with the material tangent `Q = ∂P/∂w = K_e + Σ_m α_m c_m f_l'(ν^m) g_m g_mᵀ` and the
//! geometric terms `p`, `t` linear in the stress `P = (n1, n2, m) = P_e + Σ_m α_m P_m`
//! (`P_m = c_m f_l(ν^m) g_m`: muscle `m` fully active; `t` is the stiffness of the
//! element's rigid rotation, positive under tension). For every `α ∈ [0, 1]^{M×N}` and
//! every fibre slope `f_l' ≤ ŝ = max(0, max f_l')`:
//!
//! - `Q ≼ Q̂ = K_e + Σ_m c_m ŝ g_m g_mᵀ` (each term is a non-negative multiple of
//!   `g gᵀ`, largest at `α_m = 1` and the steepest slope);
//! - `|p| ≤ p̂ = |p_e| + Σ_m |p_m|` and `t ≤ t̂ = t_e + Σ_m max(0, t_m)`;
//! - `2 δθ̄ pᵀ δν ≤ p̂ (|δν|² + δθ̄²)` (Young's inequality).
//!
//! So the Hessian is `≼ ℓ diag(Q̂ + p̂ diag(1, 1, 0), t̂ + p̂)` in `y`, for every
//! activation in the box (a controller may jump anywhere in it); summed over the elements
//! this is `K̂ ≽ K(α)`, and since the Loewner order survives the congruence by
//! `M^{-1/2}`, `ω_max(α) ≤ ω̂ = λ_max(M^{-1/2} K̂ M^{-1/2})^{1/2}`. `ω̂` is taken at the
//! simulator's initial state (the strains and angles above), by Lanczos with full
//! reorthogonalisation on the assembled `K̂`. The obstacle adds its stiffest spring
//! `k ℓ_i / m_i` (`λ_max(A + C) ≤ λ_max(A) + λ_max(C)`).
//!
//! `ω̂` bounds the linearised arm about the initial state; the arm moves away from it,
//! and while it whips through its transient its strains and stresses stiffen it beyond
//! that (the bound about the state 0.2 s into a full LM_t curl, N = 100, is 0.78 × the
//! one about rest). [`SAFETY_FACTOR`] covers that: a test over `N = 25 … 400` and
//! activations from a quarter of the profiles to every muscle fully on shows that the
//! arm stays stable at the accepted step (bench `dynamics`: the measured largest stable
//! step is 0.78–2.4 × `2/ω̂`, the least with every muscle fully on at N = 400). Damping is
//! not counted: the exact damped kick only shrinks the amplification, so the undamped
//! limit is the conservative one.

use crate::contact::Contact;
use crate::state::{LumpedMass, State};
use crate::trig::sin_cos;
use muscle_energy::StoredEnergy;
use nalgebra::{DMatrix, Matrix3, Matrix4, SymmetricEigen, Vector3};
use rod_kinematics::Strain;

/// Most Lanczos steps taken (fewer when the arm has fewer unknowns).
pub const LANCZOS_STEPS: usize = 120;

/// The accepted time step is this fraction of `2/ω̂` (module docs: the least measured
/// ratio is 0.78).
pub const SAFETY_FACTOR: f64 = 0.7;

/// The stability limit, valid for every activation in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityEstimate {
    /// `ω_max` of the passive arm (every activation 0) linearised about the initial
    /// state, rad/s: the part of `max_frequency` that no muscle adds.
    pub passive_frequency: f64,
    /// `ω̂ ≥ ω_max(α)` for every activation `α ∈ [0, 1]` and every fibre slope up to the
    /// steepest, about the initial state (module docs), rad/s.
    pub max_frequency: f64,
    /// Largest time step accepted, `SAFETY_FACTOR · 2/ω̂`, s.
    pub max_time_step: f64,
    /// Lanczos steps used (for the larger of the two frequencies).
    pub lanczos_steps: usize,
}

/// The bound of the module docs for the arm of `energy` (masses `mass`) about `state`.
pub(crate) fn estimate(
    energy: &StoredEnergy,
    state: &State,
    mass: &LumpedMass,
    contact: Option<&Contact>,
) -> StabilityEstimate {
    let contact = contact.map_or(0.0, |c| c.max_rate_squared(&mass.translational));
    let (passive, _) = top_frequency(&element_bounds(energy, state, false), mass);
    let (bound, steps) = top_frequency(&element_bounds(energy, state, true), mass);
    let max_frequency = (bound * bound + contact).sqrt();
    StabilityEstimate {
        passive_frequency: (passive * passive + contact).sqrt(),
        max_frequency,
        max_time_step: if max_frequency > 0.0 {
            SAFETY_FACTOR * 2.0 / max_frequency
        } else {
            f64::INFINITY
        },
        lanczos_steps: steps,
    }
}

/// Per element, the 4×4 matrix `S_j` of `ℓ W` in `z = (Δx, Δy, θ̄, Δθ)`: with `muscles`,
/// the bound of the module docs; without, the Hessian of the passive arm.
fn element_bounds(energy: &StoredEnergy, state: &State, muscles: bool) -> Vec<Matrix4<f64>> {
    let n = state.elements();
    let l = state.element_length;
    let all = vec![1.0; energy.muscle_count()];
    let none = vec![0.0; energy.muscle_count()];
    (0..n)
        .map(|j| {
            let (s, c) = sin_cos(0.5 * (state.theta[j] + state.theta[j + 1]));
            let ex = 1.0 + (state.ux[j + 1] - state.ux[j]) / l;
            let ey = (state.y[j + 1] - state.y[j]) / l;
            let w = Strain::new(
                c * ex + s * ey,
                c * ey - s * ex,
                (state.theta[j + 1] - state.theta[j]) / l,
            );
            // y = A z = (δν1, δν2, δκ, δθ̄).
            #[rustfmt::skip]
            let to_y = Matrix4::new(
                c / l,  s / l, w.nu2,  0.0,
                -s / l, c / l, -w.nu1, 0.0,
                0.0,    0.0,   0.0,    1.0 / l,
                0.0,    0.0,   1.0,    0.0,
            );
            let el = energy.element(j);
            let coupling = |p: Vector3<f64>| Vector3::new(-p.y, p.x, 0.0);
            let rigid = |p: Vector3<f64>| p.x * w.nu1 + p.y * w.nu2;
            let elastic = el.stress(&w, &none);
            let mut y = Matrix4::zeros();
            if muscles {
                let stresses: Vec<Vector3<f64>> =
                    (0..energy.muscle_count()).map(|m| el.muscle_stress(&w, m)).collect();
                let p = stresses.iter().map(|&p| coupling(p).norm()).sum::<f64>()
                    + coupling(elastic).norm();
                let t = stresses.iter().map(|&p| rigid(p).max(0.0)).sum::<f64>() + rigid(elastic);
                let tangent =
                    el.stiffness_bound(&all) + Matrix3::from_diagonal(&Vector3::new(p, p, 0.0));
                y.fixed_view_mut::<3, 3>(0, 0).copy_from(&tangent);
                y[(3, 3)] = t + p;
            } else {
                y.fixed_view_mut::<3, 3>(0, 0).copy_from(&el.stiffness_bound(&none));
                let p = coupling(elastic);
                y.fixed_view_mut::<3, 1>(0, 3).copy_from(&p);
                y.fixed_view_mut::<1, 3>(3, 0).copy_from(&p.transpose());
                y[(3, 3)] = rigid(elastic);
            }
            to_y.transpose() * y * to_y * l
        })
        .collect()
}

/// `λ_max(M^{-1/2} K M^{-1/2})^{1/2}` for `K = Σ_j T_jᵀ S_j T_j`, `T_j` the map from the
/// free nodal unknowns to element `j`'s `z`, and the Lanczos steps used.
fn top_frequency(elements: &[Matrix4<f64>], mass: &LumpedMass) -> (f64, usize) {
    let n = elements.len();
    let inv_sqrt_m: Vec<f64> = (0..3 * n)
        .map(|k| {
            let i = k / 3 + 1;
            let m = if k % 3 == 2 { mass.rotational[i] } else { mass.translational[i] };
            1.0 / m.sqrt()
        })
        .collect();
    let apply = |w: &[f64], out: &mut [f64]| {
        let u = |i: usize, k: usize| {
            if i == 0 { 0.0 } else { w[3 * (i - 1) + k] * inv_sqrt_m[3 * (i - 1) + k] }
        };
        out.iter_mut().for_each(|o| *o = 0.0);
        for (j, s) in elements.iter().enumerate() {
            let z = nalgebra::Vector4::new(
                u(j + 1, 0) - u(j, 0),
                u(j + 1, 1) - u(j, 1),
                0.5 * (u(j, 2) + u(j + 1, 2)),
                u(j + 1, 2) - u(j, 2),
            );
            let f = s * z;
            // T_jᵀ f, spread to the two nodes.
            for (node, sign) in [(j, -1.0), (j + 1, 1.0)] {
                if node > 0 {
                    let o = 3 * (node - 1);
                    out[o] += sign * f.x;
                    out[o + 1] += sign * f.y;
                    out[o + 2] += 0.5 * f.z + sign * f.w;
                }
            }
        }
        out.iter_mut().zip(&inv_sqrt_m).for_each(|(o, m)| *o *= m);
    };
    lanczos_top(3 * n, apply)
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
