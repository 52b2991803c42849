//! `(H_FF + νI)⁻¹` by preconditioned conjugate gradients on the Hessian operator with the
//! task's dense rows `G`: the cheaper solve when the task has few curvature rows (a reach:
//! two), see [`super::newton`].

use super::riccati::Indefinite;
use crate::hessian::{HessianOperator, dot, dot_to, dot4_to};
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;
use std::rc::Rc;

/// `(H_FF + ν I)⁻¹` on the free variables by preconditioned conjugate gradients. The
/// preconditioner `(ℓ + ν) I + G_Fᵀ G_F` (Woodbury, one `K × K` Cholesky) takes out the
/// task's stiff directions (μ_tip = 1e5 puts eigenvalues ~1e6 ℓ next to ~ℓ), so the
/// preconditioned spectrum is clustered near 1 and CG needs few iterations.
pub(super) struct Factor<'a> {
    op: &'a HessianOperator,
    scratch: &'a RefCell<Scratch>,
    pub(super) free: Vec<usize>,
    nu: f64,
    /// The relative residual at which CG stops.
    tolerance: f64,
    /// `G_F` with its Gram matrix, and the Cholesky factor of `(ℓ + ν) I + G_F G_Fᵀ`.
    gram: Rc<Gram>,
    schur: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>,
}

/// The tightest relative residual at which CG stops (near the optimum).
pub(super) const CG_TOLERANCE: f64 = 1e-6;
/// The loosest (far from it).
pub(super) const CG_LOOSEST: f64 = 1e-2;

/// Work vectors of the CG solves, reused by every solve of one [`minimise`] (sized on
/// each use).
#[derive(Default)]
pub(super) struct Scratch {
    /// A vector over all variables, zero off the free ones, and its image under `H`.
    full: Vec<f64>,
    image: Vec<f64>,
    /// `G_F r`, one entry per curvature row.
    small: DVector<f64>,
    /// CG's residual, preconditioned residual, direction and its image, on the free
    /// variables.
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
    /// Gram matrices of the current Hessian's task rows ([`gram`]).
    grams: Vec<Rc<Gram>>,
}

impl Scratch {
    /// Forgets the Gram matrices of the last Hessian (a new one is being solved).
    pub(super) fn new_hessian(&mut self) {
        self.grams.clear();
    }
}

/// The task rows restricted to a free set and their Gram matrix.
#[derive(Clone)]
struct Gram {
    free: Vec<usize>,
    /// `G_F`, row-major `K × n_F`.
    rows: Vec<f64>,
    /// Per row of `G_F`, the length of its leading part that can be non-zero (the free
    /// variables before the row's [`HessianOperator::row_extents`]).
    extents: Vec<usize>,
    /// `G_F G_Fᵀ`, row-major `K × K`.
    gram: Vec<f64>,
}

/// Gram matrices kept per Hessian: the active-set step's first free set is the same for
/// every damping tried at one iterate.
const GRAMS_KEPT: usize = 4;

/// `G_F` and `G_F G_Fᵀ` for the free set `free` (ascending) of `op`, from the scratch's
/// cache of the current Hessian when it holds that free set. Each entry is [`dot`] of two
/// rows (one triangle computed, four rows at a time), over the leading part where both
/// can be non-zero ([`dot_to`], the same bits).
fn gram(op: &HessianOperator, scratch: &RefCell<Scratch>, free: &[usize]) -> Rc<Gram> {
    if let Some(hit) = scratch.borrow().grams.iter().find(|g| g.free == free) {
        return hit.clone();
    }
    let (k, rows) = op.rows();
    let n = op.dimension();
    let nf = free.len();
    let mut g = Vec::with_capacity(k * nf);
    for r in 0..k {
        g.extend(free.iter().map(|&i| rows[r * n + i]));
    }
    let extents: Vec<usize> =
        op.row_extents().iter().map(|&e| free.partition_point(|&i| i < e)).collect();
    let row = |a: usize| &g[a * nf..(a + 1) * nf];
    let mut gram = vec![0.0; k * k];
    for a in 0..k {
        let mut b = a;
        while b + 4 <= k {
            let reach = extents[b..b + 4].iter().copied().max().unwrap_or(0);
            let d = dot4_to(
                row(a),
                [row(b), row(b + 1), row(b + 2), row(b + 3)],
                extents[a].min(reach),
            );
            for (i, d) in d.into_iter().enumerate() {
                (gram[a * k + b + i], gram[(b + i) * k + a]) = (d, d);
            }
            b += 4;
        }
        for b in b..k {
            let d = dot_to(row(a), row(b), extents[a].min(extents[b]));
            (gram[a * k + b], gram[b * k + a]) = (d, d);
        }
    }
    let entry = Rc::new(Gram { free: free.to_vec(), rows: g, extents, gram });
    let grams = &mut scratch.borrow_mut().grams;
    if grams.len() == GRAMS_KEPT {
        grams.remove(0);
    }
    grams.push(entry.clone());
    entry
}

/// `v` cleared and resized to `n` zeros (no allocation once it has held `n`).
fn zeroed(v: &mut Vec<f64>, n: usize) -> &mut [f64] {
    v.clear();
    v.resize(n, 0.0);
    v
}

impl<'a> Factor<'a> {
    pub(super) fn new(
        op: &'a HessianOperator,
        scratch: &'a RefCell<Scratch>,
        free: &[usize],
        nu: f64,
        tolerance: f64,
    ) -> Self {
        let k = op.rows().0;
        let gram = gram(op, scratch, free);
        let c = op.element_length() + nu;
        let s = DMatrix::from_fn(k, k, |a, b| gram.gram[a * k + b] + if a == b { c } else { 0.0 });
        // Positive definite for finite rows; NaN rows surface in CG instead.
        let schur = if k > 0 { s.cholesky() } else { None };
        Self { op, scratch, free: free.to_vec(), nu, tolerance, gram, schur }
    }

    /// `out = ((ℓ + ν) I + G_Fᵀ G_F)⁻¹ r` by Woodbury.
    fn precondition(&self, r: &[f64], out: &mut [f64], small: &mut DVector<f64>) {
        let c = self.op.element_length() + self.nu;
        let nf = self.free.len();
        out.iter_mut().zip(r).for_each(|(o, x)| *o = x / c);
        let Some(schur) = &self.schur else { return };
        for (k, y) in small.iter_mut().enumerate() {
            *y = dot_to(&self.gram.rows[k * nf..(k + 1) * nf], r, self.gram.extents[k]);
        }
        schur.solve_mut(small);
        for (k, y) in small.iter().enumerate() {
            let row = &self.gram.rows[k * nf..k * nf + self.gram.extents[k]];
            out.iter_mut().zip(row).for_each(|(o, a)| *o -= a * y / c);
        }
    }

    /// `out = (H_FF + ν I) p`.
    /// `full` must be zero off the free variables.
    fn apply(&self, p: &[f64], out: &mut [f64], full: &mut [f64], image: &mut [f64]) {
        for (f, &i) in self.free.iter().enumerate() {
            full[i] = p[f];
        }
        self.op.apply_into(full, image);
        for (f, &i) in self.free.iter().enumerate() {
            out[f] = image[i] + self.nu * p[f];
        }
    }

    /// `p_F = −(H_FF + ν I)⁻¹ g_F` by CG started from `guess` (indexed by variable, like `g`) where
    /// that is closer than zero.
    pub(super) fn solve_from(
        &self,
        g: &[f64],
        guess: Option<&[f64]>,
    ) -> Result<Vec<f64>, Indefinite> {
        let nf = self.free.len();
        let n = self.op.dimension();
        let w = &mut *self.scratch.borrow_mut();
        let Scratch { full, image, small, r, z, p, ap, .. } = w;
        let r = zeroed(r, nf);
        for (r, &i) in r.iter_mut().zip(&self.free) {
            *r = -g[i];
        }
        let b_norm = dot(r, r).sqrt();
        let mut x = vec![0.0; nf];
        if b_norm == 0.0 {
            return Ok(x);
        }
        let (full, image) = (zeroed(full, n), zeroed(image, n));
        if small.len() != self.op.rows().0 {
            *small = DVector::zeros(self.op.rows().0);
        }
        let (z, p, ap) = (zeroed(z, nf), zeroed(p, nf), zeroed(ap, nf));
        if let Some(guess) = guess {
            // `p` holds the guess and `ap` its image; `z` the residual `b − A x0`.
            for (p, &i) in p.iter_mut().zip(&self.free) {
                *p = guess[i];
            }
            self.apply(p, ap, full, image);
            for f in 0..nf {
                z[f] = r[f] - ap[f];
            }
            if dot(z, z).sqrt() < b_norm {
                x.copy_from_slice(p);
                r.copy_from_slice(z);
            }
        }
        self.precondition(r, z, small);
        p.copy_from_slice(z);
        let mut rz = dot(r, z);
        for _ in 0..(nf + 20).min(1000) {
            self.apply(p, ap, full, image);
            let pap = dot(p, ap);
            if pap.is_nan() || pap <= 0.0 {
                return Err(Indefinite { curvature: pap / dot(p, p) });
            }
            let step = rz / pap;
            for f in 0..nf {
                x[f] += step * p[f];
                r[f] -= step * ap[f];
            }
            if dot(r, r).sqrt() <= self.tolerance * b_norm {
                break;
            }
            self.precondition(r, z, small);
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            for f in 0..nf {
                p[f] = z[f] + beta * p[f];
            }
        }
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(Indefinite { curvature: f64::NAN })
        }
    }
}
