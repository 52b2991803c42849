//! `solve_statics`: the arm's equilibrium `P(w_j; u_j) = 0` in every element for given
//! activations (Proposition 3), integrated from the clamped base (eq. (1)).

use crate::args::{profile, refused};
use crate::arm::Arm;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1};
use octoarm::muscle_energy::Activations;
use octoarm::statics_solver::{self, Equilibrium};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The fields of `octoarm.Equilibrium`: `position` (2, N + 1) m, `angle` (N + 1,) rad,
/// `strains` (3, N) (ν1, ν2, κ in 1/m), `tip` (3,) (x m, y m, θ rad), `max_residual`
/// (N or N·m), `indefinite_elements`, `newton_iterations`.
pub fn equilibrium_dict<'py>(py: Python<'py>, eq: &Equilibrium) -> PyResult<Bound<'py, PyDict>> {
    let nodes = eq.poses.len();
    let n = eq.strains.len();
    let position = Array2::from_shape_fn((2, nodes), |(d, i)| {
        let p = &eq.poses[i];
        if d == 0 { p.x } else { p.y }
    });
    let angle = Array1::from_iter(eq.poses.iter().map(|p| p.theta));
    let strains = Array2::from_shape_fn((3, n), |(d, j)| {
        let w = &eq.strains[j];
        [w.nu1, w.nu2, w.kappa][d]
    });
    let tip = eq.tip();
    let d = PyDict::new(py);
    d.set_item("position", position.into_pyarray(py))?;
    d.set_item("angle", angle.into_pyarray(py))?;
    d.set_item("strains", strains.into_pyarray(py))?;
    d.set_item("tip", PyArray1::from_slice(py, &[tip.x, tip.y, tip.theta]))?;
    d.set_item("max_residual", eq.max_residual())?;
    d.set_item("indefinite_elements", eq.indefinite_elements.clone())?;
    d.set_item("newton_iterations", eq.iterations)?;
    Ok(d)
}

/// The equilibrium of `arm` for the activations `lm_top`, `lm_bottom`, `tm` (each a
/// number for every element or an (N,) array, in [0, 1]); a dict of
/// [`equilibrium_dict`]'s fields.
#[pyfunction]
#[pyo3(signature = (arm, lm_top=None, lm_bottom=None, tm=None))]
pub fn solve_statics<'py>(
    py: Python<'py>,
    arm: &Bound<'py, Arm>,
    lm_top: Option<&Bound<'py, PyAny>>,
    lm_bottom: Option<&Bound<'py, PyAny>>,
    tm: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let arm = arm.get();
    let n = arm.arm.elements;
    let read = |obj: Option<&Bound<'py, PyAny>>, name| match obj {
        Some(o) => profile(o, name, n),
        None => Ok(vec![0.0; n]),
    };
    let profiles = [read(lm_top, "lm_top")?, read(lm_bottom, "lm_bottom")?, read(tm, "tm")?];
    let activations = Activations::from_profiles(&profiles).map_err(|e| refused("lm_top", e))?;
    let energy = &arm.stored_energy();
    let eq = py
        .detach(|| statics_solver::solve(energy, &activations))
        .map_err(|e| refused("lm_top`, `lm_bottom`, `tm", e))?;
    equilibrium_dict(py, &eq)
}
