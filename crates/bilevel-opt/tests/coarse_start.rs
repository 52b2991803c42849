//! `optimize`'s first start on the paper's mesh (N = 100) comes from the reach solved on a
//! coarse mesh: it must end at the minimum the solve from `α = 0` finds, on the paper's
//! three targets and on twenty random reachable ones.

use bilevel_opt::{OptimizerOptions, Problem, Reach, kkt_residual, optimize, optimize_from};
use muscle_energy::Activations;
use test_support::{Lcg, energy};

/// The paper's targets, then 20 static tips of activation profiles linear along the arm
/// (each end of each muscle uniform in [0, 1]) clear of the base: reachable by construction.
fn targets() -> Vec<[f64; 2]> {
    let e = energy(100);
    let mut out = vec![[0.12, 0.14], [0.16, 0.06], [0.02, -0.02]];
    let mut rng = Lcg(21);
    while out.len() < 23 {
        let profiles: Vec<Vec<f64>> = (0..3)
            .map(|_| {
                let (a, b) = (rng.next_unit(), rng.next_unit());
                (0..100).map(|j| a + (b - a) * (j as f64 + 0.5) / 100.0).collect()
            })
            .collect();
        let a = Activations::from_profiles(&profiles).unwrap();
        let tip = statics_solver::solve(&e, &a).unwrap().tip();
        if tip.position().norm() > 2.0 * e.arm().radius_base {
            out.push([tip.x, tip.y]);
        }
    }
    out
}

#[test]
fn the_coarse_start_ends_at_the_minimum_found_from_alpha_zero() {
    let options = OptimizerOptions::default();
    let mut worst = (0.0f64, 0.0f64);
    for t in targets() {
        let problem = Problem::new(energy(100), Reach::paper(t).unwrap()).unwrap();
        let coarse = optimize(&problem, &options).unwrap();
        let zero = optimize_from(&problem, &options, &Activations::zeros(3, 100)).unwrap();
        let l = problem.arm().element_length();
        // The residuals re-derived from each solution's own activations and gradient.
        let g = problem.evaluate(&coarse.activations).unwrap().gradient;
        let kkt = kkt_residual(coarse.activations.as_slice(), &g, l);
        assert!(coarse.report.converged && kkt <= options.tolerance, "{t:?}: KKT {kkt:.2e}");
        assert!(zero.report.converged, "{t:?}: from α = 0 not converged");
        let dj = (coarse.cost.total / zero.cost.total - 1.0).abs();
        let da = coarse
            .activations
            .as_slice()
            .iter()
            .zip(zero.activations.as_slice())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Observed: |ΔJ|/J ≤ 3.1e-15 and |Δα| ≤ 1.1e-9 (two KKT-converged iterates of one minimum).
        assert!(
            dj <= 2e-14,
            "{t:?}: J {} from the coarse start, {} from α = 0",
            coarse.cost.total,
            zero.cost.total
        );
        assert!(da <= 1e-8, "{t:?}: activations differ by up to {da:.2e}");
        worst = (worst.0.max(dj), worst.1.max(da));
    }
    println!("largest |ΔJ|/J = {:.1e}, largest |Δα| = {:.1e}", worst.0, worst.1);
}

#[test]
fn the_coarse_start_is_deterministic() {
    let problem = Problem::new(energy(100), Reach::paper([0.02, -0.02]).unwrap()).unwrap();
    let a = optimize(&problem, &OptimizerOptions::default()).unwrap();
    let b = optimize(&problem, &OptimizerOptions::default()).unwrap();
    assert_eq!(a.activations.as_slice(), b.activations.as_slice());
    assert_eq!(a.cost.total.to_bits(), b.cost.total.to_bits());
    assert_eq!(
        (a.report.iterations, a.report.evaluations),
        (b.report.iterations, b.report.evaluations)
    );
}
