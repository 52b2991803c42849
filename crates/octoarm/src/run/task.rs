//! Reach and grasp: optimise the activations for each target (the upper level), hand
//! them to the simulator as a schedule of constant pieces (the energy-shaping control of
//! Proposition 2), simulate, and report what happened.

use super::grasp::{self as planned_grasp, PlanSummary};
use super::{Observer, RunOptions};
use crate::Error;
use crate::run::statics::{Parameters as ModelParameters, pose_array};
use crate::scenario::{Scenario, Task};
use bilevel_opt::{Grasp, OptimizerOptions, Problem, Reach, Solution, optimize};
use dynamics_sim::{
    Damping, Obstacle, Parameters, RecordOptions, Recording, RunStatus, Sampling, Schedule,
    SimError, Simulator,
};
use muscle_energy::{MUSCLE_NAMES, StoredEnergy};
use rod_kinematics::Pose;
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Instant;

/// A tip within this distance (m) of its static position counts as settled.
pub const SETTLED: f64 = 1e-3;

/// Bytes per sample and node that the outputs copy from a recording (the positions and
/// radii of `shapes.npz`).
const OUTPUT_BYTES_PER_NODE: u64 = 4 * 8;

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// `"reach"` or `"grasp"`.
    pub task: &'static str,
    /// `"complete"`, or why the run stopped early.
    pub status: String,
    /// The object grasped (grasp only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<ObjectSummary>,
    /// The reach-then-wrap plan the simulation follows (grasp with the object in the
    /// simulation only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanSummary>,
    /// One per target (one for a grasp), in order.
    pub solutions: Vec<SolutionSummary>,
    /// The simulation (absent with `--statics-only`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SimulationSummary>,
    /// Wall time of each stage, s.
    pub timing: Timing,
    /// Every parameter used.
    pub parameters: RunParameters,
}

/// A circular object, m.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectSummary {
    /// Centre `[x, y]`, m.
    pub center: [f64; 2],
    /// Radius, m.
    pub radius: f64,
}

/// The optimal activations for one target and their static arm.
#[derive(Clone, Debug, Serialize)]
pub struct SolutionSummary {
    /// The target `[x, y]`, m (reach only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 2]>,
    /// Per muscle, N values in [0, 1], base first.
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// Static tip `[x, y, θ]` (m, m, rad).
    pub static_tip: [f64; 3],
    /// Distance from the static tip to the target, m (reach only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_tip_error: Option<f64>,
    /// `J` and its parts, m.
    pub cost: CostSummary,
    /// How the optimiser did.
    pub optimizer: OptimizerSummary,
    /// Share of `s ∈ [grasp_from L0, L0]` within 2 mm of the object's surface (grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_fraction: Option<f64>,
    /// Largest penetration of the arm into the object, m (grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_penetration: Option<f64>,
    /// Angle of the object's circumference the arm wraps, rad (grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrap_angle: Option<f64>,
    /// Elements where `Q` is not positive definite at the static solution.
    pub indefinite_elements: Vec<usize>,
}

/// `J = activation + task`, m.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CostSummary {
    /// `J`, m.
    pub total: f64,
    /// `½ Σ ℓ Σ α²`, m.
    pub activation: f64,
    /// Task cost, m.
    pub task: f64,
}

/// The optimiser's report.
#[derive(Clone, Debug, Serialize)]
pub struct OptimizerSummary {
    /// Method name.
    pub method: &'static str,
    /// Iterations (all starts).
    pub iterations: usize,
    /// Evaluations of `J` and its gradient.
    pub evaluations: usize,
    /// Starts tried.
    pub starts: usize,
    /// Whether the KKT residual met the tolerance.
    pub converged: bool,
    /// `‖Π(α − ∇J/ℓ) − α‖∞` at the end.
    pub kkt_residual: f64,
    /// Wall time, s.
    pub seconds: f64,
}

/// What the simulation did.
#[derive(Clone, Debug, Serialize)]
pub struct SimulationSummary {
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Final time asked for, s.
    pub final_time: f64,
    /// Simulated time reached, s (below `final_time` if stopped early).
    pub time_reached: f64,
    /// Wall time, s.
    pub seconds: f64,
    /// The largest stable time step estimated for this arm, s.
    pub stable_dt_estimate: f64,
    /// Activation switch times, s.
    pub switch_times: Vec<f64>,
    /// The tip `[x, y]` (m) just before each switch and at the end.
    pub tip_before_switch: Vec<[f64; 2]>,
    /// Per target: that tip against the target's static tip, m.
    pub settled_tip_error: Vec<f64>,
    /// Per target: time after its switch from which the tip stays within 1 mm of its
    /// static tip, s (`null`: it never does before the next switch).
    pub settling_time: Vec<Option<f64>>,
    /// Per piece of the schedule (per target; for a planned grasp: rest, then each
    /// stage), over its constant interval: whether `H` did not increase.
    pub energy_monotone: Vec<bool>,
    /// Per piece of the schedule, over its constant interval: largest rise of `H`
    /// between samples, relative to `|H|`.
    pub max_relative_energy_rise: Vec<f64>,
    /// Grasp only: contact fraction of the simulated arm at the end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_contact_fraction: Option<f64>,
    /// Grasp only: largest penetration of the simulated arm into the object over the
    /// recorded samples, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_penetration: Option<f64>,
    /// Grasp only: largest distance of a node of the simulated arm at the end from the
    /// static grasp, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settled_shape_error: Option<f64>,
}

/// Wall time of each stage, s.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timing {
    /// Optimisation of every target, s.
    pub optimization_seconds: f64,
    /// Simulation, s.
    pub simulation_seconds: f64,
    /// Writing outputs and figures, s.
    pub output_seconds: f64,
}

/// Every parameter of a run.
#[derive(Clone, Debug, Serialize)]
pub struct RunParameters {
    /// The arm and muscles.
    pub model: ModelParameters,
    /// Damping: model and its coefficient.
    pub damping: BTreeMap<&'static str, serde_json::Value>,
    /// Optimiser settings.
    pub optimizer: BTreeMap<&'static str, serde_json::Value>,
    /// Simulation settings.
    pub simulation: BTreeMap<&'static str, f64>,
    /// Task settings.
    pub task: BTreeMap<&'static str, serde_json::Value>,
}

/// A finished (or stopped) reach or grasp: the summary and what it was computed from.
#[derive(Debug)]
pub struct TaskReport {
    /// `summary.json`'s content.
    pub summary: Summary,
    /// The optimal activations and static arm of each target solved, in order.
    pub solutions: Vec<Solution>,
    /// The targets `[x, y]` (m) of a reach (`None` for a grasp), one per problem.
    pub targets: Vec<Option<[f64; 2]>>,
    /// The arm's stored energy (the arm and its muscles).
    pub energy: StoredEnergy,
    /// What the simulation recorded (no simulation: `None`); only finite samples.
    pub recording: Option<Recording>,
    /// Why the simulation failed after it started (the report holds what came before).
    pub failure: Option<SimError>,
}

struct Targets {
    kind: &'static str,
    /// One task per target, checked against the arm; each becomes a [`Problem`] only when
    /// it is optimised, so that many targets do not hold a copy of the arm each.
    tasks: Vec<TargetTask>,
    points: Vec<Option<[f64; 2]>>,
    grasp: Option<Grasp>,
    switch_times: Vec<f64>,
}

#[derive(Clone, Copy)]
enum TargetTask {
    Reach(Reach),
    Grasp(Grasp),
}

impl TargetTask {
    fn problem(self, energy: &StoredEnergy) -> Result<Problem, bilevel_opt::TaskError> {
        match self {
            TargetTask::Reach(r) => Problem::new(energy.clone(), r),
            TargetTask::Grasp(g) => Problem::new(energy.clone(), g),
        }
    }
}

fn targets(
    scenario: &Scenario,
    energy: &StoredEnergy,
    expected: &'static str,
) -> Result<Targets, Error> {
    use bilevel_opt::Task as _;
    match (&scenario.task, expected) {
        (Task::Reach { targets, mu_tip, switch_times }, "reach") => {
            let tasks = targets
                .iter()
                .enumerate()
                .map(|(k, t)| {
                    let task_error = |source| Error::Task { target: k, source };
                    let reach = Reach::new(*t, *mu_tip).map_err(task_error)?;
                    reach.validate(energy.arm()).map_err(task_error)?;
                    Ok(TargetTask::Reach(reach))
                })
                .collect::<Result<Vec<_>, Error>>()?;
            Ok(Targets {
                kind: "reach",
                tasks,
                points: targets.iter().map(|t| Some(*t)).collect(),
                grasp: None,
                switch_times: switch_times.clone(),
            })
        }
        (Task::Grasp { grasp, switch_times, .. }, "grasp") => {
            grasp.validate(energy.arm()).map_err(|source| Error::Task { target: 0, source })?;
            Ok(Targets {
                kind: "grasp",
                tasks: vec![TargetTask::Grasp(*grasp)],
                points: vec![None],
                grasp: Some(*grasp),
                switch_times: switch_times.clone(),
            })
        }
        (task, _) => {
            Err(Error::WrongTask { file: scenario.source.clone(), expected, found: task.kind() })
        }
    }
}

/// The object's penalty stiffness in the simulation, N/m² (0 unless grasping).
fn contact_stiffness(scenario: &Scenario) -> f64 {
    match scenario.task {
        Task::Grasp { contact_stiffness, .. } => contact_stiffness,
        _ => 0.0,
    }
}

/// The grasped object as the simulator's obstacle (none for reach, or with stiffness 0).
fn obstacle(scenario: &Scenario) -> Option<Obstacle> {
    match scenario.task {
        Task::Grasp { grasp, contact_stiffness, .. } if contact_stiffness > 0.0 => {
            Some(Obstacle { disc: *grasp.disc(), stiffness: contact_stiffness })
        }
        _ => None,
    }
}

/// `[damping]` as the summary echoes it: the model and its coefficient.
pub(crate) fn damping_parameters(damping: &Damping) -> BTreeMap<&'static str, serde_json::Value> {
    use serde_json::json;
    match *damping {
        Damping::MassProportional { rate } => {
            BTreeMap::from([("model", json!("mass-proportional")), ("rate", json!(rate))])
        }
        Damping::PerLength { gamma } => {
            BTreeMap::from([("model", json!("per-length")), ("gamma", json!(gamma))])
        }
    }
}

/// `[optimizer]` as every summary echoes it.
pub(crate) fn optimizer_parameters(
    options: &OptimizerOptions,
) -> BTreeMap<&'static str, serde_json::Value> {
    use serde_json::json;
    BTreeMap::from([
        ("method", json!(options.method.name())),
        ("tolerance", json!(options.tolerance)),
        ("max_iterations", json!(options.max_iterations)),
        ("step", json!(options.step)),
        ("extra_starts", json!(options.extra_starts)),
    ])
}

fn parameters(scenario: &Scenario, t: &Targets) -> RunParameters {
    use serde_json::json;
    let s = &scenario.simulation;
    let simulation =
        BTreeMap::from([("dt", s.dt), ("final_time", s.final_time), ("record_fps", s.record_fps)]);
    let mut task =
        BTreeMap::from([("kind", json!(t.kind)), ("switch_times", json!(t.switch_times))]);
    match &scenario.task {
        Task::Reach { targets, mu_tip, .. } => {
            task.insert("targets", json!(targets));
            task.insert("mu_tip", json!(mu_tip));
        }
        Task::Grasp { grasp, .. } => {
            let disc = grasp.disc();
            task.insert("object_center", json!([disc.center.x, disc.center.y]));
            task.insert("object_radius", json!(disc.radius));
            task.insert("mu_grasp", json!(grasp.mu_grasp));
            task.insert("grasp_from", json!(grasp.from_fraction));
            task.insert("contact_stiffness", json!(contact_stiffness(scenario)));
        }
        Task::Statics { .. } | Task::Workspace { .. } | Task::Track { .. } => {}
    }
    RunParameters {
        model: ModelParameters { arm: scenario.arm.clone(), muscles: scenario.muscles },
        damping: damping_parameters(&scenario.damping),
        optimizer: optimizer_parameters(&scenario.optimizer),
        simulation,
        task,
    }
}

fn solution_summary(
    sol: &Solution,
    point: Option<[f64; 2]>,
    grasp: Option<&Grasp>,
    energy: &StoredEnergy,
) -> SolutionSummary {
    let tip = sol.static_tip();
    let diag = grasp.map(|g| g.diagnostics(energy.arm(), &sol.equilibrium.poses));
    SolutionSummary {
        target: point,
        activations: MUSCLE_NAMES
            .iter()
            .enumerate()
            .map(|(m, n)| (*n, sol.activations.profile(m)))
            .collect(),
        static_tip: pose_array(&tip),
        static_tip_error: point.map(|p| (p[0] - tip.x).hypot(p[1] - tip.y)),
        cost: CostSummary {
            total: sol.cost.total,
            activation: sol.cost.activation,
            task: sol.cost.task,
        },
        optimizer: OptimizerSummary {
            method: sol.report.method.name(),
            iterations: sol.report.iterations,
            evaluations: sol.report.evaluations,
            starts: sol.report.starts,
            converged: sol.report.converged,
            kkt_residual: sol.report.kkt_residual,
            seconds: sol.report.seconds,
        },
        contact_fraction: diag.map(|d| d.contact_fraction),
        max_penetration: diag.map(|d| d.max_penetration),
        wrap_angle: diag.map(|d| d.wrap_angle),
        indefinite_elements: sol.equilibrium.indefinite_elements.clone(),
    }
}

/// The reach scenario `scenario`, optimised and simulated with the default options and
/// no progress reports.
pub fn reach(scenario: &Scenario) -> Result<TaskReport, Error> {
    task("reach", scenario, &RunOptions::default(), &mut super::Silent)
}

/// The grasp scenario `scenario`, optimised and simulated with the default options and
/// no progress reports.
pub fn grasp(scenario: &Scenario) -> Result<TaskReport, Error> {
    task("grasp", scenario, &RunOptions::default(), &mut super::Silent)
}

/// Runs `scenario` as task `kind` (`"reach"` or `"grasp"`), reporting progress to
/// `observer`. Everything that can be refused (the task, an unstable time step, a
/// recording above `run.max_recording_bytes`) is refused before any work starts; a
/// simulation that diverges later ends the report early, with
/// [`TaskReport::failure`] set.
pub fn task(
    kind: &'static str,
    scenario: &Scenario,
    run: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<TaskReport, Error> {
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let t = targets(scenario, &energy, kind)?;
    let options = &scenario.optimizer;
    let params = parameters(scenario, &t);
    let simulator_parameters = Parameters {
        time_step: scenario.simulation.dt,
        damping: scenario.damping,
        allow_unstable_time_step: scenario.simulation.allow_unstable_time_step,
        obstacle: obstacle(scenario),
        ..Parameters::default()
    };
    if !run.statics_only {
        check_simulation(scenario, &energy, simulator_parameters, run)?;
    }

    let clock = Instant::now();
    observer.begin("optimising", t.tasks.len() as u64);
    let mut solutions = Vec::with_capacity(t.tasks.len());
    let mut status = String::from("complete");
    for (k, task) in t.tasks.iter().enumerate() {
        if observer.stop_requested() {
            status =
                format!("interrupted while optimising (target {} of {})", k + 1, t.tasks.len());
            break;
        }
        let problem = task.problem(&energy).map_err(|source| Error::Task { target: k, source })?;
        solutions.push(
            optimize(&problem, options)
                .map_err(|source| Error::Optimization { target: k, source })?,
        );
        observer.advance(k as u64 + 1);
    }
    observer.end();
    let timing =
        Timing { optimization_seconds: clock.elapsed().as_secs_f64(), ..Timing::default() };
    let done = solutions.len() == t.tasks.len();
    let clock = Instant::now();
    let plan = match (planned_grasp::planned(scenario), solutions.first()) {
        (Some((grasp, options)), Some(sol)) if done => {
            Some(planned_grasp::plan(&energy, &grasp, sol, &options)?)
        }
        _ => None,
    };
    let mut summary = Summary {
        task: t.kind,
        status,
        object: t.grasp.map(|g| ObjectSummary {
            center: [g.disc().center.x, g.disc().center.y],
            radius: g.disc().radius,
        }),
        plan: plan.as_ref().map(|p| planned_grasp::plan_summary(p, &energy, clock.elapsed())),
        solutions: solutions
            .iter()
            .zip(&t.points)
            .map(|(s, p)| solution_summary(s, *p, t.grasp.as_ref(), &energy))
            .collect(),
        simulation: None,
        timing,
        parameters: params,
    };

    let mut recording = None;
    let mut failure = None;
    if !run.statics_only && done {
        let clock = Instant::now();
        let motion = match &plan {
            Some(p) => {
                Motion { schedule: planned_grasp::schedule(p, &energy)?, final_time: p.final_time }
            }
            None => Motion {
                schedule: Schedule::from_pieces(
                    t.switch_times
                        .iter()
                        .zip(&solutions)
                        .map(|(&at, s)| (at, 0.0, s.activations.clone()))
                        .collect(),
                )?,
                final_time: scenario.simulation.final_time,
            },
        };
        let record = record_options(scenario, &t, motion.final_time);
        let (sim_summary, rec, end) = simulate(
            scenario,
            &energy,
            &solutions,
            &t,
            motion,
            simulator_parameters,
            record,
            observer,
        )?;
        summary.timing.simulation_seconds = clock.elapsed().as_secs_f64();
        match end {
            SimulationEnd::Finished => {}
            SimulationEnd::Stopped => {
                summary.status =
                    format!("interrupted while simulating at t = {:.4} s", sim_summary.time_reached)
            }
            SimulationEnd::Failed(e) => {
                summary.status = format!("failed: {e}");
                failure = Some(e);
            }
        }
        summary.simulation = Some(sim_summary);
        recording = Some(rec);
    }
    Ok(TaskReport { summary, solutions, targets: t.points, energy, recording, failure })
}

/// What the simulation follows: the activations over time, until `final_time` (s).
struct Motion {
    schedule: Schedule,
    final_time: f64,
}

fn record_options(scenario: &Scenario, t: &Targets, final_time: f64) -> RecordOptions {
    let mut probe_times: Vec<f64> = t.switch_times.iter().skip(1).copied().collect();
    probe_times.push(final_time);
    RecordOptions {
        sampling: Sampling::Rate(scenario.simulation.record_fps),
        shape: true,
        probe_times,
    }
}

/// The memory a simulation of `scenario` records and its outputs copy, bytes.
/// (For a grasp that follows a plan: of the longest plan its options allow.)
pub fn recording_bytes(scenario: &Scenario) -> u64 {
    let s = &scenario.simulation;
    let record =
        RecordOptions { sampling: Sampling::Rate(s.record_fps), ..RecordOptions::default() };
    let nodes = scenario.arm.elements + 1;
    let final_time = planned_grasp::longest_simulated_time(scenario);
    record.estimated_bytes(final_time, s.dt, nodes)
        + record.samples(final_time, s.dt) * nodes as u64 * OUTPUT_BYTES_PER_NODE
}

/// Refuses an unstable time step and a recording above the limit before the
/// optimisation, not after it.
fn check_simulation(
    scenario: &Scenario,
    energy: &StoredEnergy,
    parameters: Parameters,
    run: &RunOptions,
) -> Result<(), Error> {
    let rest = muscle_energy::Activations::zeros(energy.muscle_count(), energy.elements());
    Simulator::new(energy, Schedule::constant(rest), parameters).map_err(|source| {
        Error::UnstableTimeStep {
            file: scenario.source.clone(),
            dt: scenario.simulation.dt,
            source,
        }
    })?;
    check_recording(scenario, recording_bytes(scenario), run)
}

/// Refuses a run whose recordings and their output copies need `bytes` above the limit.
pub(super) fn check_recording(
    scenario: &Scenario,
    bytes: u64,
    run: &RunOptions,
) -> Result<(), Error> {
    if bytes > run.max_recording_bytes {
        let s = &scenario.simulation;
        let final_time = planned_grasp::longest_simulated_time(scenario);
        let record =
            RecordOptions { sampling: Sampling::Rate(s.record_fps), ..RecordOptions::default() };
        return Err(Error::RecordingTooLarge {
            file: scenario.source.clone(),
            steps: (final_time / s.dt).round() as u64,
            samples: record.samples(final_time, s.dt),
            nodes: scenario.arm.elements + 1,
            record_fps: s.record_fps,
            final_time,
            bytes,
            limit: run.max_recording_bytes,
        });
    }
    Ok(())
}

/// How a simulation ended.
enum SimulationEnd {
    Finished,
    Stopped,
    /// It diverged or was refused mid-run; the recording holds what came before.
    Failed(SimError),
}

fn simulate(
    scenario: &Scenario,
    energy: &StoredEnergy,
    solutions: &[Solution],
    t: &Targets,
    motion: Motion,
    parameters: Parameters,
    record: RecordOptions,
    observer: &mut dyn Observer,
) -> Result<(SimulationSummary, Recording, SimulationEnd), Error> {
    let pieces = motion.schedule.pieces().len();
    let final_time = motion.final_time;
    let mut sim = Simulator::new(energy, motion.schedule, parameters)?;
    let s = &scenario.simulation;
    let mut rec = Recording::new(record);
    let total_steps = (final_time / s.dt).round() as u64;
    observer.begin("simulating", total_steps);
    let progress_every = (total_steps / 200).max(1);
    let clock = Instant::now();
    let end = match sim.run_until_with(final_time, &mut rec, progress_every, |p| {
        observer.advance(p.step);
        if observer.stop_requested() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }) {
        Ok(RunStatus::Finished) => SimulationEnd::Finished,
        Ok(RunStatus::Stopped) => SimulationEnd::Stopped,
        Err(e) => SimulationEnd::Failed(e),
    };
    let seconds = clock.elapsed().as_secs_f64();
    observer.end();

    rec.truncate_to_finite();
    let static_tips: Vec<Pose> = solutions.iter().map(|s| s.static_tip()).collect();
    let tip_before_switch: Vec<[f64; 2]> = rec.probes.iter().map(|p| [p.tip.x, p.tip.y]).collect();
    let settled_tip_error = rec
        .probes
        .iter()
        .zip(&static_tips)
        .map(|(p, q)| (p.tip.x - q.x).hypot(p.tip.y - q.y))
        .collect();
    let mut ends: Vec<f64> = t.switch_times.iter().skip(1).copied().collect();
    ends.push(final_time);
    let settling_time = t
        .switch_times
        .iter()
        .zip(&ends)
        .zip(&static_tips)
        .map(|((&start, &end), q)| rec.settling_time(start, end + 0.5 * s.dt, [q.x, q.y], SETTLED))
        .collect();
    let mono = rec.monotonicity();
    let mut by_piece = vec![None; pieces];
    for m in &mono {
        if let Some(slot) = by_piece.get_mut(m.piece) {
            *slot = Some(m);
        }
    }
    let energy_monotone = by_piece.iter().map(|m| m.is_none_or(|m| m.non_increasing())).collect();
    let max_relative_energy_rise =
        by_piece.iter().map(|m| m.map_or(0.0, |m| m.relative_rise)).collect();
    let settled_shape_error = match (&t.grasp, solutions.first()) {
        (Some(_), Some(sol)) => planned_grasp::settled_shape_error(&rec, sol),
        _ => None,
    };
    let (final_contact_fraction, max_penetration) = match &t.grasp {
        Some(g) => {
            let n_t = rec.samples.len();
            let pen = (0..n_t)
                .map(|k| g.diagnostics(energy.arm(), rec.shape(k)).max_penetration)
                .fold(0.0, f64::max);
            // The last recorded shape: after a divergence the live state is not finite.
            let last = g.diagnostics(energy.arm(), rec.shape(n_t.saturating_sub(1)));
            (Some(last.contact_fraction), Some(pen))
        }
        None => (None, None),
    };
    let summary = SimulationSummary {
        steps: sim.steps(),
        dt: s.dt,
        final_time,
        time_reached: sim.time(),
        seconds,
        stable_dt_estimate: sim.stability().max_time_step,
        switch_times: t.switch_times.clone(),
        tip_before_switch,
        settled_tip_error,
        settling_time,
        energy_monotone,
        max_relative_energy_rise,
        final_contact_fraction,
        max_penetration,
        settled_shape_error,
    };
    Ok((summary, rec, end))
}
