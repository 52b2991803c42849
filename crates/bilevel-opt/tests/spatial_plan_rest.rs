//! The 3D grasp plan's gap at rest: every plan starts from the straight arm along x̂, so an
//! object across that line is entered at `t = 0` whatever the schedule; the plan's
//! `rest_gap` equals that straight arm's gap, derived here by hand.

use bilevel_opt::grasp_plan::PlanOptions;
use bilevel_opt::spatial::{Cylinder, SpatialGraspPlan};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::Vector3;

/// The straight arm's smallest surface gap to a long cylinder (side region only), m: the
/// node's distance to the axis line, minus the cylinder's and the arm's radii.
fn straight_arm_gap(energy: &SpatialEnergy, object: &Cylinder) -> f64 {
    let arm = energy.arm();
    let l = arm.element_length();
    (1..=arm.elements)
        .map(|i| {
            let s = i as f64 * l;
            let d = Vector3::new(s, 0.0, 0.0) - object.center;
            (d - object.axis * d.dot(&object.axis)).norm() - object.radius - arm.radius_at(s)
        })
        .fold(f64::INFINITY, f64::min)
}

/// An activation that bends the arm from a quarter of its length on, through the nodes
/// nearest the object (so the plan's target is not the rest arm).
fn bending(energy: &SpatialEnergy) -> Activations {
    let (g, n) = (energy.group_count(), energy.elements());
    let mut values = vec![0.0; g * n];
    for j in n / 4..n {
        values[j * g + 1] = 0.5;
    }
    Activations::from_element_major(g, values).unwrap()
}

fn check(center: [f64; 3], expect_cut: bool) {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let object = Cylinder::new(center, [0.0, s, s], 0.01, 0.4).unwrap();
    let plan = SpatialGraspPlan::new(&energy, &object, &bending(&energy), &PlanOptions::default())
        .unwrap();
    let expected = straight_arm_gap(&energy, &object);
    assert_eq!(expected < 0.0, expect_cut, "placement: hand-derived gap {expected} m");
    assert!(
        (plan.rest_gap() - expected).abs() <= 1e-9,
        "rest gap {} m, straight arm by hand {expected} m",
        plan.rest_gap()
    );
}

#[test]
fn rest_gap_is_the_straight_arms_gap_to_a_tilted_cylinder_across_it() {
    // 7.1 mm from the arm's line, radius 10 mm: the rest arm is ≈ 9.5 mm inside.
    check([0.1, 0.03, 0.04], true);
}

#[test]
fn rest_gap_is_the_straight_arms_gap_to_a_tilted_cylinder_clear_of_it() {
    check([0.1, 0.03, 0.06], false);
}
