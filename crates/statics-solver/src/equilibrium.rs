//! The whole arm's equilibrium: every element solved, the shape integrated.

use crate::element::{NewtonOptions, NotConverged};
use crate::ldlt::{Ldlt, solve_positive_definite};
use crate::lockstep::solve_elements_into;
use muscle_energy::ElementEnergy;
use muscle_energy::{Activations, StoredEnergy};
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::{Pose, Strain, integrate};

/// Why no equilibrium was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticsError {
    /// The activations do not fit the arm.
    #[error(
        "activations are {got_muscles} muscles × {got_elements} elements; the arm has {muscles} muscles × {elements} elements"
    )]
    Shape {
        /// Muscles of the arm.
        muscles: usize,
        /// Elements of the arm.
        elements: usize,
        /// Muscles given.
        got_muscles: usize,
        /// Elements given.
        got_elements: usize,
    },
    /// An element's Newton solve stopped short of the tolerance.
    #[error("statics did not converge in element {element} (s = {s:.6} m): scaled residual {residual:.3e} after {iterations} iterations at strain (ν1 = {nu1}, ν2 = {nu2}, κ = {kappa} 1/m){}", kink.map_or(String::new(), |z| format!("; a fibre stretch is near {z}, a kink of its force–length curve: the energy's minimiser lies on the kink, where P jumps and has no zero")))]
    NotConverged {
        /// Element index.
        element: usize,
        /// Its midpoint arc length, m.
        s: f64,
        /// Largest scaled residual left.
        residual: f64,
        /// Iterations used.
        iterations: usize,
        /// Last iterate's stretch.
        nu1: f64,
        /// Last iterate's shear.
        nu2: f64,
        /// Last iterate's curvature, 1/m.
        kappa: f64,
        /// The kink of `f_l` a fibre stretch lies within 0.02 of at the last iterate, if any.
        kink: Option<f64>,
    },
}

/// The static equilibrium of the arm for constant activations.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Equilibrium strains `w_α`, one per element.
    pub strains: Vec<Strain>,
    /// Nodal poses (N + 1, base first).
    pub poses: Vec<Pose>,
    /// `P` left in each element (N, N, N·m).
    pub residuals: Vec<Vector3<f64>>,
    /// `Q` in each element at the solution.
    pub stiffness: Vec<Matrix3<f64>>,
    /// Elements where `Q` is not positive definite (Proposition 2's condition fails).
    pub indefinite_elements: Vec<usize>,
    /// Newton iterations summed over elements.
    pub iterations: usize,
}

/// `∂w_j/∂α_{m,j}` for every element and muscle (the strain of element `j` depends only
/// on its own activations).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivity {
    muscles: usize,
    columns: Vec<Vector3<f64>>,
}

impl Sensitivity {
    /// `∂w_j/∂α_{m,j}`.
    #[inline]
    pub fn get(&self, element: usize, muscle: usize) -> Vector3<f64> {
        self.columns[element * self.muscles + muscle]
    }

    /// The columns of element `j`, one per muscle.
    #[inline]
    pub fn element(&self, j: usize) -> &[Vector3<f64>] {
        &self.columns[j * self.muscles..(j + 1) * self.muscles]
    }
}

impl Equilibrium {
    /// The tip pose `q_N`.
    pub fn tip(&self) -> Pose {
        *self.poses.last().expect("an equilibrium has N + 1 ≥ 3 poses")
    }

    /// Largest `|P|` component over all elements (N or N·m), the residual in SI.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().map(|r| r.amax()).fold(0.0, f64::max)
    }

    /// Length of the deformed centreline, m.
    pub fn arm_length(&self) -> f64 {
        self.poses.windows(2).map(|p| (p[1].position() - p[0].position()).norm()).sum()
    }

    /// `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j` at this equilibrium.
    pub fn sensitivity(&self, energy: &StoredEnergy) -> Sensitivity {
        let m = energy.muscle_count();
        let mut columns = vec![Vector3::zeros(); m * self.strains.len()];
        let rhs = |j: usize, k: usize| energy.element(j).muscle_stress(&self.strains[j], k);
        solve_in_lanes(&self.stiffness, m, rhs, |j, k, x| columns[j * m + k] = -x);
        Sensitivity { muscles: m, columns }
    }
}

/// `Q⁻¹ b` for an element stiffness `Q`: LDLᵀ where `Q` is positive definite (almost
/// always at an equilibrium), LU otherwise, and zero if `Q` is singular.
pub fn solve_stiffness(q: &Matrix3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    solve_positive_definite(q, b).unwrap_or_else(|| q.lu().solve(b).unwrap_or_else(Vector3::zeros))
}

/// [`solve_stiffness`]`(q[j], b[j])` for every `j`, [`LANES`] matrices at a time (the
/// same numbers, bit for bit: the lanes do the one-matrix LDLᵀ's operations).
pub fn solve_stiffnesses(q: &[Matrix3<f64>], b: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    assert_eq!(q.len(), b.len(), "solve_stiffnesses: as many right-hand sides as matrices");
    let mut out = vec![Vector3::zeros(); q.len()];
    solve_in_lanes(q, 1, |j, _| b[j], |j, _, x| out[j] = x);
    out
}

/// `Q_j⁻¹ rhs(j, k)` handed to `out(j, k, ·)` for every matrix `q[j]` and `k < columns`:
/// each `Q_j` factored once, [`LANES`] at a time, [`solve_stiffness`] bit for bit.
fn solve_in_lanes(
    q: &[Matrix3<f64>],
    columns: usize,
    rhs: impl Fn(usize, usize) -> Vector3<f64>,
    mut out: impl FnMut(usize, usize, Vector3<f64>),
) {
    for start in (0..q.len()).step_by(LANES) {
        let chunk = &q[start..(start + LANES).min(q.len())];
        // Lanes past the end hold the identity.
        let mut upper =
            [[1.0; LANES], [0.0; LANES], [0.0; LANES], [1.0; LANES], [0.0; LANES], [1.0; LANES]];
        for (l, m) in chunk.iter().enumerate() {
            let u = [m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]];
            (0..6).for_each(|i| upper[i][l] = u[i]);
        }
        let (factor, positive_definite) = Ldlt::<LANES>::factor(&upper);
        for k in 0..columns {
            let mut b = [[0.0; LANES]; 3];
            for l in 0..chunk.len() {
                let v = rhs(start + l, k);
                (b[0][l], b[1][l], b[2][l]) = (v.x, v.y, v.z);
            }
            let x = factor.solve(&b);
            for (l, m) in chunk.iter().enumerate() {
                let j = start + l;
                let v = if positive_definite[l] {
                    Vector3::new(x[0][l], x[1][l], x[2][l])
                } else {
                    solve_stiffness(m, &rhs(j, k))
                };
                out(j, k, v);
            }
        }
    }
}

/// The equilibrium for `activations`, with the default Newton options.
pub fn solve(
    energy: &StoredEnergy,
    activations: &Activations,
) -> Result<Equilibrium, StaticsError> {
    solve_with(energy, activations, &NewtonOptions::default())
}

/// The equilibrium for `activations`: every element's `P = 0`, then the shape.
pub fn solve_with(
    energy: &StoredEnergy,
    activations: &Activations,
    options: &NewtonOptions,
) -> Result<Equilibrium, StaticsError> {
    solve_arm(energy, activations, options, None)
}

/// [`solve`], taking from `previous` — the equilibrium for `previous_activations` — every
/// element whose activations are bit-for-bit unchanged (none if the shapes differ). Each element's equilibrium
/// depends on its own activations only, so the result equals [`solve`]'s except for
/// [`Equilibrium::iterations`], which counts only the Newton iterations done here. An
/// optimiser that moves some activations per step saves the solves of the rest.
pub fn solve_reusing(
    energy: &StoredEnergy,
    activations: &Activations,
    previous_activations: &Activations,
    previous: &Equilibrium,
) -> Result<Equilibrium, StaticsError> {
    let fits = previous_activations.muscles() == activations.muscles()
        && previous_activations.elements() == activations.elements()
        && previous.strains.len() == activations.elements();
    let reuse = fits.then_some((previous_activations, previous));
    solve_arm(energy, activations, &NewtonOptions::default(), reuse)
}

/// Matrices factored together by the stiffness solves, one per SIMD lane (an AVX-512
/// register).
const LANES: usize = 8;

/// Elements solved together by [`crate::solve_elements`]: two AVX-512 registers per
/// quantity. A round's per-lane bookkeeping (masks, selects, the lanes' refills) is
/// shared by more elements than with eight; at N = 100, 16 lanes measured 14–15 µs per
/// solve, 8 lanes 17–18, 24 lanes 15–16, 32 lanes 19–20.
const LOCKSTEP_LANES: usize = 16;

fn not_converged(energy: &StoredEnergy, j: usize, e: &NotConverged) -> StaticsError {
    let el = energy.element(j);
    StaticsError::NotConverged {
        element: j,
        s: el.section.s,
        residual: e.scaled_residual,
        iterations: e.iterations,
        nu1: e.strain.nu1,
        nu2: e.strain.nu2,
        kappa: e.strain.kappa,
        kink: el.fibers.iter().find_map(|f| {
            let z = f.stretch(&e.strain);
            f.curve.kinks().into_iter().find(|k| (z - k).abs() < 0.02)
        }),
    }
}

fn solve_arm(
    energy: &StoredEnergy,
    activations: &Activations,
    options: &NewtonOptions,
    reuse: Option<(&Activations, &Equilibrium)>,
) -> Result<Equilibrium, StaticsError> {
    let n = energy.elements();
    if activations.muscles() != energy.muscle_count() || activations.elements() != n {
        return Err(StaticsError::Shape {
            muscles: energy.muscle_count(),
            elements: n,
            got_muscles: activations.muscles(),
            got_elements: activations.elements(),
        });
    }
    // Start from the reused elements, then solve the others, LOCKSTEP_LANES at a time.
    let (mut strains, mut residuals, mut stiffness, mut indefinite) = match reuse {
        Some((_, eq)) => {
            let mut indefinite = vec![false; n];
            eq.indefinite_elements.iter().for_each(|&j| indefinite[j] = true);
            (eq.strains.clone(), eq.residuals.clone(), eq.stiffness.clone(), indefinite)
        }
        None => (
            vec![Strain::REST; n],
            vec![Vector3::zeros(); n],
            vec![Matrix3::zeros(); n],
            vec![false; n],
        ),
    };
    let todo: Vec<usize> = match reuse {
        Some((before, _)) => {
            (0..n).filter(|&j| before.element(j) != activations.element(j)).collect()
        }
        None => (0..n).collect(),
    };
    let jobs: Vec<(ElementEnergy<'_>, &[f64])> =
        todo.iter().map(|&j| (energy.element(j), activations.element(j))).collect();
    let mut iterations = 0;
    // The failure reported is that of the first element (in arm order) that failed.
    let mut failed: Option<(usize, NotConverged)> = None;
    solve_elements_into::<LOCKSTEP_LANES>(&jobs, options, &mut |i, r| {
        let j = todo[i];
        match r {
            Ok(sol) => {
                strains[j] = sol.strain;
                residuals[j] = sol.residual;
                stiffness[j] = sol.stiffness;
                indefinite[j] = !sol.positive_definite;
                iterations += sol.iterations;
            }
            Err(e) => {
                if failed.as_ref().is_none_or(|(k, _)| j < *k) {
                    failed = Some((j, e));
                }
            }
        }
    });
    if let Some((j, e)) = failed {
        return Err(not_converged(energy, j, &e));
    }
    let indefinite_elements = (0..n).filter(|&j| indefinite[j]).collect();
    let poses = integrate(energy.arm().element_length(), &strains);
    Ok(Equilibrium { strains, poses, residuals, stiffness, indefinite_elements, iterations })
}
