//! The elastic stored energy `W^e` (the integrand of eq. (2)), rest strains `(1, 0, 0)`.

use rod_kinematics::{Arm, Section};

/// Stiffnesses of one cross-section: `EA`, `GA` (N) and `EI` (N·m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticStiffness {
    /// Axial stiffness `EA`, N.
    pub ea: f64,
    /// Shear stiffness `GA`, N.
    pub ga: f64,
    /// Bending stiffness `EI`, N·m².
    pub ei: f64,
}

impl ElasticStiffness {
    /// The stiffness of `section` in an arm of `arm`'s material.
    pub fn of(arm: &Arm, section: &Section) -> Self {
        Self {
            ea: arm.youngs_modulus * section.area,
            ga: arm.shear_modulus * section.area,
            ei: arm.youngs_modulus * section.inertia,
        }
    }

    /// `W^e = ½ (EA (ν1 − 1)² + GA ν2² + EI κ²)`, J/m.
    #[inline]
    pub fn energy(&self, nu1: f64, nu2: f64, kappa: f64) -> f64 {
        let e = nu1 - 1.0;
        0.5 * (self.ea * e * e + self.ga * nu2 * nu2 + self.ei * kappa * kappa)
    }
}
