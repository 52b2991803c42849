//! Many independent arms at once: one rayon task per simulator. Each task runs exactly
//! the code of a lone run on its own data, so every result is bit-identical to running
//! that simulator alone.

use crate::error::SimError;
use crate::integrator::{RunStatus, Simulator};
use crate::recorder::Recording;
use rayon::prelude::*;

/// One arm of a batch: its simulator, its recording and how long to run it.
#[derive(Clone, Debug)]
pub struct Job {
    /// The simulator (left at the end state).
    pub simulator: Simulator,
    /// Where its samples go.
    pub recording: Recording,
    /// Run until this time, s.
    pub end_time: f64,
}

/// Runs every job to its end time in parallel (rayon's global pool); the outcome of each,
/// in order.
pub fn run_batch(jobs: &mut [Job]) -> Vec<Result<RunStatus, SimError>> {
    jobs.par_iter_mut()
        .map(|job| job.simulator.run_until(job.end_time, &mut job.recording))
        .collect()
}
