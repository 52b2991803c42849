//! The paper's Algorithm 1: solve the statics (lower level), sweep the kinematics forward
//! and the costate backward, step the activations along `∂Ĥ/∂α = −∇_L J` with step `η`,
//! and clip them to `[0, 1]`.

use super::{Method, OptimizeError, OptimizerOptions, Report, Solution, kkt_residual};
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
    Ok(Solution {
        report: Report {
            method: Method::ForwardBackward,
            iterations,
            evaluations: iterations + 1,
            converged: residual <= options.tolerance,
            kkt_residual: residual,
            seconds: 0.0,
            starts: 1,
        },
        activations: eval.activations,
        cost: eval.cost,
        gradient: eval.gradient,
        equilibrium: eval.equilibrium,
    })
}
