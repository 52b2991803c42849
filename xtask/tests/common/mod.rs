//! Helpers shared by the xtask integration tests (each test binary uses some of them).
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
