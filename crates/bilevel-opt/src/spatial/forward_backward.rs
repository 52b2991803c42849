//! The paper's Algorithm 1 in 3D: solve the statics, sweep the kinematics forward and the
//! costate backward, step `α ← Π_[0,u](α − η ∇_L J)`; a raised
//! [`crate::OptimizerOptions::cancel`] stops it before the next iteration.

use super::optimizer::{SpatialOptimizeError, SpatialSolution, solution, spatial_kkt_residual};
use super::problem::SpatialProblem;
use super::task::SpatialTask;
use crate::optimizer::{Method, OptimizerOptions};
use muscle_energy::Activations;

pub(super) fn run<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<SpatialSolution, SpatialOptimizeError> {
    let l = problem.element_length();
    let upper = problem.upper_bounds();
    let mut eval = problem.evaluate(start)?;
    let mut iterations = 0;
    let kkt = |a: &[f64], g: &[f64]| spatial_kkt_residual(a, g, &upper, l);
    while kkt(eval.activations.as_slice(), &eval.gradient) > options.tolerance
        && iterations < options.max_iterations
    {
        if options.cancelled() {
            return Err(SpatialOptimizeError::Cancelled);
        }
        let next: Vec<f64> = eval
            .activations
            .as_slice()
            .iter()
            .zip(&eval.gradient)
            .zip(&upper)
            .map(|((&a, &g), &u)| (a - options.step * g / l).clamp(0.0, u))
            .collect();
        let next = Activations::from_element_major(problem.groups(), next)
            .expect("clipped activations lie in [0, 1]");
        eval = problem.evaluate(&next)?;
        iterations += 1;
    }
    Ok(solution(
        problem,
        eval,
        Method::ForwardBackward,
        iterations,
        iterations + 1,
        options.tolerance,
    ))
}
