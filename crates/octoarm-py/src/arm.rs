//! `Arm`: the tapered planar Cosserat arm (Table I) with its three muscles' maximum
//! stresses (Table II), SI units, checked by the model's own `validate`.

use crate::args::{invalid, number};
use numpy::{PyArray1, ndarray::Array1};
use octoarm::muscle_energy::{MuscleParameters, StoredEnergy};
use octoarm::rod_kinematics;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// Largest `elements` accepted (as in a scenario file).
const MAX_ELEMENTS: i64 = 100_000;

/// The arm: `elements` (N), `length` (m), `radius_base` and `radius_tip` (m, linear
/// taper), `youngs_modulus` and `shear_modulus` (Pa), `density` (kg/m³), and the muscles'
/// `lm_max_stress` and `tm_max_stress` (Pa). Defaults are the paper's Tables I and II.
#[pyclass(module = "octoarm._octoarm", name = "Arm", frozen, eq)]
#[derive(Clone, Debug)]
pub struct Arm {
    pub arm: rod_kinematics::Arm,
    pub muscles: MuscleParameters,
    /// The stored energy of `arm` and `muscles`, built once (its sections and fibres).
    stored: StoredEnergy,
}

impl PartialEq for Arm {
    fn eq(&self, other: &Self) -> bool {
        self.arm == other.arm && self.muscles == other.muscles
    }
}

impl Arm {
    fn of(arm: rod_kinematics::Arm, muscles: MuscleParameters) -> PyResult<Self> {
        let stored = StoredEnergy::octopus(arm.clone(), &muscles).map_err(arm_error)?;
        Ok(Self { arm, muscles, stored })
    }

    /// The arm's stored energy `W` (eqs. (5)–(7)), the input of every layer above.
    pub fn energy(&self) -> PyResult<StoredEnergy> {
        Ok(self.stored.clone())
    }

    /// The same stored energy, borrowed.
    pub fn stored_energy(&self) -> &StoredEnergy {
        &self.stored
    }

    /// The paper's arm.
    pub fn paper() -> Self {
        Self::of(rod_kinematics::Arm::default(), MuscleParameters::default())
            .expect("the paper's arm is valid")
    }
}

/// The model's refusal of an arm parameter, naming it.
pub fn arm_error(e: rod_kinematics::ArmError) -> PyErr {
    invalid(e.field, e.value, e.allowed)
}

#[pymethods]
impl Arm {
    #[new]
    #[pyo3(signature = (elements=100, length=0.2, radius_base=0.012, radius_tip=0.0012,
        youngs_modulus=1e4, shear_modulus=40e3/9.0, density=1050.0, lm_max_stress=19890.0,
        tm_max_stress=13260.0))]
    fn new(
        elements: i64,
        length: f64,
        radius_base: f64,
        radius_tip: f64,
        youngs_modulus: f64,
        shear_modulus: f64,
        density: f64,
        lm_max_stress: f64,
        tm_max_stress: f64,
    ) -> PyResult<Self> {
        if !(2..=MAX_ELEMENTS).contains(&elements) {
            return Err(invalid(
                "elements",
                elements,
                format!("an integer from 2 to {MAX_ELEMENTS}"),
            ));
        }
        let arm = rod_kinematics::Arm {
            elements: elements as usize,
            length,
            radius_base,
            radius_tip,
            youngs_modulus,
            shear_modulus,
            density,
        };
        arm.validate().map_err(arm_error)?;
        let stress = "a finite number ≥ 0 (Pa)";
        let muscles = MuscleParameters {
            lm_max_stress: number("lm_max_stress", lm_max_stress, stress, |x| x >= 0.0)?,
            tm_max_stress: number("tm_max_stress", tm_max_stress, stress, |x| x >= 0.0)?,
        };
        Self::of(arm, muscles)
    }

    /// Number of elements N.
    #[getter]
    fn elements(&self) -> usize {
        self.arm.elements
    }

    /// Rest length L0, m.
    #[getter]
    fn length(&self) -> f64 {
        self.arm.length
    }

    /// Radius at the base, m.
    #[getter]
    fn radius_base(&self) -> f64 {
        self.arm.radius_base
    }

    /// Radius at the tip, m.
    #[getter]
    fn radius_tip(&self) -> f64 {
        self.arm.radius_tip
    }

    /// Young's modulus E, Pa.
    #[getter]
    fn youngs_modulus(&self) -> f64 {
        self.arm.youngs_modulus
    }

    /// Shear modulus G, Pa.
    #[getter]
    fn shear_modulus(&self) -> f64 {
        self.arm.shear_modulus
    }

    /// Density ρ, kg/m³.
    #[getter]
    fn density(&self) -> f64 {
        self.arm.density
    }

    /// Maximum stress of the longitudinal muscles, Pa.
    #[getter]
    fn lm_max_stress(&self) -> f64 {
        self.muscles.lm_max_stress
    }

    /// Maximum stress of the transverse muscle, Pa.
    #[getter]
    fn tm_max_stress(&self) -> f64 {
        self.muscles.tm_max_stress
    }

    /// Arc length of each element's midpoint, m, shape (N,).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = (0..self.arm.elements).map(|j| self.arm.element_s(j));
        PyArray1::from_owned_array(py, Array1::from_iter(s))
    }

    /// Arc length of each node, m, shape (N + 1,).
    #[getter]
    fn s_nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = (0..=self.arm.elements).map(|i| self.arm.node_s(i));
        PyArray1::from_owned_array(py, Array1::from_iter(s))
    }

    /// Radius at each node, m, shape (N + 1,) (PyElastica's `radius` is per element:
    /// `radius_elements`).
    #[getter]
    fn radius_nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.arm.node_radii())
    }

    /// Radius at each element's midpoint, m, shape (N,).
    #[getter]
    fn radius_elements<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let r = (0..self.arm.elements).map(|j| self.arm.section(j).radius);
        PyArray1::from_owned_array(py, Array1::from_iter(r))
    }

    /// The largest stable time step of the simulation of this arm, s (valid for every
    /// activation in [0, 1], with the default damping).
    fn stable_time_step(&self, py: Python<'_>) -> PyResult<f64> {
        let energy = self.energy()?;
        py.detach(|| {
            use octoarm::dynamics_sim::{Parameters, Schedule, Simulator};
            let rest = octoarm::muscle_energy::Activations::zeros(3, energy.elements());
            let parameters = Parameters { allow_unstable_time_step: true, ..Parameters::default() };
            Simulator::new(&energy, Schedule::constant(rest), parameters)
                .map(|s| s.stability().max_time_step)
                .map_err(|e| PyValueError::new_err(e.to_string()))
        })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let a = &slf.get().arm;
        let m = &slf.get().muscles;
        let args = (
            a.elements,
            a.length,
            a.radius_base,
            a.radius_tip,
            a.youngs_modulus,
            a.shear_modulus,
            a.density,
            m.lm_max_stress,
            m.tm_max_stress,
        );
        Ok((slf.get_type().into_any(), args.into_pyobject(slf.py())?))
    }

    fn __repr__(&self) -> String {
        let a = &self.arm;
        format!(
            "Arm(elements={}, length={:?}, radius_base={:?}, radius_tip={:?}, youngs_modulus={:?}, shear_modulus={:?}, density={:?}, lm_max_stress={:?}, tm_max_stress={:?})",
            a.elements,
            a.length,
            a.radius_base,
            a.radius_tip,
            a.youngs_modulus,
            a.shear_modulus,
            a.density,
            self.muscles.lm_max_stress,
            self.muscles.tm_max_stress
        )
    }
}
