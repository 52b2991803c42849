//! The spatial simulator: a Lie-group position Verlet with the exact damped kick
//! (docs/model.md, "Dynamics in 3D").
//!
//! One step of length `h` from `(r, q, v, ω)`:
//! 1. half drift: `r ← r + h/2 v`, and the free rotation of each node's axisymmetric
//!    inertia `J = (J₁, J₁, J₃)` over `h/2`, solved exactly:
//!    `q ← q exp(t A) exp(t b e3)`, `(ω1, ω2) ← R(−t b)(ω1, ω2)`, `ω3` unchanged, with
//!    `b = −(J₃/J₁ − 1) ω3`, `A = ω − b e3` (Euler's equations `J ω̇ = J ω × ω`);
//! 2. kick with the loads `f = −∂V_h/∂r`, `τ = −∂V_h/∂θ` (and the drag) at the drifted
//!    state and `u(t_n + h/2)`, exact for loads held over the step and damping rate `λ`:
//!    `v ← e^(−λh) v + (1 − e^(−λh))/λ · f/m`, per component of `ω` with `J_k`;
//! 3. the second half drift, which is held over and taken together with the next step's
//!    first as one drift over `h` (the state at the step's time is made on demand from the
//!    held state, without changing the trajectory).
//!
//! Each part is the exact flow of a piece of `H = T + V_h` (the free rotation of `T`,
//! the kick of `V_h`), so without damping and drag the composition is symplectic and
//! `H` is conserved to O(`h²`).

use super::contact::{CylinderContact, SpatialObstacle};
use super::environment::{Drag, SpatialDamping};
use super::forces::{DragLoad, SpatialForces};
use super::lanes::{L, product};
use super::recorder::{SpatialProbe, SpatialRecording, SpatialSample};
use super::stability::{self, SpatialStability};
use super::state::{SpatialMass, SpatialState, padded_len};
use crate::damping::Kick;
use crate::error::SimError;
use crate::recorder::{Energy, Sampling};
use crate::schedule::{Schedule, Segment};
use muscle_energy::Activations;
use muscle_energy::spatial::SpatialEnergy;
use muscle_energy::spatial::simd::{self, F64x8};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::sync::OnceLock;

/// Everything about a spatial run that is not the arm or the activations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialParameters {
    /// Time step `Δt`, s (COOMM: 1e-5).
    pub time_step: f64,
    /// Damping (default: mass-proportional, 6 s⁻¹ on every velocity).
    pub damping: SpatialDamping,
    /// Water drag (default: none).
    pub drag: Option<Drag>,
    /// A rigid cylinder the arm touches through a penalty (default: none).
    pub obstacle: Option<SpatialObstacle>,
    /// Run even with `Δt` above the stability estimate (for experiments only).
    pub allow_unstable_time_step: bool,
}

impl Default for SpatialParameters {
    fn default() -> Self {
        Self {
            time_step: 1e-5,
            damping: SpatialDamping::default(),
            drag: None,
            obstacle: None,
            allow_unstable_time_step: false,
        }
    }
}

/// The damped Hamiltonian spatial arm under a schedule of activations.
#[derive(Clone, Debug)]
pub struct SpatialSimulator {
    energy: SpatialEnergy,
    schedule: Schedule,
    parameters: SpatialParameters,
    mass: SpatialMass,
    state: SpatialState,
    forces: SpatialForces,
    /// Velocity decays over a step: translational, bending, twist.
    decay: [f64; 3],
    /// Per node: the kicks' gains, s/kg (translational) and s/(kg·m²), zero at the
    /// clamped base and past the tip (padded to the state's columns).
    gain_t: Vec<f64>,
    gain_b: Vec<f64>,
    gain_w: Vec<f64>,
    /// Per node `J₃/J₁ − 1` (padded likewise).
    precession: Vec<f64>,
    /// Per element the drag's `φ_j/(φ_ref ℓ)`, 1/m (padded with zeros).
    drag_scale: Vec<f64>,
    /// The obstacle's springs and forces, if there is one.
    contact: Option<CylinderContact>,
    /// Element-major activations in use.
    activations: Vec<f64>,
    interval: Option<usize>,
    last_interval: usize,
    next_change: u64,
    steps: u64,
    stability: SpatialStability,
    failure: Option<SimError>,
    /// Whether `state` lacks the last step's closing half drift: consecutive steps' two
    /// half drifts are taken as one drift over the whole step (they are the flow of the
    /// same Hamiltonian piece), and the state at the step's time is made on demand.
    closing_drift_pending: bool,
    /// The state at the current time when `closing_drift_pending` (made on demand).
    current: OnceLock<SpatialState>,
}

/// The state at the simulator's time: `state`, or `state` after the pending half drift
/// over `half` (s), made once into `current`.
fn current_state<'a>(
    state: &'a SpatialState,
    current: &'a OnceLock<SpatialState>,
    pending: bool,
    precession: &[f64],
    half: f64,
) -> &'a SpatialState {
    if !pending {
        return state;
    }
    current.get_or_init(|| {
        let mut s = state.clone();
        drift(&mut s, precession, half);
        s
    })
}

/// The drift over `t` (s): `r ← r + t v` and each node's free rotation.
fn drift(state: &mut SpatialState, precession: &[f64], t: f64) {
    let blocks = state.elements().div_ceil(L);
    let precession = &precession[..node_len(blocks)];
    let mut nodes = NodeColumns::of(state, blocks);
    for b in 0..blocks {
        let i = 1 + b * L;
        for k in 0..3 {
            let v = simd::load(nodes.v[k], i);
            let d = v.mul_add(V::splat(t), simd::load(nodes.d[k], i));
            simd::store(nodes.d[k], i, d);
        }
        free_rotation_block(&mut nodes, precession, i, t);
    }
}

impl SpatialSimulator {
    /// A simulator of the arm of `energy` at rest, driven by `schedule`.
    ///
    /// Refuses a time step above the stability estimate (unless
    /// [`SpatialParameters::allow_unstable_time_step`]).
    pub fn new(
        energy: &SpatialEnergy,
        schedule: Schedule,
        parameters: SpatialParameters,
    ) -> Result<Self, SimError> {
        let arm = energy.arm().clone();
        let h = parameters.time_step;
        if !(h.is_finite() && h > 0.0) {
            return Err(SimError::Parameter {
                field: "time_step",
                value: h.to_string(),
                allowed: "a finite time > 0 s",
            });
        }
        parameters.damping.validate()?;
        if let Some(d) = &parameters.drag {
            d.validate()?;
        }
        if let Some(o) = &parameters.obstacle {
            o.validate()?;
        }
        if schedule.muscles() != energy.group_count() || schedule.elements() != energy.elements() {
            return Err(SimError::Shape {
                what: "schedule activations (groups × elements)",
                expected: energy.group_count() * energy.elements(),
                got: schedule.muscles() * schedule.elements(),
            });
        }
        let mass = SpatialMass::of(&arm);
        let d = parameters.damping;
        let n = arm.elements;
        let len = padded_len(n);
        let padded = |node: &dyn Fn(usize) -> f64| -> Vec<f64> {
            (0..len).map(|i| if (1..=n).contains(&i) { node(i) } else { 0.0 }).collect()
        };
        let gains = |rate: f64, m: &[f64]| {
            padded(&|i| if m[i] > 0.0 { Kick::new(h, rate, m[i]).gain } else { 0.0 })
        };
        let decay = [d.translational, d.bending, d.twist].map(|rate| Kick::new(h, rate, 1.0).decay);
        let mut sim = Self {
            gain_t: gains(d.translational, &mass.translational),
            gain_b: gains(d.bending, &mass.bending),
            gain_w: gains(d.twist, &mass.twist),
            precession: padded(&|i| {
                if mass.bending[i] > 0.0 { mass.twist[i] / mass.bending[i] - 1.0 } else { 0.0 }
            }),
            drag_scale: parameters.drag.map_or(Vec::new(), |drag| {
                let mut scale = drag.element_scales(&arm);
                scale.resize(len, 0.0);
                scale
            }),
            contact: parameters.obstacle.map(|o| CylinderContact::new(o, &arm, len)),
            decay,
            energy: energy.clone(),
            schedule,
            parameters,
            mass,
            state: SpatialState::rest(&arm),
            forces: SpatialForces::new(energy),
            activations: vec![0.0; energy.group_count() * n],
            interval: None,
            last_interval: 0,
            next_change: 0,
            steps: 0,
            stability: SpatialStability {
                passive_frequency: 0.0,
                max_frequency: 0.0,
                max_time_step: 0.0,
            },
            failure: None,
            closing_drift_pending: false,
            current: OnceLock::new(),
        };
        sim.follow_schedule();
        sim.estimate_and_check()?;
        Ok(sim)
    }

    /// The same simulator started from `state` (time 0, at the start of its schedule)
    /// instead of rest; the stability bound is redone about it.
    pub fn with_state(mut self, state: SpatialState) -> Result<Self, SimError> {
        if state.elements() != self.energy.elements()
            || state.element_length != self.energy.arm().element_length()
        {
            return Err(SimError::Shape {
                what: "state nodes",
                expected: self.energy.elements() + 1,
                got: state.elements() + 1,
            });
        }
        self.state = state;
        self.closing_drift_pending = false;
        self.current = OnceLock::new();
        self.steps = 0;
        self.failure = None;
        self.interval = None;
        self.last_interval = 0;
        self.follow_schedule();
        self.estimate_and_check()?;
        Ok(self)
    }

    fn estimate_and_check(&mut self) -> Result<(), SimError> {
        let contact =
            self.contact.as_ref().map_or(0.0, |c| c.max_rate_squared(&self.mass.translational));
        self.stability = stability::estimate(&self.energy, &self.state, contact);
        let h = self.parameters.time_step;
        if h > self.stability.max_time_step && !self.parameters.allow_unstable_time_step {
            return Err(SimError::UnstableTimeStep {
                time_step: h,
                limit: self.stability.max_time_step,
                max_frequency: self.stability.max_frequency,
            });
        }
        Ok(())
    }

    /// Loads what the schedule holds for the coming step and when it next changes.
    fn follow_schedule(&mut self) {
        let (n, h) = (self.steps, self.parameters.time_step);
        let segment = self.schedule.segment(n, h);
        self.next_change = self.schedule.next_change(segment, n, h);
        let interval = match segment {
            Segment::Hold(k) if self.interval == Some(k) => return,
            Segment::Hold(k) => Some(k),
            Segment::Ramp { .. } => None,
        };
        self.schedule.values_into(segment, &mut self.activations);
        self.forces.load(&self.energy, &self.activations);
        self.interval = interval;
        if let Some(k) = interval {
            self.last_interval = k;
        }
    }

    /// Holds `activations` from the next step on (the schedule's pieces not yet started
    /// are dropped), as a new constant interval; setting those already held changes nothing.
    pub fn set_activations(&mut self, activations: &Activations) -> Result<(), SimError> {
        let values = activations.as_slice();
        if activations.muscles() != self.energy.group_count()
            || values.len() != self.activations.len()
        {
            return Err(SimError::Shape {
                what: "activations (groups × elements)",
                expected: self.activations.len(),
                got: values.len(),
            });
        }
        let k = self.schedule.segment(self.steps, self.parameters.time_step).piece();
        self.schedule.truncate_after(k);
        self.next_change = u64::MAX;
        if self.interval.is_some() && self.activations == values {
            return Ok(());
        }
        self.activations.copy_from_slice(values);
        self.forces.load(&self.energy, &self.activations);
        self.last_interval += 1;
        self.interval = Some(self.last_interval);
        Ok(())
    }

    /// The stability bound about the initial state.
    pub fn stability(&self) -> SpatialStability {
        self.stability
    }

    /// The run's parameters.
    pub fn parameters(&self) -> &SpatialParameters {
        &self.parameters
    }

    /// The stored energy simulated.
    pub fn energy_model(&self) -> &SpatialEnergy {
        &self.energy
    }

    /// The lumped masses and inertias.
    pub fn mass(&self) -> &SpatialMass {
        &self.mass
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.parameters.time_step
    }

    /// The current state.
    pub fn state(&self) -> &SpatialState {
        let half = 0.5 * self.parameters.time_step;
        let pending = self.closing_drift_pending;
        current_state(&self.state, &self.current, pending, &self.precession, half)
    }

    /// Element-major activations of the last step (or the first, before any).
    pub fn activations(&self) -> &[f64] {
        &self.activations
    }

    /// The force (N, lab frame) and torque (N·m, the node's material frame) on every free
    /// node `1..=N` at the current state, `−∂(V_h + V_c)/∂(r, θ)` with the current
    /// activations (no drag).
    pub fn forces(&mut self) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let half = 0.5 * self.parameters.time_step;
        let pending = self.closing_drift_pending;
        let s = current_state(&self.state, &self.current, pending, &self.precession, half);
        self.forces.evaluate(&self.energy, &self.activations, s, None);
        if let Some(c) = &mut self.contact {
            c.evaluate(s);
        }
        let contact = |i: usize| {
            self.contact.as_ref().map_or(Vector3::zeros(), |c| {
                Vector3::new(c.force[0][i], c.force[1][i], c.force[2][i])
            })
        };
        (1..=s.elements())
            .map(|i| {
                let (f, tau) = self.forces.node(i);
                (f + contact(i), tau)
            })
            .collect()
    }

    /// The obstacle, if the arm has one.
    pub fn obstacle(&self) -> Option<&SpatialObstacle> {
        self.contact.as_ref().map(|c| &c.obstacle)
    }

    /// `H = T + V_h(α) + V_c` and its parts at the current state, with the current
    /// activations.
    pub fn energy(&mut self) -> Energy {
        let half = 0.5 * self.parameters.time_step;
        let pending = self.closing_drift_pending;
        let s = current_state(&self.state, &self.current, pending, &self.precession, half);
        self.forces.strains_of(s);
        let (potential, elastic_potential) = self.forces.potential(&self.energy, &self.activations);
        let contact_potential = self.contact.as_ref().map_or(0.0, |c| c.energy(s));
        let m = &self.mass;
        let (mut translational_kinetic, mut rotational_kinetic) = (0.0, 0.0);
        for i in 1..=s.elements() {
            let w = s.angular_velocity_of(i);
            translational_kinetic += 0.5 * m.translational[i] * s.velocity_of(i).norm_squared();
            rotational_kinetic +=
                0.5 * (m.bending[i] * (w.x * w.x + w.y * w.y) + m.twist[i] * w.z * w.z);
        }
        Energy {
            translational_kinetic,
            rotational_kinetic,
            potential,
            elastic_potential,
            contact_potential,
        }
    }

    /// Takes one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        if let Some(e) = &self.failure {
            return Err(e.clone());
        }
        if self.steps == self.next_change {
            self.follow_schedule();
        }
        let finite = self.advance();
        self.steps += 1;
        if !finite {
            let err = self.diagnose();
            self.failure = Some(err.clone());
            return Err(err);
        }
        Ok(())
    }

    /// The step itself; whether the new state is finite.
    fn advance(&mut self) -> bool {
        let half = 0.5 * self.parameters.time_step;
        let blocks = self.state.elements().div_ceil(L);
        // The last step's closing half drift and this step's opening one, or the opening
        // one alone.
        let opening = if self.closing_drift_pending { 2.0 * half } else { half };
        drift(&mut self.state, &self.precession, opening);
        self.closing_drift_pending = true;
        self.current = OnceLock::new();
        let drag =
            self.parameters.drag.as_ref().map(|law| DragLoad { law, scale: &self.drag_scale });
        self.forces.evaluate(&self.energy, &self.activations, &self.state, drag);
        if let Some(c) = &mut self.contact {
            c.evaluate(&self.state);
        }
        let [dt, db, dw] = self.decay.map(V::splat);
        let f = &self.forces;
        let loads = node_len(blocks) + 1;
        fn column(c: &[Vec<f64>; 3], len: usize) -> [&[f64]; 3] {
            [&c[0][..len], &c[1][..len], &c[2][..len]]
        }
        let (force, tail, head, drag_force) = (
            column(&f.force, loads),
            column(&f.tail, loads),
            column(&f.head, loads),
            column(&f.drag, loads),
        );
        let len = node_len(blocks);
        let contact = self.contact.as_ref().map(|c| column(&c.force, len));
        let (gain_t, gain_b, gain_w) =
            (&self.gain_t[..len], &self.gain_b[..len], &self.gain_w[..len]);
        let nodes = NodeColumns::of(&mut self.state, blocks);
        let mut finite = V::ZERO;
        for b in 0..blocks {
            let i = 1 + b * L;
            let gain = [simd::load(gain_b, i), simd::load(gain_b, i), simd::load(gain_w, i)];
            let gain_t = simd::load(gain_t, i);
            let decay = [db, db, dw];
            for k in 0..3 {
                let mut f = simd::load(force[k], i + 1) - simd::load(force[k], i);
                if drag.is_some() {
                    let d = simd::load(drag_force[k], i) + simd::load(drag_force[k], i + 1);
                    f = d.mul_add(V::splat(0.5), f);
                }
                if let Some(c) = &contact {
                    f = f + simd::load(c[k], i);
                }
                let torque = -(simd::load(head[k], i) + simd::load(tail[k], i + 1));
                let v = simd::load(nodes.v[k], i).mul_add(dt, f * gain_t);
                let w = simd::load(nodes.w[k], i).mul_add(decay[k], gain[k] * torque);
                let d = simd::load(nodes.d[k], i);
                simd::store(nodes.v[k], i, v);
                simd::store(nodes.w[k], i, w);
                finite = d.mul_add(V::ZERO, v.mul_add(V::ZERO, w.mul_add(V::ZERO, finite)));
            }
            for k in 0..4 {
                finite = simd::load(nodes.q[k], i).mul_add(V::ZERO, finite);
            }
        }
        finite.to_array().iter().all(|x| x.is_finite())
    }

    fn diagnose(&self) -> SimError {
        let s = &self.state;
        let n = s.elements();
        let bad = |v: &[f64]| !v.iter().all(|x| x.is_finite());
        let (node, quantity) = (1..=n)
            .find_map(|i| {
                if bad(s.displacement_of(i).as_slice()) {
                    Some((i, "position"))
                } else if bad(s.orientation_of(i).coords.as_slice()) {
                    Some((i, "orientation"))
                } else if bad(s.velocity_of(i).as_slice()) {
                    Some((i, "velocity"))
                } else if bad(s.angular_velocity_of(i).as_slice()) {
                    Some((i, "angular velocity"))
                } else {
                    None
                }
            })
            .unwrap_or((n, "state"));
        SimError::NonFiniteNode {
            step: self.steps - 1,
            time: self.time(),
            node,
            s: node as f64 * s.element_length,
            quantity,
        }
    }

    /// Runs to `end_time` (s), recording into `recording`. Can be called again to go on.
    pub fn run_until(
        &mut self,
        end_time: f64,
        recording: &mut SpatialRecording,
    ) -> Result<(), SimError> {
        if let Some(e) = &self.failure {
            return Err(e.clone());
        }
        if !end_time.is_finite() || end_time < 0.0 {
            return Err(SimError::Parameter {
                field: "end_time",
                value: end_time.to_string(),
                allowed: "a finite time ≥ 0 s",
            });
        }
        self.prepare(recording)?;
        let h = self.parameters.time_step;
        let every = recording.every.unwrap_or(u64::MAX);
        let end_step = (end_time / h).round() as u64;
        self.record_due(recording, every);
        while self.steps < end_step {
            while recording.pending.last().is_some_and(|p| p.1 < self.steps) {
                recording.pending.pop();
            }
            let next_sample = (self.steps / every + 1).saturating_mul(every);
            let next_probe = recording.pending.last().map_or(u64::MAX, |p| p.1);
            let stop = end_step.min(next_sample).min(next_probe);
            while self.steps < stop {
                self.step()?;
            }
            self.record_due(recording, every);
        }
        Ok(())
    }

    fn prepare(&self, recording: &mut SpatialRecording) -> Result<(), SimError> {
        if recording.every.is_some() {
            return Ok(());
        }
        let h = self.parameters.time_step;
        let every = match recording.options.sampling {
            Sampling::EverySteps(k) if k >= 1 => k,
            Sampling::Rate(hz) if hz.is_finite() && hz > 0.0 => {
                ((1.0 / (hz * h)).round() as u64).max(1)
            }
            other => {
                return Err(SimError::Parameter {
                    field: "record.sampling",
                    value: format!("{other:?}"),
                    allowed: "every k ≥ 1 steps, or a finite rate > 0 Hz",
                });
            }
        };
        let mut pending = Vec::new();
        for &t in &recording.options.probe_times {
            if !(t.is_finite() && t >= 0.0) {
                return Err(SimError::Parameter {
                    field: "record.probe_times",
                    value: t.to_string(),
                    allowed: "finite times ≥ 0 s",
                });
            }
            pending.push((t, (t / h).round() as u64));
        }
        pending.sort_by_key(|p| p.1);
        pending.retain(|p| p.1 >= self.steps);
        pending.reverse();
        recording.pending = pending;
        recording.every = Some(every);
        let arm = self.energy.arm();
        let l = arm.element_length();
        recording.radii = (0..=arm.elements).map(|i| arm.radius_at(i as f64 * l)).collect();
        Ok(())
    }

    fn record_due(&mut self, recording: &mut SpatialRecording, every: u64) {
        let step = self.steps;
        let sample_due =
            step.is_multiple_of(every) && recording.samples.last().is_none_or(|s| s.step != step);
        let probe_due = recording.pending.last().is_some_and(|p| p.1 == step);
        if !sample_due && !probe_due {
            return;
        }
        let energy = self.energy();
        let tip = self.state().tip();
        if sample_due {
            recording.samples.push(SpatialSample {
                step,
                time: self.time(),
                piece: self.interval,
                energy,
                tip,
            });
            if recording.options.shape {
                recording.shapes.extend(self.state().poses());
            }
        }
        while let Some(&(t, _)) = recording.pending.last().filter(|p| p.1 == step) {
            recording.pending.pop();
            recording.probes.push(SpatialProbe {
                requested_time: t,
                step,
                time: self.time(),
                energy,
                poses: self.state().poses(),
            });
        }
    }
}

type V = F64x8;
type V3 = [V; 3];

/// `cos(θ/2)` and `sin(θ/2)/θ` in `y = θ²/4` (to `y⁵`, the next term below 1e-22 for
/// `θ < 0.1` rad).
const HALF_COS: [f64; 6] =
    [1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0];
const HALF_SINC: [f64; 6] =
    [0.5, -0.5 / 6.0, 0.5 / 120.0, -0.5 / 5040.0, 0.5 / 362880.0, -0.5 / 39916800.0];

/// The node columns of the free nodes' blocks, `0..node_len(blocks)` of each.
struct NodeColumns<'a> {
    d: [&'a mut [f64]; 3],
    q: [&'a mut [f64]; 4],
    v: [&'a mut [f64]; 3],
    w: [&'a mut [f64]; 3],
}

/// The columns' length the node loop's `blocks` blocks of [`L`] nodes from node 1 use.
#[inline(always)]
fn node_len(blocks: usize) -> usize {
    1 + blocks * L
}

impl<'a> NodeColumns<'a> {
    fn of(s: &'a mut SpatialState, blocks: usize) -> Self {
        let len = node_len(blocks);
        let [d0, d1, d2] = &mut s.displacement;
        let [q0, q1, q2, q3] = &mut s.orientation;
        let [v0, v1, v2] = &mut s.velocity;
        let [w0, w1, w2] = &mut s.angular_velocity;
        Self {
            d: [&mut d0[..len], &mut d1[..len], &mut d2[..len]],
            q: [&mut q0[..len], &mut q1[..len], &mut q2[..len], &mut q3[..len]],
            v: [&mut v0[..len], &mut v1[..len], &mut v2[..len]],
            w: [&mut w0[..len], &mut w1[..len], &mut w2[..len]],
        }
    }
}

/// [`free_rotation`] of the eight nodes `i..i + 8` over `t` (s), lane-wise by the
/// half-angle series; by the scalar function when a node turns by 0.1 rad or more.
#[inline(always)]
fn free_rotation_block(s: &mut NodeColumns<'_>, precession: &[f64], i: usize, t: f64) {
    let w: V3 = std::array::from_fn(|k| simd::load(s.w[k], i));
    let q: [V; 4] = std::array::from_fn(|k| simd::load(s.q[k], i));
    let tv = V::splat(t);
    let b = -simd::load(precession, i) * w[2];
    let a = [w[0] * tv, w[1] * tv, (w[2] - b) * tv];
    let theta2 = a[0].mul_add(a[0], a[1].mul_add(a[1], a[2] * a[2]));
    let angle = tv * b;
    let spin2 = angle * angle;
    let limit = V::splat(1e-2);
    if (theta2.simd_ge(limit) | spin2.simd_ge(limit)).any() {
        for l in i..i + L {
            let mut ql = UnitQuaternion::new_unchecked(Quaternion::new(
                s.q[0][l], s.q[1][l], s.q[2][l], s.q[3][l],
            ));
            let mut wl = Vector3::new(s.w[0][l], s.w[1][l], s.w[2][l]);
            free_rotation(&mut ql, &mut wl, precession[l], t);
            let c = ql.quaternion();
            for (k, x) in [c.w, c.i, c.j, c.k].into_iter().enumerate() {
                s.q[k][l] = x;
            }
            for k in 0..3 {
                s.w[k][l] = wl[k];
            }
        }
        return;
    }
    let quarter = V::splat(0.25);
    let (y, y_spin) = (theta2 * quarter, spin2 * quarter);
    let sinc = simd::horner(&HALF_SINC, y);
    let turn = [simd::horner(&HALF_COS, y), sinc * a[0], sinc * a[1], sinc * a[2]];
    let spin_cos = simd::horner(&HALF_COS, y_spin);
    let spin_sin = simd::horner(&HALF_SINC, y_spin) * angle;
    let qt = product(&q, &turn);
    // qt ⊗ (c, 0, 0, s).
    let next = [
        qt[3].mul_neg_add(spin_sin, qt[0] * spin_cos),
        qt[2].mul_add(spin_sin, qt[1] * spin_cos),
        qt[1].mul_neg_add(spin_sin, qt[2] * spin_cos),
        qt[0].mul_add(spin_sin, qt[3] * spin_cos),
    ];
    let norm2 = next[0]
        .mul_add(next[0], next[1].mul_add(next[1], next[2].mul_add(next[2], next[3] * next[3])));
    let renormalise = (V::splat(3.0) - norm2) * V::splat(0.5);
    for (k, c) in next.iter().enumerate() {
        simd::store(s.q[k], i, *c * renormalise);
    }
    let c = spin_sin.mul_neg_add(spin_sin, spin_cos * spin_cos);
    let sn = V::splat(-2.0) * spin_cos * spin_sin;
    simd::store(s.w[0], i, sn.mul_neg_add(w[1], c * w[0]));
    simd::store(s.w[1], i, c.mul_add(w[1], sn * w[0]));
}

/// The exact free rotation over `t` (s) of a body with inertia `(J₁, J₁, J₃)`,
/// `precession = J₃/J₁ − 1`, from orientation `q` and material angular velocity `w`
/// (module docs, step 1).
#[inline]
pub(crate) fn free_rotation(
    q: &mut UnitQuaternion<f64>,
    w: &mut Vector3<f64>,
    precession: f64,
    t: f64,
) {
    let b = -precession * w.z;
    let a = Vector3::new(w.x, w.y, w.z - b) * t;
    let (cos, sin) = half_angle_cos_sinc(a.norm_squared());
    let turn = UnitQuaternion::new_unchecked(Quaternion::new(cos, sin * a.x, sin * a.y, sin * a.z));
    let angle = t * b;
    let (spin_cos, spin_sinc) = half_angle_cos_sinc(angle * angle);
    let spin_sin = spin_sinc * angle;
    let spin = UnitQuaternion::new_unchecked(Quaternion::new(spin_cos, 0.0, 0.0, spin_sin));
    let mut next = *q * turn * spin;
    next.renormalize_fast();
    *q = next;
    let (c, s) = (spin_cos * spin_cos - spin_sin * spin_sin, -2.0 * spin_cos * spin_sin);
    *w = Vector3::new(c * w.x - s * w.y, s * w.x + c * w.y, w.z);
}

/// `cos(θ/2)` and `sin(θ/2)/θ` from `θ²`: by their series below `θ = 1e-3` rad (to `θ⁴`,
/// the next term below 1e-20: a step of 1e-5 s turns a node by that much at 100 rad/s)
/// and below 0.1 rad (to `θ¹⁰`, the next term below 1e-22), by `sin_cos` above.
#[inline(always)]
fn half_angle_cos_sinc(theta2: f64) -> (f64, f64) {
    if theta2 < 1e-6 {
        let y = 0.25 * theta2;
        let cos = 1.0 + y * (-0.5 + y * (1.0 / 24.0));
        let sinc = 0.5 + y * (-0.5 / 6.0 + y * (0.5 / 120.0));
        (cos, sinc)
    } else if theta2 < 1e-2 {
        const COS: [f64; 6] =
            [1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0];
        const SINC: [f64; 6] =
            [0.5, -0.5 / 6.0, 0.5 / 120.0, -0.5 / 5040.0, 0.5 / 362880.0, -0.5 / 39916800.0];
        let y = 0.25 * theta2;
        let horner = |c: &[f64; 6]| c.iter().rev().fold(0.0, |acc, &k| acc * y + k);
        (horner(&COS), horner(&SINC))
    } else {
        let theta = theta2.sqrt();
        let (sin, cos) = (0.5 * theta).sin_cos();
        (cos, sin / theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The free rotation is the exact flow of Euler's equations for `J = (1, 1, 2)`: it
    /// conserves the lab-frame angular momentum `q (J ω)` and the kinetic energy, and two
    /// half steps are one whole step.
    #[test]
    fn free_rotation_conserves_angular_momentum_and_is_a_flow() {
        let j = Vector3::new(1.0, 1.0, 2.0);
        let q0 = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let w0 = Vector3::new(3.0, -1.5, 2.5);
        let momentum = |q: &UnitQuaternion<f64>, w: &Vector3<f64>| q * w.component_mul(&j);
        let (mut q, mut w) = (q0, w0);
        for _ in 0..1000 {
            free_rotation(&mut q, &mut w, 1.0, 1e-3);
        }
        // Observed after 1000 steps: 1.5e-13 in L, 2e-13 in 2T (round-off).
        assert!((momentum(&q, &w) - momentum(&q0, &w0)).norm() < 1e-12);
        assert!((w.component_mul(&j).dot(&w) - w0.component_mul(&j).dot(&w0)).abs() < 1e-12);
        let (mut qa, mut wa) = (q0, w0);
        free_rotation(&mut qa, &mut wa, 1.0, 0.5);
        free_rotation(&mut qa, &mut wa, 1.0, 0.5);
        let (mut qb, mut wb) = (q0, w0);
        free_rotation(&mut qb, &mut wb, 1.0, 1.0);
        assert!(
            qa.angle_to(&qb) < 1e-14 && (wa - wb).norm() < 1e-14,
            "observed 4.5e-16 rad, 1.4e-15 rad/s"
        );
    }

    #[test]
    fn half_angle_series_match_the_trigonometric_functions() {
        for theta in [1e-9f64, 1e-4, 0.00099, 0.00101, 0.03, 0.0999, 0.1001, 2.0] {
            let (c, s) = half_angle_cos_sinc(theta * theta);
            assert!((c - (0.5 * theta).cos()).abs() < 2e-16, "{theta}");
            assert!((s * theta - (0.5 * theta).sin()).abs() < 2e-16, "{theta}");
        }
    }
}
