//! Strains → poses (integration from the clamped base) and poses → strains, by the
//! midpoint scheme.

use super::rotation::{exp_quaternion, log_quaternion};
use super::types::{SpatialPose, SpatialStrain};
use nalgebra::UnitQuaternion;

/// The nodal poses (N + 1, base first) of an arm with element strains `strains` and
/// element length `element_length` (m), base clamped at [`SpatialPose::BASE`]:
/// `Q_{j+1} = exp(−ℓ[κ_j]×) Q_j`, `r_{j+1} = r_j + ℓ Q̄_jᵀ ν_j`,
/// `Q̄_j = exp(−½ℓ[κ_j]×) Q_j`.
pub fn integrate(element_length: f64, strains: &[SpatialStrain]) -> Vec<SpatialPose> {
    let mut poses = Vec::with_capacity(strains.len() + 1);
    integrate_into(element_length, strains, &mut poses);
    poses
}

/// [`integrate`] into a caller-owned buffer (cleared first).
pub fn integrate_into(
    element_length: f64,
    strains: &[SpatialStrain],
    poses: &mut Vec<SpatialPose>,
) {
    let l = element_length;
    poses.clear();
    let mut pose = SpatialPose::BASE;
    poses.push(pose);
    for w in strains {
        // In the director quaternion q = Qᵀ, exp(−½[φ]×) Q is q ⊗ exp(½φ).
        let half = exp_quaternion(&(w.kappa * (0.5 * l)));
        let mid = pose.orientation * half;
        let mut orientation = mid * half;
        orientation.renormalize_fast();
        pose = SpatialPose { position: pose.position + mid * (w.nu * l), orientation };
        poses.push(pose);
    }
}

/// The element strains (N) of the nodal poses `poses` (N + 1, base first).
pub fn strains_from_poses(element_length: f64, poses: &[SpatialPose]) -> Vec<SpatialStrain> {
    let l = element_length;
    poses
        .windows(2)
        .map(|pair| {
            let (a, b) = (&pair[0], &pair[1]);
            let phi = log_quaternion(&(a.orientation.inverse() * b.orientation));
            let mid = a.orientation * exp_quaternion(&(phi * 0.5));
            let nu = mid.inverse() * ((b.position - a.position) / l);
            SpatialStrain::new(nu, phi / l)
        })
        .collect()
}

/// The element midpoint frames `q̄_j = q_j exp(φ_j/2)` (N) of the nodal poses `poses`
/// (N + 1): the frames the strains are measured in, and the element directors PyElastica
/// stores.
pub fn midpoint_frames(poses: &[SpatialPose]) -> Vec<UnitQuaternion<f64>> {
    poses
        .windows(2)
        .map(|pair| {
            let phi = log_quaternion(&(pair[0].orientation.inverse() * pair[1].orientation));
            pair[0].orientation * exp_quaternion(&(phi * 0.5))
        })
        .collect()
}
