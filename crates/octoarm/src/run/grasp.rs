//! The physical grasp: with the object in the simulation (`contact_stiffness > 0`) the arm
//! cannot pass through it, so the optimal static grasp is not switched on at once (the
//! straightening arm would sweep into the object and stick on its near side) but reached
//! by bilevel-opt's [`GraspPlan`]: a reach that keeps clear of the object, then a bend
//! travelling along it to the tip, as ramped, then held, activations (Proposition 2
//! holds in every hold). With `contact_stiffness = 0` (the paper's ghost object) the
//! grasp activations are applied at the scenario's switch time, as for a reach.

use crate::Error;
use crate::run::statics::pose_array;
use crate::scenario::{Scenario, Task};
use bilevel_opt::{Grasp, GraspPlan, PlanOptions, Solution};
use dynamics_sim::{Recording, Schedule};
use muscle_energy::{MUSCLE_NAMES, StoredEnergy};
use serde::Serialize;
use std::collections::BTreeMap;

/// The grasp and the plan options of `scenario` when it is a grasp with the object in the
/// simulation, else `None`.
pub(crate) fn planned(scenario: &Scenario) -> Option<(Grasp, PlanOptions)> {
    match scenario.task {
        Task::Grasp { grasp, contact_stiffness, .. } if contact_stiffness > 0.0 => {
            Some((grasp, PlanOptions::default()))
        }
        _ => None,
    }
}

/// The longest simulated time of `scenario`, s: its `final_time`, or for a planned grasp
/// the longest plan its options allow (the plan itself is known only after the
/// optimisation; this bound lets a too-large recording be refused before it).
pub(crate) fn longest_simulated_time(scenario: &Scenario) -> f64 {
    match planned(scenario) {
        Some((_, options)) => GraspPlan::longest_duration(&options),
        None => scenario.simulation.final_time,
    }
}

/// `summary.json`'s `plan`: how the arm is brought from rest to the static grasp.
#[derive(Clone, Debug, Serialize)]
pub struct PlanSummary {
    /// The stages in time order; the last one holds the optimal grasp activations.
    pub stages: Vec<StageSummary>,
    /// When the last stage's settling hold ends (the simulated time), s.
    pub final_time: f64,
    /// Whether every sampled static equilibrium along the plan stays out of the object
    /// (within the plan's tolerance of the grasp's own smallest gap).
    pub clears_statically: bool,
    /// Smallest gap between the arm's surface and the object over the sampled static
    /// equilibria of every ramp, m (negative: penetration of the contact-free statics).
    pub min_static_gap: f64,
    /// Wall time of building the plan (its static checks included), s.
    pub seconds: f64,
}

/// One stage: from `start` the activations ramp, over `ramp` seconds, from the previous
/// stage's to these, then are held until the next stage starts.
#[derive(Clone, Debug, Serialize)]
pub struct StageSummary {
    /// `"reach"` (the front travels to the first contact) or `"wrap"` (along the object).
    pub kind: &'static str,
    /// When the ramp begins (a switch time), s.
    pub start: f64,
    /// The ramp's duration, s.
    pub ramp: f64,
    /// Arc length up to which the grasp's activations are on, m.
    pub front: f64,
    /// The activations held after the ramp, per muscle (N values each, base first).
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// The static tip `[x, y, θ]` (m, m, rad) of the held activations.
    pub static_tip: [f64; 3],
    /// The static shape of the held activations: every nodal pose `[x, y, θ]`, base first.
    pub static_shape: Vec<[f64; 3]>,
    /// Smallest gap to the object over the static equilibria sampled along the ramp, m.
    pub min_static_gap: f64,
}

/// The plan from rest to `solution`, the optimal grasp of `grasp`.
pub(crate) fn plan(
    energy: &StoredEnergy,
    grasp: &Grasp,
    solution: &Solution,
    options: &PlanOptions,
) -> Result<GraspPlan, Error> {
    Ok(GraspPlan::new(energy, grasp.disc(), &solution.activations, options)?)
}

/// The plan's activations over time.
pub(crate) fn schedule(plan: &GraspPlan, energy: &StoredEnergy) -> Result<Schedule, Error> {
    Ok(Schedule::from_pieces(plan.pieces(energy.muscle_count(), energy.elements()))?)
}

/// `plan`, built in `took`, as `summary.json` shows it.
pub(crate) fn plan_summary(
    plan: &GraspPlan,
    energy: &StoredEnergy,
    took: std::time::Duration,
) -> PlanSummary {
    let touch = plan.first_contact();
    let stages = plan
        .stages
        .iter()
        .map(|s| StageSummary {
            kind: if s.front <= touch { "reach" } else { "wrap" },
            start: s.start,
            ramp: s.ramp,
            front: s.front,
            activations: MUSCLE_NAMES
                .iter()
                .enumerate()
                .take(energy.muscle_count())
                .map(|(m, n)| (*n, s.activations.profile(m)))
                .collect(),
            static_tip: pose_array(s.shape.last().expect("a shape has N + 1 ≥ 3 nodes")),
            static_shape: s.shape.iter().map(pose_array).collect(),
            min_static_gap: s.min_gap,
        })
        .collect();
    PlanSummary {
        stages,
        final_time: plan.final_time,
        clears_statically: plan.clears(),
        min_static_gap: plan.min_gap(),
        seconds: took.as_secs_f64(),
    }
}

/// Largest distance of a node of the last recorded shape from `solution`'s static shape, m.
pub(crate) fn settled_shape_error(rec: &Recording, solution: &Solution) -> Option<f64> {
    let last = rec.samples.len().checked_sub(1)?;
    let error = rec
        .shape(last)
        .iter()
        .zip(&solution.equilibrium.poses)
        .map(|(a, b)| (a.position() - b.position()).norm())
        .fold(0.0, f64::max);
    Some(error)
}
