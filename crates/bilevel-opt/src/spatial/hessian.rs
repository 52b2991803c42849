//! `∇²J(α)` of the 3D reach as an operator, for the Newton method.
//!
//! With `g_a = ℓ α_a + S_a · y` per element (`S = ∂w/∂α = −Q⁻¹ B`, `B_a = ∂W_a/∂w`,
//! `y = ∂T/∂w`), differentiating along the equilibrium gives
//! `∇²J = ℓ I + Sᵀ H_ww S + D`:
//!
//! - `H_ww = ∂y/∂w`, the Hessian of `T` through the kinematics (the tip's Gauss–Newton
//!   part and the kinematics' second derivatives weighted by the costate), applied to
//!   `δw = S v` as the central difference `(y(w + hδw) − y(w − hδw))/2h` of the exact
//!   costate sweep ([`super::adjoint`]): a kinematics pass and a costate sweep per side,
//!   O(N), no statics; error O(h²).
//! - `D`: block diagonal, per element
//!   `D_ab = −z · Q_a S_b − S_a · Q_b z − S_aᵀ (∂Q/∂w[z]) S_b` with `z = Q⁻¹ y` and
//!   `Q_a = ∂²W_a/∂w²` the group's own stiffness (from differentiating `Q S = −B` once
//!   more). The one third derivative of `W`, `∂Q/∂w[z]`, is the central difference of the
//!   analytic `Q` along `z`.
//!
//! The task's stiff directions (the tip position, weight `μ_tip`, and the tip frame,
//! `μ_Q`) are also kept as rows `G` (`GᵀG` their Gauss–Newton part) for the
//! preconditioner of the Newton solves.

use super::adjoint::strain_gradient;
use super::problem::{SpatialEvaluation, SpatialProblem, to_activations};
use super::reach::TipGradient;
use muscle_energy::spatial::{SpatialElement, symmetric};
use nalgebra::{Matrix6, Vector3, Vector6};
use rod_kinematics::spatial::{SpatialStrain, integrate};
use statics_solver::spatial::{Ldlt6, SpatialSensitivity};

/// Activation change (dimensionless) of the central differences along `v`.
const ACTIVATION_STEP: f64 = 1e-5;
/// Strain change (relative to `ν ~ 1`, `κ φ ~ 1`) of the third-derivative difference.
const STRAIN_STEP: f64 = 1e-5;

/// `∇²J` at one point: `v ↦ ∇²J v` in O(N G²) plus two kinematics passes.
#[derive(Clone, Debug)]
pub struct SpatialHessian {
    groups: usize,
    element_length: f64,
    task: super::reach::SpatialReach,
    strains: Vec<SpatialStrain>,
    sensitivity: SpatialSensitivity,
    /// `D_j`, element-major `G × G` blocks.
    blocks: Vec<f64>,
    /// The task's stiff rows `G` (row-major, `K × G N`).
    rows: Vec<f64>,
    row_count: usize,
}

/// The muscles' part of `Q` at `w` for activations `u`.
fn muscle_stiffness(el: &SpatialElement<'_>, w: &SpatialStrain, u: &[f64]) -> Matrix6<f64> {
    let mut p = Vector6::zeros();
    let mut q = [[0.0; 6]; 6];
    for f in el.fibres {
        let a = u[f.group];
        if a != 0.0 {
            f.accumulate(w, a, &mut p, &mut q);
        }
    }
    symmetric(&q)
}

impl SpatialHessian {
    /// Number of unknowns `G · N`.
    pub fn dimension(&self) -> usize {
        self.groups * self.strains.len()
    }

    /// The task's stiff rows `G` (row-major) and their count `K`.
    pub fn rows(&self) -> (usize, &[f64]) {
        (self.row_count, &self.rows)
    }

    /// The activation cost's curvature `ℓ`, m.
    pub fn element_length(&self) -> f64 {
        self.element_length
    }

    /// `∇²J v` (element-major, like `v`).
    pub fn apply(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        self.apply_into(v, &mut out);
        out
    }

    /// `out = ∇²J v`.
    pub fn apply_into(&self, v: &[f64], out: &mut [f64]) {
        let (gn, n) = (self.groups, self.strains.len());
        assert!(v.len() == gn * n && out.len() == gn * n, "SpatialHessian::apply: wrong length");
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let l = self.element_length;
        if scale == 0.0 {
            out.fill(0.0);
            return;
        }
        let h = ACTIVATION_STEP / scale;
        let dw: Vec<Vector6<f64>> = (0..n)
            .map(|j| (0..gn).map(|g| self.sensitivity.get(j, g) * v[j * gn + g]).sum())
            .collect();
        let side = |sign: f64| {
            let strains: Vec<SpatialStrain> = self
                .strains
                .iter()
                .zip(&dw)
                .map(|(w, d)| SpatialStrain::from_vector(&(w.to_vector() + d * (sign * h))))
                .collect();
            let poses = integrate(l, &strains);
            let tip = self.task.gradient(poses.last().expect("N + 1 poses"));
            strain_gradient(l, &strains, &poses, &tip)
        };
        let (plus, minus) = (side(1.0), side(-1.0));
        let dy: Vec<Vector6<f64>> =
            plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let image = to_activations(gn, &self.sensitivity, &dy, |j, g| {
            let block = &self.blocks[j * gn * gn + g * gn..j * gn * gn + (g + 1) * gn];
            l * v[j * gn + g] + (0..gn).map(|b| block[b] * v[j * gn + b]).sum::<f64>()
        });
        out.copy_from_slice(&image);
    }

    /// `vᵀ ∇²J v`.
    pub fn quadratic(&self, v: &[f64]) -> f64 {
        self.apply(v).iter().zip(v).map(|(a, b)| a * b).sum()
    }
}

impl SpatialProblem {
    /// `∇²J` at `eval` as an operator (see the module docs for how each part is formed).
    pub fn hessian(&self, eval: &SpatialEvaluation) -> SpatialHessian {
        let (gn, n, l) = (self.groups(), self.elements(), self.element_length());
        let eq = &eval.equilibrium;
        let s = &eval.sensitivity;
        let mut blocks = vec![0.0; n * gn * gn];
        let mut unit = vec![0.0; gn];
        for j in 0..n {
            let el = self.energy().element(j);
            let w = eq.strains[j];
            let y = eval.strain_gradient[j];
            let z = match Ldlt6::of(&eq.stiffness[j]) {
                Some(f) => f.solve(&y),
                None => eq.stiffness[j].lu().solve(&y).unwrap_or_else(Vector6::zeros),
            };
            let size =
                z.fixed_rows::<3>(0).amax().max(z.fixed_rows::<3>(3).amax() * el.section.radius);
            let third = if size > 0.0 {
                let h = STRAIN_STEP / size;
                let u = eval.activations.element(j);
                let at = |t: f64| SpatialStrain::from_vector(&(w.to_vector() + z * t));
                (muscle_stiffness(&el, &at(h), u) - muscle_stiffness(&el, &at(-h), u)) / (2.0 * h)
            } else {
                Matrix6::zeros()
            };
            let own: Vec<Matrix6<f64>> = (0..gn)
                .map(|g| {
                    unit.fill(0.0);
                    unit[g] = 1.0;
                    muscle_stiffness(&el, &w, &unit)
                })
                .collect();
            let qz: Vec<Vector6<f64>> = own.iter().map(|q| q * z).collect();
            for a in 0..gn {
                let sa = s.get(j, a);
                let tsa = third * sa;
                for b in 0..gn {
                    let sb = s.get(j, b);
                    blocks[j * gn * gn + a * gn + b] =
                        -qz[a].dot(&sb) - sa.dot(&qz[b]) - tsa.dot(&sb);
                }
            }
        }
        let mut directions: Vec<TipGradient> = Vec::new();
        let root = self.task().mu_tip.sqrt();
        for k in 0..3 {
            directions.push(TipGradient { position: Vector3::ith(k, root), ..Default::default() });
        }
        if let Some(o) = &self.task().orientation {
            let root = (2.0 * o.mu_q).sqrt();
            for k in 0..3 {
                directions
                    .push(TipGradient { rotation: Vector3::ith(k, root), ..Default::default() });
            }
        }
        let mut rows = Vec::with_capacity(directions.len() * gn * n);
        for d in &directions {
            let y = strain_gradient(l, &eq.strains, &eq.poses, d);
            rows.extend(to_activations(gn, s, &y, |_, _| 0.0));
        }
        SpatialHessian {
            groups: gn,
            element_length: l,
            task: *self.task(),
            strains: eq.strains.clone(),
            sensitivity: s.clone(),
            blocks,
            rows,
            row_count: directions.len(),
        }
    }
}
