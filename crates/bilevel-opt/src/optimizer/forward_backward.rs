//! The paper's Algorithm 1: solve the statics (lower level), sweep the kinematics forward
//! and the costate backward, step the activations along `∂Ĥ/∂α = −∇_L J` with step `η`,
//! and clip them to `[0, 1]`.

use super::{Method, OptimizeError, OptimizerOptions, Solution, kkt_residual};
use crate::problem::Problem;
use muscle_energy::Activations;

pub(super) fn run(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<Solution, OptimizeError> {
    let l = problem.arm().element_length();
    let muscles = problem.muscles();
    let mut eval = problem.evaluate(start)?;
    let mut iterations = 0;
    let mut residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    while residual > options.tolerance && iterations < options.max_iterations {
        if options.cancelled() {
            return Err(OptimizeError::Cancelled);
        }
        let next: Vec<f64> = eval
            .activations
            .as_slice()
            .iter()
            .zip(&eval.gradient)
            .map(|(&a, &g)| (a - options.step * g / l).clamp(0.0, 1.0))
            .collect();
        let next = Activations::from_element_major(muscles, next)
            .expect("clipped activations lie in [0, 1]");
        eval = problem.evaluate(&next)?;
        iterations += 1;
        residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    }
    Ok(Solution::from_evaluation(
        eval,
        Method::ForwardBackward,
        iterations,
        iterations + 1,
        residual,
        options.tolerance,
    ))
}
