//! `cargo xtask reach` and `cargo xtask grasp`: optimise the activations for each
//! target (the upper level), hand them to the simulator as a schedule of constant
//! pieces (the energy-shaping control of Proposition 2), simulate, and write what
//! happened.

use crate::PipelineError;
use crate::figures::{ActivationFigure, ArmFigure, ArmShape, EnergyFigure, Figure};
use crate::npz::{NpyArray, write_npz};
use crate::output::{write_atomic, write_json};
use crate::scenario::{DampingModel, Scenario, Task};
use crate::statics::{Parameters as ModelParameters, pose_array};
use bilevel_opt::{Grasp, Method, OptimizerOptions, Problem, Reach, Solution, optimize};
use dynamics_sim::{
    Damping, Obstacle, Parameters, RecordOptions, Recording, RunStatus, Sampling, Schedule,
    Simulator,
};
use muscle_energy::{MUSCLE_NAMES, StoredEnergy};
use rod_kinematics::Pose;
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A tip within this distance (m) of its static position counts as settled.
pub const SETTLED: f64 = 1e-3;

/// Largest rise of `H` between recorded samples of one constant piece, relative to
/// `|H|`, still counted as non-increasing (position Verlet's bounded energy error; see
/// docs/verification.md).
pub const ENERGY_RISE_TOLERANCE: f64 = 1e-9;

/// Default limit on the memory a simulation may record, bytes (2 GiB).
pub const DEFAULT_MAX_RECORDING_BYTES: u64 = 2 << 30;

/// What the caller asks for beyond the scenario.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Stop after the optimisation (no simulation).
    pub statics_only: bool,
    /// Override of `[optimizer] method`.
    pub method: Option<Method>,
    /// Largest recording (samples, shapes and their output copies) a run may make, bytes;
    /// a scenario needing more is refused before any work starts.
    pub max_recording_bytes: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { statics_only: false, method: None, max_recording_bytes: DEFAULT_MAX_RECORDING_BYTES }
    }
}

/// The memory a simulation of `scenario` records, bytes: per sample the tip and
/// energies, every node's pose, and the NPZ copies of positions and radii.
pub fn recording_bytes(scenario: &Scenario) -> u64 {
    let s = &scenario.simulation;
    let samples = (s.final_time * s.record_fps).ceil() as u64 + 2;
    let nodes = scenario.arm.elements as u64 + 1;
    samples * (128 + nodes * (3 * 8 + 4 * 8))
}

/// Progress reporting and cancellation, implemented by the command line.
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
    /// Per constant interval: whether `H` did not increase.
    pub energy_monotone: Vec<bool>,
    /// Per constant interval: largest rise of `H` between samples, relative to `|H|`.
    pub max_relative_energy_rise: Vec<f64>,
    /// Grasp only: contact fraction of the simulated arm at the end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_contact_fraction: Option<f64>,
    /// Grasp only: largest penetration of the simulated arm into the object over the
    /// recorded samples, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_penetration: Option<f64>,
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

/// A finished (or stopped) run: the summary and the files written.
#[derive(Debug)]
pub struct Outcome {
    /// `summary.json`'s content.
    pub summary: Summary,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Why the run failed after it started (outputs hold what was computed), if it did.
    pub failure: Option<String>,
}

struct Targets {
    kind: &'static str,
    problems: Vec<Problem>,
    points: Vec<Option<[f64; 2]>>,
    grasp: Option<Grasp>,
    switch_times: Vec<f64>,
}

fn targets(
    scenario: &Scenario,
    energy: &StoredEnergy,
    expected: &'static str,
) -> Result<Targets, PipelineError> {
    let task_error = |e: bilevel_opt::TaskError| PipelineError::Task(e.to_string());
    match (&scenario.task, expected) {
        (Task::Reach { targets, mu_tip, switch_times }, "reach") => {
            let problems = targets
                .iter()
                .map(|t| {
                    Problem::new(energy.clone(), Reach::new(*t, *mu_tip).map_err(task_error)?)
                        .map_err(task_error)
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Targets {
                kind: "reach",
                problems,
                points: targets.iter().map(|t| Some(*t)).collect(),
                grasp: None,
                switch_times: switch_times.clone(),
            })
        }
        (
            Task::Grasp {
                object_center, object_radius, mu_grasp, grasp_from, switch_times, ..
            },
            "grasp",
        ) => {
            let mut grasp = Grasp::paper(*object_center, *object_radius).map_err(task_error)?;
            grasp.mu_grasp = *mu_grasp;
            grasp.from_fraction = *grasp_from;
            let problem = Problem::new(energy.clone(), grasp).map_err(task_error)?;
            Ok(Targets {
                kind: "grasp",
                problems: vec![problem],
                points: vec![None],
                grasp: Some(grasp),
                switch_times: switch_times.clone(),
            })
        }
        (task, _) => Err(PipelineError::WrongTask {
            file: scenario.source.clone(),
            expected,
            found: task.kind(),
        }),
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
        Task::Grasp { object_center, object_radius, contact_stiffness, .. }
            if contact_stiffness > 0.0 =>
        {
            Some(Obstacle {
                center_x: object_center[0],
                center_y: object_center[1],
                radius: object_radius,
                stiffness: contact_stiffness,
            })
        }
        _ => None,
    }
}

fn damping(scenario: &Scenario) -> Damping {
    match scenario.damping.model {
        DampingModel::MassProportional => Damping::MassProportional { rate: scenario.damping.rate },
        DampingModel::PerLength => Damping::PerLength { gamma: scenario.damping.gamma },
    }
}

fn optimizer_options(scenario: &Scenario, run: &RunOptions) -> OptimizerOptions {
    let method =
        run.method.unwrap_or_else(|| scenario.optimizer.method.parse().unwrap_or_default());
    let mut o = OptimizerOptions::new(method);
    o.tolerance = scenario.optimizer.tolerance;
    o.step = scenario.optimizer.step;
    o.extra_starts = scenario.optimizer.extra_starts;
    if let Some(k) = scenario.optimizer.max_iterations {
        o.max_iterations = k;
    }
    o
}

fn parameters(scenario: &Scenario, options: &OptimizerOptions, t: &Targets) -> RunParameters {
    use serde_json::json;
    let mut damping = BTreeMap::new();
    match scenario.damping.model {
        DampingModel::MassProportional => {
            damping.insert("model", json!("mass-proportional"));
            damping.insert("rate", json!(scenario.damping.rate));
        }
        DampingModel::PerLength => {
            damping.insert("model", json!("per-length"));
            damping.insert("gamma", json!(scenario.damping.gamma));
        }
    }
    let optimizer = BTreeMap::from([
        ("method", json!(options.method.name())),
        ("tolerance", json!(options.tolerance)),
        ("max_iterations", json!(options.max_iterations)),
        ("step", json!(options.step)),
        ("extra_starts", json!(options.extra_starts)),
    ]);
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
        Task::Grasp { object_center, object_radius, mu_grasp, grasp_from, .. } => {
            task.insert("object_center", json!(object_center));
            task.insert("object_radius", json!(object_radius));
            task.insert("mu_grasp", json!(mu_grasp));
            task.insert("grasp_from", json!(grasp_from));
            task.insert("contact_stiffness", json!(contact_stiffness(scenario)));
        }
        Task::Statics { .. } | Task::Workspace { .. } => {}
    }
    RunParameters {
        model: ModelParameters { arm: scenario.arm.clone(), muscles: scenario.muscles },
        damping,
        optimizer,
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

/// Runs the scenario in `scenario_path` as task `kind` (`"reach"` or `"grasp"`) and
/// writes everything into `out_dir`.
pub fn run_file(
    kind: &'static str,
    scenario_path: &Path,
    out_dir: &Path,
    run: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome, PipelineError> {
    let scenario = Scenario::load(scenario_path)?;
    run_scenario(kind, &scenario, out_dir, run, observer)
}

/// Runs `scenario` as task `kind` and writes everything into `out_dir`.
pub fn run_scenario(
    kind: &'static str,
    scenario: &Scenario,
    out_dir: &Path,
    run: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome, PipelineError> {
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let t = targets(scenario, &energy, kind)?;
    let options = optimizer_options(scenario, run);
    let params = parameters(scenario, &options, &t);
    // Refuse an unstable time step before the optimisation, not after it.
    let simulator_parameters = Parameters {
        time_step: scenario.simulation.dt,
        damping: damping(scenario),
        allow_unstable_time_step: scenario.simulation.allow_unstable_time_step,
        obstacle: obstacle(scenario),
        ..Parameters::default()
    };
    if !run.statics_only {
        let rest = muscle_energy::Activations::zeros(energy.muscle_count(), energy.elements());
        Simulator::new(&energy, Schedule::constant(rest), simulator_parameters).map_err(|e| {
            PipelineError::Simulation(format!(
                "scenario {}: field `simulation.dt` = {} s: {e} (set simulation.allow_unstable_time_step = true to run anyway)",
                scenario.source.display(),
                scenario.simulation.dt
            ))
        })?;
        let bytes = recording_bytes(scenario);
        if bytes > run.max_recording_bytes {
            let s = &scenario.simulation;
            return Err(PipelineError::Resources(format!(
                "scenario {}: the simulation would take {} steps and record {:.2} GiB ({} samples of {} nodes at simulation.record_fps = {} 1/s over simulation.final_time = {} s), above the limit of {:.2} GiB; lower record_fps or final_time, or raise the limit with --max-recording-gib",
                scenario.source.display(),
                (s.final_time / s.dt).round() as u64,
                bytes as f64 / (1u64 << 30) as f64,
                (s.final_time * s.record_fps).ceil() as u64 + 1,
                scenario.arm.elements + 1,
                s.record_fps,
                s.final_time,
                run.max_recording_bytes as f64 / (1u64 << 30) as f64,
            )));
        }
    }

    let clock = Instant::now();
    observer.begin("optimising", t.problems.len() as u64);
    let mut solutions = Vec::with_capacity(t.problems.len());
    let mut status = String::from("complete");
    for (k, problem) in t.problems.iter().enumerate() {
        if observer.stop_requested() {
            status =
                format!("interrupted while optimising (target {} of {})", k + 1, t.problems.len());
            break;
        }
        solutions.push(
            optimize(problem, &options)
                .map_err(|e| PipelineError::Optimization { target: k, message: e.to_string() })?,
        );
        observer.advance(k as u64 + 1);
    }
    observer.end();
    let mut timing =
        Timing { optimization_seconds: clock.elapsed().as_secs_f64(), ..Timing::default() };
    let mut summary = Summary {
        task: t.kind,
        status,
        object: t.grasp.map(|g| ObjectSummary {
            center: [g.disc().center.x, g.disc().center.y],
            radius: g.disc().radius,
        }),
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
    if !run.statics_only && solutions.len() == t.problems.len() {
        let clock = Instant::now();
        let (sim_summary, rec, end) =
            simulate(scenario, &energy, &solutions, &t, simulator_parameters, observer)?;
        timing.simulation_seconds = clock.elapsed().as_secs_f64();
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

    let clock = Instant::now();
    let mut files = write_outputs(out_dir, &summary, &solutions, &t, &energy, recording.as_ref())?;
    timing.output_seconds = clock.elapsed().as_secs_f64();
    summary.timing = timing;
    files.push(write_json(out_dir, "summary.json", &summary)?);
    Ok(Outcome { summary, files, failure })
}

/// How a simulation ended.
enum SimulationEnd {
    Finished,
    Stopped,
    /// It diverged or was refused mid-run; the recording holds what came before.
    Failed(String),
}

fn simulate(
    scenario: &Scenario,
    energy: &StoredEnergy,
    solutions: &[Solution],
    t: &Targets,
    parameters: Parameters,
    observer: &mut dyn Observer,
) -> Result<(SimulationSummary, Recording, SimulationEnd), PipelineError> {
    let sim_err = |e: dynamics_sim::SimError| PipelineError::Simulation(e.to_string());
    let pieces = t
        .switch_times
        .iter()
        .zip(solutions)
        .map(|(&at, s)| (at, 0.0, s.activations.clone()))
        .collect();
    let schedule = Schedule::from_pieces(pieces).map_err(sim_err)?;
    let mut sim = Simulator::new(energy, schedule, parameters).map_err(sim_err)?;
    let s = &scenario.simulation;
    let mut probe_times: Vec<f64> = t.switch_times.iter().skip(1).copied().collect();
    probe_times.push(s.final_time);
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::Rate(s.record_fps),
        shape: true,
        probe_times,
    });
    let total_steps = (s.final_time / s.dt).round() as u64;
    observer.begin("simulating", total_steps);
    let progress_every = (total_steps / 200).max(1);
    let clock = Instant::now();
    let end = match sim.run_until_with(s.final_time, &mut rec, progress_every, |p| {
        observer.advance(p.step);
        if observer.stop_requested() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }) {
        Ok(RunStatus::Finished) => SimulationEnd::Finished,
        Ok(RunStatus::Stopped) => SimulationEnd::Stopped,
        Err(e) => SimulationEnd::Failed(e.to_string()),
    };
    let seconds = clock.elapsed().as_secs_f64();
    observer.end();

    // A diverging run may have sampled the arm on its way to infinity: keep only the
    // samples before the first non-finite number, so no output file holds one.
    let finite = |x: &dynamics_sim::Sample| {
        let e = &x.energy;
        [x.tip.x, x.tip.y, x.tip.theta, e.total(), e.kinetic(), e.potential]
            .iter()
            .all(|v| v.is_finite())
    };
    let per = rec.radii.len();
    let valid = (0..rec.samples.len())
        .take_while(|&k| {
            finite(&rec.samples[k])
                && rec.shape(k).iter().all(|p| p.x.is_finite() && p.y.is_finite())
        })
        .count();
    rec.samples.truncate(valid);
    rec.shapes.truncate(valid * per);
    rec.probes.retain(|p| p.tip.x.is_finite() && p.tip.y.is_finite());
    let static_tips: Vec<Pose> = solutions.iter().map(|s| s.static_tip()).collect();
    let tip_before_switch: Vec<[f64; 2]> = rec.probes.iter().map(|p| [p.tip.x, p.tip.y]).collect();
    let settled_tip_error = rec
        .probes
        .iter()
        .zip(&static_tips)
        .map(|(p, q)| (p.tip.x - q.x).hypot(p.tip.y - q.y))
        .collect();
    let mut ends: Vec<f64> = t.switch_times.iter().skip(1).copied().collect();
    ends.push(s.final_time);
    let settling_time = t
        .switch_times
        .iter()
        .zip(&ends)
        .zip(&static_tips)
        .map(|((&start, &end), q)| {
            let within: Vec<_> = rec
                .samples
                .iter()
                .filter(|x| x.time > start && x.time <= end + 0.5 * s.dt)
                .collect();
            let last_out =
                within.iter().rposition(|x| (x.tip.x - q.x).hypot(x.tip.y - q.y) > SETTLED);
            match last_out {
                None => within.first().map(|x| x.time - start),
                Some(k) if k + 1 < within.len() => Some(within[k + 1].time - start),
                Some(_) => None,
            }
        })
        .collect();
    let mono = rec.monotonicity();
    let energy_monotone = (0..solutions.len())
        .map(|k| {
            mono.iter()
                .find(|m| m.piece == k)
                .is_none_or(|m| m.relative_rise <= ENERGY_RISE_TOLERANCE)
        })
        .collect();
    let max_relative_energy_rise = (0..solutions.len())
        .map(|k| mono.iter().find(|m| m.piece == k).map_or(0.0, |m| m.relative_rise))
        .collect();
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
        final_time: s.final_time,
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
    };
    Ok((summary, rec, end))
}

fn write_outputs(
    dir: &Path,
    summary: &Summary,
    solutions: &[Solution],
    t: &Targets,
    energy: &StoredEnergy,
    rec: Option<&Recording>,
) -> Result<Vec<PathBuf>, PipelineError> {
    let arm = energy.arm();
    let mut files = Vec::new();
    // activations.csv
    let mut csv = String::from("s_m");
    for k in 0..solutions.len() {
        for name in MUSCLE_NAMES {
            csv.push_str(&format!(",{}_{}", name, k + 1));
        }
    }
    csv.push('\n');
    for j in 0..arm.elements {
        csv.push_str(&format!("{:.9}", arm.element_s(j)));
        for sol in solutions {
            for a in sol.activations.element(j) {
                csv.push_str(&format!(",{a:.12}"));
            }
        }
        csv.push('\n');
    }
    files.push(write_atomic(dir, "activations.csv", csv.as_bytes())?);

    let radii = arm.node_radii();
    let shapes: Vec<ArmShape> = solutions
        .iter()
        .enumerate()
        .map(|(k, sol)| ArmShape {
            nodes: sol.equilibrium.poses.iter().map(pose_array).collect(),
            radii: radii.clone(),
            activations: (0..arm.elements)
                .map(|j| {
                    let a = sol.activations.element(j);
                    [a[0], a[1], a[2]]
                })
                .collect(),
            label: format!("target {}", k + 1),
        })
        .collect();
    let mut arm_fig = ArmFigure {
        title: match t.kind {
            "grasp" => {
                "Grasp: static arm, activations (red LM_t, blue LM_b, green TM) and motion".into()
            }
            _ => {
                "Reach: static arms, activations (red LM_t, blue LM_b, green TM) and motion".into()
            }
        },
        targets: t.points.iter().flatten().copied().collect(),
        object: summary.object.as_ref().map(|o| (o.center, o.radius)),
        shapes,
        snapshots: Vec::new(),
    };
    let act_fig = ActivationFigure {
        title: "Optimal activations along the arm".into(),
        s: (0..arm.elements).map(|j| arm.element_s(j)).collect(),
        sets: solutions
            .iter()
            .enumerate()
            .map(|(k, sol)| {
                let label = match t.points[k] {
                    Some(p) => format!("target {} ({:.2}, {:.2}) m", k + 1, p[0], p[1]),
                    None => "grasp".to_string(),
                };
                (
                    label,
                    [
                        sol.activations.profile(0),
                        sol.activations.profile(1),
                        sol.activations.profile(2),
                    ],
                )
            })
            .collect(),
    };
    if let Some(rec) = rec {
        let n_t = rec.samples.len();
        // trajectory.csv
        let mut traj = String::from("t_s,tip_x_m,tip_y_m,tip_theta_rad,H_J,T_J,V_J\n");
        for x in &rec.samples {
            traj.push_str(&format!(
                "{:.6},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}\n",
                x.time,
                x.tip.x,
                x.tip.y,
                x.tip.theta,
                x.energy.total(),
                x.energy.kinetic(),
                x.energy.potential
            ));
        }
        files.push(write_atomic(dir, "trajectory.csv", traj.as_bytes())?);
        // shapes.npz in PyElastica's layout, one rod.
        let n_nodes = arm.elements + 1;
        let time = rec.times();
        let pos = rec.position_collection();
        let rad = rec.radius_collection();
        files.push(write_npz(
            dir,
            "shapes.npz",
            &[
                NpyArray { name: "time", shape: vec![n_t], data: &time },
                NpyArray {
                    name: "position_collection",
                    shape: vec![1, n_t, 3, n_nodes],
                    data: &pos,
                },
                NpyArray { name: "radius_collection", shape: vec![1, n_t, n_nodes], data: &rad },
            ],
        )?);
        let stride = (n_t / 24).max(1);
        arm_fig.snapshots = (0..n_t)
            .step_by(stride)
            .map(|k| rec.shape(k).iter().map(|p| [p.x, p.y]).collect())
            .collect();
        let energy_fig = EnergyFigure {
            title: "Energy H = T + V_h(α) of the simulated arm; activation switches marked".into(),
            t: time,
            h: rec.hamiltonian(),
            kinetic: rec.samples.iter().map(|x| x.energy.kinetic()).collect(),
            switches: t.switch_times.iter().skip(1).copied().collect(),
        };
        files.extend(crate::figures::save(&Figure::Energy(&energy_fig), dir, "energy")?);
    }
    files.extend(crate::figures::save(&Figure::Arm(&arm_fig), dir, "arm")?);
    files.extend(crate::figures::save(&Figure::Activations(&act_fig), dir, "activations")?);
    Ok(files)
}
