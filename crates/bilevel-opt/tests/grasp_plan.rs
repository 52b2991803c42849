//! The reach-then-wrap plan of a grasp (static properties; the simulated motion with the
//! object present is in dynamics-sim's tests), and the grasp optimiser's convergence.

use bilevel_opt::{
    Grasp, GraspPlan, PlanError, PlanOptions, Problem, Solution, kkt_residual, optimize,
};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;

fn energy(elements: usize) -> StoredEnergy {
    StoredEnergy::octopus(Arm { elements, ..Arm::default() }, &MuscleParameters::default()).unwrap()
}

fn solved(energy: &StoredEnergy, center: [f64; 2], radius: f64) -> (Grasp, Problem, Solution) {
    let grasp = Grasp::paper(center, radius).unwrap();
    let problem = Problem::new(energy.clone(), grasp).unwrap();
    let sol = optimize(&problem, &Grasp::optimizer_options()).unwrap();
    (grasp, problem, sol)
}

#[test]
fn each_stage_holds_the_grasp_shape_up_to_its_front_and_a_straight_tangent_beyond() {
    let energy = energy(100);
    let (grasp, _, sol) = solved(&energy, [0.14, 0.05], 0.02);
    let plan =
        GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default()).unwrap();
    let arm = energy.arm();
    let target = &sol.equilibrium.poses;
    let last = plan.stages.last().unwrap();
    assert_eq!(last.activations, sol.activations);
    for stage in &plan.stages {
        let front = (stage.front / arm.element_length()).round() as usize;
        let beyond = &stage.activations.as_slice()[front * 3..];
        if beyond.iter().any(|&a| a != 0.0) {
            continue; // a curled reach stage
        }
        for i in 0..=front {
            let d = (stage.shape[i].position() - target[i].position()).norm();
            assert!(d < 1e-12, "node {i} of the stage with front {}: {d} m", stage.front);
        }
        // Beyond the front: the straight, unstretched rest state along the tangent.
        let q = stage.shape[front];
        for i in front..=arm.elements {
            let s = arm.node_s(i) - arm.node_s(front);
            let p = stage.shape[i];
            let straight = (p.x - q.x - s * q.theta.cos()).hypot(p.y - q.y - s * q.theta.sin());
            assert!(straight < 1e-12, "node {i}: {straight} m off the tangent");
            assert!((p.theta - q.theta).abs() < 1e-12);
        }
    }
}

#[test]
fn the_plan_of_the_paper_sphere_clears_it_and_starts_from_rest() {
    let energy = energy(100);
    let (grasp, _, sol) = solved(&energy, [0.12, 0.12], 0.02);
    let plan =
        GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default()).unwrap();
    let pieces = plan.pieces(3, 100);
    assert_eq!(pieces[0], (0.0, 0.0, Activations::zeros(3, 100)));
    for pair in pieces.windows(2) {
        assert!(pair[1].0 >= pair[0].0 + pair[0].1, "ramps overlap: {:?}", (pair[0].0, pair[1].0));
    }
    assert!(plan.clears());
    // Re-derive the clearance: the static shape at the end of every stage.
    let static_gap = grasp.diagnostics(energy.arm(), &sol.equilibrium.poses).min_gap;
    for stage in &plan.stages {
        let shape = statics_solver::solve(&energy, &stage.activations).unwrap().poses;
        let gap = grasp.diagnostics(energy.arm(), &shape).min_gap;
        assert!(gap >= static_gap.min(0.0) - 2.5e-4, "front {}: gap {gap} m", stage.front);
    }
}

#[test]
fn an_object_out_of_reach_gives_no_contact_and_a_one_stage_plan() {
    let energy = energy(40);
    for center in [[0.5, 0.0], [-0.3, 0.05]] {
        let (grasp, _, sol) = solved(&energy, center, 0.02);
        let d = grasp.diagnostics(energy.arm(), &sol.equilibrium.poses);
        assert_eq!(d.contact_fraction, 0.0, "{center:?}: {d:?}");
        let plan = GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default())
            .unwrap();
        assert_eq!(plan.stages.len(), 1, "{center:?}");
        assert!(plan.clears() && plan.min_gap() > 0.0, "{center:?}");
    }
}

#[test]
fn bad_plan_options_are_refused_naming_the_field() {
    let energy = energy(10);
    let grasp = Grasp::paper([0.12, 0.12], 0.02).unwrap();
    let a = Activations::zeros(3, 10);
    let cases: [(&str, PlanOptions); 4] = [
        ("stages", PlanOptions { stages: 0, ..PlanOptions::default() }),
        ("ramp_seconds", PlanOptions { ramp_seconds: 0.0, ..PlanOptions::default() }),
        ("settle_seconds", PlanOptions { settle_seconds: f64::NAN, ..PlanOptions::default() }),
        ("tolerance", PlanOptions { tolerance: -1.0, ..PlanOptions::default() }),
    ];
    for (field, options) in cases {
        let err = GraspPlan::new(&energy, grasp.disc(), &a, &options).unwrap_err();
        assert!(matches!(err, PlanError::Options { name, .. } if name == field), "{err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    let wrong = Activations::zeros(3, 11);
    let err = GraspPlan::new(&energy, grasp.disc(), &wrong, &PlanOptions::default()).unwrap_err();
    assert!(matches!(err, PlanError::Shape { expected: 30, got: 33 }), "{err}");
}

/// Object centre (m) and radius (m): the issue's five, spheres below the arm, near its
/// base, of 1 to 3 cm (the placements dynamics-sim's grasp_plan tests simulate).
const PLACEMENTS: [([f64; 2], f64); 14] = [
    ([0.12, 0.12], 0.02),
    ([0.10, 0.08], 0.015),
    ([0.14, 0.05], 0.02),
    ([0.08, 0.12], 0.025),
    ([0.15, -0.05], 0.02),
    ([0.06, -0.08], 0.01),
    ([0.10, -0.04], 0.01),
    ([0.07, 0.06], 0.012),
    ([0.10, 0.03], 0.01),
    ([0.13, 0.09], 0.03),
    ([0.12, -0.10], 0.03),
    ([0.09, -0.12], 0.02),
    ([0.05, 0.05], 0.015),
    ([0.04, -0.05], 0.012),
];

/// The grasp optimiser ends at a first-order point on every placement: the KKT residual,
/// recomputed from a fresh evaluation, is at most [`Grasp::TOLERANCE`], and no feasible
/// perturbation lowers `J`.
fn check_first_order(placements: &[([f64; 2], f64)]) {
    let energy = energy(100);
    for &(center, radius) in placements {
        let (_, problem, sol) = solved(&energy, center, radius);
        let eval = problem.evaluate(&sol.activations).unwrap();
        let l = energy.arm().element_length();
        let residual = kkt_residual(sol.activations.as_slice(), &eval.gradient, l);
        println!(
            "{center:?} r {radius}: {} iterations, KKT {residual:.2e}, {:.3} s",
            sol.report.iterations, sol.report.seconds
        );
        assert!(sol.report.converged, "{center:?}: {:?}", sol.report);
        assert!(residual <= Grasp::TOLERANCE, "{center:?}: KKT residual {residual}");
        let x = sol.activations.as_slice();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..16 {
            let d: Vec<f64> = x
                .iter()
                .map(|&a| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    // Feasible: only inward at a bound.
                    if a <= 0.0 {
                        u.abs()
                    } else if a >= 1.0 {
                        -u.abs()
                    } else {
                        u
                    }
                })
                .collect();
            let t = 1e-4;
            let y: Vec<f64> = x.iter().zip(&d).map(|(a, d)| (a + t * d).clamp(0.0, 1.0)).collect();
            let y = Activations::from_element_major(3, y).unwrap();
            let (cost, _) = problem.cost(&y).unwrap();
            assert!(
                cost.total - eval.cost.total >= -1e-9,
                "{center:?}: J fell by {} m",
                eval.cost.total - cost.total
            );
        }
    }
}

#[test]
fn the_grasp_optimum_of_the_issue_placements_is_first_order_stationary() {
    check_first_order(&PLACEMENTS[..5]);
}

#[test]
fn the_grasp_optimum_below_near_the_base_and_of_1_to_3_cm_is_first_order_stationary() {
    check_first_order(&PLACEMENTS[5..]);
}
