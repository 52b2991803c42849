//! Dissipation of the spatial arm: mass-proportional damping (octoarm's default and
//! COOMM's preset) and COOMM's water drag (docs/model.md, "Dynamics in 3D").

use crate::error::SimError;
use nalgebra::Vector3;
use rod_kinematics::spatial::SpatialArm;
use std::f64::consts::PI;

/// Damping `D q̇` with `D` diagonal and proportional to the lumped masses: every node's
/// velocity decays at `translational`, its bending rate (`ω1`, `ω2`) at `bending` and its
/// twist rate (`ω3`) at `twist`, so `dH/dt = −q̇ᵀ D q̇ ≤ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialDamping {
    /// Decay rate of the translational velocities, 1/s.
    pub translational: f64,
    /// Decay rate of the bending angular velocities, 1/s.
    pub bending: f64,
    /// Decay rate of the twist angular velocity, 1/s.
    pub twist: f64,
}

impl Default for SpatialDamping {
    /// The planar default, `c = 6 s⁻¹` on every velocity.
    fn default() -> Self {
        Self::mass_proportional(6.0)
    }
}

impl SpatialDamping {
    /// No dissipation.
    pub const NONE: SpatialDamping =
        SpatialDamping { translational: 0.0, bending: 0.0, twist: 0.0 };

    /// `D = c M`: every velocity decays at `rate` (1/s).
    pub fn mass_proportional(rate: f64) -> Self {
        Self { translational: rate, bending: rate, twist: rate }
    }

    /// COOMM's damping: force `−c_F v ℓ`, torque `−c_T ω ℓ` with
    /// `c_F = 0.05 (φ/φ_base)²` N·s/m² and `c_T = 0.05 (φ/φ_base)⁴` N·s, which on the
    /// lumped masses `ρAℓ` and inertias `ρℓ (I, I, 2I)` are the rates
    /// `0.05/(ρπφ_base²)`, `0.2/(ρπφ_base⁴)` and half that for twist (0.105, 2924 and
    /// 1462 s⁻¹ on COOMM's arm).
    pub fn coomm(arm: &SpatialArm) -> Self {
        let (rho, r) = (arm.density, arm.radius_base);
        let bending = 0.2 / (rho * PI * r.powi(4));
        Self { translational: 0.05 / (rho * PI * r * r), bending, twist: 0.5 * bending }
    }

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        for (field, v) in [
            ("damping.translational", self.translational),
            ("damping.bending", self.bending),
            ("damping.twist", self.twist),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::Parameter {
                    field,
                    value: v.to_string(),
                    allowed: "a finite rate ≥ 0 1/s",
                });
            }
        }
        Ok(())
    }
}

/// COOMM's water drag: per element, with the material velocity `v̂ = q̄⁻¹ (v_j + v_{j+1})/2`,
/// `F̂_k = −c_k (φ_j ℓ_j / (φ_ref ℓ)) |v̂_k| v̂_k` (`c_1 = c_2 = normal`, `c_3 = tangential`,
/// `ℓ_j` the element's current length), half to each node, no torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// `c_1 = c_2`, kg/m, at the reference radius and the rest element length.
    pub normal: f64,
    /// `c_3`, kg/m.
    pub tangential: f64,
    /// `φ_ref`, m.
    pub reference_radius: f64,
}

impl Drag {
    /// COOMM's values: `½ ρ_water C_d · 2φ` with its drag coefficients, 0.41 and 0.033 kg/m
    /// at φ = 0.0066 m.
    pub const COOMM: Drag = Drag { normal: 0.41, tangential: 0.033, reference_radius: 0.0066 };

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        for (field, v, positive) in [
            ("drag.normal", self.normal, false),
            ("drag.tangential", self.tangential, false),
            ("drag.reference_radius", self.reference_radius, true),
        ] {
            if !(v.is_finite() && v >= 0.0 && (!positive || v > 0.0)) {
                return Err(SimError::Parameter {
                    field,
                    value: v.to_string(),
                    allowed: if positive { "a finite number > 0" } else { "a finite number ≥ 0" },
                });
            }
        }
        Ok(())
    }

    /// Per element `φ_j / (φ_ref ℓ)` (1/m²·m = 1/m), the factor of `ℓ_j`.
    pub(crate) fn element_scales(&self, arm: &SpatialArm) -> Vec<f64> {
        let l = arm.element_length();
        arm.sections().iter().map(|s| s.radius / (self.reference_radius * l)).collect()
    }

    /// The drag force on the element (lab frame), N, from its material velocity `v̂`, the
    /// current length `length` (m) and its scale.
    #[inline]
    pub(crate) fn material_force(&self, v: &Vector3<f64>, length: f64, scale: f64) -> Vector3<f64> {
        let s = scale * length;
        Vector3::new(
            -self.normal * s * v.x.abs() * v.x,
            -self.normal * s * v.y.abs() * v.y,
            -self.tangential * s * v.z.abs() * v.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coomm_damping_rates_are_those_of_model_3d() {
        let d = SpatialDamping::coomm(&SpatialArm::coomm());
        assert!((d.translational - 0.10527).abs() < 1e-4, "{d:?}");
        assert!((d.bending - 2924.4).abs() < 0.5 && (d.twist - 1462.2).abs() < 0.3, "{d:?}");
        assert!(SpatialDamping { bending: -1.0, ..d }.validate().is_err());
        assert!(Drag { reference_radius: 0.0, ..Drag::COOMM }.validate().is_err());
    }
}
