//! The 3D grasp as physics: the staged plan (bilevel-opt's `SpatialGraspPlan`) drives the
//! simulated arm onto a cylinder with the cylinder present as a contact obstacle; the arm
//! settles on the static grasp without passing through the object, and `H` never rises
//! within a hold.

use bilevel_opt::grasp_plan::PlanOptions;
use bilevel_opt::spatial::{SpatialGrasp, SpatialGraspPlan, SpatialProblem, optimize_spatial};
use dynamics_sim::spatial::{
    SpatialObstacle, SpatialParameters, SpatialRecording, SpatialSimulator,
};
use dynamics_sim::{RecordOptions, Sampling, Schedule};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::Vector3;
use rod_kinematics::spatial::{Cylinder, SpatialPose};
use statics_solver::spatial::solve_spatial;

/// The deepest penetration of any node into `cylinder` over the recording, m.
fn max_penetration(rec: &SpatialRecording, cylinder: &Cylinder) -> f64 {
    (0..rec.samples.len())
        .flat_map(|k| {
            let shape = rec.shape(k).unwrap();
            shape.iter().zip(&rec.radii).map(|(p, r)| -cylinder.surface_gap(&p.position, *r))
        })
        .fold(0.0, f64::max)
}

/// The largest distance between corresponding nodes, m.
fn largest_node_distance(a: &[SpatialPose], b: &[SpatialPose]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p.position - q.position).norm()).fold(0.0, f64::max)
}

struct Outcome {
    plan: SpatialGraspPlan,
    penetration: f64,
    settled: f64,
    worst_rise: f64,
    /// The last recorded shape.
    last: Vec<SpatialPose>,
}

/// Plans the grasp `u` of `cylinder`, simulates the plan with the cylinder present at the
/// default contact stiffness (Δt = 1e-4 s, a quarter of the stable step) and measures it.
fn plan_and_simulate(energy: &SpatialEnergy, u: &Activations, cylinder: Cylinder) -> Outcome {
    let plan = SpatialGraspPlan::new(energy, &cylinder, u, &PlanOptions::default()).unwrap();
    let schedule = Schedule::from_pieces(plan.pieces(7, energy.elements())).unwrap();
    let params = SpatialParameters {
        time_step: 1e-4,
        obstacle: Some(SpatialObstacle::new(cylinder)),
        ..Default::default()
    };
    let mut sim = SpatialSimulator::new(energy, schedule, params).unwrap();
    let mut rec = SpatialRecording::new(RecordOptions {
        sampling: Sampling::EverySteps(10),
        shape: true,
        probe_times: vec![],
    });
    sim.run_until(plan.final_time, &mut rec).unwrap();
    let target = solve_spatial(energy, u).unwrap().poses;
    let last = sim.state().poses();
    let worst_rise =
        rec.monotonicity().iter().map(|p| p.relative_rise).fold(f64::NEG_INFINITY, f64::max);
    Outcome {
        penetration: max_penetration(&rec, &cylinder),
        settled: largest_node_distance(&last, &target),
        worst_rise,
        plan,
        last,
    }
}

/// The arm curled by its longitudinal muscle on `−ŷ` (lm4 fully on) and a cylinder along
/// `ẑ` inside the curl, as large as fits (the curled arm's tip touches it): the staged plan
/// clears it, the simulated arm ends within 0.5 mm of the static
/// grasp at every node, no node goes more than 1 mm into the object over the motion, and
/// `H` never rises within a hold.
#[test]
fn the_planned_arm_settles_on_a_cylinder_inside_its_curl_without_passing_through_it() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let u = Activations::uniform(&[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], 100).unwrap();
    let grasp = solve_spatial(&energy, &u).unwrap().poses;
    let arm = energy.arm();
    let l = arm.element_length();
    let center = Vector3::new(0.036, -0.058, 0.0);
    let radius = (1..=100)
        .map(|i| {
            let d = grasp[i].position - center;
            d.x.hypot(d.y) - arm.radius_at(i as f64 * l)
        })
        .fold(f64::INFINITY, f64::min);
    println!("cylinder radius {radius:.4} m");
    let cylinder = Cylinder::new(center.into(), [0.0, 0.0, 1.0], radius, 0.1).unwrap();
    let out = plan_and_simulate(&energy, &u, cylinder);
    println!(
        "plan: {} stages, first contact {:.3} m, min gap {:.3e} m, clears {}; final time {} s",
        out.plan.stages.len(),
        out.plan.first_contact(),
        out.plan.min_gap(),
        out.plan.clears(),
        out.plan.final_time
    );
    println!(
        "simulation: penetration {:.3e} m, settled within {:.3e} m, worst rise {:.3e}",
        out.penetration, out.settled, out.worst_rise
    );
    // Observed: 0.049 mm, 2.6 µm, every rise a fall (−4.7e-13).
    assert!(out.plan.clears());
    assert!(out.penetration <= 1e-3, "{} m", out.penetration);
    assert!(out.settled <= 5e-4, "{} m", out.settled);
    assert!(out.worst_rise <= 1e-15, "{}", out.worst_rise);
}

/// COOMM's grasp: its cylinder (centre (0.06, −0.05, 0.02) m, axis ẑ, radius 0.02 m, length
/// 0.4 m) on the `coomm` arm, optimised, planned and simulated with the cylinder present:
/// the simulated arm ends with at least 0.9 of the static optimum's contact fraction,
/// every node within 0.5 mm of the static grasp, no node more than 1 mm inside the object
/// over the whole motion, and `H` never rising within a hold.
#[test]
fn coomms_grasp_simulated_with_the_cylinder_present_holds_the_static_grasp() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let grasp = SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).unwrap();
    let problem = SpatialProblem::new(energy.clone(), grasp).unwrap();
    let sol = optimize_spatial(&problem, &SpatialGrasp::optimizer_options()).unwrap();
    let arm = energy.arm();
    let statics = grasp.diagnostics(arm, &sol.equilibrium.poses);
    let out = plan_and_simulate(&energy, &sol.activations, grasp.cylinder);
    let simulated = grasp.diagnostics(arm, &out.last);
    println!("static optimum: {statics:?}");
    println!(
        "plan: {} stages, first contact {:.3} m, min gap {:.3e} m, clears {}; final time {} s",
        out.plan.stages.len(),
        out.plan.first_contact(),
        out.plan.min_gap(),
        out.plan.clears(),
        out.plan.final_time
    );
    println!(
        "simulation: {simulated:?}; penetration over the motion {:.3e} m, settled within {:.3e} m, worst rise {:.3e}",
        out.penetration, out.settled, out.worst_rise
    );
    // Observed (ξ = 1e9): contact fraction 1.0 (static 1.0, wrap 2.13 rad), every node
    // within 5.8 µm of the static grasp (asserted at 20 µm, the target is 0.5 mm), 3.5 µm
    // deepest over the motion, largest rise 3e-16 of H (round-off). The penetration is
    // asserted well inside the 1 mm target, at 20 µm: without the contact the arm dips
    // 80 µm in on the way.
    assert!(sol.report.converged);
    assert!(simulated.contact_fraction >= 0.9 * statics.contact_fraction);
    assert!(out.settled <= 2e-5, "{} m", out.settled);
    assert!(out.penetration <= 2e-5, "{} m", out.penetration);
    assert!(out.worst_rise <= 1e-15, "{}", out.worst_rise);
}

/// Another placement: COOMM's cylinder with its axis tilted 30° from ẑ toward +x. The same
/// chain holds it: the simulated arm keeps at least 0.9 of the static contact fraction,
/// ends within 0.5 mm of the static grasp at every node, stays within 1 mm of the surface
/// over the motion, and `H` never rises within a hold.
#[test]
fn a_tilted_cylinder_is_grasped_as_physics_too() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let tilt = 30f64.to_radians();
    let cylinder =
        Cylinder::new([0.06, -0.05, 0.02], [tilt.sin(), 0.0, tilt.cos()], 0.02, 0.4).unwrap();
    let grasp = SpatialGrasp::new(cylinder).unwrap();
    let problem = SpatialProblem::new(energy.clone(), grasp).unwrap();
    let sol = optimize_spatial(&problem, &SpatialGrasp::optimizer_options()).unwrap();
    let arm = energy.arm();
    let statics = grasp.diagnostics(arm, &sol.equilibrium.poses);
    let out = plan_and_simulate(&energy, &sol.activations, cylinder);
    let simulated = grasp.diagnostics(arm, &out.last);
    println!("static optimum: {statics:?}");
    println!(
        "plan: {} stages, first contact {:.3} m, min gap {:.3e} m, clears {}; final time {} s",
        out.plan.stages.len(),
        out.plan.first_contact(),
        out.plan.min_gap(),
        out.plan.clears(),
        out.plan.final_time
    );
    println!(
        "simulation: {simulated:?}; penetration over the motion {:.3e} m, settled within {:.3e} m, worst rise {:.3e}",
        out.penetration, out.settled, out.worst_rise
    );
    // Observed (ξ = 1e9): contact fraction 1.0 (static 1.0, wrap 1.84 rad), every node
    // within 5.9 µm of the static grasp, 1.2 µm deepest over the motion, every rise of H a
    // fall. Asserted well inside the targets (0.5 mm, 1 mm): 20 µm and 10 µm.
    assert!(sol.report.converged);
    assert!(statics.contact_fraction > 0.5);
    assert!(simulated.contact_fraction >= 0.9 * statics.contact_fraction);
    assert!(out.settled <= 2e-5, "{} m", out.settled);
    assert!(out.penetration <= 1e-5, "{} m", out.penetration);
    assert!(out.worst_rise <= 1e-15, "{}", out.worst_rise);
}

/// A thin cylinder above the arm on a tilted axis: centre (0.1, 0.03, `height`) m, axis
/// (0, 1, 1)/√2, radius 1 cm, optimised with the default weights.
fn thin_tilted_above(height: f64) -> (SpatialEnergy, Cylinder, Activations) {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let cylinder = Cylinder::new([0.1, 0.03, height], [0.0, s, s], 0.01, 0.4).unwrap();
    let problem =
        SpatialProblem::new(energy.clone(), SpatialGrasp::new(cylinder).unwrap()).unwrap();
    let sol = optimize_spatial(&problem, &SpatialGrasp::optimizer_options()).unwrap();
    assert!(sol.report.converged);
    (energy, cylinder, sol.activations)
}

/// At z = 6 cm the thin tilted cylinder is 4.6 mm clear of the arm at rest: the plan
/// clears it statically, the moving arm stays within 1 mm of its surface over the motion
/// and ends within 0.5 mm of the static grasp, and `H` never rises beyond round-off.
#[test]
fn a_thin_tilted_cylinder_above_the_arm_clear_of_it_at_rest_is_grasped_as_physics() {
    let (energy, cylinder, u) = thin_tilted_above(0.06);
    let out = plan_and_simulate(&energy, &u, cylinder);
    println!(
        "rest gap {:.3e} m, plan min gap {:.3e} m, clears {}; penetration {:.3e} m, settled within {:.3e} m, worst rise {:.3e}",
        out.plan.rest_gap(),
        out.plan.min_gap(),
        out.plan.clears(),
        out.penetration,
        out.settled,
        out.worst_rise
    );
    // Observed: rest gap 4.6 mm, plan −0.23 mm (clears), 38.8 µm deep over the motion,
    // every node within 0.12 mm of the static grasp, largest rise of H 1.9e-14 of |H|.
    assert!(out.plan.rest_gap() > 0.0);
    assert!(out.plan.clears());
    assert!(out.penetration <= 1e-4, "{} m", out.penetration);
    assert!(out.settled <= 5e-4, "{} m", out.settled);
    assert!(out.worst_rise <= 1e-13, "{}", out.worst_rise);
}

/// At z = 4 cm the same cylinder cuts the straight arm: the arm starts inside it, so the
/// deepest point over the motion is the rest arm's own cut at t = 0, which the plan reports
/// as its `rest_gap`; once the contact has thrown the arm out (after the first 0.2 s) no
/// node goes more than 1 mm in.
#[test]
fn a_cylinder_cutting_the_arm_at_rest_is_entered_at_rest_not_by_the_plan() {
    let (energy, cylinder, u) = thin_tilted_above(0.04);
    let plan = SpatialGraspPlan::new(&energy, &cylinder, &u, &PlanOptions::default()).unwrap();
    let schedule = Schedule::from_pieces(plan.pieces(7, energy.elements())).unwrap();
    let params = SpatialParameters {
        time_step: 1e-4,
        obstacle: Some(SpatialObstacle::new(cylinder)),
        ..Default::default()
    };
    let mut sim = SpatialSimulator::new(&energy, schedule, params).unwrap();
    let mut rec = SpatialRecording::new(RecordOptions {
        sampling: Sampling::EverySteps(10),
        shape: true,
        probe_times: vec![],
    });
    sim.run_until(plan.final_time, &mut rec).unwrap();
    let depth = |k: usize| {
        rec.shape(k)
            .unwrap()
            .iter()
            .zip(&rec.radii)
            .map(|(p, r)| -cylinder.surface_gap(&p.position, *r))
            .fold(0.0, f64::max)
    };
    let at_rest = depth(0);
    let later = (0..rec.samples.len())
        .filter(|&k| rec.samples[k].time >= 0.2)
        .map(depth)
        .fold(0.0, f64::max);
    println!(
        "rest gap {:.3e} m; depth at t = 0 {at_rest:.3e} m, after 0.2 s {later:.3e} m",
        plan.rest_gap()
    );
    // Observed: −9.53 mm at rest, 0.21 mm deepest after 0.2 s (in the reach).
    assert!(plan.rest_gap() < -9e-3, "{} m", plan.rest_gap());
    assert!((at_rest + plan.rest_gap()).abs() <= 1e-9, "{at_rest} m vs {} m", plan.rest_gap());
    assert!(later <= 1e-3, "{later} m");
}
