//! The 3D reach's adjoint gradient and Hessian against central differences of `J` and of
//! the gradient.

use bilevel_opt::spatial::{SpatialProblem, SpatialReach};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use rod_kinematics::spatial::SpatialArm;
use test_support::config;

const ELEMENTS: usize = 10;

fn energy() -> SpatialEnergy {
    let arm = SpatialArm { elements: ELEMENTS, ..SpatialArm::coomm() };
    SpatialEnergy::preset_on(Preset::Coomm, arm).unwrap()
}

/// Activations of the 7 COOMM groups strictly inside (0.05, 0.45): ±h stays feasible and
/// the fibres stay on the smooth part of their force–length curve.
fn activations() -> impl Strategy<Value = Activations> {
    prop::collection::vec(0.05..0.45f64, 7 * ELEMENTS)
        .prop_map(|v| Activations::from_element_major(7, v).unwrap())
}

fn target() -> impl Strategy<Value = [f64; 3]> {
    (0.02..0.18f64, -0.1..0.1f64, -0.1..0.1f64).prop_map(|(x, y, z)| [x, y, z])
}

fn shifted(a: &Activations, i: usize, d: f64) -> Activations {
    let mut v = a.as_slice().to_vec();
    v[i] += d;
    Activations::from_element_major(a.muscles(), v).unwrap()
}

fn problem(target: [f64; 3], frame: Option<Matrix3<f64>>) -> SpatialProblem {
    let mut reach = SpatialReach::paper(target).unwrap();
    if let Some(q) = frame {
        reach = reach.with_orientation(q, 1e2).unwrap();
    }
    SpatialProblem::new(energy(), reach).unwrap()
}

/// The worst `|adjoint − fd| / (|adjoint| + 1e-3 g_max)` over the components.
fn gradient_error(p: &SpatialProblem, a: &Activations) -> f64 {
    let eval = p.evaluate(a).unwrap();
    let scale = eval.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    let mut worst = 0.0f64;
    for i in 0..a.as_slice().len() {
        let fd = test_support::central_difference_4(1e-4, |d| {
            p.cost(&shifted(a, i, d)).unwrap().0.total
        });
        worst = worst.max((fd - eval.gradient[i]).abs() / (eval.gradient[i].abs() + 1e-3 * scale));
    }
    worst
}

proptest! {
    #![proptest_config(config(16))]

    /// `∂(J_r(φ)ᵀ b)/∂φ` equals central differences of `J_r(φ)ᵀ b`, at small angles (the
    /// series branch) and large ones.
    #[test]
    fn left_jacobian_derivative_equals_central_differences(
        phi in prop::array::uniform3(-1.5..1.5f64), b in prop::array::uniform3(-1.0..1.0f64), tiny in 1e-4..1.0f64,
    ) {
        use bilevel_opt::spatial::hessian::left_jacobian_derivative;
        use rod_kinematics::spatial::rotation::right_jacobian;
        let b = Vector3::from(b);
        for phi in [Vector3::from(phi), Vector3::from(phi) * (tiny * 1e-2)] {
            let d = left_jacobian_derivative(&phi, &b);
            for k in 0..3 {
                // Fourth-order differences with h = 1e-4: rod-kinematics' J_r takes
                // (1 − cos θ)/θ² as written, whose round-off a smaller step would amplify.
                let h = 1e-4;
                let f = |t: f64| right_jacobian(&(phi + Vector3::ith(k, t))).transpose() * b;
                let fd = (f(-2.0 * h) - f(2.0 * h) + (f(h) - f(-h)) * 8.0) / (12.0 * h);
                // Observed ≤ 4.1e-10 (16 cases).
                prop_assert!((fd - d.column(k)).norm() <= 2e-9, "φ = {phi}: {fd} vs {}", d.column(k));
            }
        }
    }

    /// `∂J/∂α` of the costate sweep equals central differences of `J` through the 3D
    /// statics, for the tip position alone and with the orientation term.
    #[test]
    fn adjoint_gradient_equals_central_differences_of_the_cost(
        a in activations(), t in target(), axis in prop::array::uniform3(-1.0..1.0f64), angle in 0.1..2.5f64,
    ) {
        let worst = gradient_error(&problem(t, None), &a);
        // Observed ≤ 5.3e-9 (16 cases).
        prop_assert!(worst <= 2e-8, "position: {worst:e}");
        let frame = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis) + Vector3::new(0.0, 0.0, 1e-3)), angle);
        let worst = gradient_error(&problem(t, Some(*frame.matrix())), &a);
        prop_assert!(worst <= 2e-8, "with orientation: {worst:e}");
    }

    /// `∇²J v` equals the central difference of the exact gradient along `v`, and the
    /// operator is symmetric: `uᵀ H v = vᵀ H u`.
    #[test]
    fn hessian_vector_products_equal_differences_of_the_gradient(
        a in activations(), t in target(),
        v in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
        u in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
    ) {
        let frame = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.7);
        let p = problem(t, Some(*frame.matrix()));
        let eval = p.evaluate(&a).unwrap();
        let h = p.hessian(&eval);
        let hv = h.apply(&v);
        let step = 1e-4;
        let moved = |s: f64| {
            let x: Vec<f64> = a.as_slice().iter().zip(&v).map(|(x, d)| x + s * d * 0.1).collect();
            p.evaluate(&Activations::from_element_major(7, x).unwrap()).unwrap().gradient
        };
        let (gp, gm) = (moved(step), moved(-step));
        let scale = hv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0f64;
        for i in 0..hv.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * step * 0.1);
            worst = worst.max((fd - hv[i]).abs() / (hv[i].abs() + 1e-3 * scale));
        }
        // Observed ≤ 5.8e-8 (16 cases).
        prop_assert!(worst <= 2e-7, "Hv vs differences of the gradient: {worst:e}");
        let (uhv, vhu) = (
            u.iter().zip(&hv).map(|(a, b)| a * b).sum::<f64>(),
            v.iter().zip(&h.apply(&u)).map(|(a, b)| a * b).sum::<f64>(),
        );
        prop_assert!((uhv - vhu).abs() <= 1e-7 * (uhv.abs() + vhu.abs()), "{uhv:e} vs {vhu:e}");
    }

    /// The preconditioner's rows are `√μ_tip ∂r_N/∂α` (and `√(2μ_Q) ∂θ_N/∂α`): the first
    /// three against central differences of the static tip.
    #[test]
    fn hessian_rows_are_the_scaled_tip_jacobian(a in activations(), t in target()) {
        let p = problem(t, None);
        let h = p.hessian(&p.evaluate(&a).unwrap());
        let (k, rows) = h.rows();
        prop_assert_eq!(k, 3);
        let n = a.as_slice().len();
        let root = p.task().mu_tip.sqrt();
        let scale = rows.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0f64;
        for i in (0..n).step_by(3) {
            let tip = |d: f64| p.cost(&shifted(&a, i, d)).unwrap().1.tip().position;
            let fd = (tip(1e-5) - tip(-1e-5)) * (root / 2e-5);
            for c in 0..3 {
                worst = worst.max((fd[c] - rows[c * n + i]).abs() / scale);
            }
        }
        // Observed ≤ 2.3e-10 (16 cases).
        prop_assert!(worst <= 1e-9, "rows vs differences of the tip: {worst:e}");
    }

    /// The same on the `cdc2021` preset, whose fibres follow the seed's linear laws.
    #[test]
    fn hessian_vector_products_of_the_linear_law_preset_equal_differences_of_the_gradient(
        a in prop::collection::vec(0.05..0.45f64, 5 * ELEMENTS), t in target(),
        v in prop::collection::vec(-1.0..1.0f64, 5 * ELEMENTS),
    ) {
        let arm = SpatialArm { elements: ELEMENTS, ..SpatialArm::cdc2021() };
        let energy = SpatialEnergy::preset_on(Preset::Cdc2021, arm).unwrap();
        let p = SpatialProblem::new(energy, SpatialReach::paper(t).unwrap()).unwrap();
        let a = Activations::from_element_major(5, a).unwrap();
        let hv = p.hessian(&p.evaluate(&a).unwrap()).apply(&v);
        let moved = |s: f64| {
            let x: Vec<f64> = a.as_slice().iter().zip(&v).map(|(x, d)| x + s * d).collect();
            p.evaluate(&Activations::from_element_major(5, x).unwrap()).unwrap().gradient
        };
        let step = 1e-5;
        let (gp, gm) = (moved(step), moved(-step));
        let scale = hv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0f64;
        for i in 0..hv.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * step);
            worst = worst.max((fd - hv[i]).abs() / (hv[i].abs() + 1e-3 * scale));
        }
        // Observed ≤ 5.1e-8 (16 cases).
        prop_assert!(worst <= 2e-7, "Hv vs differences of the gradient: {worst:e}");
    }
}
