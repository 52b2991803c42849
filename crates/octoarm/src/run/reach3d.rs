//! The 3D reach: each target of a 3D reach scenario optimised in turn on the spatial
//! arm's statics (bilevel_opt::spatial), each from `α = 0`.

use super::RunOptions;
use super::statics3d::{GroupParameters, SpatialParameters};
use super::task::{CostSummary, OptimizerSummary};
use crate::Error;
use crate::scenario::SpatialReachScenario;
use bilevel_opt::spatial::{
    SpatialProblem, SpatialProblemError, SpatialReach, SpatialSolution, optimize_spatial,
};
use muscle_energy::spatial::SpatialEnergy;
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// What `summary.json` of a 3D reach holds.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialReachSummary {
    /// `"reach"`.
    pub task: &'static str,
    /// How the run ended.
    pub status: String,
    /// One per target, in order.
    pub solutions: Vec<SpatialSolutionSummary>,
    /// Wall time of the optimisations, s.
    pub optimization_seconds: f64,
    /// The model, task and optimiser used.
    pub parameters: SpatialReachParameters,
}

/// One target's optimum.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialSolutionSummary {
    /// The target `[x, y, z]`, m.
    pub target: [f64; 3],
    /// The optimal activations per group (N values each).
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// The static tip `[x, y, z]` the activations produce, m.
    pub static_tip: [f64; 3],
    /// `|static_tip − target|`, m.
    pub static_tip_error: f64,
    /// `J` and its parts, m.
    pub cost: CostSummary,
    /// How the optimiser went.
    pub optimizer: OptimizerSummary,
    /// Elements where the statics' `Q` is not positive definite at the optimum.
    pub indefinite_elements: Vec<usize>,
}

/// The parameters a 3D reach used.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialReachParameters {
    /// The arm and its muscles.
    pub model: SpatialParameters,
    /// `[task] mu_tip`, 1/m.
    pub mu_tip: f64,
    /// `[optimizer]`: method, tolerance, max_iterations, step.
    pub optimizer: BTreeMap<&'static str, serde_json::Value>,
}

/// A 3D reach: the summary, and the solutions and energy it came from (for figures).
#[derive(Clone, Debug)]
pub struct SpatialReachReport {
    /// What `summary.json` holds.
    pub summary: SpatialReachSummary,
    /// The optima, one per target.
    pub solutions: Vec<SpatialSolution>,
    /// The arm's stored energy.
    pub energy: SpatialEnergy,
}

/// Optimises every target of `scenario` in turn. Only the optimisation exists in 3D so
/// far: without `options.statics_only` this is an error, before any work.
pub fn reach3d(
    scenario: &SpatialReachScenario,
    options: &RunOptions,
) -> Result<SpatialReachReport, Error> {
    if !options.statics_only {
        return Err(Error::SpatialSimulationUnavailable { file: scenario.source.clone() });
    }
    let energy = scenario.energy()?;
    let clock = Instant::now();
    let mut solutions = Vec::with_capacity(scenario.targets.len());
    let mut summaries = Vec::with_capacity(scenario.targets.len());
    for (target, &t) in scenario.targets.iter().enumerate() {
        let task = SpatialReach::new(t, scenario.mu_tip)
            .map_err(|source| Error::Task { target, source })?;
        let problem = SpatialProblem::new(energy.clone(), task).map_err(|e| match e {
            SpatialProblemError::Task(source) => Error::Task { target, source },
            SpatialProblemError::UnknownGroup { .. } => {
                unreachable!("a reach scenario frees every group")
            }
        })?;
        let sol = optimize_spatial(&problem, &scenario.optimizer)
            .map_err(|source| Error::SpatialOptimization { target, source })?;
        let tip = sol.equilibrium.tip();
        let r = &sol.report;
        summaries.push(SpatialSolutionSummary {
            target: t,
            activations: energy
                .groups()
                .iter()
                .enumerate()
                .map(|(g, group)| (group.name, sol.activations.profile(g)))
                .collect(),
            static_tip: tip.position.into(),
            static_tip_error: task.tip_error(&tip),
            cost: CostSummary {
                total: sol.cost.total,
                activation: sol.cost.activation,
                task: sol.cost.task,
            },
            optimizer: OptimizerSummary {
                method: r.method.name(),
                iterations: r.iterations,
                evaluations: r.evaluations,
                starts: r.starts,
                converged: r.converged,
                kkt_residual: r.kkt_residual,
                seconds: r.seconds,
            },
            indefinite_elements: sol.equilibrium.indefinite_elements.clone(),
        });
        solutions.push(sol);
    }
    let converged = summaries.iter().filter(|s| s.optimizer.converged).count();
    let o = &scenario.optimizer;
    let summary = SpatialReachSummary {
        task: "reach",
        status: format!(
            "optimised {} targets on the 3D arm's statics ({converged} converged); no simulation (--statics-only)",
            summaries.len()
        ),
        solutions: summaries,
        optimization_seconds: clock.elapsed().as_secs_f64(),
        parameters: SpatialReachParameters {
            model: SpatialParameters {
                dimension: 3,
                preset: scenario.preset.name(),
                arm: scenario.arm.clone(),
                groups: energy.groups().iter().map(GroupParameters::of).collect(),
            },
            mu_tip: scenario.mu_tip,
            optimizer: BTreeMap::from([
                ("method", o.method.name().into()),
                ("tolerance", o.tolerance.into()),
                ("max_iterations", o.max_iterations.into()),
                ("step", o.step.into()),
            ]),
        },
    };
    Ok(SpatialReachReport { summary, solutions, energy })
}
