//! Grasp diagnostics on hand-made shapes, and the optimised grasp of the paper's sphere.

use bilevel_opt::{Grasp, GraspDiagnostics, Problem, optimize};
use rod_kinematics::{Arm, Pose};
use test_support::energy;

fn paper_grasp() -> Grasp {
    Grasp::paper([0.12, 0.12], 0.02).unwrap()
}

#[test]
fn a_centreline_hugging_the_sphere_counts_as_full_contact_with_its_wrap_angle() {
    let arm = Arm::default();
    let grasp = paper_grasp();
    let c = grasp.disc().center;
    let radii = arm.node_radii();
    // Every node on the circle of radius φ_obj + φ(s_i) + 1 mm, one radian per 0.1 m of
    // arc; arc-length consistency does not matter to the diagnostics.
    let poses: Vec<Pose> = (0..=arm.elements)
        .map(|i| {
            let a = arm.node_s(i) / 0.1;
            let r = 0.02 + radii[i] + 1e-3;
            Pose::new(c.x + r * a.cos(), c.y + r * a.sin(), 0.0)
        })
        .collect();
    let d = grasp.diagnostics(&arm, &poses);
    assert!((d.contact_fraction - 1.0).abs() < 1e-12, "{d:?}");
    assert_eq!(d.max_penetration, 0.0);
    // Grasping part s ∈ [0.08, 0.2] m spans 1.2 rad.
    assert!((d.wrap_angle - 1.2).abs() < 1e-9, "{d:?}");
    assert!((d.first_contact_s.unwrap() - 0.08).abs() < 1e-12);
}

#[test]
fn the_straight_arm_has_no_contact_and_a_penetrating_node_is_measured() {
    let arm = Arm::default();
    let grasp = paper_grasp();
    let mut poses: Vec<Pose> =
        (0..=arm.elements).map(|i| Pose::new(arm.node_s(i), 0.0, 0.0)).collect();
    let d = grasp.diagnostics(&arm, &poses);
    assert_eq!((d.contact_fraction, d.max_penetration, d.wrap_angle), (0.0, 0.0, 0.0));
    assert!(d.first_contact_s.is_none());
    // Put the tip node 1 mm inside the sphere's surface (its own radius included).
    let r_tip = arm.radius_at(arm.length);
    poses[arm.elements] = Pose::new(0.12, 0.12 - (0.02 + r_tip - 1e-3), 0.0);
    let d = GraspDiagnostics::of(grasp.disc(), &arm, &poses, 0.08);
    assert!((d.max_penetration - 1e-3).abs() < 1e-12, "{d:?}");
    // Linear gap along the last element: within 2 mm over part of it.
    assert!(d.contact_fraction > 0.0 && d.contact_fraction < 0.002 / 0.12 + 1e-12);
}

#[test]
fn the_optimised_grasp_touches_the_sphere_without_penetrating_it() {
    let grasp = paper_grasp();
    let problem = Problem::new(energy(100), grasp).unwrap();
    let sol = optimize(&problem, &Grasp::optimizer_options()).unwrap();
    // Measured cold on the statics of the returned activations, not the optimiser's.
    let eq = statics_solver::solve(problem.energy(), &sol.activations).unwrap();
    let d = grasp.diagnostics(problem.arm(), &eq.poses);
    println!("{:?}\n{:?}\nobserved: {d:?}", sol.report, sol.cost);
    // Observed: penetration 0.027 mm, contact 0.524, wrap 2.604 rad (the cold first-order check is in grasp_plan.rs).
    assert!(d.max_penetration > 0.0 && d.max_penetration <= 5e-5, "{d:?}");
    assert!(d.contact_fraction >= 0.52, "{d:?}");
    assert!(d.wrap_angle >= 2.58, "{d:?}");
}

#[test]
fn object_overlapping_the_base_or_with_bad_radius_is_an_error() {
    assert!(Grasp::paper([0.12, 0.12], -0.02).is_err());
    assert!(Grasp::paper([f64::NAN, 0.12], 0.02).is_err());
    let err = Problem::new(energy(100), Grasp::paper([0.01, 0.0], 0.02).unwrap()).unwrap_err();
    assert!(err.to_string().contains("overlaps the clamped base"), "{err}");
}
