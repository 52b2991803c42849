//! The spatial arm's parameters and its tapered circular sections.

use crate::geometry::ArmError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The physical 3D arm: geometry, material and discretisation.
///
/// Elastic energy per length `½ (ν − e3)ᵀ S (ν − e3) + ½ κᵀ B κ` with
/// `S = diag(α_c G A, α_c G A, E A)` and `B = diag(E I, E I, G J)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialArm {
    /// Number of elements `N` (≥ 2).
    pub elements: usize,
    /// Rest length `L0`, m.
    pub length: f64,
    /// Radius at the base `φ_base`, m.
    pub radius_base: f64,
    /// Radius at the tip `φ_tip`, m (≤ `radius_base`).
    pub radius_tip: f64,
    /// Young's modulus `E`, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus `G`, Pa.
    pub shear_modulus: f64,
    /// Shear coefficient `α_c` of the shear stiffness `α_c G A` (dimensionless).
    pub shear_coefficient: f64,
    /// Density `ρ`, kg/m³.
    pub density: f64,
}

impl SpatialArm {
    /// COOMM's journal arm: L0 = 0.2 m, N = 100, radius 0.012 → 0.0012 m, E = 10 kPa,
    /// G = E/3, α_c = 27/28 (PyElastica's shear coefficient), ρ = 1050 kg/m³.
    pub fn coomm() -> Self {
        Self {
            elements: 100,
            length: 0.2,
            radius_base: 0.012,
            radius_tip: 0.0012,
            youngs_modulus: 1e4,
            shear_modulus: 1e4 / 3.0,
            shear_coefficient: 27.0 / 28.0,
            density: 1050.0,
        }
    }

    /// The seed paper's arm (Table I) in 3D: G = 40/9 kPa, shear stiffness `G A` (α_c = 1).
    pub fn cdc2021() -> Self {
        Self { shear_modulus: 4e4 / 9.0, shear_coefficient: 1.0, ..Self::coomm() }
    }

    /// The same geometry and material as the planar arm (the shear coefficient aside): the
    /// taper, the element length and the shared range checks come from it.
    pub fn planar(&self) -> crate::Arm {
        crate::Arm {
            elements: self.elements,
            length: self.length,
            radius_base: self.radius_base,
            radius_tip: self.radius_tip,
            youngs_modulus: self.youngs_modulus,
            shear_modulus: self.shear_modulus,
            density: self.density,
        }
    }

    /// Checks every parameter; the first one out of range is returned.
    pub fn validate(&self) -> Result<(), ArmError> {
        self.planar().validate()?;
        let c = self.shear_coefficient;
        if !(c.is_finite() && c > 0.0) {
            return Err(ArmError {
                field: "shear_coefficient",
                value: c.to_string(),
                allowed: "a finite number > 0",
            });
        }
        Ok(())
    }

    /// Element length `ℓ = L0 / N`, m.
    pub fn element_length(&self) -> f64 {
        self.planar().element_length()
    }

    /// Radius `φ(s)`, m, of the linear taper at arc length `s` (m).
    pub fn radius_at(&self, s: f64) -> f64 {
        self.planar().radius_at(s)
    }

    /// The section of element `j`: radius the mean of its two node radii (as COOMM
    /// averages `linspace` node radii; for a linear taper this is the midpoint radius).
    pub fn section(&self, j: usize) -> SpatialSection {
        let l = self.element_length();
        let radius = 0.5 * (self.radius_at(j as f64 * l) + self.radius_at((j + 1) as f64 * l));
        SpatialSection::circular(
            (j as f64 + 0.5) * l,
            radius,
            (self.radius_tip - self.radius_base) / self.length,
        )
    }

    /// Every element's section, base first.
    pub fn sections(&self) -> Vec<SpatialSection> {
        (0..self.elements).map(|j| self.section(j)).collect()
    }
}

/// The circular cross-section at an element's midpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialSection {
    /// Arc length of the midpoint, m.
    pub s: f64,
    /// Radius `φ`, m.
    pub radius: f64,
    /// Taper slope `φ' = ∂s φ` (dimensionless).
    pub radius_slope: f64,
    /// Area `A = π φ²`, m².
    pub area: f64,
    /// Second moment of area `I = A²/(4π)`, m⁴.
    pub inertia: f64,
    /// Polar moment `J = 2 I`, m⁴.
    pub polar: f64,
}

impl SpatialSection {
    /// The circular section of radius `radius` (m) at arc length `s` (m), taper slope
    /// `radius_slope`.
    pub fn circular(s: f64, radius: f64, radius_slope: f64) -> Self {
        let area = PI * radius * radius;
        let inertia = area * area / (4.0 * PI);
        Self { s, radius, radius_slope, area, inertia, polar: 2.0 * inertia }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coomm_sections_average_the_node_radii() {
        let arm = SpatialArm::coomm();
        let base = arm.section(0);
        assert!((base.radius - 0.5 * (0.012 + 0.012 - 0.0108 / 100.0)).abs() < 1e-17);
        assert!((base.radius_slope + 0.054).abs() < 1e-15);
        assert!((base.polar - 0.5 * PI * base.radius.powi(4)).abs() < 1e-22);
    }

    #[test]
    fn validation_names_the_field() {
        let arm = SpatialArm { shear_coefficient: -1.0, ..SpatialArm::coomm() };
        assert_eq!(arm.validate().unwrap_err().field, "shear_coefficient");
        let arm = SpatialArm { radius_tip: 1.0, ..SpatialArm::coomm() };
        assert_eq!(arm.validate().unwrap_err().field, "radius_tip");
    }
}
