//! The simulator: position Verlet with the exact damped kick (docs/model.md, Discretisation and Dynamics).
//!
//! One step of length `h` from `(q_n, v_n)`:
//! `q ← q_n + h/2 v_n`; `f = −∂V_h/∂q (q; α(t_n + h/2))`;
//! `v_{n+1} = e^(−λh) v_n + (1 − e^(−λh))/λ · f/m`; `q_{n+1} = q + h/2 v_{n+1}`.

use crate::contact::{Contact, Obstacle};
use crate::damping::{Damping, Kick};
use crate::error::SimError;
use crate::fma::mul_add;
use crate::forces::Forces;
use crate::recorder::{Energy, Probe, Recording, Sample, Sampling};
use crate::schedule::{Schedule, Segment};
use crate::stability::{self, StabilityEstimate};
use crate::state::{LumpedMass, State};
use muscle_energy::{Activations, StoredEnergy, StressBatch};
use std::ops::ControlFlow;

/// Everything about a run that is not the arm or the activations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Time step `Δt`, s (paper: 1e-5).
    pub time_step: f64,
    /// Damping model (default: mass-proportional, 6 s⁻¹).
    pub damping: Damping,
    /// Run even with `Δt` above the stability estimate (for experiments only).
    pub allow_unstable_time_step: bool,
    /// A rigid disc the arm pushes against (the grasp), through a penalty potential.
    pub obstacle: Option<Obstacle>,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            time_step: 1e-5,
            damping: Damping::default(),
            allow_unstable_time_step: false,
            obstacle: None,
        }
    }
}

/// How a run ended without error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// Reached the end time.
    Finished,
    /// The progress callback asked to stop; what was recorded is kept.
    Stopped,
}

/// Reported to the progress callback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Steps taken.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// The run's end time, s.
    pub end_time: f64,
}

/// The damped Hamiltonian arm under a schedule of activations.
#[derive(Clone, Debug)]
pub struct Simulator {
    energy: StoredEnergy,
    schedule: Schedule,
    parameters: Parameters,
    mass: LumpedMass,
    state: State,
    forces: Forces,
    /// Per node: translational and rotational kick coefficients.
    decay_t: Vec<f64>,
    gain_t: Vec<f64>,
    decay_r: Vec<f64>,
    gain_r: Vec<f64>,
    /// The translational and rotational decay when each is the same at every free node.
    uniform_decay: Option<(f64, f64)>,
    /// Element-major activations in use.
    activations: Vec<f64>,
    /// Index of the constant interval they are (a schedule piece, or one per
    /// [`Simulator::set_activations`] after it); `None` on a ramp.
    interval: Option<usize>,
    /// The last interval index given out.
    last_interval: usize,
    /// The step at which the schedule next changes the activations (`u64::MAX`: never).
    next_change: u64,
    steps: u64,
    stability: StabilityEstimate,
    failure: Option<SimError>,
}

impl Simulator {
    /// A simulator of the arm of `energy` at rest, driven by `schedule`.
    ///
    /// Refuses a time step above the stability estimate (unless
    /// [`Parameters::allow_unstable_time_step`]).
    pub fn new(
        energy: &StoredEnergy,
        schedule: Schedule,
        parameters: Parameters,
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
        if schedule.muscles() != energy.muscle_count() || schedule.elements() != energy.elements() {
            return Err(SimError::Shape {
                what: "schedule activations (muscles × elements)",
                expected: energy.muscle_count() * energy.elements(),
                got: schedule.muscles() * schedule.elements(),
            });
        }
        let mass = LumpedMass::of(&arm, arm.density);
        let (lt, lr) = parameters.damping.decay_rates(&arm, &mass);
        let kicks = |lambda: &[f64], m: &[f64]| -> (Vec<f64>, Vec<f64>) {
            lambda
                .iter()
                .zip(m)
                .map(
                    |(&l, &m)| {
                        if m > 0.0 { Kick::new(h, l, m) } else { Kick { decay: 0.0, gain: 0.0 } }
                    },
                )
                .map(|k| (k.decay, k.gain))
                .unzip()
        };
        let (decay_t, gain_t) = kicks(&lt, &mass.translational);
        let (decay_r, gain_r) = kicks(&lr, &mass.rotational);
        let same = |c: &[f64]| c[1..].iter().all(|d| d.to_bits() == c[1].to_bits());
        let uniform_decay = (same(&decay_t) && same(&decay_r)).then(|| (decay_t[1], decay_r[1]));
        let mut forces = Forces::new(StressBatch::new(energy)?, arm.element_length());
        if let Some(obstacle) = parameters.obstacle {
            obstacle.validate()?;
            forces.contact = Some(Contact::new(obstacle, &arm.node_radii(), arm.element_length()));
        }
        let mut sim = Self {
            energy: energy.clone(),
            schedule,
            parameters,
            mass,
            state: State::rest(&arm),
            forces,
            decay_t,
            gain_t,
            decay_r,
            gain_r,
            uniform_decay,
            activations: vec![0.0; energy.muscle_count() * energy.elements()],
            interval: None,
            last_interval: 0,
            next_change: 0,
            steps: 0,
            stability: StabilityEstimate {
                passive_frequency: 0.0,
                max_frequency: 0.0,
                max_time_step: 0.0,
                lanczos_steps: 0,
            },
            failure: None,
        };
        sim.follow_schedule();
        sim.estimate_and_check()?;
        Ok(sim)
    }

    /// The same simulator started from `state` (time 0, at the start of its schedule)
    /// instead of rest; the stability bound is redone about it.
    pub fn with_state(mut self, state: State) -> Result<Self, SimError> {
        if state.elements() != self.energy.elements() {
            return Err(SimError::Shape {
                what: "state nodes",
                expected: self.energy.elements() + 1,
                got: state.elements() + 1,
            });
        }
        self.state = state;
        self.steps = 0;
        self.failure = None;
        self.interval = None;
        self.last_interval = 0;
        self.follow_schedule();
        self.estimate_and_check()?;
        Ok(self)
    }

    /// Bounds `ω_max` over every activation in `[0, 1]` about the current state (module
    /// [`stability`]) and refuses a time step above the bound.
    fn estimate_and_check(&mut self) -> Result<(), SimError> {
        self.stability = stability::estimate(
            &self.energy,
            &self.state,
            &self.mass,
            self.forces.contact.as_ref(),
        );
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
        let from = match self.interval {
            Some(k) if k < self.schedule.pieces().len() => k,
            _ => self.schedule.segment(n, h).piece(),
        };
        let segment = self.schedule.segment_after(from, n, h);
        self.next_change = self.schedule.next_change(segment, n, h);
        let interval = match segment {
            Segment::Hold(k) if self.interval == Some(k) => return,
            Segment::Hold(k) => Some(k),
            Segment::Ramp { .. } => None,
        };
        self.schedule.values_into(segment, &mut self.activations);
        self.load(interval);
    }

    /// Hands `self.activations` to the force loop as constant interval `interval`.
    fn load(&mut self, interval: Option<usize>) {
        // Same shape as the batch, checked in `new` and `set_activations`.
        let _ = self.forces.batch.set_activation_values(&self.activations);
        self.interval = interval;
        if let Some(k) = interval {
            self.last_interval = k;
        }
    }

    /// Holds `activations` from the next step on, until they are changed again: the
    /// pieces of the schedule that have not started yet are dropped. `O(M·N)`, no new
    /// stability estimate (the bound holds for every activation in `[0, 1]`). A change
    /// opens a new constant interval (the `piece` of the samples that follow, one more
    /// than the last); setting the activations already held changes nothing.
    pub fn set_activations(&mut self, activations: &Activations) -> Result<(), SimError> {
        let values = activations.as_slice();
        if activations.muscles() != self.energy.muscle_count()
            || values.len() != self.activations.len()
        {
            return Err(SimError::Shape {
                what: "activations (muscles × elements)",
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
        self.load(Some(self.last_interval + 1));
        Ok(())
    }

    /// Adds the impulse `impulse` (N·s, N·s, N·m·s along `x`, `y`, `θ`) to free node
    /// `node` (1 = next to the base, N = the tip): its velocity jumps by `impulse / m`
    /// (the rotational part by `/ J`), as a blow of negligible duration would leave it.
    /// The potential is unchanged, so `H` jumps by the kinetic energy given.
    pub fn apply_impulse(&mut self, node: usize, impulse: [f64; 3]) -> Result<(), SimError> {
        let n = self.state.elements();
        if !(1..=n).contains(&node) {
            return Err(SimError::Parameter {
                field: "impulse.node",
                value: node.to_string(),
                allowed: "a free node, 1 ..= N (the base is clamped)",
            });
        }
        if !impulse.iter().all(|v| v.is_finite()) {
            return Err(SimError::Parameter {
                field: "impulse",
                value: format!("{impulse:?}"),
                allowed: "finite N·s, N·s, N·m·s",
            });
        }
        let s = &mut self.state;
        s.vx[node] += impulse[0] / self.mass.translational[node];
        s.vy[node] += impulse[1] / self.mass.translational[node];
        s.omega[node] += impulse[2] / self.mass.rotational[node];
        Ok(())
    }

    /// The stability bound for this arm about its initial state, valid for every
    /// activation in `[0, 1]`.
    pub fn stability(&self) -> StabilityEstimate {
        self.stability
    }

    /// The run's parameters.
    pub fn parameters(&self) -> &Parameters {
        &self.parameters
    }

    /// The schedule (without the pieces that [`Simulator::set_activations`] dropped).
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The stored energy simulated.
    pub fn energy_model(&self) -> &StoredEnergy {
        &self.energy
    }

    /// The lumped masses.
    pub fn mass(&self) -> &LumpedMass {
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
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Element-major activations used by the last step (or the first, before any).
    pub fn activations(&self) -> &[f64] {
        &self.activations
    }

    /// The force (N, N) and couple (N·m) on every free node `1..=N` at the current
    /// state, `−∂V_h/∂q` with the current activations.
    pub fn forces(&mut self) -> Vec<[f64; 3]> {
        let s = &self.state;
        self.forces.evaluate(&s.ux, &s.y, &s.theta);
        (1..=s.elements()).map(|i| self.forces.node(i)).collect()
    }

    /// `H = T + V_h(α) + V_c` and its parts at the current state, with the current
    /// activations.
    pub fn energy(&mut self) -> Energy {
        let s = &self.state;
        self.forces.strains_of(&s.ux, &s.y, &s.theta);
        let (potential, elastic_potential) = self.forces.potential(&self.energy, &self.activations);
        let contact_potential = self.forces.contact_energy_at(&s.ux, &s.y);
        let mut translational_kinetic = 0.0;
        let mut rotational_kinetic = 0.0;
        for i in 1..=s.elements() {
            translational_kinetic +=
                0.5 * self.mass.translational[i] * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i]);
            rotational_kinetic += 0.5 * self.mass.rotational[i] * s.omega[i] * s.omega[i];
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
        let bad = self.advance();
        self.steps += 1;
        if bad != 0 {
            let err = self.diagnose();
            self.failure = Some(err.clone());
            return Err(err);
        }
        Ok(())
    }

    /// The step itself; returns non-zero when the new state is not finite.
    #[inline]
    fn advance(&mut self) -> u64 {
        let n = self.state.elements();
        let half = 0.5 * self.parameters.time_step;
        let s = &mut self.state;
        // Without an obstacle, the element loop drifts the positions it reads and the kick
        // redoes the drift, so that the half-drifted positions are never stored; the
        // obstacle needs them, so with one they are.
        if self.forces.contact.is_none() {
            self.forces.evaluate_drifted([&s.ux, &s.y, &s.theta], [&s.vx, &s.vy, &s.omega], half);
        } else {
            let (ux, y, th) = (&mut s.ux[1..=n], &mut s.y[1..=n], &mut s.theta[1..=n]);
            let (vx, vy, om) = (&s.vx[1..=n], &s.vy[1..=n], &s.omega[1..=n]);
            for k in 0..n {
                ux[k] = mul_add(half, vx[k], ux[k]);
                y[k] = mul_add(half, vy[k], y[k]);
                th[k] = mul_add(half, om[k], th[k]);
            }
            self.forces.evaluate(&s.ux, &s.y, &s.theta);
        }
        let f = &self.forces;
        let (fx1, fx0) = (&f.fx[1..=n], &f.fx[..n]);
        let (fy1, fy0) = (&f.fy[1..=n], &f.fy[..n]);
        let (ct, ch) = (&f.couple_tail[1..=n], &f.couple_head[..n]);
        let (dt, gt) = (&self.decay_t[1..=n], &self.gain_t[1..=n]);
        let (dr, gr) = (&self.decay_r[1..=n], &self.gain_r[1..=n]);
        let (ux, y, th) = (&mut s.ux[1..=n], &mut s.y[1..=n], &mut s.theta[1..=n]);
        let (vx, vy, om) = (&mut s.vx[1..=n], &mut s.vy[1..=n], &mut s.omega[1..=n]);
        let mut bad = 0u64;
        // The same loop with and without the obstacle (its nodal forces `cx`, `cy`, and
        // the half-drifted positions stored or not), and with the decays read per node
        // or, when they are the same at every node (mass-proportional damping), held in
        // registers.
        macro_rules! kick_and_drift {
            ($fx:expr, $fy:expr, $drifted:expr) => {
                match self.uniform_decay {
                    Some((dt, dr)) => kick_and_drift!($fx, $fy, $drifted, |_| dt, |_| dr),
                    None => {
                        kick_and_drift!($fx, $fy, $drifted, |k: usize| dt[k], |k: usize| dr[k])
                    }
                }
            };
            ($fx:expr, $fy:expr, $drifted:expr, $dt:expr, $dr:expr) => {
                for k in 0..n {
                    let (qx, qy, qt) = $drifted(k);
                    let v = mul_add($dt(k), vx[k], gt[k] * $fx(k));
                    let w = mul_add($dt(k), vy[k], gt[k] * $fy(k));
                    let o = mul_add($dr(k), om[k], gr[k] * (ct[k] - ch[k]));
                    let (a, b, c) =
                        (mul_add(half, v, qx), mul_add(half, w, qy), mul_add(half, o, qt));
                    (vx[k], vy[k], om[k], ux[k], y[k], th[k]) = (v, w, o, a, b, c);
                    bad |= non_finite(a) | non_finite(b) | non_finite(c);
                }
            };
        }
        match &f.contact {
            None => kick_and_drift!(
                |k: usize| fx1[k] - fx0[k],
                |k: usize| fy1[k] - fy0[k],
                |k: usize| (
                    mul_add(half, vx[k], ux[k]),
                    mul_add(half, vy[k], y[k]),
                    mul_add(half, om[k], th[k])
                )
            ),
            Some(c) => {
                let (cx, cy) = (&c.fx[1..=n], &c.fy[1..=n]);
                kick_and_drift!(
                    |k: usize| fx1[k] - fx0[k] + cx[k],
                    |k: usize| fy1[k] - fy0[k] + cy[k],
                    |k: usize| (ux[k], y[k], th[k])
                )
            }
        }
        bad
    }

    fn diagnose(&self) -> SimError {
        let s = &self.state;
        let n = s.elements();
        let (element, quantity) = self.forces.first_non_finite().unwrap_or_else(|| {
            let node = (1..=n)
                .find(|&i| {
                    ![s.ux[i], s.y[i], s.theta[i], s.vx[i], s.vy[i], s.omega[i]]
                        .iter()
                        .all(|v| v.is_finite())
                })
                .unwrap_or(n);
            (node - 1, "nodal state")
        });
        SimError::NonFinite {
            step: self.steps - 1,
            time: self.time(),
            element,
            s: self.energy.arm().element_s(element),
            quantity,
        }
    }

    /// Runs to `end_time` (s), recording into `recording`. Can be called again to go on.
    pub fn run_until(
        &mut self,
        end_time: f64,
        recording: &mut Recording,
    ) -> Result<RunStatus, SimError> {
        self.run_until_with(end_time, recording, u64::MAX, |_| ControlFlow::Continue(()))
    }

    /// [`Simulator::run_until`] calling `progress` every `progress_every` steps (and at
    /// the end); returning `ControlFlow::Break` stops the run, keeping the recording.
    pub fn run_until_with(
        &mut self,
        end_time: f64,
        recording: &mut Recording,
        progress_every: u64,
        mut progress: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<RunStatus, SimError> {
        if let Some(e) = &self.failure {
            return Err(e.clone());
        }
        let h = self.parameters.time_step;
        if !end_time.is_finite() || end_time < 0.0 {
            return Err(SimError::Parameter {
                field: "end_time",
                value: end_time.to_string(),
                allowed: "a finite time ≥ 0 s",
            });
        }
        self.prepare(recording)?;
        let every = recording.every.unwrap_or(u64::MAX);
        let end_step = (end_time / h).round() as u64;
        let progress_every = progress_every.max(1);
        self.record_due(recording, every);
        while self.steps < end_step {
            while recording.pending.last().is_some_and(|p| p.1 < self.steps) {
                recording.pending.pop();
            }
            let next_sample = (self.steps / every + 1).saturating_mul(every);
            let next_probe = recording.pending.last().map_or(u64::MAX, |p| p.1);
            let next_progress = (self.steps / progress_every + 1).saturating_mul(progress_every);
            let stop = end_step.min(next_sample).min(next_probe).min(next_progress);
            while self.steps < stop {
                self.step()?;
            }
            self.record_due(recording, every);
            if self.steps.is_multiple_of(progress_every) || self.steps == end_step {
                let p = Progress { step: self.steps, time: self.time(), end_time };
                if progress(&p).is_break() {
                    return Ok(RunStatus::Stopped);
                }
            }
        }
        Ok(RunStatus::Finished)
    }

    fn prepare(&self, recording: &mut Recording) -> Result<(), SimError> {
        let h = self.parameters.time_step;
        if recording.every.is_none() {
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
            recording.every = Some(every);
            recording.radii = self.energy.arm().node_radii();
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
            // Latest first, so that the next one is popped off the end; equal steps keep
            // the order asked for.
            pending.sort_by_key(|p| p.1);
            pending.retain(|p| p.1 >= self.steps);
            pending.reverse();
            recording.pending = pending;
        }
        Ok(())
    }

    fn record_due(&mut self, recording: &mut Recording, every: u64) {
        let step = self.steps;
        let sample_due =
            step.is_multiple_of(every) && recording.samples.last().is_none_or(|s| s.step != step);
        let probe_due = recording.pending.last().is_some_and(|p| p.1 == step);
        if !sample_due && !probe_due {
            return;
        }
        let energy = self.energy();
        let tip = self.state.tip();
        if sample_due {
            recording.samples.push(Sample {
                step,
                time: self.time(),
                piece: self.interval,
                energy,
                tip,
            });
            if recording.options.shape {
                recording
                    .shapes
                    .extend((0..=self.state.elements()).map(|i| self.state.node_pose(i)));
            }
        }
        while let Some(&(t, _)) = recording.pending.last().filter(|p| p.1 == step) {
            recording.pending.pop();
            recording.probes.push(Probe {
                requested_time: t,
                step,
                time: self.time(),
                tip,
                energy,
                poses: self.state.poses(),
            });
        }
    }
}

/// Non-zero (the sign bit) when `x` is NaN or infinite: its exponent is all ones, and
/// adding one to the exponent field carries into the sign bit. Integer operations, so the
/// loop stays vectorised.
#[inline(always)]
fn non_finite(x: f64) -> u64 {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    ((x.to_bits() & EXPONENT).wrapping_add(1 << 52)) & (1 << 63)
}
