//! What the facade relies on the layers for: one disc for the grasp's cost and the
//! simulation's contact, the model's own checks, the recording's diagnostics.

use octoarm::Scenario;
use octoarm::bilevel_opt::{Obstacle as Penalty, Task};
use octoarm::dynamics_sim::{
    NodeVelocity, Obstacle, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator,
    State,
};
use octoarm::muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use octoarm::rod_kinematics::{Arm, Disc, Strain, integrate};
use std::path::Path;

/// An arm of 8 elements bent into a disc that overlaps its last four nodes.
fn arm_into_disc() -> (Arm, Vec<octoarm::rod_kinematics::Pose>, Disc) {
    let arm = Arm { elements: 8, ..Arm::default() };
    let strains: Vec<Strain> = (0..8).map(|j| Strain::new(1.0, 0.0, 2.0 + j as f64)).collect();
    let poses = integrate(arm.element_length(), &strains);
    let (a, b) = (poses[7].position(), poses[8].position());
    let mid = (a + b) / 2.0;
    let disc = Disc::new([mid.x + 0.002, mid.y + 0.003], 0.015).unwrap();
    (arm, poses, disc)
}

/// Both sides measure `g_i = Disc::surface_gap`; the simulation weighs node `i` by its
/// share of arc length (`ℓ`, `ℓ/2` at the tip), the grasp's penalty by `ℓ` at every node.
#[test]
fn contact_and_grasp_penalty_measure_the_same_disc_gap_weighing_the_tip_by_its_share() {
    let (arm, poses, disc) = arm_into_disc();
    let radii = arm.node_radii();
    let l = arm.element_length();
    let depth = |i: usize| (-disc.surface_gap(&poses[i], radii[i])).max(0.0);
    assert!(depth(8) > 0.0 && depth(7) > 0.0, "the tip and its neighbour overlap the disc");
    let share = |i: usize| if i == 8 { 0.5 * l } else { l };

    let k = 3e3;
    let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
    let params =
        Parameters { obstacle: Some(Obstacle { disc, stiffness: k }), ..Parameters::default() };
    let state = State::from_poses(&arm, &poses, &vec![NodeVelocity::default(); 9]).unwrap();
    let mut sim = Simulator::new(&energy, Schedule::constant(Activations::zeros(3, 8)), params)
        .unwrap()
        .with_state(state)
        .unwrap();
    let contact: f64 = (1..=8).map(|i| 0.5 * k * share(i) * depth(i).powi(2)).sum();
    let v_c = sim.energy().contact_potential;
    assert!((v_c - contact).abs() <= 1e-12 * contact, "V_c = {v_c}, expected {contact}");

    let xi = 1e6;
    let penalty: f64 = (1..=8).map(|i| 0.5 * xi * l * depth(i).powi(2)).sum();
    let cost = Penalty { disc, xi }.cost(&arm, &poses);
    assert!((cost - penalty).abs() <= 1e-12 * penalty, "penalty {cost}, expected {penalty}");
}

#[test]
fn a_library_user_cannot_build_the_fat_arm_a_scenario_refuses() {
    let fat = Arm { radius_base: 0.15, radius_tip: 0.01, ..Arm::default() };
    assert_eq!(fat.validate().unwrap_err().field, "radius_base");
    assert!(StoredEnergy::octopus(fat, &MuscleParameters::default()).is_err());
    let err =
        Scenario::parse("[arm]\nradius_base = 0.15\nradius_tip = 0.01\n", Path::new("fat.toml"))
            .unwrap_err();
    assert_eq!(err.problems()[0].field, "arm.radius_base", "{err}");
    assert!(err.to_string().contains("length / 2"), "{err}");
}

#[test]
fn a_reach_target_inside_the_base_is_refused_by_the_tasks_own_rule() {
    let err = Scenario::parse(
        "[task]\nkind = \"reach\"\ntargets = [[0.005, 0.0], [0.1, 0.1]]\n",
        Path::new("base.toml"),
    )
    .unwrap_err();
    assert_eq!(err.problems().len(), 1, "{err}");
    assert_eq!(err.problems()[0].field, "task.targets[0]");
    assert!(err.to_string().contains("base radius"), "{err}");
}

/// A damped arm released from a bent pose settles; the settling time is the first sample
/// after the last one outside the radius, and the estimate counts every sample kept.
#[test]
fn settling_time_and_memory_estimate_match_what_the_recording_holds() {
    let arm = Arm { elements: 10, ..Arm::default() };
    let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
    let act = Activations::uniform(&[0.3, 0.0, 0.0], 10).unwrap();
    let params = Parameters { time_step: 1e-4, ..Parameters::default() };
    let mut sim = Simulator::new(&energy, Schedule::constant(act), params).unwrap();
    let options =
        RecordOptions { sampling: Sampling::Rate(50.0), shape: true, probe_times: vec![] };
    let mut rec = Recording::new(options.clone());
    sim.run_until(3.0, &mut rec).unwrap();
    assert_eq!(rec.samples.len() as u64, options.samples(3.0, 1e-4));
    let bytes = options.estimated_bytes(3.0, 1e-4, 11);
    let held = rec.samples.len() * std::mem::size_of_val(&rec.samples[0])
        + rec.shapes.len() * std::mem::size_of_val(&rec.shapes[0]);
    assert_eq!(bytes, held as u64);

    let end = sim.state().tip();
    let target = [end.x, end.y];
    let radius = 1e-3;
    let t = rec.settling_time(0.0, 3.0, target, radius).expect("the arm settles within 3 s");
    let far = |x: &octoarm::dynamics_sim::Sample| (x.tip.x - target[0]).hypot(x.tip.y - target[1]);
    for x in &rec.samples {
        if x.time > 0.0 && x.time >= t {
            assert!(far(x) <= radius, "outside at t = {} s after settling at {t} s", x.time);
        }
    }
    let before = rec.samples.iter().rev().find(|x| x.time < t).unwrap();
    assert!(far(before) > radius, "the sample before the settling time is already inside");
    assert_eq!(rec.settling_time(0.0, 3.0, [1.0, 1.0], radius), None);
}
