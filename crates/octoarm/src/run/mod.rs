//! Running a scenario: typed reports, no files and no printing.
//!
//! - [`statics`]: the equilibrium for given activations (Proposition 3);
//!   [`statics3d`] the same for the spatial arm, [`reach3d`] its optimal reach (then
//!   simulated), and
//!   [`simulate3d`] the damped spatial arm under given activations (Proposition 2 in 3D).
//! - [`reach`], [`grasp`] ([`task`] with options and progress): optimise each target
//!   (eq. (14)), then simulate the energy-shaping control (Proposition 2); a grasp with
//!   the object in the simulation follows its reach-then-wrap plan ([`PlanSummary`]).
//! - [`track`]: follow a moving target, re-planning the reach while the arm moves.
//! - [`workspace_map`]: the optimal reach of every target of a grid;
//!   [`spatial_workspace_map`] of every cell of a sphere shell for the 3D arm.

mod grasp;
mod grasp3d;
mod reach3d;
mod simulate3d;
mod statics;
mod statics3d;
mod task;
mod track;
mod workspace;
mod workspace3d;

pub use grasp::{PlanSummary, StageSummary};
pub use grasp3d::{
    CylinderSummary, DiagnosticsSummary, SpatialGraspParameters, SpatialGraspReport,
    SpatialGraspSimulationSummary, SpatialGraspSolutionSummary, SpatialGraspSummary,
    SpatialPlanSummary, SpatialStageSummary, grasp3d,
};
pub use reach3d::{
    SpatialReachParameters, SpatialReachReport, SpatialReachSimulationSummary, SpatialReachSummary,
    SpatialSolutionSummary, reach3d,
};
pub use simulate3d::{
    SpatialSimulationReport, SpatialSimulationSummary, simulate_spatial, simulate3d,
};
pub use statics::{Parameters, StaticsSummary, pose_array, statics};
pub use statics3d::{
    GroupParameters, SpatialParameters, SpatialStaticsReport, SpatialStaticsSummary, statics3d,
};
pub use task::{
    CostSummary, ObjectSummary, OptimizerSummary, RunParameters, SETTLED, SimulationSummary,
    SolutionSummary, Summary, TaskReport, Timing, grasp, reach, recording_bytes, task,
};
pub use track::{TrackReport, TrackSimulation, TrackSummary, TrackingSummary, track};
pub use workspace::{
    Point, Shard, WorkspaceMap, WorkspaceSummary, cell, centre_and_area, grid_from_json, rows_cols,
    summarise, workspace_map,
};
pub use workspace3d::{
    SpatialPoint, SpatialWorkspaceMap, SpatialWorkspaceSummary, spatial_workspace_map,
    summarise_spatial,
};

/// Default limit on the memory a simulation may record, bytes (2 GiB).
pub const DEFAULT_MAX_RECORDING_BYTES: u64 = 2 << 30;

/// What the caller asks for beyond the scenario.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Stop after the optimisation (no simulation).
    pub statics_only: bool,
    /// Largest recording (samples, shapes and their output copies) a run may make, bytes;
    /// a scenario needing more is refused before any work starts.
    pub max_recording_bytes: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { statics_only: false, max_recording_bytes: DEFAULT_MAX_RECORDING_BYTES }
    }
}

/// Progress reporting and cancellation (the command line shows progress bars).
pub trait Observer {
    /// A stage begins with `total` units of work (targets, or simulation steps).
    fn begin(&mut self, _stage: &str, _total: u64) {}
    /// `done` units of the current stage are complete.
    fn advance(&mut self, _done: u64) {}
    /// The current stage is over.
    fn end(&mut self) {}
    /// Whether the user asked to stop (checked between targets and during simulation).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that reports nothing and never stops.
pub struct Silent;
impl Observer for Silent {}
