//! The statics of a scenario file, through the library, as `cargo xtask statics` runs it.

mod common;

fn default_statics() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/statics.toml")
}

#[test]
fn default_statics_scenario_writes_a_summary_with_the_documented_schema() {
    let out = common::empty_dir("statics_command-statics");
    let (summary, path) = octoarm::io::statics_file(&default_statics(), &out).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let nodes = json["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 101);
    assert_eq!(nodes[0], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(json["tip"].as_array().unwrap().len(), 3);
    assert_eq!(json["tip"], nodes[100]);
    assert!(json["max_residual"].as_f64().unwrap() < 1e-12);
    assert!((json["arm_length"].as_f64().unwrap() - summary.arm_length).abs() == 0.0);
    // LM_t = 0.3 with TM = 0.2 bends the arm toward +y.
    assert!(summary.tip[1] > 0.0);
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind: {leftovers:?}");
}

#[test]
fn bad_scenario_names_file_field_value_and_what_is_allowed_and_writes_nothing() {
    let dir = common::empty_dir("statics_command-bad");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "[arm]\nelements = 10\nlength = -0.2\n[activations]\nlm_top = [0.5, 0.5]\ntm = nan\n",
    )
    .unwrap();
    let out = dir.join("out");
    let err = octoarm::io::statics_file(&file, &out).unwrap_err().to_string();
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("arm.length") && err.contains("-0.2") && err.contains("> 0"), "{err}");
    assert!(err.contains("activations.lm_top") && err.contains("exactly 10"), "{err}");
    assert!(err.contains("activations.tm") && err.contains("nan"), "{err}");
    assert!(!out.exists(), "no output folder for a refused scenario");
}
