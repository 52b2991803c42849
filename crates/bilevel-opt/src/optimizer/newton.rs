//! Projected Newton with an active set and Levenberg–Marquardt damping (the default).
//!
//! The model at `α` is `m(s) = gᵀs + ½ sᵀ(H + νI)s`, `H = ∇²J` in one of two forms
//! ([`Curvature`], chosen by the task's number of curvature rows `K`). Each iteration tries
//! two steps, in order:
//!
//! 1. the active-set Newton step (Bertsekas' projected Newton): the binding variables — at
//!    a bound, with the gradient pushing outward — stay there; the others take the Newton
//!    step on the model; those it carries out of `[0, 1]` are fixed at the bound they cross
//!    and the rest re-solved, up to [`FIXING_ROUNDS`] times — many bounds change at once;
//! 2. if that is rejected, the generalised Cauchy point along `Π(α − τ ∇_L J)` (Moré–Toraldo
//!    sufficient decrease), then Newton on the variables it leaves free, searched along the
//!    projection — always a descent step for the model, so the method cannot stall.
//!
//! Free blocks `H_FF + νI` are solved, for few rows (a reach), by conjugate gradients on
//! [`crate::HessianOperator`] ([`super::pcg`]) to the relative residual
//! `η = clamp(r^{3/2}, 1e-6, 1e-2)` at KKT residual `r` (an inexact Newton step whose
//! forcing term falls with the residual), preconditioned with `(ℓ + ν)I + G_Fᵀ G_F`
//! (Woodbury); for many (a grasp), exactly by a Riccati sweep along the arm
//! ([`super::riccati`], O(N M³) whatever `K`, on the task's exact pose-space Hessian). A
//! direction of non-positive curvature means "indefinite" and raises `ν` past the
//! curvature found. A step is accepted when `J` falls by at least 1e-4 of the model's
//! predicted fall — if the trial itself does not, up to two second-order corrections
//! (Newton steps from the trial on the same free block) are tried first — and `ν` follows
//! Nielsen's gain-ratio rule.
//! Trials re-solve the statics only where the activations changed
//! ([`Problem::evaluate_near`]). A trial whose statics fail is rejected like any other. The
//! task's [`crate::Task::relaxations`] are solved first (continuation), each to the KKT
//! residual of its [`crate::Task::relaxation_tolerance`], each stage with the full
//! iteration budget, starting (for a grasp) from 3× the damping the last one ended with
//! ([`CARRIED_DAMPING`]); from a start near the optimum ([`Origin`]) only the last of
//! them, as the easier ones would first pull the activations away from the start and then
//! back (from a prolonged coarse-mesh optimum with a larger first damping,
//! [`PROLONGED_DAMPING`]).

use super::pcg;
use super::riccati::{self, Chain, Indefinite};
use super::{Method, OptimizeError, OptimizerOptions, Solution, kkt_residual};
use crate::hessian::{HessianOperator, dot};
use crate::problem::{Evaluation, Problem};
use muscle_energy::Activations;
use std::cell::{OnceCell, RefCell};
use std::rc::Rc;

/// The damping of the first stage, relative to `ℓ`.
const FIRST_DAMPING: f64 = 1e-6;
/// The damping, relative to `ℓ`, of the first stage from a coarse-mesh optimum prolonged
/// ([`Origin::Prolonged`], the reach's start in [`super::optimize`]). There, the last
/// relaxation's free block is indefinite by a few `ℓ`: from [`FIRST_DAMPING`], the first
/// iteration met negative curvature four times in a row (ν 1e-6 → 0.09 → 0.37 → 1.5 → 6 ℓ
/// on the target (0.12, 0.14)), each time after CG iterations wasted on the block. Tried on
/// the 23 reach targets, Hessian products (N = 100 equivalents, coarse included) against
/// statics solves: 1e-6 ℓ 3062 / 713, 0.3 ℓ 3017 / 712, ℓ 2902 / 714, 4 ℓ 2857 / 718,
/// 6 ℓ 2773 / 714, 10 ℓ 2714 / 720 (more solves, each ≈ 20 Hessian products); on
/// (0.12, 0.14) 212 → 150 products at 6 ℓ, the same 31 solves.
const PROLONGED_DAMPING: f64 = 6.0;

/// Where [`run`] starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Origin {
    /// Anywhere: every continuation stage is solved.
    Far,
    /// Near the optimum, e.g. a neighbouring target's optimum in a sweep.
    Near,
    /// Near the optimum, at the optimum on a coarser mesh prolonged: as `Near`, first
    /// damped by [`PROLONGED_DAMPING`].
    Prolonged,
}
/// Factor on the damping a stage ended with that the next stage starts from, where the
/// stage's free blocks are factorised exactly (Riccati, many curvature rows: the grasp);
/// with PCG (few rows: the reach) each stage restarts at [`FIRST_DAMPING`]. Restarting
/// had the grasp's first solves of each stage meet an indefinite block several times in a
/// row before `ν` grew back. Measured on the grasp's 12 placements: statics solves
/// 6260 → 5268, iterations 3992 → 3760, the same `J` to ten digits, KKT ≤ 1e-6 on all;
/// ×1 did about as well (5336 solves), ×10 left one placement at KKT 0.65. On the reach,
/// whose stages run on the coarse mesh, carrying (×1, ×3, ×10) changed neither the time
/// (within noise) nor the iterations (570 against 579 over 23 targets) measurably, and
/// moved the optima within KKT 1e-8 (up to 7e-10 in `α`), so the reach restarts.
const CARRIED_DAMPING: f64 = 3.0;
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
    origin: Origin,
) -> Result<Solution, OptimizeError> {
    let near = origin != Origin::Far;
    let l = problem.arm().element_length();
    let mut evaluations = 1;
    let mut iterations = 0;
    // Each stage starts where the last one stopped: the same activations, so the same
    // equilibrium and sensitivity; only the task's part of the evaluation is new.
    let mut reached: Option<Evaluation> = None;
    let mut nu = if origin == Origin::Prolonged { PROLONGED_DAMPING } else { FIRST_DAMPING } * l;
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
        let stage = minimise(&relaxed, eval, tol, options, nu);
        iterations += stage.iterations;
        evaluations += stage.evaluations;
        nu = stage.next_nu;
        reached = Some(stage.eval);
    }
    let eval = match reached {
        Some(e) => problem.reevaluate(e),
        None => problem.evaluate(start)?,
    };
    let stage = minimise(problem, eval, options.tolerance, options, nu);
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
    /// The damping `ν` the next stage starts with ([`CARRIED_DAMPING`]).
    next_nu: f64,
}

/// Newton iterations on the `J` of `problem` from `eval`, until the KKT residual is at
/// most `tol`, `options.max_iterations` are spent or `options.cancel` is raised.
fn minimise(
    problem: &Problem,
    mut eval: Evaluation,
    tol: f64,
    options: &OptimizerOptions,
    mut nu: f64,
) -> Stage {
    let budget = options.max_iterations;
    let l = problem.arm().element_length();
    let mut evaluations = 0;
    let mut iterations = 0;
    let mut growth = 2.0;
    let mut residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    let scratch = RefCell::new(pcg::Scratch::default());
    // Whether the last Hessian's free blocks were factorised exactly (Riccati), if any.
    let mut exact = None;
    'outer: while residual > tol && iterations < budget && !options.cancelled() {
        let h = Curvature::new(problem, &eval, &scratch, residual);
        exact = Some(matches!(h.form, Form::Chain(_)));
        loop {
            if nu > MAX_DAMPING * l {
                break 'outer;
            }
            // The most negative curvature `pᵀ(H_FF + νI)p / pᵀp` found, if any.
            let mut indefinite: Option<f64> = None;
            let factors = Factors::new(&h, nu);
            for kind in [StepKind::ActiveSet, StepKind::Cauchy] {
                let (step, factor) = match propose(kind, &factors, &eval) {
                    Ok(proposal) => proposal,
                    Err(Indefinite { curvature }) => {
                        // `min` keeps the number when the arithmetic broke down (NaN).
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
    let next_nu = match exact {
        // A stage that stopped at the damping limit hands on no damping.
        Some(true) if nu <= MAX_DAMPING * l => (CARRIED_DAMPING * nu).max(FIRST_DAMPING * l),
        Some(_) => FIRST_DAMPING * l,
        None => nu,
    };
    Stage { eval, iterations, evaluations, next_nu }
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

/// A proposed step `s`, with `m(s)` where the proposal has already evaluated it.
struct Step {
    s: Vec<f64>,
    model: Option<f64>,
}

/// The factorisations of the free blocks of one damped `H + νI`, each computed once: the
/// active-set step's rounds and the Cauchy step often ask for the same free set.
struct Factors<'c> {
    h: &'c Curvature<'c>,
    nu: f64,
    known: RefCell<Vec<(Vec<usize>, Result<Rc<FreeBlock<'c>>, Indefinite>)>>,
}

impl<'c> Factors<'c> {
    fn new(h: &'c Curvature<'c>, nu: f64) -> Self {
        Self { h, nu, known: RefCell::new(Vec::new()) }
    }

    /// [`Curvature::factor`] of `free` at this damping.
    fn get(&self, free: &[usize]) -> Result<Rc<FreeBlock<'c>>, Indefinite> {
        if let Some((_, known)) = self.known.borrow().iter().find(|(f, _)| f == free) {
            return known.clone();
        }
        let factor = self.h.factor(free, self.nu).map(Rc::new);
        self.known.borrow_mut().push((free.to_vec(), factor.clone()));
        factor
    }
}

/// A step of kind `kind` for the damped model `gᵀs + ½ sᵀ(H + νI)s` at `eval`, with the
/// factorisation of its free block; an error if that block is indefinite.
fn propose<'c>(
    kind: StepKind,
    factors: &Factors<'c>,
    eval: &Evaluation,
) -> Result<(Step, Rc<FreeBlock<'c>>), Indefinite> {
    let (h, nu) = (factors.h, factors.nu);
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
                let factor = factors.get(&free)?;
                // The model's gradient at the fixed moves `base` (none in the first round).
                let mut rhs = if round == 1 { vec![0.0; n] } else { h.apply(&base) };
                for i in 0..n {
                    rhs[i] += g[i];
                }
                let pf = factor.solve(&rhs, guess.as_deref())?;
                let leaves = |(fi, &i): (usize, &usize)| !(0.0..=1.0).contains(&(x[i] + pf[fi]));
                if round == FIXING_ROUNDS || !free.iter().enumerate().any(leaves) {
                    let mut step = base;
                    for (fi, &i) in free.iter().enumerate() {
                        step[i] = (x[i] + pf[fi]).clamp(0.0, 1.0) - x[i];
                    }
                    return Ok((Step { s: step, model: None }, factor));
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
            let cauchy = cauchy_step(h, x, g, nu);
            let at_cauchy: Vec<f64> = x.iter().zip(&cauchy.s).map(|(a, d)| a + d).collect();
            let free: Vec<usize> =
                (0..n).filter(|&i| at_cauchy[i] > 0.0 && at_cauchy[i] < 1.0).collect();
            let factor = factors.get(&free)?;
            let mut model_gradient = cauchy.hs;
            for i in 0..n {
                model_gradient[i] += g[i] + nu * cauchy.s[i];
            }
            let pf = factor.solve(&model_gradient, None)?;
            // Projected search from the Cauchy point: the longest t ∈ {1, ½, …} whose
            // step the model prefers to the Cauchy step. A step equal to the Cauchy step
            // (every free variable clamped back) or to the last one rejected needs no model
            // value: it is known.
            let mut t = 1.0;
            let mut rejected: Option<Vec<f64>> = None;
            for _ in 0..12 {
                let mut s = cauchy.s.clone();
                for (fi, &i) in free.iter().enumerate() {
                    s[i] = (at_cauchy[i] + t * pf[fi]).clamp(0.0, 1.0) - x[i];
                }
                if rejected.as_ref() != Some(&s) {
                    let value =
                        if s == cauchy.s { cauchy.model } else { model(g, nu, &s, &h.apply(&s)) };
                    if value <= cauchy.model {
                        return Ok((Step { s, model: Some(value) }, factor));
                    }
                    rejected = Some(s);
                }
                t *= 0.5;
            }
            Ok((Step { s: cauchy.s, model: Some(cauchy.model) }, factor))
        }
    }
}

/// The damped model `m(s) = gᵀs + ½ (sᵀ hs + ν sᵀs)`, `hs = H s`.
fn model(g: &[f64], nu: f64, s: &[f64], hs: &[f64]) -> f64 {
    dot(g, s) + 0.5 * (dot(hs, s) + nu * dot(s, s))
}

/// Evaluates the step `step` from `eval` (with up to [`CORRECTIONS`] second-order
/// corrections on `factor`), returning the accepted evaluation with its gain ratio
/// (`None` when accepted at round-off), and the number of statics solves used.
fn try_step(
    problem: &Problem,
    eval: &Evaluation,
    step: &Step,
    factor: &FreeBlock<'_>,
    h: &Curvature<'_>,
    nu: f64,
    residual: f64,
) -> (Option<(Evaluation, Option<f64>)>, usize) {
    let l = problem.arm().element_length();
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let Step { s: step, model: known } = step;
    let predicted = -known.unwrap_or_else(|| model(g, nu, step, &h.apply(step)));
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
        let Ok(corr) = factor.solve(&te.gradient, None) else {
            break;
        };
        let mut next = xt.to_vec();
        for (fi, &i) in factor.free().iter().enumerate() {
            next[i] = (xt[i] + corr[fi]).clamp(0.0, 1.0);
        }
        cand = next;
    }
    (None, used)
}

/// A step `s` with `H s` and the damped model's value `m(s)`.
struct Evaluated {
    s: Vec<f64>,
    hs: Vec<f64>,
    model: f64,
}

/// The generalised Cauchy step `Π(x − τ g/ℓ) − x` of the damped model: `τ` starts at the
/// minimiser along `−g` and is halved (or doubled) until the Moré–Toraldo sufficient
/// decrease `m(s) ≤ 0.01 gᵀs` just holds.
fn cauchy_step(h: &Curvature<'_>, x: &[f64], g: &[f64], nu: f64) -> Evaluated {
    let (d, dhd) = h.steepest();
    let curvature = dhd + nu * dot(d, d);
    let slope = dot(g, d);
    let mut tau = if curvature > 0.0 { -slope / curvature } else { 1.0 };
    let path = |tau: f64| -> Vec<f64> {
        x.iter().zip(d).map(|(a, di)| (a + tau * di).clamp(0.0, 1.0) - a).collect()
    };
    let evaluated = |s: Vec<f64>| -> Evaluated {
        let hs = h.apply(&s);
        Evaluated { model: model(g, nu, &s, &hs), s, hs }
    };
    let ok = |e: &Evaluated| e.model <= 0.01 * dot(g, &e.s);
    let mut s = evaluated(path(tau));
    if ok(&s) {
        for _ in 0..20 {
            let longer = path(2.0 * tau);
            if longer == s.s {
                break;
            }
            let longer = evaluated(longer);
            if !ok(&longer) {
                break;
            }
            tau *= 2.0;
            s = longer;
        }
    } else {
        for _ in 0..80 {
            tau *= 0.5;
            s = evaluated(path(tau));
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

/// Task curvature rows above which the free blocks are factorised by the Riccati sweep
/// ([`riccati`], O(N M³) per factorisation whatever the rows); up to it, PCG with the rows'
/// Woodbury preconditioner ([`pcg`]: its `K × K` Gram and Cholesky cost O(K² N M + K³),
/// and it needs few iterations). Measured at N = 100: a reach (K = 2) is 1.2–1.7× faster
/// by PCG, a grasp (K = 122) 10–30× faster by Riccati.
const RICCATI_ROWS: usize = 16;

/// `∇²J` at one iterate, in the form whose free-block solves cost less for its task, and
/// its steepest-descent direction (the same for every damping tried at the iterate).
struct Curvature<'s> {
    form: Form<'s>,
    /// `d = −g/ℓ`.
    steepest: Vec<f64>,
    /// `dᵀ ∇²J d`, once asked for.
    steepest_curvature: OnceCell<f64>,
}

enum Form<'s> {
    /// The operator with the task's dense rows, for PCG (solved to the relative residual
    /// `forcing`), with its work vectors.
    Rows { op: HessianOperator, scratch: &'s RefCell<pcg::Scratch>, forcing: f64 },
    /// The Riccati chain (exact solves).
    Chain(Chain),
}

impl<'s> Curvature<'s> {
    /// `∇²J` of `problem` at `eval`, whose KKT residual is `residual`.
    fn new(
        problem: &Problem,
        eval: &Evaluation,
        scratch: &'s RefCell<pcg::Scratch>,
        residual: f64,
    ) -> Self {
        let l = problem.arm().element_length();
        let steepest = eval.gradient.iter().map(|gi| -gi / l).collect();
        let mut rows = Vec::new();
        problem.task().add_curvature(problem.arm(), &eval.equilibrium.poses, &mut rows);
        let form = if rows.len() > RICCATI_ROWS {
            Form::Chain(Chain::new(problem, eval))
        } else {
            scratch.borrow_mut().new_hessian();
            let forcing = residual.powf(1.5).clamp(pcg::CG_TOLERANCE, pcg::CG_LOOSEST);
            Form::Rows { op: problem.hessian_operator(eval), scratch, forcing }
        };
        Self { form, steepest, steepest_curvature: OnceCell::new() }
    }

    /// `∇²J v`.
    fn apply(&self, v: &[f64]) -> Vec<f64> {
        match &self.form {
            Form::Rows { op, .. } => op.apply(v),
            Form::Chain(chain) => chain.apply(v),
        }
    }

    /// The steepest-descent direction `d = −g/ℓ` and `dᵀ ∇²J d`.
    fn steepest(&self) -> (&[f64], f64) {
        let d = &self.steepest;
        (d, *self.steepest_curvature.get_or_init(|| dot(&self.apply(d), d)))
    }

    /// `H_FF + νI` on the free set `free` (ascending), ready to solve; an error if the
    /// factorisation finds it indefinite (PCG finds out only when solving).
    fn factor(&self, free: &[usize], nu: f64) -> Result<FreeBlock<'_>, Indefinite> {
        match &self.form {
            Form::Rows { op, scratch, forcing } => {
                Ok(FreeBlock::Pcg(pcg::Factor::new(op, scratch, free, nu, *forcing)))
            }
            Form::Chain(chain) => riccati::Factor::new(chain, free, nu).map(FreeBlock::Riccati),
        }
    }
}

/// A free block `H_FF + νI` of [`Curvature::factor`].
enum FreeBlock<'a> {
    Pcg(pcg::Factor<'a>),
    Riccati(riccati::Factor<'a>),
}

impl FreeBlock<'_> {
    /// The free variables, ascending.
    fn free(&self) -> &[usize] {
        match self {
            FreeBlock::Pcg(f) => &f.free,
            FreeBlock::Riccati(f) => &f.free,
        }
    }

    /// `p_F = −(H_FF + νI)⁻¹ g_F` (indexed like [`Self::free`]), PCG started from `guess`
    /// (indexed by variable, like `g`) where that is closer than zero; an error when PCG
    /// meets non-positive curvature.
    fn solve(&self, g: &[f64], guess: Option<&[f64]>) -> Result<Vec<f64>, Indefinite> {
        match self {
            FreeBlock::Pcg(f) => f.solve_from(g, guess),
            FreeBlock::Riccati(f) => Ok(f.solve(g)),
        }
    }
}
