//! The 3D grasp: COOMM's cylinder (or the scenario's) grasped on the spatial arm's statics
//! (bilevel_opt::spatial::SpatialGrasp, from `α = 0`), then simulated. With the object in
//! the simulation (`contact_stiffness > 0`) the arm follows bilevel-opt's
//! [`SpatialGraspPlan`]: a reach to the first contact, then a bend travelling along the
//! object to the tip, as ramped, then held, activations (Proposition 2 holds in every
//! hold); with `contact_stiffness = 0` (the paper's ghost object) the optimum is ramped in
//! from rest over `[task] ramp`, as COOMM does.

use super::simulate3d::{SpatialSimulationReport, check_spatial_run, simulate_spatial};
use super::statics3d::{GroupParameters, SpatialParameters};
use super::task::{CostSummary, OptimizerSummary};
use super::{Observer, RunOptions};
use crate::Error;
use crate::scenario::SpatialGraspScenario;
use bilevel_opt::grasp_plan::PlanOptions;
use bilevel_opt::spatial::{
    SpatialGrasp, SpatialGraspDiagnostics, SpatialGraspPlan, SpatialProblem, SpatialProblemError,
    SpatialSolution, optimize_spatial,
};
use dynamics_sim::Schedule;
use muscle_energy::Activations;
use muscle_energy::spatial::SpatialEnergy;
use rod_kinematics::spatial::SpatialPose;
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// What `summary.json` of a 3D grasp holds.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialGraspSummary {
    /// `"grasp"`.
    pub task: &'static str,
    /// How the run ended.
    pub status: String,
    /// The object.
    pub object: CylinderSummary,
    /// The optimum (one).
    pub solutions: Vec<SpatialGraspSolutionSummary>,
    /// Wall time of the optimisation, s.
    pub optimization_seconds: f64,
    /// How the arm is brought to the grasp with the object in the simulation (absent for
    /// the ghost object and with `--statics-only`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<SpatialPlanSummary>,
    /// The simulation (absent with `--statics-only`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SpatialGraspSimulationSummary>,
    /// The model, the cost's weights and the optimiser used.
    pub parameters: SpatialGraspParameters,
}

/// The cylinder.
#[derive(Clone, Debug, Serialize)]
pub struct CylinderSummary {
    /// `"cylinder"`.
    pub kind: &'static str,
    /// Centre `[x, y, z]`, m.
    pub center: [f64; 3],
    /// Unit axis `[x, y, z]`.
    pub axis: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Length, m.
    pub length: f64,
    /// Penalty stiffness in the simulation, N/m² (0: a ghost, in the cost only).
    pub contact_stiffness: f64,
}

/// The optimal grasp.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialGraspSolutionSummary {
    /// The optimal activations per group (N values each, base first).
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// The static tip `[x, y, z]` the activations produce, m.
    pub static_tip: [f64; 3],
    /// The static shape: every node's position `[x, y, z]`, m, base first.
    pub static_shape: Vec<[f64; 3]>,
    /// `J` and its parts, m.
    pub cost: CostSummary,
    /// How the optimiser went.
    pub optimizer: OptimizerSummary,
    /// How the static optimum holds the object.
    pub diagnostics: DiagnosticsSummary,
    /// Elements where the statics' `Q` is not positive definite at the optimum.
    pub indefinite_elements: Vec<usize>,
}

/// bilevel-opt's [`SpatialGraspDiagnostics`] as `summary.json` shows them.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct DiagnosticsSummary {
    /// Share of the grasping part within 2 mm of the surface (or in it), in [0, 1].
    pub contact_fraction: f64,
    /// Largest penetration over every node but the base, m.
    pub max_penetration: f64,
    /// Angle about the axis swept by the contact part, rad.
    pub wrap_angle: f64,
    /// First arc length in contact, m (`null`: none).
    pub first_contact_s: Option<f64>,
    /// Smallest surface gap, m (negative: penetration).
    pub min_gap: f64,
}

impl From<SpatialGraspDiagnostics> for DiagnosticsSummary {
    fn from(d: SpatialGraspDiagnostics) -> Self {
        Self {
            contact_fraction: d.contact_fraction,
            max_penetration: d.max_penetration,
            wrap_angle: d.wrap_angle,
            first_contact_s: d.first_contact_s,
            min_gap: d.min_gap,
        }
    }
}

/// `summary.json`'s `plan`.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialPlanSummary {
    /// The stages in time order; the last one holds the optimal grasp activations.
    pub stages: Vec<SpatialStageSummary>,
    /// The switch times: when each stage's ramp begins, s.
    pub switch_times: Vec<f64>,
    /// When the last stage's settling hold ends (the simulated time), s.
    pub final_time: f64,
    /// Arc length of the grasp's first node touching the object, m: where the reach ends.
    pub first_contact: f64,
    /// Whether every sampled static equilibrium along the plan stays out of the object
    /// (within the plan's tolerance of the grasp's own smallest gap).
    pub clears_statically: bool,
    /// Smallest gap over the sampled static equilibria of every ramp, m.
    pub min_static_gap: f64,
    /// Smallest gap between the arm at rest (where the plan starts) and the object, m:
    /// negative when the object cuts the straight arm, which then starts inside it.
    pub rest_gap: f64,
    /// Wall time of building the plan (its static checks included), s.
    pub seconds: f64,
}

/// One stage: from `start` the activations ramp over `ramp` seconds from the previous
/// stage's to these, then are held until the next stage starts.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialStageSummary {
    /// `"reach"` (the front travels to the first contact) or `"wrap"` (along the object).
    pub kind: &'static str,
    /// When the ramp begins, s.
    pub start: f64,
    /// The ramp's duration, s.
    pub ramp: f64,
    /// Arc length up to which the grasp's activations are on, m.
    pub front: f64,
    /// The activations held after the ramp, per group (N values each, base first).
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// The static tip `[x, y, z]` of the held activations, m.
    pub static_tip: [f64; 3],
    /// The static shape of the held activations: every node's `[x, y, z]`, m.
    pub static_shape: Vec<[f64; 3]>,
    /// Smallest gap over the static equilibria sampled along the ramp, m.
    pub min_static_gap: f64,
}

/// The simulated grasp.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialGraspSimulationSummary {
    /// `"finished"`, `"stopped"` (asked to) or `"diverged"`.
    pub status: &'static str,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Simulated time asked for, s.
    pub final_time: f64,
    /// Simulated time reached, s.
    pub time_reached: f64,
    /// Wall time of the simulation, s.
    pub seconds: f64,
    /// The largest time step accepted for this arm with the contact (the stability
    /// bound), s.
    pub stable_dt_estimate: f64,
    /// Whether the object pushed back (`contact_stiffness > 0`).
    pub contact: bool,
    /// Contact fraction of the last recorded shape (as the static diagnostics measure it).
    pub final_contact_fraction: f64,
    /// Largest penetration of any node into the object over every recorded shape, m.
    pub max_penetration: f64,
    /// Distance of the last recorded tip from the static grasp's tip, m.
    pub settled_tip_error: f64,
    /// Largest distance of a node of the last recorded shape from the static grasp, m.
    pub settled_shape_error: f64,
    /// Per hold of the schedule (each stage after its ramp): whether `H` did not rise
    /// between recorded samples.
    pub energy_monotone: Vec<bool>,
    /// Per hold: largest rise of `H` between samples, relative to `|H|`.
    pub max_relative_energy_rise: Vec<f64>,
    /// Damping decay rates (translational, bending, twist), 1/s.
    pub damping_rates: [f64; 3],
    /// Whether COOMM's water drag acted.
    pub drag: bool,
    /// Why the run stopped early, if it diverged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The parameters a 3D grasp used.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialGraspParameters {
    /// The arm and its muscles.
    pub model: SpatialParameters,
    /// The cost's weights: `mu_grasp` (1/m), `xi` (1/m²), `smoothing` (m), `mu_turn`,
    /// `grasp_from` (fraction of L0).
    pub grasp: BTreeMap<&'static str, f64>,
    /// `[simulation]`: dt, record_fps (s, 1/s); the ghost object's ramp (s).
    pub simulation: BTreeMap<&'static str, f64>,
    /// `[optimizer]`: method, tolerance, max_iterations, step.
    pub optimizer: BTreeMap<&'static str, serde_json::Value>,
}

/// A 3D grasp: the summary, and what the files and figures are made from.
#[derive(Clone, Debug)]
pub struct SpatialGraspReport {
    /// What `summary.json` holds.
    pub summary: SpatialGraspSummary,
    /// The optimum.
    pub solution: SpatialSolution,
    /// The plan (object in the simulation, not `--statics-only`).
    pub plan: Option<SpatialGraspPlan>,
    /// The arm's stored energy.
    pub energy: SpatialEnergy,
    /// The simulation, with its recording (none with `--statics-only`).
    pub simulation: Option<SpatialSimulationReport>,
}

fn positions(poses: &[SpatialPose]) -> Vec<[f64; 3]> {
    poses.iter().map(|p| p.position.into()).collect()
}

fn per_group(energy: &SpatialEnergy, a: &Activations) -> BTreeMap<&'static str, Vec<f64>> {
    energy.groups().iter().enumerate().map(|(g, group)| (group.name, a.profile(g))).collect()
}

/// Optimises the grasp of `scenario` and (unless `options.statics_only`) plans and
/// simulates it, reporting progress to `observer`. A too-large recording or an unstable
/// time step is refused before any work (for a planned grasp, against the longest plan
/// its options allow).
pub fn grasp3d(
    scenario: &SpatialGraspScenario,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SpatialGraspReport, Error> {
    let energy = scenario.energy()?;
    let plan_options = PlanOptions::default();
    let mut dynamics = scenario.dynamics;
    if scenario.planned() {
        dynamics.simulation.final_time = SpatialGraspPlan::longest_duration(&plan_options);
    }
    if !options.statics_only {
        check_spatial_run(&energy, &[0.0], &dynamics, &scenario.source, options)?;
    }
    let grasp = scenario.grasp;
    let problem = SpatialProblem::new(energy.clone(), grasp).map_err(|e| match e {
        SpatialProblemError::Task(source) => Error::Task { target: 0, source },
        SpatialProblemError::UnknownGroup { .. } => {
            unreachable!("a grasp scenario frees every group")
        }
    })?;
    let clock = Instant::now();
    observer.begin("optimising", 1);
    let solution = optimize_spatial(&problem, &scenario.optimizer)
        .map_err(|source| Error::SpatialOptimization { target: 0, source })?;
    observer.advance(1);
    observer.end();
    let optimization_seconds = clock.elapsed().as_secs_f64();
    let arm = energy.arm();
    let statics = grasp.diagnostics(arm, &solution.equilibrium.poses);
    let r = &solution.report;
    let solution_summary = SpatialGraspSolutionSummary {
        activations: per_group(&energy, &solution.activations),
        static_tip: solution.equilibrium.tip().position.into(),
        static_shape: positions(&solution.equilibrium.poses),
        cost: CostSummary {
            total: solution.cost.total,
            activation: solution.cost.activation,
            task: solution.cost.task,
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
        diagnostics: statics.into(),
        indefinite_elements: solution.equilibrium.indefinite_elements.clone(),
    };
    let optimised = format!(
        "optimised the grasp on the 3D arm's statics ({}; static contact fraction {:.3})",
        if r.converged { "converged" } else { "not converged" },
        statics.contact_fraction
    );
    let (mut status, mut plan, mut plan_summary, mut simulation, mut simulated) =
        (format!("{optimised}; no simulation (--statics-only)"), None, None, None, None);
    if !options.statics_only {
        let groups = energy.group_count();
        let schedule = if scenario.planned() {
            let clock = Instant::now();
            let p = SpatialGraspPlan::new(
                &energy,
                &grasp.cylinder,
                &solution.activations,
                &plan_options,
            )?;
            plan_summary = Some(summarise_plan(&p, &energy, clock.elapsed().as_secs_f64()));
            dynamics.simulation.final_time = p.final_time;
            let schedule = Schedule::from_pieces(p.pieces(groups, energy.elements()))?;
            plan = Some(p);
            schedule
        } else {
            let rest = Activations::zeros(groups, energy.elements());
            Schedule::from_pieces(vec![
                (0.0, 0.0, rest),
                (0.0, scenario.ramp, solution.activations.clone()),
            ])?
        };
        let report = simulate_spatial(
            &energy,
            scenario.preset,
            schedule,
            &dynamics,
            &scenario.source,
            options,
            observer,
        )?;
        let sim = summarise_simulation(&report, &grasp, &solution, scenario.planned());
        status = match sim.status {
            "finished" => format!(
                "{optimised}; simulated to t = {:.3} s: final contact fraction {:.3}, deepest {:.3e} m",
                sim.time_reached, sim.final_contact_fraction, sim.max_penetration
            ),
            other => format!("{optimised}; simulation {other} at t = {:.4} s", sim.time_reached),
        };
        simulation = Some(sim);
        simulated = Some(report);
    }
    let c = &grasp.cylinder;
    let o = &scenario.optimizer;
    let summary = SpatialGraspSummary {
        task: "grasp",
        status,
        object: CylinderSummary {
            kind: "cylinder",
            center: c.center.into(),
            axis: c.axis.into(),
            radius: c.radius,
            length: c.length,
            contact_stiffness: scenario.contact_stiffness,
        },
        solutions: vec![solution_summary],
        optimization_seconds,
        plan: plan_summary,
        simulation,
        parameters: SpatialGraspParameters {
            model: SpatialParameters {
                dimension: 3,
                preset: scenario.preset.name(),
                arm: scenario.arm.clone(),
                groups: energy.groups().iter().map(GroupParameters::of).collect(),
            },
            grasp: BTreeMap::from([
                ("mu_grasp", grasp.mu_grasp),
                ("xi", grasp.xi),
                ("smoothing", grasp.smoothing),
                ("mu_turn", grasp.mu_turn),
                ("grasp_from", grasp.from_fraction),
            ]),
            simulation: BTreeMap::from([
                ("dt", scenario.dynamics.simulation.dt),
                ("record_fps", scenario.dynamics.simulation.record_fps),
                ("ghost_ramp", scenario.ramp),
            ]),
            optimizer: BTreeMap::from([
                ("method", o.method.name().into()),
                ("tolerance", o.tolerance.into()),
                ("max_iterations", o.max_iterations.into()),
                ("step", o.step.into()),
            ]),
        },
    };
    Ok(SpatialGraspReport { summary, solution, plan, energy, simulation: simulated })
}

fn summarise_plan(
    plan: &SpatialGraspPlan,
    energy: &SpatialEnergy,
    seconds: f64,
) -> SpatialPlanSummary {
    let touch = plan.first_contact();
    SpatialPlanSummary {
        stages: plan
            .stages
            .iter()
            .map(|s| SpatialStageSummary {
                kind: if s.front <= touch { "reach" } else { "wrap" },
                start: s.start,
                ramp: s.ramp,
                front: s.front,
                activations: per_group(energy, &s.activations),
                static_tip: s.shape.last().expect("N + 1 ≥ 3 poses").position.into(),
                static_shape: positions(&s.shape),
                min_static_gap: s.min_gap,
            })
            .collect(),
        switch_times: plan.stages.iter().map(|s| s.start).collect(),
        final_time: plan.final_time,
        first_contact: touch,
        clears_statically: plan.clears(),
        min_static_gap: plan.min_gap(),
        rest_gap: plan.rest_gap(),
        seconds,
    }
}

/// The simulation measured against the static grasp `solution` of `grasp`.
fn summarise_simulation(
    report: &SpatialSimulationReport,
    grasp: &SpatialGrasp,
    solution: &SpatialSolution,
    contact: bool,
) -> SpatialGraspSimulationSummary {
    let (s, rec) = (&report.summary, &report.recording);
    let arm = report.energy.arm();
    let nodes = arm.elements + 1;
    let shapes = rec.shapes.len() / nodes;
    let max_penetration = (0..shapes)
        .map(|k| grasp.diagnostics(arm, &rec.shapes[k * nodes..(k + 1) * nodes]).max_penetration)
        .fold(0.0, f64::max);
    let last = shapes.checked_sub(1).map(|k| &rec.shapes[k * nodes..(k + 1) * nodes]);
    let target = &solution.equilibrium.poses;
    let (final_contact_fraction, settled_tip_error, settled_shape_error) = match last {
        Some(last) => (
            grasp.diagnostics(arm, last).contact_fraction,
            (last[nodes - 1].position - target[nodes - 1].position).norm(),
            last.iter()
                .zip(target)
                .map(|(a, b)| (a.position - b.position).norm())
                .fold(0.0, f64::max),
        ),
        None => (0.0, f64::NAN, f64::NAN),
    };
    // The holds: every piece after the opening rest one (the ghost's single piece, the
    // plan's stages).
    let holds = 1..s.energy_monotone.len();
    SpatialGraspSimulationSummary {
        status: s.status,
        steps: s.steps,
        dt: s.dt,
        final_time: s.final_time,
        time_reached: s.time_reached,
        seconds: s.seconds,
        stable_dt_estimate: s.stable_dt_estimate,
        contact,
        final_contact_fraction,
        max_penetration,
        settled_tip_error,
        settled_shape_error,
        energy_monotone: s.energy_monotone[holds.clone()].to_vec(),
        max_relative_energy_rise: s.max_relative_energy_rise[holds].to_vec(),
        damping_rates: s.damping_rates,
        drag: s.drag,
        failure: s.failure.clone(),
    }
}
