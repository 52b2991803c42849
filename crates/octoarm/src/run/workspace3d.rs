//! The 3D workspace map: the optimal reach (bilevel_opt::spatial, projected Newton, each
//! target from `α = 0`) of every cell centre of a sphere shell about the base
//! ([`SphereShell`]). Rows (polar bands) run in parallel (rayon); the result depends only
//! on the shell, never on the thread count or the sharding (a [`Shard`] takes whole rows,
//! `r ≡ I mod N`), as for the planar map.

use super::Shard;
use crate::Error;
use crate::scenario::{SpatialWorkspaceScenario, SphereShell};
use bilevel_opt::spatial::{SpatialProblem, SpatialProblemError, SpatialReach, optimize_spatial};
use muscle_energy::spatial::SpatialEnergy;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One target's optimal reach.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialPoint {
    /// Index in the shell, `row · n_azimuth + col`.
    pub index: usize,
    /// Polar band.
    pub row: usize,
    /// Azimuth sector.
    pub col: usize,
    /// The target `[x, y, z]`, m.
    pub target_m: [f64; 3],
    /// Distance from the static tip to the target, m.
    pub static_tip_error_m: f64,
    /// `J`, m.
    pub cost_total_m: f64,
    /// `½ Σ ℓ Σ α²`, m.
    pub cost_activation_m: f64,
    /// Task part of `J`, m.
    pub cost_task_m: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Whether the optimiser met its tolerance.
    pub converged: bool,
    /// The group carrying most of the effort (`none` if no group is active).
    pub dominant_group: String,
    /// `½ Σ ℓ α_g²` per group, in the preset's order, m.
    pub effort_m: Vec<f64>,
}

/// `summary.json` of a 3D workspace map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialWorkspaceSummary {
    /// 3.
    pub dimension: usize,
    /// The shell.
    pub shell: SphereShell,
    /// The shard this run covered (`{0, 1}`: the whole shell).
    pub shard: Shard,
    /// The preset's group names, the order of `effort_*` in `workspace.csv`.
    pub groups: Vec<String>,
    /// Targets solved.
    pub targets: usize,
    /// Targets whose optimiser met its tolerance.
    pub converged: usize,
    /// Targets reached within `reach_tolerance_m`.
    pub reachable: usize,
    /// The reachability tolerance, m.
    pub reach_tolerance_m: f64,
    /// Area of the reachable cells on the shell, m² (a shard: its own cells).
    pub reachable_area_m2: f64,
    /// Area of the cells covered (the whole shell: `4πR²`), m².
    pub area_m2: f64,
    /// Wall time of the optimisations, s (merged shards: their sum).
    pub seconds: f64,
    /// Rayon threads used.
    pub threads: usize,
    /// Every model and optimiser parameter used.
    pub parameters: serde_json::Value,
}

/// A 3D workspace map: every target's optimal reach and the summary.
#[derive(Clone, Debug)]
pub struct SpatialWorkspaceMap {
    /// One per cell of the shard's rows, in index order.
    pub points: Vec<SpatialPoint>,
    /// `summary.json`'s content.
    pub summary: SpatialWorkspaceSummary,
}

fn point(
    problem: &SpatialProblem,
    energy: &SpatialEnergy,
    options: &bilevel_opt::OptimizerOptions,
    shell: &SphereShell,
    row: usize,
    col: usize,
) -> Result<SpatialPoint, Error> {
    let index = row * shell.n_azimuth + col;
    let sol = optimize_spatial(problem, options)
        .map_err(|source| Error::SpatialOptimization { target: index, source })?;
    let l = energy.arm().element_length();
    let effort: Vec<f64> = (0..energy.groups().len())
        .map(|g| 0.5 * l * sol.activations.profile(g).iter().map(|a| a * a).sum::<f64>())
        .collect();
    let (best, e) = effort
        .iter()
        .enumerate()
        .fold((0, 0.0), |acc, (g, &e)| if e > acc.1 { (g, e) } else { acc });
    Ok(SpatialPoint {
        index,
        row,
        col,
        target_m: problem.task().target.into(),
        static_tip_error_m: problem.task().tip_error(&sol.equilibrium.tip()),
        cost_total_m: sol.cost.total,
        cost_activation_m: sol.cost.activation,
        cost_task_m: sol.cost.task,
        iterations: sol.report.iterations,
        converged: sol.report.converged,
        dominant_group: if e > 0.0 {
            energy.groups()[best].name.to_string()
        } else {
            "none".into()
        },
        effort_m: effort,
    })
}

/// The parameters of `scenario` as `summary.json` echoes them.
pub fn spatial_workspace_parameters(scenario: &SpatialWorkspaceScenario) -> serde_json::Value {
    serde_json::json!({
        "preset": scenario.preset.name(),
        "arm": scenario.arm,
        "optimizer": super::task::optimizer_parameters(&scenario.optimizer),
        "task": { "mu_tip": scenario.mu_tip, "reach_tolerance": scenario.reach_tolerance },
    })
}

/// Maps the rows of `scenario`'s shell in `shard`.
pub fn spatial_workspace_map(
    scenario: &SpatialWorkspaceScenario,
    shard: Shard,
) -> Result<SpatialWorkspaceMap, Error> {
    let energy = scenario.energy()?;
    let shell = scenario.shell;
    let clock = Instant::now();
    let solve_row = |row: usize| -> Result<Vec<SpatialPoint>, Error> {
        (0..shell.n_azimuth)
            .map(|col| {
                let index = row * shell.n_azimuth + col;
                let task = SpatialReach::new(shell.target(row, col), scenario.mu_tip)
                    .map_err(|source| Error::Task { target: index, source })?;
                let problem = SpatialProblem::new(energy.clone(), task).map_err(|e| match e {
                    SpatialProblemError::Task(source) => Error::Task { target: index, source },
                    SpatialProblemError::UnknownGroup { .. } => {
                        unreachable!("a workspace map frees every group")
                    }
                })?;
                point(&problem, &energy, &scenario.optimizer, &shell, row, col)
            })
            .collect()
    };
    let mine: Vec<usize> = (0..shell.n_polar).filter(|r| r % shard.count == shard.index).collect();
    let results: Vec<Result<Vec<SpatialPoint>, Error>> =
        mine.par_iter().map(|&r| solve_row(r)).collect();
    let mut points = Vec::with_capacity(mine.len() * shell.n_azimuth);
    for r in results {
        points.extend(r?);
    }
    let summary = summarise_spatial(
        &shell,
        &points,
        scenario.reach_tolerance,
        shard,
        clock.elapsed().as_secs_f64(),
        energy.groups().iter().map(|g| g.name.to_string()).collect(),
        spatial_workspace_parameters(scenario),
    );
    Ok(SpatialWorkspaceMap { points, summary })
}

/// The summary of `points` (a shard's, or the whole shell's).
pub fn summarise_spatial(
    shell: &SphereShell,
    points: &[SpatialPoint],
    tolerance: f64,
    shard: Shard,
    seconds: f64,
    groups: Vec<String>,
    parameters: serde_json::Value,
) -> SpatialWorkspaceSummary {
    let area = |p: &&SpatialPoint| shell.area(p.row, p.col);
    let reachable: Vec<&SpatialPoint> =
        points.iter().filter(|p| p.static_tip_error_m <= tolerance).collect();
    SpatialWorkspaceSummary {
        dimension: 3,
        shell: *shell,
        shard,
        groups,
        targets: points.len(),
        converged: points.iter().filter(|p| p.converged).count(),
        reachable: reachable.len(),
        reach_tolerance_m: tolerance,
        reachable_area_m2: reachable.iter().map(area).sum(),
        area_m2: points.iter().map(|p| shell.area(p.row, p.col)).sum(),
        seconds,
        threads: rayon::current_num_threads(),
        parameters,
    }
}
