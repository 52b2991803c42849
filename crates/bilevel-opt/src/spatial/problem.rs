//! The discrete 3D problem: activations → 3D statics → cost and exact gradient.

use super::adjoint::strain_gradient;
use super::reach::SpatialReach;
use super::task::{NodeGradient, SpatialTask};
use crate::problem::Cost;
use crate::task::TaskError;
use muscle_energy::Activations;
use muscle_energy::spatial::SpatialEnergy;
use nalgebra::Vector6;
use statics_solver::spatial::{
    SpatialEquilibrium, SpatialSensitivity, SpatialStaticsError, solve_spatial,
};

/// `min J(α) = ½ Σ_j ℓ Σ_g α_gj² + T(q_0, …, q_N)` over `0 ≤ α ≤ 1`, with the groups not
/// in the problem's free set held at 0; the task `T` is a [`SpatialTask`] (the reach by
/// default).
#[derive(Clone, Debug)]
pub struct SpatialProblem<T = SpatialReach> {
    energy: SpatialEnergy,
    task: T,
    /// Per group: whether its activations are unknowns (else fixed at 0).
    free_groups: Vec<bool>,
}

/// Why a 3D problem could not be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpatialProblemError {
    /// The task does not fit the arm.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// A group name not on the arm.
    #[error("muscle group `{name}` is not on this arm; allowed: {allowed}")]
    UnknownGroup {
        /// The name given.
        name: String,
        /// The arm's group names.
        allowed: String,
    },
}

/// Everything known about `J` at one point.
#[derive(Clone, Debug)]
pub struct SpatialEvaluation {
    /// Where: the activations `α`.
    pub activations: Activations,
    /// `J(α)` and its parts, m.
    pub cost: Cost,
    /// `∂J/∂α_gj`, element-major like [`Activations::as_slice`], m per unit activation.
    pub gradient: Vec<f64>,
    /// The arm's static equilibrium for `α`.
    pub equilibrium: SpatialEquilibrium,
    /// `∂w_j/∂α_j` at the equilibrium.
    pub sensitivity: SpatialSensitivity,
    /// `∂T/∂w_j` for every element: the costate sweep's output.
    pub strain_gradient: Vec<Vector6<f64>>,
}

impl<T: SpatialTask> SpatialProblem<T> {
    /// The problem of driving the arm of `energy` to do `task`, every group free.
    pub fn new(energy: SpatialEnergy, task: T) -> Result<Self, SpatialProblemError> {
        task.validate(energy.arm())?;
        let free_groups = vec![true; energy.group_count()];
        Ok(Self { energy, task, free_groups })
    }

    /// This problem with only the groups called `names` free, the others held at 0.
    pub fn with_free_groups(mut self, names: &[&str]) -> Result<Self, SpatialProblemError> {
        let mut free = vec![false; self.energy.group_count()];
        for name in names {
            let g =
                self.energy.group_index(name).ok_or_else(|| SpatialProblemError::UnknownGroup {
                    name: name.to_string(),
                    allowed: self
                        .energy
                        .groups()
                        .iter()
                        .map(|g| g.name)
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            free[g] = true;
        }
        self.free_groups = free;
        Ok(self)
    }

    /// The same problem with the task `task` (a continuation stage).
    pub(crate) fn with_task(&self, task: T) -> Self {
        Self { energy: self.energy.clone(), task, free_groups: self.free_groups.clone() }
    }

    /// The arm's stored energy.
    pub fn energy(&self) -> &SpatialEnergy {
        &self.energy
    }

    /// The task.
    pub fn task(&self) -> &T {
        &self.task
    }

    /// Number of groups G.
    pub fn groups(&self) -> usize {
        self.energy.group_count()
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.energy.elements()
    }

    /// Element length `ℓ`, m.
    pub fn element_length(&self) -> f64 {
        self.energy.arm().element_length()
    }

    /// Number of activation values `G · N` (fixed groups included).
    pub fn variables(&self) -> usize {
        self.groups() * self.elements()
    }

    /// The upper bound of each activation (element-major): 1 for a free group, 0 for a
    /// fixed one.
    pub fn upper_bounds(&self) -> Vec<f64> {
        let row: Vec<f64> = self.free_groups.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect();
        row.repeat(self.elements())
    }

    /// `J(α)` with the equilibrium it comes from.
    pub fn cost(
        &self,
        activations: &Activations,
    ) -> Result<(Cost, SpatialEquilibrium), SpatialStaticsError> {
        let eq = solve_spatial(&self.energy, activations)?;
        let cost = self.cost_at(activations, &eq);
        Ok((cost, eq))
    }

    fn cost_at(&self, activations: &Activations, eq: &SpatialEquilibrium) -> Cost {
        let l = self.element_length();
        let activation = 0.5 * l * activations.as_slice().iter().map(|a| a * a).sum::<f64>();
        let task = self.task.cost(self.energy.arm(), &eq.poses);
        Cost { total: activation + task, activation, task }
    }

    /// `J(α)` and its exact gradient by the costate sweep.
    pub fn evaluate(
        &self,
        activations: &Activations,
    ) -> Result<SpatialEvaluation, SpatialStaticsError> {
        let (cost, equilibrium) = self.cost(activations)?;
        let sensitivity = equilibrium.sensitivity(&self.energy);
        Ok(self.evaluation(activations.clone(), cost, equilibrium, sensitivity))
    }

    /// This problem's evaluation at the point of `other`, an evaluation of a problem on
    /// the same arm with another task weight: the statics are taken over.
    pub(crate) fn reevaluate(&self, other: SpatialEvaluation) -> SpatialEvaluation {
        let cost = self.cost_at(&other.activations, &other.equilibrium);
        self.evaluation(other.activations, cost, other.equilibrium, other.sensitivity)
    }

    fn evaluation(
        &self,
        activations: Activations,
        cost: Cost,
        equilibrium: SpatialEquilibrium,
        sensitivity: SpatialSensitivity,
    ) -> SpatialEvaluation {
        let l = self.element_length();
        let mut nodes = vec![NodeGradient::default(); equilibrium.poses.len()];
        self.task.add_gradient(self.energy.arm(), &equilibrium.poses, &mut nodes);
        let strain_gradient = strain_gradient(l, &equilibrium.strains, &equilibrium.poses, &nodes);
        let gradient = to_activations(self.groups(), &sensitivity, &strain_gradient, |j, g| {
            l * activations.get(g, j)
        });
        SpatialEvaluation { activations, cost, gradient, equilibrium, sensitivity, strain_gradient }
    }
}

/// `base(j, g) + (∂w_j/∂α_gj) · y_j` for every element `j` and group `g`, element-major.
pub(crate) fn to_activations(
    groups: usize,
    sensitivity: &SpatialSensitivity,
    y: &[Vector6<f64>],
    base: impl Fn(usize, usize) -> f64,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(groups * y.len());
    for (j, yj) in y.iter().enumerate() {
        for g in 0..groups {
            out.push(base(j, g) + sensitivity.get(j, g).dot(yj));
        }
    }
    out
}
