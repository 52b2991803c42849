//! 3D `kind = "simulate"` scenarios: the run, its files in PyElastica's layout, and bad
//! input refused with its field, value and what is allowed.

mod common;

use octoarm::run::{RunOptions, Silent};
use octoarm::scenario::{ScenarioError, SpatialScenario, StaticsScenario};
use std::path::Path;

fn spatial(text: &str) -> Result<SpatialScenario, ScenarioError> {
    match StaticsScenario::parse(text, Path::new("sim3d.toml"))? {
        StaticsScenario::Spatial(s) => Ok(s),
        StaticsScenario::Planar(_) => panic!("read as planar"),
    }
}

const SHORT: &str = r#"
[arm]
dimension = 3
elements = 20
[task]
kind = "simulate"
[simulation]
dt = 2e-5
final_time = 0.4
record_fps = 100
[damping]
model = "coomm"
[environment]
drag = "coomm"
[activations]
lm2 = 0.4
om_right = 0.3
[[switch]]
at = 0.2
ramp = 0.05
lm1 = 0.5
"#;

#[test]
fn a_3d_simulation_writes_its_summary_and_pyelastica_shapes() {
    let scenario = spatial(SHORT).unwrap();
    let sim = scenario.simulation.as_ref().unwrap();
    assert_eq!(sim.switches.len(), 1);
    assert!(
        sim.dynamics.drag.is_some()
            && (sim.dynamics.damping.bending
                - 0.2 / (1050.0 * std::f64::consts::PI * 0.012f64.powi(4)))
            .abs()
                < 1e-9
    );
    let out = common::fresh_dir("simulate3d");
    let (report, files) =
        octoarm::io::write_simulate3d(&scenario, &RunOptions::default(), &out).unwrap();
    assert_eq!(files.len(), 4, "summary, shapes, viewer.html, motion.gif: {files:?}");
    let s = &report.summary;
    assert_eq!((s.status, s.steps, s.switch_times.clone()), ("finished", 20_000, vec![0.0, 0.2]));
    assert_eq!(s.tip_before_switch.len(), 2);
    assert!(s.energy_monotone.iter().all(|&m| m));
    // The final tip is the recorded one, and the arm left the straight rest line.
    let last = report.recording.samples.last().unwrap();
    assert_eq!(s.final_tip, <[f64; 3]>::from(last.tip.position));
    assert!(s.final_tip[1].abs() + s.final_tip[2].abs() > 0.01);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["parameters"]["dimension"], 3);
    assert_eq!(json["tip_before_switch"].as_array().unwrap().len(), 2);
    let npz = std::fs::read(out.join("shapes.npz")).unwrap();
    let text = String::from_utf8_lossy(&npz);
    for (key, shape) in [
        ("position_collection", "(1, 41, 3, 21)"),
        ("director_collection", "(1, 41, 3, 3, 20)"),
        ("radius_collection", "(1, 41, 20)"),
        ("time", "(41,)"),
    ] {
        assert!(
            text.contains(&format!("{key}.npy")) && text.contains(&format!("'shape': {shape}")),
            "{key}"
        );
    }
}

#[test]
fn bad_3d_simulation_input_is_refused_naming_the_field() {
    let refused = |text: &str, field: &str| {
        let err = spatial(text).unwrap_err();
        assert!(err.problems().iter().any(|p| p.field == field), "{field} not named: {err}");
    };
    let base = "[arm]\ndimension = 3\nelements = 10\n[task]\nkind = \"simulate\"\n[simulation]\nfinal_time = 1.0\n";
    refused(&format!("{base}[[switch]]\nat = 1.5\nlm1 = 0.2\n"), "switch[0].at");
    refused(&format!("{base}[[switch]]\nlm1 = 0.2\n"), "switch[0].at");
    refused(&format!("{base}[[switch]]\nat = 0.5\nlm1 = 1.2\n"), "switch[0].lm1");
    refused(
        &format!("{base}[[switch]]\nat = 0.5\nramp = 0.3\n[[switch]]\nat = 0.6\n"),
        "switch[1].at",
    );
    refused(&format!("{base}[damping]\nmodel = \"coomm\"\nrate = 3.0\n"), "damping.rate");
    refused(&format!("{base}[environment]\ndrag = \"air\"\n"), "environment.drag");
    refused(&format!("{base}[[switch]]\nat = 0.5\nlm_top = 0.2\n"), "switch[0].lm_top");
    refused("[arm]\ndimension = 3\n[damping]\nrate = 2.0\n", "damping");
    refused("[arm]\ndimension = 3\n[task]\nkind = \"grasp\"\n", "task.kind");
    // A statics scenario has nothing to simulate: the run says so.
    let statics = spatial("[arm]\ndimension = 3\nelements = 10\n").unwrap();
    let err = octoarm::run::simulate3d(&statics, &RunOptions::default(), &mut Silent).unwrap_err();
    assert!(err.to_string().contains("task.kind"), "{err}");
    // An unstable time step is refused before any work, with the bound.
    let fast = spatial(&base.replace("final_time = 1.0", "final_time = 1.0\ndt = 0.01")).unwrap();
    let err = octoarm::run::simulate3d(&fast, &RunOptions::default(), &mut Silent).unwrap_err();
    assert!(err.to_string().contains("stability limit"), "{err}");
}
