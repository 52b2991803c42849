//! 3D reach scenarios: the files `cargo xtask reach` writes for `[arm] dimension = 3`
//! (with and without `--statics-only`), COOMM's journal reach simulated onto its target,
//! and bad input refused with its file, field, value and what is allowed.

mod common;

use octoarm::run::{RunOptions, Silent};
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
    let (summary, files) =
        octoarm::io::write_reach3d(&scenario, &STATICS_ONLY, &mut Silent, &out).unwrap();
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

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn coomms_journal_reach_simulated_settles_within_1_mm_of_each_target_before_the_next_switch() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/reach-3d.toml");
    let scenario = SpatialReachScenario::load_if_spatial(&path).unwrap().unwrap();
    assert_eq!((scenario.switch_times.clone(), scenario.ramp), (vec![0.0, 4.0], 1.0));
    let report = octoarm::run::reach3d(&scenario, &RunOptions::default(), &mut Silent).unwrap();
    let recording = &report.simulation.as_ref().unwrap().recording;
    let sim = report.summary.simulation.as_ref().unwrap();
    assert_eq!((sim.status, sim.steps), ("finished", 80_000));
    let ends = [4.0, 8.0];
    for (k, target) in scenario.targets.iter().enumerate() {
        // Statically: the optimum's tip, from its own poses.
        let static_tip: [f64; 3] =
            report.solutions[k].equilibrium.poses.last().unwrap().position.into();
        assert!(distance(static_tip, *target) < 1e-3, "target {k}: static tip {static_tip:?}");
        // In the motion: the last recorded tip before the next switch, from the samples.
        let before: Vec<_> = recording.samples.iter().filter(|x| x.time < ends[k]).collect();
        let tip: [f64; 3] = before.last().unwrap().tip.position.into();
        let off = distance(tip, *target);
        assert!(off < 1e-3, "target {k}: simulated tip {tip:?} is {off} m off");
        assert!((sim.tip_error[k] - distance(sim.tip_before_switch[k], *target)).abs() < 1e-15);
        assert!(sim.tip_error[k] < 1e-3, "target {k}: {} m at the switch", sim.tip_error[k]);
        // Settling reported, and from then on every sample is within 1 mm of the statics.
        let from = scenario.switch_times[k];
        let settled = sim.settling_time[k].unwrap_or_else(|| panic!("target {k} not settled"));
        assert!(settled > scenario.ramp && from + settled < ends[k], "target {k}: {settled} s");
        for x in recording.samples.iter().filter(|x| x.time >= from + settled && x.time < ends[k]) {
            assert!(distance(x.tip.position.into(), static_tip) <= 1e-3, "t = {}", x.time);
        }
        assert!(sim.energy_monotone[k]);
    }
    assert_eq!(report.summary.solutions.len(), 2);
}

#[test]
fn without_statics_only_the_3d_reach_is_simulated_and_its_shapes_written() {
    let scenario = parse(
        "[arm]\ndimension = 3\nelements = 10\n[task]\nkind = \"reach\"\ntargets = [[0.1, 0.1, 0.0], [0.12, 0.0, 0.1]]\nramp = 0.1\n[simulation]\ndt = 1e-4\nfinal_time = 0.4\nrecord_fps = 100\n[damping]\nmodel = \"coomm\"\n[environment]\ndrag = \"coomm\"\n",
    )
    .unwrap();
    assert_eq!(scenario.switch_times, vec![0.0, 0.2]);
    let out = common::fresh_dir("reach3d-simulated");
    let (summary, files) =
        octoarm::io::write_reach3d(&scenario, &RunOptions::default(), &mut Silent, &out).unwrap();
    assert!(files.iter().any(|f| f.ends_with("shapes.npz")), "{files:?}");
    let page = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert!(
        page.contains("\"task\":\"reach\"") && page.contains("[0.12,0.0,0.1]"),
        "the 3D reach's viewer marks its targets"
    );
    let sim = summary.simulation.as_ref().unwrap();
    assert_eq!((sim.status, sim.steps, sim.drag), ("finished", 4_000, true));
    assert_eq!((sim.tip_before_switch.len(), sim.energy_monotone.len()), (2, 2));
    let npz = std::fs::read(out.join("shapes.npz")).unwrap();
    let text = String::from_utf8_lossy(&npz);
    assert!(text.contains("'shape': (1, 41, 3, 11)"), "41 samples of 11 nodes");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["simulation"]["switch_times"], serde_json::json!([0.0, 0.2]));
    assert_eq!(json["parameters"]["simulation"]["dt"], 1e-4);
    // A scenario built in code with a switch time missing is refused, naming the field.
    let short = SpatialReachScenario { switch_times: vec![0.0], ..scenario };
    let err = octoarm::run::reach3d(&short, &RunOptions::default(), &mut Silent).unwrap_err();
    assert!(err.to_string().contains("task.switch_times"), "{err}");
}

fn angle_between_frames(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> f64 {
    let trace: f64 = (0..3).map(|r| (0..3).map(|c| a[r][c] * b[r][c]).sum::<f64>()).sum();
    (0.5 * (trace - 1.0)).clamp(-1.0, 1.0).acos()
}

#[test]
fn the_target_frame_turns_the_static_tip_toward_it() {
    let base = "[arm]\ndimension = 3\nelements = 40\n[task]\nkind = \"reach\"\ntargets = [[0.01, 0.15, 0.06]]\n";
    let free = parse(base).unwrap();
    let free = octoarm::run::reach3d(&free, &STATICS_ONLY, &mut Silent).unwrap();
    let tip = &free.summary.solutions[0];
    assert!(tip.static_tip_orientation_error.is_none());
    // The rows of static_tip_directors are d1, d2, d3: d3 along the last element's chord.
    let poses = &free.solutions[0].equilibrium.poses;
    let chord = poses[poses.len() - 1].position - poses[poses.len() - 2].position;
    let d3 = tip.static_tip_directors[2];
    let along = (chord[0] * d3[0] + chord[1] * d3[1] + chord[2] * d3[2]) / chord.norm();
    assert!(along > 0.999, "d3 · chord = {along}");
    // Ask for the tip's axis turned by 0.5 rad about its d1 (d1 kept).
    let [d1, d2, d3] = tip.static_tip_directors;
    let (c, s) = (0.5f64.cos(), 0.5f64.sin());
    let tangent = [0, 1, 2].map(|k| c * d3[k] + s * d2[k]);
    let frame = [d1, [0, 1, 2].map(|k| c * d2[k] - s * d3[k]), tangent];
    let show = |v: [f64; 3]| format!("[{:.17e}, {:.17e}, {:.17e}]", v[0], v[1], v[2]);
    let text = format!("{base}target_tangent = {}\ntarget_normal = {}\n", show(tangent), show(d1));
    let scenario = parse(&text).unwrap();
    let f = scenario.orientation.unwrap();
    assert_eq!(f.mu_q, 1e-3 * scenario.mu_tip);
    let turned = octoarm::run::reach3d(&scenario, &STATICS_ONLY, &mut Silent).unwrap();
    let t = &turned.summary.solutions[0];
    let before = angle_between_frames(tip.static_tip_directors, frame);
    let after = angle_between_frames(t.static_tip_directors, frame);
    assert!((before - 0.5).abs() < 1e-9, "{before}");
    assert!((t.static_tip_orientation_error.unwrap() - after).abs() < 1e-9);
    // Observed: 4.3e-5 rad and a tip 24 µm off with COOMM's weight ratio.
    assert!(after < 2e-4, "orientation error {after} rad (without the term {before})");
    assert!(t.optimizer.converged && t.static_tip_error < 1e-4, "{t:?}");
    let json = serde_json::to_value(&turned.summary).unwrap();
    assert_eq!(json["parameters"]["target_frame"]["mu_q"], 100.0);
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
            "targets = [[0.1, 0.1, 0.0]]\ntarget_tangent = [1.0, 0.0, 0.0]\ntarget_normal = [0.0, 0.6, 0.8]\nmu_q = 0.0",
            "task.mu_q",
            "0",
            "> 0 (m)",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\ntarget_tangent = [1.0, 0.1, 0.0]\ntarget_normal = [0.0, 0.0, 1.0]",
            "task.target_tangent",
            "[1.0, 0.1, 0.0]",
            "unit vector",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\ntarget_tangent = [1.0, 0.0, 0.0]\ntarget_normal = [0.6, 0.8, 0.0]",
            "task.target_normal",
            "0.6",
            "orthogonal to target_tangent",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\ntarget_tangent = [1.0, 0.0, 0.0]",
            "task.target_normal",
            "(missing)",
            "both target_tangent and target_normal",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\nmu_q = 5.0",
            "task.mu_q",
            "5",
            "only with target_tangent and target_normal",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[[switch]]\nat = 1.0",
            "switch",
            "(a table)",
            "task.switch_times",
        ),
        (
            "targets = [[0.1, 0.1, 0.0], [0.1, 0.0, 0.1]]\nswitch_times = [0.0, 1.0]\nramp = 2.0\n[simulation]\nfinal_time = 5.0",
            "task.ramp",
            "2",
            "shortest interval between switches",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\nswitch_times = [1.0]",
            "task.switch_times",
            "[1.0]",
            "starting at 0 s",
        ),
        (
            "targets = [[0.1, 0.1, 0.0]]\n[damping]\nmodel = \"coomm\"\nrate = 2.0",
            "damping.rate",
            "2",
            "mass-proportional",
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

/// Records the stages a run begins.
#[derive(Default)]
struct Stages(Vec<String>);

impl octoarm::run::Observer for Stages {
    fn begin(&mut self, stage: &str, _total: u64) {
        self.0.push(stage.to_string());
    }
}

#[test]
fn a_3d_reach_whose_simulation_would_be_refused_is_refused_before_optimising() {
    let text = "[arm]\ndimension = 3\nelements = 10\n[task]\nkind = \"reach\"\ntargets = [[0.1, 0.1, 0.0]]\n[simulation]\ndt = 1e-4\nfinal_time = 0.2\nrecord_fps = 100\n";
    let scenario = parse(text).unwrap();
    let mut stages = Stages::default();
    octoarm::run::reach3d(&scenario, &RunOptions::default(), &mut stages).unwrap();
    assert_eq!(stages.0, ["optimising", "simulation"]);

    let tight = RunOptions { max_recording_bytes: 1000, ..RunOptions::default() };
    let mut stages = Stages::default();
    let err = octoarm::run::reach3d(&scenario, &tight, &mut stages).unwrap_err();
    assert!(matches!(err, octoarm::Error::RecordingTooLarge { .. }), "{err}");
    assert!(stages.0.is_empty(), "refused after {:?}", stages.0);

    let unstable = parse(&text.replace("dt = 1e-4", "dt = 1e-2")).unwrap();
    let mut stages = Stages::default();
    let err = octoarm::run::reach3d(&unstable, &RunOptions::default(), &mut stages).unwrap_err();
    assert!(matches!(err, octoarm::Error::UnstableTimeStep { .. }), "{err}");
    assert!(err.to_string().contains("reach3d.toml"), "{err}");
    assert!(stages.0.is_empty(), "refused after {:?}", stages.0);
}
