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
//!   prefix-sum (semiseparable) blocks, applied in O(N M²) by one prefix and one suffix
//!   sum ([`HessianOperator`]).
//! - `D`: block diagonal, `D_j = Σ_k (∂T/∂w_jk) ∂²w_jk/∂α_j²`, from differentiating the
//!   pointwise equilibrium `P(w_j; α_j) = 0` twice. It needs `f_l''`
//!   ([`muscle_energy::ForceLength::second_slope`]).

use crate::problem::{Evaluation, Problem};
use faer::Mat;
use muscle_energy::ElementEnergy;
use nalgebra::{Vector2, Vector3};
use rod_kinematics::Strain;

/// `a · b` with eight partial sums, so that it vectorises (a single running sum is one
/// long dependency chain: 4 cycles per element).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "dot: lengths differ");
    let (ac, ar) = a.as_chunks::<8>();
    let (bc, br) = b.as_chunks::<8>();
    let mut acc = [0.0; 8];
    for (x, y) in ac.iter().zip(bc) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut sum = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in ar.iter().zip(br) {
        sum += x * y;
    }
    sum
}

/// [`dot`]`(a, b)` when `a` (or `b`) is zero from index `extent` on, bit for bit, without
/// reading the zeros: the chunks of eight wholly beyond `extent` and the remainder's terms
/// beyond it would only add zeros to the same partial sums.
pub(crate) fn dot_to(a: &[f64], b: &[f64], extent: usize) -> f64 {
    assert_eq!(a.len(), b.len(), "dot_to: lengths differ");
    let (ac, _) = a.as_chunks::<8>();
    let (bc, _) = b.as_chunks::<8>();
    let chunks = extent.div_ceil(8).min(ac.len());
    let mut acc = [0.0; 8];
    for (x, y) in ac[..chunks].iter().zip(&bc[..chunks]) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut sum = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    let rest = ac.len() * 8;
    for (x, y) in a[rest..extent.max(rest).min(a.len())].iter().zip(&b[rest..]) {
        sum += x * y;
    }
    sum
}

/// `[a · b_0, …, a · b_3]` when every product is zero from index `extent` on, each bit for
/// bit [`dot`]`(a, b_i)` (the same partial sums in the same order, see [`dot_to`]), with `a`
/// loaded once for the four.
pub(crate) fn dot4_to(a: &[f64], b: [&[f64]; 4], extent: usize) -> [f64; 4] {
    assert!(b.iter().all(|b| b.len() == a.len()), "dot4: lengths differ");
    let (ac, _) = a.as_chunks::<8>();
    let bc = b.map(|b| b.as_chunks::<8>().0);
    let chunks = extent.div_ceil(8).min(ac.len());
    let mut acc = [[0.0; 8]; 4];
    for (c, x) in ac[..chunks].iter().enumerate() {
        for (i, acc) in acc.iter_mut().enumerate() {
            let y = &bc[i][c];
            for k in 0..8 {
                acc[k] += x[k] * y[k];
            }
        }
    }
    let rest = ac.len() * 8;
    let tail = &a[rest..extent.max(rest).min(a.len())];
    let mut out = [0.0; 4];
    for (i, acc) in acc.iter().enumerate() {
        let mut sum =
            ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
        for (x, y) in tail.iter().zip(&b[i][rest..]) {
            sum += x * y;
        }
        out[i] = sum;
    }
    out
}

/// `∇²J` at one point as an operator: `v ↦ ∇²J v` in O(N M² + K M N) without forming
/// the matrix (`K` curvature rows).
#[derive(Clone, Debug)]
pub struct HessianOperator {
    muscles: usize,
    elements: usize,
    element_length: f64,
    /// `D_j`, element-major `M × M` blocks.
    pub(crate) blocks: Vec<f64>,
    /// `∂κ_j/∂α_mj`.
    pub(crate) curvature_rows: Vec<f64>,
    /// `u_j = (∂ν_j/∂α_j)ᵀ ∂²(Λ_j·Δr_j)/∂ν∂θ̄`.
    pub(crate) cross: Vec<f64>,
    /// `∂²(Λ_j·Δr_j)/∂θ̄² = −Λ_j·Δr_j`.
    pub(crate) bend: Vec<f64>,
    /// The task's Gauss–Newton rows `G` (row-major, `K × M N`).
    rows: Vec<f64>,
    row_count: usize,
    /// Per row of `G`, the length of its leading part that can be non-zero (the row of
    /// node `i` is zero from `M · i` on).
    row_extents: Vec<usize>,
}

impl HessianOperator {
    /// Number of unknowns `M · N`.
    pub fn dimension(&self) -> usize {
        self.muscles * self.elements
    }

    /// The task's Gauss–Newton rows `G` (row-major) and their count `K`.
    pub fn rows(&self) -> (usize, &[f64]) {
        (self.row_count, &self.rows)
    }

    /// Per row of [`Self::rows`], the length of its leading part that can be non-zero
    /// (the row of node `i` depends on the elements before it only: zero from `M · i` on).
    pub fn row_extents(&self) -> &[usize] {
        &self.row_extents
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
        let n = self.muscles * self.elements;
        assert!(v.len() == n && out.len() == n, "HessianOperator::apply: wrong length");
        match self.muscles {
            3 => self.apply_fixed::<3>(v, out),
            _ => self.apply_generic(v, out),
        }
        // Gᵀ (G v), each row over its leading part only (the rest adds zeros).
        for (row, &extent) in self.rows.chunks_exact(n).zip(&self.row_extents) {
            let gv = dot_to(row, v, extent);
            for (o, a) in out[..extent].iter_mut().zip(row) {
                *o += a * gv;
            }
        }
    }

    /// `ℓ v + D v + K v` for `M ≥ 2` muscles known at compile time (the paper's arm: 3).
    fn apply_fixed<const M: usize>(&self, v: &[f64], out: &mut [f64]) {
        let l = self.element_length;
        let (v, _) = v.as_chunks::<M>();
        let (out, _) = out.as_chunks_mut::<M>();
        let (blocks, _) = self.blocks.as_chunks::<M>();
        let (sk, _) = self.curvature_rows.as_chunks::<M>();
        let (cross, _) = self.cross.as_chunks::<M>();
        // K v = Sκᵀ L_hᵀ (F φ + U v) + Uᵀ φ with φ = L_h Sκ v, where
        // (L_h a)_j = ℓ Σ_{i<j} a_i + ℓ a_j / 2 (the midpoint angles θ̄_j): a prefix sum,
        // then a suffix sum. The forward pass parks φ_j and z_j = F_j φ_j + (U v)_j in
        // out[j][0..2]; the backward pass reads them before writing out[j].
        let mut prefix = 0.0;
        let forward = v.iter().zip(sk).zip(cross).zip(&self.bend).zip(out.iter_mut());
        for ((((x, skj), crj), bend), o) in forward {
            let (mut a, mut c) = (0.0, 0.0);
            for m in 0..M {
                a += skj[m] * x[m];
                c += crj[m] * x[m];
            }
            let phi = l * (prefix + 0.5 * a);
            prefix += a;
            o[0] = phi;
            o[1] = bend * phi + c;
        }
        let mut suffix = 0.0;
        let backward = v.iter().zip(sk).zip(cross).zip(blocks.chunks_exact(M)).zip(out.iter_mut());
        for ((((x, skj), crj), block), o) in backward.rev() {
            let (phi, z) = (o[0], o[1]);
            let psi = l * (suffix + 0.5 * z);
            suffix += z;
            for m in 0..M {
                let row = &block[m];
                let mut acc = l * x[m];
                for k in 0..M {
                    acc += row[k] * x[k];
                }
                o[m] = acc + (skj[m] * psi + crj[m] * phi);
            }
        }
    }

    /// [`Self::apply_fixed`] for any number of muscles.
    fn apply_generic(&self, v: &[f64], out: &mut [f64]) {
        let (mm, ne, l) = (self.muscles, self.elements, self.element_length);
        for j in 0..ne {
            let b = &self.blocks[j * mm * mm..(j + 1) * mm * mm];
            for m in 0..mm {
                out[j * mm + m] =
                    l * v[j * mm + m] + (0..mm).map(|k| b[m * mm + k] * v[j * mm + k]).sum::<f64>();
            }
        }
        let dotm =
            |w: &[f64], j: usize| (0..mm).map(|m| w[j * mm + m] * v[j * mm + m]).sum::<f64>();
        let mut phi = vec![0.0; ne];
        let mut z = vec![0.0; ne];
        let mut prefix = 0.0;
        for j in 0..ne {
            let a = dotm(&self.curvature_rows, j);
            phi[j] = l * (prefix + 0.5 * a);
            prefix += a;
            z[j] = self.bend[j] * phi[j] + dotm(&self.cross, j);
        }
        let mut suffix = 0.0;
        for i in (0..ne).rev() {
            let psi = l * (suffix + 0.5 * z[i]);
            suffix += z[i];
            for m in 0..mm {
                out[i * mm + m] +=
                    self.curvature_rows[i * mm + m] * psi + self.cross[i * mm + m] * phi[i];
            }
        }
    }

    /// `vᵀ ∇²J v`.
    pub fn quadratic(&self, v: &[f64]) -> f64 {
        dot(&self.apply(v), v)
    }

    /// The dense matrix, column by column (for tests and diagnostics).
    pub fn to_dense(&self) -> Mat<f64> {
        let n = self.dimension();
        let mut h = Mat::<f64>::zeros(n, n);
        let mut e = vec![0.0; n];
        for j in 0..n {
            e[j] = 1.0;
            let col = self.apply(&e);
            e[j] = 0.0;
            for (i, c) in col.iter().enumerate() {
                h[(i, j)] = *c;
            }
        }
        h
    }
}

impl Problem {
    /// `∇²J` at `eval` (dense, `M·N × M·N`, element-major ordering; m per unit
    /// activation²). See the module docs for what is exact.
    pub fn hessian(&self, eval: &Evaluation) -> Mat<f64> {
        self.hessian_operator(eval).to_dense()
    }

    /// `∇²J` at `eval` as an operator.
    pub fn hessian_operator(&self, eval: &Evaluation) -> HessianOperator {
        self.hessian_with(eval, true)
    }

    /// The element terms `ℓI + D + K` of `∇²J` at `eval`, without the task's `GᵀG` (no
    /// rows): for a solver that carries `GᵀG` in pose space itself.
    pub(crate) fn hessian_element_terms(&self, eval: &Evaluation) -> HessianOperator {
        self.hessian_with(eval, false)
    }

    /// `∇²J` at `eval`, with the task's rows `G` only if `with_rows`.
    fn hessian_with(&self, eval: &Evaluation, with_rows: bool) -> HessianOperator {
        let trig = &eval.midpoint_trig;
        let (rows, row_extents) =
            if with_rows { self.curvature_rows(eval) } else { (Vec::new(), Vec::new()) };
        let row_count = row_extents.len();
        let mm = self.muscles();
        let ne = self.energy().elements();
        let l = self.arm().element_length();
        let eq = &eval.equilibrium;
        let alpha = eval.activations.as_slice();
        let mut blocks = vec![0.0; ne * mm * mm];
        let levers = statics_solver::solve_stiffnesses(&eq.stiffness, &eval.strain_gradient);
        for (j, block) in blocks.chunks_exact_mut(mm * mm).enumerate() {
            let el = self.energy().element(j);
            let u = &alpha[j * mm..(j + 1) * mm];
            let s = eval.sensitivity.element(j);
            let v = levers[j];
            let (u, w) = (&u[..mm], &eq.strains[j]);
            match mm {
                3 => {
                    let (mut a, mut b, mut c, mut d) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 9]);
                    let t =
                        FibreTerms { slope: &mut a, curvature: &mut b, lever: &mut c, gs: &mut d };
                    element_block(&el, &u[..3], &s[..3], w, &v, &mut block[..9], t);
                }
                _ => {
                    let (mut a, mut b, mut c) = (vec![0.0; mm], vec![0.0; mm], vec![0.0; mm]);
                    let mut d = vec![0.0; mm * mm];
                    let t =
                        FibreTerms { slope: &mut a, curvature: &mut b, lever: &mut c, gs: &mut d };
                    element_block(&el, u, s, w, &v, block, t);
                }
            }
        }
        let mut bend = vec![0.0; ne];
        let mut cross = vec![0.0; ne * mm];
        let mut curvature_rows = vec![0.0; ne * mm];
        // `Λ_j = Σ_{i>j} ∂T/∂r_i`, summed from the tip.
        let mut lam = Vector2::zeros();
        for j in (0..ne).rev() {
            let g = eval.node_gradients[j + 1];
            lam += Vector2::new(g.x, g.y);
            let (sn, cs) = trig[j];
            let dr = eq.poses[j + 1].position() - eq.poses[j].position();
            // ∂²(Λ·ℓR(θ̄)ν)/∂ν_k∂θ̄ = ℓ Λ·R'(θ̄)e_k.
            let f1 = l * (-lam.x * sn + lam.y * cs);
            let f2 = l * (-lam.x * cs - lam.y * sn);
            bend[j] = -lam.dot(&dr);
            for (m, col) in eval.sensitivity.element(j).iter().enumerate() {
                cross[j * mm + m] = col.x * f1 + col.y * f2;
                curvature_rows[j * mm + m] = col.z;
            }
        }
        HessianOperator {
            muscles: mm,
            elements: ne,
            element_length: l,
            blocks,
            curvature_rows,
            cross,
            bend,
            rows,
            row_count,
            row_extents,
        }
    }
}

/// Work arrays of [`element_block`], one entry per fibre `p` (and `gs` per fibre and muscle).
struct FibreTerms<'a> {
    /// `c_p f_l'(ν^p)`.
    slope: &'a mut [f64],
    /// `α_p c_p f_l''(ν^p)`.
    curvature: &'a mut [f64],
    /// `∂ν^p/∂w · Q⁻¹ ∂T/∂w`.
    lever: &'a mut [f64],
    /// `gs[p][k] = ∂ν^p/∂w · ∂w/∂α_k` (row-major `M × M`).
    gs: &'a mut [f64],
}

/// `D_j` (row-major `M × M`, into `block`) of one element with activations `u`,
/// sensitivity columns `s`, strain `w` and `v = Q_j⁻¹ ∂T/∂w_j`. Inlined, so that with
/// `M = 3` known at the call the loops are unrolled.
#[inline(always)]
fn element_block(
    el: &ElementEnergy<'_>,
    u: &[f64],
    s: &[Vector3<f64>],
    w: &Strain,
    v: &Vector3<f64>,
    block: &mut [f64],
    t: FibreTerms<'_>,
) {
    let mm = u.len();
    for (p, f) in el.fibers[..mm].iter().enumerate() {
        let (slope, second_slope) = f.curve.slope_and_second_slope(f.stretch(w));
        t.slope[p] = f.capacity * slope;
        t.curvature[p] = u[p] * f.capacity * second_slope;
        t.lever[p] = f.gradient.dot(v);
        for k in 0..mm {
            t.gs[p * mm + k] = f.gradient.dot(&s[k]);
        }
    }
    let (slope, curvature, lever, gs) = (&*t.slope, &*t.curvature, &*t.lever, &*t.gs);
    for m in 0..mm {
        for k in 0..mm {
            let mut d = slope[k] * lever[k] * gs[k * mm + m] + slope[m] * lever[m] * gs[m * mm + k];
            for p in 0..mm {
                d += curvature[p] * gs[p * mm + k] * gs[p * mm + m] * lever[p];
            }
            block[m * mm + k] = -d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(test_support::config(128))]

        /// Each of `dot4_to`'s four products is `dot`'s, bit for bit, for any length (the
        /// chunks of eight and the remainder), over the whole length or over a leading part
        /// beyond which `a` is zero; so is `dot_to`.
        #[test]
        fn dot4_and_leading_part_dots_are_dots_bit_for_bit(
            (v, extent) in (0usize..40).prop_flat_map(|n| {
                (prop::collection::vec(-1e3..1e3f64, 5 * n), 0..=n)
            })
        ) {
            let n = v.len() / 5;
            let (a, b) = v.split_at(n);
            let b: [&[f64]; 4] = std::array::from_fn(|i| &b[i * n..(i + 1) * n]);
            let four = dot4_to(a, b, n);
            let mut cut = a.to_vec();
            cut[extent..].fill(0.0);
            let four_cut = dot4_to(&cut, b, extent);
            for i in 0..4 {
                prop_assert_eq!(four[i].to_bits(), dot(a, b[i]).to_bits());
                prop_assert_eq!(four_cut[i].to_bits(), dot(&cut, b[i]).to_bits());
                prop_assert_eq!(dot_to(&cut, b[i], extent).to_bits(), dot(&cut, b[i]).to_bits());
                prop_assert_eq!(dot_to(b[i], &cut, extent).to_bits(), dot(b[i], &cut).to_bits());
            }
        }
    }
}
