//! One element's equilibrium `P(w; α) = 0` by safeguarded Newton on `W(·; α)`.

use muscle_energy::ElementEnergy;
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::Strain;

/// Stopping rule and budget of the per-element Newton solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when every scaled residual `|n1|/EA`, `|n2|/GA`, `|m|/(EA φ)` is at
    /// most this (dimensionless: a strain error).
    pub tolerance: f64,
    /// Newton iterations allowed per element.
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self { tolerance: 1e-13, max_iterations: 60 }
    }
}

/// The equilibrium of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementSolution {
    /// The strain with `P = 0`.
    pub strain: Strain,
    /// `P` there (N, N, N·m): the residual left by the solver.
    pub residual: Vector3<f64>,
    /// `Q` there.
    pub stiffness: Matrix3<f64>,
    /// Newton iterations used.
    pub iterations: usize,
}

/// The solve did not reach the tolerance: where it stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotConverged {
    /// Last iterate.
    pub strain: Strain,
    /// Its largest scaled residual.
    pub scaled_residual: f64,
    /// Iterations used.
    pub iterations: usize,
}

fn scaled_residual(el: &ElementEnergy<'_>, p: &Vector3<f64>) -> f64 {
    let k = &el.elastic;
    (p.x.abs() / k.ea).max(p.y.abs() / k.ga).max(p.z.abs() / (k.ea * el.section.radius))
}

/// Solves `P(w; u) = 0` for one element from the rest strain.
///
/// Newton steps `−Q⁻¹P` where `Q` is positive definite, else steps preconditioned by
/// the elastic stiffness; each step is backtracked until the energy `W` decreases
/// (Armijo) or, once energy differences are at round-off, the residual does. The
/// energy is continuous across the kinks of `F_l`, so this stays robust there.
pub fn solve_element(
    el: &ElementEnergy<'_>,
    u: &[f64],
    options: &NewtonOptions,
) -> Result<ElementSolution, NotConverged> {
    let mut w = Strain::REST;
    let (mut p, mut q) = el.stress_and_stiffness(&w, u);
    let mut res = scaled_residual(el, &p);
    let mut energy = el.energy(&w, u);
    let diag = Vector3::new(el.elastic.ea, el.elastic.ga, el.elastic.ei);
    for iteration in 0..=options.max_iterations {
        if res <= options.tolerance {
            return Ok(ElementSolution { strain: w, residual: p, stiffness: q, iterations: iteration });
        }
        if iteration == options.max_iterations {
            break;
        }
        let d = match q.cholesky() {
            Some(c) => -c.solve(&p),
            None => -p.component_div(&diag),
        };
        let slope = p.dot(&d);
        let x = w.to_vector();
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let trial = Strain::from_vector(&(x + d * t));
            let e_trial = el.energy(&trial, u);
            let (p_trial, q_trial) = el.stress_and_stiffness(&trial, u);
            let res_trial = scaled_residual(el, &p_trial);
            let roundoff = 8.0 * f64::EPSILON * (energy.abs() + e_trial.abs());
            if e_trial - energy <= 1e-4 * t * slope || (e_trial - energy <= roundoff && res_trial < res) {
                w = trial;
                p = p_trial;
                q = q_trial;
                res = res_trial;
                energy = e_trial;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            return Err(NotConverged { strain: w, scaled_residual: res, iterations: iteration });
        }
    }
    Err(NotConverged { strain: w, scaled_residual: res, iterations: options.max_iterations })
}
