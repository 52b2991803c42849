//! The octoarm pipeline as a library: scenario files in, results out.
//!
//! `cargo xtask` (in `main.rs`) only parses arguments and calls these functions, so
//! tests and other programs run exactly what users run.
//!
//! - [`scenario`]: TOML scenarios, checked completely before any work starts.
//! - [`statics`]: the equilibrium for given activations (Proposition 3).
//! - [`pipeline`]: optimise each target, then simulate the energy-shaping control.
//! - [`output`]: result files, written whole or not at all.

pub mod compare;
pub mod figures;
pub mod npz;
pub mod output;
pub mod paths;
pub mod pipeline;
pub mod scenario;
pub mod statics;
pub mod workspace;

/// Anything that stops a pipeline run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The scenario is unusable.
    #[error(transparent)]
    Scenario(#[from] scenario::ScenarioError),
    /// The scenario's task is not the one this command runs.
    #[error(
        "scenario {file}: field `task.kind` = {found:?}: allowed {expected:?} for this command"
    )]
    WrongTask {
        /// The scenario file.
        file: std::path::PathBuf,
        /// The kind this command runs.
        expected: &'static str,
        /// The kind in the file.
        found: &'static str,
    },
    /// The arm parameters were refused by the model.
    #[error("arm: {0}")]
    Arm(#[from] rod_kinematics::ArmError),
    /// No static equilibrium.
    #[error(transparent)]
    Statics(#[from] statics_solver::StaticsError),
    /// The task does not fit the arm.
    #[error("task: {0}")]
    Task(String),
    /// The optimiser failed on a target.
    #[error("optimisation of target {} failed: {message}", target + 1)]
    Optimization {
        /// Target index (0-based).
        target: usize,
        /// Why.
        message: String,
    },
    /// The simulation was refused or failed.
    #[error("simulation: {0}")]
    Simulation(String),
    /// Workspace shards could not be joined.
    #[error("workspace-merge: {0}")]
    Merge(String),
    /// The run would exceed a resource limit.
    #[error("{0}")]
    Resources(String),
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
}
