//! octoarm-py: the octoarm library for Python — the extension module `octoarm._octoarm`
//! of the `octoarm` package (python/), built by maturin.
//!
//! Every number comes from the Rust layers that `cargo xtask` runs: the statics
//! `P(w; α) = 0` (Proposition 3) of `statics_solver`, the optimal constant activations of
//! eq. (14) of `bilevel_opt`, the damped Hamiltonian arm of eq. (3) of `dynamics_sim` and
//! the scenario runs of `octoarm::run`; this crate only converts arguments and results.
//!
//! - [`arm`]: `Arm`, the arm and its muscles (Table I and II, SI units), picklable.
//! - [`args`]: Python arguments to the layers' types; a bad one is a `ValueError` (or a
//!   `TypeError`) naming the argument, its value and what is allowed.
//! - [`statics`]: `solve_statics`.
//! - [`optimize`]: `optimize_reach`, `optimize_grasp`.
//! - [`simulate`]: `simulate` and the `shapes.npz` writer behind `Recording.save_npz`.
//! - [`environment`]: `ArmEnvironment`, COOMM's environment shape, stepping inside Rust.
//! - [`scenario`]: `run_scenario`, what `cargo xtask` computes and writes.
//!
//! Arrays follow PyElastica's layout: `(dim, n)` per time, time first in histories.
//! Every call that computes releases the GIL, so threads run in parallel.

mod args;
mod arm;
mod environment;
mod optimize;
mod scenario;
mod simulate;
mod statics;

use pyo3::prelude::*;

/// The extension module: its classes and functions are re-exported by `octoarm`.
#[pymodule]
fn _octoarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arm::Arm>()?;
    m.add_class::<environment::ArmEnvironment>()?;
    m.add_function(wrap_pyfunction!(statics::solve_statics, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_reach, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::save_shapes_npz, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::run_scenario, m)?)?;
    Ok(())
}
