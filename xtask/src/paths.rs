//! Default locations, relative to the workspace root (not the current directory).

use std::path::PathBuf;

/// The workspace root (the folder holding `scenarios/` and `out/`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().map(PathBuf::from).unwrap_or_default()
}

/// `scenarios/NAME.toml` in the workspace.
pub fn default_scenario(name: &str) -> PathBuf {
    workspace_root().join("scenarios").join(format!("{name}.toml"))
}

/// `out/NAME` in the workspace.
pub fn default_out(name: &str) -> PathBuf {
    workspace_root().join("out").join(name)
}
