//! Projected Newton with an active set and Levenberg–Marquardt damping (the default).
//!
//! At `α` the model is `m(p) = gᵀp + ½ pᵀ H p` with the Hessian `H = ∇²J` of
//! [`Problem::hessian`]. Variables at a bound whose gradient pushes outward, or within `ε`
//! of it (`ε` = the KKT residual, capped — Bertsekas' ε-active set), take a diagonally
//! scaled gradient step; the free ones solve `(H_FF + ν I) p_F = −g_F` by a dense faer
//! Cholesky (a failed factorisation — `H_FF + ν I` indefinite — raises `ν`). The step is
//! projected onto `[0, 1]`; it is accepted when `J` falls by at least 1e-4 of the model's
//! predicted fall, and `ν` follows Nielsen's gain-ratio rule. A trial whose statics fail
//! is rejected like any other bad step.

use super::{Method, OptimizeError, OptimizerOptions, Report, Solution, kkt_residual};
use crate::problem::{Evaluation, Problem};
use faer::Mat;
use faer::linalg::solvers::Solve;
use muscle_energy::Activations;

/// Largest damping relative to `ℓ` before the method declares it cannot make progress.
const MAX_DAMPING: f64 = 1e16;
/// Gain ratio below which a step is rejected.
const ACCEPT: f64 = 1e-4;
/// Second-order corrections tried on a rejected trial before raising the damping.
const CORRECTIONS: usize = 2;
/// Continuation on the task weight: each stage starts from the previous one's optimum,
/// so the stiff final problem (μ_tip = 1e5 puts the tip within µm of the target) starts
/// inside Newton's fast basin, and its multiplier `μ (r_N − r*)` is already settled.
const CONTINUATION: [f64; 5] = [1e-4, 1e-3, 1e-2, 1e-1, 1.0];
/// KKT tolerance of the intermediate stages.
const STAGE_TOLERANCE: f64 = 1e-6;

pub(super) fn run(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<Solution, OptimizeError> {
    let l = problem.arm().element_length();
    let mut evaluations = 0;
    let mut iterations = 0;
    let mut current = start.clone();
    let mut last = None;
    for (k, &weight) in CONTINUATION.iter().enumerate() {
        let final_stage = k + 1 == CONTINUATION.len();
        let tol = if final_stage {
            options.tolerance
        } else {
            options.tolerance.max(STAGE_TOLERANCE)
        };
        let budget = options.max_iterations.saturating_sub(iterations);
        let eval = match problem.weighted_evaluate(&current, weight) {
            Ok(e) => e,
            Err(e) if k == 0 => return Err(e.into()),
            Err(_) => break,
        };
        evaluations += 1;
        let stage = minimise(problem, eval, tol, budget);
        iterations += stage.iterations;
        evaluations += stage.evaluations;
        current = stage.eval.activations.clone();
        last = Some(stage.eval);
    }
    let eval = match last {
        Some(e) if e.task_weight == 1.0 => e,
        _ => problem.evaluate(&current)?,
    };
    let residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    Ok(finish(
        eval,
        iterations,
        evaluations,
        residual,
        options.tolerance,
    ))
}

struct Stage {
    eval: Evaluation,
    iterations: usize,
    evaluations: usize,
}

/// Newton iterations on `J` with the task weight of `eval`, from `eval`, until the KKT
/// residual is at most `tol` or `budget` iterations are spent.
fn minimise(problem: &Problem, mut eval: Evaluation, tol: f64, budget: usize) -> Stage {
    let l = problem.arm().element_length();
    let mut evaluations = 0;
    let mut iterations = 0;
    let mut nu = 1e-6 * l;
    let mut growth = 2.0;
    let mut residual = kkt_residual(eval.activations.as_slice(), &eval.gradient, l);
    'outer: while residual > tol && iterations < budget {
        let h = problem.hessian(&eval);
        loop {
            if nu > MAX_DAMPING * l {
                break 'outer;
            }
            let mut indefinite = false;
            for kind in [StepKind::ActiveSet, StepKind::Cauchy] {
                let Some((step, factor)) = propose(kind, &h, &eval, l, nu) else {
                    indefinite = true;
                    continue;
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
            if indefinite {
                // Shift by a geometric sequence from 1e-2 ℓ (the activation cost's own
                // curvature is ℓ).
                nu = (4.0 * nu).max(1e-2 * l);
            } else {
                nu = (nu * growth).max(1e-9 * l);
                growth *= 2.0;
            }
        }
    }
    Stage {
        eval,
        iterations,
        evaluations,
    }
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
/// factorisation of its free block; `None` if that block is indefinite.
fn propose(
    kind: StepKind,
    h: &Mat<f64>,
    eval: &Evaluation,
    l: f64,
    nu: f64,
) -> Option<(Vec<f64>, Factor)> {
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let n = x.len();
    match kind {
        StepKind::ActiveSet => {
            let mut base = vec![0.0; n];
            let mut free = Vec::with_capacity(n);
            for i in 0..n {
                let z = x[i] - g[i] / l;
                if z <= 0.0 {
                    base[i] = -x[i];
                } else if z >= 1.0 {
                    base[i] = 1.0 - x[i];
                } else {
                    free.push(i);
                }
            }
            let factor = Factor::new(h, &free, nu)?;
            let mut rhs = hessian_times(h, &base);
            for i in 0..n {
                rhs[i] += g[i];
            }
            let pf = factor.solve(&rhs);
            let mut step = base;
            for (fi, &i) in free.iter().enumerate() {
                step[i] = (x[i] + pf[fi]).clamp(0.0, 1.0) - x[i];
            }
            Some((step, factor))
        }
        StepKind::Cauchy => {
            let model = |s: &[f64]| dot(g, s) + 0.5 * (quadratic(h, s) + nu * dot(s, s));
            let cauchy = cauchy_step(h, x, g, l, nu, &model);
            let at_cauchy: Vec<f64> = x.iter().zip(&cauchy).map(|(a, d)| a + d).collect();
            let free: Vec<usize> = (0..n)
                .filter(|&i| at_cauchy[i] > 0.0 && at_cauchy[i] < 1.0)
                .collect();
            let factor = Factor::new(h, &free, nu)?;
            let mut model_gradient = hessian_times(h, &cauchy);
            for i in 0..n {
                model_gradient[i] += g[i] + nu * cauchy[i];
            }
            let pf = factor.solve(&model_gradient);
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
                    return Some((s, factor));
                }
                t *= 0.5;
            }
            Some((cauchy, factor))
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
    factor: &Factor,
    h: &Mat<f64>,
    nu: f64,
    residual: f64,
) -> (Option<(Evaluation, Option<f64>)>, usize) {
    let l = problem.arm().element_length();
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let predicted = -(dot(g, step) + 0.5 * (quadratic(h, step) + nu * dot(step, step)));
    if predicted <= 0.0 {
        return (None, 0);
    }
    let roundoff = 1e-14 * eval.cost.total.abs().max(f64::MIN_POSITIVE);
    let mut cand: Vec<f64> = x
        .iter()
        .zip(step)
        .map(|(a, d)| (a + d).clamp(0.0, 1.0))
        .collect();
    let mut used = 0;
    // The trial, then second-order corrections: Newton steps from the trial on the same
    // factorisation, which pull the iterate back onto the stiff task manifold (the tip on
    // its target) that a large weight like μ_tip makes the quadratic model miss.
    for correction in 0..=CORRECTIONS {
        let Ok(c) = Activations::from_element_major(problem.muscles(), cand) else {
            break;
        };
        used += 1;
        let Ok(te) = problem.weighted_evaluate(&c, eval.task_weight) else {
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
        let xt = te.activations.as_slice();
        let corr = factor.solve(&te.gradient);
        let mut next = xt.to_vec();
        for (fi, &i) in factor.free.iter().enumerate() {
            next[i] = (xt[i] + corr[fi]).clamp(0.0, 1.0);
        }
        cand = next;
    }
    (None, used)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The generalised Cauchy step `Π(x − τ g/ℓ) − x` of the damped model `model`: `τ`
/// starts at the minimiser along `−g` and is halved (or doubled) until the Moré–Toraldo
/// sufficient decrease `model(s) ≤ 0.01 gᵀs` just holds.
fn cauchy_step(
    h: &Mat<f64>,
    x: &[f64],
    g: &[f64],
    l: f64,
    nu: f64,
    model: &dyn Fn(&[f64]) -> f64,
) -> Vec<f64> {
    let d: Vec<f64> = g.iter().map(|gi| -gi / l).collect();
    let curvature = quadratic(h, &d) + nu * dot(&d, &d);
    let slope = dot(g, &d);
    let mut tau = if curvature > 0.0 {
        -slope / curvature
    } else {
        1.0
    };
    let path = |tau: f64| -> Vec<f64> {
        x.iter()
            .zip(&d)
            .map(|(a, di)| (a + tau * di).clamp(0.0, 1.0) - a)
            .collect()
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

/// `H p`.
fn hessian_times(h: &Mat<f64>, p: &[f64]) -> Vec<f64> {
    let n = p.len();
    let mut out = vec![0.0; n];
    for (j, &pj) in p.iter().enumerate() {
        if pj == 0.0 {
            continue;
        }
        let col = h.col(j);
        for i in 0..n {
            out[i] += col[i] * pj;
        }
    }
    out
}

/// `pᵀ H p`.
fn quadratic(h: &Mat<f64>, p: &[f64]) -> f64 {
    let n = p.len();
    let mut s = 0.0;
    for j in 0..n {
        if p[j] == 0.0 {
            continue;
        }
        let col = h.col(j);
        let mut c = 0.0;
        for i in 0..n {
            c += col[i] * p[i];
        }
        s += c * p[j];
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
    Solution {
        report: Report {
            method: Method::ProjectedNewton,
            iterations,
            evaluations,
            converged: residual <= tol,
            kkt_residual: residual,
            seconds: 0.0,
            starts: 1,
        },
        activations: eval.activations,
        cost: eval.cost,
        gradient: eval.gradient,
        equilibrium: eval.equilibrium,
    }
}

/// The Cholesky factor of `H_FF + ν I` on the free variables.
struct Factor {
    free: Vec<usize>,
    llt: Option<faer::linalg::solvers::Llt<f64>>,
}

impl Factor {
    /// `None` if `H_FF + ν I` is not positive definite.
    fn new(h: &Mat<f64>, free: &[usize], nu: f64) -> Option<Self> {
        let nf = free.len();
        if nf == 0 {
            return Some(Self {
                free: Vec::new(),
                llt: None,
            });
        }
        let hf = Mat::<f64>::from_fn(nf, nf, |a, b| {
            h[(free[a], free[b])] + if a == b { nu } else { 0.0 }
        });
        let llt = hf.llt(faer::Side::Lower).ok()?;
        Some(Self {
            free: free.to_vec(),
            llt: Some(llt),
        })
    }

    /// `p_F = −(H_FF + ν I)⁻¹ g_F` (zeros if a value is not finite).
    fn solve(&self, g: &[f64]) -> Vec<f64> {
        let Some(llt) = &self.llt else {
            return Vec::new();
        };
        let rhs = Mat::<f64>::from_fn(self.free.len(), 1, |f, _| -g[self.free[f]]);
        let sol = llt.solve(&rhs);
        let out: Vec<f64> = (0..self.free.len()).map(|f| sol[(f, 0)]).collect();
        if out.iter().all(|v| v.is_finite()) {
            out
        } else {
            vec![0.0; out.len()]
        }
    }
}
