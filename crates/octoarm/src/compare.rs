//! The cross-check against PyElastica (`cargo xtask bench-compare`): the same arm, the
//! same activations, the same machine, in octoarm's `dynamics-sim` and in PyElastica.
//!
//! - Cases: the optimal activations of the paper's three reach targets (projected Newton,
//!   `μ_tip = 1e5`) and fixed profiles (uniform `LM_t = 0.3`; uniform `TM = 0.5` with
//!   `LM_b = 0.2`).
//! - Both simulators start straight at rest, hold the activations constant, use the same
//!   `Δt`, final time and `N`, mass-proportional damping at `c` (s⁻¹), one thread each.
//!   Steps/s count the stepping loop only (PyElastica's numba warm-up is run and timed
//!   separately, and excluded).
//! - The settled tips are compared with each other and with our static solution
//!   (`statics_solver::solve`, the point the damped arm converges to, Proposition 2).
//! - PyElastica runs `benches/pyelastica/compare.py` (the command line runs it; this
//!   module reads what it writes).
//!
//! [`optimizer_race`] times the paper's Algorithm 1 (forward–backward) and projected
//! Newton to the same `J` on the three targets.
//!
//! Nothing here is run by `cargo test` except the report formatting and parsing.

pub mod optimizers3d;
pub mod spatial;

use crate::Error;
use bilevel_opt::{Method, OptimizerOptions, Problem, Reach, optimize};
use dynamics_sim::{Damping, Parameters, Schedule, Simulator};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::time::Instant;

/// The paper's reach targets (Sec. V-B.1), m.
pub const PAPER_TARGETS: [[f64; 2]; 3] = [[0.12, 0.14], [0.16, 0.06], [0.02, -0.02]];

/// Environment variables that pin numba / BLAS / OpenMP to one thread.
pub const SINGLE_THREAD_ENV: [(&str, &str); 5] = [
    ("NUMBA_NUM_THREADS", "1"),
    ("OMP_NUM_THREADS", "1"),
    ("MKL_NUM_THREADS", "1"),
    ("OPENBLAS_NUM_THREADS", "1"),
    ("RAYON_NUM_THREADS", "1"),
];

/// One set of constant activations, one value per element and muscle (dimensionless).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Case {
    /// Case name.
    pub name: String,
    /// LM_t activation per element, base first.
    pub lm_top: Vec<f64>,
    /// LM_b activation per element.
    pub lm_bottom: Vec<f64>,
    /// TM activation per element.
    pub tm: Vec<f64>,
}

/// Our simulation of one case.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OursRun {
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping loop, s.
    pub wall_seconds: f64,
    /// Steps per wall-clock second.
    pub steps_per_s: f64,
    /// Tip `(x, y)` at the final time, m.
    pub tip_position_m: [f64; 2],
    /// Tip angle at the final time, rad.
    pub tip_angle_rad: f64,
    /// Static tip `(x, y)` of the same activations, m.
    pub static_tip_m: [f64; 2],
    /// Static tip angle, rad.
    pub static_tip_angle_rad: f64,
}

/// PyElastica's simulation of one case, as `compare.py` writes it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PyRun {
    /// Case name.
    pub name: String,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping loop, s.
    pub wall_seconds: f64,
    /// Steps per wall-clock second.
    pub steps_per_s: f64,
    /// Tip position (x, y, z), m.
    pub tip_position_m: Vec<f64>,
    /// Angle of the last element's tangent, rad.
    pub tip_angle_rad: f64,
    /// Largest nodal speed at the final time, m/s.
    pub max_node_speed_m_per_s: f64,
    /// Largest |z| of a node, m (planarity check).
    pub max_out_of_plane_m: f64,
    /// `κ(voronoi 0) ℓ/2`, rad: how far the continuum arm turns between the base and
    /// element 0's centre, where `OneEndFixedBC` clamps the angle (a diagnostic).
    #[serde(default)]
    pub base_clamp_lag_rad: f64,
    /// The tip rotated about the base by `base_clamp_lag_rad`, m (a diagnostic).
    #[serde(default)]
    pub tip_rotated_by_lag_m: Vec<f64>,
}

/// One row of the comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// Our steps per second.
    pub ours_steps_per_s: f64,
    /// PyElastica's steps per second (warm-up excluded).
    pub pyelastica_steps_per_s: f64,
    /// `ours_steps_per_s / pyelastica_steps_per_s`.
    pub ratio: f64,
    /// Distance between the two settled tips, m.
    pub tip_distance: f64,
    /// Distance from our settled tip to our static tip, m.
    pub ours_to_static_m: f64,
    /// Distance from PyElastica's settled tip to our static tip, m.
    pub pyelastica_to_static_m: f64,
    /// Distance from PyElastica's tip, rotated about the base by its clamp lag, to our
    /// settled tip, m (a diagnostic of the clamp's first-order error).
    pub tip_distance_lag_corrected_m: f64,
    /// Our static tip `(x, y)` at PyElastica's `N` (activations resampled), m, when that
    /// `N` differs from ours (a refinement run).
    pub static_tip_at_pyelastica_elements_m: Option<[f64; 2]>,
    /// Our run.
    pub ours: OursRun,
    /// PyElastica's run.
    pub pyelastica: PyRun,
}

/// Everything `bench-compare` measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CompareReport {
    /// One per case.
    pub cases: Vec<CaseResult>,
    /// Every parameter used (ours and PyElastica's).
    pub parameters: Value,
    /// PyElastica's numba warm-up (compilation), s; excluded from its steps/s.
    pub pyelastica_warmup_seconds: f64,
    /// Optimiser comparison, if run.
    pub optimizers: Vec<OptimizerRow>,
}

/// The two optimisers on one target.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OptimizerRow {
    /// Target, m.
    pub target: [f64; 2],
    /// The common cost both must reach, m: the larger of the two final costs.
    pub common_cost_m: f64,
    /// Final `J` of forward–backward, m.
    pub forward_backward_cost_m: f64,
    /// Forward–backward iterations to reach `common_cost_m`.
    pub forward_backward_iterations: usize,
    /// Forward–backward wall time to reach `common_cost_m`, s.
    pub forward_backward_seconds: f64,
    /// Whether forward–backward met its KKT tolerance.
    pub forward_backward_converged: bool,
    /// Final `J` of projected Newton, m.
    pub newton_cost_m: f64,
    /// Projected-Newton iterations to reach `common_cost_m`.
    pub newton_iterations: usize,
    /// Projected-Newton wall time to reach `common_cost_m`, s.
    pub newton_seconds: f64,
    /// `forward_backward_seconds / newton_seconds`.
    pub speedup: f64,
}

fn compare_error(e: impl std::fmt::Display) -> Error {
    Error::Compare(e.to_string())
}

/// The problem of reaching paper target `k` at `μ_tip = 1e5` 1/m.
fn paper_problem(energy: &StoredEnergy, k: usize) -> Result<Problem, Error> {
    let task_error = |source| Error::Task { target: k, source };
    Problem::new(energy.clone(), Reach::paper(PAPER_TARGETS[k]).map_err(task_error)?)
        .map_err(task_error)
}

/// The arm of Table I with `elements` elements, and its stored energy.
pub fn energy(elements: usize) -> Result<StoredEnergy, Error> {
    let arm = Arm { elements, ..Arm::default() };
    Ok(StoredEnergy::octopus(arm, &MuscleParameters::default())?)
}

/// The comparison cases: the three optimal reaches, then two fixed profiles.
pub fn cases(energy: &StoredEnergy, elements: usize) -> Result<Vec<Case>, Error> {
    let mut out = Vec::new();
    for (k, t) in PAPER_TARGETS.iter().enumerate() {
        let problem = paper_problem(energy, k)?;
        let sol = optimize(&problem, &OptimizerOptions::new(Method::ProjectedNewton))
            .map_err(|source| Error::Optimization { target: k, source })?;
        out.push(Case {
            name: format!("reach ({:.2}, {:.2}) optimal", t[0], t[1]),
            lm_top: sol.activations.profile(0),
            lm_bottom: sol.activations.profile(1),
            tm: sol.activations.profile(2),
        });
    }
    let n = elements;
    out.push(Case {
        name: "uniform LM_t = 0.3".into(),
        lm_top: vec![0.3; n],
        lm_bottom: vec![0.0; n],
        tm: vec![0.0; n],
    });
    out.push(Case {
        name: "uniform TM = 0.5, LM_b = 0.2".into(),
        lm_top: vec![0.0; n],
        lm_bottom: vec![0.2; n],
        tm: vec![0.5; n],
    });
    Ok(out)
}

/// Runs our simulator on `case` for `steps` steps of `dt` (s) with mass-proportional damping
/// at `rate` (s⁻¹), and solves the statics of the same activations.
pub fn run_ours(
    energy: &StoredEnergy,
    case: &Case,
    dt: f64,
    steps: u64,
    rate: f64,
) -> Result<OursRun, Error> {
    let act = Activations::from_profiles(&[&case.lm_top, &case.lm_bottom, &case.tm])
        .map_err(dynamics_sim::SimError::from)?;
    let eq = statics_solver::solve(energy, &act)?;
    let static_tip = *eq.poses.last().expect("N + 1 poses");
    let params = Parameters {
        time_step: dt,
        damping: Damping::MassProportional { rate },
        ..Parameters::default()
    };
    let mut sim = Simulator::new(energy, Schedule::constant(act), params)?;
    let start = Instant::now();
    for _ in 0..steps {
        sim.step()?;
    }
    let wall = start.elapsed().as_secs_f64();
    let tip = sim.state().tip();
    Ok(OursRun {
        steps,
        wall_seconds: wall,
        steps_per_s: steps as f64 / wall,
        tip_position_m: [tip.x, tip.y],
        tip_angle_rad: tip.theta,
        static_tip_m: [static_tip.x, static_tip.y],
        static_tip_angle_rad: static_tip.theta,
    })
}

/// `profile` (piecewise constant on `[0, L0]`, one value per element) sampled at the
/// midpoints of `elements` elements (as `compare.py` resamples).
pub fn resample(profile: &[f64], elements: usize) -> Vec<f64> {
    let n = profile.len();
    (0..elements)
        .map(|j| {
            let s = (j as f64 + 0.5) / elements as f64;
            profile[((s * n as f64) as usize).min(n - 1)]
        })
        .collect()
}

/// Our static tip `(x, y)` (m) of `case` on an arm of `elements` elements, the
/// activations resampled: the refinement reference for a PyElastica run at that `N`.
pub fn static_tip_resampled(case: &Case, elements: usize) -> Result<[f64; 2], Error> {
    let e = energy(elements)?;
    let act = Activations::from_profiles(&[
        resample(&case.lm_top, elements),
        resample(&case.lm_bottom, elements),
        resample(&case.tm, elements),
    ])
    .map_err(dynamics_sim::SimError::from)?;
    let tip = *statics_solver::solve(&e, &act)?.poses.last().expect("N + 1 poses");
    Ok([tip.x, tip.y])
}

/// The distance between `a` and the first two coordinates of `b`, m.
pub fn dist(a: [f64; 2], b: &[f64]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Combines our run and PyElastica's of one case into a row.
pub fn combine(name: &str, ours: OursRun, py: PyRun) -> CaseResult {
    let tip_distance = dist(ours.tip_position_m, &py.tip_position_m);
    CaseResult {
        name: name.to_string(),
        ours_steps_per_s: ours.steps_per_s,
        pyelastica_steps_per_s: py.steps_per_s,
        ratio: ours.steps_per_s / py.steps_per_s,
        tip_distance,
        ours_to_static_m: dist(ours.tip_position_m, &ours.static_tip_m),
        pyelastica_to_static_m: dist(ours.static_tip_m, &py.tip_position_m),
        tip_distance_lag_corrected_m: if py.tip_rotated_by_lag_m.len() >= 2 {
            dist(ours.tip_position_m, &py.tip_rotated_by_lag_m)
        } else {
            f64::NAN
        },
        static_tip_at_pyelastica_elements_m: None,
        ours,
        pyelastica: py,
    }
}

/// Parses the output file of `compare.py`: `(warm-up s, parameters, runs)`.
pub fn parse_pyelastica(text: &str) -> Result<(f64, Value, Vec<PyRun>), Error> {
    let v: Value = serde_json::from_str(text).map_err(compare_error)?;
    let warmup = v["warmup_seconds"].as_f64().unwrap_or(f64::NAN);
    let runs: Vec<PyRun> = serde_json::from_value(v["cases"].clone()).map_err(compare_error)?;
    Ok((warmup, v["parameters"].clone(), runs))
}

/// The table as Markdown (the same rows `bench-compare` prints).
pub fn markdown_table(cases: &[CaseResult]) -> String {
    let mut s = String::new();
    s.push_str("| case | ours (steps/s) | PyElastica (steps/s) | ratio | tip distance (mm) | ours − static (mm) | PyElastica − static (mm) | PyElastica tip speed (m/s) | clamp lag (mrad) | tip distance, lag removed (mm) |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for c in cases {
        s.push_str(&format!(
            "| {} | {:.0} | {:.0} | {:.1}× | {:.3} | {:.2e} | {:.3} | {:.1e} | {:.2} | {:.3} |\n",
            c.name,
            c.ours_steps_per_s,
            c.pyelastica_steps_per_s,
            c.ratio,
            c.tip_distance * 1e3,
            c.ours_to_static_m * 1e3,
            c.pyelastica_to_static_m * 1e3,
            c.pyelastica.max_node_speed_m_per_s,
            c.pyelastica.base_clamp_lag_rad * 1e3,
            c.tip_distance_lag_corrected_m * 1e3,
        ));
    }
    s
}

/// The optimiser table as Markdown.
pub fn markdown_optimizers(rows: &[OptimizerRow]) -> String {
    let mut s = String::new();
    s.push_str("| target (m) | common J (m) | Algorithm 1: iterations | Algorithm 1: time (s) | Algorithm 1: final J (m) | projected Newton: iterations | projected Newton: time (s) | projected Newton: final J (m) | speed-up |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        s.push_str(&format!(
            "| ({:.2}, {:.2}) | {:.6e} | {}{} | {:.3} | {:.6e} | {} | {:.4} | {:.6e} | {:.0}× |\n",
            r.target[0],
            r.target[1],
            r.common_cost_m,
            r.forward_backward_iterations,
            if r.forward_backward_converged { "" } else { " (budget)" },
            r.forward_backward_seconds,
            r.forward_backward_cost_m,
            r.newton_iterations,
            r.newton_seconds,
            r.newton_cost_m,
            r.speedup,
        ));
    }
    s
}

/// The whole report as Markdown.
pub fn markdown_report(r: &CompareReport) -> String {
    let mut s = String::from("# Cross-check against PyElastica\n\n");
    s.push_str(&markdown_table(&r.cases));
    s.push_str(&format!(
        "\nPyElastica numba warm-up (excluded from its steps/s): {:.1} s.\n\nParameters:\n\n```json\n{}\n```\n",
        r.pyelastica_warmup_seconds,
        serde_json::to_string_pretty(&r.parameters).unwrap_or_default()
    ));
    if !r.optimizers.is_empty() {
        s.push_str("\n## Optimisers: time to the same J\n\n");
        s.push_str(&markdown_optimizers(&r.optimizers));
    }
    s
}

/// Times forward–backward (Algorithm 1, its default budget) and projected Newton to the
/// same `J` (the larger of their two final costs, plus 1e-9 relative) on each target.
/// Projected Newton is re-run with growing iteration budgets to find the first iterate at
/// or below the common cost; forward–backward is timed over its whole run, and if it
/// reaches the common cost earlier it is re-run with that budget (bisection on iterations).
pub fn optimizer_race(energy: &StoredEnergy) -> Result<Vec<OptimizerRow>, Error> {
    let mut rows = Vec::new();
    for (k, t) in PAPER_TARGETS.iter().enumerate() {
        let problem = paper_problem(energy, k)?;
        let run = |method: Method, iters: Option<usize>| {
            let mut o = OptimizerOptions::new(method);
            if let Some(i) = iters {
                o.max_iterations = i;
            }
            optimize(&problem, &o).map_err(|source| Error::Optimization { target: k, source })
        };
        let fb = run(Method::ForwardBackward, None)?;
        let pn = run(Method::ProjectedNewton, None)?;
        let common = fb.cost.total.max(pn.cost.total) * (1.0 + 1e-9);
        // Newton: smallest budget reaching `common`.
        let mut pn_hit = (pn.report.iterations, pn.report.seconds);
        for i in 1..=pn.report.iterations {
            let s = run(Method::ProjectedNewton, Some(i))?;
            if s.cost.total <= common {
                pn_hit = (s.report.iterations, s.report.seconds);
                break;
            }
        }
        // Forward–backward: bisection on the budget, if it got there before its end.
        let mut fb_hit = (fb.report.iterations, fb.report.seconds);
        if fb.cost.total < common {
            let (mut lo, mut hi) = (0usize, fb.report.iterations);
            while hi - lo > (hi / 100).max(1) {
                let mid = (lo + hi) / 2;
                let s = run(Method::ForwardBackward, Some(mid))?;
                if s.cost.total <= common {
                    hi = mid;
                    fb_hit = (s.report.iterations, s.report.seconds);
                } else {
                    lo = mid;
                }
            }
        }
        rows.push(OptimizerRow {
            target: *t,
            common_cost_m: common,
            forward_backward_cost_m: fb.cost.total,
            forward_backward_iterations: fb_hit.0,
            forward_backward_seconds: fb_hit.1,
            forward_backward_converged: fb.report.converged,
            newton_cost_m: pn.cost.total,
            newton_iterations: pn_hit.0,
            newton_seconds: pn_hit.1,
            speedup: fb_hit.1 / pn_hit.1,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn py(name: &str, x: f64, y: f64) -> PyRun {
        PyRun {
            name: name.into(),
            steps: 10,
            wall_seconds: 1.0,
            steps_per_s: 10.0,
            tip_position_m: vec![x, y, 0.0],
            tip_angle_rad: 0.0,
            max_node_speed_m_per_s: 0.0,
            max_out_of_plane_m: 0.0,
            base_clamp_lag_rad: 0.0,
            tip_rotated_by_lag_m: vec![x, y],
        }
    }

    fn ours(x: f64, y: f64) -> OursRun {
        OursRun {
            steps: 10,
            wall_seconds: 0.01,
            steps_per_s: 1000.0,
            tip_position_m: [x, y],
            tip_angle_rad: 0.0,
            static_tip_m: [x, y + 1e-4],
            static_tip_angle_rad: 0.0,
        }
    }

    #[test]
    fn combine_measures_distances_and_ratio() {
        let c = combine("a", ours(0.1, 0.2), py("a", 0.1003, 0.2004));
        assert!((c.tip_distance - 5e-4).abs() < 1e-12);
        assert!((c.ratio - 100.0).abs() < 1e-12);
        assert!((c.ours_to_static_m - 1e-4).abs() < 1e-12);
        let table = markdown_table(&[c]);
        assert!(table.contains("| a | 1000 | 10 | 100.0× | 0.500 |"), "{table}");
    }

    #[test]
    fn parses_the_script_output() {
        let text = r#"{"parameters": {"elements": 100}, "warmup_seconds": 12.5,
            "cases": [{"name": "x", "steps": 5, "final_time_s": 5e-5, "wall_seconds": 0.1,
            "steps_per_s": 50.0, "tip_position_m": [0.2, 0.0, 0.0], "tip_angle_rad": 0.0,
            "max_node_speed_m_per_s": 0.0, "max_out_of_plane_m": 0.0, "arm_length_m": 0.2,
            "base_clamp_lag_rad": 0.0, "tip_rotated_by_lag_m": [0.2, 0.0]}]}"#;
        let (w, p, runs) = parse_pyelastica(text).unwrap();
        assert_eq!(w, 12.5);
        assert_eq!(p["elements"], 100);
        assert_eq!(
            runs,
            vec![PyRun { steps: 5, wall_seconds: 0.1, steps_per_s: 50.0, ..py("x", 0.2, 0.0) }]
        );
    }

    #[test]
    fn report_json_has_the_issue_fields() {
        let report = CompareReport {
            cases: vec![combine("a", ours(0.1, 0.2), py("a", 0.1, 0.2))],
            parameters: json!({"time_step_s": 1e-5}),
            pyelastica_warmup_seconds: 1.0,
            optimizers: Vec::new(),
        };
        let v: Value = serde_json::to_value(&report).unwrap();
        for key in ["name", "ours_steps_per_s", "pyelastica_steps_per_s", "ratio", "tip_distance"] {
            assert!(v["cases"][0].get(key).is_some(), "{key}");
        }
        assert!(markdown_report(&report).contains("\"time_step_s\""));
    }
}

#[cfg(test)]
mod refinement {
    use super::*;

    /// Our static tips of the comparison cases (activations of N = 100 resampled
    /// piecewise constant onto N = 200 … 1600) converge at second order, and N = 100 is
    /// already within 25 µm of N = 1600: the reference PyElastica is measured against.
    /// `cargo test --release -p octoarm -- --nocapture refinement` prints the tips.
    #[test]
    fn static_tips_of_the_comparison_cases_converge_under_refinement() {
        let e = energy(100).unwrap();
        for c in cases(&e, 100).unwrap() {
            let tips: Vec<[f64; 2]> = [100, 200, 400, 800, 1600]
                .iter()
                .map(|&m| static_tip_resampled(&c, m).unwrap())
                .collect();
            let moves: Vec<f64> =
                tips.windows(2).map(|t| (t[1][0] - t[0][0]).hypot(t[1][1] - t[0][1])).collect();
            let total = (tips[4][0] - tips[0][0]).hypot(tips[4][1] - tips[0][1]);
            let ratios: Vec<f64> = moves.windows(2).map(|m| m[0] / m[1]).collect();
            println!(
                "observed: {}: N=100 ({:.6}, {:.6}) m, N=1600 ({:.6}, {:.6}) m; moves {:?} m; \
                 ratios {ratios:.3?}; N=100 to 1600 {total:.2e} m",
                c.name,
                tips[0][0],
                tips[0][1],
                tips[4][0],
                tips[4][1],
                moves.iter().map(|m| format!("{m:.2e}")).collect::<Vec<_>>()
            );
            // Observed: 2.4–17.7 µm; ratios 3.999–4.007.
            assert!(total <= 2.5e-5, "{}: the tip moves {total:e} m from N = 100 to 1600", c.name);
            for r in &ratios {
                assert!((3.9..4.1).contains(r), "{}: not second order: {ratios:?}", c.name);
            }
        }
    }
}
