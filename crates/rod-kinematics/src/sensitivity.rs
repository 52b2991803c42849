//! How the poses move with the element strains: the Jacobians and the adjoint
//! (costate) pull-back used by the upper level (Appendix B, eqs. –(A-2)).
//!
//! The step map `q_{j+1} = q_j + Δ(q_j, w_j)` has
//! `A_j = ∂q_{j+1}/∂q_j = [[1, 0, −Δy_j], [0, 1, Δx_j], [0, 0, 1]]` and
//! `B_j = ∂q_{j+1}/∂w_j = [ℓR(θ̄_j) | (ℓ/2)(−Δy_j, Δx_j); 0 0 ℓ]`, where
//! `(Δx_j, Δy_j) = r_{j+1} − r_j`.

use crate::types::{Pose, Strain};
use nalgebra::{Matrix3, Vector3};

fn step_jacobian_strain(l: f64, w: &Strain, from: &Pose, to: &Pose) -> Matrix3<f64> {
    let (s, c) = (from.theta + 0.5 * l * w.kappa).sin_cos();
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    Matrix3::new(
        l * c,
        -l * s,
        -0.5 * l * dy, //
        l * s,
        l * c,
        0.5 * l * dx, //
        0.0,
        0.0,
        l,
    )
}

/// `∂q_i/∂w_j` for every element `j` (N matrices; zero for `j ≥ i`): how node `i`
/// moves with each element's strain.
pub fn node_jacobian(
    element_length: f64,
    strains: &[Strain],
    poses: &[Pose],
    node: usize,
) -> Vec<Matrix3<f64>> {
    let target = poses[node];
    (0..strains.len())
        .map(|j| {
            if j >= node {
                return Matrix3::zeros();
            }
            let b = step_jacobian_strain(element_length, &strains[j], &poses[j], &poses[j + 1]);
            let p = poses[j + 1];
            // Everything beyond node j + 1 translates with it and rotates about it.
            let carry = Matrix3::new(
                1.0,
                0.0,
                -(target.y - p.y), //
                0.0,
                1.0,
                target.x - p.x, //
                0.0,
                0.0,
                1.0,
            );
            carry * b
        })
        .collect()
}

/// `∂q_N/∂w_j` for every element: the tip's sensitivity to each strain.
pub fn tip_jacobian(element_length: f64, strains: &[Strain], poses: &[Pose]) -> Vec<Matrix3<f64>> {
    node_jacobian(element_length, strains, poses, strains.len())
}

/// The gradient of a cost `J(q_0, …, q_N)` with respect to every element strain, given
/// `node_gradients[i] = ∂J/∂q_i` (N + 1 entries, base first; the clamped base's entry is
/// ignored). One backward sweep of the discrete costate
/// `λ_N = ∂J/∂q_N`, `λ_j = ∂J/∂q_j + A_jᵀ λ_{j+1}`, giving `∂J/∂w_j = B_jᵀ λ_{j+1}`.
pub fn pull_back(
    element_length: f64,
    strains: &[Strain],
    poses: &[Pose],
    node_gradients: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let n = strains.len();
    assert_eq!(poses.len(), n + 1, "pull_back: poses must have N + 1 entries");
    assert_eq!(node_gradients.len(), n + 1, "pull_back: node_gradients must have N + 1 entries");
    let mut out = vec![Vector3::zeros(); n];
    let mut lambda = node_gradients[n];
    for j in (0..n).rev() {
        let b = step_jacobian_strain(element_length, &strains[j], &poses[j], &poses[j + 1]);
        out[j] = b.transpose() * lambda;
        let (dx, dy) = (poses[j + 1].x - poses[j].x, poses[j + 1].y - poses[j].y);
        lambda = Vector3::new(lambda.x, lambda.y, lambda.z - dy * lambda.x + dx * lambda.y)
            + node_gradients[j];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::integrate;
    use proptest::prelude::*;

    fn strains() -> impl Strategy<Value = Vec<Strain>> {
        prop::collection::vec(
            (0.5..1.7f64, -0.2..0.2f64, -60.0..60.0f64).prop_map(|(a, b, c)| Strain::new(a, b, c)),
            2..30,
        )
    }

    fn fd_node(l: f64, ws: &[Strain], node: usize, j: usize, k: usize) -> Vector3<f64> {
        let h = if k == 2 { 1e-4 } else { 1e-6 };
        let shifted = |d: f64| {
            let mut w = ws.to_vec();
            let mut v = w[j].to_vector();
            v[k] += d;
            w[j] = Strain::from_vector(&v);
            integrate(l, &w)[node].to_vector()
        };
        (shifted(h) - shifted(-h)) / (2.0 * h)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn tip_jacobian_matches_finite_differences(ws in strains()) {
            let l = 0.2 / ws.len() as f64;
            let poses = integrate(l, &ws);
            let jac = tip_jacobian(l, &ws, &poses);
            for j in 0..ws.len() {
                for k in 0..3 {
                    let fd = fd_node(l, &ws, ws.len(), j, k);
                    let an = jac[j].column(k).into_owned();
                    prop_assert!((fd - an).norm() <= 1e-7 * (1.0 + an.norm()), "j={j} k={k} fd={fd} an={an}");
                }
            }
        }

        #[test]
        fn pull_back_equals_the_chain_rule_through_node_jacobians(ws in strains(), seed in 0u64..1000) {
            let l = 0.2 / ws.len() as f64;
            let n = ws.len();
            let poses = integrate(l, &ws);
            // An arbitrary linear cost J = Σ_i c_i · q_i.
            let c: Vec<Vector3<f64>> = (0..=n)
                .map(|i| {
                    let t = (seed as f64 + 1.0) * (i as f64 + 0.37);
                    Vector3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin())
                })
                .collect();
            let grad = pull_back(l, &ws, &poses, &c);
            let mut expect = vec![Vector3::zeros(); n];
            for (i, ci) in c.iter().enumerate().skip(1) {
                for (j, m) in node_jacobian(l, &ws, &poses, i).iter().enumerate() {
                    expect[j] += m.transpose() * ci;
                }
            }
            for j in 0..n {
                prop_assert!((grad[j] - expect[j]).norm() <= 1e-12 * (1.0 + expect[j].norm()));
            }
        }
    }
}
