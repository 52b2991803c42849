//! 3D reach scenarios: the files `cargo xtask reach --statics-only` writes for
//! `[arm] dimension = 3`, the missing simulation said as an error, and bad input refused
//! with its file, field, value and what is allowed.

mod common;

use octoarm::run::RunOptions;
use octoarm::scenario::SpatialReachScenario;
use std::path::Path;

fn parse(text: &str) -> Result<SpatialReachScenario, String> {
    SpatialReachScenario::parse_if_spatial(text, Path::new("reach3d.toml"))
        .map(|s| s.expect("dimension 3"))
        .map_err(|e| e.to_string())
}

const STATICS_ONLY: RunOptions = RunOptions { statics_only: true, max_recording_bytes: 0 };

#[test]
fn the_shipped_scenario_reaches_coomms_targets_in_turn_and_writes_summary_and_figures() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/reach-3d.toml");
    let scenario = SpatialReachScenario::load_if_spatial(&path).unwrap().unwrap();
    assert_eq!(scenario.targets, vec![[0.01, 0.15, 0.06], [0.02, 0.02, 0.02]]);
    let out = common::fresh_dir("reach3d-shipped");
    let (summary, files) = octoarm::io::write_reach3d(&scenario, &STATICS_ONLY, &out).unwrap();
    assert_eq!(files.len(), 5, "{files:?}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let solutions = json["solutions"].as_array().unwrap();
    assert_eq!(solutions.len(), 2);
    for (s, target) in solutions.iter().zip(&scenario.targets) {
        let t: Vec<f64> =
            s["target"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(t, target.to_vec());
        let tip: Vec<f64> =
            s["static_tip"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let err =
            ((tip[0] - t[0]).powi(2) + (tip[1] - t[1]).powi(2) + (tip[2] - t[2]).powi(2)).sqrt();
        assert!((err - s["static_tip_error"].as_f64().unwrap()).abs() < 1e-15);
        assert!(err < 1e-4, "tip {err} m off");
        let groups = s["activations"].as_object().unwrap();
        let names: Vec<&str> = groups.keys().map(|k| k.as_str()).collect();
        assert_eq!(names, ["lm1", "lm2", "lm3", "lm4", "om_left", "om_right", "tm"]);
        assert!(groups.values().all(|v| v.as_array().unwrap().len() == 100));
        assert!(s["optimizer"]["converged"].as_bool().unwrap());
        assert!(s["optimizer"]["kkt_residual"].as_f64().unwrap() <= 1e-8);
        assert!(s["cost"]["total"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(summary.solutions.len(), 2);
}

#[test]
fn without_statics_only_the_missing_3d_simulation_is_an_error_and_nothing_is_written() {
    let scenario = parse("[arm]\ndimension = 3\nelements = 10\n[task]\nkind = \"reach\"\ntargets = [[0.1, 0.1, 0.0]]\n").unwrap();
    let out = common::fresh_dir("reach3d-no-simulation");
    let err = octoarm::io::write_reach3d(&scenario, &RunOptions::default(), &out).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("reach3d.toml")
            && text.contains("simulation")
            && text.contains("--statics-only"),
        "{text}"
    );
    assert!(std::fs::read_dir(&out).map_or(true, |mut d| d.next().is_none()));
}

#[test]
fn a_planar_reach_scenario_is_not_read_as_3d() {
    let planar = "[task]\nkind = \"reach\"\ntargets = [[0.1, 0.1]]\n";
    assert!(SpatialReachScenario::parse_if_spatial(planar, Path::new("p.toml")).unwrap().is_none());
}

#[test]
fn bad_3d_reach_input_names_file_field_value_and_what_is_allowed() {
    let base = "[arm]\ndimension = 3\n[task]\nkind = \"reach\"\n";
    for (extra, field, value, allowed) in [
        ("targets = [[0.1, 0.1]]", "task.targets[0]", "[0.1, 0.1]", "[x, y, z]"),
        ("targets = [[0.1, \"a\", 0.0]]", "task.targets[0]", "\"a\"", "three finite numbers"),
        ("targets = []", "task.targets", "[]", "at least 1 point"),
        ("", "task.targets", "(missing)", "at least 1 point"),
        ("targets = [[0.0, 0.0, 0.001]]", "task.targets[0]", "[0.0, 0.0, 0.001]", "base"),
        ("targets = [[0.1, 0.1, 0.0]]\nmu_tip = -1.0", "task.mu_tip", "-1", "> 0"),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[optimizer]\nmethod = \"bfgs\"",
            "optimizer.method",
            "bfgs",
            "projected-newton",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[optimizer]\nextra_starts = 2",
            "optimizer.extra_starts",
            "2",
            "0 with [arm] dimension = 3",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[activations]\ntm = 0.1",
            "activations",
            "(a table)",
            "statics scenario",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[simulation]\ndt = 1e-5",
            "simulation",
            "(a table)",
            "not yet available",
        ),
    ] {
        let err = parse(&format!("{base}{extra}\n")).unwrap_err();
        for part in ["reach3d.toml", field, value, allowed] {
            assert!(err.contains(part), "{extra:?}: `{part}` missing from: {err}");
        }
    }
    // Another kind is not a 3D reach: it goes to the statics / simulation reader.
    let other = "[arm]\ndimension = 3\n[task]\nkind = \"simulate\"\n";
    assert!(SpatialReachScenario::parse_if_spatial(other, Path::new("s.toml")).unwrap().is_none());
    let err = parse("[arm]\ndimension = 3\nradius_tip = 1.0\n[task]\nkind = \"reach\"\ntargets = [[0.1, 0.1, 0.0]]\n").unwrap_err();
    assert!(err.contains("arm.radius_tip"), "{err}");
}
