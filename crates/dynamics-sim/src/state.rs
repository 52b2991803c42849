//! The arm's dynamic state: nodal poses and velocities, the base node clamped.

use crate::error::SimError;
use rod_kinematics::{Arm, Pose};

/// Nodal positions, angles and their rates for nodes `0..=N` (base first), stored as
/// columns. Node 0 is clamped at [`Pose::BASE`] with zero velocity.
///
/// The `x` coordinate is kept as the displacement from the reference position `iℓ`,
/// so the straight rest arm is represented exactly (its strains are exactly
/// `(1, 0, 0)` and it carries exactly no force).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub(crate) element_length: f64,
    /// `x_i − iℓ`, m.
    pub(crate) ux: Vec<f64>,
    /// `y_i`, m.
    pub(crate) y: Vec<f64>,
    /// `θ_i`, rad.
    pub(crate) theta: Vec<f64>,
    /// `ẋ_i`, m/s.
    pub(crate) vx: Vec<f64>,
    /// `ẏ_i`, m/s.
    pub(crate) vy: Vec<f64>,
    /// `θ̇_i`, rad/s.
    pub(crate) omega: Vec<f64>,
}

/// The velocity of one node: `vx`, `vy` in m/s, `omega` in rad/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeVelocity {
    /// `ẋ`, m/s.
    pub vx: f64,
    /// `ẏ`, m/s.
    pub vy: f64,
    /// `θ̇`, rad/s.
    pub omega: f64,
}

impl State {
    /// The straight, unstretched arm at rest along `+x`.
    pub fn rest(arm: &Arm) -> Self {
        let n = arm.elements + 1;
        Self {
            element_length: arm.element_length(),
            ux: vec![0.0; n],
            y: vec![0.0; n],
            theta: vec![0.0; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            omega: vec![0.0; n],
        }
    }

    /// The arm at `poses` (N + 1, base first, the base at [`Pose::BASE`]) moving with
    /// `velocities` (N + 1, the base's zero).
    pub fn from_poses(
        arm: &Arm,
        poses: &[Pose],
        velocities: &[NodeVelocity],
    ) -> Result<Self, SimError> {
        let n = arm.elements + 1;
        for (what, got) in [("poses", poses.len()), ("velocities", velocities.len())] {
            if got != n {
                return Err(SimError::Shape { what, expected: n, got });
            }
        }
        if poses[0] != Pose::BASE || velocities[0] != NodeVelocity::default() {
            return Err(SimError::Parameter {
                field: "state.base",
                value: format!("{:?}, {:?}", poses[0], velocities[0]),
                allowed: "the clamped base: pose (0, 0, 0) and zero velocity",
            });
        }
        let finite =
            poses.iter().all(|p| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite())
                && velocities
                    .iter()
                    .all(|v| v.vx.is_finite() && v.vy.is_finite() && v.omega.is_finite());
        if !finite {
            return Err(SimError::Parameter {
                field: "state",
                value: "a NaN or infinite component".into(),
                allowed: "finite poses and velocities",
            });
        }
        let l = arm.element_length();
        Ok(Self {
            element_length: l,
            ux: poses.iter().enumerate().map(|(i, p)| p.x - i as f64 * l).collect(),
            y: poses.iter().map(|p| p.y).collect(),
            theta: poses.iter().map(|p| p.theta).collect(),
            vx: velocities.iter().map(|v| v.vx).collect(),
            vy: velocities.iter().map(|v| v.vy).collect(),
            omega: velocities.iter().map(|v| v.omega).collect(),
        })
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.ux.len() - 1
    }

    /// The pose of node `i` (0 = base, N = tip); `None` beyond the tip.
    pub fn pose(&self, i: usize) -> Option<Pose> {
        (i <= self.elements()).then(|| self.node_pose(i))
    }

    pub(crate) fn node_pose(&self, i: usize) -> Pose {
        Pose::new(i as f64 * self.element_length + self.ux[i], self.y[i], self.theta[i])
    }

    /// The tip pose `q_N`.
    pub fn tip(&self) -> Pose {
        self.node_pose(self.elements())
    }

    /// All nodal poses, base first.
    pub fn poses(&self) -> Vec<Pose> {
        (0..=self.elements()).map(|i| self.node_pose(i)).collect()
    }

    /// The velocity of node `i`; `None` beyond the tip.
    pub fn velocity(&self, i: usize) -> Option<NodeVelocity> {
        (i <= self.elements()).then(|| self.node_velocity(i))
    }

    fn node_velocity(&self, i: usize) -> NodeVelocity {
        NodeVelocity { vx: self.vx[i], vy: self.vy[i], omega: self.omega[i] }
    }

    /// All nodal velocities, base first.
    pub fn velocities(&self) -> Vec<NodeVelocity> {
        (0..=self.elements()).map(|i| self.node_velocity(i)).collect()
    }
}

/// Lumped nodal masses `ρAℓ` and rotational inertias `ρIℓ` (docs/model.md, Discretisation): each element
/// gives half of its share to each of its two nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedMass {
    /// Translational mass of node `i` (index 0 is the clamped base), kg.
    pub translational: Vec<f64>,
    /// Rotational inertia of node `i`, kg·m².
    pub rotational: Vec<f64>,
}

impl LumpedMass {
    /// The masses of `arm` with density `density` (kg/m³).
    pub fn of(arm: &Arm, density: f64) -> Self {
        let n = arm.elements;
        let l = arm.element_length();
        let mut translational = vec![0.0; n + 1];
        let mut rotational = vec![0.0; n + 1];
        for j in 0..n {
            let sec = arm.section(j);
            for i in [j, j + 1] {
                translational[i] += 0.5 * density * sec.area * l;
                rotational[i] += 0.5 * density * sec.inertia * l;
            }
        }
        Self { translational, rotational }
    }

    /// Total mass of the arm (clamped base share included), kg.
    pub fn total(&self) -> f64 {
        self.translational.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lumped_mass_adds_up_to_the_arm_and_halves_the_ends() {
        let arm = Arm::default();
        let m = LumpedMass::of(&arm, arm.density);
        let exact: f64 =
            arm.sections().iter().map(|s| arm.density * s.area * arm.element_length()).sum();
        assert!((m.total() / exact - 1.0).abs() < 1e-14);
        let sec = arm.section(99);
        assert!((m.translational[100] - 0.5 * arm.density * sec.area * 0.002).abs() < 1e-20);
    }

    #[test]
    fn poses_round_trip_and_bad_states_are_refused() {
        let arm = Arm { elements: 4, ..Arm::default() };
        let poses: Vec<Pose> =
            (0..5).map(|i| Pose::new(0.05 * i as f64, 0.001 * i as f64, 0.1 * i as f64)).collect();
        let mut poses = poses;
        poses[0] = Pose::BASE;
        let v = vec![NodeVelocity::default(); 5];
        let s = State::from_poses(&arm, &poses, &v).unwrap();
        for (a, b) in s.poses().iter().zip(&poses) {
            assert!((a.x - b.x).abs() < 1e-16 && a.y == b.y && a.theta == b.theta);
        }
        assert!(matches!(State::from_poses(&arm, &poses[..4], &v), Err(SimError::Shape { .. })));
        let mut moved = poses.clone();
        moved[0].x = 1e-3;
        assert!(State::from_poses(&arm, &moved, &v).is_err());
        moved[0] = Pose::BASE;
        moved[2].y = f64::NAN;
        assert!(State::from_poses(&arm, &moved, &v).is_err());
    }
}
