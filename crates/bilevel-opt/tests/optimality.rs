//! The default optimiser's answers: first-order optimality, local minimality, agreement
//! with the paper's Algorithm 1, the paper's targets, and honest failures.

use bilevel_opt::{
    Method, OptimizerOptions, Problem, Reach, TaskError, kkt_residual, optimize, optimize_from,
    optimize_near,
};
use muscle_energy::Activations;
use nalgebra::Vector2;
use proptest::prelude::*;
use std::sync::OnceLock;
use test_support::{Lcg, SEED, config, energy};

fn tip_error(sol: &bilevel_opt::Solution, target: [f64; 2]) -> f64 {
    (sol.static_tip().position() - Vector2::from(target)).norm()
}

struct Optimum {
    problem: Problem,
    solution: bilevel_opt::Solution,
}

fn coarse_optimum() -> &'static Optimum {
    static CELL: OnceLock<Optimum> = OnceLock::new();
    CELL.get_or_init(|| {
        let problem = Problem::new(energy(20), Reach::paper([0.12, 0.14]).unwrap()).unwrap();
        let solution = optimize(&problem, &OptimizerOptions::default()).unwrap();
        Optimum { problem, solution }
    })
}

/// `∂J/∂α` at the returned optimum, re-derived: the statics solved afresh there
/// (`Problem::evaluate`, no state of the optimiser) gives the adjoint gradient, which
/// central differences of `J` confirm (one-sided, second order, at a bound); from it the
/// first-order conditions of eq. (12) on `0 ≤ α ≤ 1`, element by element: free variables
/// have zero gradient, variables at a bound a gradient pointing out of the box, and the
/// projected-gradient step `‖Π(α − ∇J/ℓ) − α‖∞` is at the stopping tolerance.
#[test]
fn optimum_satisfies_the_first_order_conditions() {
    let Optimum { problem, solution } = coarse_optimum();
    assert!(solution.report.converged, "{:?}", solution.report);
    let l = problem.arm().element_length();
    let a = solution.activations.as_slice();
    let cold = problem.evaluate(&solution.activations).unwrap();
    let cost = |v: &[f64]| {
        problem.cost(&Activations::from_element_major(3, v.to_vec()).unwrap()).unwrap().0.total
    };
    // Fourth-order central differences inside the box (h = 1e-5: μ_tip = 1e5 makes the
    // third derivative of J large), second-order one-sided ones into the box at a bound
    // (h = 1e-6).
    let (h, h_bound) = (1e-5, 1e-6);
    let (mut worst_free, mut worst_bound, mut worst_g, mut worst_step, mut free) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
    for (i, (&ai, &gi)) in a.iter().zip(&cold.gradient).enumerate() {
        let at = |d: f64| {
            let mut v = a.to_vec();
            v[i] += d;
            cost(&v)
        };
        let g = gi / l;
        worst_step = worst_step.max(((ai - g).clamp(0.0, 1.0) - ai).abs());
        if ai - 2.0 * h >= 0.0 && ai + 2.0 * h <= 1.0 {
            free += 1;
            let fd = test_support::central_difference_4(h, at) / l;
            worst_free = worst_free.max((fd - g).abs());
            worst_g = worst_g.max(g.abs());
            assert!(
                (fd - g).abs() <= 3e-10,
                "α[{i}] = {ai}: ∂J/∂α / ℓ adjoint {g:e}, differences {fd:e}"
            );
            assert!(g.abs() <= 1e-8, "free variable {ai} with gradient {g}");
        } else {
            let s = if ai <= 0.5 { 1.0 } else { -1.0 };
            let fd = s * (-3.0 * at(0.0) + 4.0 * at(s * h_bound) - at(2.0 * s * h_bound))
                / (2.0 * h_bound * l);
            worst_bound = worst_bound.max((fd - g).abs() / g.abs());
            assert!(
                (fd - g).abs() <= 1e-5 * g.abs(),
                "α[{i}] = {ai}: ∂J/∂α / ℓ adjoint {g:e}, differences {fd:e}"
            );
            // At a bound the gradient points out of the box.
            assert!(s * g > 0.0, "α[{i}] = {ai} at a bound with gradient {g:e}");
        }
    }
    println!(
        "observed: {free} free variables of {}, |∂J/∂α|/ℓ ≤ {worst_g:.1e} there, differences \
         within {worst_free:.1e}; at the bounds differences within {worst_bound:.1e} relative; \
         projected-gradient step {worst_step:.1e}",
        a.len()
    );
    assert!(free > 0 && free < a.len(), "the optimum has free and bound variables");
    assert!(worst_step <= 1e-8, "projected-gradient step {worst_step:e}");
}

proptest! {
    #![proptest_config(config(48))]

    /// `J(Π(α* + t d)) ≥ J(α*)` for random directions `d` made feasible at the bounds.
    #[test]
    fn feasible_perturbations_of_the_optimum_do_not_lower_the_cost(
        d in prop::collection::vec(-1.0..1.0f64, 60), t in prop::sample::select(vec![1e-2, 1e-3, 1e-4])
    ) {
        let Optimum { problem, solution } = coarse_optimum();
        let a = solution.activations.as_slice();
        let moved: Vec<f64> = a.iter().zip(&d).map(|(ai, di)| (ai + t * di).clamp(0.0, 1.0)).collect();
        let j = problem.cost(&Activations::from_element_major(3, moved).unwrap()).unwrap().0.total;
        prop_assert!(j >= solution.cost.total * (1.0 - 1e-12), "J moved {j:e} < J* {:e}", solution.cost.total);
    }
}

#[test]
fn forward_backward_and_the_default_reach_the_same_cost_on_a_coarse_problem() {
    // N = 10 and μ_tip = 1e3: the largest curvature of J per unit length is ~1.3e4, so the
    // paper's fixed step converges with η = 1e-4 (the paper's 1e-8 would need ~1e9 steps).
    let problem = Problem::new(energy(10), Reach::new([0.1, 0.1], 1e3).unwrap()).unwrap();
    let newton = optimize(&problem, &OptimizerOptions::default()).unwrap();
    let fb_options = OptimizerOptions {
        step: 1e-4,
        max_iterations: 400_000,
        ..OptimizerOptions::new(Method::ForwardBackward)
    };
    let fb = optimize(&problem, &fb_options).unwrap();
    println!("newton {:?}\nforward-backward {:?}", newton.report, fb.report);
    assert!(newton.report.converged && fb.report.converged);
    let rel = (fb.cost.total / newton.cost.total - 1.0).abs();
    assert!(rel <= 1e-6, "J: newton {:e}, forward-backward {:e}", newton.cost.total, fb.cost.total);
    assert!(fb.report.iterations >= 100 * newton.report.iterations);
}

#[test]
fn unreachable_target_converges_with_a_large_tip_error() {
    let target = [0.3, 0.0];
    let problem = Problem::new(energy(100), Reach::paper(target).unwrap()).unwrap();
    let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
    println!("{:?} tip {:?}", sol.report, sol.static_tip());
    assert!(sol.report.converged, "{:?}", sol.report);
    // The arm stretches to at most 0.221 m (uniform TM = 1).
    assert!(tip_error(&sol, target) > 0.07);
    assert!(sol.static_tip().x > 0.22);
}

#[test]
fn a_target_at_the_base_or_not_a_number_is_a_clear_error() {
    assert!(matches!(Reach::paper([f64::NAN, 0.1]), Err(TaskError::NotFinite { .. })));
    assert!(matches!(Reach::paper([0.1, f64::INFINITY]), Err(TaskError::NotFinite { .. })));
    let err = Problem::new(energy(10), Reach::paper([0.0, 0.0]).unwrap()).unwrap_err();
    assert!(matches!(err, TaskError::TargetAtBase { .. }));
    assert!(err.to_string().contains("base"), "{err}");
    assert!(Reach::new([0.1, 0.1], -1.0).is_err());
    assert!("simplex".parse::<Method>().is_err());
    let bad = OptimizerOptions { tolerance: f64::NAN, ..OptimizerOptions::default() };
    let p = Problem::new(energy(10), Reach::paper([0.1, 0.1]).unwrap()).unwrap();
    assert!(optimize(&p, &bad).is_err());
}

/// MODEL.md §6: best-of-many-starts optimal costs of an independent (exact-arc) model.
const PAPER: [([f64; 2], f64); 3] =
    [([0.12, 0.14], 1.824083e-3), ([0.16, 0.06], 5.549019e-4), ([0.02, -0.02], 1.031039e-2)];

#[test]
fn paper_targets_are_reached_within_a_millimetre_at_the_reference_cost() {
    for (target, j_ref) in PAPER {
        let problem = Problem::new(energy(100), Reach::paper(target).unwrap()).unwrap();
        let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
        let err = tip_error(&sol, target);
        let rel = sol.cost.total / j_ref - 1.0;
        println!(
            "{target:?}: J {:.7e} (J/J* − 1 = {rel:+.2e}), tip error {err:.2e} m, {:?}",
            sol.cost.total, sol.report
        );
        assert!(sol.report.converged);
        assert!(err < 1e-5, "tip error {err}");
        // The midpoint rule against the exact-arc reference: within 5e-4 relative.
        assert!(rel.abs() < 5e-4, "J/J* − 1 = {rel}");
    }
}

#[test]
fn from_zero_the_default_finds_the_best_of_several_random_starts() {
    // Fixed seed. Distinct local minima exist (MODEL.md §6: 1.69e-3 for the second
    // target, 2.77e-2 for the third); every start converges to a KKT point, and none
    // beats the one found from α = 0.
    let mut rng = Lcg(SEED);
    for (target, _) in PAPER {
        let problem = Problem::new(energy(100), Reach::paper(target).unwrap()).unwrap();
        let opts = OptimizerOptions::default();
        let zero = optimize_from(&problem, &opts, &Activations::zeros(3, 100)).unwrap();
        assert!(zero.report.converged);
        for _ in 0..3 {
            let start: Vec<f64> = (0..300).map(|_| rng.next_unit()).collect();
            let start = Activations::from_element_major(3, start).unwrap();
            let sol = optimize_from(&problem, &opts, &start).unwrap();
            println!(
                "{target:?}: from random start J = {:.7e} (from 0: {:.7e})",
                sol.cost.total, zero.cost.total
            );
            assert!(sol.report.converged);
            assert!(sol.cost.total >= zero.cost.total * (1.0 - 1e-9));
        }
    }
}

/// A start near the optimum (a neighbouring target's optimum, 6.7 mm away as in the
/// default workspace map) enters the continuation at its last stage and still reaches
/// the optimum a cold start from `α = 0` reaches: the same `J` to round-off, and the
/// first-order residual re-derived from a fresh statics solve at the answer within the
/// tolerance. Targets across the arm's reach, in front of it and curled back beside it.
#[test]
fn from_a_neighbouring_optimum_the_default_reaches_the_cold_start_optimum() {
    let options = OptimizerOptions::default();
    let step = 0.4 / 60.0;
    for target in [[0.12, 0.14], [0.16, -0.06], [0.02, -0.02], [-0.05, 0.11], [0.06, 0.17]] {
        let neighbour = [target[0] - step, target[1]];
        let before = Problem::new(energy(100), Reach::paper(neighbour).unwrap()).unwrap();
        let start = optimize(&before, &options).unwrap().activations;
        let problem = Problem::new(energy(100), Reach::paper(target).unwrap()).unwrap();
        let cold = optimize(&problem, &options).unwrap();
        let near = optimize_near(&problem, &options, &start).unwrap();
        let fresh = problem.evaluate(&near.activations).unwrap();
        let l = problem.arm().element_length();
        let residual = kkt_residual(fresh.activations.as_slice(), &fresh.gradient, l);
        assert!(residual <= options.tolerance, "target {target:?}: KKT residual {residual:e}");
        let rel = (fresh.cost.total / cold.cost.total - 1.0).abs();
        assert!(
            rel <= 1e-10,
            "target {target:?}: J from the neighbour {:e}, from α = 0 {:e}",
            fresh.cost.total,
            cold.cost.total
        );
    }
}
