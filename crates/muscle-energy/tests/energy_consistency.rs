//! Property tests of the stored energy: the analytic derivatives are the derivatives.

use muscle_energy::{
    LM_BOTTOM, LM_TOP, Longitudinal, Muscle, MuscleParameters, Side, TM, Transverse,
};
use proptest::prelude::*;
use rod_kinematics::{Arm, Strain};
use test_support::{config, energy, strategies};

/// A random element of the paper's arm (N = 100), a strain it can reach (`ν1 ∈ [0.5,
/// 1.7]`, `|ν2| ≤ 0.05`, `|φ κ| ≤ 1.2`) and random activations.
fn case() -> impl Strategy<Value = (usize, Strain, [f64; 3])> {
    (0usize..100).prop_flat_map(|j| {
        let u = [0.0..=1.0f64, 0.0..=1.0, 0.0..=1.0];
        (Just(j), strategies::strain(&test_support::arm(100), j, 0.5..1.7, 0.05, 1.2), u)
    })
}

/// Central difference step per strain component: relative to the scale of each.
fn step(k: usize, radius: f64) -> f64 {
    if k == 2 { 1e-6 / radius } else { 1e-6 }
}

fn shift(w: &Strain, k: usize, h: f64) -> Strain {
    let mut v = w.to_vector();
    v[k] += h;
    Strain::from_vector(&v)
}

proptest! {
    #![proptest_config(config(256))]

    /// `P = ∂W/∂w` and `Q = ∂P/∂w` agree with central differences to 2e-9 of the
    /// element's elastic scale (observed 5e-10), wherever no fibre is within 1e-4 of a kink.
    #[test]
    fn stress_and_stiffness_are_the_gradient_and_hessian_of_the_energy((j, w, u) in case()) {
        let e = energy(100);
        let el = e.element(j);
        prop_assume!(!el.near_kink(&w, 1e-4));
        let (p, q) = el.stress_and_stiffness(&w, &u);
        let r = el.section.radius;
        // Scales: force ~ EA, couple ~ EA φ, stiffness entries accordingly.
        let scale = [el.elastic.ea, el.elastic.ea, el.elastic.ea * r];
        let (mut worst_p, mut worst_q) = (0.0f64, 0.0f64);
        for k in 0..3 {
            let h = step(k, r);
            let fd = (el.energy(&shift(&w, k, h), &u) - el.energy(&shift(&w, k, -h), &u)) / (2.0 * h);
            worst_p = worst_p.max((fd - p[k]).abs() / scale[k]);
            prop_assert!((fd - p[k]).abs() <= 2e-9 * scale[k], "P[{k}]: fd {fd} analytic {}", p[k]);
            let fd_col = (el.stress(&shift(&w, k, h), &u) - el.stress(&shift(&w, k, -h), &u)) / (2.0 * h);
            for i in 0..3 {
                let s = scale[i] * if k == 2 { r } else { 1.0 };
                worst_q = worst_q.max((fd_col[i] - q[(i, k)]).abs() / s);
                prop_assert!((fd_col[i] - q[(i, k)]).abs() <= 2e-9 * s,
                    "Q[{i},{k}]: fd {} analytic {}", fd_col[i], q[(i, k)]);
            }
        }
        println!("observed: P {worst_p:.1e}, Q {worst_q:.1e} of the elastic scale");
    }

    /// `∂P/∂u^m = ∂W^m/∂w`, and `W` is affine in every activation with slope `W^m`.
    #[test]
    fn activation_derivative_of_stress_is_the_muscle_stress((j, w, u) in case()) {
        let e = energy(100);
        let el = e.element(j);
        for m in 0..3 {
            let mut hi = u;
            hi[m] = 1.0;
            let mut lo = u;
            lo[m] = 0.0;
            let dp = el.stress(&w, &hi) - el.stress(&w, &lo);
            let expect = el.muscle_stress(&w, m);
            prop_assert!((dp - expect).norm() <= 1e-12 * el.elastic.ea);
            let dw = el.energy(&w, &hi) - el.energy(&w, &lo);
            prop_assert!((dw - el.muscle_energy(&w, m)).abs() <= 1e-12 * el.elastic.ea);
        }
    }

    /// Proposition 1 with Table II: each muscle's force and couple are
    /// `u ∂W^m/∂w`, i.e. `n^LM = |n| a`, `m^LM = ∓φ_LM |n|`, `n^TM = −|n| a`, `m^TM = 0`,
    /// with `|n| = n_max A^m f_l(ν^m) u` (eq. (5)).
    #[test]
    fn muscle_forces_match_table_ii((j, w, u) in case()) {
        let e = energy(100);
        let el = e.element(j);
        let arm = Arm::default();
        let sec = arm.section(j);
        let phi_lm = 2.0 * sec.radius / 3.0;
        let curve = muscle_energy::ForceLength::hill_cubic();
        let p = MuscleParameters::default();
        let n_top = p.lm_max_stress * sec.area / 9.0 * curve.force(w.nu1 - phi_lm * w.kappa) * u[LM_TOP];
        let n_bot = p.lm_max_stress * sec.area / 9.0 * curve.force(w.nu1 + phi_lm * w.kappa) * u[LM_BOTTOM];
        let n_tm = p.tm_max_stress * sec.area / 12.0 * curve.force(2.0 - w.nu1) * u[TM];
        let tol = 1e-12 * el.elastic.ea;
        let top = el.muscle_stress(&w, LM_TOP) * u[LM_TOP];
        prop_assert!((top.x - n_top).abs() <= tol && top.y == 0.0 && (top.z + phi_lm * n_top).abs() <= tol * sec.radius);
        let bot = el.muscle_stress(&w, LM_BOTTOM) * u[LM_BOTTOM];
        prop_assert!((bot.x - n_bot).abs() <= tol && bot.y == 0.0 && (bot.z - phi_lm * n_bot).abs() <= tol * sec.radius);
        let tm = el.muscle_stress(&w, TM) * u[TM];
        prop_assert!((tm.x + n_tm).abs() <= tol && tm.y == 0.0 && tm.z == 0.0);
    }
}

#[test]
fn muscles_carry_the_names_and_levers_of_table_ii() {
    let sec = Arm::default().section(0);
    let top = Longitudinal::table_ii(Side::Top, 19_890.0);
    let bottom = Longitudinal::table_ii(Side::Bottom, 19_890.0);
    assert_eq!(top.name(), "lm_top");
    assert_eq!(bottom.name(), "lm_bottom");
    assert_eq!(Transverse::table_ii(13_260.0).name(), "tm");
    assert!((top.lever(&sec) - 2.0 * sec.radius / 3.0).abs() < 1e-15 * sec.radius);
    assert_eq!(bottom.lever(&sec), -top.lever(&sec));
    assert!((top.fiber(&sec).capacity / (19_890.0 * sec.area / 9.0) - 1.0).abs() < 1e-14);
}

#[test]
fn rest_state_stores_no_elastic_energy_and_carries_no_stress_without_activation() {
    let e = energy(100);
    for j in [0, 50, 99] {
        let el = e.element(j);
        assert_eq!(el.energy(&Strain::REST, &[0.0; 3]), 0.0);
        assert_eq!(el.stress(&Strain::REST, &[0.0; 3]), nalgebra::Vector3::zeros());
    }
}
