//! Result files: `summary.json`, CSV, NumPy `.npz` (`shapes.npz`: [`write_shapes`]),
//! `viewer.html` ([`viewer`]) and (with the `figures` feature) SVG and PNG figures and
//! `motion.gif`. Each file is written to a temporary file of a unique name in the
//! output folder and renamed over its final name when complete, so a failed or
//! interrupted run never leaves a half-written file, and two runs into one folder never
//! write into each other's files (the temporary file is removed on error).

mod grasp3d;
mod npz;
mod reach3d;
mod shapes;
mod simulate3d;
mod statics3d;
mod task;
mod track;
pub mod viewer;
mod workspace;
mod workspace3d;

pub use grasp3d::write_grasp3d;
pub use npz::{NpyArray, npy_bytes, write_npz};
pub use reach3d::write_reach3d;
pub use shapes::write_shapes;
pub use simulate3d::{write_simulate3d, write_simulation3d_files, write_spatial_shapes};
pub use statics3d::write_statics3d;
pub use task::write_task;
pub use track::write_track;
pub use viewer::write_viewer;
pub use workspace::{
    merge_workspace, read_workspace_csv, workspace_csv, workspace_file, write_workspace,
};
pub use workspace3d::{
    is_spatial_workspace, merge_spatial_workspace, read_spatial_workspace_csv,
    spatial_workspace_csv, write_spatial_workspace,
};

use crate::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Creates `dir` (and parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })
}

/// Writes `dir/name` atomically: `write` fills a fresh temporary file in `dir`, which
/// is then renamed to `name`.
pub fn write_with(
    dir: &Path,
    name: &str,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<PathBuf, Error> {
    ensure_dir(dir)?;
    let path = dir.join(name);
    let err = |source| Error::Output { path: path.clone(), source };
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".partial")
        .tempfile_in(dir)
        .map_err(err)?;
    write(tmp.as_file_mut()).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(&path).map_err(|e| err(e.error))?;
    Ok(path)
}

/// Writes `bytes` to `dir/name` atomically.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, Error> {
    write_with(dir, name, |f| f.write_all(bytes))
}

/// Writes `value` as pretty JSON to `dir/name` atomically.
pub fn write_json<T: serde::Serialize>(
    dir: &Path,
    name: &str,
    value: &T,
) -> Result<PathBuf, Error> {
    let text = serde_json::to_string_pretty(value)
        .expect("summaries serialise: no maps with non-string keys");
    write_atomic(dir, name, text.as_bytes())
}

/// Solves the statics scenario in `scenario_path` and writes `out_dir/summary.json`.
pub fn statics_file(
    scenario_path: &Path,
    out_dir: &Path,
) -> Result<(crate::run::StaticsSummary, PathBuf), Error> {
    write_statics(&crate::Scenario::load(scenario_path)?, out_dir)
}

/// Solves the planar statics scenario `scenario` and writes `out_dir/summary.json`.
pub fn write_statics(
    scenario: &crate::Scenario,
    out_dir: &Path,
) -> Result<(crate::run::StaticsSummary, PathBuf), Error> {
    let summary = crate::run::statics(scenario)?;
    let path = write_json(out_dir, "summary.json", &summary)?;
    Ok((summary, path))
}
