//! Small value types: a nodal pose and an element strain.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Position and orientation of a cross-section: `x`, `y` in m, `theta` in rad.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position along `e1`, m.
    pub x: f64,
    /// Position along `e2`, m.
    pub y: f64,
    /// Angle of the material frame `a` from `e1`, rad.
    pub theta: f64,
}

impl Pose {
    /// The clamped base: at the origin, pointing along `+x`.
    pub const BASE: Pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };

    /// A pose from its three components (m, m, rad).
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The position `r = (x, y)`, m.
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }

    /// `(x, y, θ)` as a vector.
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.theta)
    }

    /// The pose whose components are `v = (x, y, θ)`.
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

/// The strains `w = (ν1, ν2, κ)` of one element: stretch and shear (dimensionless)
/// and curvature (1/m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Strain {
    /// Stretch `ν1` along `a` (1 at rest).
    pub nu1: f64,
    /// Shear `ν2` along `b` (0 at rest).
    pub nu2: f64,
    /// Curvature `κ = ∂s θ`, 1/m (0 at rest).
    pub kappa: f64,
}

impl Default for Strain {
    fn default() -> Self {
        Self::REST
    }
}

impl Strain {
    /// The straight, unstretched rest state `(1, 0, 0)`.
    pub const REST: Strain = Strain { nu1: 1.0, nu2: 0.0, kappa: 0.0 };

    /// A strain from its components (–, –, 1/m).
    pub const fn new(nu1: f64, nu2: f64, kappa: f64) -> Self {
        Self { nu1, nu2, kappa }
    }

    /// `(ν1, ν2, κ)` as a vector.
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.nu1, self.nu2, self.kappa)
    }

    /// The strain whose components are `v = (ν1, ν2, κ)`.
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}
