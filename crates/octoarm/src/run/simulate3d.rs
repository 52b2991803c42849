//! A 3D `kind = "simulate"` scenario: the damped spatial arm from rest under given
//! activations and switches (Proposition 2 in 3D), each constant interval compared with
//! the 3D statics of its activations.

use super::statics3d::{GroupParameters, SpatialParameters as ModelParameters};
use super::{Observer, RunOptions};
use crate::Error;
use crate::scenario::{SpatialDynamics, SpatialScenario, SpatialSimulation};
use dynamics_sim::spatial::{
    SpatialDamping, SpatialParameters, SpatialRecording, SpatialSimulator,
};
use dynamics_sim::{RecordOptions, Sampling, Schedule, SimError};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use serde::Serialize;
use statics_solver::spatial::solve_spatial;
use std::path::Path;
use std::time::Instant;

/// Bytes a recorded sample costs per node: its pose (7 numbers) and the output copies of
/// its position (3), element directors (9) and radius (1).
const BYTES_PER_NODE: u64 = 8 * (7 + 3 + 9 + 1);

/// Steps between checks of the observer.
const STEPS_PER_REPORT: u64 = 1000;

/// What `summary.json` of a 3D simulation holds.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialSimulationSummary {
    /// `"finished"`, `"stopped"` (asked to) or `"diverged"`.
    pub status: &'static str,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Final time asked for, s.
    pub final_time: f64,
    /// Simulated time reached, s.
    pub time_reached: f64,
    /// Wall time of the simulation, s.
    pub seconds: f64,
    /// The largest time step accepted for this arm (the stability bound), s.
    pub stable_dt_estimate: f64,
    /// The bound's highest angular frequency, rad/s.
    pub max_frequency: f64,
    /// Start of each constant interval's change (0 first), s.
    pub switch_times: Vec<f64>,
    /// The tip `[x, y, z]` (m) just before each later switch and at the end.
    pub tip_before_switch: Vec<[f64; 3]>,
    /// Per interval: the tip of the 3D statics of its activations, m (`null`: not solved).
    pub static_tip: Vec<Option<[f64; 3]>>,
    /// Per interval: distance of `tip_before_switch` from `static_tip`, m.
    pub settled_tip_error: Vec<Option<f64>>,
    /// Per interval: whether `H` did not rise between recorded samples.
    pub energy_monotone: Vec<bool>,
    /// Per interval: largest rise of `H` between samples, relative to `|H|`.
    pub max_relative_energy_rise: Vec<f64>,
    /// Tip position at the end, m.
    pub final_tip: [f64; 3],
    /// Tip director frame at the end, unit quaternion `[w, x, y, z]` (`d_k = q e_k`).
    pub final_tip_quaternion: [f64; 4],
    /// Damping decay rates (translational, bending, twist), 1/s.
    pub damping_rates: [f64; 3],
    /// Whether COOMM's water drag acted.
    pub drag: bool,
    /// The model.
    pub parameters: ModelParameters,
    /// Why the run stopped early, if it diverged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// A 3D simulation: its summary, recording and the stored energy it ran on.
#[derive(Clone, Debug)]
pub struct SpatialSimulationReport {
    /// What `summary.json` holds.
    pub summary: SpatialSimulationSummary,
    /// Samples (and shapes) at `record_fps`.
    pub recording: SpatialRecording,
    /// The stored energy simulated.
    pub energy: SpatialEnergy,
    /// The activations it ran under.
    pub schedule: Schedule,
    /// The divergence that ended the run, if any (the recording holds what came before).
    pub failure: Option<SimError>,
}

/// The schedule of `sim`: `activations` from 0, then each switch.
fn schedule(scenario: &SpatialScenario, sim: &SpatialSimulation) -> Result<Schedule, Error> {
    let mut schedule = Schedule::constant(scenario.activations.clone());
    for s in &sim.switches {
        schedule.switch_to(s.at, s.activations.clone(), s.ramp)?;
    }
    Ok(schedule)
}

/// Simulates the 3D `kind = "simulate"` scenario `scenario`.
pub fn simulate3d(
    scenario: &SpatialScenario,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SpatialSimulationReport, Error> {
    let Some(spec) = &scenario.simulation else {
        return Err(Error::Simulation(SimError::Parameter {
            field: "task.kind",
            value: "\"statics\"".into(),
            allowed: "\"simulate\" (a statics scenario runs with cargo xtask statics)",
        }));
    };
    let energy = scenario.energy()?;
    let schedule = schedule(scenario, spec)?;
    simulate_spatial(
        &energy,
        scenario.preset,
        schedule,
        &spec.dynamics,
        &scenario.source,
        options,
        observer,
    )
}

/// Refuses, before any work, what would stop a run of the arm of `energy` with switches at
/// `switch_times` (s, the first 0): a recording above `options.max_recording_bytes` or a
/// time step above the stability estimate (`source`, the scenario file, is named).
pub fn check_spatial_run(
    energy: &SpatialEnergy,
    switch_times: &[f64],
    dynamics: &SpatialDynamics,
    source: &Path,
    options: &RunOptions,
) -> Result<(), Error> {
    let rest = Activations::zeros(energy.group_count(), energy.elements());
    let pieces = switch_times.iter().map(|&at| (at, 0.0, rest.clone())).collect();
    prepare(energy, Schedule::from_pieces(pieces)?, dynamics, source, options).map(|_| ())
}

/// The simulator and recorder of a run, once its recording size and time step are accepted.
fn prepare(
    energy: &SpatialEnergy,
    schedule: Schedule,
    dynamics: &SpatialDynamics,
    source: &Path,
    options: &RunOptions,
) -> Result<(SpatialSimulator, RecordOptions), Error> {
    let sim_params = &dynamics.simulation;
    let record = RecordOptions {
        sampling: Sampling::Rate(sim_params.record_fps),
        shape: true,
        probe_times: schedule.pieces()[1..]
            .iter()
            .map(|p| p.start)
            .chain([sim_params.final_time])
            .collect(),
    };
    let nodes = energy.elements() + 1;
    let samples = record.samples(sim_params.final_time, sim_params.dt);
    let bytes = samples * nodes as u64 * BYTES_PER_NODE;
    if bytes > options.max_recording_bytes {
        return Err(Error::RecordingTooLarge {
            file: source.to_path_buf(),
            steps: (sim_params.final_time / sim_params.dt).round() as u64,
            samples,
            nodes,
            record_fps: sim_params.record_fps,
            final_time: sim_params.final_time,
            bytes,
            limit: options.max_recording_bytes,
        });
    }
    let parameters = SpatialParameters {
        time_step: sim_params.dt,
        damping: dynamics.damping,
        drag: dynamics.drag,
        obstacle: dynamics.obstacle,
        allow_unstable_time_step: sim_params.allow_unstable_time_step,
    };
    let sim = SpatialSimulator::new(energy, schedule, parameters).map_err(|source_error| {
        Error::UnstableTimeStep {
            file: source.to_path_buf(),
            dt: sim_params.dt,
            source: source_error,
        }
    })?;
    Ok((sim, record))
}

/// The damped spatial arm of `energy` (the muscles of `preset`) from rest under
/// `schedule`, simulated as `dynamics` says; `source` (the scenario file) is named in a
/// refusal. Each constant interval of the schedule is compared with the 3D statics of its
/// activations.
pub fn simulate_spatial(
    energy: &SpatialEnergy,
    preset: Preset,
    schedule: Schedule,
    dynamics: &SpatialDynamics,
    source: &Path,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SpatialSimulationReport, Error> {
    let sim_params = &dynamics.simulation;
    let switch_times: Vec<f64> = schedule.pieces().iter().map(|p| p.start).collect();
    let (mut sim, record) = prepare(energy, schedule.clone(), dynamics, source, options)?;
    let mut recording = SpatialRecording::new(record);
    let end_step = (sim_params.final_time / sim_params.dt).round() as u64;
    observer.begin("simulation", end_step);
    let start = Instant::now();
    let mut failure = None;
    let mut status = "finished";
    while sim.steps() < end_step {
        let next = (sim.steps() + STEPS_PER_REPORT).min(end_step);
        if let Err(e) = sim.run_until(next as f64 * sim_params.dt, &mut recording) {
            failure = Some(e);
            status = "diverged";
            break;
        }
        observer.advance(sim.steps());
        if observer.stop_requested() {
            status = "stopped";
            break;
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    observer.end();

    let tip_before_switch: Vec<[f64; 3]> = recording
        .probes
        .iter()
        .map(|p| p.poses.last().expect("N + 1 poses").position.into())
        .collect();
    let static_tip: Vec<Option<[f64; 3]>> = schedule
        .pieces()
        .iter()
        .map(|p| solve_spatial(energy, &p.activations).ok().map(|eq| eq.tip().position.into()))
        .collect();
    let settled_tip_error = static_tip
        .iter()
        .zip(&tip_before_switch)
        .map(|(s, t)| s.map(|s| ((0..3).map(|k| (s[k] - t[k]).powi(2)).sum::<f64>()).sqrt()))
        .collect();
    let monotonicity = recording.monotonicity();
    let per_piece = |f: &dyn Fn(&dynamics_sim::PieceMonotonicity) -> f64| -> Vec<f64> {
        (0..switch_times.len())
            .map(|k| monotonicity.iter().find(|m| m.piece == k).map_or(0.0, f))
            .collect()
    };
    let max_relative_energy_rise = per_piece(&|m| m.relative_rise.max(0.0));
    let energy_monotone = (0..switch_times.len())
        .map(|k| monotonicity.iter().find(|m| m.piece == k).is_none_or(|m| m.non_increasing()))
        .collect();
    let tip = sim.state().tip();
    let stability = sim.stability();
    let SpatialDamping { translational, bending, twist } = dynamics.damping;
    let summary = SpatialSimulationSummary {
        status,
        steps: sim.steps(),
        dt: sim_params.dt,
        final_time: sim_params.final_time,
        time_reached: sim.time(),
        seconds,
        stable_dt_estimate: stability.max_time_step,
        max_frequency: stability.max_frequency,
        switch_times,
        tip_before_switch,
        static_tip,
        settled_tip_error,
        energy_monotone,
        max_relative_energy_rise,
        final_tip: tip.position.into(),
        final_tip_quaternion: tip.quaternion_wxyz(),
        damping_rates: [translational, bending, twist],
        drag: dynamics.drag.is_some(),
        parameters: ModelParameters {
            dimension: 3,
            preset: preset.name(),
            arm: energy.arm().clone(),
            groups: energy.groups().iter().map(GroupParameters::of).collect(),
        },
        failure: failure.as_ref().map(|e: &SimError| e.to_string()),
    };
    Ok(SpatialSimulationReport { summary, recording, energy: energy.clone(), schedule, failure })
}
