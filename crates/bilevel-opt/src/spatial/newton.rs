//! Projected Newton for a 3D task, the default method.
//!
//! Each iteration: the binding variables (at a bound with the gradient pushing outward, and
//! every variable of a group held at 0) stay; the others take the Newton step of the
//! damped model `gᵀs + ½ sᵀ(H + νI)s` ([`SpatialHessian`]), solved by conjugate gradients
//! preconditioned with `(ℓ + ν) I + G_Fᵀ G_F` (Woodbury on the task's stiff rows); the
//! variables the step carries out of their bounds are fixed there and the rest re-solved
//! (up to [`FIXING_ROUNDS`] times). A step is accepted when `J` falls by at least 1e-4 of
//! the model's fall, after up to [`CORRECTIONS`] second-order corrections (Newton steps
//! from the trial on the same free set); `ν` follows Nielsen's gain-ratio rule (falling
//! by up to 10× per step), and
//! rises past any negative curvature CG meets. The task's relaxations
//! ([`SpatialTask::relaxations`], e.g. the reach's weights at 1e-3, 1e-2, 1e-1 of their
//! value) are solved first, each to the task's relaxation tolerance and warm-starting the
//! next (continuation). A raised [`OptimizerOptions::cancel`] stops the iterations and
//! returns [`SpatialOptimizeError::Cancelled`].

use super::hessian::SpatialHessian;
use super::optimizer::{SpatialOptimizeError, SpatialSolution, solution, spatial_kkt_residual};
use super::problem::{SpatialEvaluation, SpatialProblem};
use super::task::SpatialTask;
use crate::hessian::dot as fast_dot;
use crate::optimizer::{Method, OptimizerOptions};
use muscle_energy::Activations;
use nalgebra::{DMatrix, DVector};

/// Largest damping relative to `ℓ` before the method declares it cannot make progress.
const MAX_DAMPING: f64 = 1e16;
/// Gain ratio below which a step is rejected.
const ACCEPT: f64 = 1e-4;
/// The largest fall of `ν` after an accepted step (Nielsen's rule has 1/3): the model is
/// good here, and after a rejection 1/3 took ~10 iterations to undo a raised `ν` at the
/// full `μ_tip` (COOMM's target at N = 100: 39 → 31 iterations).
const DAMPING_FALL: f64 = 0.1;
/// Second-order corrections tried on a rejected trial.
const CORRECTIONS: usize = 2;
/// Re-solves after fixing the variables a step carries out of bounds.
const FIXING_ROUNDS: usize = 8;
/// CG's relative residual: tightest (near the optimum) and loosest.
const CG_TIGHTEST: f64 = 1e-6;
const CG_LOOSEST: f64 = 1e-2;

pub(super) fn run<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<SpatialSolution, SpatialOptimizeError> {
    let (mut iterations, mut evaluations) = (0, 1);
    let mut reached: Option<SpatialEvaluation> = None;
    let stage_tolerance = problem.task().relaxation_tolerance();
    for task in problem.task().relaxations() {
        let relaxed = problem.with_task(task);
        let eval = match reached.take() {
            Some(e) => relaxed.reevaluate(e),
            None => match relaxed.evaluate(start) {
                Ok(e) => e,
                Err(_) => break,
            },
        };
        let tol = options.tolerance.max(stage_tolerance);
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
        return Err(SpatialOptimizeError::Cancelled);
    }
    iterations += stage.iterations;
    evaluations += stage.evaluations;
    Ok(solution(
        problem,
        stage.eval,
        Method::ProjectedNewton,
        iterations,
        evaluations,
        options.tolerance,
    ))
}

struct Stage {
    eval: SpatialEvaluation,
    iterations: usize,
    evaluations: usize,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Newton iterations from `eval` until the KKT residual is at most `tol`,
/// `options.max_iterations` are spent or `options.cancel` is raised.
fn minimise<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    mut eval: SpatialEvaluation,
    tol: f64,
    options: &OptimizerOptions,
) -> Stage {
    let budget = options.max_iterations;
    let l = problem.element_length();
    let upper = problem.upper_bounds();
    let kkt = |e: &SpatialEvaluation| {
        spatial_kkt_residual(e.activations.as_slice(), &e.gradient, &upper, l)
    };
    let (mut iterations, mut evaluations) = (0, 0);
    let mut nu = 1e-6 * l;
    let mut growth = 2.0;
    let mut residual = kkt(&eval);
    'outer: while residual > tol && iterations < budget && !options.cancelled() {
        let h = problem.hessian(&eval);
        let forcing = residual.powf(1.5).clamp(CG_TIGHTEST, CG_LOOSEST);
        loop {
            if nu > MAX_DAMPING * l {
                break 'outer;
            }
            match active_set_step(&h, &eval, &upper, nu, forcing) {
                Ok((step, factor)) => {
                    let (result, used) =
                        try_step(problem, &eval, &step, &factor, &h, nu, residual, &kkt);
                    evaluations += used;
                    if let Some((next, rho)) = result {
                        if let Some(rho) = rho {
                            nu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(DAMPING_FALL);
                            growth = 2.0;
                        }
                        eval = next;
                        iterations += 1;
                        residual = kkt(&eval);
                        continue 'outer;
                    }
                    nu = (nu * growth).max(1e-9 * l);
                    growth *= 2.0;
                }
                Err(Indefinite { curvature }) => {
                    let shift = if curvature.is_nan() { 0.0 } else { -2.0 * curvature };
                    nu = (4.0 * nu).max(1e-2 * l).max(nu + shift);
                }
            }
        }
    }
    Stage { eval, iterations, evaluations }
}

/// The active-set Newton step of the damped model at `eval`, with the free block's solver.
fn active_set_step<'h>(
    h: &'h SpatialHessian,
    eval: &SpatialEvaluation,
    upper: &[f64],
    nu: f64,
    forcing: f64,
) -> Result<(Vec<f64>, Factor<'h>), Indefinite> {
    let x = eval.activations.as_slice();
    let g = &eval.gradient;
    let n = x.len();
    let binding = |i: usize| {
        upper[i] == 0.0 || (x[i] <= 0.0 && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0)
    };
    let mut free: Vec<usize> = (0..n).filter(|&i| !binding(i)).collect();
    let mut base = vec![0.0; n];
    for round in 1..=FIXING_ROUNDS {
        let factor = Factor::new(h, &free, upper, nu, forcing);
        let mut rhs = if round == 1 { vec![0.0; n] } else { h.apply(&base) };
        for i in 0..n {
            rhs[i] += g[i];
        }
        let pf = factor.solve(&rhs)?;
        let leaves = |(fi, &i): (usize, &usize)| !(0.0..=upper[i]).contains(&(x[i] + pf[fi]));
        if round == FIXING_ROUNDS || !free.iter().enumerate().any(leaves) {
            let mut step = base;
            for (fi, &i) in free.iter().enumerate() {
                step[i] = (x[i] + pf[fi]).clamp(0.0, upper[i]) - x[i];
            }
            return Ok((step, factor));
        }
        let mut still = Vec::with_capacity(free.len());
        for (fi, &i) in free.iter().enumerate() {
            let y = x[i] + pf[fi];
            if y < 0.0 {
                base[i] = -x[i];
            } else if y > upper[i] {
                base[i] = upper[i] - x[i];
            } else {
                still.push(i);
            }
        }
        free = still;
    }
    unreachable!("the last fixing round returns")
}

/// Evaluates `step` from `eval` (then up to [`CORRECTIONS`] corrections); the accepted
/// evaluation with its gain ratio (`None` if accepted at round-off) and the statics solves
/// used.
#[allow(clippy::too_many_arguments)]
fn try_step<T: SpatialTask>(
    problem: &SpatialProblem<T>,
    eval: &SpatialEvaluation,
    step: &[f64],
    factor: &Factor<'_>,
    h: &SpatialHessian,
    nu: f64,
    residual: f64,
    kkt: &dyn Fn(&SpatialEvaluation) -> f64,
) -> (Option<(SpatialEvaluation, Option<f64>)>, usize) {
    let upper = &factor.upper;
    let predicted = -(dot(&eval.gradient, step) + 0.5 * (h.quadratic(step) + nu * dot(step, step)));
    if predicted <= 0.0 {
        return (None, 0);
    }
    let roundoff = 1e-14 * eval.cost.total.abs().max(f64::MIN_POSITIVE);
    let x = eval.activations.as_slice();
    let mut cand: Vec<f64> =
        x.iter().zip(step).zip(upper).map(|((a, d), u)| (a + d).clamp(0.0, *u)).collect();
    let mut used = 0;
    for correction in 0..=CORRECTIONS {
        let Ok(c) = Activations::from_element_major(problem.groups(), cand) else { break };
        used += 1;
        let Ok(trial) = problem.evaluate(&c) else { break };
        let actual = eval.cost.total - trial.cost.total;
        if predicted > roundoff {
            let rho = actual / predicted;
            if rho > ACCEPT {
                return (Some((trial, (correction == 0).then_some(rho))), used);
            }
        } else {
            let better = actual >= -roundoff && kkt(&trial) < residual;
            return (better.then_some((trial, None)), used);
        }
        let Ok(corr) = factor.solve(&trial.gradient) else { break };
        let xt = trial.activations.as_slice();
        let mut next = xt.to_vec();
        for (fi, &i) in factor.free.iter().enumerate() {
            next[i] = (xt[i] + corr[fi]).clamp(0.0, upper[i]);
        }
        cand = next;
    }
    (None, used)
}

/// CG met a direction of non-positive curvature: `pᵀ(H_FF + νI)p / pᵀp` (NaN when the
/// arithmetic broke down).
#[derive(Clone, Copy, Debug)]
struct Indefinite {
    curvature: f64,
}

/// `(H_FF + ν I)⁻¹` on the free variables by preconditioned CG.
struct Factor<'a> {
    op: &'a SpatialHessian,
    free: Vec<usize>,
    /// The bounds `[0, u_i]` of every variable.
    upper: Vec<f64>,
    nu: f64,
    tolerance: f64,
    /// `G_F` (row-major, K × n_F) and the Cholesky factor of `(ℓ + ν) I + G_F G_Fᵀ`.
    rows: Vec<f64>,
    /// Per row, the length of its non-zero prefix in `G_F` (a node's row reaches only the
    /// elements before it).
    support: Vec<usize>,
    schur: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>,
}

impl<'a> Factor<'a> {
    fn new(op: &'a SpatialHessian, free: &[usize], upper: &[f64], nu: f64, tolerance: f64) -> Self {
        let (k, rows) = op.rows();
        let n = op.dimension();
        let nf = free.len();
        let mut g = Vec::with_capacity(k * nf);
        for r in 0..k {
            g.extend(free.iter().map(|&i| rows[r * n + i]));
        }
        let support: Vec<usize> = (0..k)
            .map(|r| g[r * nf..(r + 1) * nf].iter().rposition(|x| *x != 0.0).map_or(0, |p| p + 1))
            .collect();
        // The symmetric `(ℓ + ν) I + G_F G_Fᵀ`, each product over the shorter prefix.
        let c = op.element_length() + nu;
        let mut s = DMatrix::zeros(k, k);
        for a in 0..k {
            for b in a..k {
                let m = support[a].min(support[b]);
                let v = fast_dot(&g[a * nf..a * nf + m], &g[b * nf..b * nf + m]);
                s[(a, b)] = v;
                s[(b, a)] = v;
            }
            s[(a, a)] += c;
        }
        let schur = if k > 0 { s.cholesky() } else { None };
        Self {
            op,
            free: free.to_vec(),
            upper: upper.to_vec(),
            nu,
            tolerance,
            rows: g,
            support,
            schur,
        }
    }

    fn precondition(&self, r: &[f64]) -> Vec<f64> {
        let c = self.op.element_length() + self.nu;
        let nf = self.free.len();
        let mut out: Vec<f64> = r.iter().map(|x| x / c).collect();
        let Some(schur) = &self.schur else { return out };
        let k = self.op.rows().0;
        let mut small = DVector::from_fn(k, |a, _| {
            let m = self.support[a];
            fast_dot(&self.rows[a * nf..a * nf + m], &r[..m])
        });
        schur.solve_mut(&mut small);
        for (a, y) in small.iter().enumerate() {
            let row = &self.rows[a * nf..a * nf + self.support[a]];
            out.iter_mut().zip(row).for_each(|(o, g)| *o -= g * y / c);
        }
        out
    }

    fn apply(&self, p: &[f64], full: &mut [f64], image: &mut [f64]) -> Vec<f64> {
        full.fill(0.0);
        for (f, &i) in self.free.iter().enumerate() {
            full[i] = p[f];
        }
        self.op.apply_into(full, image);
        self.free.iter().enumerate().map(|(f, &i)| image[i] + self.nu * p[f]).collect()
    }

    /// `p_F = −(H_FF + ν I)⁻¹ g_F`.
    fn solve(&self, g: &[f64]) -> Result<Vec<f64>, Indefinite> {
        let nf = self.free.len();
        let b: Vec<f64> = self.free.iter().map(|&i| -g[i]).collect();
        let b_norm = dot(&b, &b).sqrt();
        let mut x = vec![0.0; nf];
        if b_norm == 0.0 {
            return Ok(x);
        }
        let n = self.op.dimension();
        let (mut full, mut image) = (vec![0.0; n], vec![0.0; n]);
        let mut r = b;
        let mut z = self.precondition(&r);
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        for _ in 0..(nf + 20).min(500) {
            let ap = self.apply(&p, &mut full, &mut image);
            let pap = dot(&p, &ap);
            if pap.is_nan() || pap <= 0.0 {
                return Err(Indefinite { curvature: pap / dot(&p, &p) });
            }
            let step = rz / pap;
            for f in 0..nf {
                x[f] += step * p[f];
                r[f] -= step * ap[f];
            }
            if dot(&r, &r).sqrt() <= self.tolerance * b_norm {
                break;
            }
            z = self.precondition(&r);
            let rz_new = dot(&r, &z);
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
