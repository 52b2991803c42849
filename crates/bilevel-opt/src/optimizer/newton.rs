//! Projected Newton with an active set and Levenberg–Marquardt damping (the default).
//!
//! The model at `α` is `m(s) = gᵀs + ½ sᵀ(H + νI)s`, `H = ∇²J` applied matrix-free
//! ([`crate::HessianOperator`]). Each iteration tries two steps, in order:
//!
//! 1. the active-set Newton step (Bertsekas' projected Newton): the binding variables — at
//!    a bound, with the gradient pushing outward — stay there; the others take the Newton
//!    step on the model; those it carries out of `[0, 1]` are fixed at the bound they cross
//!    and the rest re-solved, up to [`FIXING_ROUNDS`] times — many bounds change at once;
//! 2. if that is rejected, the generalised Cauchy point along `Π(α − τ ∇_L J)` (Moré–Toraldo
//!    sufficient decrease), then Newton on the variables it leaves free, searched along the
//!    projection — always a descent step for the model, so the method cannot stall.
//!
//! Free blocks `H_FF + νI` are solved by conjugate gradients to the relative residual
//! `η = clamp(r^{3/2}, 1e-6, 1e-2)` at KKT residual `r` (an inexact Newton step whose forcing
//! term falls with the residual, so the convergence stays superlinear) preconditioned with `(ℓ + ν)I + G_Fᵀ G_F` (Woodbury); a direction of
//! non-positive curvature means "indefinite" and raises `ν` past the curvature found. A
//! step is accepted when `J` falls by at least 1e-4 of the model's predicted fall — if the
//! trial itself does not, up to two second-order corrections (Newton steps from the trial
//! on the same free block) are tried first — and `ν` follows Nielsen's gain-ratio rule.
//! Trials re-solve the statics only where the activations changed
//! ([`Problem::evaluate_near`]). A trial whose statics fail is rejected like any other. The
//! task's [`crate::Task::relaxations`] are solved first (continuation), each to the KKT
//! residual of its [`crate::Task::relaxation_tolerance`], each stage with the full
//! iteration budget; from a start near the optimum (`near`) only the last of them, as the
//! easier ones would first pull the activations away from the start and then back.

use super::{Method, OptimizeError, OptimizerOptions, Solution, kkt_residual};
use crate::hessian::{HessianOperator, dot, dot_to, dot4_to};
use crate::problem::{Evaluation, Problem};
use muscle_energy::Activations;
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;
use std::rc::Rc;

/// Largest damping relative to `ℓ` before the method declares it cannot make progress.
const MAX_DAMPING: f64 = 1e16;
/// Gain ratio below which a step is rejected.
const ACCEPT: f64 = 1e-4;
/// Second-order corrections tried on a rejected trial before raising the damping.
const CORRECTIONS: usize = 2;
/// Times the active-set step re-solves after fixing the variables its Newton step carries
/// out of `[0, 1]`.
const FIXING_ROUNDS: usize = 8;

pub(super) fn run(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
    near: bool,
) -> Result<Solution, OptimizeError> {
    let l = problem.arm().element_length();
    let mut evaluations = 1;
    let mut iterations = 0;
    // Each stage starts where the last one stopped: the same activations, so the same
    // equilibrium and sensitivity; only the task's part of the evaluation is new.
    let mut reached: Option<Evaluation> = None;
    let relaxations = problem.relaxations();
    let skipped = if near { relaxations.len().saturating_sub(1) } else { 0 };
    for relaxed in relaxations.into_iter().skip(skipped) {
        let tol = options.tolerance.max(relaxed.task().relaxation_tolerance());
        let eval = match reached.take() {
            Some(e) => relaxed.reevaluate(e),
            None => match relaxed.evaluate(start) {
                Ok(e) => e,
                Err(_) => break,
            },
        };
        let stage = minimise(&relaxed, eval, tol, options);
        iterations += stage.iterations;
        evaluations += stage.evaluations;
        reached = Some(stage.eval);
    }
    let eval = match reached {
        Some(e) => problem.reevaluate(e),
        None => problem.evaluate(start)?,
    };
    let stage = minimise(problem, eval, options.tolerance, options);
    if options.cancelled() {
        return Err(OptimizeError::Cancelled);
    }
    iterations += stage.iterations;
    evaluations += stage.evaluations;
    let residual = kkt_residual(stage.eval.activations.as_slice(), &stage.eval.gradient, l);
    Ok(finish(stage.eval, iterations, evaluations, residual, options.tolerance))
}

struct Stage {
    eval: Evaluation,
    iterations: usize,
    evaluations: usize,
}

/// Newton iterations on the `J` of `problem` from `eval`, until the KKT residual is at
/// most `tol`, `options.max_iterations` are spent or `options.cancel` is raised.
fn minimise(
    problem: &Problem,
    mut eval: Evaluation,
    tol: f64,
    options: &OptimizerOptions,
) -> Stage {
    let budget = options.max_iterations;
    let l = problem.arm().element_length();
    let mut evaluations = 0;
    let mut iterations = 0;
    let mut nu = 1e-6 * l;
    let mut growth = 2.0;
    let mut residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    let scratch = RefCell::new(Scratch::default());
    'outer: while residual > tol && iterations < budget && !options.cancelled() {
        let h = problem.hessian_operator(&eval);
        scratch.borrow_mut().grams.clear();
        let forcing = residual.powf(1.5).clamp(CG_TOLERANCE, CG_LOOSEST);
        loop {
            if nu > MAX_DAMPING * l {
                break 'outer;
            }
            // The most negative curvature `pᵀ(H_FF + νI)p / pᵀp` CG met, if any.
            let mut indefinite: Option<f64> = None;
            for kind in [StepKind::ActiveSet, StepKind::Cauchy] {
                let (step, factor) = match propose(kind, &h, &scratch, &eval, l, nu, forcing) {
                    Ok(proposal) => proposal,
                    Err(Indefinite { curvature }) => {
                        // `min` keeps the number when CG's arithmetic broke down (NaN).
                        indefinite = Some(indefinite.unwrap_or(0.0).min(curvature));
                        continue;
                    }
                };
                let (result, used) = try_step(problem, &eval, &step, &factor, &h, nu, residual);
                evaluations += used;
                if let Some((te, rho)) = result {
                    if let Some(rho) = rho {
                        nu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                        growth = 2.0;
                    }
                    eval = te;
                    iterations += 1;
                    residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
                    continue 'outer;
                }
            }
            if let Some(curvature) = indefinite {
                // Shift past the negative curvature found (twice it), and at least by a
                // geometric sequence from 1e-2 ℓ (the activation cost's own curvature is ℓ).
                nu = (4.0 * nu).max(1e-2 * l).max(nu - 2.0 * curvature);
            } else {
                nu = (nu * growth).max(1e-9 * l);
                growth *= 2.0;
            }
        }
    }
    Stage { eval, iterations, evaluations }
}

/// How a step is proposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StepKind {
    /// Semismooth Newton on `α = Π(α − ∇_L J)` (the primal–dual active set): the
    /// variables whose projected-gradient step leaves `[0, 1]` go to their bound, the
    /// others take the Newton step given those moves. Changes many bounds at once.
    ActiveSet,
    /// Generalised Cauchy point, then Newton on the variables it leaves free (Moré–Toraldo):
    /// slower to change the active set, but always a descent step for the model.
    Cauchy,
}

/// A step of kind `kind` for the damped model `gᵀs + ½ sᵀ(H + νI)s` at `eval`, with the
/// factorisation of its free block (solved to the relative residual `forcing`); an error
/// if that block is indefinite.
fn propose<'h>(
    kind: StepKind,
    h: &'h HessianOperator,
    scratch: &'h RefCell<Scratch>,
    eval: &Evaluation,
    l: f64,
    nu: f64,
    forcing: f64,
) -> Result<(Vec<f64>, Factor<'h>), Indefinite> {
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let n = x.len();
    match kind {
        StepKind::ActiveSet => {
            // Binding: at a bound, with the gradient pushing outward.
            let mut base = vec![0.0; n];
            let mut free: Vec<usize> = (0..n)
                .filter(|&i| !((x[i] <= 0.0 && g[i] > 0.0) || (x[i] >= 1.0 && g[i] < 0.0)))
                .collect();
            let mut round = 1;
            let mut guess: Option<Vec<f64>> = None;
            loop {
                let factor = Factor::new(h, scratch, &free, nu, forcing);
                // The model's gradient at the fixed moves `base` (none in the first round).
                let mut rhs = if round == 1 { vec![0.0; n] } else { h.apply(&base) };
                for i in 0..n {
                    rhs[i] += g[i];
                }
                let pf = factor.solve_from(&rhs, guess.as_deref())?;
                let leaves = |(fi, &i): (usize, &usize)| !(0.0..=1.0).contains(&(x[i] + pf[fi]));
                if round == FIXING_ROUNDS || !free.iter().enumerate().any(leaves) {
                    let mut step = base;
                    for (fi, &i) in free.iter().enumerate() {
                        step[i] = (x[i] + pf[fi]).clamp(0.0, 1.0) - x[i];
                    }
                    return Ok((step, factor));
                }
                // Fix the variables the step carries out of [0, 1] at the bound they
                // cross, and let the others compensate.
                let mut still = Vec::with_capacity(free.len());
                for (fi, &i) in free.iter().enumerate() {
                    let y = x[i] + pf[fi];
                    if y < 0.0 {
                        base[i] = -x[i];
                    } else if y > 1.0 {
                        base[i] = 1.0 - x[i];
                    } else {
                        still.push(i);
                    }
                }
                let mut previous = vec![0.0; n];
                for (fi, &i) in free.iter().enumerate() {
                    previous[i] = pf[fi];
                }
                guess = Some(previous);
                free = still;
                round += 1;
            }
        }
        StepKind::Cauchy => {
            let model = |s: &[f64]| dot(g, s) + 0.5 * (h.quadratic(s) + nu * dot(s, s));
            let cauchy = cauchy_step(h, x, g, l, nu, &model);
            let at_cauchy: Vec<f64> = x.iter().zip(&cauchy).map(|(a, d)| a + d).collect();
            let free: Vec<usize> =
                (0..n).filter(|&i| at_cauchy[i] > 0.0 && at_cauchy[i] < 1.0).collect();
            let factor = Factor::new(h, scratch, &free, nu, forcing);
            let mut model_gradient = h.apply(&cauchy);
            for i in 0..n {
                model_gradient[i] += g[i] + nu * cauchy[i];
            }
            let pf = factor.solve(&model_gradient)?;
            // Projected search from the Cauchy point: the longest t ∈ {1, ½, …} whose
            // step the model prefers to the Cauchy step.
            let m_cauchy = model(&cauchy);
            let mut t = 1.0;
            for _ in 0..12 {
                let mut s = cauchy.clone();
                for (fi, &i) in free.iter().enumerate() {
                    s[i] = (at_cauchy[i] + t * pf[fi]).clamp(0.0, 1.0) - x[i];
                }
                if model(&s) <= m_cauchy {
                    return Ok((s, factor));
                }
                t *= 0.5;
            }
            Ok((cauchy, factor))
        }
    }
}

/// Evaluates the step `step` from `eval` (with up to [`CORRECTIONS`] second-order
/// corrections on `factor`), returning the accepted evaluation with its gain ratio
/// (`None` when accepted at round-off), and the number of statics solves used.
fn try_step(
    problem: &Problem,
    eval: &Evaluation,
    step: &[f64],
    factor: &Factor<'_>,
    h: &HessianOperator,
    nu: f64,
    residual: f64,
) -> (Option<(Evaluation, Option<f64>)>, usize) {
    let l = problem.arm().element_length();
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let predicted = -(dot(g, step) + 0.5 * (h.quadratic(step) + nu * dot(step, step)));
    if predicted <= 0.0 {
        return (None, 0);
    }
    let roundoff = 1e-14 * eval.cost.total.abs().max(f64::MIN_POSITIVE);
    let mut cand: Vec<f64> = x.iter().zip(step).map(|(a, d)| (a + d).clamp(0.0, 1.0)).collect();
    let mut used = 0;
    // The trial, then second-order corrections: Newton steps from the trial on the same
    // factorisation, which pull the iterate back onto the stiff task manifold (the tip on
    // its target) that a large weight like μ_tip makes the quadratic model miss.
    for correction in 0..=CORRECTIONS {
        let Ok(c) = Activations::from_element_major(problem.muscles(), cand) else {
            break;
        };
        used += 1;
        let Ok(te) = problem.evaluate_near(&c, Some(eval)) else {
            break;
        };
        let actual = eval.cost.total - te.cost.total;
        if predicted > roundoff {
            let rho = actual / predicted;
            if rho > ACCEPT {
                return (Some((te, (correction == 0).then_some(rho))), used);
            }
        } else {
            // The model's fall is below round-off: accept a step that does not raise J
            // and lowers the KKT residual.
            let better = actual >= -roundoff
                && kkt_residual(te.activations.as_slice(), &te.gradient, l) < residual;
            return (better.then_some((te, None)), used);
        }
        if correction == CORRECTIONS {
            break; // no trial left to take a further correction
        }
        let xt = te.activations.as_slice();
        let Ok(corr) = factor.solve(&te.gradient) else {
            break;
        };
        let mut next = xt.to_vec();
        for (fi, &i) in factor.free.iter().enumerate() {
            next[i] = (xt[i] + corr[fi]).clamp(0.0, 1.0);
        }
        cand = next;
    }
    (None, used)
}

/// The generalised Cauchy step `Π(x − τ g/ℓ) − x` of the damped model `model`: `τ`
/// starts at the minimiser along `−g` and is halved (or doubled) until the Moré–Toraldo
/// sufficient decrease `model(s) ≤ 0.01 gᵀs` just holds.
fn cauchy_step(
    h: &HessianOperator,
    x: &[f64],
    g: &[f64],
    l: f64,
    nu: f64,
    model: &dyn Fn(&[f64]) -> f64,
) -> Vec<f64> {
    let d: Vec<f64> = g.iter().map(|gi| -gi / l).collect();
    let curvature = h.quadratic(&d) + nu * dot(&d, &d);
    let slope = dot(g, &d);
    let mut tau = if curvature > 0.0 { -slope / curvature } else { 1.0 };
    let path = |tau: f64| -> Vec<f64> {
        x.iter().zip(&d).map(|(a, di)| (a + tau * di).clamp(0.0, 1.0) - a).collect()
    };
    let ok = |s: &[f64]| model(s) <= 0.01 * dot(g, s);
    let mut s = path(tau);
    if ok(&s) {
        for _ in 0..20 {
            let longer = path(2.0 * tau);
            if !ok(&longer) || longer == s {
                break;
            }
            tau *= 2.0;
            s = longer;
        }
    } else {
        for _ in 0..80 {
            tau *= 0.5;
            s = path(tau);
            if ok(&s) {
                break;
            }
        }
    }
    s
}

fn finish(
    eval: Evaluation,
    iterations: usize,
    evaluations: usize,
    residual: f64,
    tol: f64,
) -> Solution {
    Solution::from_evaluation(eval, Method::ProjectedNewton, iterations, evaluations, residual, tol)
}

/// `(H_FF + ν I)⁻¹` on the free variables by preconditioned conjugate gradients. The
/// preconditioner `(ℓ + ν) I + G_Fᵀ G_F` (Woodbury, one `K × K` Cholesky) takes out the
/// task's stiff directions (μ_tip = 1e5 puts eigenvalues ~1e6 ℓ next to ~ℓ), so the
/// preconditioned spectrum is clustered near 1 and CG needs few iterations.
struct Factor<'a> {
    op: &'a HessianOperator,
    scratch: &'a RefCell<Scratch>,
    free: Vec<usize>,
    nu: f64,
    /// The relative residual at which CG stops.
    tolerance: f64,
    /// `G_F` with its Gram matrix, and the Cholesky factor of `(ℓ + ν) I + G_F G_Fᵀ`.
    gram: Rc<Gram>,
    schur: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>,
}

/// CG met the direction `p` with `pᵀ(H_FF + νI)p ≤ 0`.
#[derive(Clone, Copy, Debug)]
struct Indefinite {
    /// `pᵀ(H_FF + νI)p / pᵀp` (≤ 0; NaN when the arithmetic broke down).
    curvature: f64,
}

/// The tightest relative residual at which CG stops (near the optimum).
const CG_TOLERANCE: f64 = 1e-6;
/// The loosest (far from it).
const CG_LOOSEST: f64 = 1e-2;

/// Work vectors of the CG solves, reused by every solve of one [`minimise`] (sized on
/// each use).
#[derive(Default)]
struct Scratch {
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
    fn new(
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

    /// `p_F = −(H_FF + ν I)⁻¹ g_F`; an error when CG meets non-positive curvature (the
    /// damped free block is not positive definite).
    fn solve(&self, g: &[f64]) -> Result<Vec<f64>, Indefinite> {
        self.solve_from(g, None)
    }

    /// [`Self::solve`] with CG started from `guess` (indexed by variable, like `g`) where
    /// that is closer than zero.
    fn solve_from(&self, g: &[f64], guess: Option<&[f64]>) -> Result<Vec<f64>, Indefinite> {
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
