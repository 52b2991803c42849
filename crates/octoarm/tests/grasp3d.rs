//! The 3D grasp command (`cargo xtask grasp --scenario scenarios/grasp-3d.toml`): COOMM's
//! cylinder grasped, planned and simulated with the cylinder present, its files; bad input
//! refused before any work with no output; an untouchable cylinder a result.

mod common;

use octoarm::run::{RunOptions, Silent};
use octoarm::scenario::SpatialGraspScenario;
use std::path::Path;

fn parse(text: &str) -> Result<SpatialGraspScenario, String> {
    SpatialGraspScenario::parse_if_spatial(text, Path::new("grasp3d.toml"))
        .map(|s| s.expect("a 3D grasp"))
        .map_err(|e| e.to_string())
}

fn shipped() -> SpatialGraspScenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/grasp-3d.toml");
    SpatialGraspScenario::load_if_spatial(&path).unwrap().unwrap()
}

/// The shipped scenario end to end: the simulated arm ends with at least 0.9 of the static
/// optimum's contact fraction, every node within 0.5 mm of the static grasp, no node more
/// than 1 mm inside the cylinder over the whole motion, and `H` non-increasing in every
/// hold; `summary.json` has the plan's stages with their activations, switch times and
/// static shapes, and the files are written.
#[test]
fn the_shipped_3d_grasp_holds_coomms_cylinder_in_the_simulation_and_writes_its_files() {
    let scenario = shipped();
    let out = common::fresh_dir("grasp3d-shipped");
    let (summary, files) =
        octoarm::io::write_grasp3d(&scenario, &RunOptions::default(), &mut Silent, &out).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let solution = &json["solutions"][0];
    let statics = solution["diagnostics"]["contact_fraction"].as_f64().unwrap();
    let sim = &json["simulation"];
    let simulated = sim["final_contact_fraction"].as_f64().unwrap();
    let penetration = sim["max_penetration"].as_f64().unwrap();
    let shape_error = sim["settled_shape_error"].as_f64().unwrap();
    println!(
        "static contact {statics}, simulated {simulated}, deepest {penetration:e} m, shape {shape_error:e} m"
    );
    // Observed (ξ = 1e9): 1.0 and 1.0, 3.3 µm, 5.8 µm (asserted at 20 µm each, the targets
    // are 1 mm and 0.5 mm; without the contact the arm dips 80 µm in).
    assert!(statics > 0.9, "{statics}");
    assert!(simulated >= 0.9 * statics, "{simulated} of {statics}");
    assert!(penetration <= 2e-5, "{penetration:e} m");
    assert!(shape_error <= 2e-5, "{shape_error:e} m");
    let monotone = sim["energy_monotone"].as_array().unwrap();
    assert_eq!(monotone.len(), summary.plan.as_ref().unwrap().stages.len());
    assert!(monotone.iter().all(|m| m.as_bool().unwrap()));
    assert_eq!(sim["status"], "finished");
    assert!(sim["contact"].as_bool().unwrap());

    let plan = &json["plan"];
    let stages = plan["stages"].as_array().unwrap();
    assert!(plan["clears_statically"].as_bool().unwrap());
    // The straight arm at rest passes 21.2 mm from COOMM's cylinder (observed 21.24 mm).
    let rest_gap = plan["rest_gap"].as_f64().unwrap();
    assert!((rest_gap - 0.0212).abs() <= 1e-4, "{rest_gap} m");
    assert_eq!(stages[0]["kind"], "reach");
    assert_eq!(stages.last().unwrap()["kind"], "wrap");
    let switches: Vec<f64> =
        plan["switch_times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    assert!(switches.windows(2).all(|w| w[0] < w[1]), "{switches:?}");
    for stage in stages {
        assert_eq!(stage["static_shape"].as_array().unwrap().len(), 101);
        assert_eq!(stage["activations"].as_object().unwrap().len(), 7);
    }
    // The last stage holds the optimum.
    assert_eq!(stages.last().unwrap()["activations"], solution["activations"]);
    assert!(solution["optimizer"]["converged"].as_bool().unwrap());
    assert_eq!(json["object"]["radius"], 0.02);

    let names: Vec<String> =
        files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for name in ["summary.json", "shapes.npz", "viewer.html", "motion.gif", "arm3d-grasp.svg"] {
        assert!(names.iter().any(|n| n == name), "{name} missing from {names:?}");
    }
    let page = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert!(page.contains("\"object_lines_m\""), "the viewer's scene draws the cylinder");
}

/// Bad input is refused with the file, the field and what is allowed before any work,
/// and nothing is written.
#[test]
fn bad_3d_grasp_input_names_the_field_and_writes_nothing() {
    let base = "[arm]\ndimension = 3\n[task]\nkind = \"grasp\"\n";
    for (extra, field) in [
        ("object_axis = [0.0, 0.0, 0.0]\n", "task.object_axis"),
        ("object_center = [0.0, 0.02, 0.0]\n", "task.object_center"),
        ("object_length = 0.0\n", "task.object_length"),
        ("contact_stiffness = -1.0\n", "task.contact_stiffness"),
    ] {
        let err = parse(&format!("{base}{extra}")).unwrap_err();
        assert!(err.contains("grasp3d.toml") && err.contains(field), "{extra}: {err}");
    }
    // Refused at run time before the optimisation: a recording over the limit (for the
    // longest plan the options allow) and a time step above the stability bound.
    let scenario = shipped();
    let out = common::fresh_dir("grasp3d-refused");
    let tight = RunOptions { max_recording_bytes: 1000, ..RunOptions::default() };
    let mut stages = Stages::default();
    let err = octoarm::io::write_grasp3d(&scenario, &tight, &mut stages, &out).unwrap_err();
    assert!(matches!(err, octoarm::Error::RecordingTooLarge { .. }), "{err}");
    assert!(stages.0.is_empty(), "refused after {:?}", stages.0);
    let mut unstable = scenario.clone();
    unstable.dynamics.simulation.dt = 1e-2;
    let mut stages = Stages::default();
    let err = octoarm::io::write_grasp3d(&unstable, &RunOptions::default(), &mut stages, &out)
        .unwrap_err();
    assert!(matches!(err, octoarm::Error::UnstableTimeStep { .. }), "{err}");
    assert!(stages.0.is_empty(), "refused after {:?}", stages.0);
    assert!(!out.exists(), "a refused run writes nothing");
}

/// Records the stages a run begins.
#[derive(Default)]
struct Stages(Vec<String>);

impl octoarm::run::Observer for Stages {
    fn begin(&mut self, stage: &str, _total: u64) {
        self.0.push(stage.to_string());
    }
}

/// A cylinder the arm cannot reach is a result, not an error: the grasp ends with contact
/// fraction 0, statically and in the simulation.
#[test]
fn an_untouchable_cylinder_gives_contact_fraction_zero() {
    let text = "[arm]\ndimension = 3\nelements = 40\n[task]\nkind = \"grasp\"\nobject_center = [0.5, 0.5, 0.0]\n[simulation]\ndt = 1e-4\nrecord_fps = 20\n";
    let scenario = parse(text).unwrap();
    let report = octoarm::run::grasp3d(&scenario, &RunOptions::default(), &mut Silent).unwrap();
    let s = &report.summary;
    assert_eq!(s.solutions[0].diagnostics.contact_fraction, 0.0);
    let sim = s.simulation.as_ref().unwrap();
    assert_eq!(sim.status, "finished");
    assert_eq!(sim.final_contact_fraction, 0.0);
    assert_eq!(sim.max_penetration, 0.0);
}
