//! The whole spatial arm's equilibrium: every element solved, the shape integrated.

use super::element::{Ldlt6, SpatialElementSolution, SpatialNotConverged, solve_spatial_element};
use super::lockstep::solve_lockstep;
use crate::element::NewtonOptions;
use muscle_energy::Activations;
use muscle_energy::spatial::SpatialEnergy;
use nalgebra::{Matrix6, Vector6};
use rod_kinematics::spatial::{SpatialPose, SpatialStrain, integrate};

/// Why no spatial equilibrium was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpatialStaticsError {
    /// The activations do not fit the arm.
    #[error(
        "activations are {got_groups} groups × {got_elements} elements; the arm has {groups} groups × {elements} elements"
    )]
    Shape {
        /// Groups of the arm.
        groups: usize,
        /// Elements of the arm.
        elements: usize,
        /// Groups given.
        got_groups: usize,
        /// Elements given.
        got_elements: usize,
    },
    /// An element's Newton solve stopped short of the tolerance.
    #[error("3D statics did not converge in element {element} (s = {s:.6} m): scaled residual {residual:.3e} after {iterations} iterations at strain (ν = {nu:?}, κ = {kappa:?} 1/m){}", kink.map_or(String::new(), |z| format!("; a fibre stretch is near {z}, a kink of its force–length curve")))]
    NotConverged {
        /// Element index.
        element: usize,
        /// Its midpoint arc length, m.
        s: f64,
        /// Largest scaled residual left.
        residual: f64,
        /// Iterations used.
        iterations: usize,
        /// Last iterate's `ν`.
        nu: [f64; 3],
        /// Last iterate's `κ`, 1/m.
        kappa: [f64; 3],
        /// The kink of `f_l` a fibre stretch lies within 0.02 of, if any.
        kink: Option<f64>,
    },
}

/// The static equilibrium of the spatial arm for constant activations.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialEquilibrium {
    /// Equilibrium strains, one per element.
    pub strains: Vec<SpatialStrain>,
    /// Nodal poses (N + 1, base first).
    pub poses: Vec<SpatialPose>,
    /// `P` left in each element (N, N·m).
    pub residuals: Vec<Vector6<f64>>,
    /// `Q` in each element at the solution.
    pub stiffness: Vec<Matrix6<f64>>,
    /// Elements where `Q` is not positive definite (Proposition 2's condition fails).
    pub indefinite_elements: Vec<usize>,
    /// Newton iterations summed over elements.
    pub iterations: usize,
}

/// `∂w_j/∂α_{g,j}` for every element and group.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialSensitivity {
    groups: usize,
    columns: Vec<Vector6<f64>>,
}

impl SpatialSensitivity {
    /// `∂w_j/∂α_{g,j}`.
    #[inline]
    pub fn get(&self, element: usize, group: usize) -> Vector6<f64> {
        self.columns[element * self.groups + group]
    }
}

impl SpatialEquilibrium {
    /// The tip pose.
    pub fn tip(&self) -> SpatialPose {
        *self.poses.last().expect("an equilibrium has N + 1 ≥ 3 poses")
    }

    /// Largest `|P|` component over all elements (N or N·m).
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().map(|r| r.amax()).fold(0.0, f64::max)
    }

    /// Length of the deformed centreline, m.
    pub fn arm_length(&self) -> f64 {
        self.poses.windows(2).map(|p| (p[1].position - p[0].position).norm()).sum()
    }

    /// `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j` at this equilibrium (LU where `Q` is indefinite,
    /// zero where it is singular).
    pub fn sensitivity(&self, energy: &SpatialEnergy) -> SpatialSensitivity {
        let groups = energy.group_count();
        let mut columns = Vec::with_capacity(groups * self.strains.len());
        let mut rhs = vec![Vector6::zeros(); groups];
        for (j, (w, q)) in self.strains.iter().zip(&self.stiffness).enumerate() {
            energy.element(j).group_stresses(w, &mut rhs);
            let factor = Ldlt6::of(q);
            for b in &rhs {
                columns.push(-match &factor {
                    Some(f) => f.solve(b),
                    None => q.lu().solve(b).unwrap_or_else(Vector6::zeros),
                });
            }
        }
        SpatialSensitivity { groups, columns }
    }
}

/// The equilibrium for `activations` (one per group per element), default options.
pub fn solve_spatial(
    energy: &SpatialEnergy,
    activations: &Activations,
) -> Result<SpatialEquilibrium, SpatialStaticsError> {
    solve_spatial_with(energy, activations, &NewtonOptions::default())
}

/// The equilibrium for `activations`: every element's `P = 0`, then the shape.
pub fn solve_spatial_with(
    energy: &SpatialEnergy,
    activations: &Activations,
    options: &NewtonOptions,
) -> Result<SpatialEquilibrium, SpatialStaticsError> {
    let n = energy.elements();
    if activations.muscles() != energy.group_count() || activations.elements() != n {
        return Err(SpatialStaticsError::Shape {
            groups: energy.group_count(),
            elements: n,
            got_groups: activations.muscles(),
            got_elements: activations.elements(),
        });
    }
    let mut eq = SpatialEquilibrium {
        strains: Vec::with_capacity(n),
        poses: Vec::new(),
        residuals: Vec::with_capacity(n),
        stiffness: Vec::with_capacity(n),
        indefinite_elements: Vec::new(),
        iterations: 0,
    };
    let solutions = match solve_lockstep(energy, activations, options) {
        Some(all) => all.map_err(|(j, e)| not_converged(energy, j, &e))?,
        None => {
            let mut all: Vec<SpatialElementSolution> = Vec::with_capacity(n);
            for j in 0..n {
                let sol =
                    solve_spatial_element(&energy.element(j), activations.element(j), options)
                        .map_err(|e| not_converged(energy, j, &e))?;
                all.push(sol);
            }
            all
        }
    };
    for (j, sol) in solutions.into_iter().enumerate() {
        if !sol.positive_definite {
            eq.indefinite_elements.push(j);
        }
        eq.iterations += sol.iterations;
        eq.strains.push(sol.strain);
        eq.residuals.push(sol.residual);
        eq.stiffness.push(sol.stiffness);
    }
    eq.poses = integrate(energy.arm().element_length(), &eq.strains);
    Ok(eq)
}

fn not_converged(energy: &SpatialEnergy, j: usize, e: &SpatialNotConverged) -> SpatialStaticsError {
    let el = energy.element(j);
    SpatialStaticsError::NotConverged {
        element: j,
        s: el.section.s,
        residual: e.scaled_residual,
        iterations: e.iterations,
        nu: e.strain.nu.into(),
        kappa: e.strain.kappa.into(),
        kink: el.fibres.iter().find_map(|f| f.near_kink(&e.strain, 0.02)),
    }
}
