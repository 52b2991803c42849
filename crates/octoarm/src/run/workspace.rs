//! The workspace map: where the arm can reach, at what effort, with which muscles.
//! Every target of a grid is solved by projected Newton; rows run in parallel (rayon),
//! each row a [`bilevel_opt::sweep_reach`] left to right (each target from its left
//! neighbour's optimum, retried past the mirror-symmetric saddle). The result depends
//! only on the grid, never on the thread count or the sharding (a [`Shard`] takes whole
//! rows, `r ≡ I mod N`).

use crate::Error;
use crate::scenario::{Grid, Scenario, Task};
use bilevel_opt::{Method, Solution, Sweep, sweep_reach};
use muscle_energy::{MUSCLE_NAMES, StoredEnergy};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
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

/// The grid's `(rows, columns)`.
pub fn rows_cols(grid: &Grid) -> (usize, usize) {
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

/// The centre `[x, y]` (m) and area (m²) of cell (row, col).
pub fn centre_and_area(grid: &Grid, row: usize, col: usize) -> ([f64; 2], f64) {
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

/// A workspace map: every target's optimal reach, and its summary.
#[derive(Clone, Debug)]
pub struct WorkspaceMap {
    /// The grid mapped.
    pub grid: Grid,
    /// One per target of the shard's rows, in index order (cells inside the base left out).
    pub points: Vec<Point>,
    /// `summary.json`'s content.
    pub summary: WorkspaceSummary,
}

/// Maps the rows of the grid of `scenario` in `shard`.
pub fn workspace_map(scenario: &Scenario, shard: Shard) -> Result<WorkspaceMap, Error> {
    let Task::Workspace { grid, mu_tip, warm_start, reach_tolerance } = &scenario.task else {
        return Err(Error::WrongTask {
            file: scenario.source.clone(),
            expected: "workspace",
            found: scenario.task.kind(),
        });
    };
    let options = &scenario.optimizer;
    if options.method != Method::ProjectedNewton {
        return Err(Error::Unsupported {
            file: scenario.source.clone(),
            field: "optimizer.method",
            value: format!("{:?}", options.method.name()),
            allowed: "\"projected-newton\" for a workspace map (forward-backward takes up to 100,000 iterations per target: hours for a grid)",
        });
    }
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let sweep =
        Sweep { mu_tip: *mu_tip, warm_start: *warm_start, reach_tolerance: *reach_tolerance };
    let (rows, cols) = rows_cols(grid);
    let clock = Instant::now();
    let solve_row = |row: usize| -> Result<Vec<Point>, Error> {
        let targets: Vec<[f64; 2]> =
            (0..cols).map(|col| centre_and_area(grid, row, col).0).collect();
        let solutions = sweep_reach(&energy, &targets, options, &sweep)
            .map_err(|source| Error::Sweep { row, source })?;
        Ok(solutions
            .iter()
            .enumerate()
            .filter_map(|(col, sol)| {
                sol.as_ref().map(|s| point(s, row * cols + col, row, col, targets[col], &energy))
            })
            .collect())
    };
    let mine: Vec<usize> = (0..rows).filter(|r| r % shard.count == shard.index).collect();
    let results: Vec<Result<Vec<Point>, Error>> = mine.par_iter().map(|&r| solve_row(r)).collect();
    let mut points = Vec::with_capacity(mine.len() * cols);
    for r in results {
        points.extend(r?);
    }
    let seconds = clock.elapsed().as_secs_f64();
    let summary = summarise(grid, &points, *reach_tolerance, shard, seconds, parameters(scenario));
    Ok(WorkspaceMap { grid: *grid, points, summary })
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

fn parameters(scenario: &Scenario) -> serde_json::Value {
    serde_json::json!({
        "arm": scenario.arm,
        "muscles": scenario.muscles,
        "optimizer": super::task::optimizer_parameters(&scenario.optimizer),
        "task": match &scenario.task {
            Task::Workspace { mu_tip, reach_tolerance, warm_start, .. } =>
                serde_json::json!({ "mu_tip": mu_tip, "reach_tolerance": reach_tolerance, "warm_start": warm_start }),
            _ => serde_json::Value::Null,
        },
    })
}

/// The summary of `points` (a shard's, or the whole grid's) of `grid`.
pub fn summarise(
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

/// The grid of a summary's `grid` field.
pub fn grid_from_json(v: &serde_json::Value) -> Option<Grid> {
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
