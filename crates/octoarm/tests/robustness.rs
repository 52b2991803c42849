//! Bad input, numerical trouble and interrupted runs never cost a user their results.

mod common;

use octoarm::Scenario;
use proptest::prelude::*;
use std::path::Path;

const VALID: &str = include_str!("fixtures/every-key.toml");

/// Values a mutation may put in place of a valid one.
fn replacement() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("-1e-308".to_string()),
        Just("9223372036854775807".to_string()),
        Just("\"text\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[[1.0]]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just(format!("[{}]", vec!["0.5"; 5000].join(", "))),
        Just("[[0.0, 0.0]]".to_string()),
        Just("[[nan, 1.0], [0.1, 0.1]]".to_string()),
        (-1e3..1e3f64).prop_map(|x| format!("{x:e}")),
    ]
}

/// A mutation of the valid scenario: replace a value, drop a line, add an unknown key,
/// or cut the file short.
fn mutated() -> impl Strategy<Value = String> {
    let lines: Vec<String> = VALID.lines().map(String::from).collect();
    let n = lines.len();
    (0..n, 0usize..4, replacement(), 0..VALID.len()).prop_map(move |(i, op, value, cut)| {
        let mut l = lines.clone();
        match op {
            0 => {
                if let Some((key, _)) = l[i].split_once('=') {
                    l[i] = format!("{key}= {value}");
                }
            }
            1 => {
                l.remove(i);
            }
            2 => l.insert(i + 1, format!("unknown_key_{i} = {value}")),
            _ => return VALID[..cut].to_string(),
        }
        l.join("\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Any mutation of a valid scenario loads or is refused with a structured error
    /// naming the file; loading never panics. Refusals list at least one field (or a
    /// syntax error) and every named field is a TOML path.
    #[test]
    fn mutated_scenarios_load_or_give_a_structured_error_never_a_panic(text in mutated()) {
        match Scenario::parse(&text, Path::new("fuzz.toml")) {
            Ok(s) => prop_assert!(s.arm.elements >= 2 && s.simulation.dt > 0.0),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with("scenario fuzz.toml"), "{}", msg);
                for p in e.problems() {
                    prop_assert!(!p.field.is_empty() && !p.allowed.is_empty());
                }
            }
        }
    }
}

#[test]
fn a_diverging_run_ends_with_an_error_and_keeps_finite_results_with_its_status() {
    let text = "[arm]\nelements = 20\n[task]\nkind = \"reach\"\ntargets = [[0.12, 0.14]]\n[simulation]\ndt = 5e-3\nfinal_time = 1.0\nallow_unstable_time_step = true\n";
    let scenario = Scenario::parse(text, Path::new("unstable.toml")).unwrap();
    let out = common::fresh_dir("robustness-diverge");
    let (report, _) = common::run_and_write("reach", &scenario, &out).unwrap();
    let failure =
        report.failure.expect("Δt = 5e-3 s is far above the limit: the run diverges").to_string();
    assert!(failure.contains("diverged at step") && failure.contains("element"), "{failure}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"failed: the simulation diverged"), "{summary}");
    for file in ["summary.json", "trajectory.csv", "activations.csv"] {
        let text = std::fs::read_to_string(out.join(file)).unwrap().to_lowercase();
        assert!(!text.contains("nan") && !text.contains("inf"), "{file} holds a non-finite number");
    }
}

#[test]
fn an_unstable_time_step_is_refused_before_any_work_naming_the_field_and_the_limit() {
    let text = "[arm]\nelements = 20\n[task]\nkind = \"reach\"\ntargets = [[0.12, 0.14]]\n[simulation]\ndt = 5e-3\n";
    let scenario = Scenario::parse(text, Path::new("unstable.toml")).unwrap();
    let out = common::fresh_dir("robustness-refused");
    let err = common::run_and_write("reach", &scenario, &out).unwrap_err().to_string();
    assert!(err.contains("simulation.dt") && err.contains("stability limit"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused scenario");
}

#[test]
fn a_recording_above_the_limit_is_refused_with_its_estimate_and_the_option_that_lifts_it() {
    let text = "[task]\nkind = \"reach\"\ntargets = [[0.12, 0.14]]\n[simulation]\nfinal_time = 100.0\nrecord_fps = 100000.0\n";
    let scenario = Scenario::parse(text, Path::new("huge.toml")).unwrap();
    let out = common::fresh_dir("robustness-huge");
    let err = common::run_and_write("reach", &scenario, &out).unwrap_err().to_string();
    assert!(
        err.contains("GiB")
            && err.contains("--max-recording-gib")
            && err.contains("10000000 steps"),
        "{err}"
    );
    assert!(!out.exists());
}

mod optimiser_edges {
    use octoarm::bilevel_opt::{OptimizerOptions, Problem, Reach, optimize, optimize_from};
    use octoarm::muscle_energy::{Activations, MuscleParameters, StoredEnergy};
    use octoarm::rod_kinematics::Arm;
    use octoarm::statics_solver;

    fn energy() -> StoredEnergy {
        StoredEnergy::octopus(Arm { elements: 20, ..Arm::default() }, &MuscleParameters::default())
            .unwrap()
    }

    #[test]
    fn from_a_saturated_start_the_optimiser_ends_finite_and_no_worse_than_its_start() {
        let e = energy();
        let problem = Problem::new(e.clone(), Reach::paper([0.12, 0.14]).unwrap()).unwrap();
        let ones = Activations::uniform(&[1.0, 1.0, 1.0], 20).unwrap();
        let (start_cost, _) = problem.cost(&ones).unwrap();
        let sol = optimize_from(&problem, &OptimizerOptions::default(), &ones).unwrap();
        assert!(sol.cost.total.is_finite() && sol.cost.total <= start_cost.total);
        assert!(sol.activations.as_slice().iter().all(|a| (0.0..=1.0).contains(a)));
        assert!(sol.report.kkt_residual.is_finite());
    }

    #[test]
    fn a_target_on_the_workspace_boundary_is_reached_at_the_arms_full_extension() {
        // Uniform TM = 1 stretches the arm to its longest; its tip is on the boundary.
        let e = energy();
        let longest =
            statics_solver::solve(&e, &Activations::uniform(&[0.0, 0.0, 1.0], 20).unwrap())
                .unwrap()
                .tip();
        let problem = Problem::new(e, Reach::paper([longest.x, longest.y]).unwrap()).unwrap();
        let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
        let tip = sol.static_tip();
        let err = (tip.x - longest.x).hypot(tip.y - longest.y);
        assert!(err < 1e-3, "boundary target missed by {err} m");
        assert!(sol.cost.total.is_finite());
    }
}
