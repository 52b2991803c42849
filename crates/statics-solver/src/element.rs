//! One element's equilibrium `P(w; α) = 0` by safeguarded Newton on `W(·; α)`.

use crate::ldlt::{Ldlt, solve_positive_definite};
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
    /// Whether `Q` is positive definite there (Proposition 2's condition).
    pub positive_definite: bool,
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

/// `1/EA`, `1/GA`, `1/(EA φ)`: the residual scales' reciprocals (the residual multiplies
/// by them; the lockstep lanes hold them per element).
#[inline]
pub(crate) fn residual_weights(el: &ElementEnergy<'_>) -> [f64; 3] {
    let k = &el.elastic;
    [1.0 / k.ea, 1.0 / k.ga, 1.0 / (k.ea * el.section.radius)]
}

pub(crate) fn scaled_residual(el: &ElementEnergy<'_>, p: &Vector3<f64>) -> f64 {
    let [a, b, c] = residual_weights(el);
    (p.x.abs() * a).max(p.y.abs() * b).max(p.z.abs() * c)
}

/// Step lengths `1, ½, ¼, …` the line search tries before giving up.
pub(crate) const LINE_SEARCH_STEPS: usize = 60;

/// Newton's state for one element at the top of an iteration.
#[derive(Clone, Copy, Debug)]
pub(crate) struct State {
    pub(crate) w: Strain,
    pub(crate) p: Vector3<f64>,
    pub(crate) q: Matrix3<f64>,
    pub(crate) res: f64,
    pub(crate) iteration: usize,
}

impl State {
    fn at(el: &ElementEnergy<'_>, u: &[f64], w: Strain, iteration: usize) -> Self {
        let (p, q) = el.stress_and_stiffness(&w, u);
        Self { w, p, q, res: scaled_residual(el, &p), iteration }
    }

    pub(crate) fn solution(&self, positive_definite: bool) -> ElementSolution {
        ElementSolution {
            strain: self.w,
            residual: self.p,
            stiffness: self.q,
            iterations: self.iteration,
            positive_definite,
        }
    }
}

/// How far below its rest stretch each fibre's slope is taken for the first iterate
/// (dimensionless): a muscle that pulls shortens, and at the rest stretch the Hill curve
/// is flat, so a Newton step from rest misses the muscles' stiffness and overshoots.
pub(crate) const START_SHORTENING: f64 = 0.1;

/// The first iterate `rest − x` for the solution `x` of the element's secant system
/// `Q̃ x = P(rest)` ([`ElementEnergy::secant_system`] at [`START_SHORTENING`]).
#[inline]
pub(crate) fn start_from(x: [f64; 3]) -> Strain {
    let rest = Strain::REST;
    Strain { nu1: rest.nu1 - x[0], nu2: rest.nu2 - x[1], kappa: rest.kappa - x[2] }
}

/// [`start_from`] for one element, with the one-lane LDLᵀ (`Q̃` is positive definite).
pub(crate) fn start(el: &ElementEnergy<'_>, u: &[f64]) -> Strain {
    let (q, p) = el.secant_system(u, START_SHORTENING);
    let (factor, _) = Ldlt::<1>::factor(&q.map(|v| [v]));
    let [[x0], [x1], [x2]] = factor.solve(&p.map(|v| [v]));
    start_from([x0, x1, x2])
}

/// Solves `P(w; u) = 0` for one element, from the [`start`] point.
///
/// Newton steps `−Q⁻¹P` where `Q` is positive definite, else steps preconditioned by
/// the elastic stiffness. A full Newton step that halves the residual is accepted;
/// otherwise the step is backtracked until the energy `W` decreases (Armijo) or, once
/// energy differences are at round-off, the residual does. The
/// energy is continuous across the kinks of `F_l`, so this stays robust there.
pub fn solve_element(
    el: &ElementEnergy<'_>,
    u: &[f64],
    options: &NewtonOptions,
) -> Result<ElementSolution, NotConverged> {
    newton(el, u, options, State::at(el, u, start(el, u), 0))
}

/// The line search's acceptance test of the step `t d` from `here` to `trial` (whose
/// scaled residual is `res_trial`): Armijo on `W`, or, once the energy difference is at
/// round-off, a lower residual.
#[inline]
pub(crate) fn passes_energy_test(
    el: &ElementEnergy<'_>,
    u: &[f64],
    here: &State,
    trial: &Strain,
    d: &Vector3<f64>,
    t: f64,
    res_trial: f64,
) -> bool {
    let energy = el.energy(&here.w, u);
    let e_trial = el.energy(trial, u);
    let roundoff = 8.0 * f64::EPSILON * (energy.abs() + e_trial.abs());
    e_trial - energy <= 1e-4 * t * here.p.dot(d)
        || (e_trial - energy <= roundoff && res_trial < here.res)
}

/// The safeguarded Newton iteration of [`solve_element`] from `state`.
pub(crate) fn newton(
    el: &ElementEnergy<'_>,
    u: &[f64],
    options: &NewtonOptions,
    state: State,
) -> Result<ElementSolution, NotConverged> {
    let State { mut w, mut p, mut q, mut res, iteration: first } = state;
    let diag = Vector3::new(el.elastic.ea, el.elastic.ga, el.elastic.ei);
    for iteration in first..=options.max_iterations {
        let newton = solve_positive_definite(&q, &p);
        if res <= options.tolerance {
            return Ok(ElementSolution {
                strain: w,
                residual: p,
                stiffness: q,
                iterations: iteration,
                positive_definite: newton.is_some(),
            });
        }
        if iteration == options.max_iterations {
            break;
        }
        let d = match newton {
            Some(x) => -x,
            None => -p.component_div(&diag),
        };
        let x = w.to_vector();
        // A full Newton step that halves the residual is taken as it is (the local,
        // quadratically convergent regime); anything else must pass the energy test.
        let full = Strain::from_vector(&(x + d));
        let (p_full, q_full) = el.stress_and_stiffness(&full, u);
        let res_full = scaled_residual(el, &p_full);
        if newton.is_some() && res_full <= 0.5 * res {
            (w, p, q, res) = (full, p_full, q_full, res_full);
            continue;
        }
        let here = State { w, p, q, res, iteration };
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..LINE_SEARCH_STEPS {
            let trial = Strain::from_vector(&(x + d * t));
            let (p_trial, q_trial) = el.stress_and_stiffness(&trial, u);
            let res_trial = scaled_residual(el, &p_trial);
            if passes_energy_test(el, u, &here, &trial, &d, t, res_trial) {
                (w, p, q, res) = (trial, p_trial, q_trial, res_trial);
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
