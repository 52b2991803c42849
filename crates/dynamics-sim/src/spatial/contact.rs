//! A rigid cylinder (the 3D grasp's object) pushing on the arm through a penalty
//! potential that is part of the one energy, so that `H = T + V_h + V_c` stays
//! non-increasing under damping.
//!
//! Node `i` (radius `φ_i`, centre `r_i`) has the gap `g_i = d(r_i) − φ_i` to the cylinder
//! ([`Cylinder::surface_gap`], the gap the grasp's cost measures, `d` the signed distance
//! to the solid cylinder); `V_c = Σ_{i ≥ 1} ½ k w_i max(0, −g_i)²` with `w_i` the node's
//! share of arc length (`ℓ`, `ℓ/2` at the tip), as the planar contact. The force on the
//! node is the exact `−∂V_c/∂r_i = k w_i max(0, −g_i) ∇d(r_i)`, along the outward normal
//! of the nearest surface point; `V_c` is C¹ (the gap is C¹ outside the solid and the
//! penalty's square vanishes with its slope at `g = 0`). It adds at most `k w_i / m_i` to
//! `ω_max²` (the Hessian's curvature part `k w_i |g_i| ∇²d` is smaller by `|g_i|/ρ`).

use super::state::SpatialState;
use crate::contact::Obstacle;
use crate::error::SimError;
use nalgebra::Vector3;
use rod_kinematics::spatial::{Cylinder, SpatialArm};

/// A rigid cylinder in space that pushes back through a penalty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialObstacle {
    /// The cylinder (COOMM's grasp: centre (0.06, −0.05, 0.02) m, axis ẑ, radius 0.02 m,
    /// length 0.4 m).
    pub cylinder: Cylinder,
    /// Penalty stiffness per unit length of arm `k`, N/m² (a node of share `w_i` is a spring
    /// of `k w_i` N/m); 0 makes the object a ghost the arm passes through (the paper's
    /// grasp, where the object only enters the cost).
    pub stiffness: f64,
}

impl SpatialObstacle {
    /// Default penalty stiffness, N/m² (the planar contact's): a line load of 1 N/m presses
    /// the arm 0.1 mm in.
    pub const DEFAULT_STIFFNESS: f64 = Obstacle::DEFAULT_STIFFNESS;

    /// `cylinder` with the default stiffness.
    pub fn new(cylinder: Cylinder) -> Self {
        Self { cylinder, stiffness: Self::DEFAULT_STIFFNESS }
    }

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        self.cylinder.validate().map_err(|e| SimError::Parameter {
            field: match e.field {
                "center.x" => "obstacle.cylinder.center.x",
                "center.y" => "obstacle.cylinder.center.y",
                "center.z" => "obstacle.cylinder.center.z",
                "axis" => "obstacle.cylinder.axis",
                "radius" => "obstacle.cylinder.radius",
                _ => "obstacle.cylinder.length",
            },
            value: e.value,
            allowed: e.allowed,
        })?;
        if !(self.stiffness.is_finite() && self.stiffness >= 0.0) {
            return Err(SimError::Parameter {
                field: "obstacle.stiffness",
                value: self.stiffness.to_string(),
                allowed: "a finite stiffness ≥ 0 N/m²",
            });
        }
        Ok(())
    }
}

/// The obstacle as the step uses it: per-node springs and radii, and the contact forces.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CylinderContact {
    pub(crate) obstacle: SpatialObstacle,
    /// `φ_i`, m, per node.
    radius: Vec<f64>,
    /// `k w_i`, N/m, per node (index 0 zero: the base is clamped).
    spring: Vec<f64>,
    /// Contact force on node `i`, N, lab components (columns of the state's padded length,
    /// zero past the tip).
    pub(crate) force: [Vec<f64>; 3],
}

impl CylinderContact {
    pub(crate) fn new(obstacle: SpatialObstacle, arm: &SpatialArm, padded: usize) -> Self {
        let n = arm.elements;
        let l = arm.element_length();
        let share = |i: usize| match i {
            0 => 0.0,
            i if i == n => 0.5 * l,
            _ => l,
        };
        Self {
            obstacle,
            radius: (0..=n).map(|i| arm.radius_at(i as f64 * l)).collect(),
            spring: (0..=n).map(|i| obstacle.stiffness * share(i)).collect(),
            force: std::array::from_fn(|_| vec![0.0; padded]),
        }
    }

    /// The largest `k w_i / m_i` (1/s²): what contact can add to `ω_max²`.
    pub(crate) fn max_rate_squared(&self, translational_mass: &[f64]) -> f64 {
        self.spring.iter().zip(translational_mass).skip(1).map(|(k, m)| k / m).fold(0.0, f64::max)
    }

    /// The contact forces at `state` into [`CylinderContact::force`]; returns `V_c`, J.
    ///
    /// A node is skipped when its centre is `φ_i` or more beyond the side's or the caps'
    /// planes (`ρ ≥ R + φ_i` or `|h| ≥ L/2 + φ_i`): the distance to the solid is at least
    /// the larger of the two excesses, so such a node cannot touch.
    pub(crate) fn evaluate(&mut self, state: &SpatialState) -> f64 {
        let cylinder = &self.obstacle.cylinder;
        let (c, a) = (cylinder.center, cylinder.axis);
        let half = 0.5 * cylinder.length;
        let mut energy = 0.0;
        for i in 1..self.spring.len() {
            let p = state.position(i);
            let d = p - c;
            let h = d.dot(&a);
            let phi = self.radius[i];
            let side = cylinder.radius + phi;
            let apart = h.abs() >= half + phi || d.norm_squared() - h * h >= side * side;
            let gap = if apart { 0.0 } else { cylinder.surface_gap(&p, phi) };
            let f = if gap < 0.0 {
                let depth = -gap;
                energy += 0.5 * self.spring[i] * depth * depth;
                self.spring[i] * depth * cylinder.surface_gap_gradient(&p)
            } else {
                Vector3::zeros()
            };
            for k in 0..3 {
                self.force[k][i] = f[k];
            }
        }
        energy
    }

    /// `V_c` at `state`, J.
    pub(crate) fn energy(&self, state: &SpatialState) -> f64 {
        let cylinder = &self.obstacle.cylinder;
        (1..self.spring.len())
            .map(|i| {
                let depth = (-cylinder.surface_gap(&state.position(i), self.radius[i])).max(0.0);
                0.5 * self.spring[i] * depth * depth
            })
            .sum()
    }
}
