//! Output files are written to a temporary name in the output folder and renamed when
//! complete, so a failed or interrupted run never leaves a half-written file.

use crate::PipelineError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Creates `dir` (and parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), PipelineError> {
    std::fs::create_dir_all(dir)
        .map_err(|source| PipelineError::Output { path: dir.to_path_buf(), source })
}

/// Writes `bytes` to `dir/name` atomically (temporary file, then rename).
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, PipelineError> {
    ensure_dir(dir)?;
    let path = dir.join(name);
    let tmp = dir.join(format!(".{name}.partial"));
    let err = |source| PipelineError::Output { path: path.clone(), source };
    let mut f = std::fs::File::create(&tmp).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    drop(f);
    std::fs::rename(&tmp, &path).map_err(err)?;
    Ok(path)
}

/// Writes `value` as pretty JSON to `dir/name` atomically.
pub fn write_json<T: serde::Serialize>(
    dir: &Path,
    name: &str,
    value: &T,
) -> Result<PathBuf, PipelineError> {
    let text = serde_json::to_string_pretty(value)
        .expect("summaries serialise: no maps with non-string keys");
    write_atomic(dir, name, text.as_bytes())
}
