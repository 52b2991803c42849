//! The workspace map: sharding and merging give exactly the unsharded map.

mod common;

use bilevel_opt::{Problem, Reach, optimize};
use muscle_energy::{LM_BOTTOM, LM_TOP, StoredEnergy};
use octoarm::io::{merge_workspace as merge, workspace_file as run_file};
use octoarm::run::Shard;
use octoarm::scenario::{Scenario, Task};
use std::path::{Path, PathBuf};

const SMALL: &str = "[arm]\nelements = 16\n[task]\nkind = \"workspace\"\nnx = 5\nny = 4\n";

#[test]
fn sharded_maps_merge_into_exactly_the_unsharded_map() {
    let dir = common::empty_dir("workspace-shards");
    let file = dir.join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let (whole, _) = run_file(&file, &dir.join("whole"), Shard { index: 0, count: 1 }).unwrap();
    assert_eq!(whole.targets, 20);
    assert!(
        whole.reachable > 0 && whole.reachable < 20,
        "some targets of [-0.2, 0.2]² are out of reach"
    );
    let shard_dirs: Vec<PathBuf> = (0..3)
        .map(|i| {
            let d = dir.join(format!("shard{i}"));
            run_file(&file, &d, Shard { index: i, count: 3 }).unwrap();
            d
        })
        .collect();
    let (merged, files) = merge(&shard_dirs, &dir.join("merged")).unwrap();
    assert!(files.iter().any(|f| f.ends_with("tip_error.png")));
    let csv = |d: &str| std::fs::read_to_string(dir.join(d).join("workspace.csv")).unwrap();
    assert_eq!(csv("whole"), csv("merged"), "the merged map differs from the unsharded one");
    assert_eq!((merged.targets, merged.reachable), (whole.targets, whole.reachable));
    assert!((merged.reachable_area_m2 - whole.reachable_area_m2).abs() == 0.0);

    // An incomplete set of shards is refused, naming the coverage.
    let err = merge(&shard_dirs[..2], &dir.join("partial")).unwrap_err().to_string();
    assert!(err.contains("cover"), "{err}");
}

/// Behind the arm on its axis, α = 0 leads the optimiser onto the mirror-symmetric saddle
/// (LM_t = LM_b, the tip 0.26 m short: the gradient is mirror symmetric there, so every
/// iterate is); the retry from the one-muscle starts reaches the target bending with one
/// longitudinal muscle only. (3.3 mm off the axis the continuation from μ_tip × 1e-5 now
/// leaves the saddle by itself.)
#[test]
fn a_target_on_the_axis_behind_the_arm_is_reached_past_the_mirror_saddle() {
    let dir = common::empty_dir("workspace-saddle");
    let file = dir.join("strip.toml");
    let cell = "[task]\nkind = \"workspace\"\nx_range = [-0.1133, -0.1067]\ny_range = [-0.00335, 0.00335]\nnx = 1\nny = 1\n";
    std::fs::write(&file, cell).unwrap();
    // The precondition: from α = 0 alone the optimiser stops on the saddle, mirror
    // symmetric and far from the target (else this test would test nothing).
    let scenario = Scenario::parse(cell, Path::new("strip.toml")).unwrap();
    let Task::Workspace { mu_tip, reach_tolerance, .. } = scenario.task else { unreachable!() };
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles).unwrap();
    let target = [-0.11, 0.0];
    let problem = Problem::new(energy, Reach::new(target, mu_tip).unwrap()).unwrap();
    let saddle = optimize(&problem, &scenario.optimizer).unwrap();
    let (top, bottom) = (saddle.activations.profile(LM_TOP), saddle.activations.profile(LM_BOTTOM));
    let asymmetry = top.iter().zip(&bottom).map(|(t, b)| (t - b).abs()).fold(0.0, f64::max);
    let tip = saddle.static_tip();
    let miss = (tip.x - target[0]).hypot(tip.y - target[1]);
    println!(
        "observed: from α = 0, |LM_t − LM_b| ≤ {asymmetry:.1e}, tip {miss:.3} m from the target"
    );
    assert!(asymmetry <= 1e-6 && miss > reach_tolerance, "α = 0 no longer lands on the saddle");
    let (summary, _) = run_file(&file, &dir.join("out"), Shard { index: 0, count: 1 }).unwrap();
    assert_eq!((summary.targets, summary.reachable), (1, 1));
    let csv = std::fs::read_to_string(dir.join("out").join("workspace.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let (top, bottom): (f64, f64) = (row[12].parse().unwrap(), row[13].parse().unwrap());
    assert!((top > 0.0) != (bottom > 0.0), "the bend is not one-sided: {csv}");
}
