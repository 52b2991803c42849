//! The spatial arm's dynamic state and its lumped masses and inertias.

use crate::error::SimError;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rod_kinematics::spatial::{SpatialArm, SpatialPose};

/// Nodal positions, director frames and their rates for nodes `0..=N` (base first). Node 0
/// is clamped at [`SpatialPose::BASE`] with zero velocity.
///
/// Positions are kept as the displacement from the rest position `s_i x̂` (`s_i = iℓ`), so
/// the straight rest arm is represented exactly (its strains are exactly `(e3, 0)` and it
/// carries exactly no load), as in the planar state.
///
/// Every quantity is stored by component, one column of [`padded_len`] entries per
/// component, so that the element and node loops read and write eight nodes at once; the
/// entries past node N hold the rest state and are never moved.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialState {
    pub(crate) element_length: f64,
    /// N.
    pub(crate) elements: usize,
    /// `r_i − iℓ x̂`, m (lab components).
    pub(crate) displacement: [Vec<f64>; 3],
    /// The director frames as unit quaternions `(w, x, y, z)`, `d_k = q_i e_k` (as the
    /// statics store them).
    pub(crate) orientation: [Vec<f64>; 4],
    /// `ṙ_i`, m/s (lab components).
    pub(crate) velocity: [Vec<f64>; 3],
    /// `ω_i`, rad/s, material components (`Q̇ = −[ω]× Q`, i.e. `q̇ = ½ q ω`).
    pub(crate) angular_velocity: [Vec<f64>; 3],
}

/// The length of the columns of an arm of `elements` elements: room for the nodes, for the
/// element loop's blocks of eight elements (nodes up to `8⌈N/8⌉`) and for the node loop's
/// blocks of eight nodes from node 1 (up to `8⌈N/8⌉`), plus the loads' shift by one.
#[inline]
pub(crate) fn padded_len(elements: usize) -> usize {
    8 * (elements / 8 + 2)
}

/// The velocity of one node.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpatialVelocity {
    /// `ṙ`, m/s, lab components.
    pub linear: Vector3<f64>,
    /// `ω`, rad/s, material components (`d1, d2, d3`).
    pub angular: Vector3<f64>,
}

impl SpatialState {
    /// The straight, unstretched arm at rest along `+x`.
    pub fn rest(arm: &SpatialArm) -> Self {
        let len = padded_len(arm.elements);
        let base = SpatialPose::BASE.orientation.into_inner();
        let zeros = || vec![0.0; len];
        // Past the tip the identity, which the free rotation at rest leaves exactly.
        let column = |c: f64, identity: f64| {
            (0..len).map(|i| if i <= arm.elements { c } else { identity }).collect()
        };
        Self {
            element_length: arm.element_length(),
            elements: arm.elements,
            displacement: [zeros(), zeros(), zeros()],
            orientation: [
                column(base.w, 1.0),
                column(base.i, 0.0),
                column(base.j, 0.0),
                column(base.k, 0.0),
            ],
            velocity: [zeros(), zeros(), zeros()],
            angular_velocity: [zeros(), zeros(), zeros()],
        }
    }

    /// The arm at `poses` (N + 1, base first, the base at [`SpatialPose::BASE`]) moving
    /// with `velocities` (N + 1, the base's zero). Orientations are renormalised.
    pub fn from_poses(
        arm: &SpatialArm,
        poses: &[SpatialPose],
        velocities: &[SpatialVelocity],
    ) -> Result<Self, SimError> {
        let n = arm.elements + 1;
        for (what, got) in [("poses", poses.len()), ("velocities", velocities.len())] {
            if got != n {
                return Err(SimError::Shape { what, expected: n, got });
            }
        }
        let base = &poses[0];
        let base_angle = base.orientation.angle_to(&SpatialPose::BASE.orientation);
        if base.position != Vector3::zeros()
            || base_angle > 1e-12
            || velocities[0] != SpatialVelocity::default()
        {
            return Err(SimError::Parameter {
                field: "state.base",
                value: format!("{base:?}, {:?}", velocities[0]),
                allowed: "the clamped base: at the origin, d3 = x̂, d2 = ŷ, at rest",
            });
        }
        let finite = poses.iter().all(|p| {
            p.position.iter().all(|v| v.is_finite())
                && p.orientation.coords.iter().all(|v| v.is_finite())
        }) && velocities
            .iter()
            .all(|v| v.linear.iter().chain(v.angular.iter()).all(|x| x.is_finite()));
        if !finite {
            return Err(SimError::Parameter {
                field: "state",
                value: "a NaN or infinite component".into(),
                allowed: "finite poses and velocities",
            });
        }
        let l = arm.element_length();
        let mut state = Self::rest(arm);
        for i in 1..n {
            let d = poses[i].position - Vector3::x() * (i as f64 * l);
            let q = UnitQuaternion::new_normalize(*poses[i].orientation.quaternion());
            state.set_node(i, &d, &q, &velocities[i].linear, &velocities[i].angular);
        }
        Ok(state)
    }

    fn set_node(
        &mut self,
        i: usize,
        d: &Vector3<f64>,
        q: &UnitQuaternion<f64>,
        v: &Vector3<f64>,
        w: &Vector3<f64>,
    ) {
        for k in 0..3 {
            self.displacement[k][i] = d[k];
            self.velocity[k][i] = v[k];
            self.angular_velocity[k][i] = w[k];
        }
        let q = q.quaternion();
        for (k, c) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
            self.orientation[k][i] = c;
        }
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.elements
    }

    /// `r_i − iℓ x̂` of node `i`, m.
    #[inline]
    pub(crate) fn displacement_of(&self, i: usize) -> Vector3<f64> {
        let d = &self.displacement;
        Vector3::new(d[0][i], d[1][i], d[2][i])
    }

    /// The orientation of node `i`.
    #[inline]
    pub(crate) fn orientation_of(&self, i: usize) -> UnitQuaternion<f64> {
        let q = &self.orientation;
        UnitQuaternion::new_unchecked(Quaternion::new(q[0][i], q[1][i], q[2][i], q[3][i]))
    }

    /// `ṙ_i`, m/s.
    #[inline]
    pub(crate) fn velocity_of(&self, i: usize) -> Vector3<f64> {
        let v = &self.velocity;
        Vector3::new(v[0][i], v[1][i], v[2][i])
    }

    /// `ω_i`, rad/s.
    #[inline]
    pub(crate) fn angular_velocity_of(&self, i: usize) -> Vector3<f64> {
        let w = &self.angular_velocity;
        Vector3::new(w[0][i], w[1][i], w[2][i])
    }

    /// The position of node `i`, m.
    #[inline]
    pub(crate) fn position(&self, i: usize) -> Vector3<f64> {
        self.displacement_of(i) + Vector3::x() * (i as f64 * self.element_length)
    }

    /// The pose of node `i` (0 = base, N = tip); `None` beyond the tip.
    pub fn pose(&self, i: usize) -> Option<SpatialPose> {
        (i <= self.elements()).then(|| self.node_pose(i))
    }

    pub(crate) fn node_pose(&self, i: usize) -> SpatialPose {
        SpatialPose { position: self.position(i), orientation: self.orientation_of(i) }
    }

    /// The tip pose.
    pub fn tip(&self) -> SpatialPose {
        self.node_pose(self.elements())
    }

    /// All nodal poses, base first.
    pub fn poses(&self) -> Vec<SpatialPose> {
        (0..=self.elements()).map(|i| self.node_pose(i)).collect()
    }

    /// The velocity of node `i`; `None` beyond the tip.
    pub fn velocity(&self, i: usize) -> Option<SpatialVelocity> {
        (i <= self.elements()).then(|| SpatialVelocity {
            linear: self.velocity_of(i),
            angular: self.angular_velocity_of(i),
        })
    }

    /// All nodal velocities, base first.
    pub fn velocities(&self) -> Vec<SpatialVelocity> {
        (0..=self.elements()).filter_map(|i| self.velocity(i)).collect()
    }
}

/// Lumped nodal masses `ρAℓ` and rotational inertias `ρℓ diag(I, I, 2I)` (docs/model.md,
/// "Dynamics in 3D"): each element gives half of its share to each of its two nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialMass {
    /// Translational mass of node `i` (index 0 is the clamped base), kg.
    pub translational: Vec<f64>,
    /// Bending inertia (about `d1` and `d2`) of node `i`, kg·m².
    pub bending: Vec<f64>,
    /// Twist inertia (about `d3`) of node `i`, kg·m².
    pub twist: Vec<f64>,
}

impl SpatialMass {
    /// The masses of `arm` (its density).
    pub fn of(arm: &SpatialArm) -> Self {
        let n = arm.elements;
        let l = arm.element_length();
        let rho = arm.density;
        let mut mass = Self {
            translational: vec![0.0; n + 1],
            bending: vec![0.0; n + 1],
            twist: vec![0.0; n + 1],
        };
        for sec in arm.sections() {
            let j = ((sec.s / l) - 0.5).round() as usize;
            for i in [j, j + 1] {
                mass.translational[i] += 0.5 * rho * sec.area * l;
                mass.bending[i] += 0.5 * rho * sec.inertia * l;
                mass.twist[i] += 0.5 * rho * sec.polar * l;
            }
        }
        mass
    }

    /// Total mass of the arm (the clamped base's share included), kg.
    pub fn total(&self) -> f64 {
        self.translational.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lumped_masses_add_up_to_the_arm_and_halve_the_ends() {
        let arm = SpatialArm::coomm();
        let m = SpatialMass::of(&arm);
        let l = arm.element_length();
        let exact: f64 = arm.sections().iter().map(|s| arm.density * s.area * l).sum();
        assert!((m.total() / exact - 1.0).abs() < 1e-14);
        let tip = arm.section(99);
        assert!((m.translational[100] - 0.5 * arm.density * tip.area * l).abs() < 1e-20);
        assert!((m.twist[100] - 2.0 * m.bending[100]).abs() < 1e-30);
    }

    #[test]
    fn poses_round_trip_and_bad_states_are_refused() {
        let arm = SpatialArm { elements: 4, ..SpatialArm::coomm() };
        let rest = SpatialState::rest(&arm);
        let mut poses = rest.poses();
        poses[2].position.y = 1e-3;
        let v = vec![SpatialVelocity::default(); 5];
        let s = SpatialState::from_poses(&arm, &poses, &v).unwrap();
        assert!((s.pose(2).unwrap().position - poses[2].position).norm() < 1e-18);
        assert!(matches!(
            SpatialState::from_poses(&arm, &poses[..4], &v),
            Err(SimError::Shape { .. })
        ));
        let mut moved = poses.clone();
        moved[0].position.z = 1e-3;
        assert!(SpatialState::from_poses(&arm, &moved, &v).is_err());
        moved[0] = SpatialPose::BASE;
        moved[3].position.x = f64::NAN;
        assert!(SpatialState::from_poses(&arm, &moved, &v).is_err());
    }
}
