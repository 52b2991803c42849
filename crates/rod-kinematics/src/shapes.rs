//! Shapes in the arm's plane that the arm meets: a [`Disc`] (the planar section of a
//! sphere), with the signed gap between its surface and the arm's.
//!
//! One type serves the grasp's cost (bilevel-opt) and the simulation's contact
//! (dynamics-sim): both measure the same gap `g_i = |r_i − c| − R − φ_i` at node `i`
//! (positive: apart, negative: penetration), each with its own weight per node.

use crate::geometry::Arm;
use crate::types::Pose;
use nalgebra::Vector2;

/// A disc parameter outside what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("disc parameter `{field}` = {value}: {allowed}")]
pub struct ShapeError {
    /// The field's name (`center.x`, `center.y`, `radius`).
    pub field: &'static str,
    /// The value given, printed.
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

/// A disc: centre `c` (m) and radius `R` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre `c`, m.
    pub center: Vector2<f64>,
    /// Radius `R`, m.
    pub radius: f64,
}

impl Disc {
    /// The disc of centre `[x, y]` (m, finite) and radius `radius` (m, finite, > 0).
    pub fn new(center: [f64; 2], radius: f64) -> Result<Self, ShapeError> {
        let disc = Self { center: Vector2::new(center[0], center[1]), radius };
        disc.validate()?;
        Ok(disc)
    }

    /// Checks the centre (finite) and the radius (finite, > 0).
    pub fn validate(&self) -> Result<(), ShapeError> {
        let error = |field, value: f64, allowed| {
            Err(ShapeError { field, value: value.to_string(), allowed })
        };
        if !self.center.x.is_finite() {
            return error("center.x", self.center.x, "a finite number (m)");
        }
        if !self.center.y.is_finite() {
            return error("center.y", self.center.y, "a finite number (m)");
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return error("radius", self.radius, "a radius > 0 m");
        }
        Ok(())
    }

    /// Whether the disc overlaps the clamped base section of `arm` (radius `φ_base` at
    /// the origin): then no configuration of the arm is free of it.
    pub fn overlaps_base(&self, arm: &Arm) -> bool {
        self.center.norm() <= self.radius + arm.radius_base
    }

    /// The gap between the arm's surface at node pose `q` with radius `arm_radius` (m)
    /// and the disc's surface, m (negative: penetration).
    pub fn surface_gap(&self, q: &Pose, arm_radius: f64) -> f64 {
        (q.position() - self.center).norm() - self.radius - arm_radius
    }

    /// The unit vector from the centre to `q` (along `+x` at the centre itself).
    pub fn outward(&self, q: &Pose) -> Vector2<f64> {
        let d = q.position() - self.center;
        let norm = d.norm();
        if norm > 0.0 { d / norm } else { Vector2::x() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gap_is_the_distance_between_surfaces_and_negative_inside() {
        let disc = Disc::new([0.1, 0.0], 0.02).unwrap();
        let q = Pose::new(0.1, 0.05, 0.0);
        assert!((disc.surface_gap(&q, 0.01) - 0.02).abs() < 1e-15);
        assert!(disc.surface_gap(&Pose::new(0.1, 0.015, 0.0), 0.01) < 0.0);
        assert_eq!(disc.outward(&q), Vector2::y());
    }

    #[test]
    fn bad_discs_name_the_field() {
        assert_eq!(Disc::new([f64::NAN, 0.0], 0.02).unwrap_err().field, "center.x");
        assert_eq!(Disc::new([0.0, 0.0], 0.0).unwrap_err().field, "radius");
        assert!(Disc::new([0.0, 0.03], 0.02).unwrap().overlaps_base(&Arm::default()));
    }
}
