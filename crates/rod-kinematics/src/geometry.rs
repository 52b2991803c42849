//! The arm's parameters (Table I) and its tapered cross-sections.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The physical arm: geometry, material and its discretisation into `elements`.
///
/// Defaults are the paper's Table I in SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    /// Number of elements `N` (≥ 2).
    pub elements: usize,
    /// Rest length `L0`, m.
    pub length: f64,
    /// Radius at the base `φ_base`, m (≤ `length / 2`: a slender rod).
    pub radius_base: f64,
    /// Radius at the tip `φ_tip`, m (≤ `radius_base`).
    pub radius_tip: f64,
    /// Young's modulus `E`, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus `G`, Pa.
    pub shear_modulus: f64,
    /// Density `ρ`, kg/m³.
    pub density: f64,
}

impl Default for Arm {
    fn default() -> Self {
        Self {
            elements: 100,
            length: 0.2,
            radius_base: 0.012,
            radius_tip: 0.0012,
            youngs_modulus: 1e4,
            shear_modulus: 4e4 / 9.0,
            density: 1050.0,
        }
    }
}

/// A parameter of [`Arm`] outside what the model allows.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("arm parameter `{field}` = {value}: {allowed}")]
pub struct ArmError {
    /// The field's name, as in the scenario file.
    pub field: &'static str,
    /// The offending value, printed.
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

/// The cross-section at an element's midpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Arc length of the midpoint, m.
    pub s: f64,
    /// Radius `φ`, m.
    pub radius: f64,
    /// Area `A = π φ²`, m².
    pub area: f64,
    /// Second moment of area `I = A²/(4π)`, m⁴.
    pub inertia: f64,
}

impl Section {
    /// The circular section of radius `radius` (m) at arc length `s` (m).
    pub fn circular(s: f64, radius: f64) -> Self {
        let area = PI * radius * radius;
        Self { s, radius, area, inertia: area * area / (4.0 * PI) }
    }
}

impl Arm {
    /// Checks every parameter; the first one out of range is returned.
    pub fn validate(&self) -> Result<(), ArmError> {
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ArmError { field, value: v.to_string(), allowed: "a finite number > 0" })
            }
        };
        if self.elements < 2 {
            return Err(ArmError {
                field: "elements",
                value: self.elements.to_string(),
                allowed: "an integer ≥ 2",
            });
        }
        positive("length", self.length)?;
        positive("radius_base", self.radius_base)?;
        positive("radius_tip", self.radius_tip)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("shear_modulus", self.shear_modulus)?;
        positive("density", self.density)?;
        if self.radius_tip > self.radius_base {
            return Err(ArmError {
                field: "radius_tip",
                value: self.radius_tip.to_string(),
                allowed: "a radius ≤ radius_base (the arm tapers toward the tip)",
            });
        }
        if self.radius_base > 0.5 * self.length {
            return Err(ArmError {
                field: "radius_base",
                value: self.radius_base.to_string(),
                allowed: "a radius ≤ length / 2 (a slender rod)",
            });
        }
        Ok(())
    }

    /// Element length `ℓ = L0 / N`, m.
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// Radius `φ(s)`, m, at arc length `s` (m).
    pub fn radius_at(&self, s: f64) -> f64 {
        (self.radius_tip * s + self.radius_base * (self.length - s)) / self.length
    }

    /// Arc length of node `i`, m.
    pub fn node_s(&self, i: usize) -> f64 {
        i as f64 * self.element_length()
    }

    /// Arc length of the midpoint of element `j`, m.
    pub fn element_s(&self, j: usize) -> f64 {
        (j as f64 + 0.5) * self.element_length()
    }

    /// The cross-section at every element midpoint, base first.
    pub fn sections(&self) -> Vec<Section> {
        (0..self.elements).map(|j| self.section(j)).collect()
    }

    /// The cross-section at the midpoint of element `j`.
    pub fn section(&self, j: usize) -> Section {
        let s = self.element_s(j);
        Section::circular(s, self.radius_at(s))
    }

    /// Radius at every node, m, base first (N + 1 values).
    pub fn node_radii(&self) -> Vec<f64> {
        (0..=self.elements).map(|i| self.radius_at(self.node_s(i))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taper_is_linear_from_base_to_tip() {
        let arm = Arm::default();
        assert!((arm.radius_at(0.0) - 0.012).abs() < 1e-17);
        assert!((arm.radius_at(0.2) - 0.0012).abs() < 1e-18);
        assert!((arm.radius_at(0.1) - 0.0066).abs() < 1e-15);
        let sec = arm.section(0);
        assert!((sec.inertia / (PI * sec.radius.powi(4) / 4.0) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn validation_names_the_field_and_value() {
        let arm = Arm { length: -1.0, ..Arm::default() };
        let err = arm.validate().unwrap_err();
        assert_eq!(err.field, "length");
        assert!(err.to_string().contains("-1"));
        let arm = Arm { radius_tip: 0.02, ..Arm::default() };
        assert_eq!(arm.validate().unwrap_err().field, "radius_tip");
        let arm = Arm { elements: 1, ..Arm::default() };
        assert_eq!(arm.validate().unwrap_err().field, "elements");
        let arm = Arm { density: f64::NAN, ..Arm::default() };
        assert_eq!(arm.validate().unwrap_err().field, "density");
    }
}
