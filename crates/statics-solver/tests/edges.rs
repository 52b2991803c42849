//! Statics at the edges of the model: full activation and strains on the kink of `F_l`.

use muscle_energy::{Activations, MuscleParameters};
use statics_solver::{NewtonOptions, solve, solve_element};
use test_support::{energy, energy_with};

#[test]
fn every_combination_of_full_and_zero_activation_has_a_finite_stable_equilibrium() {
    let e = energy(100);
    for mask in 0..8u32 {
        let u: Vec<f64> = (0..3).map(|m| f64::from((mask >> m) & 1)).collect();
        let eq = solve(&e, &Activations::uniform(&u, 100).unwrap()).unwrap();
        assert!(eq.max_residual() < 1e-12, "activations {u:?}: residual {}", eq.max_residual());
        assert!(eq.poses.iter().all(|p| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()));
        assert!(
            eq.indefinite_elements.is_empty(),
            "activations {u:?}: indefinite Q in {:?}",
            eq.indefinite_elements
        );
    }
}

#[test]
fn a_muscle_so_strong_that_its_fibre_would_shorten_past_the_kink_rests_on_it_or_says_where() {
    // With a 20× stronger LM_t the fibre would shorten below 0.6, where f_l drops to 0:
    // the energy's minimiser then sits on the kink (P jumps across zero there). The solver
    // reports the element and the kink; it never returns NaN.
    let strong = MuscleParameters { lm_max_stress: 20.0 * 19_890.0, ..MuscleParameters::default() };
    let e = energy_with(10, &strong);
    let a = Activations::uniform(&[1.0, 0.0, 0.0], 10).unwrap();
    // With these parameters the solver does not converge; it must say where and why.
    let msg = solve(&e, &a).expect_err("no P = 0 solution exists on the kink").to_string();
    assert!(
        msg.contains("element 0") && msg.contains("did not converge") && msg.contains("kink"),
        "{msg}"
    );
    // Started on the kink itself, the element solve stays finite and descends.
    let el = e.element(0);
    let options = NewtonOptions::default();
    let result = solve_element(&el, &[1.0, 0.0, 0.0], &options);
    let w = match result {
        Ok(s) => s.strain,
        Err(stop) => stop.strain,
    };
    assert!(w.nu1.is_finite() && w.kappa.is_finite());
    let z = w.nu1 - 2.0 / 3.0 * el.section.radius * w.kappa;
    assert!((0.55..1.0).contains(&z), "fibre stretch {z}");
}
