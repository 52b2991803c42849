//! The 3D reach: each target of a 3D reach scenario optimised in turn on the spatial
//! arm's statics (bilevel_opt::spatial), each from `α = 0`, then the optima handed to the
//! spatial simulator as a schedule — one interval per target from its switch time, ramped
//! in over `[task] ramp` — (the energy-shaping control of Proposition 2 in 3D), and the
//! tip before each switch compared with the target and the optimum's static tip.

use super::simulate3d::{SpatialSimulationReport, check_spatial_run, simulate_spatial};
use super::statics3d::{GroupParameters, SpatialParameters};
use super::task::{CostSummary, OptimizerSummary, SETTLED};
use super::{Observer, RunOptions};
use crate::Error;
use crate::scenario::SpatialReachScenario;
use bilevel_opt::spatial::{
    SpatialProblem, SpatialProblemError, SpatialSolution, optimize_spatial,
};
use dynamics_sim::Schedule;
use dynamics_sim::spatial::SpatialRecording;
use muscle_energy::Activations;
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
    /// The simulation of the optima (absent with `--statics-only`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SpatialReachSimulationSummary>,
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
    /// The static tip's directors, rows `d1, d2, d3` (lab components).
    pub static_tip_directors: [[f64; 3]; 3],
    /// With a target frame: the angle of the rotation from the static tip's frame to it,
    /// rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_tip_orientation_error: Option<f64>,
    /// `J` and its parts, m.
    pub cost: CostSummary,
    /// How the optimiser went.
    pub optimizer: OptimizerSummary,
    /// Elements where the statics' `Q` is not positive definite at the optimum.
    pub indefinite_elements: Vec<usize>,
}

/// The simulated reach: per target, the tip before the next switch (or at the end).
#[derive(Clone, Debug, Serialize)]
pub struct SpatialReachSimulationSummary {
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
    /// Per target: when its activations begin to act, s.
    pub switch_times: Vec<f64>,
    /// Duration of the linear ramp into each target's activations, s.
    pub ramp: f64,
    /// Per target: the tip `[x, y, z]` (m) just before the next switch (the last: at the end).
    pub tip_before_switch: Vec<[f64; 3]>,
    /// Per target: distance of that tip from the target, m.
    pub tip_error: Vec<f64>,
    /// Per target: distance of that tip from the optimum's static tip, m.
    pub settled_tip_error: Vec<f64>,
    /// Per target: time after its switch from which the tip stays within 1 mm of the
    /// optimum's static tip until the next switch, s (`null`: it does not settle).
    pub settling_time: Vec<Option<f64>>,
    /// Per target, over the interval its activations are held (after the ramp): whether
    /// `H` did not rise between recorded samples.
    pub energy_monotone: Vec<bool>,
    /// Per target, over the same interval: largest rise of `H` between samples, relative
    /// to `|H|`.
    pub max_relative_energy_rise: Vec<f64>,
    /// Damping decay rates (translational, bending, twist), 1/s.
    pub damping_rates: [f64; 3],
    /// Whether COOMM's water drag acted.
    pub drag: bool,
    /// Why the run stopped early, if it diverged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The parameters a 3D reach used.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialReachParameters {
    /// The arm and its muscles.
    pub model: SpatialParameters,
    /// `[task] mu_tip`, 1/m.
    pub mu_tip: f64,
    /// `[task] target_tangent`, `target_normal` (unit vectors) and `mu_q` (m), if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_frame: Option<BTreeMap<&'static str, serde_json::Value>>,
    /// `[simulation]`: dt, final_time, record_fps (s, s, 1/s).
    pub simulation: BTreeMap<&'static str, f64>,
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
    /// The simulation of the optima, with its recording (none with `--statics-only`).
    pub simulation: Option<SpatialSimulationReport>,
}

/// Optimises every target of `scenario` in turn and (unless `options.statics_only`)
/// simulates the optima, reporting the simulation's progress to `observer`.
pub fn reach3d(
    scenario: &SpatialReachScenario,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SpatialReachReport, Error> {
    let energy = scenario.energy()?;
    if !options.statics_only {
        check_switch_times(scenario)?;
        check_spatial_run(
            &energy,
            &scenario.switch_times,
            &scenario.dynamics,
            &scenario.source,
            options,
        )?;
    }
    let clock = Instant::now();
    observer.begin("optimising", scenario.targets.len() as u64);
    let mut solutions = Vec::with_capacity(scenario.targets.len());
    let mut summaries = Vec::with_capacity(scenario.targets.len());
    for (target, &t) in scenario.targets.iter().enumerate() {
        let task = scenario.task(target).map_err(|source| Error::Task { target, source })?;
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
            // nalgebra's array conversion is by columns: the transpose's columns are the rows.
            static_tip_directors: tip.directors().transpose().into(),
            static_tip_orientation_error: task.orientation.map(|o| {
                let cos = 0.5 * ((tip.directors() * o.directors.transpose()).trace() - 1.0);
                cos.clamp(-1.0, 1.0).acos()
            }),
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
        observer.advance(solutions.len() as u64);
    }
    observer.end();
    let optimization_seconds = clock.elapsed().as_secs_f64();
    let converged = summaries.iter().filter(|s| s.optimizer.converged).count();
    let optimised = format!(
        "optimised {} targets on the 3D arm's statics ({converged} converged)",
        summaries.len()
    );
    let (status, simulation, simulated) = if options.statics_only {
        (format!("{optimised}; no simulation (--statics-only)"), None, None)
    } else {
        let (sim, report) = simulate(scenario, &energy, &solutions, options, observer)?;
        let status = match sim.status {
            "finished" => format!("{optimised}; simulated to t = {} s", sim.time_reached),
            other => format!("{optimised}; simulation {other} at t = {:.4} s", sim.time_reached),
        };
        (status, Some(sim), Some(report))
    };
    let o = &scenario.optimizer;
    let sim = &scenario.dynamics.simulation;
    let summary = SpatialReachSummary {
        task: "reach",
        status,
        solutions: summaries,
        optimization_seconds,
        simulation,
        parameters: SpatialReachParameters {
            model: SpatialParameters {
                dimension: 3,
                preset: scenario.preset.name(),
                arm: scenario.arm.clone(),
                groups: energy.groups().iter().map(GroupParameters::of).collect(),
            },
            mu_tip: scenario.mu_tip,
            target_frame: scenario.orientation.map(|f| {
                BTreeMap::from([
                    ("target_tangent", f.tangent.to_vec().into()),
                    ("target_normal", f.normal.to_vec().into()),
                    ("mu_q", f.mu_q.into()),
                ])
            }),
            simulation: BTreeMap::from([
                ("dt", sim.dt),
                ("final_time", sim.final_time),
                ("record_fps", sim.record_fps),
            ]),
            optimizer: BTreeMap::from([
                ("method", o.method.name().into()),
                ("tolerance", o.tolerance.into()),
                ("max_iterations", o.max_iterations.into()),
                ("step", o.step.into()),
            ]),
        },
    };
    Ok(SpatialReachReport { summary, solutions, energy, simulation: simulated })
}

/// Refuses switch times that are not one per target.
fn check_switch_times(scenario: &SpatialReachScenario) -> Result<(), Error> {
    if scenario.switch_times.len() != scenario.targets.len() {
        return Err(Error::Simulation(dynamics_sim::SimError::Parameter {
            field: "task.switch_times",
            value: format!("{:?}", scenario.switch_times),
            allowed: "one time per target (s), the first 0",
        }));
    }
    Ok(())
}

/// The schedule of the optima: target `k`'s activations from `switch_times[k]`, ramped in
/// over `ramp` (from rest for the first). With a ramp the schedule opens with a rest piece
/// of no duration, so target `k` is piece `k + 1`; the offset is returned with it.
fn schedule(
    scenario: &SpatialReachScenario,
    energy: &SpatialEnergy,
    solutions: &[SpatialSolution],
) -> Result<(Schedule, usize), Error> {
    check_switch_times(scenario)?;
    let ramp = scenario.ramp;
    let rest = (ramp > 0.0)
        .then(|| (0.0, 0.0, Activations::zeros(energy.groups().len(), energy.elements())));
    let offset = rest.is_some() as usize;
    let pieces = rest
        .into_iter()
        .chain(
            scenario
                .switch_times
                .iter()
                .zip(solutions)
                .map(|(&at, sol)| (at, ramp, sol.activations.clone())),
        )
        .collect();
    Ok((Schedule::from_pieces(pieces)?, offset))
}

/// Simulates the optima `solutions` of `scenario` and compares each target's interval
/// with its target and its static tip.
fn simulate(
    scenario: &SpatialReachScenario,
    energy: &SpatialEnergy,
    solutions: &[SpatialSolution],
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<(SpatialReachSimulationSummary, SpatialSimulationReport), Error> {
    let (schedule, offset) = schedule(scenario, energy, solutions)?;
    let report = simulate_spatial(
        energy,
        scenario.preset,
        schedule,
        &scenario.dynamics,
        &scenario.source,
        options,
        observer,
    )?;
    let (s, recording) = (&report.summary, &report.recording);
    let distance = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let targets = solutions.len();
    let tip_before_switch: Vec<[f64; 3]> =
        (0..targets).filter_map(|k| s.tip_before_switch.get(k + offset).copied()).collect();
    let static_tips: Vec<[f64; 3]> =
        solutions.iter().map(|sol| sol.equilibrium.tip().position.into()).collect();
    let mut ends: Vec<f64> = scenario.switch_times.iter().skip(1).copied().collect();
    ends.push(s.final_time);
    let half_step = 0.5 * s.dt;
    let settling_time = scenario
        .switch_times
        .iter()
        .zip(&ends)
        .zip(&static_tips)
        .map(|((&from, &to), &tip)| {
            settling_time(recording, from, to + half_step, |p| distance(p, tip) <= SETTLED)
        })
        .collect();
    let summary = SpatialReachSimulationSummary {
        status: s.status,
        steps: s.steps,
        dt: s.dt,
        final_time: s.final_time,
        time_reached: s.time_reached,
        seconds: s.seconds,
        stable_dt_estimate: s.stable_dt_estimate,
        switch_times: scenario.switch_times.clone(),
        ramp: scenario.ramp,
        tip_error: tip_before_switch
            .iter()
            .zip(&scenario.targets)
            .map(|(&tip, &target)| distance(tip, target))
            .collect(),
        settled_tip_error: tip_before_switch
            .iter()
            .zip(&static_tips)
            .map(|(&tip, &q)| distance(tip, q))
            .collect(),
        tip_before_switch,
        settling_time,
        energy_monotone: s.energy_monotone[offset..].to_vec(),
        max_relative_energy_rise: s.max_relative_energy_rise[offset..].to_vec(),
        damping_rates: s.damping_rates,
        drag: s.drag,
        failure: s.failure.clone(),
    };
    Ok((summary, report))
}

/// Time after `from` (s) from which every recorded tip up to `to` (s) is `settled`, s;
/// `None` if the last sample before `to` is not.
fn settling_time(
    recording: &SpatialRecording,
    from: f64,
    to: f64,
    settled: impl Fn([f64; 3]) -> bool,
) -> Option<f64> {
    let within: Vec<_> =
        recording.samples.iter().filter(|x| x.time > from && x.time <= to).collect();
    match within.iter().rposition(|x| !settled(x.tip.position.into())) {
        None => within.first().map(|x| x.time - from),
        Some(k) => within.get(k + 1).map(|x| x.time - from),
    }
}
