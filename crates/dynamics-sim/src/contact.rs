//! A rigid circular obstacle (the grasp's object) pushing on the arm through a penalty
//! potential added to `V_h`, so that `H = T + V_h + V_c` stays non-increasing.
//!
//! Node `i` (radius `φ_i`, centre `r_i`) overlaps the disc of centre `c` and radius `R`
//! by `g_i = max(0, R + φ_i − |r_i − c|)`; `V_c = Σ_{i ≥ 1} ½ k ℓ_i g_i²` with `ℓ_i` the
//! node's share of arc length (`ℓ`, `ℓ/2` at the tip), and the force on the node is
//! `−∂V_c/∂r_i = k ℓ_i g_i (r_i − c)/|r_i − c|`, pointing out of the disc.

use crate::error::SimError;

/// A rigid disc in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Centre `x`, m.
    pub center_x: f64,
    /// Centre `y`, m.
    pub center_y: f64,
    /// Radius `R`, m (the paper's grasp: 0.02 m at (0.12, 0.12) m).
    pub radius: f64,
    /// Penalty stiffness per unit length of arm `k`, N/m² (a node of share `ℓ_i` is a
    /// spring of `k ℓ_i` N/m). Penetration under a load `f` per unit length is `f/k`.
    pub stiffness: f64,
}

impl Obstacle {
    /// Default penalty stiffness, N/m²: a line load of 1 N/m presses the arm 0.1 mm in.
    pub const DEFAULT_STIFFNESS: f64 = 1e4;

    /// The paper's grasp object (Sec. V-B.2) with penalty stiffness `stiffness` (N/m²).
    pub fn paper_grasp(stiffness: f64) -> Self {
        Self { center_x: 0.12, center_y: 0.12, radius: 0.02, stiffness }
    }

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        let checks = [
            ("obstacle.center_x", self.center_x, self.center_x.is_finite()),
            ("obstacle.center_y", self.center_y, self.center_y.is_finite()),
            ("obstacle.radius", self.radius, self.radius.is_finite() && self.radius > 0.0),
            (
                "obstacle.stiffness",
                self.stiffness,
                self.stiffness.is_finite() && self.stiffness >= 0.0,
            ),
        ];
        for (field, v, ok) in checks {
            if !ok {
                return Err(SimError::Parameter {
                    field,
                    value: v.to_string(),
                    allowed: "finite; radius > 0 m, stiffness ≥ 0 N/m²",
                });
            }
        }
        Ok(())
    }
}

/// The obstacle as the force loop uses it: per-node springs and contact radii.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Contact {
    pub(crate) obstacle: Obstacle,
    /// `R + φ_i`, m, per node (index 0 unused).
    reach: Vec<f64>,
    /// `k ℓ_i`, N/m, per node (index 0 zero: the base is clamped).
    spring: Vec<f64>,
    /// Contact force on node `i`, N.
    pub(crate) fx: Vec<f64>,
    pub(crate) fy: Vec<f64>,
}

impl Contact {
    pub(crate) fn new(obstacle: Obstacle, node_radii: &[f64], element_length: f64) -> Self {
        let n = node_radii.len() - 1;
        let share = |i: usize| match i {
            0 => 0.0,
            i if i == n => 0.5 * element_length,
            _ => element_length,
        };
        Self {
            obstacle,
            reach: node_radii.iter().map(|r| obstacle.radius + r).collect(),
            spring: (0..=n).map(|i| obstacle.stiffness * share(i)).collect(),
            fx: vec![0.0; n + 1],
            fy: vec![0.0; n + 1],
        }
    }

    /// The largest `k ℓ_i / m_i` (1/s²): what contact can add to `ω_max²`.
    pub(crate) fn max_rate_squared(&self, translational_mass: &[f64]) -> f64 {
        self.spring.iter().zip(translational_mass).skip(1).map(|(k, m)| k / m).fold(0.0, f64::max)
    }

    /// Contact forces at the nodal positions `x`, `y` (N + 1 each); returns `V_c`, J.
    pub(crate) fn evaluate(&mut self, x: impl Fn(usize) -> f64, y: &[f64]) -> f64 {
        let (cx, cy) = (self.obstacle.center_x, self.obstacle.center_y);
        let mut energy = 0.0;
        let nodes = self.reach.iter().zip(&self.spring).zip(self.fx.iter_mut().zip(&mut self.fy));
        for (i, ((&reach, &spring), (fx, fy))) in nodes.enumerate().skip(1) {
            let (dx, dy) = (x(i) - cx, y[i] - cy);
            let d = dx.hypot(dy);
            let g = reach - d;
            if g > 0.0 && d > 0.0 {
                let f = spring * g / d;
                (*fx, *fy) = (f * dx, f * dy);
                energy += 0.5 * spring * g * g;
            } else {
                (*fx, *fy) = (0.0, 0.0);
            }
        }
        energy
    }
}
