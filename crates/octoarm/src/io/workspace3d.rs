//! The files of a 3D workspace map: `workspace.csv` (one row per target: index, row, col,
//! the target `x_m, y_m, z_m`, the static tip error, `J` and its parts, iterations,
//! converged, the dominant group and `effort_<group>_m` per group) and `summary.json`; and
//! the join of shards written separately.

use super::{write_json, write_with};
use crate::Error;
use crate::run::{
    Shard, SpatialPoint, SpatialWorkspaceSummary, spatial_workspace_map, summarise_spatial,
};
use crate::scenario::SpatialWorkspaceScenario;
use std::path::{Path, PathBuf};

const FIXED_COLUMNS: [&str; 13] = [
    "index",
    "row",
    "col",
    "x_m",
    "y_m",
    "z_m",
    "static_tip_error_m",
    "cost_total_m",
    "cost_activation_m",
    "cost_task_m",
    "iterations",
    "converged",
    "dominant_group",
];

fn header(groups: &[String]) -> Vec<String> {
    FIXED_COLUMNS
        .iter()
        .map(|c| c.to_string())
        .chain(groups.iter().map(|g| format!("effort_{g}_m")))
        .collect()
}

/// `workspace.csv` of `points` (groups `groups`).
pub fn spatial_workspace_csv(points: &[SpatialPoint], groups: &[String]) -> Result<Vec<u8>, Error> {
    let csv_error = |e: csv::Error| Error::Merge(format!("workspace.csv: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(groups)).map_err(csv_error)?;
    for p in points {
        let mut record = vec![
            p.index.to_string(),
            p.row.to_string(),
            p.col.to_string(),
            format!("{:.12e}", p.target_m[0]),
            format!("{:.12e}", p.target_m[1]),
            format!("{:.12e}", p.target_m[2]),
            format!("{:.12e}", p.static_tip_error_m),
            format!("{:.12e}", p.cost_total_m),
            format!("{:.12e}", p.cost_activation_m),
            format!("{:.12e}", p.cost_task_m),
            p.iterations.to_string(),
            p.converged.to_string(),
            p.dominant_group.clone(),
        ];
        record.extend(p.effort_m.iter().map(|e| format!("{e:.12e}")));
        w.write_record(record).map_err(csv_error)?;
    }
    w.into_inner().map_err(|e| Error::Merge(format!("workspace.csv: {e}")))
}

/// The points of the 3D `workspace.csv` at `path` (groups `groups`).
pub fn read_spatial_workspace_csv(
    path: &Path,
    groups: &[String],
) -> Result<Vec<SpatialPoint>, Error> {
    let bad = |what: String| Error::Merge(format!("{}: {what}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let found: Vec<String> =
        reader.headers().map_err(|e| bad(e.to_string()))?.iter().map(String::from).collect();
    if found != header(groups) {
        return Err(bad("not a 3D workspace.csv of these groups (unexpected header)".into()));
    }
    let mut points = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| bad(format!("line {}: {e}", k + 2)))?;
        let field = |i: usize| record.get(i).unwrap_or("");
        let number = |i: usize| -> Result<f64, Error> {
            field(i)
                .parse()
                .map_err(|_| bad(format!("line {}: column {} = {:?}", k + 2, i + 1, field(i))))
        };
        let integer = |i: usize| -> Result<usize, Error> {
            field(i)
                .parse()
                .map_err(|_| bad(format!("line {}: column {} = {:?}", k + 2, i + 1, field(i))))
        };
        points.push(SpatialPoint {
            index: integer(0)?,
            row: integer(1)?,
            col: integer(2)?,
            target_m: [number(3)?, number(4)?, number(5)?],
            static_tip_error_m: number(6)?,
            cost_total_m: number(7)?,
            cost_activation_m: number(8)?,
            cost_task_m: number(9)?,
            iterations: integer(10)?,
            converged: field(11)
                .parse()
                .map_err(|_| bad(format!("line {}: converged = {:?}", k + 2, field(11))))?,
            dominant_group: field(12).to_string(),
            effort_m: (0..groups.len()).map(|g| number(13 + g)).collect::<Result<_, _>>()?,
        });
    }
    Ok(points)
}

fn write_map(
    out: &Path,
    points: &[SpatialPoint],
    summary: &SpatialWorkspaceSummary,
) -> Result<Vec<PathBuf>, Error> {
    let csv = spatial_workspace_csv(points, &summary.groups)?;
    let mut files = vec![write_with(out, "workspace.csv", |f| std::io::Write::write_all(f, &csv))?];
    #[cfg(feature = "figures")]
    files.extend(map_figures(out, points, summary)?);
    files.push(write_json(out, "summary.json", summary)?);
    Ok(files)
}

/// The shell unrolled (azimuth across, polar angle down from the rest arm's axis): the
/// static tip error with the reach tolerance's contour, the effort, the dominant group.
#[cfg(feature = "figures")]
fn map_figures(
    out: &Path,
    points: &[SpatialPoint],
    summary: &SpatialWorkspaceSummary,
) -> Result<Vec<PathBuf>, Error> {
    use crate::figures::{Figure, MapFigure, reach_contour, save, spatial::GROUP_COLOURS};
    let shell = &summary.shell;
    let (rows, cols) = (shell.n_polar, shell.n_azimuth);
    let mut reach = vec![None; rows * cols];
    for p in points {
        reach[p.index] = Some(p.static_tip_error_m <= summary.reach_tolerance_m);
    }
    let corners = |r, c| shell.cell_degrees(r, c);
    let base = MapFigure {
        axis_labels: [
            "azimuth about +x, from +y toward +z (°)".into(),
            "polar angle from +x (°)".into(),
        ],
        cells: points.iter().map(|p| corners(p.row, p.col)).collect(),
        contour: reach_contour(rows, cols, &reach, corners, true),
        ..MapFigure::default()
    };
    let radius = shell.radius * 1e3;
    let mut files = Vec::new();
    let error = MapFigure {
        title: format!(
            "Static tip error, {radius:.0} mm shell; black: the {:.0} mm contour",
            summary.reach_tolerance_m * 1e3
        ),
        values: points.iter().map(|p| p.static_tip_error_m.max(1e-9).log10()).collect(),
        legend: "log10 tip error (m)".into(),
        ..base.clone()
    };
    files.extend(save(&Figure::Map(&error), out, "tip_error")?);
    let effort = MapFigure {
        title: format!("Effort ½∫Σα² ds of the optimal reach, {radius:.0} mm shell"),
        values: points.iter().map(|p| p.cost_activation_m).collect(),
        legend: "effort (m)".into(),
        ..base.clone()
    };
    files.extend(save(&Figure::Map(&effort), out, "effort")?);
    let dominant = MapFigure {
        title: format!("Group carrying most of the effort, {radius:.0} mm shell"),
        categories: points
            .iter()
            .map(|p| summary.groups.iter().position(|g| *g == p.dominant_group))
            .collect(),
        category_names: summary.groups.clone(),
        palette: summary
            .groups
            .iter()
            .enumerate()
            .map(|(g, _)| GROUP_COLOURS[g % GROUP_COLOURS.len()])
            .collect(),
        ..base
    };
    files.extend(save(&Figure::Map(&dominant), out, "dominant_group")?);
    Ok(files)
}

/// Maps the 3D workspace scenario `scenario` (its rows in `shard`) into `out`.
pub fn write_spatial_workspace(
    scenario: &SpatialWorkspaceScenario,
    out: &Path,
    shard: Shard,
) -> Result<(SpatialWorkspaceSummary, Vec<PathBuf>), Error> {
    let map = spatial_workspace_map(scenario, shard)?;
    let files = write_map(out, &map.points, &map.summary)?;
    Ok((map.summary, files))
}

/// Whether the shard folder `dir` holds a 3D map (its `summary.json` says dimension 3).
pub fn is_spatial_workspace(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["dimension"] == 3)
}

/// Joins the 3D shards in `dirs` into `out`, checking that together they cover the shell
/// once with the same shell and parameters.
pub fn merge_spatial_workspace(
    dirs: &[PathBuf],
    out: &Path,
) -> Result<(SpatialWorkspaceSummary, Vec<PathBuf>), Error> {
    let mut points = Vec::new();
    let mut first: Option<SpatialWorkspaceSummary> = None;
    let mut seconds = 0.0;
    for dir in dirs {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| Error::Output { path: path.clone(), source })?;
        let s: SpatialWorkspaceSummary = serde_json::from_str(&text)
            .map_err(|e| Error::Merge(format!("{}: {e}", path.display())))?;
        if let Some(f) = &first
            && (f.shell != s.shell || f.parameters != s.parameters || f.groups != s.groups)
        {
            return Err(Error::Merge(format!(
                "{}: a different shell or parameters than {}",
                dir.display(),
                dirs[0].display()
            )));
        }
        seconds += s.seconds;
        points.extend(read_spatial_workspace_csv(&dir.join("workspace.csv"), &s.groups)?);
        first.get_or_insert(s);
    }
    let Some(first) = first else {
        return Err(Error::Merge("no shard folders given".into()));
    };
    points.sort_by_key(|p| p.index);
    if points.windows(2).any(|w| w[0].index == w[1].index) {
        return Err(Error::Merge("a target appears in more than one shard".into()));
    }
    let cells = first.shell.n_polar * first.shell.n_azimuth;
    if points.len() != cells {
        return Err(Error::Merge(format!(
            "the shards cover {} of the shell's {cells} cells",
            points.len()
        )));
    }
    let summary = summarise_spatial(
        &first.shell,
        &points,
        first.reach_tolerance_m,
        Shard { index: 0, count: 1 },
        seconds,
        first.groups.clone(),
        first.parameters.clone(),
    );
    let files = write_map(out, &points, &summary)?;
    Ok((summary, files))
}
