//! How the poses move with the element strains: Jacobians for the adjoint sweep.
//!
//! A pose variation is `(δr, δθ)`, with `δθ` the lab-frame rotation vector of the
//! directors (`d_k ← exp([δθ]×) d_k`, i.e. `Q ← Q exp(−[δθ]×)`). Varying element `j`'s
//! strain moves node `j + 1` by
//! `δr_{j+1} = ℓ Q̄_jᵀ δν − ℓ Q̄_jᵀ [ν_j]× (½ℓ J_r(½ℓκ_j)) δκ`,
//! `δθ_{j+1} = Q_{j+1}ᵀ ℓ J_r(ℓκ_j) δκ`, and carries everything beyond it rigidly:
//! `δr_i = δr_{j+1} + δθ_{j+1} × (r_i − r_{j+1})`, `δθ_i = δθ_{j+1}`.

use super::rotation::{exp_quaternion, hat, right_jacobian};
use super::types::{SpatialPose, SpatialStrain};
use nalgebra::{Matrix6, Vector3};

/// `∂(r_i, θ_i)/∂w_j` for every element `j` (N 6×6 matrices, rows `δr` then `δθ`,
/// columns `ν` then `κ`; zero for `j ≥ i`).
pub fn node_jacobian(
    element_length: f64,
    strains: &[SpatialStrain],
    poses: &[SpatialPose],
    node: usize,
) -> Vec<Matrix6<f64>> {
    let l = element_length;
    let target = poses[node].position;
    (0..strains.len())
        .map(|j| {
            let mut m = Matrix6::zeros();
            if j >= node {
                return m;
            }
            let w = &strains[j];
            let half = w.kappa * (0.5 * l);
            let mid = (poses[j].orientation * exp_quaternion(&half)).to_rotation_matrix();
            let mid = mid.into_inner();
            let next = poses[j + 1].orientation.to_rotation_matrix().into_inner();
            let rotation = next * right_jacobian(&(w.kappa * l)) * l;
            let lever: Vector3<f64> = target - poses[j + 1].position;
            let translation =
                -mid * hat(&w.nu) * right_jacobian(&half) * (0.5 * l * l) - hat(&lever) * rotation;
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(mid * l));
            m.fixed_view_mut::<3, 3>(0, 3).copy_from(&translation);
            m.fixed_view_mut::<3, 3>(3, 3).copy_from(&rotation);
            m
        })
        .collect()
}

/// `∂(r_N, θ_N)/∂w_j` for every element: the tip's sensitivity to each strain.
pub fn tip_jacobian(
    element_length: f64,
    strains: &[SpatialStrain],
    poses: &[SpatialPose],
) -> Vec<Matrix6<f64>> {
    node_jacobian(element_length, strains, poses, strains.len())
}
