//! The Hessian of the discrete cost, `∇²J(α)`, for the Newton method.
//!
//! `∇²J = ℓ I + Gᵀ G + K + D`, every term exact for the discrete model except the task's
//! own pose-space curvature, which is the task's positive semidefinite model (exact for
//! [`crate::Reach`]):
//!
//! - `Gᵀ G`: the task curvature rows ([`crate::CurvatureRow`]) carried to the activations.
//! - `K`: the kinematics' second derivatives weighted by the task's pose gradient. The
//!   positions are `r_i = Σ_{j<i} Δr_j`, `Δr_j = ℓ R(θ̄_j) (ν1, ν2)_j`, angles are linear in
//!   `κ`, so `Σ_i (∂T/∂r_i) · r_i = Σ_j Λ_j · Δr_j(ν_j, θ̄_j)` with `Λ_j = Σ_{i>j} ∂T/∂r_i`:
//!   separable in `(ν_j, θ̄_j)`, and `θ̄_j = ℓ Σ_{i<j} κ_i + ℓ κ_j / 2` makes it a sum of
//!   prefix-sum (semiseparable) blocks, assembled in O(N² M²).
//! - `D`: block diagonal, `D_j = Σ_k (∂T/∂w_jk) ∂²w_jk/∂α_j²`, from differentiating the
//!   pointwise equilibrium `P(w_j; α_j) = 0` twice. It needs `f_l''`, taken as a central
//!   difference of `f_l'` (exact up to round-off for the paper's cubic; one-sided next to a
//!   kink of `f_l`).

use crate::problem::{Evaluation, Problem};
use faer::Mat;
use muscle_energy::ForceLength;
use nalgebra::Vector3;

fn second_slope(curve: &ForceLength, z: f64) -> f64 {
    const H: f64 = 1e-5;
    let [lo, hi] = curve.kinks();
    if z < lo || z > hi {
        0.0
    } else if z - H < lo {
        (curve.slope(z + H) - curve.slope(z)) / H
    } else if z + H > hi {
        (curve.slope(z) - curve.slope(z - H)) / H
    } else {
        (curve.slope(z + H) - curve.slope(z - H)) / (2.0 * H)
    }
}

impl Problem {
    /// `∇²J` at `eval` (dense, `M·N × M·N`, element-major ordering; m per unit
    /// activation²). See the module docs for what is exact.
    pub fn hessian(&self, eval: &Evaluation) -> Mat<f64> {
        let (k, rows) = self.curvature_jacobian(eval);
        let n = self.variables();
        let mm = self.muscles();
        let ne = self.energy().elements();
        let l = self.arm().element_length();
        let gm = Mat::<f64>::from_fn(k, n, |r, c| rows[r * n + c]);
        let mut h: Mat<f64> = gm.transpose() * &gm;
        for i in 0..n {
            h[(i, i)] += l;
        }
        let eq = &eval.equilibrium;
        let alpha = eval.activations.as_slice();

        // D: second-order statics sensitivity, block diagonal.
        for j in 0..ne {
            let el = self.energy().element(j);
            let s = eval.sensitivity.element(j);
            let y = eval.strain_gradient[j];
            let v = eq.stiffness[j]
                .lu()
                .solve(&y)
                .unwrap_or_else(Vector3::zeros);
            let w = &eq.strains[j];
            let fibre: Vec<(f64, f64, f64)> = el
                .fibers
                .iter()
                .map(|f| {
                    let z = f.stretch(w);
                    (
                        f.capacity * f.curve.slope(z),
                        f.capacity * second_slope(&f.curve, z),
                        f.gradient.dot(&v),
                    )
                })
                .collect();
            for m in 0..mm {
                for nn in 0..mm {
                    let (gm_, gn) = (&el.fibers[m].gradient, &el.fibers[nn].gradient);
                    let mut d = fibre[nn].0 * fibre[nn].2 * gn.dot(&s[m])
                        + fibre[m].0 * fibre[m].2 * gm_.dot(&s[nn]);
                    for (p, f) in el.fibers.iter().enumerate() {
                        d += alpha[j * mm + p]
                            * fibre[p].1
                            * f.gradient.dot(&s[nn])
                            * f.gradient.dot(&s[m])
                            * fibre[p].2;
                    }
                    h[(j * mm + m, j * mm + nn)] -= d;
                }
            }
        }

        // K: kinematic second derivatives weighted by Λ_j = Σ_{i>j} ∂T/∂r_i.
        let mut lambda = vec![nalgebra::Vector2::zeros(); ne];
        let mut acc = nalgebra::Vector2::zeros();
        for j in (0..ne).rev() {
            let g = eval.node_gradients[j + 1];
            acc += nalgebra::Vector2::new(g.x, g.y);
            lambda[j] = acc;
        }
        let mut f_tt = vec![0.0; ne];
        let mut u = vec![0.0; ne * mm];
        let mut sk = vec![0.0; ne * mm];
        for j in 0..ne {
            let theta_bar = eq.poses[j].theta + 0.5 * l * eq.strains[j].kappa;
            let (sn, cs) = theta_bar.sin_cos();
            let dr = eq.poses[j + 1].position() - eq.poses[j].position();
            let lam = lambda[j];
            let f1 = l * (lam.x * -sn + lam.y * cs);
            let f2 = l * (lam.x * -cs + lam.y * -sn);
            f_tt[j] = -lam.dot(&dr);
            for (m, col) in eval.sensitivity.element(j).iter().enumerate() {
                u[j * mm + m] = col.x * f1 + col.y * f2;
                sk[j * mm + m] = col.z;
            }
        }
        // phi[b] = Σ_{j>b} F_θθ,j
        let mut phi = vec![0.0; ne];
        let mut acc = 0.0;
        for b in (0..ne).rev() {
            phi[b] = acc;
            acc += f_tt[b];
        }
        let l2 = l * l;
        for b in 0..ne {
            for a in 0..=b {
                let c = if a < b {
                    l2 * phi[b] + 0.5 * l2 * f_tt[b]
                } else {
                    l2 * phi[b] + 0.25 * l2 * f_tt[b]
                };
                let t = if a < b { l } else { 0.5 * l };
                for m in 0..mm {
                    for nn in 0..mm {
                        // θ̄θ̄ part of block (a, b) and, for a < b, its mirror (b, a).
                        let v = c * sk[a * mm + m] * sk[b * mm + nn];
                        // ν θ̄ cross part: element b's ν with element a's θ̄ (a ≤ b).
                        let x = t * u[b * mm + nn] * sk[a * mm + m];
                        h[(a * mm + m, b * mm + nn)] += v + x;
                        if a < b {
                            h[(b * mm + nn, a * mm + m)] += v + x;
                        } else {
                            // a == b: the mirrored cross term lands in the same block.
                            h[(b * mm + nn, a * mm + m)] += x;
                        }
                    }
                }
            }
        }
        h
    }
}
