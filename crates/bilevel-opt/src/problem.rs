//! The discrete upper-level problem: activations → statics → cost, gradient and
//! Gauss–Newton model.

use crate::adjoint::{midpoint_trig, node_rows_into, strain_gradient_with, to_activations};
use crate::task::{CurvatureRow, Task, TaskError};
use muscle_energy::{Activations, StoredEnergy};
use nalgebra::Vector3;
use rod_kinematics::Arm;
use statics_solver::{Equilibrium, Sensitivity, StaticsError, solve, solve_reusing};
use std::sync::Arc;

/// The cost `J(α)` and its parts, all in m (the unit of `½ ∫ α² ds`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cost {
    /// `J = activation + task`, m.
    pub total: f64,
    /// `½ Σ_j ℓ Σ_m α_mj²`, m.
    pub activation: f64,
    /// The task's cost `T(q)`, m.
    pub task: f64,
}

/// `min J(α)` over `0 ≤ α ≤ 1` for one arm and one task (eq. (14), discretised).
#[derive(Debug)]
pub struct Problem {
    /// Shared with the problems of [`Problem::relaxations`] (tens of kB at N = 100, which
    /// a copy per relaxation would allocate and write on every optimisation).
    energy: Arc<StoredEnergy>,
    task: Box<dyn Task>,
}

/// Everything known about `J` at one point.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Where: the activations `α`.
    pub activations: Activations,
    /// `J(α)` and its parts, m.
    pub cost: Cost,
    /// `∂J/∂α_mj`, element-major like [`Activations::as_slice`], m per unit activation.
    pub gradient: Vec<f64>,
    /// The arm's static equilibrium for `α`.
    pub equilibrium: Equilibrium,
    /// `∂w_j/∂α_j` at the equilibrium.
    pub sensitivity: Sensitivity,
    /// `∂T/∂q_i` for every node (N + 1).
    pub node_gradients: Vec<Vector3<f64>>,
    /// `∂T/∂w_j` for every element (N): the adjoint sweep's output.
    pub strain_gradient: Vec<Vector3<f64>>,
    /// `(sin θ̄_j, cos θ̄_j)` of every element's midpoint angle `θ̄_j = θ_j + ℓ κ_j / 2`
    /// at the equilibrium (the adjoint sweep, the Hessian and the curvature rows use them).
    pub midpoint_trig: Vec<(f64, f64)>,
}

impl Problem {
    /// The problem of driving the arm of `energy` to do `task`; fails if the task does
    /// not fit the arm (e.g. a NaN target, or a target at the base).
    pub fn new(energy: StoredEnergy, task: impl Task + 'static) -> Result<Self, TaskError> {
        Self::boxed(energy, Box::new(task))
    }

    /// The problems of the task's [`Task::relaxations`], on the same arm, easiest first.
    pub fn relaxations(&self) -> Vec<Problem> {
        self.task
            .relaxations()
            .into_iter()
            .filter_map(|t| Problem::shared(self.energy.clone(), t).ok())
            .collect()
    }

    /// This problem on the same arm meshed with `elements` elements, if its task has a
    /// version for another mesh ([`Task::remeshed`]) and the mesh is valid.
    pub fn remeshed(&self, elements: usize) -> Option<Problem> {
        let task = self.task.remeshed()?;
        Problem::boxed(self.energy.remeshed(elements).ok()?, task).ok()
    }

    /// [`Problem::new`] with a boxed task.
    pub fn boxed(energy: StoredEnergy, task: Box<dyn Task>) -> Result<Self, TaskError> {
        Self::shared(Arc::new(energy), task)
    }

    fn shared(energy: Arc<StoredEnergy>, task: Box<dyn Task>) -> Result<Self, TaskError> {
        task.validate(energy.arm())?;
        Ok(Self { energy, task })
    }

    /// The arm's stored energy.
    pub fn energy(&self) -> &StoredEnergy {
        &self.energy
    }

    /// The arm.
    pub fn arm(&self) -> &Arm {
        self.energy.arm()
    }

    /// The task.
    pub fn task(&self) -> &dyn Task {
        self.task.as_ref()
    }

    /// Number of muscles M.
    pub fn muscles(&self) -> usize {
        self.energy.muscle_count()
    }

    /// Number of unknowns `M · N`.
    pub fn variables(&self) -> usize {
        self.muscles() * self.energy.elements()
    }

    /// `J(α)` with the equilibrium it comes from.
    pub fn cost(&self, activations: &Activations) -> Result<(Cost, Equilibrium), StaticsError> {
        self.cost_near(activations, None)
    }

    fn cost_near(
        &self,
        activations: &Activations,
        near: Option<&Evaluation>,
    ) -> Result<(Cost, Equilibrium), StaticsError> {
        let eq = match near {
            Some(e) => solve_reusing(&self.energy, activations, &e.activations, &e.equilibrium)?,
            None => solve(&self.energy, activations)?,
        };
        let l = self.arm().element_length();
        let activation = 0.5 * l * activations.as_slice().iter().map(|a| a * a).sum::<f64>();
        let task = self.task.cost(self.arm(), &eq.poses);
        Ok((Cost { total: activation + task, activation, task }, eq))
    }

    /// `J(α)` and its exact gradient by the adjoint sweep.
    pub fn evaluate(&self, activations: &Activations) -> Result<Evaluation, StaticsError> {
        self.evaluate_near(activations, None)
    }

    /// [`Problem::evaluate`], re-solving the statics only in the elements whose
    /// activations differ from those of `near` (the same result; see
    /// [`statics_solver::solve_reusing`]).
    pub fn evaluate_near(
        &self,
        activations: &Activations,
        near: Option<&Evaluation>,
    ) -> Result<Evaluation, StaticsError> {
        let (cost, equilibrium) = self.cost_near(activations, near)?;
        let sensitivity = equilibrium.sensitivity(&self.energy);
        Ok(self.evaluation(activations.clone(), cost, equilibrium, sensitivity))
    }

    /// This problem's evaluation at the point of `other`, an evaluation of a problem on
    /// the same arm (one of [`Problem::relaxations`]): its equilibrium and sensitivity are
    /// taken over (they depend on the arm and the activations only), the task's part is
    /// computed anew. The same result as [`Problem::evaluate`] there, without the
    /// statics solve.
    pub(crate) fn reevaluate(&self, other: Evaluation) -> Evaluation {
        let task = self.task.cost(self.arm(), &other.equilibrium.poses);
        let activation = other.cost.activation;
        let cost = Cost { total: activation + task, activation, task };
        self.evaluation(other.activations, cost, other.equilibrium, other.sensitivity)
    }

    /// The gradient (adjoint sweep) and the rest of an evaluation at `activations`, whose
    /// cost is `cost`, equilibrium `equilibrium` and sensitivity `sensitivity`.
    fn evaluation(
        &self,
        activations: Activations,
        cost: Cost,
        equilibrium: Equilibrium,
        sensitivity: Sensitivity,
    ) -> Evaluation {
        let mut node_gradients = vec![Vector3::zeros(); equilibrium.poses.len()];
        self.task.add_gradient(self.arm(), &equilibrium.poses, &mut node_gradients);
        let l = self.arm().element_length();
        let midpoint_trig = midpoint_trig(l, &equilibrium);
        let strain_gradient =
            strain_gradient_with(l, &equilibrium, &midpoint_trig, &node_gradients);
        let mut gradient = to_activations(&sensitivity, &strain_gradient);
        for (g, a) in gradient.iter_mut().zip(activations.as_slice()) {
            *g += l * a;
        }
        Evaluation {
            activations,
            cost,
            gradient,
            equilibrium,
            sensitivity,
            node_gradients,
            strain_gradient,
            midpoint_trig,
        }
    }

    /// The Gauss–Newton Jacobian of the task at `eval`: one row (length `M · N`,
    /// element-major) per [`CurvatureRow`] of the task, so that the model Hessian of `J`
    /// is `ℓ I + Gᵀ G`. Returned row-major with its row count.
    pub fn curvature_jacobian(&self, eval: &Evaluation) -> (usize, Vec<f64>) {
        let (rows, _) = self.curvature_rows(eval);
        (rows.len() / self.variables().max(1), rows)
    }

    /// The rows of [`Problem::curvature_jacobian`] (row-major) and, per row, the length
    /// of its leading part that can be non-zero: the row of node `i` depends on the
    /// strains of the elements before it only, so its entries from `M · i` on are zero.
    pub(crate) fn curvature_rows(&self, eval: &Evaluation) -> (Vec<f64>, Vec<usize>) {
        let trig = &eval.midpoint_trig;
        let mut rows: Vec<CurvatureRow> = Vec::new();
        self.task.add_curvature(self.arm(), &eval.equilibrium.poses, &mut rows);
        let l = self.arm().element_length();
        let mut out = Vec::with_capacity(rows.len() * self.variables());
        let (eq, sens) = (&eval.equilibrium, &eval.sensitivity);
        node_rows_into(l, eq, sens, trig, rows.iter().map(|r| (r.node, r.direction)), &mut out);
        let extents =
            rows.iter().map(|r| (self.muscles() * r.node).min(self.variables())).collect();
        (out, extents)
    }
}
