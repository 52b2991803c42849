//! `optimize_reach`, `optimize_grasp`: the optimal constant activations of eq. (14),
//! `min J(α) = ½ Σ_j ℓ Σ_m α_mj² + T` over `0 ≤ α ≤ 1`, as `cargo xtask reach|grasp
//! --statics-only` computes them (`bilevel_opt::optimize` with the scenario's options).

use crate::args::{invalid, number, point, refused};
use crate::arm::Arm;
use crate::statics::equilibrium_dict;
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use octoarm::bilevel_opt::{Grasp, Method, OptimizerOptions, Problem, Reach, Solution, optimize};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Largest `max_iterations` accepted (as in a scenario file).
const MAX_ITERATIONS: usize = 100_000_000;

/// The optimiser's options from the arguments, with the method's own iteration budget
/// when `max_iterations` is `None` (as a scenario without `[optimizer] max_iterations`).
pub fn options(
    method: &str,
    tolerance: f64,
    max_iterations: Option<i64>,
) -> PyResult<OptimizerOptions> {
    let method: Method = method.parse().map_err(|e| refused("method", e))?;
    let mut options = OptimizerOptions::new(method);
    options.tolerance =
        number("tolerance", tolerance, "a finite number > 0 and < 1", |x| x > 0.0 && x < 1.0)?;
    if let Some(k) = max_iterations {
        if !(1..=MAX_ITERATIONS as i64).contains(&k) {
            return Err(invalid(
                "max_iterations",
                k,
                format!("an integer from 1 to {MAX_ITERATIONS}"),
            ));
        }
        options.max_iterations = k as usize;
    }
    Ok(options)
}

/// The fields of `octoarm.Solution`: `activations` (3, N), rows LM_t, LM_b, TM;
/// `equilibrium`; `cost` (total, activation, task; m); the optimiser's `iterations`,
/// `evaluations`, `starts`, `converged`, `kkt_residual`, `seconds` and `method`.
fn solution_dict<'py>(py: Python<'py>, sol: &Solution) -> PyResult<Bound<'py, PyDict>> {
    let a = &sol.activations;
    let n = a.elements();
    let activations = Array2::from_shape_fn((a.muscles(), n), |(m, j)| a.get(m, j));
    let cost = PyDict::new(py);
    cost.set_item("total", sol.cost.total)?;
    cost.set_item("activation", sol.cost.activation)?;
    cost.set_item("task", sol.cost.task)?;
    let d = PyDict::new(py);
    d.set_item("activations", activations.into_pyarray(py))?;
    d.set_item("equilibrium", equilibrium_dict(py, &sol.equilibrium)?)?;
    d.set_item("cost", cost)?;
    let r = &sol.report;
    d.set_item("iterations", r.iterations)?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("starts", r.starts)?;
    d.set_item("converged", r.converged)?;
    d.set_item("kkt_residual", r.kkt_residual)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("method", r.method.name())?;
    Ok(d)
}

/// Solves `problem` with the GIL released.
fn solve<'py>(
    py: Python<'py>,
    problem: Problem,
    options: OptimizerOptions,
) -> PyResult<(Solution, Bound<'py, PyDict>)> {
    let sol = py
        .detach(|| optimize(&problem, &options))
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let d = solution_dict(py, &sol)?;
    Ok((sol, d))
}

/// The optimal activations that bring the tip of `arm` to `target` (x, y in m), with
/// `T = μ_tip ½ |r* − r_N|²`; a dict of the `Solution` fields and `target`, `tip_error`
/// (m). A target out of reach is a solution with its tip error.
#[pyfunction]
#[pyo3(signature = (arm, target, mu_tip=1e5, method="projected-newton", tolerance=1e-8, max_iterations=None))]
pub fn optimize_reach<'py>(
    py: Python<'py>,
    arm: &Bound<'py, Arm>,
    target: &Bound<'py, PyAny>,
    mu_tip: f64,
    method: &str,
    tolerance: f64,
    max_iterations: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let target = point(target, "target")?;
    let mu_tip = number("mu_tip", mu_tip, "a finite number > 0 (1/m)", |x| x > 0.0)?;
    let options = options(method, tolerance, max_iterations)?;
    let reach = Reach::new(target, mu_tip).map_err(|e| refused("target", e))?;
    let problem = Problem::new(arm.get().energy()?, reach).map_err(|e| refused("target", e))?;
    let (sol, d) = solve(py, problem, options)?;
    d.set_item("target", target.to_vec())?;
    d.set_item("tip_error", reach.tip_error(&sol.equilibrium.poses))?;
    Ok(d)
}

/// The optimal activations that wrap the distal arm (`s ≥ grasp_from · L0`) around the
/// disc at `center` (m) of `radius` (m), pull weight `mu_grasp` (1/m); a dict of the
/// `Solution` fields and `contact_fraction`, `max_penetration` (m), `wrap_angle` (rad).
#[pyfunction]
#[pyo3(signature = (arm, center, radius, mu_grasp=1e5, grasp_from=0.4, method="projected-newton", tolerance=None, max_iterations=None))]
pub fn optimize_grasp<'py>(
    py: Python<'py>,
    arm: &Bound<'py, Arm>,
    center: &Bound<'py, PyAny>,
    radius: f64,
    mu_grasp: f64,
    grasp_from: f64,
    method: &str,
    tolerance: Option<f64>,
    max_iterations: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let center = point(center, "center")?;
    let radius = number("radius", radius, "a finite number > 0 (m)", |x| x > 0.0)?;
    let mu_grasp = number("mu_grasp", mu_grasp, "a finite number > 0 (1/m)", |x| x > 0.0)?;
    let from_fraction =
        number("grasp_from", grasp_from, "a fraction of the arm length in [0, 1)", |x| {
            (0.0..1.0).contains(&x)
        })?;
    let mut options = options(
        method,
        tolerance.unwrap_or(OptimizerOptions::default().tolerance),
        max_iterations,
    )?;
    // Projected Newton's grasp defaults, as in a scenario file (bilevel_opt::Grasp's docs).
    if options.method == Method::ProjectedNewton {
        if tolerance.is_none() {
            options.tolerance = Grasp::TOLERANCE;
        }
        if max_iterations.is_none() {
            options.max_iterations = Grasp::MAX_ITERATIONS;
        }
    }
    let grasp = Grasp {
        mu_grasp,
        from_fraction,
        ..Grasp::paper(center, radius).map_err(|e| refused("center", e))?
    };
    let arm = arm.get();
    let problem = Problem::new(arm.energy()?, grasp).map_err(|e| refused("center", e))?;
    let (sol, d) = solve(py, problem, options)?;
    let diag = grasp.diagnostics(&arm.arm, &sol.equilibrium.poses);
    d.set_item("contact_fraction", diag.contact_fraction)?;
    d.set_item("max_penetration", diag.max_penetration)?;
    d.set_item("wrap_angle", diag.wrap_angle)?;
    Ok(d)
}
