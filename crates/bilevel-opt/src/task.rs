//! What the arm is asked to do: a task cost on the nodal poses, as a value of [`Task`].
//!
//! The upper-level cost (eq. (14)) is `J(α) = ½ Σ_j ℓ Σ_m α_mj² + T(q_0, …, q_N)`; a
//! task supplies `T`, its gradient `∂T/∂q_i` (which the adjoint sweep pulls back to the
//! activations) and a positive semidefinite Gauss–Newton model of its curvature in pose
//! space. Several tasks add up with [`TaskSum`], so a second obstacle or a via point is
//! a new type, not an edit.

use nalgebra::{Matrix3, Vector3};
use rod_kinematics::{Arm, Pose};
use std::fmt::Debug;

/// One row `c` of a task's Gauss–Newton curvature at node `node`: the task's second-order
/// model in pose space is `½ Σ_rows (c · δq_node)²` (c in √m per unit of `q`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvatureRow {
    /// Node index `i` (0 = base, N = tip).
    pub node: usize,
    /// The row `c` acting on `δq_i = (δx, δy, δθ)`.
    pub direction: Vector3<f64>,
}

/// A task parameter outside what the model allows.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// A parameter is NaN or infinite.
    #[error("task parameter `{name}` = {value}: allowed a finite number")]
    NotFinite {
        /// The parameter's name, as in the scenario file.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A weight or radius is negative (or zero where it must be positive).
    #[error("task parameter `{name}` = {value}: {allowed}")]
    OutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The object is not a disc (a centre not finite, a radius not > 0).
    #[error("object: {0}")]
    Shape(#[from] rod_kinematics::ShapeError),
    /// The reach target lies inside the clamped base cross-section.
    #[error(
        "target ({x}, {y}) m lies at the arm's base (within the base radius {base_radius} m of the clamped base at the origin); a reach target must lie away from the base"
    )]
    TargetAtBase {
        /// Target x, m.
        x: f64,
        /// Target y, m.
        y: f64,
        /// The arm's base radius, m.
        base_radius: f64,
    },
    /// The obstacle overlaps the clamped base, so no configuration is feasible.
    #[error(
        "object at ({x}, {y}) m with radius {radius} m overlaps the clamped base (base radius {base_radius} m)"
    )]
    ObjectAtBase {
        /// Centre x, m.
        x: f64,
        /// Centre y, m.
        y: f64,
        /// Object radius, m.
        radius: f64,
        /// The arm's base radius, m.
        base_radius: f64,
    },
}

/// A task: the cost `T(q_0, …, q_N)` (in m, the unit of `½ ∫ α² ds`) of the nodal poses.
pub trait Task: Send + Sync + Debug {
    /// Short name (`"reach"`, `"grasp"`, ...).
    fn name(&self) -> &str;

    /// Checks the task against the arm it will drive.
    fn validate(&self, arm: &Arm) -> Result<(), TaskError>;

    /// `T(q)`, m, for the `N + 1` nodal poses `poses` (base first).
    fn cost(&self, arm: &Arm, poses: &[Pose]) -> f64;

    /// Adds `∂T/∂q_i` to `gradient[i]` for every node (N + 1 entries).
    fn add_gradient(&self, arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]);

    /// Appends the rows of a positive semidefinite model of `∂²T/∂q²` (see
    /// [`CurvatureRow`]) at `poses`. An empty model is allowed (the optimiser then relies
    /// on the activation term's curvature alone).
    fn add_curvature(&self, arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>);

    /// Adds the task's pose-space Hessian `∂²T/∂q_i²` (3 × 3 in `(x, y, θ)`) to
    /// `hessians[i]` for every node (N + 1 entries; tasks are sums of node terms). It may
    /// be indefinite; the optimiser's Riccati solves use it where the task has many
    /// curvature rows. Default: the model of [`Task::add_curvature`], `Σ c cᵀ`.
    fn add_pose_hessian(&self, arm: &Arm, poses: &[Pose], hessians: &mut [Matrix3<f64>]) {
        let mut rows = Vec::new();
        self.add_curvature(arm, poses, &mut rows);
        for r in rows {
            hessians[r.node] += r.direction * r.direction.transpose();
        }
    }

    /// Easier versions of this task, easiest first, that the default optimiser solves in
    /// turn before the task itself, each warm-starting the next (continuation): e.g. a
    /// smaller tip weight, a softer obstacle. Default: none.
    fn relaxations(&self) -> Vec<Box<dyn Task>> {
        Vec::new()
    }

    /// The KKT residual (dimensionless, see [`crate::kkt_residual`]) to which the default
    /// optimiser solves this task when it is one of another's [`Task::relaxations`],
    /// before moving to the next. Default 1e-3.
    fn relaxation_tolerance(&self) -> f64 {
        1e-3
    }

    /// This task for the same arm on another mesh, when its cost is a function of the
    /// centreline alone (not of the nodes): the default optimiser then takes its starting
    /// point from the task solved on a coarse mesh ([`crate::optimize`]). Default: none
    /// (start from `α = 0`).
    fn remeshed(&self) -> Option<Box<dyn Task>> {
        None
    }
}

/// The sum of several tasks (e.g. a reach plus obstacles).
#[derive(Debug, Default)]
pub struct TaskSum {
    /// The terms, each with its own weights.
    pub terms: Vec<Box<dyn Task>>,
}

impl Task for TaskSum {
    fn name(&self) -> &str {
        "sum"
    }

    fn validate(&self, arm: &Arm) -> Result<(), TaskError> {
        self.terms.iter().try_for_each(|t| t.validate(arm))
    }

    fn cost(&self, arm: &Arm, poses: &[Pose]) -> f64 {
        self.terms.iter().map(|t| t.cost(arm, poses)).sum()
    }

    fn add_gradient(&self, arm: &Arm, poses: &[Pose], gradient: &mut [Vector3<f64>]) {
        for t in &self.terms {
            t.add_gradient(arm, poses, gradient);
        }
    }

    fn add_curvature(&self, arm: &Arm, poses: &[Pose], rows: &mut Vec<CurvatureRow>) {
        for t in &self.terms {
            t.add_curvature(arm, poses, rows);
        }
    }

    fn add_pose_hessian(&self, arm: &Arm, poses: &[Pose], hessians: &mut [Matrix3<f64>]) {
        for t in &self.terms {
            t.add_pose_hessian(arm, poses, hessians);
        }
    }
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, TaskError> {
    if value.is_finite() { Ok(value) } else { Err(TaskError::NotFinite { name, value }) }
}

pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, TaskError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(TaskError::OutOfRange { name, value, allowed: "a number ≥ 0" })
    }
}
