//! The files of a workspace map: `workspace.csv`, the three map figures and
//! `summary.json`; and the join of shards written separately.

use super::{write_json, write_with};
use crate::Error;
#[cfg(feature = "figures")]
use crate::figures::{Figure, MapFigure};
use crate::run::{
    Point, Shard, WorkspaceMap, WorkspaceSummary, cell, grid_from_json, rows_cols, summarise,
};
use crate::scenario::Grid;
#[cfg(feature = "figures")]
use muscle_energy::MUSCLE_NAMES;
use std::path::{Path, PathBuf};

const CSV_HEADER: &str = "index,row,col,x_m,y_m,static_tip_error_m,cost_total_m,cost_activation_m,cost_task_m,iterations,converged,dominant_muscle,effort_lm_top_m,effort_lm_bottom_m,effort_tm_m";

/// `workspace.csv` of `points`.
pub fn workspace_csv(points: &[Point]) -> Result<Vec<u8>, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_error = |e: csv::Error| Error::Merge(format!("workspace.csv: {e}"));
    w.write_record(CSV_HEADER.split(',')).map_err(csv_error)?;
    for p in points {
        w.write_record([
            p.index.to_string(),
            p.row.to_string(),
            p.col.to_string(),
            format!("{:.9}", p.x_m),
            format!("{:.9}", p.y_m),
            format!("{:.12e}", p.static_tip_error_m),
            format!("{:.12e}", p.cost_total_m),
            format!("{:.12e}", p.cost_activation_m),
            format!("{:.12e}", p.cost_task_m),
            p.iterations.to_string(),
            p.converged.to_string(),
            p.dominant_muscle.clone(),
            format!("{:.12e}", p.effort_lm_top_m),
            format!("{:.12e}", p.effort_lm_bottom_m),
            format!("{:.12e}", p.effort_tm_m),
        ])
        .map_err(csv_error)?;
    }
    w.into_inner().map_err(|e| Error::Merge(format!("workspace.csv: {e}")))
}

/// The points of the `workspace.csv` at `path`.
pub fn read_workspace_csv(path: &Path) -> Result<Vec<Point>, Error> {
    let bad = |what: String| Error::Merge(format!("{}: {what}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header = reader.headers().map_err(|e| bad(e.to_string()))?;
    if header.iter().collect::<Vec<_>>().join(",") != CSV_HEADER {
        return Err(bad("not a workspace.csv (unexpected header)".into()));
    }
    reader
        .deserialize()
        .enumerate()
        .map(|(k, row)| row.map_err(|e| bad(format!("line {}: {e}", k + 2))))
        .collect()
}

/// Writes the files of `map` into `out`: the files written, `summary.json` last.
pub fn write_workspace(
    out: &Path,
    map: &WorkspaceMap,
    arm: &rod_kinematics::Arm,
) -> Result<Vec<PathBuf>, Error> {
    write_all(out, &map.grid, &map.points, &map.summary, arm)
}

fn write_all(
    out: &Path,
    grid: &Grid,
    points: &[Point],
    summary: &WorkspaceSummary,
    arm: &rod_kinematics::Arm,
) -> Result<Vec<PathBuf>, Error> {
    let csv = workspace_csv(points)?;
    let mut files = vec![write_with(out, "workspace.csv", |f| std::io::Write::write_all(f, &csv))?];
    #[cfg(feature = "figures")]
    files.extend(map_figures(out, grid, points, summary.reach_tolerance_m, arm)?);
    #[cfg(not(feature = "figures"))]
    let _ = (grid, arm);
    files.push(write_json(out, "summary.json", summary)?);
    Ok(files)
}

#[cfg(feature = "figures")]
fn map_figures(
    out: &Path,
    grid: &Grid,
    points: &[Point],
    tolerance: f64,
    arm: &rod_kinematics::Arm,
) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    let cells: Vec<[[f64; 2]; 4]> = points.iter().map(|p| cell(grid, p.row, p.col)).collect();
    let (rows, cols) = rows_cols(grid);
    let mut reach = vec![None; rows * cols];
    for p in points {
        reach[p.index] = Some(p.static_tip_error_m <= tolerance);
    }
    let contour = crate::figures::reach_contour(rows, cols, &reach, |r, c| cell(grid, r, c), false);
    let base = MapFigure {
        axis_labels: ["target x (m)".into(), "target y (m)".into()],
        cells,
        contour,
        arm_length: arm.length,
        arm_radius: [arm.radius_base, arm.radius_tip],
        ..MapFigure::default()
    };
    let error = MapFigure {
        title: format!(
            "Static tip error, log10(m); the {:.0} mm contour in black",
            tolerance * 1e3
        ),
        values: points.iter().map(|p| p.static_tip_error_m.max(1e-9).log10()).collect(),
        legend: "log10 tip error (m)".into(),
        ..base.clone()
    };
    files.extend(crate::figures::save(&Figure::Map(&error), out, "tip_error")?);
    let effort = MapFigure {
        title: "Muscle effort ½∫Σα² ds (m) of the optimal reach".into(),
        values: points.iter().map(|p| p.cost_activation_m).collect(),
        legend: "effort (m)".into(),
        ..base.clone()
    };
    files.extend(crate::figures::save(&Figure::Map(&effort), out, "effort")?);
    let dominant = MapFigure {
        title: "Muscle carrying most of the effort (red LM_t, blue LM_b, green TM)".into(),
        categories: points
            .iter()
            .map(|p| MUSCLE_NAMES.iter().position(|m| *m == p.dominant_muscle))
            .collect(),
        palette: crate::figures::MUSCLE_COLOURS.to_vec(),
        ..base
    };
    files.extend(crate::figures::save(&Figure::Map(&dominant), out, "dominant_muscle")?);
    Ok(files)
}

/// Maps the workspace of `scenario_path` (the rows of `shard`) into `out`.
pub fn workspace_file(
    scenario_path: &Path,
    out: &Path,
    shard: Shard,
) -> Result<(WorkspaceSummary, Vec<PathBuf>), Error> {
    let scenario = crate::Scenario::load(scenario_path)?;
    let map = crate::run::workspace_map(&scenario, shard)?;
    let files = write_workspace(out, &map, &scenario.arm)?;
    Ok((map.summary, files))
}

/// Joins the shards in `dirs` (each holding a `workspace.csv` and `summary.json` of one
/// shard of the same grid) into `out`, checking that together they cover the grid once.
pub fn merge_workspace(
    dirs: &[PathBuf],
    out: &Path,
) -> Result<(WorkspaceSummary, Vec<PathBuf>), Error> {
    let mut points = Vec::new();
    let mut first: Option<WorkspaceSummary> = None;
    let mut seconds = 0.0;
    let mut summaries_excluded = 0;
    for dir in dirs {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| Error::Output { path: path.clone(), source })?;
        let s: WorkspaceSummary = serde_json::from_str(&text)
            .map_err(|e| Error::Merge(format!("{}: {e}", path.display())))?;
        if let Some(f) = &first
            && (f.grid != s.grid || f.parameters != s.parameters)
        {
            return Err(Error::Merge(format!(
                "{}: a different grid or parameters than {}",
                dir.display(),
                dirs[0].display()
            )));
        }
        seconds += s.seconds;
        summaries_excluded += s.excluded_at_base;
        points.extend(read_workspace_csv(&dir.join("workspace.csv"))?);
        first.get_or_insert(s);
    }
    let Some(first) = first else {
        return Err(Error::Merge("no shard folders given".into()));
    };
    let grid: Grid = grid_from_json(&first.grid)
        .ok_or_else(|| Error::Merge("unreadable grid in summary.json".into()))?;
    points.sort_by_key(|p| p.index);
    let (rows, cols) = rows_cols(&grid);
    if points.windows(2).any(|w| w[0].index == w[1].index) {
        return Err(Error::Merge("a target appears in more than one shard".into()));
    }
    if points.len() + summaries_excluded != rows * cols {
        return Err(Error::Merge(format!(
            "the shards cover {} of the grid's {} cells ({} solved, {} inside the base)",
            points.len() + summaries_excluded,
            rows * cols,
            points.len(),
            summaries_excluded
        )));
    }
    let arm: rod_kinematics::Arm = serde_json::from_value(first.parameters["arm"].clone())
        .map_err(|e| Error::Merge(e.to_string()))?;
    let summary = summarise(
        &grid,
        &points,
        first.reach_tolerance_m,
        Shard { index: 0, count: 1 },
        seconds,
        first.parameters.clone(),
    );
    let files = write_all(out, &grid, &points, &summary, &arm)?;
    Ok((summary, files))
}
