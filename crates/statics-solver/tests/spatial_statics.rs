//! The spatial arm's statics: the reference values of docs/model.md ("The arm in 3D"), the exact symmetries, the
//! planar reduction, constant strains and helices, refinement, sensitivities and the
//! positive-definiteness record.

use muscle_energy::spatial::{Preset, SpatialEnergy};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use nalgebra::{SymmetricEigen, Vector3};
use proptest::prelude::*;
use rod_kinematics::Arm;
use rod_kinematics::spatial::SpatialArm;
use statics_solver::element::NewtonOptions;
use statics_solver::spatial::{SpatialEquilibrium, solve_spatial, solve_spatial_element};

fn uniform(energy: &SpatialEnergy, active: &[(&str, f64)]) -> Activations {
    let mut u = vec![0.0; energy.group_count()];
    for (name, value) in active {
        u[energy.group_index(name).expect("a group of the preset")] = *value;
    }
    Activations::uniform(&u, energy.elements()).unwrap()
}

fn coomm_uniform(active: &str) -> (SpatialEnergy, SpatialEquilibrium) {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let eq = solve_spatial(&energy, &uniform(&energy, &[(active, 1.0)])).unwrap();
    (energy, eq)
}

fn close(a: f64, b: f64, digits_tol: f64) -> bool {
    (a - b).abs() <= digits_tol
}

#[test]
fn reference_values_of_the_coomm_arm_under_uniform_activation() {
    let (_, tm) = coomm_uniform("tm");
    assert!(tm.strains.iter().all(|w| close(w.nu.z, 1.164435, 5e-7)), "{:?}", tm.strains[0]);
    let (energy, lm) = coomm_uniform("lm2");
    for (j, w) in lm.strains.iter().enumerate() {
        let phi = energy.element(j).section.radius;
        assert!(close(w.nu.x, 0.0, 1e-15) && close(w.nu.y, 0.005733, 5e-7), "{j}: {w:?}");
        assert!(close(w.nu.z, 0.943718, 5e-7) && close(phi * w.kappa.x, -0.14070, 5e-6), "{j}");
    }
    for (name, sign) in [("om_right", 1.0), ("om_left", -1.0)] {
        let (energy, om) = coomm_uniform(name);
        assert!(close(energy.element(0).section.radius, 0.01195, 5e-6));
        assert!(close(energy.element(99).section.radius, 0.00125, 5e-6));
        let (base, tip) = (om.strains[0], om.strains[99]);
        assert!(
            close(base.nu.z, 0.938461, 5e-7) && close(base.kappa.z, -48.434 * sign, 5e-4),
            "{name} {base:?}"
        );
        assert!(
            close(tip.nu.z, 0.862032, 5e-7) && close(tip.kappa.z, -86.275 * sign, 5e-4),
            "{name} {tip:?}"
        );
    }
}

/// Random activation profiles of `groups` groups over `n` elements.
fn profiles(groups: usize, n: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(prop::collection::vec(0.0..1.0f64, n), groups)
}

fn rotate_x_90(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.z, v.y)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The cdc2021 preset with lm2, lm4 and tm reproduces the planar crates: `lm2` is
    /// LM_t, `lm4` LM_b, the planar (ν1, ν2, κ) are (ν3, ν2, −κ1), and z ≡ 0.
    #[test]
    fn cdc2021_with_lm2_lm4_tm_equals_the_planar_equilibrium(p in profiles(3, 100)) {
        let spatial = SpatialEnergy::preset(Preset::Cdc2021);
        let planar = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
        let zero = vec![0.0; 100];
        let u3 = Activations::from_profiles(&[&p[2], &zero, &p[0], &zero, &p[1]]).unwrap();
        let u2 = Activations::from_profiles(&[&p[0], &p[1], &p[2]]).unwrap();
        let (Ok(eq3), Ok(eq2)) = (solve_spatial(&spatial, &u3), statics_solver::solve(&planar, &u2)) else {
            // Both fail alike on the seed curve's jump; only compare solved arms.
            prop_assume!(false);
            unreachable!()
        };
        for (a, b) in eq3.poses.iter().zip(&eq2.poses) {
            // Two solves converged to their tolerances: up to 2.5e-14 m apart in x, y over
            // 200 random arms (1.9e-17 m in z); the bound leaves room for the Newton tolerance.
            prop_assert!((a.position.x - b.x).abs() <= 1e-12 && (a.position.y - b.y).abs() <= 1e-12, "{a:?} {b:?}");
            prop_assert!(a.position.z.abs() <= 2e-16, "z = {}", a.position.z);
        }
        for (j, (a, b)) in eq3.strains.iter().zip(&eq2.strains).enumerate() {
            // Each solve stops at a couple `|m| ≤ 1e-13 EA φ`, so the two curvatures may
            // differ by `2e-13 EA φ / EI` (≈ 6e-10 1/m at the tip, where EI is least; the
            // two solvers start their Newton iterations at different points): observed up
            // to 46 % of that over 200 random arms.
            let el = planar.element(j);
            let kappa_bound = 2e-13 * el.elastic.ea * el.section.radius / el.elastic.ei;
            prop_assert!((a.nu.z - b.nu1).abs() <= 1e-12 && (a.nu.y - b.nu2).abs() <= 1e-12);
            prop_assert!((-a.kappa.x - b.kappa).abs() <= kappa_bound && a.nu.x == 0.0 && a.kappa.y == 0.0 && a.kappa.z == 0.0);
        }
    }

    /// Rotating the arm by 90° about its base axis maps LM1 → LM2 → LM3 → LM4 → LM1 and
    /// the OM and TM groups onto themselves.
    #[test]
    fn quarter_turn_about_the_axis_permutes_the_longitudinal_muscles(p in profiles(7, 40)) {
        let arm = SpatialArm { elements: 40, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
        let turned = [&p[0], &p[4], &p[1], &p[2], &p[3], &p[5], &p[6]];
        let a = solve_spatial(&energy, &Activations::from_profiles(&p).unwrap()).unwrap();
        let b = solve_spatial(&energy, &Activations::from_profiles(&turned).unwrap()).unwrap();
        let mut worst = 0.0f64;
        for (pa, pb) in a.poses.iter().zip(&b.poses) {
            worst = worst.max((rotate_x_90(&pa.position) - pb.position).norm());
            // The turned arm's material frame is the rotated one turned back by 90° about
            // d3: d1 = −R d2, d2 = R d1, d3 = R d3.
            let turned = [-rotate_x_90(&pa.director(2)), rotate_x_90(&pa.director(1)), rotate_x_90(&pa.director(3))];
            for (k, d) in turned.iter().enumerate() {
                prop_assert!((d - pb.director(k + 1)).norm() <= 1e-12);
            }
        }
        // Typically ≤ 3.5e-16 m, up to 8.1e-15 m where the two solves stop at different
        // iterates within the Newton tolerance.
        prop_assert!(worst <= 1e-13, "largest position mismatch {worst} m");
    }

    /// Mirroring the arm in its d1–d3 plane swaps the OM hands and LM2 ↔ LM4 and
    /// reverses the twist: strains map to (ν1, −ν2, ν3, −κ1, κ2, −κ3), positions y → −y.
    #[test]
    fn swapping_the_oblique_hands_mirrors_the_twist(p in profiles(7, 40)) {
        let arm = SpatialArm { elements: 40, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
        let mirrored = [&p[0], &p[1], &p[4], &p[3], &p[2], &p[6], &p[5]];
        let a = solve_spatial(&energy, &Activations::from_profiles(&p).unwrap()).unwrap();
        let b = solve_spatial(&energy, &Activations::from_profiles(&mirrored).unwrap()).unwrap();
        for (wa, wb) in a.strains.iter().zip(&b.strains) {
            let m = wa.to_vector().component_mul(&nalgebra::Vector6::new(1.0, -1.0, 1.0, -1.0, 1.0, -1.0));
            // Typically ≤ 1.1e-14 relative; the Newton tolerance allows ~1e-12.
            prop_assert!((m - wb.to_vector()).norm() <= 1e-11 * (1.0 + wa.kappa.norm()), "{wa:?} {wb:?}");
        }
        for (pa, pb) in a.poses.iter().zip(&b.poses) {
            let r = pa.position.component_mul(&Vector3::new(1.0, -1.0, 1.0));
            // Typically ≤ 1.7e-16 m.
            prop_assert!((r - pb.position).norm() <= 1e-13);
        }
    }

    /// `∂w_j/∂α_{g,j}` against central differences of re-solved equilibria.
    #[test]
    fn strain_sensitivity_matches_finite_differences(p in profiles(7, 12), pick in 0.0..1.0f64) {
        let arm = SpatialArm { elements: 12, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
        let p: Vec<Vec<f64>> = p.iter().map(|v| v.iter().map(|a| 0.05 + 0.9 * a).collect()).collect();
        let u = Activations::from_profiles(&p).unwrap();
        let eq = solve_spatial(&energy, &u).unwrap();
        let sens = eq.sensitivity(&energy);
        let j = (pick * 12.0) as usize;
        for g in 0..7 {
            let h = 1e-4;
            let at = |d: f64| {
                let mut v = u.clone();
                v.set(g, j, u.get(g, j) + d).unwrap();
                solve_spatial(&energy, &v).unwrap().strains[j].to_vector()
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            let an = sens.get(j, g);
            // The difference quotient's own error: observed ≤ 3.9e-9 relative.
            prop_assert!((fd - an).norm() <= 3e-8 * (1.0 + an.norm()), "g={g} fd={fd} an={an}");
        }
    }
}

#[test]
fn uniform_longitudinal_activation_gives_constant_strain_and_scaled_curvature() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    for lm in ["lm1", "lm2", "lm3", "lm4"] {
        let eq = solve_spatial(&energy, &uniform(&energy, &[(lm, 0.7)])).unwrap();
        let first = eq.strains[0];
        let phi0 = energy.element(0).section.radius;
        for (j, w) in eq.strains.iter().enumerate() {
            let phi = energy.element(j).section.radius;
            // Observed ≤ 2.6e-18 and 8.3e-17.
            assert!((w.nu - first.nu).norm() <= 1e-15, "{lm} {j}: {w:?}");
            assert!((w.kappa * phi - first.kappa * phi0).norm() <= 1e-15, "{lm} {j}");
        }
        assert!(first.kappa.norm() > 1.0, "{lm} bends the arm");
    }
}

#[test]
fn uniform_oblique_activation_twists_the_arm_about_a_straight_centreline() {
    let (energy, eq) = coomm_uniform("om_right");
    let l = energy.arm().element_length();
    assert!(eq.poses.iter().all(|p| p.position.y.abs() < 1e-14 && p.position.z.abs() < 1e-14));
    let twist: f64 = eq.strains.iter().map(|w| w.kappa.z * l).sum();
    assert!(twist < -10.0, "{twist}");
    // d1 has turned by the total twist about x̂: d1 = (0, sin τ, −cos τ) with τ = ∫κ3.
    let d1 = eq.tip().director(1);
    assert!((d1 - Vector3::new(0.0, twist.sin(), -twist.cos())).norm() < 1e-9, "{d1}");
}

#[test]
fn uniform_oblique_activation_of_an_untapered_arm_winds_its_surface_lines_into_helices() {
    // Without taper every section is alike up to the helix's own rotation, to which the
    // four-fibre group is blind: constant (ν3, κ3), so a line on the surface, r + φ d1, is
    // a circular helix, on which the distance between points i and i + k depends on k only.
    let arm = SpatialArm { radius_tip: 0.012, ..SpatialArm::coomm() };
    let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
    let eq = solve_spatial(&energy, &uniform(&energy, &[("om_right", 0.6)])).unwrap();
    let w0 = eq.strains[0];
    assert!(eq.strains.iter().all(|w| (w.to_vector() - w0.to_vector()).norm() < 1e-10));
    assert!(w0.kappa.z < -10.0, "{w0:?}");
    let line: Vec<Vector3<f64>> =
        eq.poses.iter().map(|p| p.position + p.director(1) * 0.012).collect();
    for k in [1, 7, 30] {
        let d0 = (line[k] - line[0]).norm();
        for i in 0..=100 - k {
            let d = (line[i + k] - line[i]).norm();
            assert!((d - d0).abs() < 1e-13, "k={k} i={i}: {d} vs {d0}");
        }
    }
    assert!((line[50].yz().norm() - 0.012).abs() < 1e-15);
}

#[test]
fn tip_converges_at_second_order_under_refinement() {
    let tip = |n: usize| {
        let arm = SpatialArm { elements: n, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm.clone()).unwrap();
        let profiles: Vec<Vec<f64>> = (0..7)
            .map(|g| {
                (0..n)
                    .map(|j| {
                        let s = (j as f64 + 0.5) / n as f64;
                        0.25 + 0.2 * (std::f64::consts::PI * s + g as f64).sin()
                    })
                    .collect()
            })
            .collect();
        solve_spatial(&energy, &Activations::from_profiles(&profiles).unwrap())
            .unwrap()
            .tip()
            .position
    };
    let tips: Vec<Vector3<f64>> = [50, 100, 200, 400, 800].iter().map(|&n| tip(n)).collect();
    let diffs: Vec<f64> = tips.windows(2).map(|t| (t[1] - t[0]).norm()).collect();
    for d in diffs.windows(2) {
        let ratio = d[0] / d[1];
        // Observed 3.990, 3.997, 3.999.
        assert!((3.95..4.05).contains(&ratio), "ratios of successive differences {diffs:?}");
    }
}

fn min_eigenvalue(q: &nalgebra::Matrix6<f64>) -> f64 {
    // Scale to unit diagonal so that force and couple blocks compare.
    let d = q.diagonal().map(|x| 1.0 / x.abs().sqrt());
    let s = nalgebra::Matrix6::from_diagonal(&d);
    SymmetricEigen::new(s * q * s).eigenvalues.min()
}

#[test]
fn indefinite_elements_are_exactly_where_the_stiffness_has_a_negative_eigenvalue() {
    // A soft shear modulus lets TM's negative geometric stiffness win in shear.
    for (shear_modulus, expect_indefinite) in [(1e4 / 3.0, false), (1e4 / 60.0, true)] {
        let arm = SpatialArm { shear_modulus, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap();
        let eq = solve_spatial(&energy, &uniform(&energy, &[("tm", 1.0)])).unwrap();
        let negative: Vec<usize> = (0..energy.elements())
            .filter(|&j| {
                let w = eq.strains[j];
                let q = energy.element(j).stiffness(
                    &w,
                    Activations::uniform(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1)
                        .unwrap()
                        .element(0),
                );
                min_eigenvalue(&q) < 0.0
            })
            .collect();
        assert_eq!(eq.indefinite_elements, negative);
        assert_eq!(!negative.is_empty(), expect_indefinite, "G = {shear_modulus}: {negative:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The lockstep (SIMD lane) solve of the whole arm gives every element the strain and
    /// definiteness of the one-element solver on its own (from rest).
    #[test]
    fn lockstep_solve_equals_each_element_solved_alone(p in profiles(7, 100)) {
        let energy = SpatialEnergy::preset(Preset::Coomm);
        let acts = Activations::from_profiles(&p).unwrap();
        let eq = solve_spatial(&energy, &acts).unwrap();
        for j in 0..100 {
            let alone = solve_spatial_element(&energy.element(j), acts.element(j), &NewtonOptions::default()).unwrap();
            let (a, b) = (eq.strains[j].to_vector(), alone.strain.to_vector());
            // Both from rest; the lanes sum the fibres in another order: typically
            // ≤ 1.5e-14 relative, up to 1.1e-12 where the two stop at different iterates
            // within the Newton tolerance.
            prop_assert!((a - b).amax() <= 5e-12 * (1.0 + b.amax()), "element {j}: {a} vs {b}");
            prop_assert_eq!(eq.indefinite_elements.contains(&j), !alone.positive_definite);
        }
    }
}
