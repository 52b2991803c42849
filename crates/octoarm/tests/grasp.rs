//! The grasp through the library, as `cargo xtask grasp` runs it: with the object in the
//! simulation the arm follows the reach-then-wrap plan and ends on the static grasp
//! without entering the object; with `contact_stiffness = 0` the paper's ghost object is
//! passed through; what cannot be planned is refused naming the field.

mod common;

use octoarm::Scenario;
use octoarm::run::{RunOptions, Silent, TaskReport};
use std::path::Path;

fn run(text: &str, options: &RunOptions) -> TaskReport {
    let scenario = Scenario::parse(text, Path::new("grasp.toml")).unwrap();
    octoarm::run::task("grasp", &scenario, options, &mut Silent).unwrap()
}

/// Largest distance between the nodes of two shapes, m.
fn node_distance(a: &[octoarm::rod_kinematics::Pose], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p.x - q[0]).hypot(p.y - q[1])).fold(0.0, f64::max)
}

#[test]
fn the_default_grasp_follows_its_plan_and_ends_on_the_static_grasp_without_entering_the_object() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/grasp.toml"),
    )
    .unwrap();
    let scenario = Scenario::parse(&text, Path::new("scenarios/grasp.toml")).unwrap();
    let out = common::fresh_dir("grasp-default");
    let (report, _) = common::run_and_write("grasp", &scenario, &out).unwrap();
    let s = &report.summary;
    let plan = s.plan.as_ref().expect("a grasp with the object in the simulation has a plan");
    let sim = s.simulation.as_ref().unwrap();
    let sol = &report.solutions[0];
    // The plan ends on the optimal activations and the simulation runs to its end.
    let last = plan.stages.last().unwrap();
    for (m, name) in octoarm::muscle_energy::MUSCLE_NAMES.iter().enumerate() {
        assert_eq!(last.activations[name], sol.activations.profile(m), "{name}");
    }
    assert!(plan.stages.iter().any(|st| st.kind == "reach"));
    assert!(plan.stages.iter().any(|st| st.kind == "wrap"));
    assert_eq!(sim.final_time, plan.final_time);
    // Re-derived from the recording, not from the summary: the last shape against the
    // static grasp, and the penetration over every sample.
    let rec = report.recording.as_ref().unwrap();
    let arm = report.energy.arm();
    let grasp = octoarm::bilevel_opt::Grasp::paper([0.12, 0.12], 0.02).unwrap();
    let end = rec.shape(rec.samples.len() - 1);
    let static_nodes: Vec<[f64; 3]> =
        sol.equilibrium.poses.iter().map(|p| [p.x, p.y, p.theta]).collect();
    let error = node_distance(end, &static_nodes);
    let penetration = (0..rec.samples.len())
        .map(|k| grasp.diagnostics(arm, rec.shape(k)).max_penetration)
        .fold(0.0, f64::max);
    let contact = grasp.diagnostics(arm, end).contact_fraction;
    let static_contact = grasp.diagnostics(arm, &sol.equilibrium.poses).contact_fraction;
    println!(
        "observed: node error {error:.3e} m, penetration {penetration:.3e} m, contact {contact:.4} of static {static_contact:.4}, H rises {:?}",
        sim.max_relative_energy_rise
    );
    assert!(error <= 5e-4, "every node within 0.5 mm of the static grasp: {error} m");
    assert!(penetration <= 1e-3, "at most 1 mm into the object: {penetration} m");
    assert!(contact >= 0.9 * static_contact, "contact {contact} of static {static_contact}");
    assert!(sim.energy_monotone.iter().all(|&m| m), "{:?}", sim.max_relative_energy_rise);
    assert_eq!(sim.energy_monotone.len(), plan.stages.len() + 1, "rest, then every stage");
    // The summary says what the recording says.
    assert!((sim.settled_shape_error.unwrap() - error).abs() <= 1e-12 * error);
    assert_eq!(sim.max_penetration, Some(penetration));
    assert_eq!(sim.final_contact_fraction, Some(contact));
    // summary.json holds the plan: each stage's activations, switch time and static shape.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let stages = json["plan"]["stages"].as_array().unwrap();
    assert_eq!(stages.len(), plan.stages.len());
    for st in stages {
        assert!(st["start"].is_f64() && st["ramp"].is_f64());
        assert_eq!(st["static_shape"].as_array().unwrap().len(), arm.elements + 1);
        assert_eq!(st["activations"]["tm"].as_array().unwrap().len(), arm.elements);
    }
    assert!(json["simulation"]["settled_shape_error"].is_f64());
}

#[test]
fn with_contact_stiffness_zero_the_ghost_object_is_passed_through() {
    let report = run(
        "[task]\nkind = \"grasp\"\ncontact_stiffness = 0.0\n[simulation]\ndt = 1e-5\nfinal_time = 3.0\nrecord_fps = 50.0\n",
        &RunOptions::default(),
    );
    let s = &report.summary;
    assert!(s.plan.is_none(), "the ghost grasp is switched on at once, as in the paper");
    let sim = s.simulation.as_ref().unwrap();
    let penetration = sim.max_penetration.unwrap();
    println!("observed: ghost penetration {penetration:.3e} m, {:?}", sim.settled_shape_error);
    // Observed: 2.4 mm (22.8 mm with an optimum of J higher by 1e-3 relative, a different
    // local minimum); the physical plan must stay below 1 mm.
    assert!(penetration > 1e-3, "the straightening arm sweeps through the object: {penetration}");
    assert!(sim.settled_shape_error.unwrap() < 1e-3);
}

#[test]
fn an_object_out_of_reach_is_a_result_with_no_contact() {
    let report = run(
        "[arm]\nelements = 40\n[task]\nkind = \"grasp\"\nobject_center = [0.5, 0.0]\n[simulation]\ndt = 1e-5\nrecord_fps = 20.0\n",
        &RunOptions::default(),
    );
    let s = &report.summary;
    assert_eq!(s.solutions[0].contact_fraction, Some(0.0));
    assert_eq!(s.simulation.as_ref().unwrap().final_contact_fraction, Some(0.0));
    assert_eq!(s.plan.as_ref().unwrap().stages.len(), 1);
}

#[test]
fn what_the_plan_sets_and_an_object_at_the_base_are_refused_naming_the_field() {
    let cases = [
        ("[task]\nkind = \"grasp\"\nswitch_times = [0.0]\n", "task.switch_times"),
        ("[task]\nkind = \"grasp\"\n[simulation]\nfinal_time = 3.0\n", "simulation.final_time"),
        ("[task]\nkind = \"grasp\"\nobject_center = [0.01, 0.0]\n", "task.object_center"),
    ];
    for (text, field) in cases {
        let err = Scenario::parse(text, Path::new("bad.toml")).unwrap_err();
        assert!(err.problems().iter().any(|p| p.field == field), "{field}: {err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    // With the ghost object both are the scenario's to set.
    let ghost = "[task]\nkind = \"grasp\"\ncontact_stiffness = 0.0\nswitch_times = [0.0]\n[simulation]\nfinal_time = 3.0\n";
    assert!(Scenario::parse(ghost, Path::new("ghost.toml")).is_ok());
}
