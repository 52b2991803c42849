//! Many independent spatial arms at once: one rayon task per simulator, each running
//! exactly the code of a lone run on its own data, so every result is bit-identical to
//! running that simulator alone, whatever the thread count.

use super::integrator::SpatialSimulator;
use super::recorder::SpatialRecording;
use crate::error::SimError;
use rayon::prelude::*;

/// One arm of a spatial batch: its simulator, its recording and how long to run it.
#[derive(Clone, Debug)]
pub struct SpatialJob {
    /// The simulator (left at the end state).
    pub simulator: SpatialSimulator,
    /// Where its samples go.
    pub recording: SpatialRecording,
    /// Run until this time, s.
    pub end_time: f64,
}

/// Runs every job to its end time in parallel (rayon's current pool); the outcome of each,
/// in order.
pub fn run_spatial_batch(jobs: &mut [SpatialJob]) -> Vec<Result<(), SimError>> {
    jobs.par_iter_mut()
        .map(|job| job.simulator.run_until(job.end_time, &mut job.recording))
        .collect()
}
