//! What the 3D arm is asked to do: a task cost over the nodal poses, a value of
//! [`SpatialTask`].
//!
//! `T(q_0, …, q_N) = Σ_i T_i(r_i, Q_i)` (m, the unit of `½ ∫ α² ds`) is a sum of node
//! terms. A node's pose varies by `δr_i` and the lab-frame turn `δθ_i` of its directors
//! (`Q_i ← Q_i (I − [δθ_i]×)`, i.e. `δd_k = δθ_i × d_k`). A task supplies `T`, its
//! gradient `(∂T/∂r_i, ∂T/∂θ_i)` per node (pulled back to the activations by the costate
//! sweep, [`super::adjoint`]), each node's curvature block (the exact tangent-linear of
//! its gradient, for `H_ww` in [`super::hessian`]) and positive semidefinite Gauss–Newton
//! rows (for the Newton solves' preconditioner).

use crate::task::TaskError;
use nalgebra::{Matrix6, Vector3, Vector6};
use rod_kinematics::spatial::{SpatialArm, SpatialPose};
use std::fmt::Debug;

/// The gradient of a cost at one node: `∂T/∂r_i` (m of J per m) and `∂T/∂θ_i` for the
/// lab-frame turn `δθ` of the node's directors (m of J per rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeGradient {
    /// `∂T/∂r_i`.
    pub position: Vector3<f64>,
    /// `∂T/∂θ_i`.
    pub rotation: Vector3<f64>,
}

impl NodeGradient {
    /// `(∂T/∂r, ∂T/∂θ)` as one 6-vector.
    pub fn to_vector(&self) -> Vector6<f64> {
        let (r, t) = (self.position, self.rotation);
        Vector6::new(r.x, r.y, r.z, t.x, t.y, t.z)
    }

    /// The gradient of the 6-vector `(∂T/∂r, ∂T/∂θ)`.
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            position: v.fixed_rows::<3>(0).into_owned(),
            rotation: v.fixed_rows::<3>(3).into_owned(),
        }
    }
}

/// One node's curvature: how its gradient `(∂T/∂r_i, ∂T/∂θ_i)` moves when the node's pose
/// varies by `(δr_i, δθ_i)` (units of [`NodeGradient`] per m or rad). Not symmetric in
/// general: the rotation part is the derivative of `∂T/∂θ` along a turn, not a Hessian
/// in coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeCurvature {
    /// Node index `i` (0 = base, N = tip).
    pub node: usize,
    /// `∂(∂T/∂q_i)/∂q_i`, acting on `(δr_i, δθ_i)`.
    pub matrix: Matrix6<f64>,
}

/// One row `c` of a task's Gauss–Newton model at node `node`: the task's positive
/// semidefinite second-order model is `½ Σ_rows (c · (δr_node, δθ_node))²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialCurvatureRow {
    /// Node index `i`.
    pub node: usize,
    /// `c`, acting on `(δr_i, δθ_i)` (√m per m and per rad).
    pub direction: Vector6<f64>,
}

/// A 3D task: a cost `T = Σ_i T_i(q_i)` of the nodal poses (m).
pub trait SpatialTask: Clone + Debug + Send + Sync {
    /// Checks the task against the arm it will drive.
    fn validate(&self, arm: &SpatialArm) -> Result<(), TaskError>;

    /// `T`, m, for the `N + 1` nodal poses `poses` (base first).
    fn cost(&self, arm: &SpatialArm, poses: &[SpatialPose]) -> f64;

    /// Adds `∂T/∂q_i` to `gradient[i]` for every node (N + 1 entries).
    fn add_gradient(&self, arm: &SpatialArm, poses: &[SpatialPose], gradient: &mut [NodeGradient]);

    /// Appends the curvature block of every node whose term is curved at `poses`.
    fn add_curvature(
        &self,
        arm: &SpatialArm,
        poses: &[SpatialPose],
        blocks: &mut Vec<NodeCurvature>,
    );

    /// Appends the rows of a positive semidefinite model of the task's curvature (see
    /// [`SpatialCurvatureRow`]), its stiff directions, for the preconditioner.
    fn add_rows(
        &self,
        arm: &SpatialArm,
        poses: &[SpatialPose],
        rows: &mut Vec<SpatialCurvatureRow>,
    );

    /// Easier versions of this task, easiest first, that the Newton method solves in turn
    /// before the task itself, each warm-starting the next (continuation). Default: none.
    fn relaxations(&self) -> Vec<Self> {
        Vec::new()
    }

    /// The KKT residual (dimensionless) to which each of [`Self::relaxations`] is solved
    /// before the next. Default 1e-3.
    fn relaxation_tolerance(&self) -> f64 {
        1e-3
    }
}
