//! Feedback beyond the paper: re-planning toward a moving target.
//!
//! Every `1/rate` seconds the controller solves the paper's reach problem (eq. (14),
//! bilevel-opt's projected Newton) for where the target is, starting from the activations
//! the arm holds, and hands the optimum to the running simulator
//! ([`Simulator::run_controlled`]); between re-plans the arm is the energy-shaped arm of
//! Proposition 2. The target goes round a circle; the same loop with the target held
//! still at the circle's start gives the error that no motion adds.
//!
//! `cargo run --release -p dynamics-sim --example track` prints the tracking error (mean
//! and worst over the second lap) for re-planning at 10, 20 and 50 Hz, and the error for
//! the target held still; `cargo test --release -p dynamics-sim --example track` checks it.

use bilevel_opt::{OptimizerOptions, Problem, Reach, optimize_from};
use dynamics_sim::{
    Controller, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator, State,
};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use std::f64::consts::TAU;

/// The target's path: a circle of radius `radius` (m) about `center` (m), one lap per
/// `period` seconds, starting at angle 0; `period = ∞` holds it still.
#[derive(Clone, Copy, Debug)]
struct Circle {
    center: [f64; 2],
    radius: f64,
    period: f64,
}

impl Circle {
    fn at(&self, t: f64) -> [f64; 2] {
        let phase = if self.period.is_finite() { TAU * t / self.period } else { 0.0 };
        [self.center[0] + self.radius * phase.cos(), self.center[1] + self.radius * phase.sin()]
    }
}

/// Re-plans the reach toward the target at each call, warm-started from the activations
/// held; keeps them when the optimiser fails (and counts it).
struct Replanner {
    energy: StoredEnergy,
    options: OptimizerOptions,
    target: Circle,
    /// How far ahead of the arm's time the target is planned for, s.
    lead: f64,
    replans: usize,
    failures: usize,
    seconds: f64,
}

impl Controller for Replanner {
    fn control(&mut self, time: f64, _state: &State, activations: &mut Activations) {
        let clock = std::time::Instant::now();
        let planned = Reach::paper(self.target.at(time + self.lead))
            .and_then(|task| Problem::new(self.energy.clone(), task))
            .map_err(|e| e.to_string())
            .and_then(|p| optimize_from(&p, &self.options, activations).map_err(|e| e.to_string()));
        match planned {
            Ok(solution) => *activations = solution.activations,
            Err(_) => self.failures += 1,
        }
        self.replans += 1;
        self.seconds += clock.elapsed().as_secs_f64();
    }
}

/// What one tracking run measured.
#[derive(Clone, Copy, Debug)]
struct Tracking {
    /// Mean and largest tip-to-target distance over the second lap, m.
    mean_error: f64,
    worst_error: f64,
    /// Re-plans made, failed, and the mean time of one, s.
    replans: usize,
    failures: usize,
    seconds_per_replan: f64,
}

/// Tracks `target` for two laps of `lap` seconds (N = 50, Δt = 1e-4 s), re-planning at
/// `rate` Hz.
fn track(target: Circle, lap: f64, rate: f64, lead: f64) -> Tracking {
    let energy =
        StoredEnergy::octopus(Arm { elements: 50, ..Arm::default() }, &MuscleParameters::default())
            .unwrap();
    let rest = Activations::zeros(energy.muscle_count(), energy.elements());
    let p = Parameters { time_step: 1e-4, ..Parameters::default() };
    let mut sim = Simulator::new(&energy, Schedule::constant(rest), p).unwrap();
    let mut replanner = Replanner {
        energy: energy.clone(),
        options: OptimizerOptions::default(),
        target,
        lead,
        replans: 0,
        failures: 0,
        seconds: 0.0,
    };
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::Rate(200.0),
        shape: false,
        probe_times: vec![],
    });
    let every = (1.0 / (rate * p.time_step)).round() as u64;
    sim.run_controlled(2.0 * lap, every, &mut replanner, &mut rec).unwrap();
    let errors: Vec<f64> = rec
        .samples
        .iter()
        .filter(|s| s.time >= lap)
        .map(|s| {
            let q = target.at(s.time);
            (s.tip.x - q[0]).hypot(s.tip.y - q[1])
        })
        .collect();
    Tracking {
        mean_error: errors.iter().sum::<f64>() / errors.len() as f64,
        worst_error: errors.iter().copied().fold(0.0, f64::max),
        replans: replanner.replans,
        failures: replanner.failures,
        seconds_per_replan: replanner.seconds / replanner.replans as f64,
    }
}

const MOVING: Circle = Circle { center: [0.10, 0.10], radius: 0.02, period: 4.0 };
const STILL: Circle = Circle { period: f64::INFINITY, ..MOVING };

/// The arm reaches a new equilibrium in about half a second (damping 6 s⁻¹): planning
/// for where the target will be 0.35 s on cuts the lag (measured best of 0.2, 0.35, 0.5 s).
const LEAD: f64 = 0.35;

fn main() {
    println!(
        "target: circle of {} m about {:?} m, {} s per lap; N = 50, Δt = 1e-4 s; second lap",
        MOVING.radius, MOVING.center, MOVING.period
    );
    for (rate, lead) in [(20.0, 0.0), (10.0, LEAD), (20.0, LEAD), (50.0, LEAD)] {
        let t = track(MOVING, MOVING.period, rate, lead);
        println!(
            "re-plan at {rate} Hz, {lead} s ahead: mean error {:.2} mm, worst {:.2} mm; {} re-plans ({} failed), {:.2} ms each",
            1e3 * t.mean_error,
            1e3 * t.worst_error,
            t.replans,
            t.failures,
            1e3 * t.seconds_per_replan
        );
    }
    let t = track(STILL, MOVING.period, 20.0, LEAD);
    println!(
        "held still, 20 Hz: mean error {:.2e} mm, worst {:.2e} mm",
        1e3 * t.mean_error,
        1e3 * t.worst_error
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Observed: 9.1 mm mean, 17 mm worst while the target moves at 31 mm/s (13.6 mm
    /// mean without the lead); 1.1e-6 m worst once it holds still.
    #[test]
    fn replanning_at_20_hz_tracks_the_moving_target() {
        let moving = track(MOVING, MOVING.period, 20.0, LEAD);
        let lagging = track(MOVING, MOVING.period, 20.0, 0.0);
        let still = track(STILL, MOVING.period, 20.0, LEAD);
        println!("moving {moving:?}\nwithout the lead {lagging:?}\nstill {still:?}");
        assert_eq!((moving.failures, moving.replans), (0, 160));
        assert!(moving.mean_error < 0.010 && moving.worst_error < 0.020, "{moving:?}");
        assert!(moving.mean_error < 0.8 * lagging.mean_error, "{moving:?} {lagging:?}");
        assert!(still.worst_error < 3e-6, "{still:?}");
    }
}
