//! The 3D workspace map on a sphere shell: cells tile the shell, shards join into the
//! whole map, a quarter turn of the shell about the arm's axis leaves every cost unchanged
//! (the `coomm` arm's muscles repeat every quarter turn), and bad input is refused.

mod common;

use octoarm::run::Shard;
use octoarm::scenario::SpatialWorkspaceScenario;
use std::path::Path;

fn parse(text: &str) -> Result<SpatialWorkspaceScenario, String> {
    SpatialWorkspaceScenario::parse_if_spatial(text, Path::new("ws3d.toml"))
        .map(|s| s.expect("dimension 3, kind workspace"))
        .map_err(|e| e.to_string())
}

const SMALL: &str = "[arm]\ndimension = 3\nelements = 12\n[task]\nkind = \"workspace\"\nradius = 0.1\nn_polar = 4\nn_azimuth = 8\n";

#[test]
fn the_shell_map_covers_the_sphere_joins_from_shards_and_is_unchanged_by_a_quarter_turn() {
    let scenario = parse(SMALL).unwrap();
    let whole_dir = common::fresh_dir("ws3d-whole");
    let (whole, files) =
        octoarm::io::write_spatial_workspace(&scenario, &whole_dir, Shard { index: 0, count: 1 })
            .unwrap();
    assert_eq!(whole.targets, 32);
    for name in ["tip_error", "effort", "dominant_group"] {
        for ext in ["png", "svg"] {
            let file = format!("{name}.{ext}");
            assert!(files.iter().any(|f| f.ends_with(&file)), "{file} not in {files:?}");
        }
    }
    let legend = std::fs::read_to_string(whole_dir.join("dominant_group.svg")).unwrap();
    assert!(whole.groups.iter().all(|g| legend.contains(g.as_str())), "a group not in the legend");
    let sphere = 4.0 * std::f64::consts::PI * 0.1f64.powi(2);
    assert!((whole.area_m2 - sphere).abs() < 1e-12 * sphere, "{} m²", whole.area_m2);
    let points =
        octoarm::io::read_spatial_workspace_csv(&whole_dir.join("workspace.csv"), &whole.groups)
            .unwrap();
    let reachable = points.iter().filter(|p| p.static_tip_error_m <= 1e-3).count();
    assert_eq!(whole.reachable, reachable);
    for p in &points {
        let r = p.target_m.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((r - 0.1).abs() < 1e-12, "target {:?} off the shell", p.target_m);
    }
    // A quarter turn about +x is two sectors of eight: same J, same tip error.
    for p in &points {
        let q = &points[p.row * 8 + (p.col + 2) % 8];
        let rel = (p.cost_total_m - q.cost_total_m).abs() / p.cost_total_m;
        assert!(
            rel < 1e-9,
            "cells {} and {}: J {} vs {}",
            p.index,
            q.index,
            p.cost_total_m,
            q.cost_total_m
        );
        assert!((p.static_tip_error_m - q.static_tip_error_m).abs() < 1e-9);
    }
    // Two shards, merged, are the whole map.
    let dirs: Vec<_> = (0..2)
        .map(|i| {
            let dir = common::fresh_dir(&format!("ws3d-shard{i}"));
            octoarm::io::write_spatial_workspace(&scenario, &dir, Shard { index: i, count: 2 })
                .unwrap();
            dir
        })
        .collect();
    assert!(octoarm::io::is_spatial_workspace(&dirs[0]));
    let merged_dir = common::fresh_dir("ws3d-merged");
    let (merged, _) = octoarm::io::merge_spatial_workspace(&dirs, &merged_dir).unwrap();
    assert_eq!(
        (merged.targets, merged.reachable, merged.converged),
        (whole.targets, whole.reachable, whole.converged)
    );
    assert_eq!(
        std::fs::read(merged_dir.join("workspace.csv")).unwrap(),
        std::fs::read(whole_dir.join("workspace.csv")).unwrap()
    );
    // One shard alone does not cover the shell.
    let err = octoarm::io::merge_spatial_workspace(&dirs[..1], &common::fresh_dir("ws3d-half"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("16 of the shell's 32 cells"), "{err}");
}

#[test]
fn the_shipped_3d_workspace_scenario_reads_and_bad_input_is_refused() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/workspace-3d.toml");
    let s = SpatialWorkspaceScenario::load_if_spatial(&path).unwrap().unwrap();
    assert_eq!((s.shell.n_polar, s.shell.n_azimuth, s.shell.radius), (12, 24, 0.12));
    let base = "[arm]\ndimension = 3\n[task]\nkind = \"workspace\"\n";
    for (extra, field, allowed) in [
        ("radius = 0.005", "task.radius", "above the base radius"),
        ("n_polar = 0", "task.n_polar", ""),
        ("grid = \"box\"", "task.grid", "sphere-shell"),
        ("[optimizer]\nmethod = \"forward-backward\"", "optimizer.method", "projected-newton"),
        ("[activations]\ntm = 0.1", "activations", "not in a 3D workspace map"),
    ] {
        let err = parse(&format!("{base}{extra}\n")).unwrap_err();
        for part in ["ws3d.toml", field, allowed] {
            assert!(err.contains(part), "{extra:?}: `{part}` missing from: {err}");
        }
    }
    let planar = "[task]\nkind = \"workspace\"\n";
    assert!(
        SpatialWorkspaceScenario::parse_if_spatial(planar, Path::new("p.toml")).unwrap().is_none()
    );
}
