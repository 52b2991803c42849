//! `run_scenario`: a TOML scenario run as `cargo xtask` runs it (`octoarm::run`), its
//! `summary.json` returned, and with `out` every file the command line writes there.

use octoarm::run::{RunOptions, Shard, Silent};
use octoarm::{Error, Scenario, io, run};
use pyo3::exceptions::{PyFloatingPointError, PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// Where a scenario comes from: a file, or TOML text (named `<string>` in messages).
fn load(source: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let text: Option<String> = source.extract().ok();
    let path: PathBuf = match text {
        Some(t) if !Path::new(&t).is_file() => {
            if !(t.contains('\n') || t.contains('=') || t.contains('[') || t.trim().is_empty()) {
                return Err(PyValueError::new_err(format!(
                    "argument `path_or_toml` = {t:?}: allowed a scenario file that exists, or TOML text"
                )));
            }
            return Scenario::parse(&t, Path::new("<string>")).map_err(|e| error(e.into()));
        }
        Some(t) => PathBuf::from(t),
        None => source.extract().map_err(|_| {
            crate::args::type_error(
                "path_or_toml",
                source,
                "a path (str or os.PathLike) or TOML text",
            )
        })?,
    };
    Scenario::load(&path).map_err(|e| error(e.into()))
}

fn error(e: Error) -> PyErr {
    match e {
        Error::Output { .. } => PyOSError::new_err(e.to_string()),
        Error::SimulationFailed { .. } => PyFloatingPointError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Runs the scenario `path_or_toml` (a file or TOML text) as `cargo xtask <kind>`
/// (`statics`, `reach`, `grasp`, `workspace` or `track`, from `[task] kind`; `statics_only` as
/// `--statics-only`), writes its files into `out` when given, and returns `summary.json`
/// as JSON text.
#[pyfunction]
#[pyo3(signature = (path_or_toml, out=None, statics_only=false))]
pub fn run_scenario(
    py: Python<'_>,
    path_or_toml: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
    statics_only: bool,
) -> PyResult<String> {
    let scenario = load(path_or_toml)?;
    py.detach(|| -> Result<String, Error> {
        match scenario.task.kind() {
            "statics" => {
                let summary = run::statics(&scenario)?;
                if let Some(out) = &out {
                    io::write_json(out, "summary.json", &summary)?;
                }
                Ok(json(&summary))
            }
            "workspace" => {
                let map = run::workspace_map(&scenario, Shard { index: 0, count: 1 })?;
                if let Some(out) = &out {
                    io::write_workspace(out, &map, &scenario.arm)?;
                }
                Ok(json(&map.summary))
            }
            "track" => {
                let mut report = run::track(&scenario, &RunOptions::default(), &mut Silent)?;
                if let Some(out) = &out {
                    io::write_track(out, &mut report)?;
                }
                Ok(json(&report.summary))
            }
            kind => {
                let options = RunOptions { statics_only, ..RunOptions::default() };
                let mut report = run::task(kind, &scenario, &options, &mut Silent)?;
                if let Some(out) = &out {
                    io::write_task(out, &mut report)?;
                }
                match report.failure {
                    Some(source) => Err(Error::SimulationFailed {
                        out: out.unwrap_or_else(|| PathBuf::from("(no output folder)")),
                        source,
                    }),
                    None => Ok(json(&report.summary)),
                }
            }
        }
    })
    .map_err(error)
}

/// `value` as the pretty JSON of `summary.json`.
fn json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("summaries serialise: no maps with non-string keys")
}
