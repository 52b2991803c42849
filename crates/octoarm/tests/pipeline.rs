//! The main job end to end, through the library, on a short scenario.

mod common;

use octoarm::Scenario;
use octoarm::run::{RunOptions, Silent};
use std::path::Path;

const SHORT_REACH: &str = r#"
[arm]
elements = 24
[task]
kind = "reach"
targets = [[0.12, 0.14], [0.16, 0.06]]
switch_times = [0.0, 2.5]
[simulation]
dt = 1.0e-4
final_time = 5.0
record_fps = 50.0
"#;

#[test]
fn short_reach_writes_every_output_with_the_documented_schema_and_settles_on_each_target() {
    let scenario = Scenario::parse(SHORT_REACH, Path::new("short-reach.toml")).unwrap();
    let out = common::fresh_dir("pipeline-reach");
    let (report, _) = common::run_and_write("reach", &scenario, &out).unwrap();
    for name in [
        "summary.json",
        "trajectory.csv",
        "activations.csv",
        "shapes.npz",
        "arm.svg",
        "arm.png",
        "activations.svg",
        "activations.png",
        "energy.svg",
        "energy.png",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    assert!(
        std::fs::read_dir(&out).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("partial"))
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "complete");
    let solutions = json["solutions"].as_array().unwrap();
    assert_eq!(solutions.len(), 2);
    for sol in solutions {
        for key in ["target", "activations", "static_tip", "static_tip_error", "cost", "optimizer"]
        {
            assert!(!sol[key].is_null(), "solutions[].{key} missing");
        }
        for m in ["lm_top", "lm_bottom", "tm"] {
            assert_eq!(sol["activations"][m].as_array().unwrap().len(), 24);
        }
        for k in ["total", "activation", "task"] {
            assert!(sol["cost"][k].is_f64());
        }
        for k in ["method", "iterations", "converged", "kkt_residual", "seconds"] {
            assert!(!sol["optimizer"][k].is_null(), "optimizer.{k} missing");
        }
        assert!(
            sol["static_tip_error"].as_f64().unwrap() < 1e-3,
            "static tip error {}",
            sol["static_tip_error"]
        );
    }
    let sim = &json["simulation"];
    assert_eq!(sim["steps"], 50_000);
    assert_eq!(sim["dt"], 1e-4);
    assert_eq!(sim["final_time"], 5.0);
    assert!(sim["seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(sim["tip_before_switch"].as_array().unwrap().len(), 2);
    for e in sim["settled_tip_error"].as_array().unwrap() {
        assert!(e.as_f64().unwrap() < 1e-3, "simulated tip {e} m from the static tip");
    }
    assert_eq!(sim["energy_monotone"], serde_json::json!([true, true]));

    // The trajectory has one row per recorded sample and the NPZ PyElastica's layout.
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("t_s,tip_x_m,tip_y_m,tip_theta_rad,H_J,T_J,V_J\n"));
    assert_eq!(traj.lines().count(), 1 + 251);
    let npz = std::fs::read(out.join("shapes.npz")).unwrap();
    let text = String::from_utf8_lossy(&npz);
    assert!(text.contains("position_collection.npy") && text.contains("'shape': (1, 251, 3, 25)"));
    assert!(text.contains("radius_collection.npy") && text.contains("'shape': (1, 251, 25)"));
    assert!(text.contains("time.npy") && text.contains("'shape': (251,)"));
    assert_eq!(report.summary.solutions.len(), 2);
    // And the keys GazzolaLab's Blender converter reads: positions per node, radii per
    // element, one row per sample.
    assert!(text.contains("position_history.npy") && text.contains("'shape': (251, 3, 25)"));
    assert!(text.contains("radius_history.npy") && text.contains("'shape': (251, 24)"));
    numpy_reads_the_shapes(&out.join("shapes.npz"), &report);
}

/// Reads `shapes.npz` back with numpy (when python3 has it) and checks the Blender keys'
/// values against the report: the recorded tip and the element radii.
fn numpy_reads_the_shapes(path: &Path, report: &octoarm::run::TaskReport) {
    let has_numpy = std::process::Command::new("python3")
        .args(["-c", "import numpy"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        has_numpy || std::env::var_os("CI").is_none(),
        "CI: python3 must have numpy (.ci/run installs it)"
    );
    if !has_numpy {
        eprintln!("python3 with numpy not found: shapes.npz checked by its headers only");
        return;
    }
    let script = "import sys, numpy as np\nd = np.load(sys.argv[1])\np, r = d['position_history'], d['radius_history']\nprint(repr(float(p[-1, 0, -1])), repr(float(p[-1, 1, -1])), repr(float(r[0, 0])), repr(float(r[-1, -1])), p.shape == d['position_collection'].shape[1:])";
    let out =
        std::process::Command::new("python3").args(["-c", script]).arg(path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Vec<&str> = text.split_whitespace().collect();
    let rec = report.recording.as_ref().unwrap();
    let tip = rec.samples.last().unwrap().tip;
    let arm = report.energy.arm();
    assert_eq!(v[0].parse::<f64>().unwrap(), tip.x);
    assert_eq!(v[1].parse::<f64>().unwrap(), tip.y);
    assert_eq!(v[2].parse::<f64>().unwrap(), arm.section(0).radius);
    assert_eq!(v[3].parse::<f64>().unwrap(), arm.section(arm.elements - 1).radius);
    assert_eq!(v[4], "True");
}

#[test]
fn statics_only_reach_writes_no_simulation_and_reports_an_unreachable_target_as_a_result() {
    let text = "[arm]\nelements = 16\n[task]\nkind = \"reach\"\ntargets = [[0.3, 0.0]]\n";
    let scenario = Scenario::parse(text, Path::new("far.toml")).unwrap();
    let out = common::fresh_dir("pipeline-far");
    let options = RunOptions { statics_only: true, ..RunOptions::default() };
    let mut report = octoarm::run::task("reach", &scenario, &options, &mut Silent).unwrap();
    octoarm::io::write_task(&out, &mut report).unwrap();
    let sol = &report.summary.solutions[0];
    assert!(sol.static_tip_error.unwrap() > 0.05, "an arm of 0.2 m cannot reach 0.3 m");
    assert!(report.summary.simulation.is_none());
    assert!(!out.join("trajectory.csv").exists());
    assert!(out.join("summary.json").is_file());
}

#[test]
fn running_a_statics_scenario_as_reach_is_refused_naming_the_field() {
    let scenario = Scenario::parse("", Path::new("statics.toml")).unwrap();
    let err = octoarm::run::reach(&scenario).unwrap_err();
    assert!(err.to_string().contains("task.kind"), "{err}");
}
