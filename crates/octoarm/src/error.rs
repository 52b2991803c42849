//! Why a run could not start or did not finish: the layers' own errors, with the
//! scenario file, target or field they concern.

use std::path::PathBuf;

/// Anything that stops a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario is unusable.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The scenario's task is not the one this run does.
    #[error(
        "scenario {file}: field `task.kind` = {found:?}: allowed {expected:?} for this command"
    )]
    WrongTask {
        /// The scenario file.
        file: PathBuf,
        /// The kind this run does.
        expected: &'static str,
        /// The kind in the file.
        found: &'static str,
    },
    /// The scenario asks for something this run cannot do with it.
    #[error("scenario {file}: field `{field}` = {value}: {allowed}")]
    Unsupported {
        /// The scenario file.
        file: PathBuf,
        /// TOML path of the field.
        field: &'static str,
        /// The value found.
        value: String,
        /// What this run allows there, and why.
        allowed: &'static str,
    },
    /// The arm parameters were refused by the model.
    #[error("arm: {0}")]
    Arm(#[from] rod_kinematics::ArmError),
    /// No static equilibrium.
    #[error(transparent)]
    Statics(#[from] statics_solver::StaticsError),
    /// No static equilibrium of the spatial arm.
    #[error(transparent)]
    SpatialStatics(#[from] statics_solver::spatial::SpatialStaticsError),
    /// A task does not fit the arm.
    #[error("task of target {}: {source}", target + 1)]
    Task {
        /// Target index (0-based; the grid index for a workspace map).
        target: usize,
        /// Why.
        source: bilevel_opt::TaskError,
    },
    /// The optimiser failed on a target.
    #[error("optimisation of target {} failed: {source}", target + 1)]
    Optimization {
        /// Target index (0-based; the grid index for a workspace map).
        target: usize,
        /// Why.
        source: bilevel_opt::OptimizeError,
    },
    /// A 3D reach target could not be optimised.
    #[error("3D optimisation of target {} failed: {source}", target + 1)]
    SpatialOptimization {
        /// Target index (0-based).
        target: usize,
        /// Why.
        source: bilevel_opt::spatial::SpatialOptimizeError,
    },
    /// The grasp's reach-then-wrap plan could not be built.
    #[error("grasp plan: {0}")]
    Plan(#[from] bilevel_opt::PlanError),
    /// The 3D grasp's reach-then-wrap plan could not be built.
    #[error("3D grasp plan: {0}")]
    SpatialPlan(#[from] bilevel_opt::spatial::SpatialPlanError),
    /// A workspace map's row of targets failed.
    #[error("workspace row {row}: {source}")]
    Sweep {
        /// The grid row.
        row: usize,
        /// Which target of the row, and why.
        source: bilevel_opt::SweepError,
    },
    /// The time step is above the stability estimate of the arm.
    #[error(
        "scenario {file}: field `simulation.dt` = {dt} s: {source} (set simulation.allow_unstable_time_step = true to run anyway)"
    )]
    UnstableTimeStep {
        /// The scenario file.
        file: PathBuf,
        /// The time step asked for, s.
        dt: f64,
        /// The simulator's refusal.
        source: dynamics_sim::SimError,
    },
    /// The simulation was refused.
    #[error("simulation: {0}")]
    Simulation(#[from] dynamics_sim::SimError),
    /// The simulation diverged after it started; the results up to then were written.
    #[error("simulation: {source} (the results up to then are in {out})")]
    SimulationFailed {
        /// Where the results were written.
        out: PathBuf,
        /// Why the simulation stopped.
        source: dynamics_sim::SimError,
    },
    /// The simulation would record more than allowed.
    #[error(
        "scenario {file}: the simulation would take {steps} steps and record {:.2} GiB ({samples} samples of {nodes} nodes at simulation.record_fps = {record_fps} 1/s over simulation.final_time = {final_time} s), above the limit of {:.2} GiB; lower record_fps or final_time, or raise the limit with --max-recording-gib",
        *bytes as f64 / GIB, *limit as f64 / GIB
    )]
    RecordingTooLarge {
        /// The scenario file.
        file: PathBuf,
        /// Steps the run would take.
        steps: u64,
        /// Samples it would record.
        samples: u64,
        /// Nodes per sample.
        nodes: usize,
        /// `simulation.record_fps`, 1/s.
        record_fps: f64,
        /// `simulation.final_time`, s.
        final_time: f64,
        /// Bytes it would record.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// Workspace shards could not be joined.
    #[error("workspace-merge: {0}")]
    Merge(String),
    /// A result file could not be written or read.
    #[error("cannot write {path}: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The PyElastica cross-check could not run.
    #[error("bench-compare: {0}")]
    Compare(String),
}

const GIB: f64 = (1u64 << 30) as f64;
