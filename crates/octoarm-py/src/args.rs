//! Python arguments to the layers' types. A value out of range is a `ValueError` worded
//! as the command line words a scenario field (`argument `dt` = -1: allowed a finite
//! number > 0 (s)`); a value of the wrong type is a `TypeError`. Every check happens
//! before any work, so nothing a caller passes reaches a Rust panic.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use octoarm::muscle_energy::Activations;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyFloat;
use std::fmt::Display;

/// `ValueError: argument `name` = value: allowed ...`.
pub fn invalid(name: &str, value: impl Display, allowed: impl Display) -> PyErr {
    PyValueError::new_err(format!("argument `{name}` = {value}: allowed {allowed}"))
}

/// `ValueError: argument `name`: why` for a refusal of the Rust layers, whose message
/// already holds the value and what is allowed.
pub fn refused(name: &str, why: impl Display) -> PyErr {
    PyValueError::new_err(format!("argument `{name}`: {why}"))
}

/// A finite number for which `ok` holds, else the `allowed` error.
pub fn number(name: &str, value: f64, allowed: &str, ok: impl Fn(f64) -> bool) -> PyResult<f64> {
    if value.is_finite() && ok(value) { Ok(value) } else { Err(invalid(name, value, allowed)) }
}

/// The float64 array `obj` as its shape and values in C order: a float64 numpy array
/// is read in place, anything else numpy can turn into one (a list, an int array) is
/// converted first.
pub fn array(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let read = |a: PyReadonlyArrayDyn<'_, f64>| {
        let shape = a.shape().to_vec();
        let values = match a.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => a.as_array().iter().copied().collect(),
        };
        (shape, values)
    };
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(read(a.readonly()));
    }
    let py = obj.py();
    let converted = py
        .import("numpy")?
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| type_error(name, obj, "a float64 array (or a sequence of numbers)"))?;
    let a = converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| type_error(name, obj, "a float64 array (or a sequence of numbers)"))?;
    Ok(read(a.readonly()))
}

/// `TypeError: argument `name`: expected ..., got <type>`.
pub fn type_error(name: &str, obj: &Bound<'_, PyAny>, expected: &str) -> PyErr {
    let got = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    PyTypeError::new_err(format!("argument `{name}`: expected {expected}, got {got}"))
}

/// Shapes as numpy prints them: `(3,)`, `(3, 100)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

const ACTIVATION: &str = "a number in [0, 1]";

/// One muscle's activation along the arm: a number for every element, or an `(N,)`
/// array, each value in [0, 1].
pub fn profile(obj: &Bound<'_, PyAny>, name: &str, elements: usize) -> PyResult<Vec<f64>> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        let v = f.value();
        return number(name, v, ACTIVATION, |x| (0.0..=1.0).contains(&x))
            .map(|v| vec![v; elements]);
    }
    let (shape, values) = array(obj, name)?;
    match shape.as_slice() {
        [] => {
            number(name, values[0], ACTIVATION, |x| (0.0..=1.0).contains(&x))?;
            Ok(vec![values[0]; elements])
        }
        [n] if *n == elements => {
            // The index is formatted only for the first value out of range.
            if let Some(j) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
                return Err(invalid(&format!("{name}[{j}]"), values[j], ACTIVATION));
            }
            Ok(values)
        }
        _ => Err(invalid(
            name,
            format!("an array of shape {}", shape_text(&shape)),
            format!("a number or an array of shape ({elements},), one value per element"),
        )),
    }
}

/// The activations of the three muscles: a `(3, N)` array, rows `LM_t`, `LM_b`, `TM`,
/// each value in [0, 1].
pub fn activations(obj: &Bound<'_, PyAny>, name: &str, elements: usize) -> PyResult<Activations> {
    let (shape, values) = array(obj, name)?;
    if shape != [3, elements] {
        return Err(invalid(
            name,
            format!("an array of shape {}", shape_text(&shape)),
            format!("an array of shape (3, {elements}): rows lm_top, lm_bottom, tm"),
        ));
    }
    if let Some(i) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
        let (m, j) = (i / elements, i % elements);
        return Err(invalid(&format!("{name}[{m}, {j}]"), values[i], ACTIVATION));
    }
    let rows: Vec<&[f64]> = values.chunks(elements).collect();
    Activations::from_profiles(&rows).map_err(|e| refused(name, e))
}

/// A point `[x, y]`, m, finite.
pub fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 2]> {
    let (shape, values) = array(obj, name)?;
    if shape != [2] {
        return Err(invalid(
            name,
            format!("an array of shape {}", shape_text(&shape)),
            "a point (x, y) in m",
        ));
    }
    for (k, axis) in ["x", "y"].iter().enumerate() {
        number(&format!("{name}.{axis}"), values[k], "a finite number (m)", |_| true)?;
    }
    Ok([values[0], values[1]])
}
