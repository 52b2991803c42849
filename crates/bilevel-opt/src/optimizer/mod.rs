//! Optimisers of `J(α)` over `0 ≤ α ≤ 1`, and the first-order stopping rule they share.
//!
//! The stopping rule is the projected-gradient (KKT) residual
//! `r = ‖Π_[0,1](α − ∇_L J) − α‖∞ ≤ tolerance`, where `∇_L J = (∂J/∂α_mj) / ℓ` is the
//! gradient per unit length — the discrete `L²` gradient `δJ/δα(s)` of eq. (14). It is
//! dimensionless (a change of activation) and does not depend on the mesh, so one
//! tolerance (default 1e-8) means the same for every `N`; with the plain per-element
//! gradient it would shrink with `ℓ`.

mod forward_backward;
mod newton;
mod pcg;
mod riccati;

use crate::problem::{Cost, Evaluation, Problem};
use muscle_energy::Activations;
use rod_kinematics::Pose;
use statics_solver::{Equilibrium, StaticsError};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which optimiser.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// Projected Newton with an active set and Levenberg–Marquardt damping (the default),
    /// on the Hessian of [`Problem::hessian`].
    #[default]
    ProjectedNewton,
    /// The paper's Algorithm 1: projected gradient steps `α ← Π(α − η ∇_L J)`.
    ForwardBackward,
}

impl Method {
    /// The name used in scenario files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Method::ProjectedNewton => "projected-newton",
            Method::ForwardBackward => "forward-backward",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An optimiser name that is not one of [`Method`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown optimizer method `{0}`; allowed: `projected-newton` (or `default`), `forward-backward`"
)]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "projected-newton" | "newton" | "default" => Ok(Method::ProjectedNewton),
            "forward-backward" => Ok(Method::ForwardBackward),
            other => Err(UnknownMethod(other.to_string())),
        }
    }
}

/// Stopping rule, budget and method parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizerOptions {
    /// The method.
    pub method: Method,
    /// Stop when the KKT residual (module docs; dimensionless) is at most this.
    pub tolerance: f64,
    /// Iterations allowed per start (for the default method: per continuation stage, see
    /// [`crate::Task::relaxations`]).
    pub max_iterations: usize,
    /// Step `η` of forward–backward, `α ← Π(α − η ∇_L J)` (dimensionless, as `∇_L J` is;
    /// the paper: 1e-8).
    pub step: f64,
    /// Extra starting points tried by [`optimize`] after `α = 0` (see
    /// [`default_starts`]); the lowest `J` wins. 0 = only `α = 0`.
    pub extra_starts: usize,
    /// Checked between iterations of [`optimize`]'s methods: once raised, the optimisation
    /// stops with [`OptimizeError::Cancelled`] (e.g. a newer target replaced this one).
    pub cancel: Option<CancelFlag>,
}

/// A flag another thread raises to stop an optimisation; clones share it.
#[derive(Clone, Debug, Default)]
pub struct CancelFlag(Arc<AtomicBool>);

impl CancelFlag {
    /// Raises the flag.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether it was raised.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Two flags are equal when they are the same flag.
impl PartialEq for CancelFlag {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl OptimizerOptions {
    /// The defaults of `method`: tolerance 1e-8; 200 iterations for Newton,
    /// 100,000 for forward–backward; `η = 1e-8`.
    pub fn new(method: Method) -> Self {
        let max_iterations = match method {
            Method::ProjectedNewton => 200,
            Method::ForwardBackward => 100_000,
        };
        Self { method, tolerance: 1e-8, max_iterations, step: 1e-8, extra_starts: 0, cancel: None }
    }

    /// Whether [`OptimizerOptions::cancel`] was raised.
    pub(crate) fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelFlag::is_cancelled)
    }
}

impl Default for OptimizerOptions {
    fn default() -> Self {
        Self::new(Method::default())
    }
}

/// Why no solution was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OptimizeError {
    /// The statics failed at an accepted iterate (never at a trial step, which is then
    /// only rejected).
    #[error("statics failed during optimisation: {0}")]
    Statics(#[from] StaticsError),
    /// The options are out of range.
    #[error("optimizer option `{name}` = {value}: {allowed}")]
    Options {
        /// The option's name.
        name: &'static str,
        /// The value given, printed.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// [`OptimizerOptions::cancel`] was raised.
    #[error("the optimisation was cancelled")]
    Cancelled,
    /// The starting activations do not fit the arm.
    #[error("start activations are {got} values; the problem has {expected}")]
    StartShape {
        /// `M · N`.
        expected: usize,
        /// Values given.
        got: usize,
    },
}

/// How an optimisation went.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The method used.
    pub method: Method,
    /// Iterations (accepted steps for Newton, gradient steps for forward–backward),
    /// summed over starts.
    pub iterations: usize,
    /// Statics solves (cost evaluations), summed over starts.
    pub evaluations: usize,
    /// Whether the KKT residual reached the tolerance.
    pub converged: bool,
    /// The final KKT residual (dimensionless, see module docs).
    pub kkt_residual: f64,
    /// Wall time, s.
    pub seconds: f64,
    /// Starting points tried.
    pub starts: usize,
}

/// The optimal activations and how they were found.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The activations `α`.
    pub activations: Activations,
    /// `J(α)` and its parts, m.
    pub cost: Cost,
    /// `∂J/∂α` at the solution (element-major, m).
    pub gradient: Vec<f64>,
    /// The static equilibrium the activations produce.
    pub equilibrium: Equilibrium,
    /// Iterations, residual, time.
    pub report: Report,
}

impl Solution {
    /// The solution at `eval` after one start of `method`: `iterations` steps,
    /// `evaluations` of `J`, final KKT `residual` against tolerance `tolerance` (the
    /// wall time is filled in by the caller).
    pub(crate) fn from_evaluation(
        eval: Evaluation,
        method: Method,
        iterations: usize,
        evaluations: usize,
        residual: f64,
        tolerance: f64,
    ) -> Self {
        Solution {
            report: Report {
                method,
                iterations,
                evaluations,
                converged: residual <= tolerance,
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

    /// The static tip pose `(x, y, θ)` (m, m, rad).
    pub fn static_tip(&self) -> Pose {
        self.equilibrium.tip()
    }
}

/// The KKT residual `‖Π_[0,1](α − g/ℓ) − α‖∞` of `activations` with per-element gradient
/// `gradient` (m) and element length `element_length` (m).
pub fn kkt_residual(activations: &[f64], gradient: &[f64], element_length: f64) -> f64 {
    activations
        .iter()
        .zip(gradient)
        .map(|(&a, &g)| ((a - g / element_length).clamp(0.0, 1.0) - a).abs())
        .fold(0.0, f64::max)
}

fn check(problem: &Problem, options: &OptimizerOptions) -> Result<(), OptimizeError> {
    let bad = |name, value: f64, allowed| OptimizeError::Options {
        name,
        value: value.to_string(),
        allowed,
    };
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return Err(bad("tolerance", options.tolerance, "a finite number > 0"));
    }
    if options.method == Method::ForwardBackward
        && !(options.step.is_finite() && options.step > 0.0)
    {
        return Err(bad("step", options.step, "a finite number > 0"));
    }
    let _ = problem;
    Ok(())
}

/// The starting points [`optimize`] tries, in order: `α = 0`, then up to 4 `extra`
/// uniform profiles — LM_t = 0.3 (bend toward +y), LM_b = 0.3 (toward −y), TM = 0.5
/// (extension), LM_t = 0.6 with TM = 0.3. docs/verification.md lists which minimum each
/// reaches for the paper's targets.
pub fn default_starts(muscles: usize, elements: usize, extra: usize) -> Vec<Activations> {
    let mut starts = vec![Activations::zeros(muscles, elements)];
    let shapes: [[f64; 3]; 4] =
        [[0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.5], [0.6, 0.0, 0.3]];
    for shape in shapes.iter().take(extra) {
        let per: Vec<f64> = (0..muscles).map(|m| shape.get(m).copied().unwrap_or(0.0)).collect();
        starts.push(Activations::uniform(&per, elements).expect("values lie in [0, 1]"));
    }
    starts
}

/// Elements of the coarse mesh on which [`optimize`] finds its first start.
pub const COARSE_ELEMENTS: usize = 20;

/// Minimises `J` from `α = 0` (and `options.extra_starts` more starts); the lowest `J`
/// wins. Iterations, evaluations and time are summed over starts.
///
/// With the default method, an arm of at least `3 ·` [`COARSE_ELEMENTS`] elements and a
/// task that does not depend on the mesh ([`crate::Task::remeshed`], e.g. [`crate::Reach`]),
/// the start `α = 0` is taken on the coarse mesh first: the problem on
/// [`COARSE_ELEMENTS`] elements is solved from `α = 0` to the task's
/// [`crate::Task::relaxation_tolerance`], its optimum prolonged
/// ([`Activations::prolonged`]) and refined on the given mesh as by [`optimize_near`]
/// (first damped more). A coarse iteration costs a fifth of one at N = 100 and the
/// refinement needs about half the iterations of a solve from `α = 0`; on the paper's
/// targets and twenty random ones it ends at the same minimum (docs/performance.md). The
/// coarse solve's iterations and evaluations are included in the report; if it fails, the
/// start is `α = 0` itself.
pub fn optimize(problem: &Problem, options: &OptimizerOptions) -> Result<Solution, OptimizeError> {
    let starts =
        default_starts(problem.muscles(), problem.energy().elements(), options.extra_starts);
    check(problem, options)?;
    let clock = std::time::Instant::now();
    let Some(coarse) = coarse_optimum(problem, options)? else {
        return optimize_from_starts(problem, options, &starts);
    };
    let near = coarse.activations.prolonged(problem.energy().elements());
    let mut best = optimize_start(problem, options, &near, newton::Origin::Prolonged)?;
    let mut spent = (
        coarse.report.iterations + best.report.iterations,
        coarse.report.evaluations + best.report.evaluations,
    );
    if starts.len() > 1 {
        let other = optimize_from_starts(problem, options, &starts[1..])?;
        spent = (spent.0 + other.report.iterations, spent.1 + other.report.evaluations);
        if other.cost.total < best.cost.total {
            best = other;
        }
    }
    (best.report.iterations, best.report.evaluations) = spent;
    best.report.starts = starts.len();
    best.report.seconds = clock.elapsed().as_secs_f64();
    Ok(best)
}

/// The optimum of `problem` on the coarse mesh from `α = 0`, when [`optimize`] uses one
/// (see there); `None` when it does not, or when the coarse solve fails.
fn coarse_optimum(
    problem: &Problem,
    options: &OptimizerOptions,
) -> Result<Option<Solution>, OptimizeError> {
    let fine = problem.energy().elements() >= 3 * COARSE_ELEMENTS;
    if options.method != Method::ProjectedNewton || !fine {
        return Ok(None);
    }
    let Some(coarse) = problem.remeshed(COARSE_ELEMENTS) else {
        return Ok(None);
    };
    let tolerance = options.tolerance.max(problem.task().relaxation_tolerance());
    let coarse_options = OptimizerOptions { tolerance, ..options.clone() };
    let zero = Activations::zeros(problem.muscles(), COARSE_ELEMENTS);
    match optimize_from(&coarse, &coarse_options, &zero) {
        Ok(sol) => Ok(Some(sol)),
        Err(OptimizeError::Cancelled) => Err(OptimizeError::Cancelled),
        Err(_) => Ok(None),
    }
}

/// Minimises `J` from each of `starts` (at least one); the lowest `J` wins, the first
/// start on a tie. Iterations, evaluations and time are summed over starts.
pub fn optimize_from_starts(
    problem: &Problem,
    options: &OptimizerOptions,
    starts: &[Activations],
) -> Result<Solution, OptimizeError> {
    let clock = std::time::Instant::now();
    let mut best: Option<Solution> = None;
    let (mut iterations, mut evaluations) = (0, 0);
    for start in starts {
        let sol = optimize_from(problem, options, start)?;
        iterations += sol.report.iterations;
        evaluations += sol.report.evaluations;
        if best.as_ref().is_none_or(|b| sol.cost.total < b.cost.total) {
            best = Some(sol);
        }
    }
    let Some(mut best) = best else {
        return Err(OptimizeError::Options {
            name: "starts",
            value: "[]".into(),
            allowed: "at least one starting point",
        });
    };
    best.report.iterations = iterations;
    best.report.evaluations = evaluations;
    best.report.starts = starts.len();
    best.report.seconds = clock.elapsed().as_secs_f64();
    Ok(best)
}

/// Minimises `J` from the activations `start`.
pub fn optimize_from(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<Solution, OptimizeError> {
    optimize_start(problem, options, start, newton::Origin::Far)
}

/// [`optimize_from`] for a start known to lie near the optimum, such as a neighbouring
/// target's optimum in a sweep: the default method solves only the last of the task's
/// [`crate::Task::relaxations`] before the task itself (the easier ones would first pull
/// the activations away from the start, then back). Forward–backward is unaffected.
pub fn optimize_near(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
) -> Result<Solution, OptimizeError> {
    optimize_start(problem, options, start, newton::Origin::Near)
}

fn optimize_start(
    problem: &Problem,
    options: &OptimizerOptions,
    start: &Activations,
    origin: newton::Origin,
) -> Result<Solution, OptimizeError> {
    check(problem, options)?;
    if start.as_slice().len() != problem.variables() || start.muscles() != problem.muscles() {
        return Err(OptimizeError::StartShape {
            expected: problem.variables(),
            got: start.as_slice().len(),
        });
    }
    let clock = std::time::Instant::now();
    let mut sol = match options.method {
        Method::ProjectedNewton => newton::run(problem, options, start, origin)?,
        Method::ForwardBackward => forward_backward::run(problem, options, start)?,
    };
    sol.report.seconds = clock.elapsed().as_secs_f64();
    Ok(sol)
}
