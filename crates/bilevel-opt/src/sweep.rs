//! Many reach targets in a row: each started from its neighbour's optimum (a start near
//! its own, [`optimize_near`]), and retried past the mirror-symmetric saddle that `α = 0`
//! can lead to.
//!
//! Near the arm's axis the gradients of the top and bottom longitudinal muscles are
//! mirror images, so from `α = 0` the optimiser can stay on the manifold `LM_t = LM_b`
//! and stop at a saddle there, short of the target. [`optimize_reach`] retries such a
//! miss from the one-muscle starts `LM_t = 0.3` and `LM_b = 0.3` and keeps the lowest `J`.

use crate::optimizer::{
    OptimizeError, OptimizerOptions, Solution, default_starts, optimize_from_starts, optimize_near,
};
use crate::problem::Problem;
use crate::reach::Reach;
use crate::task::TaskError;
use muscle_energy::{Activations, LM_BOTTOM, LM_TOP, StoredEnergy};

/// How a row of reach targets is solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// Tip weight `μ_tip` of every target, 1/m.
    pub mu_tip: f64,
    /// Start each target from the previous target's optimum (else from `α = 0`).
    pub warm_start: bool,
    /// A static tip farther than this from its target (m) is a miss, retried if it sits
    /// on the mirror-symmetric manifold.
    pub reach_tolerance: f64,
}

/// Why a sweep stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A target's task is refused (other than lying inside the base).
    #[error("target {index} ({:.4}, {:.4}) m: {source}", target[0], target[1])]
    Task {
        /// Index of the target in the row.
        index: usize,
        /// The target, m.
        target: [f64; 2],
        /// Why.
        source: TaskError,
    },
    /// The optimiser failed on a target.
    #[error("target {index} ({:.4}, {:.4}) m: {source}", target[0], target[1])]
    Optimize {
        /// Index of the target in the row.
        index: usize,
        /// The target, m.
        target: [f64; 2],
        /// Why.
        source: OptimizeError,
    },
}

/// Whether the top and bottom longitudinal muscles carry the same activations.
fn mirror_symmetric(activations: &Activations) -> bool {
    let (top, bottom) = (activations.profile(LM_TOP), activations.profile(LM_BOTTOM));
    top.iter().zip(&bottom).all(|(t, b)| (t - b).abs() <= 1e-6)
}

/// The best of [`optimize_near`] from `near` (if given) and of `starts`, the first on a
/// tie; iterations, evaluations, starts and time summed.
fn best_of(
    problem: &Problem,
    options: &OptimizerOptions,
    near: Option<&Activations>,
    starts: &[Activations],
) -> Result<Solution, OptimizeError> {
    let Some(near) = near else {
        return optimize_from_starts(problem, options, starts);
    };
    let clock = std::time::Instant::now();
    let mut best = optimize_near(problem, options, near)?;
    if !starts.is_empty() {
        let other = optimize_from_starts(problem, options, starts)?;
        let spent = (
            best.report.iterations + other.report.iterations,
            best.report.evaluations + other.report.evaluations,
            best.report.starts + other.report.starts,
        );
        if other.cost.total < best.cost.total {
            best = other;
        }
        (best.report.iterations, best.report.evaluations, best.report.starts) = spent;
    }
    best.report.seconds = clock.elapsed().as_secs_f64();
    Ok(best)
}

/// Minimises the reach `problem` toward `target` (m) from `near`, a start near the
/// optimum (if given), and from `starts`; a miss by more than `reach_tolerance` (m) on
/// the mirror-symmetric manifold is retried from the one-muscle starts, keeping the lowest
/// `J`. Iterations are summed over every start tried.
pub fn optimize_reach(
    problem: &Problem,
    target: [f64; 2],
    options: &OptimizerOptions,
    near: Option<&Activations>,
    starts: &[Activations],
    reach_tolerance: f64,
) -> Result<Solution, OptimizeError> {
    let mut best = best_of(problem, options, near, starts)?;
    let tip = best.static_tip();
    let missed = (tip.x - target[0]).hypot(tip.y - target[1]) > reach_tolerance;
    if missed && mirror_symmetric(&best.activations) {
        let (m, n) = (problem.muscles(), problem.energy().elements());
        let one_muscle = &default_starts(m, n, 2)[1..];
        let retry = optimize_from_starts(problem, options, one_muscle)?;
        let spent = best.report.iterations + retry.report.iterations;
        if retry.cost.total < best.cost.total {
            best = retry;
        }
        best.report.iterations = spent;
    }
    Ok(best)
}

/// Solves the reach `targets` (m) in order with [`optimize_reach`], each from the
/// previous target's optimum as a start near its own (the first, or every one without
/// `warm_start`, from `α = 0`) and then from `options.extra_starts` more starts. A target inside the clamped base is
/// not a target: its entry is `None`, and the next target starts from the last optimum.
pub fn sweep_reach(
    energy: &StoredEnergy,
    targets: &[[f64; 2]],
    options: &OptimizerOptions,
    sweep: &Sweep,
) -> Result<Vec<Option<Solution>>, SweepError> {
    let (m, n) = (energy.muscle_count(), energy.elements());
    let mut out = Vec::with_capacity(targets.len());
    let mut previous: Option<Activations> = None;
    for (index, &target) in targets.iter().enumerate() {
        let task = Reach::new(target, sweep.mu_tip).map_err(|source| SweepError::Task {
            index,
            target,
            source,
        })?;
        let problem = match Problem::new(energy.clone(), task) {
            Ok(p) => p,
            Err(TaskError::TargetAtBase { .. }) => {
                out.push(None);
                continue;
            }
            Err(source) => return Err(SweepError::Task { index, target, source }),
        };
        let starts = default_starts(m, n, options.extra_starts);
        let near = previous.as_ref().filter(|_| sweep.warm_start);
        // A warm start replaces α = 0.
        let cold = if near.is_some() { &starts[1..] } else { &starts[..] };
        let best = optimize_reach(&problem, target, options, near, cold, sweep.reach_tolerance)
            .map_err(|source| SweepError::Optimize { index, target, source })?;
        previous = Some(best.activations.clone());
        out.push(Some(best));
    }
    Ok(out)
}
