//! The default optimiser's answers: first-order optimality, local minimality, agreement
//! with the paper's Algorithm 1, the paper's targets, and honest failures.

use bilevel_opt::{
    Method, OptimizerOptions, Problem, Reach, TaskError, kkt_residual, optimize, optimize_from,
};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use nalgebra::Vector2;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Fixed seed: the same cases on every run.
const SEED: u64 = 2021;
use rod_kinematics::Arm;
use std::sync::OnceLock;

fn energy(n: usize) -> StoredEnergy {
    StoredEnergy::octopus(Arm { elements: n, ..Arm::default() }, &MuscleParameters::default())
        .unwrap()
}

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

#[test]
fn optimum_satisfies_the_first_order_conditions() {
    let Optimum { problem, solution } = coarse_optimum();
    assert!(solution.report.converged, "{:?}", solution.report);
    let l = problem.arm().element_length();
    let a = solution.activations.as_slice();
    assert!(kkt_residual(a, &solution.gradient, l) <= 1e-8);
    // Complementarity, element by element: free variables have zero gradient, variables
    // at a bound have a gradient pointing out of the box.
    for (&ai, &gi) in a.iter().zip(&solution.gradient) {
        let g = gi / l;
        if ai > 1e-6 && ai < 1.0 - 1e-6 {
            assert!(g.abs() <= 1e-6, "free variable {ai} with gradient {g}");
        } else if ai <= 1e-6 {
            assert!(g >= -1e-6, "at 0 with gradient {g}");
        } else {
            assert!(g <= 1e-6, "at 1 with gradient {g}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: RngSeed::Fixed(SEED), ..ProptestConfig::default() })]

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

fn lcg(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn from_zero_the_default_finds_the_best_of_several_random_starts() {
    // Fixed seed. Distinct local minima exist (MODEL.md §6: 1.69e-3 for the second
    // target, 2.77e-2 for the third); every start converges to a KKT point, and none
    // beats the one found from α = 0.
    let mut seed = 2021u64;
    for (target, _) in PAPER {
        let problem = Problem::new(energy(100), Reach::paper(target).unwrap()).unwrap();
        let opts = OptimizerOptions::default();
        let zero = optimize_from(&problem, &opts, &Activations::zeros(3, 100)).unwrap();
        assert!(zero.report.converged);
        for _ in 0..3 {
            let start: Vec<f64> = (0..300).map(|_| lcg(&mut seed)).collect();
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
