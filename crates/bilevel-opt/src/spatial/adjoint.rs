//! The exact gradient of a tip cost through the discrete 3D kinematics: one backward
//! sweep of the costate in position and orientation.
//!
//! Varying element `j`'s strain moves node `j + 1` by `δr_{j+1} = A_j δν + C_j δκ`,
//! `δθ_{j+1} = R_j δκ` and carries the rest of the arm rigidly
//! (rod_kinematics::spatial::sensitivity), with `A_j = ℓ Q̄_jᵀ`,
//! `C_j = −½ℓ² Q̄_jᵀ [ν_j]× J_r(½ℓκ_j)`, `R_j = ℓ Q_{j+1}ᵀ J_r(ℓκ_j)`. So for node
//! gradients `(g_r,i, g_θ,i)` the strain gradient is
//! `∂T/∂ν_j = A_jᵀ λ_r,j+1`, `∂T/∂κ_j = C_jᵀ λ_r,j+1 + R_jᵀ λ_θ,j+1` with the costate
//! `λ_r,i = Σ_{k≥i} g_r,k`, `λ_θ,i = Σ_{k≥i} g_θ,k + (r_k − r_i) × g_r,k`, swept from the
//! tip: `λ_r,N = g_r,N`, `λ_θ,N = g_θ,N`,
//! `λ_r,j = g_r,j + λ_r,j+1`, `λ_θ,j = g_θ,j + λ_θ,j+1 + (r_{j+1} − r_j) × λ_r,j+1`
//! (the discrete transversality condition and costate equation, Appendix B in 3D).

use super::task::NodeGradient;
use nalgebra::{Vector3, Vector6};
use rod_kinematics::spatial::rotation::{exp_quaternion, hat, right_jacobian};
use rod_kinematics::spatial::{SpatialPose, SpatialStrain};

/// `∂T/∂w_j` (ν then κ) for every element of the arm with `strains` and `poses`
/// (N + 1), element length `element_length` (m), for a cost whose gradient at node `i`
/// is `nodes[i]` (N + 1 entries; the base's is unused: the base is clamped).
pub fn strain_gradient(
    element_length: f64,
    strains: &[SpatialStrain],
    poses: &[SpatialPose],
    nodes: &[NodeGradient],
) -> Vec<Vector6<f64>> {
    let l = element_length;
    let n = strains.len();
    assert_eq!(nodes.len(), n + 1, "strain_gradient: one node gradient per node");
    let mut out = vec![Vector6::zeros(); n];
    let mut lambda_r = nodes[n].position;
    let mut lambda_theta = nodes[n].rotation;
    for j in (0..n).rev() {
        let w = &strains[j];
        let half = w.kappa * (0.5 * l);
        let mid = (poses[j].orientation * exp_quaternion(&half)).to_rotation_matrix().into_inner();
        let next = poses[j + 1].orientation.to_rotation_matrix().into_inner();
        let local_r: Vector3<f64> = mid.transpose() * lambda_r;
        let y_nu = local_r * l;
        // C_jᵀ λ = −½ℓ² J_r(½ℓκ)ᵀ [ν]×ᵀ Q̄ λ = ½ℓ² J_r(½ℓκ)ᵀ [ν]× Q̄ λ.
        let y_c = right_jacobian(&half).transpose() * (hat(&w.nu) * local_r) * (0.5 * l * l);
        let y_r =
            right_jacobian(&(w.kappa * l)).transpose() * (next.transpose() * lambda_theta) * l;
        let y_kappa = y_c + y_r;
        out[j] = Vector6::new(y_nu.x, y_nu.y, y_nu.z, y_kappa.x, y_kappa.y, y_kappa.z);
        lambda_theta += (poses[j + 1].position - poses[j].position).cross(&lambda_r);
        lambda_theta += nodes[j].rotation;
        lambda_r += nodes[j].position;
    }
    out
}
