//! The grasp as physics: the optimised static grasp, reached by its reach-then-wrap plan
//! (bilevel-opt's `GraspPlan`), simulated with the object present as a penalty contact.
//! The arm must end on the static grasp (every node within 0.5 mm, contact fraction at
//! least 0.9 of the static one) without entering the object on the way (at most 1 mm at
//! any sample), and `H` must not rise while the activations are held.

use bilevel_opt::{Grasp, GraspPlan, PlanOptions, Problem, optimize};
use dynamics_sim::{Obstacle, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator};
use muscle_energy::{MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;

/// The simulation's default contact stiffness, N/m² (as `cargo xtask grasp`'s).
const CONTACT_STIFFNESS: f64 = 1e4;

/// What one placement measured.
#[derive(Debug)]
struct Outcome {
    static_contact: f64,
    final_contact: f64,
    max_penetration: f64,
    max_node_error: f64,
    max_relative_rise: f64,
    /// Per stage, the largest node distance (m) from the stage's static shape at the end
    /// of its hold (diagnostic).
    #[allow(dead_code)] // printed through Debug as a diagnostic
    stage_errors: Vec<f64>,
}

fn simulate_plan(center: [f64; 2], radius: f64) -> Outcome {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let grasp = Grasp::paper(center, radius).unwrap();
    let problem = Problem::new(energy.clone(), grasp).unwrap();
    let sol = optimize(&problem, &Grasp::optimizer_options()).unwrap();
    let plan =
        GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default()).unwrap();
    let (m, n) = (energy.muscle_count(), energy.elements());
    let schedule = Schedule::from_pieces(plan.pieces(m, n)).unwrap();
    let obstacle = Obstacle { disc: *grasp.disc(), stiffness: CONTACT_STIFFNESS };
    let params = Parameters { obstacle: Some(obstacle), ..Parameters::default() };
    let mut sim = Simulator::new(&energy, schedule, params).unwrap();
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::Rate(500.0),
        shape: true,
        probe_times: plan.stages.iter().skip(1).map(|s| s.start).collect(),
    });
    sim.run_until(plan.final_time, &mut rec).unwrap();
    let arm = energy.arm();
    let max_penetration = (0..rec.samples.len())
        .map(|k| grasp.diagnostics(arm, rec.shape(k)).max_penetration)
        .fold(0.0, f64::max);
    let last = rec.shape(rec.samples.len() - 1);
    let max_node_error = last
        .iter()
        .zip(&sol.equilibrium.poses)
        .map(|(a, b)| (a.position() - b.position()).norm())
        .fold(0.0, f64::max);
    let max_relative_rise =
        rec.monotonicity().iter().map(|p| p.relative_rise).fold(f64::NEG_INFINITY, f64::max);
    let stage_errors = rec
        .probes
        .iter()
        .zip(&plan.stages)
        .map(|(p, s)| {
            p.poses
                .iter()
                .zip(&s.shape)
                .map(|(a, b)| (a.position() - b.position()).norm())
                .fold(0.0, f64::max)
        })
        .collect();
    let out = Outcome {
        static_contact: grasp.diagnostics(arm, &sol.equilibrium.poses).contact_fraction,
        final_contact: grasp.diagnostics(arm, last).contact_fraction,
        max_penetration,
        max_node_error,
        max_relative_rise,
        stage_errors,
    };
    println!(
        "{center:?} r {radius}: {out:?}, plan clears statically: {} (min gap {} m), optimiser {:?}",
        plan.clears(),
        plan.min_gap(),
        sol.report
    );
    out
}

fn check(center: [f64; 2], radius: f64) {
    let o = simulate_plan(center, radius);
    assert!(o.final_contact >= 0.9 * o.static_contact, "{center:?} {radius}: {o:?}");
    assert!(o.max_node_error <= 5e-4, "{center:?} {radius}: {o:?}");
    assert!(o.max_penetration <= 1e-3, "{center:?} {radius}: {o:?}");
    assert!(o.max_relative_rise <= 1e-9, "{center:?} {radius}: {o:?}");
}

#[test]
fn the_paper_sphere_is_wrapped_without_being_entered() {
    check([0.12, 0.12], 0.02);
}

#[test]
fn the_other_placements_of_the_issue_are_wrapped_without_being_entered() {
    for (center, radius) in [([0.08, 0.12], 0.025), ([0.15, -0.05], 0.02), ([0.10, 0.08], 0.015)] {
        check(center, radius);
    }
}

/// The object just above the resting arm's distal half, wrapped over its top: a straight
/// or curled distal arm swinging up sweeps into it; the curl rolled up from the tip does
/// not.
#[test]
fn a_sphere_just_above_the_resting_arm_is_wrapped_without_being_entered() {
    check([0.14, 0.05], 0.02);
}

#[test]
fn spheres_below_the_arm_near_its_base_and_of_1_to_3_cm_are_wrapped_without_being_entered() {
    for (center, radius) in [
        ([0.06, -0.08], 0.01),
        ([0.10, -0.04], 0.01),
        ([0.07, 0.06], 0.012),
        ([0.10, 0.03], 0.01),
        ([0.13, 0.09], 0.03),
    ] {
        check(center, radius);
    }
}

#[test]
fn large_spheres_below_the_arm_and_one_near_the_base_are_wrapped_without_being_entered() {
    for (center, radius) in [
        ([0.12, -0.10], 0.03),
        ([0.09, -0.12], 0.02),
        ([0.05, 0.05], 0.015),
        ([0.04, -0.05], 0.012),
    ] {
        check(center, radius);
    }
}
