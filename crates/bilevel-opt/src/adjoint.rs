//! The exact gradient of the discrete cost by the discrete costate sweep (Appendix B).
//!
//! With `T(q_0, …, q_N)` the task cost, the chain rule through the statics gives
//! `∂J/∂α_mj = ℓ α_mj + (∂w_j/∂α_mj)ᵀ ∂T/∂w_j`. The strain gradient `∂T/∂w_j = B_jᵀ λ_{j+1}`
//! comes from one backward sweep of the discrete costate
//! `λ_N = ∂T/∂q_N`, `λ_j = ∂T/∂q_j + A_jᵀ λ_{j+1}` (the discrete eqs.
//! (16) and (15): transversality and costate evolution) — `rod_kinematics::pull_back` — and
//! `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j` from the pointwise statics (eq. (13)). Both are O(N).

use nalgebra::Vector3;
use rod_kinematics::pull_back;
use statics_solver::{Equilibrium, Sensitivity};

/// `∂T/∂w_j` for every element, from `node_gradients[i] = ∂T/∂q_i` (N + 1 entries).
pub fn strain_gradient(
    element_length: f64,
    eq: &Equilibrium,
    node_gradients: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    pull_back(element_length, &eq.strains, &eq.poses, node_gradients)
}

/// `Σ_k (∂w_jk/∂α_mj) y_jk` (element-major): a strain gradient `y` carried to the
/// activations through the statics sensitivity.
pub fn to_activations(sensitivity: &Sensitivity, strain_gradient: &[Vector3<f64>]) -> Vec<f64> {
    let mut out = Vec::new();
    for (j, y) in strain_gradient.iter().enumerate() {
        out.extend(sensitivity.element(j).iter().map(|col| col.dot(y)));
    }
    out
}

/// `∂T/∂α_mj` (element-major, m per unit activation) of a task whose pose gradient is
/// `node_gradients` (N + 1 entries), at equilibrium `eq` with sensitivity `sensitivity`,
/// element length `element_length` (m).
pub fn task_gradient(
    element_length: f64,
    eq: &Equilibrium,
    sensitivity: &Sensitivity,
    node_gradients: &[Vector3<f64>],
) -> Vec<f64> {
    to_activations(sensitivity, &strain_gradient(element_length, eq, node_gradients))
}

/// `∂(c · q_node)/∂α_mj` (element-major) for the linear functional `c · q_node`: one row
/// of the task's Gauss–Newton Jacobian. Zero for elements at or beyond `node`.
pub fn node_row(
    element_length: f64,
    eq: &Equilibrium,
    sensitivity: &Sensitivity,
    node: usize,
    direction: &Vector3<f64>,
) -> Vec<f64> {
    let mut seed = vec![Vector3::zeros(); eq.poses.len()];
    seed[node] = *direction;
    task_gradient(element_length, eq, sensitivity, &seed)
}
