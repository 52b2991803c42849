//! Feedback beyond the paper: re-planning the reach toward a moving target.
//!
//! Every `1/replan_rate` seconds the controller solves the paper's reach problem (eq. (14))
//! for where the target will be `lead` seconds on, warm-started from the activations the
//! arm holds, and hands the optimum to the running simulator; between re-plans the
//! activations are constant, so the arm is the energy-shaped arm of Proposition 2 and `H`
//! does not rise. The same controller run on the target held still where the path starts
//! gives the error that the motion does not add.

use super::task::{check_recording, damping_parameters, optimizer_parameters};
use super::{Observer, RunOptions, RunParameters, Timing};
use crate::Error;
use crate::run::statics::Parameters as ModelParameters;
use crate::scenario::{CirclePath, Scenario, Task};
use bilevel_opt::{OptimizerOptions, Problem, Reach, optimize_from};
use dynamics_sim::{
    Controller, Parameters, RecordOptions, Recording, RunStatus, Sampling, Schedule, SimError,
    Simulator, State,
};
use muscle_energy::{Activations, StoredEnergy};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// `summary.json` of a tracking run.
#[derive(Clone, Debug, Serialize)]
pub struct TrackSummary {
    /// `"track"`.
    pub task: &'static str,
    /// `"complete"`, or why the run stopped early.
    pub status: String,
    /// The moving target.
    pub path: CirclePath,
    /// The tip against the moving target after the first lap.
    pub tracking: TrackingSummary,
    /// The same controller on the target held still where the path starts (absent when
    /// the run was stopped before it).
    pub held_still: Option<TrackingSummary>,
    /// What the simulation of the moving target did.
    pub simulation: TrackSimulation,
    /// Wall time of each stage, s (`optimization_seconds`: the re-plans of both runs).
    pub timing: Timing,
    /// Every parameter used.
    pub parameters: RunParameters,
}

/// Tip-to-target distances over the samples after the first lap, and the re-plans.
#[derive(Clone, Debug, Serialize)]
pub struct TrackingSummary {
    /// The time window measured, s.
    pub window: [f64; 2],
    /// Samples in the window.
    pub samples: usize,
    /// Mean distance, m.
    pub mean_error: f64,
    /// Median distance, m.
    pub median_error: f64,
    /// 95th percentile of the distance, m.
    pub p95_error: f64,
    /// Largest distance, m.
    pub worst_error: f64,
    /// Re-plans made.
    pub replans: usize,
    /// Re-plans whose optimiser failed (the arm kept the activations it held).
    pub failed_replans: usize,
    /// Re-plans that stopped at the iteration limit before the KKT tolerance.
    pub unconverged_replans: usize,
    /// Mean and largest wall time of one re-plan, s.
    pub replan_seconds: [f64; 2],
}

/// The simulation of the moving target.
#[derive(Clone, Debug, Serialize)]
pub struct TrackSimulation {
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Final time asked for, s.
    pub final_time: f64,
    /// Simulated time reached, s.
    pub time_reached: f64,
    /// Wall time of the moving-target run (re-plans included), s.
    pub seconds: f64,
    /// Steps between re-plans.
    pub steps_per_replan: u64,
    /// Constant-activation intervals (one per re-plan).
    pub intervals: usize,
    /// Intervals in which `H` did not increase (Proposition 2).
    pub energy_monotone_intervals: usize,
    /// Largest rise of `H` between samples within an interval, relative to `|H|`.
    pub max_relative_energy_rise: f64,
}

/// A finished (or stopped) tracking run.
#[derive(Debug)]
pub struct TrackReport {
    /// `summary.json`'s content.
    pub summary: TrackSummary,
    /// The arm's stored energy.
    pub energy: StoredEnergy,
    /// What the moving-target run recorded (only finite samples).
    pub recording: Recording,
    /// The held-still run.
    pub still_recording: Recording,
    /// Why the simulation failed after it started (the report holds what came before).
    pub failure: Option<SimError>,
}

/// Re-plans the reach toward the target at each call, warm-started from the activations
/// held; keeps them when the optimiser fails (and counts it).
struct Replanner<'a> {
    energy: &'a StoredEnergy,
    options: &'a OptimizerOptions,
    path: CirclePath,
    mu_tip: f64,
    lead: f64,
    replans: usize,
    failures: usize,
    unconverged: usize,
    seconds: Vec<f64>,
}

impl Controller for Replanner<'_> {
    fn control(&mut self, time: f64, _state: &State, activations: &mut Activations) {
        let clock = Instant::now();
        let planned = Reach::new(self.path.at(time + self.lead), self.mu_tip)
            .map_err(|e| e.to_string())
            .and_then(|task| Problem::new(self.energy.clone(), task).map_err(|e| e.to_string()))
            .and_then(|p| optimize_from(&p, self.options, activations).map_err(|e| e.to_string()));
        match planned {
            Ok(solution) => {
                self.unconverged += usize::from(!solution.report.converged);
                *activations = solution.activations;
            }
            Err(_) => self.failures += 1,
        }
        self.replans += 1;
        self.seconds.push(clock.elapsed().as_secs_f64());
    }
}

/// One run of the controller on `path`: the recording, the re-planner's counts, how it
/// ended, and its wall time (s).
struct Run {
    simulator: Simulator,
    recording: Recording,
    replans: usize,
    failures: usize,
    unconverged: usize,
    replan_seconds: Vec<f64>,
    end: Result<RunStatus, SimError>,
    seconds: f64,
}

/// Steps of `dt` (s) between re-plans at `rate` (1/s).
fn steps_per_replan(rate: f64, dt: f64) -> u64 {
    ((1.0 / (rate * dt)).round() as u64).max(1)
}

/// Simulated time between two looks at the observer (progress and Ctrl-C), s.
const CHUNK: f64 = 0.05;

fn run_on(
    path: CirclePath,
    scenario: &Scenario,
    energy: &StoredEnergy,
    observer: &mut dyn Observer,
    stage: &str,
) -> Result<Run, Error> {
    let Task::Track { mu_tip, replan_rate, lead, .. } = scenario.task else {
        unreachable!("run_on is called for track scenarios only")
    };
    let s = &scenario.simulation;
    let parameters = Parameters {
        time_step: s.dt,
        damping: scenario.damping,
        allow_unstable_time_step: s.allow_unstable_time_step,
        ..Parameters::default()
    };
    let rest = Activations::zeros(energy.muscle_count(), energy.elements());
    let mut simulator =
        Simulator::new(energy, Schedule::constant(rest), parameters).map_err(|source| {
            Error::UnstableTimeStep { file: scenario.source.clone(), dt: s.dt, source }
        })?;
    let mut recording = Recording::new(RecordOptions {
        sampling: Sampling::Rate(s.record_fps),
        shape: true,
        probe_times: vec![],
    });
    let mut replanner = Replanner {
        energy,
        options: &scenario.optimizer,
        path,
        mu_tip,
        lead,
        replans: 0,
        failures: 0,
        unconverged: 0,
        seconds: Vec::new(),
    };
    let every = steps_per_replan(replan_rate, s.dt);
    let total_steps = (s.final_time / s.dt).round() as u64;
    observer.begin(stage, total_steps);
    let clock = Instant::now();
    let mut end = Ok(RunStatus::Finished);
    let mut chunk_end = 0.0;
    while simulator.steps() < total_steps {
        if observer.stop_requested() {
            end = Ok(RunStatus::Stopped);
            break;
        }
        chunk_end = (chunk_end + CHUNK).min(s.final_time);
        match simulator.run_controlled(chunk_end, every, &mut replanner, &mut recording) {
            Ok(_) => observer.advance(simulator.steps()),
            Err(e) => {
                end = Err(e);
                break;
            }
        }
    }
    observer.end();
    recording.truncate_to_finite();
    Ok(Run {
        simulator,
        recording,
        replans: replanner.replans,
        failures: replanner.failures,
        unconverged: replanner.unconverged,
        replan_seconds: replanner.seconds,
        end,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The `q`-quantile (`q ∈ [0, 1]`) of `sorted` (ascending, non-empty), nearest rank.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1]
}

fn tracking_summary(run: &Run, path: &CirclePath, final_time: f64) -> TrackingSummary {
    let window = [path.period, final_time];
    let mut errors: Vec<f64> = run
        .recording
        .samples
        .iter()
        .filter(|x| x.time >= window[0])
        .map(|x| {
            let q = path.at(x.time);
            (x.tip.x - q[0]).hypot(x.tip.y - q[1])
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    let (mean, median, p95, worst) = if errors.is_empty() {
        (f64::NAN, f64::NAN, f64::NAN, f64::NAN)
    } else {
        (
            errors.iter().sum::<f64>() / errors.len() as f64,
            quantile(&errors, 0.5),
            quantile(&errors, 0.95),
            errors[errors.len() - 1],
        )
    };
    let n = run.replan_seconds.len().max(1) as f64;
    TrackingSummary {
        window,
        samples: errors.len(),
        mean_error: mean,
        median_error: median,
        p95_error: p95,
        worst_error: worst,
        replans: run.replans,
        failed_replans: run.failures,
        unconverged_replans: run.unconverged,
        replan_seconds: [
            run.replan_seconds.iter().sum::<f64>() / n,
            run.replan_seconds.iter().copied().fold(0.0, f64::max),
        ],
    }
}

fn parameters(scenario: &Scenario) -> RunParameters {
    use serde_json::json;
    let Task::Track { path, mu_tip, replan_rate, lead } = scenario.task else {
        unreachable!("parameters of a track scenario")
    };
    let s = &scenario.simulation;
    RunParameters {
        model: ModelParameters { arm: scenario.arm.clone(), muscles: scenario.muscles },
        damping: damping_parameters(&scenario.damping),
        optimizer: optimizer_parameters(&scenario.optimizer),
        simulation: BTreeMap::from([
            ("dt", s.dt),
            ("final_time", s.final_time),
            ("record_fps", s.record_fps),
        ]),
        task: BTreeMap::from([
            ("kind", json!("track")),
            ("center", json!(path.center)),
            ("radius", json!(path.radius)),
            ("period", json!(path.period)),
            ("mu_tip", json!(mu_tip)),
            ("replan_rate", json!(replan_rate)),
            ("lead", json!(lead)),
        ]),
    }
}

/// Runs the track scenario `scenario`: the moving target, then the same target held
/// still, reporting progress to `observer`; a recording above `run.max_recording_bytes`
/// is refused before any work starts.
pub fn track(
    scenario: &Scenario,
    run: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<TrackReport, Error> {
    let Task::Track { path, replan_rate, .. } = scenario.task else {
        return Err(Error::WrongTask {
            file: scenario.source.clone(),
            expected: "track",
            found: scenario.task.kind(),
        });
    };
    // Two runs are recorded: the moving target and the one held still.
    check_recording(scenario, 2 * super::recording_bytes(scenario), run)?;
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let moving = run_on(path, scenario, &energy, observer, "tracking the moving target")?;
    let interrupted = matches!(moving.end, Ok(RunStatus::Stopped));
    let still = if interrupted {
        None
    } else {
        Some(run_on(path.held_still(), scenario, &energy, observer, "holding the target still")?)
    };
    let final_time = scenario.simulation.final_time;
    let mono = moving.recording.monotonicity();
    let status = match (&moving.end, still.as_ref().map(|r| &r.end)) {
        (Err(e), _) => format!("failed: {e}"),
        (Ok(RunStatus::Stopped), _) | (_, Some(Ok(RunStatus::Stopped))) => {
            format!("interrupted while simulating at t = {:.4} s", moving.simulator.time())
        }
        (_, Some(Err(e))) => format!("failed (held-still run): {e}"),
        _ => "complete".into(),
    };
    let held_still = still.as_ref().map(|r| tracking_summary(r, &path.held_still(), final_time));
    let replanning: f64 = moving.replan_seconds.iter().sum::<f64>()
        + still.as_ref().map_or(0.0, |r| r.replan_seconds.iter().sum::<f64>());
    let simulated = moving.seconds + still.as_ref().map_or(0.0, |r| r.seconds);
    let summary = TrackSummary {
        task: "track",
        status,
        path,
        tracking: tracking_summary(&moving, &path, final_time),
        held_still,
        simulation: TrackSimulation {
            steps: moving.simulator.steps(),
            dt: scenario.simulation.dt,
            final_time,
            time_reached: moving.simulator.time(),
            seconds: moving.seconds,
            steps_per_replan: steps_per_replan(replan_rate, scenario.simulation.dt),
            intervals: mono.len(),
            energy_monotone_intervals: mono.iter().filter(|m| m.non_increasing()).count(),
            max_relative_energy_rise: mono.iter().map(|m| m.relative_rise).fold(0.0, f64::max),
        },
        timing: Timing {
            optimization_seconds: replanning,
            simulation_seconds: simulated - replanning,
            output_seconds: 0.0,
        },
        parameters: parameters(scenario),
    };
    let (still_end, still_recording) = match still {
        Some(r) => (r.end, r.recording),
        None => (Ok(RunStatus::Stopped), Recording::new(RecordOptions::default())),
    };
    Ok(TrackReport {
        summary,
        energy,
        recording: moving.recording,
        still_recording,
        failure: moving.end.err().or(still_end.err()),
    })
}
