//! Helpers shared by the octoarm integration tests (each test binary uses some of them).
#![allow(dead_code)]

use std::path::PathBuf;

/// A path under the system temp folder, unique to this test process and `name`, that
/// does not exist yet (so tests can check what a run creates).
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("octoarm-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// [`fresh_dir`], created empty.
pub fn empty_dir(name: &str) -> PathBuf {
    let dir = fresh_dir(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `scenario` as `kind` with default options and writes its files into `out`, as
/// `cargo xtask reach` / `grasp` do.
pub fn run_and_write(
    kind: &'static str,
    scenario: &octoarm::Scenario,
    out: &std::path::Path,
) -> Result<(octoarm::run::TaskReport, Vec<PathBuf>), octoarm::Error> {
    let options = octoarm::run::RunOptions::default();
    let mut report = octoarm::run::task(kind, scenario, &options, &mut octoarm::run::Silent)?;
    let files = octoarm::io::write_task(out, &mut report)?;
    Ok((report, files))
}
