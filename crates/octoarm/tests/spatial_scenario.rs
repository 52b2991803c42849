//! 3D statics scenarios: the files `cargo xtask statics` writes for `[arm] dimension = 3`,
//! and every bad input refused with its file, field, value and what is allowed.

mod common;

use muscle_energy::spatial::Preset;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use octoarm::Scenario;
use octoarm::muscle_energy;
use octoarm::rod_kinematics::spatial::{SpatialPose, strains_from_poses};
use octoarm::scenario::{SpatialScenario, StaticsScenario};
use proptest::prelude::*;
use std::path::Path;

fn spatial(text: &str, file: &str) -> SpatialScenario {
    match StaticsScenario::parse(text, Path::new(file)).unwrap() {
        StaticsScenario::Spatial(s) => s,
        StaticsScenario::Planar(_) => panic!("{file} read as planar"),
    }
}

fn rows(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
        .collect()
}

#[test]
fn the_3d_scenario_writes_an_equilibrium_summary_and_a_figure() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/statics-3d.toml");
    let scenario = spatial(&std::fs::read_to_string(&path).unwrap(), "statics-3d.toml");
    let out = common::fresh_dir("spatial_scenario-statics3d");
    let (summary, files) = octoarm::io::write_statics3d(&scenario, &out).unwrap();
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    for f in ["summary.json", "arm3d.svg", "arm3d.png"] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    assert_eq!(names.len(), 3, "only the three files, no temporary ones: {names:?}");
    assert_eq!(files.len(), 3);

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let nodes = rows(&json["nodes"]);
    let quats = rows(&json["node_quaternions"]);
    assert_eq!((nodes.len(), quats.len()), (101, 101));
    assert!(nodes.iter().all(|r| r.len() == 3) && quats.iter().all(|q| q.len() == 4));
    assert_eq!(nodes[0], vec![0.0; 3]);
    assert_eq!(json["tip"], json["nodes"][100]);
    assert_eq!(json["tip_quaternion"], json["node_quaternions"][100]);
    assert_eq!(json["parameters"]["dimension"], 3);
    assert_eq!(json["parameters"]["preset"], "coomm");
    assert_eq!(json["parameters"]["groups"].as_array().unwrap().len(), 7);
    assert_eq!(json["activations"]["lm2"].as_array().unwrap().len(), 100);

    // The directors are the rows of the quaternion's rotation, re-derived by hand.
    let q = &quats[100];
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    assert!(((w * w + x * x + y * y + z * z) - 1.0).abs() < 1e-14);
    let columns = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)],
        [2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)],
        [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let directors = rows(&json["tip_directors"]);
    for k in 0..3 {
        for c in 0..3 {
            assert!((directors[k][c] - columns[k][c]).abs() < 2e-15, "d{} {directors:?}", k + 1);
        }
    }
    let length: f64 = nodes
        .windows(2)
        .map(|p| {
            ((p[1][0] - p[0][0]).powi(2)
                + (p[1][1] - p[0][1]).powi(2)
                + (p[1][2] - p[0][2]).powi(2))
            .sqrt()
        })
        .sum();
    assert!((json["arm_length"].as_f64().unwrap() - length).abs() < 1e-15);

    // The poses written are an equilibrium of the activations read: the strains
    // recovered from them carry no load in any element.
    let poses: Vec<SpatialPose> = nodes
        .iter()
        .zip(&quats)
        .map(|(r, q)| SpatialPose {
            position: Vector3::new(r[0], r[1], r[2]),
            orientation: UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
        })
        .collect();
    let energy = scenario.energy().unwrap();
    let strains = strains_from_poses(energy.arm().element_length(), &poses);
    let worst = strains
        .iter()
        .enumerate()
        .map(|(j, w)| {
            let p = energy.element(j).stress(w, scenario.activations.element(j));
            let ea = energy.element(j).elastic.shear_stretch.z;
            p.fixed_rows::<3>(0).amax() / ea
                + p.fixed_rows::<3>(3).amax() / (ea * energy.element(j).section.radius)
        })
        .fold(0.0, f64::max);
    // Observed 1.4e-13: the solver's 1e-13 plus the round trip through the written
    // decimals and the poses → strains map.
    assert!(worst < 1e-12, "scaled load left in the written poses: {worst:e}");
    // The scenario bends the arm out of the plane and twists it.
    assert!(summary.tip[2] < -0.05 && summary.tip[1] > 0.01, "{:?}", summary.tip);
    assert!(summary.max_residual < 1e-10);
}

#[test]
fn every_bad_3d_input_is_reported_at_once_with_file_field_value_and_allowed() {
    let text = "[arm]\ndimension = 3\npreset = \"cdc2021\"\nelements = 4\n[activations]\n\
                om_right = 0.5\nlm_top = 0.2\nlm1 = [0.1, 0.2]\nlm3 = 1.5\ntm = [0, 0, -0.1, 0]\n\
                [damping]\nrate = 3.0\n";
    let err = StaticsScenario::parse(text, Path::new("bad3d.toml")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("scenario bad3d.toml: 6 problem(s)"), "{msg}");
    let problem = |field: &str| {
        err.problems()
            .iter()
            .find(|p| p.field == field)
            .unwrap_or_else(|| panic!("{field} not reported: {msg}"))
            .clone()
    };
    let p = problem("activations.om_right");
    assert!(
        p.value == "0.5" && p.allowed.contains("\"cdc2021\"") && p.allowed.contains("lm4"),
        "{p}"
    );
    let p = problem("activations.lm_top");
    assert!(p.allowed.contains("dimension = 2") && p.allowed.contains("lm2"), "{p}");
    let p = problem("activations.lm1");
    assert!(p.value == "[0.1, 0.2]" && p.allowed.contains("exactly 4"), "{p}");
    let p = problem("activations.lm3");
    assert!(p.value == "1.5" && p.allowed.contains("[0, 1]"), "{p}");
    let p = problem("activations.tm[2]");
    assert!(p.value == "-0.1" && p.allowed.contains("[0, 1]"), "{p}");
    assert!(problem("damping").allowed.contains("kind = \"simulate\""));

    let err = StaticsScenario::parse(
        "[arm]\ndimension = 3\npreset = \"pyelastica\"\n",
        Path::new("p.toml"),
    )
    .unwrap_err();
    let p = &err.problems()[0];
    assert_eq!(p.field, "arm.preset");
    assert!(p.value == "\"pyelastica\"" && p.allowed.contains("\"coomm\", \"cdc2021\""), "{p}");

    let err = StaticsScenario::parse(
        "[arm]\ndimension = 3\n[task]\nkind = \"reach\"\n",
        Path::new("r.toml"),
    )
    .unwrap_err();
    assert_eq!(err.problems()[0].field, "task.kind");
}

#[test]
fn the_planar_reader_refuses_3d_keys_and_a_3d_arm() {
    let err = StaticsScenario::parse(
        "[arm]\npreset = \"coomm\"\n[activations]\nlm1 = 0.2\nom_left = 0.1\ntm = 0.3\n",
        Path::new("planar.toml"),
    )
    .unwrap_err();
    let msg = err.to_string();
    let fields: Vec<&str> = err.problems().iter().map(|p| p.field.as_str()).collect();
    assert_eq!(fields, ["arm.preset", "activations.lm1", "activations.om_left"], "{msg}");
    assert!(err.problems().iter().all(|p| p.allowed.contains("dimension = 3")), "{msg}");
    assert!(msg.contains("lm_top, lm_bottom, tm"), "{msg}");

    // A 3D file given to a planar command (reach, grasp, workspace) names the dimension.
    let err = Scenario::parse("[arm]\ndimension = 3\n", Path::new("reach3d.toml")).unwrap_err();
    assert_eq!(err.problems()[0].field, "arm.dimension");
    let err = Scenario::parse("[arm]\ndimension = 4\n", Path::new("d.toml")).unwrap_err();
    assert!(err.problems()[0].allowed.contains("from 2 to 3"), "{}", err);
    // dimension = 2 is the default, written or not.
    let explicit = StaticsScenario::parse("[arm]\ndimension = 2\n", Path::new("a.toml")).unwrap();
    assert!(
        matches!(explicit, StaticsScenario::Planar(s) if s.arm == Scenario::parse("", Path::new("b.toml")).unwrap().arm)
    );
}

#[test]
fn a_refused_3d_scenario_writes_nothing() {
    let dir = common::empty_dir("spatial_scenario-refused");
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[arm]\ndimension = 3\nradius_tip = 0.5\n").unwrap();
    let err = StaticsScenario::load(&file).unwrap_err().to_string();
    assert!(
        err.contains("bad.toml") && err.contains("arm.radius_tip") && err.contains("0.5"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

const VALID_3D: &str = "[arm]\ndimension = 3\npreset = \"coomm\"\nelements = 8\nlength = 0.2\n\
                        shear_coefficient = 0.9\n[task]\nkind = \"statics\"\n[activations]\n\
                        tm = 0.1\nlm1 = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]\nom_left = 0.3\n";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Any one-value mutation of a valid 3D scenario loads, or is refused with problems
    /// that each name a field and what is allowed; reading never panics.
    #[test]
    fn mutated_3d_scenarios_load_or_give_a_structured_error_never_a_panic(
        line in 0..VALID_3D.lines().count(),
        value in prop_oneof![
            Just("nan".to_string()), Just("-1".to_string()), Just("2".to_string()),
            Just("3".to_string()), Just("\"cdc2021\"".to_string()), Just("[0.5, 0.5]".to_string()),
            Just("1e308".to_string()), Just("{ a = 1 }".to_string()), (-2.0..2.0f64).prop_map(|x| x.to_string()),
        ],
    ) {
        let text: Vec<String> = VALID_3D
            .lines()
            .enumerate()
            .map(|(i, l)| match l.split_once('=') {
                Some((key, _)) if i == line => format!("{key}= {value}"),
                _ => l.to_string(),
            })
            .collect();
        match StaticsScenario::parse(&text.join("\n"), Path::new("fuzz3d.toml")) {
            Ok(StaticsScenario::Spatial(s)) => {
                prop_assert!(s.arm.validate().is_ok());
                prop_assert_eq!(s.activations.muscles(), s.preset.groups().len());
                prop_assert!(s.activations.as_slice().iter().all(|a| (0.0..=1.0).contains(a)));
                prop_assert!(s.preset == Preset::Coomm || s.preset == Preset::Cdc2021);
            }
            Ok(StaticsScenario::Planar(_)) => prop_assert!(!text.join("\n").contains("dimension = 3")),
            Err(e) => {
                prop_assert!(e.to_string().starts_with("scenario fuzz3d.toml"), "{}", e);
                prop_assert!(!e.problems().is_empty());
                for p in e.problems() {
                    prop_assert!(!p.field.is_empty() && !p.allowed.is_empty());
                }
            }
        }
    }
}
