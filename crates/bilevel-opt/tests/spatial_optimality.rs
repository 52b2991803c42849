//! The 3D optimiser's answers: first-order conditions at COOMM's targets, the planar
//! optimum on the planar-embedded problem, the quarter-turn symmetry, unreachable
//! targets, forward–backward, determinism.

use bilevel_opt::spatial::{
    SpatialProblem, SpatialReach, SpatialSolution, optimize_spatial, optimize_spatial_from,
};
use bilevel_opt::{Method, OptimizerOptions, Problem, Reach, optimize};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use nalgebra::Vector3;
use rod_kinematics::Arm;
use rod_kinematics::spatial::SpatialArm;
use std::sync::OnceLock;

const COOMM_TARGETS: [[f64; 3]; 2] = [[0.01, 0.15, 0.06], [0.02, 0.02, 0.02]];

fn coomm(elements: usize) -> SpatialEnergy {
    SpatialEnergy::preset_on(Preset::Coomm, SpatialArm { elements, ..SpatialArm::coomm() }).unwrap()
}

fn reach(energy: SpatialEnergy, target: [f64; 3]) -> SpatialProblem {
    SpatialProblem::new(energy, SpatialReach::paper(target).unwrap()).unwrap()
}

/// The default optimum of COOMM's two targets at N = 100, computed once.
fn coomm_optima() -> &'static [(SpatialProblem, SpatialSolution); 2] {
    static CELL: OnceLock<[(SpatialProblem, SpatialSolution); 2]> = OnceLock::new();
    CELL.get_or_init(|| {
        COOMM_TARGETS.map(|t| {
            let p = reach(coomm(100), t);
            let s = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
            (p, s)
        })
    })
}

/// The KKT residual `‖Π_[0,u](α − ∇J/ℓ) − α‖∞` recomputed from a fresh evaluation at the
/// returned activations (not the optimiser's stored gradient or residual).
fn fresh_kkt(p: &SpatialProblem, a: &Activations) -> f64 {
    let e = p.evaluate(a).unwrap();
    let (l, upper) = (p.element_length(), p.upper_bounds());
    let mut worst = 0.0f64;
    for i in 0..a.as_slice().len() {
        let x = a.as_slice()[i];
        worst = worst.max(((x - e.gradient[i] / l).max(0.0).min(upper[i]) - x).abs());
    }
    worst
}

#[test]
fn coomm_targets_optimum_satisfies_the_kkt_conditions_to_1e_8() {
    for (p, s) in coomm_optima() {
        assert!(s.report.converged, "{:?}", s.report);
        let r = fresh_kkt(p, &s.activations);
        assert!(r <= 1e-8, "target {:?}: KKT residual {r:e}", p.task().target);
        // The paper's weight holds the tip within tens of µm of the target (observed
        // 22 µm and 18 µm).
        let err = p.task().tip_error(&s.equilibrium.tip());
        assert!(err <= 5e-5, "target {:?}: tip {err:e} m off", p.task().target);
    }
}

#[test]
fn feasible_perturbations_of_the_optimum_do_not_lower_the_cost() {
    let (p, s) = &coomm_optima()[0];
    let x = s.activations.as_slice();
    let mut state = 12345u64;
    for _ in 0..24 {
        let d: Vec<f64> = x
            .iter()
            .map(|&a| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let r = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3;
                (a + r).clamp(0.0, 1.0)
            })
            .collect();
        let moved = Activations::from_element_major(7, d).unwrap();
        let (c, _) = p.cost(&moved).unwrap();
        assert!(c.total >= s.cost.total - 1e-14, "{} < {}", c.total, s.cost.total);
    }
}

/// The planar arm's muscles LM_t, LM_b, TM are the cdc2021 preset's lm2, lm4, tm; the
/// 3D optimiser with only those free must land on the planar optimiser's optimum.
#[test]
fn cdc2021_with_lm2_lm4_tm_free_reproduces_the_planar_optimum() {
    let planar_energy =
        StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    for target in [[0.12, 0.14], [0.16, 0.06], [0.02, -0.02]] {
        let planar = optimize(
            &Problem::new(planar_energy.clone(), Reach::paper(target).unwrap()).unwrap(),
            &OptimizerOptions::default(),
        )
        .unwrap();
        let p = reach(SpatialEnergy::preset(Preset::Cdc2021), [target[0], target[1], 0.0])
            .with_free_groups(&["lm2", "lm4", "tm"])
            .unwrap();
        let s = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
        assert!(s.report.converged, "{target:?}: {:?}", s.report);
        let dj = (s.cost.total - planar.cost.total).abs() / planar.cost.total;
        let mut worst = 0.0f64;
        for (m3, m2) in [(2, 0), (4, 1), (0, 2)] {
            for (a, b) in s.activations.profile(m3).iter().zip(planar.activations.profile(m2)) {
                worst = worst.max((a - b).abs());
            }
        }
        for m3 in [1, 3] {
            assert!(s.activations.profile(m3).iter().all(|&a| a == 0.0));
        }
        eprintln!("{target:?}: relative ΔJ {dj:e}, largest Δα {worst:e}");
        // Two optimisers, each to KKT 1e-8, on two statics solvers that start their
        // element solves differently (their tip curvatures differ by up to ≈ 2e-10 1/m,
        // within their tolerances): observed ΔJ ≤ 4.7e-13, Δα ≤ 1.2e-11.
        assert!(dj <= 2e-12, "{target:?}: J {} vs planar {}", s.cost.total, planar.cost.total);
        assert!(worst <= 1e-10, "{target:?}: activations differ by {worst:e}");
    }
}

/// A target turned a quarter turn about the base axis (x̂) is reached by the activations
/// turned with it: LM1 → LM2 → LM3 → LM4 → LM1, TM and OM unchanged.
#[test]
fn a_target_turned_a_quarter_turn_about_the_axis_permutes_the_longitudinal_muscles() {
    let t = Vector3::new(0.08, 0.1, 0.04);
    let turned = Vector3::new(t.x, -t.z, t.y);
    let a = optimize_spatial(&reach(coomm(30), t.into()), &OptimizerOptions::default()).unwrap();
    let b =
        optimize_spatial(&reach(coomm(30), turned.into()), &OptimizerOptions::default()).unwrap();
    assert!(a.report.converged && b.report.converged);
    assert!(
        (a.cost.total - b.cost.total).abs() <= 1e-10 * a.cost.total,
        "{} vs {}",
        a.cost.total,
        b.cost.total
    );
    let mut worst = 0.0f64;
    for (ga, gb) in [(0, 0), (1, 2), (2, 3), (3, 4), (4, 1), (5, 5), (6, 6)] {
        for (x, y) in a.activations.profile(ga).iter().zip(b.activations.profile(gb)) {
            worst = worst.max((x - y).abs());
        }
    }
    // Observed 2.7e-15.
    assert!(worst <= 1e-12, "activations differ by {worst:e}");
}

#[test]
fn an_unreachable_target_is_a_converged_result_with_its_tip_error() {
    let p = reach(coomm(40), [0.4, 0.1, 0.0]);
    let s = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    assert!(s.report.converged, "{:?}", s.report);
    assert!(fresh_kkt(&p, &s.activations) <= 1e-8);
    let err = p.task().tip_error(&s.equilibrium.tip());
    // The arm (0.2 m, stretched by TM at most to ~0.23 m) stops ~0.18 m short.
    assert!(err > 0.15, "tip error {err}");
}

#[test]
fn forward_backward_approaches_the_newton_optimum_on_a_coarse_problem() {
    // A coarse arm and a soft weight, so that the fixed step converges (η = 2e-3; the
    // paper's 1e-8 would need ~1e9 steps).
    let p =
        SpatialProblem::new(coomm(8), SpatialReach::new([0.1, 0.08, 0.05], 1e2).unwrap()).unwrap();
    let newton = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    let options = OptimizerOptions {
        step: 2e-3,
        tolerance: 1e-5,
        ..OptimizerOptions::new(Method::ForwardBackward)
    };
    let fb = optimize_spatial(&p, &options).unwrap();
    eprintln!("FB: {:?}; J {} vs Newton {}", fb.report, fb.cost.total, newton.cost.total);
    assert!(fb.report.converged, "{:?}", fb.report);
    assert!(fb.cost.total >= newton.cost.total - 1e-12);
    // Observed 3.8e-9 relative.
    assert!((fb.cost.total - newton.cost.total) <= 2e-8 * newton.cost.total);
}

#[test]
fn the_optimiser_is_deterministic() {
    let p = reach(coomm(20), [0.05, 0.1, -0.06]);
    let a = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    let b = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    assert_eq!(a.activations.as_slice(), b.activations.as_slice());
    assert_eq!(a.cost, b.cost);
    assert_eq!(
        (a.report.iterations, a.report.evaluations),
        (b.report.iterations, b.report.evaluations)
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    assert!(
        SpatialReach::paper([0.1, f64::NAN, 0.0]).unwrap_err().to_string().contains("target.y")
    );
    assert!(SpatialReach::new([0.1, 0.0, 0.0], -1.0).unwrap_err().to_string().contains("mu_tip"));
    let err = SpatialProblem::new(coomm(10), SpatialReach::paper([0.0, 0.005, 0.0]).unwrap())
        .unwrap_err();
    assert!(err.to_string().contains("base"), "{err}");
    let err = reach(coomm(10), [0.1, 0.1, 0.0]).with_free_groups(&["lm9"]).unwrap_err();
    assert!(err.to_string().contains("lm9") && err.to_string().contains("om_left"), "{err}");
    let p = reach(coomm(10), [0.1, 0.1, 0.0]).with_free_groups(&["lm1"]).unwrap();
    let start = Activations::uniform(&[0.1; 7], 10).unwrap();
    let err = optimize_spatial_from(&p, &OptimizerOptions::default(), &start).unwrap_err();
    assert!(err.to_string().contains("`tm`"), "{err}");
}
