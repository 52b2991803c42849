//! `simulate`: the damped Hamiltonian arm of eq. (3) under constant pieces of activations
//! (the energy-shaping control of Proposition 2), as `cargo xtask reach` simulates its
//! optimal activations; and the `shapes.npz` writer of `Recording.save_npz`.

use crate::args::{activations, array, invalid, number, point, refused, shape_text, type_error};
use crate::arm::Arm;
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2, Array3};
use octoarm::dynamics_sim::{
    Damping, Obstacle, Parameters, RecordOptions, Recording, Sampling, Schedule, SimError,
    Simulator,
};
use octoarm::muscle_energy::Activations;
use octoarm::rod_kinematics::Disc;
use octoarm::run::DEFAULT_MAX_RECORDING_BYTES;
use pyo3::exceptions::{PyFloatingPointError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::path::Path;

/// A refusal of the simulator, naming the argument it concerns.
pub fn sim_error(e: SimError) -> PyErr {
    match &e {
        SimError::UnstableTimeStep { .. } => refused("dt", e),
        SimError::Parameter { field: "time_step", .. } => refused("dt", e),
        SimError::Parameter { field: "damping.rate", .. } => refused("damping_rate", e),
        SimError::Parameter { field, .. } if field.starts_with("obstacle") => {
            refused("obstacle", e)
        }
        SimError::NonFinite { .. } => PyFloatingPointError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// The activations argument: one (3, N) array, or a list (or tuple) of them, one per
/// switch time.
fn activation_pieces(obj: &Bound<'_, PyAny>, elements: usize) -> PyResult<Vec<Activations>> {
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        // A list of numbers nested three deep is a list of (3, N) arrays; two deep, one array.
        let (shape, _) = array(obj, "activations")?;
        if shape.len() == 3 || (shape.len() != 2 && !items.is_empty()) {
            return items
                .iter()
                .enumerate()
                .map(|(k, a)| activations(a, &format!("activations[{k}]"), elements))
                .collect();
        }
    }
    Ok(vec![activations(obj, "activations", elements)?])
}

/// `switch_times`: as many as pieces, from 0 s, strictly increasing, below `final_time`
/// (the checks of a scenario's `task.switch_times`).
fn check_switch_times(times: &[f64], count: usize, final_time: f64) -> PyResult<()> {
    let field = "switch_times";
    if times.len() != count {
        return Err(invalid(
            field,
            format!("{times:?}"),
            format!("{count} times (s), one per activations array"),
        ));
    }
    if times.first().is_some_and(|t| *t != 0.0) {
        return Err(invalid(
            field,
            format!("{times:?}"),
            "times starting at 0 s (the first activations act from the start)",
        ));
    }
    if times.windows(2).any(|w| !(w[1] > w[0])) || times.iter().any(|t| !t.is_finite()) {
        return Err(invalid(field, format!("{times:?}"), "strictly increasing finite times (s)"));
    }
    if times.last().is_some_and(|t| *t >= final_time) {
        return Err(invalid(
            field,
            format!("{times:?}"),
            format!("times below final_time = {final_time} s"),
        ));
    }
    Ok(())
}

/// The obstacle argument: `None`, or a mapping with `center` (x, y; m), `radius` (m) and
/// optionally `stiffness` (N/m² per unit length of arm).
pub fn obstacle(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Obstacle>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let dict = obj.cast::<PyDict>().map_err(|_| {
        type_error("obstacle", obj, "None or a dict with center, radius, stiffness")
    })?;
    for key in dict.keys() {
        let k: String = key.extract().unwrap_or_default();
        if !["center", "radius", "stiffness"].contains(&k.as_str()) {
            return Err(invalid(
                "obstacle",
                format!("a key {key}"),
                "the keys center, radius, stiffness",
            ));
        }
    }
    let get = |k: &str| dict.get_item(k);
    let center = match get("center")? {
        Some(c) => point(&c, "obstacle.center")?,
        None => return Err(invalid("obstacle.center", "(missing)", "a point (x, y) in m")),
    };
    let radius: f64 = match get("radius")? {
        Some(r) => r.extract().map_err(|_| type_error("obstacle.radius", &r, "a number (m)"))?,
        None => return Err(invalid("obstacle.radius", "(missing)", "a finite number > 0 (m)")),
    };
    let radius = number("obstacle.radius", radius, "a finite number > 0 (m)", |x| x > 0.0)?;
    let stiffness: f64 = match get("stiffness")? {
        Some(s) => s.extract().map_err(|_| type_error("obstacle.stiffness", &s, "a number"))?,
        None => Obstacle::DEFAULT_STIFFNESS,
    };
    let stiffness = number(
        "obstacle.stiffness",
        stiffness,
        "a finite number ≥ 0 (N/m² per unit length of arm)",
        |x| x >= 0.0,
    )?;
    let disc = Disc::new(center, radius).map_err(|e| refused("obstacle", e))?;
    Ok(Some(Obstacle { disc, stiffness }))
}

/// Simulates `arm` from rest under `activations` (one (3, N) array per entry of
/// `switch_times`, s) to `final_time` (s) at time step `dt` (s) with mass-proportional
/// damping `damping_rate` (1/s), recording `record_fps` samples per simulated second; a
/// dict of `octoarm.Recording`'s fields: `time` (n_t,) s, `position_collection`
/// (n_t, 3, N + 1) m (z = 0), `tip` (n_t, 3) (x m, y m, θ rad), `energy` (total,
/// kinetic, potential; J), `steps`, `seconds` (wall time of the stepping),
/// `stable_time_step` (s).
#[pyfunction]
#[pyo3(signature = (arm, activations, switch_times=vec![0.0], final_time=6.0, dt=1e-5, damping_rate=6.0, record_fps=100.0, obstacle=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    arm: &Bound<'py, Arm>,
    activations: &Bound<'py, PyAny>,
    switch_times: Vec<f64>,
    final_time: f64,
    dt: f64,
    damping_rate: f64,
    record_fps: f64,
    obstacle: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let arm = arm.get();
    let n = arm.arm.elements;
    let final_time = number("final_time", final_time, "a finite number > 0 (s)", |x| x > 0.0)?;
    let dt = number("dt", dt, "a finite number > 0 (s)", |x| x > 0.0)?;
    if dt >= final_time {
        return Err(invalid("dt", dt, format!("a time step < final_time = {final_time} s")));
    }
    let rate = number("damping_rate", damping_rate, "a finite number ≥ 0 (1/s)", |x| x >= 0.0)?;
    let fps = number("record_fps", record_fps, "a finite number > 0 (1/s)", |x| x > 0.0)?;
    let pieces = activation_pieces(activations, n)?;
    check_switch_times(&switch_times, pieces.len(), final_time)?;
    let obstacle = self::obstacle(obstacle)?;
    let record =
        RecordOptions { sampling: Sampling::Rate(fps), shape: true, probe_times: Vec::new() };
    let bytes = record.estimated_bytes(final_time, dt, n + 1);
    if bytes > DEFAULT_MAX_RECORDING_BYTES {
        return Err(invalid(
            "record_fps",
            fps,
            format!(
                "a rate whose recording fits in {} GiB (this one needs {:.2} GiB); lower record_fps or final_time",
                DEFAULT_MAX_RECORDING_BYTES >> 30,
                bytes as f64 / (1u64 << 30) as f64
            ),
        ));
    }
    let energy = arm.energy()?;
    let schedule =
        Schedule::from_pieces(switch_times.iter().zip(pieces).map(|(&t, a)| (t, 0.0, a)).collect())
            .map_err(|e| refused("switch_times", e))?;
    let parameters = Parameters {
        time_step: dt,
        damping: Damping::MassProportional { rate },
        obstacle,
        ..Parameters::default()
    };
    let (rec, steps, seconds, stable) = py
        .detach(|| -> Result<_, SimError> {
            let mut sim = Simulator::new(&energy, schedule, parameters)?;
            let mut rec = Recording::new(record);
            let clock = std::time::Instant::now();
            sim.run_until(final_time, &mut rec)?;
            Ok((rec, sim.steps(), clock.elapsed().as_secs_f64(), sim.stability().max_time_step))
        })
        .map_err(sim_error)?;
    recording_dict(py, &rec, n + 1, steps, seconds, stable)
}

pub fn recording_dict<'py>(
    py: Python<'py>,
    rec: &Recording,
    nodes: usize,
    steps: u64,
    seconds: f64,
    stable_time_step: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let n_t = rec.samples.len();
    let position = Array3::from_shape_vec((n_t, 3, nodes), rec.position_collection())
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let tip = Array2::from_shape_fn((n_t, 3), |(k, d)| {
        let t = &rec.samples[k].tip;
        [t.x, t.y, t.theta][d]
    });
    let column = |f: &dyn Fn(&octoarm::dynamics_sim::Sample) -> f64| {
        Array1::from_iter(rec.samples.iter().map(f)).into_pyarray(py)
    };
    let energy = PyDict::new(py);
    energy.set_item("total", column(&|s| s.energy.total()))?;
    energy.set_item("kinetic", column(&|s| s.energy.kinetic()))?;
    energy.set_item("potential", column(&|s| s.energy.potential))?;
    let d = PyDict::new(py);
    d.set_item("time", column(&|s| s.time))?;
    d.set_item("position_collection", position.into_pyarray(py))?;
    d.set_item("tip", tip.into_pyarray(py))?;
    d.set_item("energy", energy)?;
    d.set_item("steps", steps)?;
    d.set_item("seconds", seconds)?;
    d.set_item("stable_time_step", stable_time_step)?;
    Ok(d)
}

/// Writes `path` as the command line's `shapes.npz` (`octoarm::io::write_shapes`) for
/// `arm` sampled at `time` (n_t,) s with `position_collection` (n_t, 3, N + 1) m.
#[pyfunction]
pub fn save_shapes_npz(
    py: Python<'_>,
    path: std::path::PathBuf,
    arm: &Bound<'_, Arm>,
    time: &Bound<'_, PyAny>,
    position_collection: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let arm = arm.get().arm.clone();
    let (time_shape, time) = array(time, "time")?;
    let (shape, positions) = array(position_collection, "position_collection")?;
    let n_t = time.len();
    if time_shape.len() != 1 || shape != [n_t, 3, arm.elements + 1] {
        return Err(invalid(
            "position_collection",
            format!("an array of shape {}", shape_text(&shape)),
            format!("shape ({n_t}, 3, {}) for {n_t} times", arm.elements + 1),
        ));
    }
    let file_name = path.file_name().and_then(|f| f.to_str()).map(str::to_owned);
    let Some(name) = file_name else {
        return Err(invalid("path", path.display(), "a file path"));
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => Path::new(".").to_path_buf(),
    };
    py.detach(|| octoarm::io::write_shapes(&dir, &name, &arm, &time, &positions))
        .map(|_| ())
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
}
