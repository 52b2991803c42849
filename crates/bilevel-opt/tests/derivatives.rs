//! The adjoint gradient and the Hessian against central finite differences of `J`.

use bilevel_opt::{Grasp, Problem, Reach};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Fixed seed: the same cases on every run.
const SEED: u64 = 2021;
use rod_kinematics::Arm;

fn energy(n: usize) -> StoredEnergy {
    StoredEnergy::octopus(Arm { elements: n, ..Arm::default() }, &MuscleParameters::default())
        .unwrap()
}

/// Activations strictly inside (0.05, 0.95), so that ±h stays feasible.
fn interior(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.05..0.95f64, 3 * n)
}

fn near_kink(p: &Problem, a: &Activations, margin: f64) -> bool {
    let eq = statics_solver::solve(p.energy(), a).unwrap();
    eq.strains.iter().enumerate().any(|(j, w)| p.energy().element(j).near_kink(w, margin))
}

fn shifted(a: &Activations, i: usize, d: f64) -> Activations {
    let mut v = a.as_slice().to_vec();
    v[i] += d;
    Activations::from_element_major(3, v).unwrap()
}

fn check_gradient(p: &Problem, a: &Activations) -> Result<(), TestCaseError> {
    let eval = p.evaluate(a).unwrap();
    // h = 1e-5: the statics' own tolerance (scaled residual 1e-13) puts noise of ~1e-10
    // m on J, which a smaller step would amplify past 1e-6 of the gradient.
    let h = 1e-5;
    let scale = eval.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    for i in 0..a.as_slice().len() {
        let fd = (p.cost(&shifted(a, i, h)).unwrap().0.total
            - p.cost(&shifted(a, i, -h)).unwrap().0.total)
            / (2.0 * h);
        let an = eval.gradient[i];
        // Relative 1e-6 per component, with a floor for the round-off of the differences.
        prop_assert!(
            (fd - an).abs() <= 1e-6 * an.abs() + 1e-8 * scale,
            "i={i} fd={fd:e} adjoint={an:e} (largest component {scale:e})"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: RngSeed::Fixed(SEED), ..ProptestConfig::default() })]

    #[test]
    fn reach_adjoint_gradient_equals_central_differences(
        alpha in interior(12), x in -0.15..0.2f64, y in -0.15..0.2f64,
        mu in prop::sample::select(vec![1.0, 1e5])
    ) {
        prop_assume!(x.hypot(y) > 0.03);
        let p = Problem::new(energy(12), Reach::new([x, y], mu).unwrap()).unwrap();
        let a = Activations::from_element_major(3, alpha).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        check_gradient(&p, &a)?;
    }

    #[test]
    fn grasp_adjoint_gradient_equals_central_differences(
        alpha in interior(12), cx in 0.05..0.15f64, cy in 0.0..0.15f64
    ) {
        let p = Problem::new(energy(12), Grasp::paper([cx, cy], 0.02).unwrap()).unwrap();
        let a = Activations::from_element_major(3, alpha).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        check_gradient(&p, &a)?;
    }

    #[test]
    fn reach_hessian_equals_central_differences_of_the_gradient(
        alpha in interior(8), x in -0.15..0.2f64, y in -0.15..0.2f64
    ) {
        prop_assume!(x.hypot(y) > 0.03);
        // A small tip weight keeps the rank-2 tip term from dwarfing the others.
        let p = Problem::new(energy(8), Reach::new([x, y], 10.0).unwrap()).unwrap();
        let a = Activations::from_element_major(3, alpha).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        let hess = p.hessian(&p.evaluate(&a).unwrap());
        let h = 1e-6;
        let n = a.as_slice().len();
        let mut scale = 0.0f64;
        for i in 0..n { for j in 0..n { scale = scale.max(hess[(i, j)].abs()); } }
        for j in 0..n {
            let gp = p.evaluate(&shifted(&a, j, h)).unwrap().gradient;
            let gm = p.evaluate(&shifted(&a, j, -h)).unwrap().gradient;
            for i in 0..n {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                prop_assert!((fd - hess[(i, j)]).abs() <= 1e-6 * scale + 1e-4 * p.arm().element_length(),
                    "H[{i},{j}] = {:e}, fd {fd:e} (largest entry {scale:e})", hess[(i, j)]);
            }
        }
    }
}
