//! The 3D grasp of a cylinder: its adjoint gradient and Hessian against differences,
//! the optimum's first-order conditions, COOMM's grasp on the `coomm` arm, an object out
//! of reach, and bad objects.

use bilevel_opt::spatial::{
    Cylinder, SpatialGrasp, SpatialProblem, SpatialSolution, optimize_spatial,
};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::Vector3;
use proptest::prelude::*;
use rod_kinematics::spatial::SpatialArm;
use std::sync::OnceLock;
use test_support::config;

const ELEMENTS: usize = 10;

fn coomm(elements: usize) -> SpatialEnergy {
    SpatialEnergy::preset_on(Preset::Coomm, SpatialArm { elements, ..SpatialArm::coomm() }).unwrap()
}

/// COOMM's grasp at N = 100 with the default weights and the turn term, solved once.
fn coomm_optimum() -> &'static (SpatialProblem<SpatialGrasp>, SpatialSolution) {
    static CELL: OnceLock<(SpatialProblem<SpatialGrasp>, SpatialSolution)> = OnceLock::new();
    CELL.get_or_init(|| {
        let grasp = SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).unwrap();
        let p = SpatialProblem::new(coomm(100), grasp).unwrap();
        let s = optimize_spatial(&p, &SpatialGrasp::optimizer_options()).unwrap();
        (p, s)
    })
}

/// The KKT residual recomputed from a fresh evaluation at `a`.
fn fresh_kkt(p: &SpatialProblem<SpatialGrasp>, a: &Activations) -> f64 {
    let e = p.evaluate(a).unwrap();
    let (l, upper) = (p.element_length(), p.upper_bounds());
    a.as_slice()
        .iter()
        .zip(&e.gradient)
        .zip(&upper)
        .map(|((&x, &g), &u)| ((x - g / l).clamp(0.0, u) - x).abs())
        .fold(0.0, f64::max)
}

#[test]
fn coomm_grasp_holds_the_cylinder_with_the_distal_arm_within_half_a_millimetre() {
    let (p, s) = coomm_optimum();
    let d = p.task().diagnostics(p.energy().arm(), &s.equilibrium.poses);
    eprintln!("{:?}\n{d:?}", s.report);
    assert!(s.report.converged, "{:?}", s.report);
    assert!(fresh_kkt(p, &s.activations) <= SpatialGrasp::TOLERANCE);
    assert!(d.max_penetration <= 5e-4, "{d:?}");
    assert!(d.contact_fraction >= 0.5, "{d:?}");
}

#[test]
fn feasible_perturbations_of_the_grasp_optimum_do_not_lower_the_cost() {
    let (p, s) = coomm_optimum();
    let x = s.activations.as_slice();
    let upper = p.upper_bounds();
    let mut state = 2024u64;
    for _ in 0..16 {
        let d: Vec<f64> = x
            .iter()
            .zip(&upper)
            .map(|(&a, &u)| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let r = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3;
                (a + r).clamp(0.0, u)
            })
            .collect();
        let (c, _) = p.cost(&Activations::from_element_major(7, d).unwrap()).unwrap();
        assert!(c.total >= s.cost.total - 1e-12, "{} < {}", c.total, s.cost.total);
    }
}

#[test]
fn a_cylinder_out_of_reach_reports_no_contact() {
    // 0.35 m from the base: the 0.2 m arm, stretched by its transverse muscles, stops
    // well short.
    let far = Cylinder::new([0.4, 0.1, 0.0], [0.0, 0.0, 1.0], 0.02, 0.2).unwrap();
    let p = SpatialProblem::new(coomm(30), SpatialGrasp::new(far).unwrap()).unwrap();
    let s = optimize_spatial(&p, &SpatialGrasp::optimizer_options()).unwrap();
    assert!(s.report.converged, "{:?}", s.report);
    let d = p.task().diagnostics(p.energy().arm(), &s.equilibrium.poses);
    assert_eq!(d.contact_fraction, 0.0, "{d:?}");
    assert_eq!(d.first_contact_s, None);
    assert_eq!((d.max_penetration, d.wrap_angle), (0.0, 0.0));
    assert!(d.min_gap > 0.1, "{d:?}");
}

#[test]
fn bad_objects_are_refused_naming_the_field() {
    let near_base = Cylinder::new([0.0, 0.031, 0.0], [0.0, 0.0, 1.0], 0.02, 0.4).unwrap();
    let err = SpatialProblem::new(coomm(10), SpatialGrasp::new(near_base).unwrap()).unwrap_err();
    assert!(err.to_string().contains("cylinder.center"), "{err}");
    let by_hand = Cylinder { radius: -0.01, ..SpatialGrasp::coomm_cylinder() };
    let err = SpatialGrasp::new(by_hand).unwrap_err();
    assert!(err.to_string().contains("`radius`"), "{err}");
    let grasp = SpatialGrasp {
        smoothing: 0.0,
        ..SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).unwrap()
    };
    let err = SpatialProblem::new(coomm(10), grasp).unwrap_err();
    assert!(err.to_string().contains("smoothing"), "{err}");
    let grasp = SpatialGrasp { xi: -1.0, ..grasp };
    assert!(SpatialProblem::new(coomm(10), grasp).unwrap_err().to_string().contains("xi"));
}

/// Activations of the 7 COOMM groups strictly inside (0.05, 0.45).
fn activations() -> impl Strategy<Value = Activations> {
    prop::collection::vec(0.05..0.45f64, 7 * ELEMENTS)
        .prop_map(|v| Activations::from_element_major(7, v).unwrap())
}

/// A cylinder with a random axis, radius and length placed so that node `node` of the
/// arm at `a` lies `depth` from its axis (inside for depth < radius), at height `height`
/// of its length from the centre: some nodes penetrate, others are pulled. With the turn
/// term (weight `mu_turn`).
fn grasp_near(
    a: &Activations,
    node: usize,
    axis: [f64; 3],
    radius: f64,
    length: f64,
    depth: f64,
    height: f64,
    mu_turn: f64,
) -> Option<SpatialGrasp> {
    let e = coomm(ELEMENTS);
    let eq = statics_solver::spatial::solve_spatial(&e, a).ok()?;
    let axis = Vector3::from(axis).try_normalize(1e-3)?;
    let side = axis.cross(&Vector3::new(0.3, -0.5, 0.8)).try_normalize(1e-3)?;
    let center = eq.poses[node].position + side * depth - axis * (height * length);
    let c = Cylinder::new(center.into(), axis.into(), radius, length).ok()?;
    let grasp = SpatialGrasp { mu_turn, from_fraction: 0.3, ..SpatialGrasp::new(c).ok()? };
    (!c.overlaps_base(e.arm())).then_some(grasp)
}

fn shifted(a: &Activations, i: usize, d: f64) -> Activations {
    let mut v = a.as_slice().to_vec();
    v[i] += d;
    Activations::from_element_major(a.muscles(), v).unwrap()
}

proptest! {
    #![proptest_config(config(32))]

    /// `∂J/∂α` of the grasp (pull, penalty and turn at every node) equals fourth-order
    /// central differences of `J`, for random activations and cylinders.
    #[test]
    fn grasp_adjoint_gradient_equals_central_differences(
        a in activations(), node in 4..=ELEMENTS, axis in prop::array::uniform3(-1.0..1.0f64),
        radius in 0.005..0.03f64, length in 0.02..0.4f64, depth in 0.0..1.5f64, height in -0.6..0.6f64,
        mu_turn in 0.0..1e3f64,
    ) {
        let Some(grasp) = grasp_near(&a, node, axis, radius, length, depth * radius, height, mu_turn) else { return Ok(()) };
        let p = SpatialProblem::new(coomm(ELEMENTS), grasp).unwrap();
        let eval = p.evaluate(&a).unwrap();
        let scale = eval.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        let mut worst = 0.0f64;
        for i in 0..a.as_slice().len() {
            let fd = test_support::central_difference_4(1e-5, |d| p.cost(&shifted(&a, i, d)).unwrap().0.total);
            worst = worst.max((fd - eval.gradient[i]).abs() / (eval.gradient[i].abs() + 1e-3 * scale));
        }
        // Observed ≤ 3.3e-8 (32 cases).
        prop_assert!(worst <= 1e-7, "adjoint vs central differences: {worst:e}");
    }

    /// `∇²J v` equals differences of the exact gradient along `v`, and is symmetric.
    #[test]
    fn grasp_hessian_equals_differences_of_the_gradient_and_is_symmetric(
        a in activations(), node in 4..=ELEMENTS, axis in prop::array::uniform3(-1.0..1.0f64),
        radius in 0.005..0.03f64, length in 0.02..0.4f64, depth in 0.0..1.5f64, height in -0.6..0.6f64,
        mu_turn in 0.0..1e3f64,
        v in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
        u in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
    ) {
        let Some(grasp) = grasp_near(&a, node, axis, radius, length, depth * radius, height, mu_turn) else { return Ok(()) };
        let p = SpatialProblem::new(coomm(ELEMENTS), grasp).unwrap();
        let h = p.hessian(&p.evaluate(&a).unwrap());
        let hv = h.apply(&v);
        let step = 1e-6;
        let moved = |s: f64| {
            let x: Vec<f64> = a.as_slice().iter().zip(&v).map(|(x, d)| x + s * d).collect();
            p.evaluate(&Activations::from_element_major(7, x).unwrap()).unwrap().gradient
        };
        let (gp, gm) = (moved(step), moved(-step));
        let scale = hv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0f64;
        for i in 0..hv.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * step);
            worst = worst.max((fd - hv[i]).abs() / (hv[i].abs() + 1e-3 * scale));
        }
        let uhv: f64 = u.iter().zip(&hv).map(|(a, b)| a * b).sum();
        let vhu: f64 = v.iter().zip(&h.apply(&u)).map(|(a, b)| a * b).sum();
        // Observed ≤ 2.4e-6 (32 cases; all but one ≤ 2.9e-7) and ≤ 1.5e-14.
        prop_assert!(worst <= 5e-6, "Hv vs differences of the gradient: {worst:e}");
        prop_assert!((uhv - vhu).abs() <= 1e-12 * (uhv.abs() + vhu.abs()), "{uhv:e} vs {vhu:e}");
    }
}

/// Diagnostics of hand-built poses: the proximal arm far off, the grasping part on a
/// helix about the axis 1 mm off the surface, sweeping 270°; then the same part lifted
/// 5 mm off, and pushed 0.3 mm in.
#[test]
fn diagnostics_measure_contact_wrap_and_penetration_of_hand_built_poses() {
    use rod_kinematics::spatial::SpatialPose;
    let n = 40;
    let arm = SpatialArm { elements: n, ..SpatialArm::coomm() };
    let grasp = SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).unwrap();
    let c = grasp.cylinder;
    let l = arm.element_length();
    let first = 16; // s = 0.4 L0
    let sweep = 1.5 * std::f64::consts::PI;
    let poses = |gap: f64| -> Vec<SpatialPose> {
        (0..=n)
            .map(|i| {
                let position = if i < first {
                    Vector3::new(-0.2, 0.3, 0.0)
                } else {
                    let t = (i - first) as f64 / (n - first) as f64;
                    let rho = c.radius + arm.radius_at(i as f64 * l) + gap;
                    let phi = sweep * t;
                    c.center + Vector3::new(rho * phi.cos(), rho * phi.sin(), 0.05 * t)
                };
                SpatialPose { position, ..SpatialPose::BASE }
            })
            .collect()
    };
    let d = grasp.diagnostics(&arm, &poses(1e-3));
    assert!((d.contact_fraction - 1.0).abs() < 1e-12, "{d:?}");
    assert!((d.wrap_angle - sweep).abs() < 1e-12, "{d:?}");
    assert!((d.first_contact_s.unwrap() - first as f64 * l).abs() < 1e-12, "{d:?}");
    assert_eq!(d.max_penetration, 0.0);
    assert!((d.min_gap - 1e-3).abs() < 1e-12, "{d:?}");
    let lifted = grasp.diagnostics(&arm, &poses(5e-3));
    assert_eq!(
        (lifted.contact_fraction, lifted.wrap_angle, lifted.first_contact_s),
        (0.0, 0.0, None)
    );
    let pushed = grasp.diagnostics(&arm, &poses(-3e-4));
    assert!((pushed.max_penetration - 3e-4).abs() < 1e-12, "{pushed:?}");
}
