//! `ArmEnvironment`: the shape of COOMM's environment (`reset()`, `step(time,
//! activations)`), so control and learning code written for PyElastica + COOMM ports:
//! the damped Hamiltonian arm of eq. (3) whose activations the caller sets before each
//! step, stepped inside Rust (`n_steps` per call) and recorded at `recording_fps`.

use crate::args::{activations, invalid, number};
use crate::arm::Arm;
use crate::simulate::{recording_dict, sim_error};
use numpy::IntoPyArray;
use numpy::PyArray1;
use numpy::ndarray::Array2;
use octoarm::dynamics_sim::{
    Damping, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator,
};
use octoarm::muscle_energy::{Activations, StoredEnergy};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Largest `n_steps` of one call.
const MAX_STEPS_PER_CALL: i64 = 1 << 40;

/// The arm (default: the paper's) from rest, simulated to `final_time` (s) at
/// `time_step` (s) with mass-proportional damping `damping_rate` (1/s), recorded at
/// `recording_fps` samples per simulated second. A `time_step` above the stability limit
/// is refused unless `allow_unstable_time_step` (for experiments: such a run diverges).
#[pyclass(module = "octoarm._octoarm", name = "ArmEnvironment", subclass)]
pub struct ArmEnvironment {
    arm: Arm,
    energy: StoredEnergy,
    parameters: Parameters,
    final_time: f64,
    recording_fps: f64,
    simulator: Option<Simulator>,
    recording: Recording,
    error: Option<String>,
}

impl ArmEnvironment {
    fn simulator(&mut self) -> PyResult<&mut Simulator> {
        self.simulator
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("ArmEnvironment: call reset() before step()"))
    }

    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.simulator.as_ref().expect("reset() made the simulator");
        let s = sim.state();
        let poses = s.poses();
        let velocities = s.velocities();
        let nodes = poses.len();
        let position =
            Array2::from_shape_fn(
                (2, nodes),
                |(d, i)| {
                    if d == 0 { poses[i].x } else { poses[i].y }
                },
            );
        let velocity = Array2::from_shape_fn((2, nodes), |(d, i)| {
            if d == 0 { velocities[i].vx } else { velocities[i].vy }
        });
        let d = PyDict::new(py);
        d.set_item("position", position.into_pyarray(py))?;
        d.set_item("velocity", velocity.into_pyarray(py))?;
        d.set_item("angle", PyArray1::from_iter(py, poses.iter().map(|p| p.theta)))?;
        d.set_item(
            "angular_velocity",
            PyArray1::from_iter(py, velocities.iter().map(|v| v.omega)),
        )?;
        Ok(d)
    }
}

#[pymethods]
impl ArmEnvironment {
    #[new]
    #[pyo3(signature = (final_time, time_step=1e-5, recording_fps=30.0, arm=None, damping_rate=6.0, allow_unstable_time_step=false))]
    fn new(
        final_time: f64,
        time_step: f64,
        recording_fps: f64,
        arm: Option<PyRef<'_, Arm>>,
        damping_rate: f64,
        allow_unstable_time_step: bool,
    ) -> PyResult<Self> {
        let final_time = number("final_time", final_time, "a finite number > 0 (s)", |x| x > 0.0)?;
        let h = number("time_step", time_step, "a finite number > 0 (s)", |x| x > 0.0)?;
        if h >= final_time {
            return Err(invalid(
                "time_step",
                h,
                format!("a time step < final_time = {final_time} s"),
            ));
        }
        let fps = number("recording_fps", recording_fps, "a finite number > 0 (1/s)", |x| x > 0.0)?;
        let rate =
            number("damping_rate", damping_rate, "a finite number ≥ 0 (1/s)", |x| x >= 0.0)?;
        let arm = arm.map_or_else(Arm::paper, |a| a.clone());
        let energy = arm.energy()?;
        let parameters = Parameters {
            time_step: h,
            damping: Damping::MassProportional { rate },
            allow_unstable_time_step,
            ..Parameters::default()
        };
        // Refuse an unstable step here, not at the first reset().
        let rest = Activations::zeros(energy.muscle_count(), energy.elements());
        Simulator::new(&energy, Schedule::constant(rest), parameters).map_err(|e| match e {
            octoarm::dynamics_sim::SimError::UnstableTimeStep { .. } => {
                crate::args::refused("time_step", e)
            }
            e => sim_error(e),
        })?;
        Ok(Self {
            arm,
            energy,
            parameters,
            final_time,
            recording_fps: fps,
            simulator: None,
            recording: Recording::new(RecordOptions::default()),
            error: None,
        })
    }

    /// The arm from rest, at time 0 with every muscle relaxed: `(total_steps, state)`,
    /// `total_steps = round(final_time / time_step)`, `state` as [`Self::step`] returns it.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<(u64, Bound<'py, PyDict>)> {
        let rest = Activations::zeros(self.energy.muscle_count(), self.energy.elements());
        let (energy, parameters) = (&self.energy, self.parameters);
        let sim = py
            .detach(|| Simulator::new(energy, Schedule::constant(rest), parameters))
            .map_err(sim_error)?;
        self.simulator = Some(sim);
        self.recording = Recording::new(RecordOptions {
            sampling: Sampling::Rate(self.recording_fps),
            shape: true,
            probe_times: Vec::new(),
        });
        self.error = None;
        let total = (self.final_time / self.parameters.time_step).round() as u64;
        Ok((total, self.state(py)?))
    }

    /// Holds `activations` ((3, N), rows LM_t, LM_b, TM, in [0, 1]) for `n_steps` steps
    /// of `time_step`: `(time, state, done)`, `time` the simulated time after them (s),
    /// `state` a dict of `position` (2, N + 1) m, `velocity` (2, N + 1) m/s, `angle`
    /// (N + 1,) rad, `angular_velocity` (N + 1,) rad/s; `done` is true once the state is
    /// not finite (the reason in `error`). `time` (s) is the caller's clock, as in COOMM;
    /// it must be finite.
    #[pyo3(signature = (time, activations, n_steps=1))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        time: f64,
        activations: &Bound<'py, PyAny>,
        n_steps: i64,
    ) -> PyResult<(f64, Bound<'py, PyDict>, bool)> {
        number("time", time, "a finite number (s)", |_| true)?;
        if !(1..=MAX_STEPS_PER_CALL).contains(&n_steps) {
            return Err(invalid(
                "n_steps",
                n_steps,
                format!("an integer from 1 to {MAX_STEPS_PER_CALL}"),
            ));
        }
        let a = self::activations(activations, "activations", self.arm.arm.elements)?;
        if self.error.is_none() {
            let recording = &mut self.recording;
            let sim = self.simulator.as_mut().ok_or_else(|| {
                PyRuntimeError::new_err("ArmEnvironment: call reset() before step()")
            })?;
            let h = self.parameters.time_step;
            let result = py.detach(|| {
                sim.set_activations(&a)?;
                let end = (sim.steps() + n_steps as u64) as f64 * h;
                sim.run_until(end, recording)
            });
            if let Err(e) = result {
                recording.truncate_to_finite();
                self.error = Some(e.to_string());
            }
        }
        let t = self.simulator()?.time();
        Ok((t, self.state(py)?, self.error.is_some()))
    }

    /// Why the simulation stopped (`None` while its state is finite).
    #[getter]
    fn error(&self) -> Option<String> {
        self.error.clone()
    }

    /// The arm simulated.
    #[getter]
    fn arm(&self) -> Arm {
        self.arm.clone()
    }

    /// Time step, s.
    #[getter]
    fn time_step(&self) -> f64 {
        self.parameters.time_step
    }

    /// The largest stable time step estimated for this arm, s.
    #[getter]
    fn stable_time_step(&mut self) -> PyResult<f64> {
        Ok(self.simulator()?.stability().max_time_step)
    }

    /// What was recorded since `reset()`: a dict of `octoarm.Recording`'s fields.
    #[pyo3(name = "_recording")]
    fn recording<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.simulator()?;
        let (steps, stable) = (sim.steps(), sim.stability().max_time_step);
        recording_dict(py, &self.recording, self.arm.arm.elements + 1, steps, 0.0, stable)
    }
}
