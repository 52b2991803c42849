//! `cargo xtask workspace`: where the arm can reach, at what effort, with which muscles.
//! Every target of a grid is solved by the default optimiser; rows run in parallel
//! (rayon), each row left to right, each target from its left neighbour's optimum (the
//! first of a row, or every target with `warm_start = false`, from α = 0), and retried
//! from the one-muscle starts if it stops on the mirror-symmetric saddle short of the
//! target. The result depends only on the grid, never on the thread count or the sharding
//! (`--shard I/N` takes whole rows, `r ≡ I mod N`).

use crate::PipelineError;
use crate::figures::{Figure, MapFigure};
use crate::output::{write_atomic, write_json};
use crate::scenario::{Grid, Scenario, Task};
use bilevel_opt::{
    OptimizerOptions, Problem, Reach, Solution, TaskError, default_starts, optimize_from_starts,
};
use muscle_energy::{LM_BOTTOM, LM_TOP, MUSCLE_NAMES, StoredEnergy};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One target's optimal reach.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Index in the grid, `row · cols + col`.
    pub index: usize,
    /// Grid row (y, or r for polar grids).
    pub row: usize,
    /// Grid column (x, or θ).
    pub col: usize,
    /// Target x, m.
    pub x_m: f64,
    /// Target y, m.
    pub y_m: f64,
    /// Distance from the static tip to the target, m.
    pub static_tip_error_m: f64,
    /// `J`, m.
    pub cost_total_m: f64,
    /// `½ Σ ℓ Σ α²`, m.
    pub cost_activation_m: f64,
    /// Task part of `J`, m.
    pub cost_task_m: f64,
    /// Optimiser iterations, summed over every start tried.
    pub iterations: usize,
    /// Whether the optimiser met its tolerance.
    pub converged: bool,
    /// The muscle carrying most of the effort (`none` if no muscle is active).
    pub dominant_muscle: String,
    /// `½ Σ ℓ α_m²` of LM_t, m.
    pub effort_lm_top_m: f64,
    /// `½ Σ ℓ α_m²` of LM_b, m.
    pub effort_lm_bottom_m: f64,
    /// `½ Σ ℓ α_m²` of TM, m.
    pub effort_tm_m: f64,
}

/// Which part of the grid a run covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s:?}: allowed I/N with integers 0 ≤ I < N (e.g. 0/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// `summary.json` of a workspace map.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorkspaceSummary {
    /// The grid.
    pub grid: serde_json::Value,
    /// The shard this run covered (`{0, 1}`: the whole grid).
    pub shard: Shard,
    /// Targets solved.
    pub targets: usize,
    /// Grid cells left out because their centre lies inside the clamped base.
    pub excluded_at_base: usize,
    /// Targets whose optimiser met its tolerance.
    pub converged: usize,
    /// Targets reached within `reach_tolerance_m`.
    pub reachable: usize,
    /// The reachability tolerance, m.
    pub reach_tolerance_m: f64,
    /// Area of the reachable cells, m² (the whole grid only; a shard's own cells otherwise).
    pub reachable_area_m2: f64,
    /// Wall time of the optimisations, s.
    pub seconds: f64,
    /// Rayon threads used.
    pub threads: usize,
    /// Peak resident memory of the process, bytes (Linux; 0 where unknown).
    pub peak_memory_bytes: u64,
    /// Every model and optimiser parameter used.
    pub parameters: serde_json::Value,
}

fn rows_cols(grid: &Grid) -> (usize, usize) {
    match *grid {
        Grid::Cartesian { nx, ny, .. } => (ny, nx),
        Grid::Polar { nr, ntheta, .. } => (nr, ntheta),
    }
}

/// The corners of cell (row, col), m, counter-clockwise.
pub fn cell(grid: &Grid, row: usize, col: usize) -> [[f64; 2]; 4] {
    match *grid {
        Grid::Cartesian { x_range, y_range, nx, ny } => {
            let (dx, dy) =
                ((x_range[1] - x_range[0]) / nx as f64, (y_range[1] - y_range[0]) / ny as f64);
            let (x0, y0) = (x_range[0] + col as f64 * dx, y_range[0] + row as f64 * dy);
            [[x0, y0], [x0 + dx, y0], [x0 + dx, y0 + dy], [x0, y0 + dy]]
        }
        Grid::Polar { r_range, theta_range, nr, ntheta } => {
            let (dr, dt) = (
                (r_range[1] - r_range[0]) / nr as f64,
                (theta_range[1] - theta_range[0]) / ntheta as f64,
            );
            let (r0, t0) = (r_range[0] + row as f64 * dr, theta_range[0] + col as f64 * dt);
            let at = |r: f64, t: f64| [r * t.cos(), r * t.sin()];
            [at(r0, t0), at(r0, t0 + dt), at(r0 + dr, t0 + dt), at(r0 + dr, t0)]
        }
    }
}

fn centre_and_area(grid: &Grid, row: usize, col: usize) -> ([f64; 2], f64) {
    match *grid {
        Grid::Cartesian { x_range, y_range, nx, ny } => {
            let (dx, dy) =
                ((x_range[1] - x_range[0]) / nx as f64, (y_range[1] - y_range[0]) / ny as f64);
            ([x_range[0] + (col as f64 + 0.5) * dx, y_range[0] + (row as f64 + 0.5) * dy], dx * dy)
        }
        Grid::Polar { r_range, theta_range, nr, ntheta } => {
            let (dr, dt) = (
                (r_range[1] - r_range[0]) / nr as f64,
                (theta_range[1] - theta_range[0]) / ntheta as f64,
            );
            let (r, t) =
                (r_range[0] + (row as f64 + 0.5) * dr, theta_range[0] + (col as f64 + 0.5) * dt);
            ([r * t.cos(), r * t.sin()], r * dr * dt)
        }
    }
}

fn point(
    sol: &Solution,
    index: usize,
    row: usize,
    col: usize,
    target: [f64; 2],
    energy: &StoredEnergy,
) -> Point {
    let tip = sol.static_tip();
    let l = energy.arm().element_length();
    let effort: Vec<f64> = (0..energy.muscle_count())
        .map(|m| 0.5 * l * sol.activations.profile(m).iter().map(|a| a * a).sum::<f64>())
        .collect();
    let (best, &e) = effort
        .iter()
        .enumerate()
        .fold((0, &0.0), |acc, (m, e)| if *e > *acc.1 { (m, e) } else { acc });
    Point {
        index,
        row,
        col,
        x_m: target[0],
        y_m: target[1],
        static_tip_error_m: (tip.x - target[0]).hypot(tip.y - target[1]),
        cost_total_m: sol.cost.total,
        cost_activation_m: sol.cost.activation,
        cost_task_m: sol.cost.task,
        iterations: sol.report.iterations,
        converged: sol.report.converged,
        dominant_muscle: if e > 0.0 { MUSCLE_NAMES[best].to_string() } else { "none".to_string() },
        effort_lm_top_m: effort[0],
        effort_lm_bottom_m: effort[1],
        effort_tm_m: effort[2],
    }
}

/// Whether the top and bottom longitudinal muscles carry the same activations.
fn mirror_symmetric(sol: &Solution) -> bool {
    let (top, bottom) = (sol.activations.profile(LM_TOP), sol.activations.profile(LM_BOTTOM));
    top.iter().zip(&bottom).all(|(t, b)| (t - b).abs() <= 1e-6)
}

/// Solves the rows of the grid in `shard` and returns their points in index order.
pub fn solve(scenario: &Scenario, shard: Shard) -> Result<(Vec<Point>, f64), PipelineError> {
    let Task::Workspace { grid, mu_tip, warm_start, reach_tolerance } = &scenario.task else {
        return Err(PipelineError::WrongTask {
            file: scenario.source.clone(),
            expected: "workspace",
            found: scenario.task.kind(),
        });
    };
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let mut options = OptimizerOptions::default();
    options.tolerance = scenario.optimizer.tolerance;
    options.extra_starts = scenario.optimizer.extra_starts;
    if let Some(k) = scenario.optimizer.max_iterations {
        options.max_iterations = k;
    }
    let (rows, cols) = rows_cols(grid);
    let clock = Instant::now();
    let solve_row = |row: usize| -> Result<Vec<Point>, PipelineError> {
        let mut out = Vec::with_capacity(cols);
        let mut previous: Option<Solution> = None;
        for col in 0..cols {
            let (target, _) = centre_and_area(grid, row, col);
            let index = row * cols + col;
            let fail = |e: String| PipelineError::Optimization {
                target: index,
                message: format!("target ({:.4}, {:.4}) m: {e}", target[0], target[1]),
            };
            let task = Reach::new(target, *mu_tip).map_err(|e| fail(e.to_string()))?;
            let problem = match Problem::new(energy.clone(), task) {
                Ok(p) => p,
                // A target inside the clamped base is not a target: it is left out of the
                // map (and counted), not solved.
                Err(TaskError::TargetAtBase { .. }) => continue,
                Err(e) => return Err(fail(e.to_string())),
            };
            // From the left neighbour's optimum (6.7 mm away on the default grid, and
            // inside its basin far more often than α = 0) or, first in the row, from α = 0;
            // then from the scenario's extra starts.
            let (m, n) = (energy.muscle_count(), energy.elements());
            let mut starts = default_starts(m, n, options.extra_starts);
            if let (Some(prev), true) = (&previous, *warm_start) {
                starts[0] = prev.activations.clone();
            }
            let mut best = optimize_from_starts(&problem, &options, &starts)
                .map_err(|e| fail(e.to_string()))?;
            // Near the arm's axis the top and bottom muscles' gradients are mirror images,
            // so from α = 0 the optimiser can stay on the mirror-symmetric manifold
            // (LM_t = LM_b) and stop at a saddle there. A target missed that way is retried
            // from the one-muscle starts LM_t = 0.3 and LM_b = 0.3, keeping the lowest J.
            let tip = best.static_tip();
            let missed = (tip.x - target[0]).hypot(tip.y - target[1]) > *reach_tolerance;
            if missed && mirror_symmetric(&best) {
                let one_muscle = &default_starts(m, n, 2)[1..];
                let retry = optimize_from_starts(&problem, &options, one_muscle)
                    .map_err(|e| fail(e.to_string()))?;
                let spent = best.report.iterations + retry.report.iterations;
                if retry.cost.total < best.cost.total {
                    best = retry;
                }
                best.report.iterations = spent;
            }
            out.push(point(&best, index, row, col, target, &energy));
            previous = Some(best);
        }
        Ok(out)
    };
    let mine: Vec<usize> = (0..rows).filter(|r| r % shard.count == shard.index).collect();
    let results: Vec<Result<Vec<Point>, PipelineError>> =
        mine.par_iter().map(|&r| solve_row(r)).collect();
    let mut points = Vec::with_capacity(mine.len() * cols);
    for r in results {
        points.extend(r?);
    }
    Ok((points, clock.elapsed().as_secs_f64()))
}

fn peak_memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

const CSV_HEADER: &str = "index,row,col,x_m,y_m,static_tip_error_m,cost_total_m,cost_activation_m,cost_task_m,iterations,converged,dominant_muscle,effort_lm_top_m,effort_lm_bottom_m,effort_tm_m";

fn to_csv(points: &[Point]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for p in points {
        s.push_str(&format!(
            "{},{},{},{:.9},{:.9},{:.12e},{:.12e},{:.12e},{:.12e},{},{},{},{:.12e},{:.12e},{:.12e}\n",
            p.index, p.row, p.col, p.x_m, p.y_m, p.static_tip_error_m, p.cost_total_m, p.cost_activation_m, p.cost_task_m,
            p.iterations, p.converged, p.dominant_muscle, p.effort_lm_top_m, p.effort_lm_bottom_m, p.effort_tm_m
        ));
    }
    s
}

fn from_csv(path: &Path) -> Result<Vec<Point>, PipelineError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| PipelineError::Output { path: path.to_path_buf(), source })?;
    let bad = |line: usize, what: &str| {
        PipelineError::Merge(format!("{}: line {}: {what}", path.display(), line + 1))
    };
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER) {
        return Err(bad(0, "not a workspace.csv (unexpected header)"));
    }
    lines
        .enumerate()
        .map(|(k, line)| {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 15 {
                return Err(bad(k + 1, "expected 15 fields"));
            }
            let num =
                |i: usize| f[i].parse::<f64>().map_err(|_| bad(k + 1, "a number does not parse"));
            let int = |i: usize| {
                f[i].parse::<usize>().map_err(|_| bad(k + 1, "an integer does not parse"))
            };
            Ok(Point {
                index: int(0)?,
                row: int(1)?,
                col: int(2)?,
                x_m: num(3)?,
                y_m: num(4)?,
                static_tip_error_m: num(5)?,
                cost_total_m: num(6)?,
                cost_activation_m: num(7)?,
                cost_task_m: num(8)?,
                iterations: int(9)?,
                converged: f[10] == "true",
                dominant_muscle: f[11].to_string(),
                effort_lm_top_m: num(12)?,
                effort_lm_bottom_m: num(13)?,
                effort_tm_m: num(14)?,
            })
        })
        .collect()
}

fn parameters(scenario: &Scenario) -> serde_json::Value {
    serde_json::json!({
        "arm": scenario.arm,
        "muscles": scenario.muscles,
        "optimizer": { "method": "projected-newton", "tolerance": scenario.optimizer.tolerance,
                       "extra_starts": scenario.optimizer.extra_starts, "max_iterations": scenario.optimizer.max_iterations },
        "task": match &scenario.task {
            Task::Workspace { mu_tip, reach_tolerance, warm_start, .. } =>
                serde_json::json!({ "mu_tip": mu_tip, "reach_tolerance": reach_tolerance, "warm_start": warm_start }),
            _ => serde_json::Value::Null,
        },
    })
}

fn write_all(
    out: &Path,
    grid: &Grid,
    points: &[Point],
    tolerance: f64,
    summary: &WorkspaceSummary,
    arm_length: f64,
    arm_radius: [f64; 2],
) -> Result<Vec<PathBuf>, PipelineError> {
    let mut files = vec![write_atomic(out, "workspace.csv", to_csv(points).as_bytes())?];
    let cells: Vec<[[f64; 2]; 4]> = points.iter().map(|p| cell(grid, p.row, p.col)).collect();
    let (rows, cols) = rows_cols(grid);
    let mut reach = vec![None; rows * cols];
    for p in points {
        reach[p.index] = Some(p.static_tip_error_m <= tolerance);
    }
    // The tolerance contour: edges between a reachable and an unreachable neighbour.
    let mut contour = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let Some(here) = reach[r * cols + c] else {
                continue;
            };
            let corners = cell(grid, r, c);
            if c + 1 < cols && reach[r * cols + c + 1].is_some_and(|n| n != here) {
                contour.push((corners[1], corners[2]));
            }
            if r + 1 < rows && reach[(r + 1) * cols + c].is_some_and(|n| n != here) {
                contour.push((corners[2], corners[3]));
            }
        }
    }
    let base = MapFigure {
        title: String::new(),
        cells,
        values: Vec::new(),
        categories: Vec::new(),
        legend: String::new(),
        contour,
        arm_length,
        arm_radius,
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
        ..base
    };
    files.extend(crate::figures::save(&Figure::Map(&dominant), out, "dominant_muscle")?);
    files.push(write_json(out, "summary.json", summary)?);
    Ok(files)
}

fn summarise(
    grid: &Grid,
    points: &[Point],
    tolerance: f64,
    shard: Shard,
    seconds: f64,
    parameters: serde_json::Value,
) -> WorkspaceSummary {
    let (rows, cols) = rows_cols(grid);
    let cells = (0..rows).filter(|r| r % shard.count == shard.index).count() * cols;
    let reachable: Vec<&Point> =
        points.iter().filter(|p| p.static_tip_error_m <= tolerance).collect();
    WorkspaceSummary {
        grid: serde_json::to_value(grid).expect("a grid serialises"),
        shard,
        targets: points.len(),
        excluded_at_base: cells - points.len(),
        converged: points.iter().filter(|p| p.converged).count(),
        reachable: reachable.len(),
        reach_tolerance_m: tolerance,
        reachable_area_m2: reachable.iter().map(|p| centre_and_area(grid, p.row, p.col).1).sum(),
        seconds,
        threads: rayon::current_num_threads(),
        peak_memory_bytes: peak_memory_bytes(),
        parameters,
    }
}

/// Maps the workspace of `scenario_path` (the rows of `shard`) into `out`.
pub fn run_file(
    scenario_path: &Path,
    out: &Path,
    shard: Shard,
) -> Result<(WorkspaceSummary, Vec<PathBuf>), PipelineError> {
    let scenario = Scenario::load(scenario_path)?;
    let Task::Workspace { grid, reach_tolerance, .. } = &scenario.task else {
        return Err(PipelineError::WrongTask {
            file: scenario.source.clone(),
            expected: "workspace",
            found: scenario.task.kind(),
        });
    };
    let (points, seconds) = solve(&scenario, shard)?;
    let summary = summarise(grid, &points, *reach_tolerance, shard, seconds, parameters(&scenario));
    let files = write_all(
        out,
        grid,
        &points,
        *reach_tolerance,
        &summary,
        scenario.arm.length,
        [scenario.arm.radius_base, scenario.arm.radius_tip],
    )?;
    Ok((summary, files))
}

/// Joins the shards in `dirs` (each holding a `workspace.csv` and `summary.json` of one
/// shard of the same grid) into `out`, checking that together they cover the grid once.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
) -> Result<(WorkspaceSummary, Vec<PathBuf>), PipelineError> {
    let mut points = Vec::new();
    let mut first: Option<WorkspaceSummary> = None;
    let mut seconds = 0.0;
    let mut summaries_excluded = 0;
    for dir in dirs {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| PipelineError::Output { path: path.clone(), source })?;
        let s: WorkspaceSummary = serde_json::from_str(&text)
            .map_err(|e| PipelineError::Merge(format!("{}: {e}", path.display())))?;
        if let Some(f) = &first {
            if f.grid != s.grid || f.parameters != s.parameters {
                return Err(PipelineError::Merge(format!(
                    "{}: a different grid or parameters than {}",
                    dir.display(),
                    dirs[0].display()
                )));
            }
        }
        seconds += s.seconds;
        summaries_excluded += s.excluded_at_base;
        points.extend(from_csv(&dir.join("workspace.csv"))?);
        first.get_or_insert(s);
    }
    let Some(first) = first else {
        return Err(PipelineError::Merge("no shard folders given".into()));
    };
    let grid: Grid = grid_from_json(&first.grid)
        .ok_or_else(|| PipelineError::Merge("unreadable grid in summary.json".into()))?;
    points.sort_by_key(|p| p.index);
    let (rows, cols) = rows_cols(&grid);
    if points.windows(2).any(|w| w[0].index == w[1].index) {
        return Err(PipelineError::Merge("a target appears in more than one shard".into()));
    }
    if points.len() + summaries_excluded != rows * cols {
        return Err(PipelineError::Merge(format!(
            "the shards cover {} of the grid's {} cells ({} solved, {} inside the base)",
            points.len() + summaries_excluded,
            rows * cols,
            points.len(),
            summaries_excluded
        )));
    }
    let arm: rod_kinematics::Arm = serde_json::from_value(first.parameters["arm"].clone())
        .map_err(|e| PipelineError::Merge(e.to_string()))?;
    let summary = summarise(
        &grid,
        &points,
        first.reach_tolerance_m,
        Shard { index: 0, count: 1 },
        seconds,
        first.parameters.clone(),
    );
    let files = write_all(
        out,
        &grid,
        &points,
        first.reach_tolerance_m,
        &summary,
        arm.length,
        [arm.radius_base, arm.radius_tip],
    )?;
    Ok((summary, files))
}

fn grid_from_json(v: &serde_json::Value) -> Option<Grid> {
    let pair = |k: &str| -> Option<[f64; 2]> {
        let a = v.get(k)?.as_array()?;
        Some([a.first()?.as_f64()?, a.get(1)?.as_f64()?])
    };
    let n = |k: &str| v.get(k)?.as_u64().map(|x| x as usize);
    match v.get("kind")?.as_str()? {
        "cartesian" => Some(Grid::Cartesian {
            x_range: pair("x_range")?,
            y_range: pair("y_range")?,
            nx: n("nx")?,
            ny: n("ny")?,
        }),
        "polar" => Some(Grid::Polar {
            r_range: pair("r_range")?,
            theta_range: pair("theta_range")?,
            nr: n("nr")?,
            ntheta: n("ntheta")?,
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse_bad_forms() {
        assert_eq!("1/4".parse::<Shard>().unwrap(), Shard { index: 1, count: 4 });
        for bad in ["4/4", "1", "a/b", "0/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn cells_tile_the_grid_and_areas_sum_to_its_area() {
        let g = Grid::Cartesian { x_range: [-0.2, 0.2], y_range: [-0.1, 0.3], nx: 6, ny: 4 };
        let total: f64 = (0..4)
            .flat_map(|r| (0..6).map(move |c| (r, c)))
            .map(|(r, c)| centre_and_area(&g, r, c).1)
            .sum();
        assert!((total - 0.16).abs() < 1e-15);
        let p = Grid::Polar {
            r_range: [0.05, 0.25],
            theta_range: [0.0, std::f64::consts::PI],
            nr: 5,
            ntheta: 7,
        };
        let total: f64 = (0..5)
            .flat_map(|r| (0..7).map(move |c| (r, c)))
            .map(|(r, c)| centre_and_area(&p, r, c).1)
            .sum();
        let exact = 0.5 * std::f64::consts::PI * (0.25f64.powi(2) - 0.05f64.powi(2));
        assert!((total - exact).abs() < 1e-12 * exact);
        assert_eq!(grid_from_json(&serde_json::to_value(p).unwrap()), Some(p));
    }
}
