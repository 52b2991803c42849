//! The exact gradient of the discrete cost by the discrete costate sweep (Appendix B).
//!
//! With `T(q_0, …, q_N)` the task cost, the chain rule through the statics gives
//! `∂J/∂α_mj = ℓ α_mj + (∂w_j/∂α_mj)ᵀ ∂T/∂w_j`. The strain gradient `∂T/∂w_j = B_jᵀ λ_{j+1}`
//! comes from one backward sweep of the discrete costate
//! `λ_N = ∂T/∂q_N`, `λ_j = ∂T/∂q_j + A_jᵀ λ_{j+1}` (the discrete eqs.
//! (16) and (15): transversality and costate evolution) — `rod_kinematics::pull_back` — and
//! `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j` from the pointwise statics (eq. (13)). Both are O(N).

use nalgebra::{Matrix3, Vector3};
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

/// [`strain_gradient`] with the midpoint angles' sines and cosines `trig` of
/// [`midpoint_trig`]: `rod_kinematics::pull_back`'s sweep, operation for operation (the same
/// bits), without its sines.
pub(crate) fn strain_gradient_with(
    element_length: f64,
    eq: &Equilibrium,
    trig: &[(f64, f64)],
    node_gradients: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let (l, poses) = (element_length, &eq.poses);
    let n = eq.strains.len();
    assert!(
        poses.len() == n + 1 && node_gradients.len() == n + 1 && trig.len() == n,
        "strain_gradient: N + 1 poses and node gradients, N angles"
    );
    let mut out = vec![Vector3::zeros(); n];
    let mut lambda = node_gradients[n];
    for j in (0..n).rev() {
        let (s, c) = trig[j];
        let (dx, dy) = (poses[j + 1].x - poses[j].x, poses[j + 1].y - poses[j].y);
        let b = Matrix3::new(l * c, -l * s, -0.5 * l * dy, l * s, l * c, 0.5 * l * dx, 0.0, 0.0, l);
        out[j] = b.transpose() * lambda;
        lambda = Vector3::new(lambda.x, lambda.y, lambda.z - dy * lambda.x + dx * lambda.y)
            + node_gradients[j];
    }
    out
}

/// `Σ_k (∂w_jk/∂α_mj) y_jk` (element-major): a strain gradient `y` carried to the
/// activations through the statics sensitivity.
pub fn to_activations(sensitivity: &Sensitivity, strain_gradient: &[Vector3<f64>]) -> Vec<f64> {
    let muscles = sensitivity.element(0).len();
    let mut out = Vec::with_capacity(muscles * strain_gradient.len());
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

/// `(sin θ̄_j, cos θ̄_j)` of every element's midpoint angle `θ̄_j = θ_j + ℓ κ_j / 2`.
pub(crate) fn midpoint_trig(element_length: f64, eq: &Equilibrium) -> Vec<(f64, f64)> {
    eq.strains
        .iter()
        .zip(&eq.poses)
        .map(|(w, q)| (q.theta + 0.5 * element_length * w.kappa).sin_cos())
        .collect()
}

/// [`node_row`] for each of `rows` (`(node, direction)`), written one after another into
/// `out` (`rows.len() × M N`, row-major), with the midpoint angles' `trig` of
/// [`midpoint_trig`]: the same numbers as [`node_row`] (the same costate sweep, operation
/// for operation), without its allocations and sines, all rows in one sweep.
pub(crate) fn node_rows_into(
    element_length: f64,
    eq: &Equilibrium,
    sensitivity: &Sensitivity,
    trig: &[(f64, f64)],
    rows: impl Iterator<Item = (usize, Vector3<f64>)>,
    out: &mut Vec<f64>,
) {
    let l = element_length;
    let n = eq.strains.len();
    let muscles = sensitivity.element(0).len();
    let mut rows: Vec<(usize, Vector3<f64>)> = rows.map(|(node, d)| (node.min(n), d)).collect();
    let start = out.len();
    out.resize(start + rows.len() * muscles * n, 0.0);
    let out = &mut out[start..];
    let top = rows.iter().map(|r| r.0).max().unwrap_or(0);
    for j in (0..top).rev() {
        let (from, to) = (&eq.poses[j], &eq.poses[j + 1]);
        let (sn, cs) = trig[j];
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let columns = sensitivity.element(j);
        for (r, (node, lambda)) in rows.iter_mut().enumerate() {
            if j >= *node {
                continue;
            }
            let lam = *lambda;
            // `B_jᵀ λ` with `B_j` of rod_kinematics::pull_back; its zero entries left out.
            let y = Vector3::new(
                (l * cs) * lam.x + (l * sn) * lam.y,
                (-l * sn) * lam.x + (l * cs) * lam.y,
                (-0.5 * l * dy) * lam.x + (0.5 * l * dx) * lam.y + l * lam.z,
            );
            let row = &mut out[r * muscles * n + j * muscles..][..muscles];
            for (o, col) in row.iter_mut().zip(columns) {
                *o = col.dot(&y);
            }
            *lambda = Vector3::new(lam.x, lam.y, lam.z - dy * lam.x + dx * lam.y);
        }
    }
}
