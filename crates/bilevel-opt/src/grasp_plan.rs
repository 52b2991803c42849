//! How the arm gets from rest to a static grasp without passing through the object: reach,
//! then a bend that travels along the object to the tip (as octopus arms reach and wrap,
//! Gutfreund et al. 1996), as a schedule of ramped, then held, activations.
//!
//! The statics is pointwise (eq. (13): `P(w_j; α_j) = 0` in each element), so activating
//! the grasp's activations `α*` on `s < s_k` only and leaving `α = 0` beyond gives, exactly,
//! the grasp's shape on `s < s_k` continued by the straight tangent at `s_k`.
//!
//! - Reach: the front goes from the base to `s_c`, the first point of the grasp touching
//!   the object, so the arm ends on the grasp's approach with its distal part straight
//!   along the tangent at `s_c`, which touches the object there without entering it. A
//!   straight distal arm can sweep through the object on the way (when the grasp turns by
//!   more than half a turn after a point, that point's tangent crosses the object), so
//!   the reach is chosen among a few candidates whose sampled static family clears the
//!   object, keeping furthest from it before touching: in one or several steps, with the
//!   arm beyond the front straight or curled (one muscle, or it with the transverse one,
//!   uniformly), the curl either ramped with the front's first step, or made first over
//!   the whole arm at once, or rolled up from the tip (so that it sweeps only near the
//!   tip at a time: an object just beside the resting arm is not swept), and let go at
//!   `s_c`.
//! - Wrap: each further stage moves the front along the grasp towards the tip. On the
//!   contact arc the straight part is tangent to the object's surface (a tangent to the
//!   circle of radius `φ_obj + φ(s_k)` about the object's centre does not enter the object,
//!   and the arm tapers), so the arm lays itself onto the object instead of sweeping into
//!   it, whatever the wrap angle.
//!
//! Between ramps the activations are held, so Proposition 2 (`H` non-increasing) holds in
//! each hold. The static family along every ramp is sampled and its smallest gap to the
//! object reported ([`Stage::min_gap`], [`GraspPlan::clears`]): a plan that would cut
//! through the object is visible, not assumed away. The check is static: the moving arm
//! lags its static family, and a simulation with the object present is what shows that
//! it arrives.

use crate::grasp::{Disc, GraspDiagnostics};
use muscle_energy::{Activations, StoredEnergy};
use rod_kinematics::Pose;
use statics_solver::{StaticsError, solve};

/// How the plan is timed and checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    /// Number of wrap stages after the reach (≥ 1): the front advances from the first
    /// contact `s_c` to the tip by `(L0 − s_c) / stages` per stage.
    pub stages: usize,
    /// Duration of each reach stage's ramp (front from the base to the first contact), s
    /// (> 0). The whole distal arm swings in the reach: it needs the arm's own response
    /// time (about 1 s at the default damping).
    pub reach_ramp_seconds: f64,
    /// Hold after the reach, for the arm to settle on the approach before it wraps, s (≥ 0).
    pub reach_hold_seconds: f64,
    /// Duration of each wrap stage's ramp, s (> 0).
    pub ramp_seconds: f64,
    /// Hold after each wrap stage's ramp but the last, s (≥ 0).
    pub hold_seconds: f64,
    /// Hold after the last ramp for the arm to settle on the grasp, s (≥ 0).
    pub settle_seconds: f64,
    /// Static equilibria sampled along each ramp for [`Stage::min_gap`] (≥ 1; the ramp's
    /// end is always one of them).
    pub checks_per_ramp: usize,
    /// How far below the grasp's own smallest gap (or below contact, if the grasp does
    /// not touch) a sampled equilibrium may dip into the object, m (≥ 0).
    pub tolerance: f64,
}

impl Default for PlanOptions {
    /// A 1.5 s reach held 1 s, eight wrap stages of 0.3 s ramps and 0.1 s holds, then 2 s
    /// to settle (damping rate 6 s⁻¹: the slowest motion decays as `e^(−3t)`).
    fn default() -> Self {
        Self {
            stages: 8,
            reach_ramp_seconds: 1.5,
            reach_hold_seconds: 1.0,
            ramp_seconds: 0.3,
            hold_seconds: 0.1,
            settle_seconds: 2.0,
            checks_per_ramp: 16,
            tolerance: 2.5e-4,
        }
    }
}

/// Bad plan options or inputs.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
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
    #[error("grasp activations are {got} values; the arm has {expected} (muscles × elements)")]
    Shape {
        /// `M · N`.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A static equilibrium along the plan could not be found.
    #[error("statics failed along the grasp plan: {0}")]
    Statics(#[from] StaticsError),
}

/// One stage of the plan: ramp the activations from the previous stage's to these over
/// `[start, start + ramp]`, then hold them.
#[derive(Clone, Debug)]
pub struct Stage {
    /// The activations held after the ramp: `α*` on `s < front`, 0 beyond.
    pub activations: Activations,
    /// Where the bend's front is after this stage, m of arc length.
    pub front: f64,
    /// When the ramp begins, s.
    pub start: f64,
    /// The ramp's duration, s.
    pub ramp: f64,
    /// The static shape these activations hold (N + 1 nodal poses, m, m, rad).
    pub shape: Vec<Pose>,
    /// Smallest gap between the arm's surface and the object over the static equilibria
    /// sampled along the ramp (nodes 1..N), m (negative: penetration).
    pub min_gap: f64,
}

/// A schedule that brings the arm from rest (`α = 0`) to the grasp `α*`.
#[derive(Clone, Debug)]
pub struct GraspPlan {
    /// The stages in time order; the last one's activations are `α*`.
    pub stages: Vec<Stage>,
    /// When the last stage's settling hold ends, s.
    pub final_time: f64,
    clears: bool,
    /// Smallest sampled gap of the reach before its final, touching, equilibrium, m.
    reach_margin: f64,
    /// Arc length of the grasp's first node touching the object, m: where the reach
    /// ends and the wrap begins.
    first_contact: f64,
}

/// What the arm beyond the front holds while the front travels to the first contact: one
/// uniform activation per muscle (`[0, 0, 0]`: straight, the plain reach).
const CURLS: [[f64; 3]; 7] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.0, 0.0],
    [0.0, 0.5, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// What the arm does before the front starts travelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum First {
    /// Nothing: the curl (if any) ramps with the front's first step.
    Nothing,
    /// The whole arm curls at once.
    WholeArm,
    /// The curl rolls up from the tip to the base in [`ROLL_STEPS`] steps.
    RolledFromTip,
}

/// Steps of a curl rolled up from the tip.
const ROLL_STEPS: usize = 4;

/// One stage's activations: the grasp's on elements `< front`, nothing on
/// `front ≤ j < curl_from`, [`CURLS`]`[curl]` on `j ≥ max(front, curl_from)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Step {
    front: usize,
    curl_from: usize,
    curl: usize,
}

impl Step {
    /// The grasp's activations up to `front`, nothing beyond.
    fn plain(front: usize) -> Self {
        Self { front, curl_from: front, curl: 0 }
    }
}

/// Steps in which the front travels from the base to the first contact: 1 (a single
/// reach) or a few (a bend travelling from the base); each is tried with the curl beyond
/// the front ramped together with the first step, then with the whole arm curled first.
const REACH_STEPS: [usize; 3] = [1, 3, 6];

impl GraspPlan {
    /// Surface gap (m) below which a node of the grasp counts as touching the object: where
    /// the reach ends and the wrap begins.
    pub const TOUCH_GAP: f64 = 1e-4;

    /// A plan from rest to the static grasp of `object` with activations `grasp` on the arm
    /// of `energy` (see the module docs): of the candidate reaches whose sampled static
    /// family stays within [`PlanOptions::tolerance`] of the grasp's own smallest gap, the
    /// one that keeps furthest from the object before it touches (the moving arm lags its
    /// static family); if none does, the one that comes closest ([`GraspPlan::clears`]).
    pub fn new(
        energy: &StoredEnergy,
        object: &Disc,
        grasp: &Activations,
        options: &PlanOptions,
    ) -> Result<Self, PlanError> {
        check(options)?;
        let (muscles, elements) = (energy.muscle_count(), energy.elements());
        if grasp.muscles() != muscles || grasp.elements() != elements {
            return Err(PlanError::Shape {
                expected: muscles * elements,
                got: grasp.as_slice().len(),
            });
        }
        let arm = energy.arm();
        let target = solve(energy, grasp)?.poses;
        let target_gap = gap(object, energy, &target);
        let radii = arm.node_radii();
        // Node i ends element i − 1: activating the elements before it lays the grasp's
        // shape up to that node.
        let touch = (1..=elements)
            .find(|&i| object.surface_gap(&target[i], radii[i]) <= Self::TOUCH_GAP)
            .unwrap_or(elements);
        let rest = elements - touch;
        let wrap =
            (1..=options.stages).map(|k| Step::plain(touch + (k * rest).div_ceil(options.stages)));
        let mut best: Option<GraspPlan> = None;
        let firsts = [First::Nothing, First::WholeArm, First::RolledFromTip];
        for (steps, first) in REACH_STEPS.iter().flat_map(|&s| firsts.map(|f| (s, f))) {
            for (curl, profile) in CURLS.iter().enumerate() {
                if curl > 0 && muscles != profile.len() {
                    break;
                }
                if curl == 0 && first != First::Nothing {
                    continue;
                }
                // Curling the whole arm first keeps it short while it turns; rolled up
                // from the tip, the curl sweeps only near the tip at a time.
                let mut fronts: Vec<Step> = match first {
                    First::Nothing => Vec::new(),
                    First::WholeArm => vec![Step { front: 0, curl_from: 0, curl }],
                    First::RolledFromTip => (1..=ROLL_STEPS)
                        .map(|k| Step {
                            front: 0,
                            curl_from: elements - (k * elements) / ROLL_STEPS,
                            curl,
                        })
                        .collect(),
                };
                fronts.extend((1..=steps).map(|k| {
                    let front = (k * touch).div_ceil(steps);
                    Step { front, curl_from: front, curl }
                }));
                if curl > 0 {
                    fronts.push(Step::plain(touch));
                }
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
                    best = Some(plan);
                }
            }
        }
        Ok(best.expect("at least one candidate is built"))
    }

    fn build(
        energy: &StoredEnergy,
        object: &Disc,
        grasp: &Activations,
        options: &PlanOptions,
        fronts: &[Step],
        touch: usize,
        target_gap: f64,
    ) -> Result<Self, PlanError> {
        let (muscles, elements) = (energy.muscle_count(), energy.elements());
        let touch_s = energy.arm().node_s(touch);
        let mut previous = Activations::zeros(muscles, elements);
        let mut stages = Vec::with_capacity(fronts.len());
        let (mut start, mut last_hold) = (0.0, 0.0);
        let mut reach_margin = f64::INFINITY;
        for (k, step) in fronts.iter().enumerate() {
            let front_element = step.front;
            let reach = front_element <= touch;
            let last_reach = reach && fronts.get(k + 1).is_none_or(|f| f.front > touch);
            let mut values = vec![0.0; muscles * elements];
            values[..front_element * muscles]
                .copy_from_slice(&grasp.as_slice()[..front_element * muscles]);
            if step.curl > 0 {
                let from = step.curl_from.max(front_element);
                for chunk in values[from * muscles..].chunks_exact_mut(muscles) {
                    chunk.copy_from_slice(&CURLS[step.curl]);
                }
            }
            let next = Activations::from_element_major(muscles, values)
                .expect("a grasp's activations and the curls lie in [0, 1]");
            let mut min_gap = f64::INFINITY;
            let mut shape = Vec::new();
            for c in 1..=options.checks_per_ramp {
                let f = c as f64 / options.checks_per_ramp as f64;
                let mixed = previous.toward(&next, f);
                shape = solve(energy, &mixed)?.poses;
                let g = gap(object, energy, &shape);
                min_gap = min_gap.min(g);
                if reach && !(last_reach && c == options.checks_per_ramp) {
                    reach_margin = reach_margin.min(g);
                }
            }
            let (ramp, hold) = if reach {
                (options.reach_ramp_seconds, 0.0)
            } else {
                (options.ramp_seconds, options.hold_seconds)
            };
            if !reach && stages.last().is_some_and(|s: &Stage| s.front <= touch_s) {
                start += options.reach_hold_seconds;
            }
            stages.push(Stage {
                activations: next.clone(),
                front: energy.arm().node_s(front_element),
                start,
                ramp,
                shape,
                min_gap,
            });
            start += ramp + hold;
            last_hold = hold;
            previous = next;
        }
        let final_time = start - last_hold + options.settle_seconds;
        let lowest = stages.iter().map(|s| s.min_gap).fold(f64::INFINITY, f64::min);
        let clears = lowest >= target_gap.min(0.0) - options.tolerance;
        Ok(Self { stages, final_time, clears, reach_margin, first_contact: touch_s })
    }

    /// The longest plan `options` allow, s: every reach stage a candidate can have, the
    /// wrap stages and the settling hold (a bound on [`GraspPlan::final_time`] known
    /// before the grasp is optimised).
    pub fn longest_duration(options: &PlanOptions) -> f64 {
        // The curl rolled up, the front's steps, the curl let go.
        let reach_stages = ROLL_STEPS + REACH_STEPS.iter().max().copied().unwrap_or(1) + 1;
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
    pub fn pieces(&self, muscles: usize, elements: usize) -> Vec<(f64, f64, Activations)> {
        let mut pieces = vec![(0.0, 0.0, Activations::zeros(muscles, elements))];
        pieces.extend(self.stages.iter().map(|s| (s.start, s.ramp, s.activations.clone())));
        pieces
    }
}

/// Smallest surface gap of `poses` to `object` over nodes 1..N, m.
fn gap(object: &Disc, energy: &StoredEnergy, poses: &[Pose]) -> f64 {
    GraspDiagnostics::of(object, energy.arm(), poses, 0.0).min_gap
}

pub(crate) fn check(o: &PlanOptions) -> Result<(), PlanError> {
    let bad = |name, value: String, allowed| Err(PlanError::Options { name, value, allowed });
    if o.stages == 0 {
        return bad("stages", o.stages.to_string(), "at least 1 stage");
    }
    if o.checks_per_ramp == 0 {
        return bad("checks_per_ramp", o.checks_per_ramp.to_string(), "at least 1 check");
    }
    for (name, v) in
        [("reach_ramp_seconds", o.reach_ramp_seconds), ("ramp_seconds", o.ramp_seconds)]
    {
        if !(v.is_finite() && v > 0.0) {
            return bad(name, v.to_string(), "a finite duration > 0 s");
        }
    }
    for (name, v) in [
        ("reach_hold_seconds", o.reach_hold_seconds),
        ("hold_seconds", o.hold_seconds),
        ("settle_seconds", o.settle_seconds),
        ("tolerance", o.tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return bad(name, v.to_string(), "a finite number ≥ 0 (s, or m for the tolerance)");
        }
    }
    Ok(())
}
