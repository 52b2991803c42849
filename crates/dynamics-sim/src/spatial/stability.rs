//! The stability limit of the spatial arm's position Verlet: `Δt < 2/ω_max`,
//! `ω_max² = λ_max(K, M)` for the linearised arm about the initial state.
//!
//! # What is bounded
//!
//! `K = Σ_j K_j` and `M = Σ_j M_j`, with `K_j` the Hessian of element `j`'s `ℓ W(w_j)` in
//! its two nodes' twelve coordinates (`δr` and the material rotation `δθ` of each; the
//! clamped base's six dropped) and `M_j` the element's share of the lumped masses and
//! inertias (`½ ρAℓ`, `½ ρℓ (I, I, 2I)` at each node). For any `x`,
//! `xᵀKx = Σ_j x_jᵀ K_j x_j ≤ Σ_j max(λ_j, 0) x_jᵀ M_j x_j ≤ max_j λ_j⁺ xᵀMx`, so
//! `ω_max² ≤ ω̂² = max_j λ_max(K_j, M_j)` (Irons' element bound; equality for the highest
//! mode of a uniform chain). `K_j` is the symmetrised central difference of the element's
//! analytic gradient (the antisymmetric part of that difference is the `½[g]×` of the
//! rotation coordinates' curvature, which the symmetrisation removes), taken with every
//! group off, each group alone fully on and every group fully on; `ω̂` is the largest over
//! those activations. It bounds the arm linearised about its initial state; the arm
//! stiffens as it moves and [`SAFETY_FACTOR`] covers that (docs/model.md, "Dynamics in
//! 3D", gives the measured limits). Damping is not counted: the exact damped kick only
//! shrinks the amplification.

use super::forces::{element_frame, element_loads};
use super::state::SpatialState;
use muscle_energy::spatial::SpatialEnergy;
use nalgebra::{SMatrix, SVector, SymmetricEigen, Vector3};
use rod_kinematics::spatial::rotation::exp_quaternion;

/// The accepted time step is this fraction of `2/ω̂`.
pub const SAFETY_FACTOR: f64 = 0.7;

/// The stability limit of a spatial arm about its initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialStability {
    /// `ω̂` of the passive arm (every group off), rad/s.
    pub passive_frequency: f64,
    /// `ω̂`, the largest over the activations of the module docs, rad/s.
    pub max_frequency: f64,
    /// Largest time step accepted, `SAFETY_FACTOR · 2/ω̂`, s.
    pub max_time_step: f64,
}

type Vector12 = SVector<f64, 12>;
type Matrix12 = SMatrix<f64, 12, 12>;

/// The bound of the module docs for the arm of `energy` about `state`, with `contact`
/// (1/s²) the largest rate a penalty contact adds to `ω²` (its springs are diagonal in the
/// nodes, so their `k_i/m_i` adds to the elements' bound).
pub(crate) fn estimate(
    energy: &SpatialEnergy,
    state: &SpatialState,
    contact: f64,
) -> SpatialStability {
    let g = energy.group_count();
    let n = state.elements();
    let mut sets: Vec<Vec<f64>> = vec![vec![0.0; g]];
    for k in 0..g {
        let mut u = vec![0.0; g];
        u[k] = 1.0;
        sets.push(u);
    }
    sets.push(vec![1.0; g]);
    let arm = energy.arm();
    let (rho, l) = (arm.density, arm.element_length());
    let mut passive = 0.0f64;
    let mut bound = 0.0f64;
    for j in 0..n {
        let sec = arm.section(j);
        let node_mass = [
            0.5 * rho * sec.area * l,
            0.5 * rho * sec.area * l,
            0.5 * rho * sec.area * l,
            0.5 * rho * sec.inertia * l,
            0.5 * rho * sec.inertia * l,
            0.5 * rho * sec.polar * l,
        ];
        let first = if j == 0 { 6 } else { 0 };
        for (k, u) in sets.iter().enumerate() {
            let hessian = element_hessian(energy, state, j, u);
            let mut scaled = Matrix12::zeros();
            for r in first..12 {
                for c in first..12 {
                    scaled[(r, c)] = hessian[(r, c)] / (node_mass[r % 6] * node_mass[c % 6]).sqrt();
                }
            }
            let top = SymmetricEigen::new(scaled).eigenvalues.iter().copied().fold(0.0, f64::max);
            if k == 0 {
                passive = passive.max(top);
            }
            bound = bound.max(top);
        }
    }
    let max_frequency = (bound + contact).sqrt();
    SpatialStability {
        passive_frequency: (passive + contact).sqrt(),
        max_frequency,
        max_time_step: if max_frequency > 0.0 {
            SAFETY_FACTOR * 2.0 / max_frequency
        } else {
            f64::INFINITY
        },
    }
}

/// `∂(ℓW_j)/∂x` for the element's nodal coordinates displaced by `x` (`δr_j, δθ_j,
/// δr_{j+1}, δθ_{j+1}`), each rotation in the material frame of the displaced node.
fn element_gradient(
    energy: &SpatialEnergy,
    state: &SpatialState,
    j: usize,
    u: &[f64],
    x: &Vector12,
) -> Vector12 {
    let l = state.element_length;
    let part = |k: usize| Vector3::new(x[k], x[k + 1], x[k + 2]);
    let d0 = state.displacement_of(j) + part(0);
    let q0 = state.orientation_of(j) * exp_quaternion(&part(3));
    let d1 = state.displacement_of(j + 1) + part(6);
    let q1 = state.orientation_of(j + 1) * exp_quaternion(&part(9));
    let frame = element_frame(&q0, &q1, &d0, &d1, 1.0 / l);
    let p = energy.element(j).stress(&frame.strain, u);
    let (force, tail, head) = element_loads(&frame, &p, l);
    let mut out = Vector12::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&-force);
    out.fixed_rows_mut::<3>(3).copy_from(&tail);
    out.fixed_rows_mut::<3>(6).copy_from(&force);
    out.fixed_rows_mut::<3>(9).copy_from(&head);
    out
}

/// The symmetrised central difference of [`element_gradient`] about `x = 0`.
fn element_hessian(energy: &SpatialEnergy, state: &SpatialState, j: usize, u: &[f64]) -> Matrix12 {
    let mut k = Matrix12::zeros();
    for c in 0..12 {
        let h = if c % 6 < 3 { 1e-7 } else { 1e-6 };
        let mut x = Vector12::zeros();
        x[c] = h;
        let plus = element_gradient(energy, state, j, u, &x);
        x[c] = -h;
        let minus = element_gradient(energy, state, j, u, &x);
        k.set_column(c, &((plus - minus) / (2.0 * h)));
    }
    (k + k.transpose()) * 0.5
}
