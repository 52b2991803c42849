//! Feedback: activations decided while the arm moves, from its time and state.
//!
//! A [`Controller`] is asked every `k` steps; what it answers is held for the next `k`
//! steps through [`Simulator::set_activations`], so between two calls the arm is the
//! energy-shaped arm of Proposition 2 and `H` does not rise. A step-by-step driver from
//! outside (an environment's `step(time, activations)`) is the same two calls:
//! `set_activations`, then [`Simulator::run_until`].

use crate::error::SimError;
use crate::integrator::{RunStatus, Simulator};
use crate::recorder::Recording;
use crate::state::State;
use muscle_energy::Activations;

/// Decides the activations from the simulated time and the arm's state.
pub trait Controller {
    /// The activations to hold from `time` (s) on, given `state`, written into
    /// `activations` (on entry: the ones in use, or those of the last call).
    fn control(&mut self, time: f64, state: &State, activations: &mut Activations);
}

impl<F: FnMut(f64, &State, &mut Activations)> Controller for F {
    fn control(&mut self, time: f64, state: &State, activations: &mut Activations) {
        self(time, state, activations)
    }
}

impl Simulator {
    /// Runs to `end_time` (s) under `controller`, asked at every step that is a multiple
    /// of `every` (≥ 1) steps, recording into `recording`; can be called again to go on.
    pub fn run_controlled(
        &mut self,
        end_time: f64,
        every: u64,
        controller: &mut impl Controller,
        recording: &mut Recording,
    ) -> Result<RunStatus, SimError> {
        let h = self.parameters().time_step;
        if every == 0 {
            return Err(SimError::Parameter {
                field: "every",
                value: "0".into(),
                allowed: "a whole number of steps ≥ 1",
            });
        }
        if !end_time.is_finite() || end_time < 0.0 {
            return Err(SimError::Parameter {
                field: "end_time",
                value: end_time.to_string(),
                allowed: "a finite time ≥ 0 s",
            });
        }
        let end_step = (end_time / h).round() as u64;
        let muscles = self.energy_model().muscle_count();
        // A ramp's interpolation can round a hair outside [0, 1]; nothing else is clamped.
        let held = self.activations().iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let mut command = Activations::from_element_major(muscles, held)?;
        loop {
            if self.steps().is_multiple_of(every) && self.steps() < end_step {
                controller.control(self.time(), self.state(), &mut command);
                self.set_activations(&command)?;
            }
            let next = ((self.steps() / every + 1).saturating_mul(every)).min(end_step);
            let status = self.run_until(next as f64 * h, recording)?;
            if status == RunStatus::Stopped || self.steps() >= end_step {
                return Ok(status);
            }
        }
    }
}
