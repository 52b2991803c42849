//! The command line as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

const VALID: &str = include_str!("../../crates/octoarm/tests/fixtures/every-key.toml");

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("octoarm-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn summary_without_timing(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    for sol in v["solutions"].as_array_mut().unwrap() {
        sol["optimizer"].as_object_mut().unwrap().remove("seconds");
    }
    if let Some(sim) = v.get_mut("simulation").and_then(|s| s.as_object_mut()) {
        sim.remove("seconds");
    }
    v
}

#[test]
fn the_same_scenario_gives_bit_identical_numbers_for_any_thread_count() {
    let dir = fresh_dir("determinism");
    let file = dir.join("short.toml");
    std::fs::write(&file, VALID).unwrap();
    let run = |threads: &str, name: &str| {
        let out = dir.join(name);
        let status = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["reach", "--quiet", "--scenario"])
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success());
        summary_without_timing(&out.join("summary.json"))
    };
    let one = run("1", "one");
    let two = run("2", "two");
    let again = run("2", "again");
    assert_eq!(one, two, "results depend on the thread count");
    assert_eq!(two, again, "two runs differ");
    let traj = |n: &str| std::fs::read(dir.join(n).join("trajectory.csv")).unwrap();
    assert_eq!(traj("one"), traj("two"));
}

#[test]
fn every_command_accepts_quiet_and_then_prints_nothing_on_success() {
    let dir = fresh_dir("quiet");
    let statics = dir.join("statics.toml");
    std::fs::write(&statics, "[arm]\nelements = 10\n[activations]\nlm_top = 0.2\n").unwrap();
    let map = dir.join("map.toml");
    std::fs::write(&map, "[arm]\nelements = 10\n[task]\nkind = \"workspace\"\nnx = 2\nny = 2\n")
        .unwrap();
    let track = dir.join("track.toml");
    std::fs::write(
        &track,
        "[arm]\nelements = 10\n[task]\nkind = \"track\"\nperiod = 0.2\n[simulation]\ndt = 1e-4\nfinal_time = 0.3\n",
    )
    .unwrap();
    for (command, scenario) in [("statics", &statics), ("workspace", &map), ("track", &track)] {
        let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args([command, "--quiet", "--scenario"])
            .arg(scenario)
            .arg("--out")
            .arg(dir.join(command))
            .output()
            .unwrap();
        assert!(out.status.success(), "{command}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(out.stdout.is_empty(), "{command} --quiet printed {:?}", out.stdout);
        assert!(dir.join(command).join("summary.json").exists());
    }
    let merged = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["workspace-merge", "--quiet", "--out"])
        .arg(dir.join("merged"))
        .arg(dir.join("workspace"))
        .output()
        .unwrap();
    assert!(merged.status.success() && merged.stdout.is_empty());
}

/// Ctrl-C: the run stops, writes a complete summary saying so, and exits 130 (as a shell
/// reports SIGINT) so that scripts and job arrays see it.
#[test]
fn an_interrupted_run_exits_130_with_an_honest_summary() {
    let dir = fresh_dir("interrupt");
    let file = dir.join("long.toml");
    std::fs::write(
        &file,
        "[arm]\nelements = 20\n[task]\nkind = \"reach\"\ntargets = [[0.12, 0.14]]\n[simulation]\ndt = 1e-4\nfinal_time = 3000.0\nrecord_fps = 1.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reach", "--quiet", "--scenario"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    // Long enough for the handler to be installed and the simulation to start (it would
    // take minutes to finish).
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let said = summary["status"].as_str().unwrap();
    assert!(said.starts_with("interrupted while simulating"), "{said}");
    assert!(summary["simulation"]["time_reached"].as_f64().unwrap() < 3000.0);
}

#[test]
fn a_negative_or_non_finite_recording_limit_is_refused_naming_the_option() {
    for bad in ["-1", "NaN", "inf", "lots"] {
        let dir = fresh_dir(&format!("bad-gib-{bad}"));
        let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["reach", "--max-recording-gib", bad, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--max-recording-gib") && err.contains("allowed"), "{bad}: {err}");
        assert!(!dir.join("summary.json").exists(), "{bad}: wrote a summary");
    }
}
