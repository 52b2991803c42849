//! How the 3D arm gets from rest to a static grasp of a cylinder without passing through
//! it: reach, then a bend that travels along the object to the tip, as a schedule of
//! ramped, then held, activations (the planar plan of `crate::grasp_plan`, in space).
//!
//! The 3D statics is pointwise too (`P(w_j; α_j) = 0` in each element), so activating the
//! grasp's activations `α*` on `s < s_k` only and leaving `α = 0` beyond gives, exactly,
//! the grasp's shape on `s < s_k` continued by the straight tangent at `s_k` (a rest
//! element is straight and untwisted in its own frame).
//!
//! - Reach: the front goes from the base to `s_c`, the first node of the grasp touching
//!   the cylinder, in one or a few steps; the arm ends on the grasp's approach with its
//!   distal part straight along the tangent at `s_c`.
//! - Wrap: each further stage moves the front along the grasp towards the tip; the arm
//!   beyond the front is the straight tangent of the grasp's shape, which lays itself onto
//!   the object instead of sweeping into it.
//!
//! Between ramps the activations are held, so Proposition 2 (`H` non-increasing) holds in
//! each hold. The static family along every ramp is sampled and its smallest gap to the
//! cylinder reported ([`SpatialStage::min_gap`], [`SpatialGraspPlan::clears`]): a plan
//! that would cut through the object is visible, not assumed away. Of the candidate
//! reaches (1, 3 or 6 steps) the plan keeps the one that clears and keeps furthest from
//! the object before it touches (the moving arm lags its static family), or, if none
//! clears, the one that comes closest.
//!
//! Every plan starts from rest, the straight arm along `d3`: an object that cuts the
//! straight arm is entered at `t = 0`, whatever the schedule. The plan reports that gap
//! ([`SpatialGraspPlan::rest_gap`]) so such a placement is told apart from a schedule that
//! cuts.

use crate::grasp_plan::{PlanError, PlanOptions, check};
use muscle_energy::Activations;
use muscle_energy::spatial::SpatialEnergy;
use rod_kinematics::spatial::{Cylinder, SpatialPose};
use statics_solver::spatial::{SpatialStaticsError, solve_spatial};

/// Bad plan options or inputs, or statics that failed along the plan.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpatialPlanError {
    /// An option out of range.
    #[error("plan option `{name}` = {value}: {allowed}")]
    Options {
        /// The option's name.
        name: &'static str,
        /// The value given, printed.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The grasp's activations do not fit the arm.
    #[error("grasp activations are {got} values; the arm has {expected} (groups × elements)")]
    Shape {
        /// `G · N`.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A static equilibrium along the plan could not be found.
    #[error("3D statics failed along the grasp plan: {0}")]
    Statics(#[from] SpatialStaticsError),
}

/// One stage of the plan: ramp the activations from the previous stage's to these over
/// `[start, start + ramp]`, then hold them.
#[derive(Clone, Debug)]
pub struct SpatialStage {
    /// The activations held after the ramp: `α*` on `s < front`, 0 beyond.
    pub activations: Activations,
    /// Where the bend's front is after this stage, m of arc length.
    pub front: f64,
    /// When the ramp begins, s.
    pub start: f64,
    /// The ramp's duration, s.
    pub ramp: f64,
    /// The static shape these activations hold (N + 1 nodal poses).
    pub shape: Vec<SpatialPose>,
    /// Smallest gap between the arm's surface and the cylinder over the static equilibria
    /// sampled along the ramp (nodes 1..N), m (negative: penetration).
    pub min_gap: f64,
}

/// A schedule that brings the 3D arm from rest (`α = 0`) to the grasp `α*`.
#[derive(Clone, Debug)]
pub struct SpatialGraspPlan {
    /// The stages in time order; the last one's activations are `α*`.
    pub stages: Vec<SpatialStage>,
    /// When the last stage's settling hold ends, s.
    pub final_time: f64,
    clears: bool,
    /// Smallest sampled gap of the reach before its final, touching, equilibrium, m.
    reach_margin: f64,
    /// Arc length of the grasp's first node touching the object, m.
    first_contact: f64,
    /// Smallest gap of the arm at rest (`α = 0`) to the object, m.
    rest_gap: f64,
}

/// Steps in which the front travels from the base to the first contact.
const REACH_STEPS: [usize; 3] = [1, 3, 6];

impl SpatialGraspPlan {
    /// Surface gap (m) below which a node of the grasp counts as touching the object: where
    /// the reach ends and the wrap begins.
    pub const TOUCH_GAP: f64 = 1e-4;

    /// A plan from rest to the static grasp of `object` with activations `grasp` on the arm
    /// of `energy` (module docs).
    pub fn new(
        energy: &SpatialEnergy,
        object: &Cylinder,
        grasp: &Activations,
        options: &PlanOptions,
    ) -> Result<Self, SpatialPlanError> {
        check(options).map_err(|e| match e {
            PlanError::Options { name, value, allowed } => {
                SpatialPlanError::Options { name, value, allowed }
            }
            other => unreachable!("option checks give option errors: {other}"),
        })?;
        let (groups, elements) = (energy.group_count(), energy.elements());
        if grasp.muscles() != groups || grasp.elements() != elements {
            return Err(SpatialPlanError::Shape {
                expected: groups * elements,
                got: grasp.as_slice().len(),
            });
        }
        let at_rest = solve_spatial(energy, &Activations::zeros(groups, elements))?.poses;
        let rest_gap = min_gap(object, energy, &at_rest);
        let target = solve_spatial(energy, grasp)?.poses;
        let target_gap = min_gap(object, energy, &target);
        let radii = node_radii(energy);
        // Node i ends element i − 1: activating the elements before it lays the grasp's
        // shape up to that node.
        let touch = (1..=elements)
            .find(|&i| object.surface_gap(&target[i].position, radii[i]) <= Self::TOUCH_GAP)
            .unwrap_or(elements);
        let rest = elements - touch;
        let wrap = (1..=options.stages).map(|k| touch + (k * rest).div_ceil(options.stages));
        let mut best: Option<Self> = None;
        for steps in REACH_STEPS {
            let mut fronts: Vec<usize> = (1..=steps).map(|k| (k * touch).div_ceil(steps)).collect();
            fronts.extend(wrap.clone());
            fronts.dedup();
            let plan = Self::build(energy, object, grasp, options, &fronts, touch, target_gap)?;
            let better = match &best {
                None => true,
                Some(b) if plan.clears != b.clears => plan.clears,
                Some(b) if plan.clears => plan.reach_margin > b.reach_margin,
                Some(b) => plan.min_gap() > b.min_gap(),
            };
            if better {
                best = Some(Self { rest_gap, ..plan });
            }
        }
        Ok(best.expect("at least one candidate is built"))
    }

    fn build(
        energy: &SpatialEnergy,
        object: &Cylinder,
        grasp: &Activations,
        options: &PlanOptions,
        fronts: &[usize],
        touch: usize,
        target_gap: f64,
    ) -> Result<Self, SpatialPlanError> {
        let (groups, elements) = (energy.group_count(), energy.elements());
        let l = energy.arm().element_length();
        let mut previous = Activations::zeros(groups, elements);
        let mut stages: Vec<SpatialStage> = Vec::with_capacity(fronts.len());
        let (mut start, mut last_hold) = (0.0, 0.0);
        let mut reach_margin = f64::INFINITY;
        for (k, &front) in fronts.iter().enumerate() {
            let reach = front <= touch;
            let last_reach = reach && fronts.get(k + 1).is_none_or(|&f| f > touch);
            let mut values = vec![0.0; groups * elements];
            values[..front * groups].copy_from_slice(&grasp.as_slice()[..front * groups]);
            let next = Activations::from_element_major(groups, values)
                .expect("a grasp's activations lie in [0, 1]");
            let mut stage_gap = f64::INFINITY;
            let mut shape = Vec::new();
            for c in 1..=options.checks_per_ramp {
                let f = c as f64 / options.checks_per_ramp as f64;
                let mixed = previous.toward(&next, f);
                shape = solve_spatial(energy, &mixed)?.poses;
                let g = min_gap(object, energy, &shape);
                stage_gap = stage_gap.min(g);
                if reach && !(last_reach && c == options.checks_per_ramp) {
                    reach_margin = reach_margin.min(g);
                }
            }
            let (ramp, hold) = if reach {
                (options.reach_ramp_seconds, 0.0)
            } else {
                (options.ramp_seconds, options.hold_seconds)
            };
            if !reach && stages.last().is_some_and(|s| s.front <= touch as f64 * l) {
                start += options.reach_hold_seconds;
            }
            stages.push(SpatialStage {
                activations: next.clone(),
                front: front as f64 * l,
                start,
                ramp,
                shape,
                min_gap: stage_gap,
            });
            start += ramp + hold;
            last_hold = hold;
            previous = next;
        }
        let final_time = start - last_hold + options.settle_seconds;
        let lowest = stages.iter().map(|s| s.min_gap).fold(f64::INFINITY, f64::min);
        let clears = lowest >= target_gap.min(0.0) - options.tolerance;
        Ok(Self {
            stages,
            final_time,
            clears,
            reach_margin,
            first_contact: touch as f64 * l,
            rest_gap: f64::INFINITY,
        })
    }

    /// The longest plan `options` allow, s: the most reach stages a candidate has, the
    /// wrap stages and the settling hold (a bound on [`SpatialGraspPlan::final_time`] known
    /// before the grasp is optimised).
    pub fn longest_duration(options: &PlanOptions) -> f64 {
        let reach_stages = REACH_STEPS.iter().max().copied().unwrap_or(1);
        reach_stages as f64 * options.reach_ramp_seconds
            + options.reach_hold_seconds
            + options.stages as f64 * (options.ramp_seconds + options.hold_seconds)
            + options.settle_seconds
    }

    /// Arc length of the grasp's first node touching the object, m: stages whose front
    /// lies at or before it are the reach, the others the wrap.
    pub fn first_contact(&self) -> f64 {
        self.first_contact
    }

    /// The smallest gap between the arm at rest (`α = 0`, where every plan starts) and the
    /// object, m: negative when the object cuts the straight arm, which the arm then starts
    /// inside, whatever the schedule.
    pub fn rest_gap(&self) -> f64 {
        self.rest_gap
    }

    /// The smallest gap to the object over every stage's sampled static family, m.
    pub fn min_gap(&self) -> f64 {
        self.stages.iter().map(|s| s.min_gap).fold(f64::INFINITY, f64::min)
    }

    /// Whether every sampled static equilibrium of the plan stays within
    /// [`PlanOptions::tolerance`] of the grasp's own smallest gap (or of contact).
    pub fn clears(&self) -> bool {
        self.clears
    }

    /// The stages as schedule pieces `(start s, ramp s, activations)`, preceded by rest at
    /// `t = 0`: what `dynamics_sim::Schedule::from_pieces` takes.
    pub fn pieces(&self, groups: usize, elements: usize) -> Vec<(f64, f64, Activations)> {
        let mut pieces = vec![(0.0, 0.0, Activations::zeros(groups, elements))];
        pieces.extend(self.stages.iter().map(|s| (s.start, s.ramp, s.activations.clone())));
        pieces
    }
}

/// `φ_i`, m, at the nodes `s_i = iℓ`.
fn node_radii(energy: &SpatialEnergy) -> Vec<f64> {
    let arm = energy.arm();
    let l = arm.element_length();
    (0..=arm.elements).map(|i| arm.radius_at(i as f64 * l)).collect()
}

/// Smallest surface gap of `poses` to `object` over nodes 1..N, m.
pub fn min_gap(object: &Cylinder, energy: &SpatialEnergy, poses: &[SpatialPose]) -> f64 {
    node_radii(energy)
        .iter()
        .zip(poses)
        .skip(1)
        .map(|(&r, p)| object.surface_gap(&p.position, r))
        .fold(f64::INFINITY, f64::min)
}
