//! The static equilibrium against the paper's propositions and MODEL.md §6.

use muscle_energy::{Activations, ForceLength, LM_BOTTOM, LM_TOP, MuscleParameters};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rod_kinematics::{Arm, Strain};
use statics_solver::{
    NewtonOptions, solve, solve_element, solve_elements, solve_reusing, solve_stiffness,
    solve_stiffnesses,
};
use test_support::strategies::{activation, profile};
use test_support::{config, energy, energy_with};

fn uniform(lm_top: f64, lm_bottom: f64, tm: f64, n: usize) -> Activations {
    Activations::uniform(&[lm_top, lm_bottom, tm], n).unwrap()
}

#[test]
fn zero_activation_gives_the_straight_rest_arm_exactly() {
    let e = energy(100);
    let eq = solve(&e, &Activations::zeros(3, 100)).unwrap();
    assert!(eq.strains.iter().all(|w| *w == Strain::REST));
    assert_eq!(eq.max_residual(), 0.0);
    for (i, p) in eq.poses.iter().enumerate() {
        assert_eq!((p.y, p.theta), (0.0, 0.0));
        assert!((p.x - 0.002 * i as f64).abs() < 1e-15);
    }
}

/// Uniform TM = 1 stretches every element by the same `ν1` (no bending, no shear), the
/// root of `E (ν1 − 1) = σ_TM/12 f_l(2 − ν1)` (the area cancels: EA and the TM's capacity
/// `σ_TM A/12` both scale with `A`), so the tip sits at `L0 ν1` on any mesh. Solved here
/// by bisection from Tables I and II, against the solver's Newton.
#[test]
fn uniform_transverse_activation_lengthens_the_arm_to_the_reference() {
    let (arm, muscles) = (Arm::default(), MuscleParameters::default());
    let curve = ForceLength::hill_cubic();
    let residual = |nu1: f64| {
        arm.youngs_modulus * (nu1 - 1.0) - muscles.tm_max_stress / 12.0 * curve.force(2.0 - nu1)
    };
    let (mut lo, mut hi) = (1.0, 1.5);
    assert!(residual(lo) < 0.0 && residual(hi) > 0.0);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if residual(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let nu1 = 0.5 * (lo + hi);
    for n in [7, 100] {
        let eq = solve(&energy(n), &uniform(0.0, 0.0, 1.0, n)).unwrap();
        let tip = eq.tip();
        let worst = eq.strains.iter().map(|w| (w.nu1 - nu1).abs()).fold(0.0, f64::max);
        println!(
            "observed: N = {n}: tip x {:.9} m, |tip x − L0 ν1| {:.1e} m; worst |ν1 − root| {worst:.1e}",
            tip.x,
            (tip.x - arm.length * nu1).abs()
        );
        assert_eq!((tip.y, tip.theta), (0.0, 0.0));
        assert!(eq.strains.iter().all(|w| w.nu2 == 0.0 && w.kappa == 0.0));
        assert!(worst <= 2.0 * f64::EPSILON, "ν1 differs from the bisection root by {worst:e}");
        assert!(
            (tip.x - arm.length * nu1).abs() <= 1e-15,
            "tip x {} vs L0 ν1 {}",
            tip.x,
            arm.length * nu1
        );
        assert!(eq.indefinite_elements.is_empty());
    }
    // MODEL.md §6 quotes 0.22093 m: half a unit of its last digit.
    assert!((arm.length * nu1 - 0.22093).abs() <= 5e-6, "L0 ν1 = {}", arm.length * nu1);
}

#[test]
fn uniform_top_longitudinal_activation_curls_toward_plus_y_to_the_reference() {
    let eq = solve(&energy(100), &uniform(1.0, 0.0, 0.0, 100)).unwrap();
    let tip = eq.tip();
    // MODEL.md §6: a spiral, tip (0.00596, 0.03132) m, θ = 12.6339 rad, within 0.05 mm.
    println!("LM_t = 1 tip: {tip:?}");
    assert!((tip.x - 0.00596).abs() < 5e-5 && (tip.y - 0.03132).abs() < 5e-5, "{tip:?}");
    // The reference's θ has four decimals; observed 12.63385.
    assert!((tip.theta - 12.6339).abs() < 1e-4, "{tip:?}");
    assert!(eq.poses[10].y > 0.0 && eq.strains.iter().all(|w| w.kappa > 0.0));
    assert!(eq.max_residual() < 1e-12);
}

#[test]
fn uniform_activation_gives_the_same_stretch_and_scaled_curvature_in_every_element() {
    // MODEL.md §6: ν1 and φ_LM κ do not depend on s for uniform activation.
    let e = energy(100);
    let eq = solve(&e, &uniform(0.7, 0.2, 0.4, 100)).unwrap();
    let scaled: Vec<(f64, f64)> = eq
        .strains
        .iter()
        .enumerate()
        .map(|(j, w)| (w.nu1, w.kappa * 2.0 * e.arm().section(j).radius / 3.0))
        .collect();
    for s in &scaled {
        assert!((s.0 - scaled[0].0).abs() < 1e-12 && (s.1 - scaled[0].1).abs() < 1e-12);
    }
}

#[test]
fn refining_the_mesh_converges_the_tip_at_second_order() {
    let profile = |s: f64| 0.5 + 0.4 * (std::f64::consts::PI * s / 0.2).sin();
    let tip = |n: usize| {
        let l = 0.2 / n as f64;
        let top: Vec<f64> = (0..n).map(|j| profile((j as f64 + 0.5) * l)).collect();
        let tm: Vec<f64> = top.iter().map(|a| 1.0 - a).collect();
        let acts = Activations::from_profiles(&[top.clone(), vec![0.1; n], tm]).unwrap();
        solve(&energy(n), &acts).unwrap().tip().position()
    };
    let tips: Vec<_> = [50, 100, 200, 400, 800].iter().map(|&n| tip(n)).collect();
    let diffs: Vec<f64> = tips.windows(2).map(|p| (p[1] - p[0]).norm()).collect();
    let orders: Vec<f64> = diffs.windows(2).map(|d| (d[0] / d[1]).log2()).collect();
    println!("tip differences between N and 2N (m): {diffs:?}; observed orders: {orders:.3?}");
    for p in &orders {
        assert!((p - 2.0).abs() < 0.1, "observed order {p}");
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// Swapping the LM_t and LM_b activations mirrors the arm: `y → −y`, `θ → −θ`.
    #[test]
    fn swapping_top_and_bottom_muscles_mirrors_the_shape(
        top in profile(40), bottom in profile(40), tm in profile(40)
    ) {
        let e = energy(40);
        let a = Activations::from_profiles(&[top, bottom, tm]).unwrap();
        let eq = solve(&e, &a).unwrap();
        let mirrored = solve(&e, &a.swapped(LM_TOP, LM_BOTTOM)).unwrap();
        for (p, m) in eq.poses.iter().zip(&mirrored.poses) {
            prop_assert!((p.x - m.x).abs() < 1e-14 && (p.y + m.y).abs() < 1e-14 && (p.theta + m.theta).abs() < 1e-12);
        }
    }

    /// At the returned strains, `P` recomputed by the element's energy (all three
    /// components) vanishes to round-off, and the eigenvalues of `Q` recomputed there are
    /// positive: every element rests at a strict minimum of `W` (Propositions 2 and 3).
    #[test]
    fn random_activations_reach_a_stable_equilibrium(top in profile(30), bottom in profile(30), tm in profile(30)) {
        let e = energy(30);
        let a = Activations::from_profiles(&[top, bottom, tm]).unwrap();
        let eq = solve(&e, &a).unwrap();
        let (mut worst_p, mut least_eigenvalue) = (0.0f64, f64::INFINITY);
        for (j, w) in eq.strains.iter().enumerate() {
            let el = e.element(j);
            let (p, q) = el.stress_and_stiffness(w, a.element(j));
            // Dimensionless: forces over EA, the couple over EA φ; Q as S Q S / EA with
            // S = diag(1, 1, 1/φ) (the strains ν1, ν2, φ κ).
            let (ea, r) = (el.elastic.ea, el.section.radius);
            let residual = (p.x.abs() / ea).max(p.y.abs() / ea).max(p.z.abs() / (ea * r));
            worst_p = worst_p.max(residual);
            prop_assert!(residual <= 2e-13, "element {j}: P = {p:?}, scaled residual {residual:e}");
            let s = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 1.0 / r));
            let scaled = s * q * s / ea;
            let lowest = scaled.symmetric_eigenvalues().min();
            least_eigenvalue = least_eigenvalue.min(lowest);
            prop_assert!(lowest > 0.0, "element {j}: Q not positive definite, eigenvalue {lowest:e}");
        }
        println!("observed: scaled residual {worst_p:.3e}, least scaled eigenvalue of Q {least_eigenvalue:.3}");
    }

    /// `∂w/∂α = −Q⁻¹ ∂P/∂α` agrees with central differences of the solve.
    #[test]
    fn strain_sensitivity_matches_finite_differences(top in profile(20), bottom in profile(20), tm in profile(20), j in 0usize..20, m in 0usize..3) {
        let e = energy(20);
        let a = Activations::from_profiles(&[top, bottom, tm]).unwrap();
        let eq = solve(&e, &a).unwrap();
        prop_assume!(!e.element(j).near_kink(&eq.strains[j], 1e-3));
        let sens = eq.sensitivity(&e).get(j, m);
        let h = 1e-6;
        let at = |d: f64| {
            let mut b = a.clone();
            let v = (a.get(m, j) + d).clamp(0.0, 1.0);
            b.set(m, j, v).unwrap();
            (v, solve(&e, &b).unwrap().strains[j].to_vector())
        };
        let ((va, wa), (vb, wb)) = (at(h), at(-h));
        let fd = (wa - wb) / (va - vb);
        let r = e.arm().section(j).radius;
        let scale = nalgebra::Vector3::new(1.0, 1.0, r);
        prop_assert!(((fd - sens).component_mul(&scale)).amax() < 1e-6, "fd {fd} analytic {sens}");
    }
}

#[test]
fn transverse_muscle_alone_never_bends() {
    let eq = solve(&energy(50), &uniform(0.0, 0.0, 0.6, 50)).unwrap();
    assert!(eq.poses.iter().all(|p| p.y == 0.0 && p.theta == 0.0));
}

#[test]
fn activations_of_the_wrong_shape_are_an_error_not_a_panic() {
    let err = solve(&energy(10), &Activations::zeros(3, 11)).unwrap_err();
    assert!(err.to_string().contains("11 elements"), "{err}");
}

proptest! {
    #![proptest_config(config(16))]

    /// Re-solving only the elements whose activations changed gives bit-for-bit the
    /// fresh solve: each element's equilibrium depends on its own activations only.
    #[test]
    fn reusing_unchanged_elements_gives_exactly_the_fresh_solve(
        before in profile(60), after in profile(60), changed in prop::collection::vec(any::<bool>(), 20)
    ) {
        let e = energy(20);
        let a = Activations::from_element_major(3, before).unwrap();
        let mixed: Vec<f64> = (0..60)
            .map(|i| if changed[i / 3] { after[i] } else { a.as_slice()[i] })
            .collect();
        let b = Activations::from_element_major(3, mixed).unwrap();
        let previous = solve(&e, &a).unwrap();
        let reused = solve_reusing(&e, &b, &a, &previous).unwrap();
        let fresh = solve(&e, &b).unwrap();
        prop_assert_eq!(&reused.strains, &fresh.strains);
        prop_assert_eq!(&reused.poses, &fresh.poses);
        prop_assert_eq!(&reused.residuals, &fresh.residuals);
        prop_assert_eq!(&reused.stiffness, &fresh.stiffness);
        prop_assert_eq!(&reused.indefinite_elements, &fresh.indefinite_elements);
        prop_assert!(reused.iterations <= fresh.iterations);
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// The lockstep solver (elements in SIMD lanes, refilled as they finish) gives bit for
    /// bit the one-element solver's strains, residuals, stiffness, iteration counts and
    /// failures, for any mix of activations and any number of lanes.
    #[test]
    fn lockstep_solves_equal_the_scalar_solves_bit_for_bit(
        values in prop::collection::vec(activation(), 3 * 37), strong in any::<bool>()
    ) {
        let muscles = if strong {
            MuscleParameters { lm_max_stress: 20.0 * MuscleParameters::default().lm_max_stress, ..MuscleParameters::default() }
        } else {
            MuscleParameters::default()
        };
        let e = energy_with(37, &muscles);
        let a = Activations::from_element_major(3, values).unwrap();
        let options = NewtonOptions::default();
        let jobs: Vec<_> = (0..37).map(|j| (e.element(j), a.element(j))).collect();
        let scalar: Vec<_> = jobs.iter().map(|(el, u)| solve_element(el, u, &options)).collect();
        prop_assert_eq!(&solve_elements::<16>(&jobs, &options), &scalar);
        prop_assert_eq!(&solve_elements::<8>(&jobs, &options), &scalar);
        prop_assert_eq!(&solve_elements::<3>(&jobs, &options), &scalar);
    }
}

proptest! {
    #![proptest_config(config(128))]

    /// Solving many element stiffnesses at once, eight to a set of lanes, gives each
    /// `solve_stiffness` bit for bit: for any count (a partial last set), and for
    /// indefinite matrices (the one-matrix fallback).
    #[test]
    fn stiffness_solves_in_lanes_equal_the_one_matrix_solves_bit_for_bit(
        entries in prop::collection::vec(prop::array::uniform9(-2.0..2.0f64), 0..20)
    ) {
        let q: Vec<Matrix3<f64>> = entries
            .iter()
            .map(|e| {
                let a = Matrix3::from_row_slice(e);
                // Symmetric; positive definite unless the shift is small.
                a.transpose() * a + Matrix3::identity() * (e[0] - 0.5)
            })
            .collect();
        let b: Vec<Vector3<f64>> =
            entries.iter().map(|e| Vector3::new(e[8], e[3] - e[1], 1.0)).collect();
        let lanes = solve_stiffnesses(&q, &b);
        for j in 0..q.len() {
            let one = solve_stiffness(&q[j], &b[j]);
            prop_assert_eq!(lanes[j].map(f64::to_bits), one.map(f64::to_bits), "matrix {}", j);
        }
    }

    /// The sensitivity `∂w_j/∂α_mj = −Q_j⁻¹ ∂P_j/∂α_mj`, computed in lanes, is the one-element
    /// solve of each column, bit for bit.
    #[test]
    fn sensitivity_columns_are_the_one_element_solves_bit_for_bit(
        top in profile(19), bottom in profile(19), tm in profile(19)
    ) {
        let e = energy(19);
        let eq = solve(&e, &Activations::from_profiles(&[top, bottom, tm]).unwrap()).unwrap();
        let sens = eq.sensitivity(&e);
        for j in 0..19 {
            for k in 0..3 {
                let rhs = e.element(j).muscle_stress(&eq.strains[j], k);
                let one = -solve_stiffness(&eq.stiffness[j], &rhs);
                prop_assert_eq!(sens.get(j, k).map(f64::to_bits), one.map(f64::to_bits));
            }
        }
    }
}

/// The element solves start where a fibre shortened by a tenth would put them, not at
/// rest (where the Hill curve is flat and a Newton step overshoots the muscles' pull):
/// over 1000 elements with activations uniform in [0, 1], ≤ 3.6 Newton iterations each
/// on average and never more than 5 (observed 3.41 and 4; with the slope taken at rest
/// 4.15 and 6).
#[test]
fn the_start_point_brings_random_elements_to_equilibrium_in_few_newton_iterations() {
    let e = energy(100);
    let mut rng = test_support::Lcg(42);
    let (mut total, mut most) = (0, 0);
    for _ in 0..10 {
        for j in 0..100 {
            let u = [rng.next_unit(), rng.next_unit(), rng.next_unit()];
            let s = solve_element(&e.element(j), &u, &NewtonOptions::default()).unwrap();
            (total, most) = (total + s.iterations, most.max(s.iterations));
        }
    }
    let mean = total as f64 / 1000.0;
    assert!(mean <= 3.6 && most <= 5, "mean {mean}, most {most}");
}
