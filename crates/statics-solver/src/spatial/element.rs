//! One element's equilibrium `P(w; α) = 0 ∈ R⁶` by safeguarded Newton on `W(·; α)`.

use crate::element::{LINE_SEARCH_STEPS, NewtonOptions};
use muscle_energy::spatial::{SpatialElement, symmetric};
use nalgebra::{Matrix6, Vector6};
use rod_kinematics::spatial::SpatialStrain;

/// The equilibrium of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialElementSolution {
    /// The strain with `P = 0`.
    pub strain: SpatialStrain,
    /// `P` there (N, N·m): the residual left by the solver.
    pub residual: Vector6<f64>,
    /// `Q` there.
    pub stiffness: Matrix6<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Whether `Q` is positive definite there (Proposition 2's condition).
    pub positive_definite: bool,
}

/// The solve did not reach the tolerance: where it stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialNotConverged {
    /// Last iterate.
    pub strain: SpatialStrain,
    /// Its largest scaled residual.
    pub scaled_residual: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// The largest of `|n_k|/EA` and `|m_k|/(EA φ)`: a dimensionless strain error.
#[inline]
pub(crate) fn scaled_residual(el: &SpatialElement<'_>, p: &Vector6<f64>) -> f64 {
    let ea = el.elastic.shear_stretch.z;
    let force = p[0].abs().max(p[1].abs()).max(p[2].abs()) / ea;
    let couple = p[3].abs().max(p[4].abs()).max(p[5].abs()) / (ea * el.section.radius);
    force.max(couple)
}

/// Solves `P(w; u) = 0` for one element from the rest strain: Newton steps `−Q⁻¹P`
/// where `Q` is positive definite, else steps `−M⁻¹P` with `M` the modified factorisation
/// of [`Ldlt6::modified`] (a descent direction that is Newton's wherever the indefinite
/// directions carry no residual, as at TM's symmetric saddle);
/// a full Newton step that halves the residual is taken, anything else is backtracked
/// until `W` decreases (Armijo) or, once energy differences are at round-off, the
/// residual does.
pub fn solve_spatial_element(
    el: &SpatialElement<'_>,
    u: &[f64],
    options: &NewtonOptions,
) -> Result<SpatialElementSolution, SpatialNotConverged> {
    solve_spatial_element_from(el, u, SpatialStrain::REST, options)
}

/// [`solve_spatial_element`] from the strain `start` instead of the rest strain.
pub fn solve_spatial_element_from(
    el: &SpatialElement<'_>,
    u: &[f64],
    start: SpatialStrain,
    options: &NewtonOptions,
) -> Result<SpatialElementSolution, SpatialNotConverged> {
    let mut w = start;
    let (mut p, mut q) = el.stress_and_upper_stiffness(&w, u);
    let mut res = scaled_residual(el, &p);
    let diag = el.elastic.diagonal();
    for iteration in 0..=options.max_iterations {
        let (factor, positive_definite) = Ldlt6::modified_upper(&q, &diag);
        if res <= options.tolerance {
            return Ok(SpatialElementSolution {
                strain: w,
                residual: p,
                stiffness: symmetric(&q),
                iterations: iteration,
                positive_definite,
            });
        }
        if iteration == options.max_iterations {
            break;
        }
        let d = -factor.solve(&p);
        let x = w.to_vector();
        let full = SpatialStrain::from_vector(&(x + d));
        let (p_full, q_full) = el.stress_and_upper_stiffness(&full, u);
        let res_full = scaled_residual(el, &p_full);
        if positive_definite && res_full <= 0.5 * res {
            (w, p, q, res) = (full, p_full, q_full, res_full);
            continue;
        }
        let energy = el.energy(&w, u);
        let slope = p.dot(&d);
        let mut t = 1.0;
        let mut accepted = false;
        for step in 0..LINE_SEARCH_STEPS {
            let trial = SpatialStrain::from_vector(&(x + d * t));
            let (p_trial, q_trial) =
                if step == 0 { (p_full, q_full) } else { el.stress_and_upper_stiffness(&trial, u) };
            let res_trial = scaled_residual(el, &p_trial);
            let e_trial = el.energy(&trial, u);
            let roundoff = 8.0 * f64::EPSILON * (energy.abs() + e_trial.abs());
            if e_trial - energy <= 1e-4 * t * slope
                || (e_trial - energy <= roundoff && res_trial < res)
            {
                (w, p, q, res) = (trial, p_trial, q_trial, res_trial);
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            return Err(SpatialNotConverged {
                strain: w,
                scaled_residual: res,
                iterations: iteration,
            });
        }
    }
    Err(SpatialNotConverged { strain: w, scaled_residual: res, iterations: options.max_iterations })
}

/// The LDLᵀ factorisation of a symmetric positive definite 6×6 matrix.
#[derive(Clone, Copy, Debug)]
pub struct Ldlt6 {
    /// Unit lower triangle, row-major (the diagonal unused).
    l: [[f64; 6]; 6],
    /// `1/D`, the inverse pivots.
    inverse_d: [f64; 6],
}

impl Ldlt6 {
    /// The factorisation of `q` (its lower triangle is read), or `None` if `q` is not
    /// positive definite.
    #[inline]
    pub fn of(q: &Matrix6<f64>) -> Option<Self> {
        let (factor, positive_definite) = Self::modified(q, &Vector6::repeat(1.0));
        positive_definite.then_some(factor)
    }

    /// [`Ldlt6::modified_upper`] of `q`'s lower triangle.
    #[inline]
    pub fn modified(q: &Matrix6<f64>, scale: &Vector6<f64>) -> (Self, bool) {
        let upper: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|k| q[(k, i)]));
        Self::modified_upper(&upper, scale)
    }

    /// The factorisation of the symmetric matrix with upper triangle `q` (`q[i][k]`,
    /// `i ≤ k`), with every pivot that is not positive replaced by
    /// `max(|pivot|, 1e-8 scale_j)` (`scale` a positive diagonal of the same units, e.g.
    /// the elastic stiffness), and whether no pivot needed replacing (`q` positive
    /// definite).
    #[inline]
    pub fn modified_upper(q: &[[f64; 6]; 6], scale: &Vector6<f64>) -> (Self, bool) {
        let mut l = [[0.0; 6]; 6];
        let mut d = [0.0; 6];
        let mut inverse_d = [0.0; 6];
        let mut positive_definite = true;
        for j in 0..6 {
            let mut dj = q[j][j];
            for k in 0..j {
                dj -= l[j][k] * l[j][k] * d[k];
            }
            if dj.is_nan() || dj <= 0.0 {
                positive_definite = false;
                dj = dj.abs().max(1e-8 * scale[j]);
            }
            d[j] = dj;
            let inverse = 1.0 / dj;
            inverse_d[j] = inverse;
            for i in j + 1..6 {
                let mut v = q[j][i];
                for k in 0..j {
                    v -= l[i][k] * l[j][k] * d[k];
                }
                l[i][j] = v * inverse;
            }
        }
        (Self { l, inverse_d }, positive_definite)
    }

    /// `q⁻¹ b`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut x = *b;
        for i in 1..6 {
            for k in 0..i {
                x[i] -= self.l[i][k] * x[k];
            }
        }
        for i in 0..6 {
            x[i] *= self.inverse_d[i];
        }
        for i in (0..5).rev() {
            for k in i + 1..6 {
                x[i] -= self.l[k][i] * x[k];
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldlt6_inverts_positive_definite_matrices_and_refuses_indefinite_ones() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let q = a * a.transpose() + Matrix6::identity();
        let b = Vector6::from_fn(|i, _| i as f64 - 2.5);
        let x = Ldlt6::of(&q).unwrap().solve(&b);
        assert!((q * x - b).norm() < 1e-12 * b.norm());
        let mut indefinite = q;
        indefinite[(4, 4)] = -1.0;
        assert!(Ldlt6::of(&indefinite).is_none());
    }
}
