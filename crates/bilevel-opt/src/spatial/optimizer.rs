//! The 3D optimisers' shared frame: the bounds, the KKT residual, the solution and its
//! report, and the entry point that picks the method.
//!
//! The options ([`OptimizerOptions`]), methods ([`Method`]) and report ([`Report`]) are
//! the planar ones: the same meaning, the same defaults.

use super::problem::{SpatialEvaluation, SpatialProblem};
use super::task::SpatialTask;
use super::{forward_backward, newton};
use crate::optimizer::{Method, OptimizerOptions, Report};
use crate::problem::Cost;
use muscle_energy::Activations;
use statics_solver::spatial::{SpatialEquilibrium, SpatialStaticsError};

/// Why no 3D solution was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpatialOptimizeError {
    /// The statics failed at an accepted iterate (a failing trial step is only rejected).
    #[error("3D statics failed during optimisation: {0}")]
    Statics(#[from] SpatialStaticsError),
    /// The options are out of range.
    #[error("optimizer option `{name}` = {value}: {allowed}")]
    Options {
        /// The option's name.
        name: &'static str,
        /// The value given, printed.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The starting activations do not fit the arm, or leave the bounds.
    #[error("start activations: {0}")]
    Start(String),
    /// [`OptimizerOptions::cancel`] was raised.
    #[error("the optimisation was cancelled")]
    Cancelled,
}

/// The optimal activations of a 3D problem and how they were found.
#[derive(Clone, Debug)]
pub struct SpatialSolution {
    /// The activations `α` (groups × elements).
    pub activations: Activations,
    /// `J(α)` and its parts, m.
    pub cost: Cost,
    /// `∂J/∂α` at the solution (element-major, m).
    pub gradient: Vec<f64>,
    /// The static equilibrium the activations produce.
    pub equilibrium: SpatialEquilibrium,
    /// Iterations, evaluations, residual, time.
    pub report: Report,
}

/// The KKT residual `‖Π_[0,u](α − g/ℓ) − α‖∞` of `activations` with per-element gradient
/// `gradient` (m), upper bounds `upper` and element length `element_length` (m): the
/// planar rule, with the fixed groups' bound 0.
pub fn spatial_kkt_residual(
    activations: &[f64],
    gradient: &[f64],
    upper: &[f64],
    element_length: f64,
) -> f64 {
    activations
        .iter()
        .zip(gradient)
        .zip(upper)
        .map(|((&a, &g), &u)| ((a - g / element_length).clamp(0.0, u) - a).abs())
        .fold(0.0, f64::max)
}

/// The solution at `eval` after `iterations` steps and `evaluations` statics solves.
pub(super) fn solution<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    eval: SpatialEvaluation,
    method: Method,
    iterations: usize,
    evaluations: usize,
    tolerance: f64,
) -> SpatialSolution {
    let residual = spatial_kkt_residual(
        eval.activations.as_slice(),
        &eval.gradient,
        &problem.upper_bounds(),
        problem.element_length(),
    );
    SpatialSolution {
        report: Report {
            method,
            iterations,
            evaluations,
            converged: residual <= tolerance,
            kkt_residual: residual,
            seconds: 0.0,
            starts: 1,
        },
        activations: eval.activations,
        cost: eval.cost,
        gradient: eval.gradient,
        equilibrium: eval.equilibrium,
    }
}

/// Minimises `J` from `α = 0`.
pub fn optimize_spatial<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    options: &OptimizerOptions,
) -> Result<SpatialSolution, SpatialOptimizeError> {
    optimize_spatial_from(
        problem,
        options,
        &Activations::zeros(problem.groups(), problem.elements()),
    )
}

/// Minimises `J` from the activations `start` (within the problem's bounds).
pub fn optimize_spatial_from<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<SpatialSolution, SpatialOptimizeError> {
    let bad = |name, value: f64, allowed| SpatialOptimizeError::Options {
        name,
        value: value.to_string(),
        allowed,
    };
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return Err(bad("tolerance", options.tolerance, "a finite number > 0"));
    }
    if options.method == Method::ForwardBackward
        && !(options.step.is_finite() && options.step > 0.0)
    {
        return Err(bad("step", options.step, "a finite number > 0"));
    }
    if start.muscles() != problem.groups() || start.elements() != problem.elements() {
        return Err(SpatialOptimizeError::Start(format!(
            "{} groups × {} elements; the problem has {} × {}",
            start.muscles(),
            start.elements(),
            problem.groups(),
            problem.elements()
        )));
    }
    let upper = problem.upper_bounds();
    if let Some(i) = start.as_slice().iter().zip(&upper).position(|(a, u)| a > u) {
        let (j, g) = (i / problem.groups(), i % problem.groups());
        return Err(SpatialOptimizeError::Start(format!(
            "group `{}` element {j} is {}; that group is held at 0",
            problem.energy().groups()[g].name,
            start.as_slice()[i]
        )));
    }
    let clock = std::time::Instant::now();
    let mut sol = match options.method {
        Method::ProjectedNewton => newton::run(problem, options, start)?,
        Method::ForwardBackward => forward_backward::run(problem, options, start)?,
    };
    sol.report.seconds = clock.elapsed().as_secs_f64();
    Ok(sol)
}
