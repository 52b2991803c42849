//! `∇²J(α)` of a 3D task as an operator, for the Newton method.
//!
//! With `g_a = ℓ α_a + S_a · y` per element (`S = ∂w/∂α = −Q⁻¹ B`, `B_a = ∂W_a/∂w`,
//! `y = ∂T/∂w`), differentiating along the equilibrium gives
//! `∇²J = ℓ I + Sᵀ H_ww S + D`:
//!
//! - `H_ww = ∂y/∂w`, the Hessian of `T` through the kinematics (the tip's curvature and
//!   the kinematics' second derivatives weighted by the costate), applied to `δw = S v`
//!   exactly by the tangent-linear of the costate sweep ([`super::adjoint`]): a forward
//!   sweep of the pose variations (`δθ̄_j = δθ_j + ½ℓ Q̄_jᵀ J_r(½ℓκ_j) δκ_j`,
//!   `δr_{j+1} = δr_j + δθ̄_j × (r_{j+1} − r_j) + ℓ Q̄_jᵀ δν_j`,
//!   `δθ_{j+1} = δθ_j + ℓ Q_{j+1}ᵀ J_r(ℓκ_j) δκ_j`), each curved node's gradient
//!   variation `δg_i = K_i (δr_i, δθ_i)` ([`super::task::NodeCurvature`]), the costate's
//!   variation swept from the tip (`δλ_r,j = δg_r,j + δλ_r,j+1`,
//!   `δλ_θ,j = δg_θ,j + δλ_θ,j+1 + (δr_{j+1} − δr_j) × λ_r,j+1 + (r_{j+1} − r_j) × δλ_r,j+1`),
//!   then the variation of
//!   each element's costate products, with the frames' turns and the derivative of
//!   `J_r(φ)ᵀ b` in `φ` ([`left_jacobian_derivative`]) taken at the base point: O(N), no
//!   trigonometry per product.
//! - `D`: block diagonal, per element
//!   `D_ab = −z · Q_a S_b − S_a · Q_b z − S_aᵀ (∂Q/∂w[z]) S_b` with `z = Q⁻¹ y` and
//!   `Q_a = ∂²W_a/∂w²` the group's own stiffness (from differentiating `Q S = −B` once
//!   more); the third derivative `∂Q/∂w[z]` in closed form (`third_derivative`).
//!
//! The task's stiff directions ([`super::task::SpatialCurvatureRow`]: for the reach the
//! tip position, weight `μ_tip`, and the tip frame, `μ_Q`) are also kept as rows `G`
//! (`GᵀG` their Gauss–Newton part) for the preconditioner of the Newton solves.

use super::problem::{SpatialEvaluation, SpatialProblem};
use super::task::{NodeCurvature, NodeGradient, SpatialCurvatureRow, SpatialTask};
use muscle_energy::spatial::{FibreGeometry, FibreLaw, SpatialElement, TransverseLaw, symmetric};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rod_kinematics::spatial::SpatialStrain;
use rod_kinematics::spatial::rotation::{exp_quaternion, hat, right_jacobian};
use statics_solver::spatial::Ldlt6;
use std::ops::AddAssign;

/// `∇²J` at one point: `v ↦ ∇²J v` in O(N G²) plus two kinematics passes.
#[derive(Clone, Debug)]
pub struct SpatialHessian {
    groups: usize,
    element_length: f64,
    /// `∂w_j/∂α_gj`, element-major: `columns[j G + g]`.
    columns: Vec<Vector6<f64>>,
    /// The base point's kinematics and costate, per element.
    elements: Vec<ElementTangent>,
    /// Node positions `r_i`, m (N + 1).
    positions: Vec<Vector3<f64>>,
    /// The curved nodes' blocks `K_i`.
    curvature: Vec<NodeCurvature>,
    /// `D_j`, element-major `G × G` blocks.
    blocks: Vec<f64>,
    /// The task's stiff rows `G` (row-major, `K × G N`).
    rows: Vec<f64>,
    row_count: usize,
}

/// One element's part of the costate sweep at the base point.
#[derive(Clone, Copy, Debug)]
struct ElementTangent {
    /// `Q̄_jᵀ` and `Q_{j+1}ᵀ` (columns: the directors).
    mid: Matrix3<f64>,
    next: Matrix3<f64>,
    /// `J_r(½ℓκ_j)`, `J_r(ℓκ_j)`.
    half_jacobian: Matrix3<f64>,
    full_jacobian: Matrix3<f64>,
    /// `ν_j`.
    nu: Vector3<f64>,
    /// `λ_r,j+1`, `a = Q̄_j λ_r,j+1`, `λ_θ,j+1`.
    lambda_r: Vector3<f64>,
    a: Vector3<f64>,
    lambda_theta: Vector3<f64>,
    /// `∂(J_r(φ)ᵀ b)/∂φ` at `φ = ½ℓκ_j`, `b = ν_j × a`; and at `ℓκ_j`, `b = Q_{j+1} λ_θ,j+1`.
    half_derivative: Matrix3<f64>,
    full_derivative: Matrix3<f64>,
}

/// `∂(J_r(φ)ᵀ b)/∂φ` for fixed `b`. With `J_r(φ)ᵀ b = b + A(θ) φ × b + C(θ) φ × (φ × b)`,
/// `A = (1 − cos θ)/θ²`, `C = (θ − sin θ)/θ³`, `θ = |φ|`:
/// `−A [b]× + (φ × b)(A'/θ) φᵀ + C ((φ·b) I + φ bᵀ − 2 b φᵀ) + (φ × (φ × b))(C'/θ) φᵀ`.
pub fn left_jacobian_derivative(phi: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = phi.norm_squared();
    let (a, da, c, dc) = if t2 < 1e-4 {
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            -1.0 / 12.0 + t2 / 180.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
            -1.0 / 60.0 + t2 / 1260.0,
        )
    } else {
        let t = t2.sqrt();
        let sin = t.sin();
        let one_minus_cos = 2.0 * (0.5 * t).sin().powi(2);
        (
            one_minus_cos / t2,
            sin / (t2 * t) - 2.0 * one_minus_cos / (t2 * t2),
            (t - sin) / (t2 * t),
            one_minus_cos / (t2 * t2) - 3.0 * (t - sin) / (t2 * t2 * t),
        )
    };
    let pb = phi.cross(b);
    let ppb = phi.cross(&pb);
    -hat(b) * a
        + pb * phi.transpose() * da
        + (Matrix3::identity() * phi.dot(b) + phi * b.transpose() - b * phi.transpose() * 2.0) * c
        + ppb * phi.transpose() * dc
}

/// Every group's own stiffness `Q_g = ∂²W_g/∂w²` at `w` (full activation), one pass
/// over the fibres.
fn group_stiffnesses(
    el: &SpatialElement<'_>,
    w: &SpatialStrain,
    groups: usize,
) -> Vec<Matrix6<f64>> {
    let mut p = Vector6::zeros();
    let mut q = vec![[[0.0; 6]; 6]; groups];
    for f in el.fibres {
        f.accumulate(w, 1.0, &mut p, &mut q[f.group]);
    }
    q.iter().map(symmetric).collect()
}

/// `∂Q/∂w[z] = Σ_f u_f ∂³W_f[z, ·, ·]`, the muscles' third derivative along `z`.
///
/// A fibre whose energy is radial, `ψ(|g|)` with `g = J w + g₀` (`J = [I, −[x]×]` off the
/// centreline, `[I, 0]` for the transverse muscle), has
/// `∂³ψ[ẑ, ·, ·] = (ψ‴ − 3γ)(t·ẑ) t tᵀ + γ ((t·ẑ) I + t ẑᵀ + ẑ tᵀ)` in `g`, with
/// `ẑ = J z`, `t = g/|g|`, `γ = (ψ″ − ψ′/|g|)/|g|`; exact law `ψ′ = c f_l`,
/// `ψ″ = c f_l′/z°`, `ψ‴ = c f_l″/z°²`; transverse (`z = |ν|^(−1/2)`) `ψ′ = −c f_l`,
/// `ψ″ = ½ c z³ f_l′`, `ψ‴ = −¼ c (3 z⁵ f_l′ + z⁶ f_l″)`. A linear law `c F_l(a · w)`
/// has `c f_l″ (a · z) a aᵀ`.
fn third_derivative(
    el: &SpatialElement<'_>,
    w: &SpatialStrain,
    u: &[f64],
    z: &Vector6<f64>,
) -> Matrix6<f64> {
    let (z_nu, z_kappa) = (z.fixed_rows::<3>(0).into_owned(), z.fixed_rows::<3>(3).into_owned());
    let radial = |g: Vector3<f64>, dg: Vector3<f64>, psi: [f64; 3]| -> Matrix3<f64> {
        let r = g.norm();
        let t = g / r;
        let gamma = (psi[1] - psi[0] / r) / r;
        let tz = t.dot(&dg);
        t * t.transpose() * ((psi[2] - 3.0 * gamma) * tz)
            + (Matrix3::identity() * tz + t * dg.transpose() + dg * t.transpose()) * gamma
    };
    let mut out = Matrix6::zeros();
    for f in el.fibres {
        let a = u[f.group];
        if a == 0.0 {
            continue;
        }
        let c = a * f.capacity;
        let curve = &f.curve.force_length;
        match f.geometry {
            FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } => {
                let g = w.nu + w.kappa.cross(&x) + dx;
                let zeta = g.norm() / rest;
                let psi = [
                    c * curve.force(zeta),
                    c * curve.slope(zeta) / rest,
                    c * curve.second_slope(zeta) / (rest * rest),
                ];
                let m = radial(g, z_nu + z_kappa.cross(&x), psi);
                let xh = hat(&x);
                out.fixed_view_mut::<3, 3>(0, 0).add_assign(&m);
                out.fixed_view_mut::<3, 3>(0, 3).add_assign(&(-m * xh));
                out.fixed_view_mut::<3, 3>(3, 0).add_assign(&(xh * m));
                out.fixed_view_mut::<3, 3>(3, 3).add_assign(&(-xh * m * xh));
            }
            FibreGeometry::Offset { x, law: FibreLaw::Linear, .. } => {
                let a = Vector6::new(0.0, 0.0, 1.0, x.y, -x.x, 0.0);
                let zeta = w.nu.z + w.kappa.x * x.y - w.kappa.y * x.x;
                out += a * a.transpose() * (c * curve.second_slope(zeta) * a.dot(z));
            }
            FibreGeometry::Transverse(TransverseLaw::Exact) => {
                let zeta = 1.0 / w.nu.norm().sqrt();
                let (z3, z5, z6) = (zeta.powi(3), zeta.powi(5), zeta.powi(6));
                let (s1, s2) = (curve.slope(zeta), curve.second_slope(zeta));
                let psi = [
                    -c * curve.force(zeta),
                    0.5 * c * z3 * s1,
                    -0.25 * c * (3.0 * z5 * s1 + z6 * s2),
                ];
                out.fixed_view_mut::<3, 3>(0, 0).add_assign(&radial(w.nu, z_nu, psi));
            }
            FibreGeometry::Transverse(TransverseLaw::Linear) => {
                out[(2, 2)] -= c * curve.second_slope(2.0 - w.nu.z) * z[2];
            }
        }
    }
    out
}

impl SpatialHessian {
    /// Number of unknowns `G · N`.
    pub fn dimension(&self) -> usize {
        self.groups * self.elements.len()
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
        let (gn, n) = (self.groups, self.elements.len());
        assert!(v.len() == gn * n && out.len() == gn * n, "SpatialHessian::apply: wrong length");
        let l = self.element_length;
        let dw: Vec<Vector6<f64>> = (0..n)
            .map(|j| {
                let mut d = Vector6::zeros();
                for (c, x) in
                    self.columns[j * gn..(j + 1) * gn].iter().zip(&v[j * gn..(j + 1) * gn])
                {
                    d += c * *x;
                }
                d
            })
            .collect();
        // Forward: the pose variations δθ_j, δr_j and the midpoint frames' δθ̄_j.
        let mut d_theta = vec![Vector3::zeros(); n + 1];
        let mut d_r = vec![Vector3::zeros(); n + 1];
        let mut d_mid = vec![Vector3::zeros(); n];
        for (j, (e, d)) in self.elements.iter().zip(&dw).enumerate() {
            let (d_nu, d_kappa) = (d.fixed_rows::<3>(0), d.fixed_rows::<3>(3));
            d_mid[j] = d_theta[j] + e.mid * (e.half_jacobian * d_kappa) * (0.5 * l);
            d_r[j + 1] = d_r[j]
                + d_mid[j].cross(&(self.positions[j + 1] - self.positions[j]))
                + e.mid * d_nu * l;
            d_theta[j + 1] = d_theta[j] + e.next * (e.full_jacobian * d_kappa) * l;
        }
        let mut d_g = vec![Vector6::zeros(); n + 1];
        for c in &self.curvature {
            let i = c.node;
            let dq = Vector6::new(
                d_r[i].x,
                d_r[i].y,
                d_r[i].z,
                d_theta[i].x,
                d_theta[i].y,
                d_theta[i].z,
            );
            d_g[i] += c.matrix * dq;
        }
        // Backward: the costate's variation δλ_{j+1} and each element's products.
        let mut d_lambda_r: Vector3<f64> = d_g[n].fixed_rows::<3>(0).into_owned();
        let mut d_lambda_theta: Vector3<f64> = d_g[n].fixed_rows::<3>(3).into_owned();
        let mut dy = vec![Vector6::zeros(); n];
        for j in (0..n).rev() {
            let e = &self.elements[j];
            let (d_nu, d_kappa) = (dw[j].fixed_rows::<3>(0), dw[j].fixed_rows::<3>(3));
            let d_a = e.mid.transpose() * (d_lambda_r - d_mid[j].cross(&e.lambda_r));
            let y_nu = d_a * l;
            let d_b = d_nu.cross(&e.a) + e.nu.cross(&d_a);
            let y_c = (e.half_jacobian.transpose() * d_b + e.half_derivative * d_kappa * (0.5 * l))
                * (0.5 * l * l);
            let d_c = e.next.transpose() * (d_lambda_theta - d_theta[j + 1].cross(&e.lambda_theta));
            let y_r = (e.full_jacobian.transpose() * d_c + e.full_derivative * d_kappa * l) * l;
            let y_kappa = y_c + y_r;
            dy[j] = Vector6::new(y_nu.x, y_nu.y, y_nu.z, y_kappa.x, y_kappa.y, y_kappa.z);
            d_lambda_theta += (d_r[j + 1] - d_r[j]).cross(&e.lambda_r)
                + (self.positions[j + 1] - self.positions[j]).cross(&d_lambda_r)
                + d_g[j].fixed_rows::<3>(3);
            d_lambda_r += d_g[j].fixed_rows::<3>(0);
        }
        for (j, y) in dy.iter().enumerate() {
            let x = &v[j * gn..(j + 1) * gn];
            for g in 0..gn {
                let block = &self.blocks[(j * gn + g) * gn..(j * gn + g + 1) * gn];
                let mut acc = l * x[g] + self.columns[j * gn + g].dot(y);
                for (b, xb) in block.iter().zip(x) {
                    acc += b * xb;
                }
                out[j * gn + g] = acc;
            }
        }
    }

    /// `vᵀ ∇²J v`.
    pub fn quadratic(&self, v: &[f64]) -> f64 {
        self.apply(v).iter().zip(v).map(|(a, b)| a * b).sum()
    }
}

impl<T: SpatialTask> SpatialProblem<T> {
    /// `∇²J` at `eval` as an operator (see the module docs for how each part is formed).
    pub fn hessian(&self, eval: &SpatialEvaluation) -> SpatialHessian {
        let (gn, n, l) = (self.groups(), self.elements(), self.element_length());
        let eq = &eval.equilibrium;
        let s = &eval.sensitivity;
        let mut blocks = vec![0.0; n * gn * gn];
        for j in 0..n {
            let el = self.energy().element(j);
            let w = eq.strains[j];
            let y = eval.strain_gradient[j];
            let z = match Ldlt6::of(&eq.stiffness[j]) {
                Some(f) => f.solve(&y),
                None => eq.stiffness[j].lu().solve(&y).unwrap_or_else(Vector6::zeros),
            };
            let third = third_derivative(&el, &w, eval.activations.element(j), &z);
            let own = group_stiffnesses(&el, &w, gn);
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
        let arm = self.energy().arm();
        let mut nodes = vec![NodeGradient::default(); n + 1];
        self.task().add_gradient(arm, &eq.poses, &mut nodes);
        let mut curvature = Vec::new();
        self.task().add_curvature(arm, &eq.poses, &mut curvature);
        let mut directions: Vec<SpatialCurvatureRow> = Vec::new();
        self.task().add_rows(arm, &eq.poses, &mut directions);
        let positions: Vec<Vector3<f64>> = eq.poses.iter().map(|p| p.position).collect();
        // λ_{j+1} for every element j, swept from the tip (see super::adjoint).
        let mut lambdas = vec![(Vector3::zeros(), Vector3::zeros()); n];
        let (mut lambda_r, mut lambda_theta) = (nodes[n].position, nodes[n].rotation);
        for j in (0..n).rev() {
            lambdas[j] = (lambda_r, lambda_theta);
            lambda_theta += (positions[j + 1] - positions[j]).cross(&lambda_r);
            lambda_theta += nodes[j].rotation;
            lambda_r += nodes[j].position;
        }
        let mut elements = Vec::with_capacity(n);
        for (j, w) in eq.strains.iter().enumerate() {
            let half = w.kappa * (0.5 * l);
            let full = w.kappa * l;
            let mid =
                (eq.poses[j].orientation * exp_quaternion(&half)).to_rotation_matrix().into_inner();
            let next = eq.poses[j + 1].orientation.to_rotation_matrix().into_inner();
            let (lambda_r, lambda_theta) = lambdas[j];
            let a = mid.transpose() * lambda_r;
            let c = next.transpose() * lambda_theta;
            elements.push(ElementTangent {
                mid,
                next,
                half_jacobian: right_jacobian(&half),
                full_jacobian: right_jacobian(&full),
                nu: w.nu,
                lambda_r,
                a,
                lambda_theta,
                half_derivative: left_jacobian_derivative(&half, &w.nu.cross(&a)),
                full_derivative: left_jacobian_derivative(&full, &c),
            });
        }
        // The rows are costate sweeps seeded with each row's direction at its node, from
        // the element matrices above (the lever of node j + 1 to the row's node carries a
        // force there into a couple): for j < i, ∂/∂ν_j = ℓ Q̄_j c_r,
        // ∂/∂κ_j = ½ℓ² J_r(½ℓκ)ᵀ (ν × Q̄_j c_r) + ℓ J_r(ℓκ)ᵀ Q_{j+1} (c_θ + (r_i − r_{j+1}) × c_r).
        let mut rows = vec![0.0; directions.len() * gn * n];
        for (k, d) in directions.iter().enumerate() {
            let (c_r, c_theta) = (
                d.direction.fixed_rows::<3>(0).into_owned(),
                d.direction.fixed_rows::<3>(3).into_owned(),
            );
            for (j, e) in elements.iter().enumerate().take(d.node) {
                let a = e.mid.transpose() * c_r;
                let y_nu = a * l;
                let lever = (positions[d.node] - positions[j + 1]).cross(&c_r);
                let y_kappa = e.half_jacobian.transpose() * e.nu.cross(&a) * (0.5 * l * l)
                    + e.full_jacobian.transpose() * (e.next.transpose() * (c_theta + lever)) * l;
                let y = Vector6::new(y_nu.x, y_nu.y, y_nu.z, y_kappa.x, y_kappa.y, y_kappa.z);
                for g in 0..gn {
                    rows[(k * n + j) * gn + g] = s.get(j, g).dot(&y);
                }
            }
        }
        SpatialHessian {
            groups: gn,
            element_length: l,
            columns: (0..n).flat_map(|j| (0..gn).map(move |g| s.get(j, g))).collect(),
            elements,
            positions,
            curvature,
            blocks,
            rows,
            row_count: directions.len(),
        }
    }
}
