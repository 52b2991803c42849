//! Our 3D optimiser and COOMM's side by side on COOMM's journal reach (target
//! (0.01, 0.15, 0.06) m, `coomm` arm, N = 100, from `α = 0`): wall time, iterations, and —
//! for every answer, evaluated in OUR model (the 3D statics of docs/model.md and the
//! paper's cost `J = ½ Σ ℓ α² + ½ μ_tip |r_N − r*|²`, μ_tip = 1e5 1/m) — the tip error,
//! `J` and the KKT residual.
//!
//! COOMM's side is its own code (`ForwardBackwardMuscle`, its cost `½ 1e6 |r̄ − r*|² −
//! 1e3 tr(Q_tip Q*ᵀ)` on the last element's centre, η = 1e-8, its stopping rule), run by
//! `benches/pyelastica/optimizers3d.py` in the PyElastica + COOMM venv, optionally capped by
//! wall time; see that script for what it builds.

use crate::Error;
use bilevel_opt::spatial::{SpatialProblem, SpatialReach, optimize_spatial, spatial_kkt_residual};
use bilevel_opt::{Method, OptimizerOptions};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::Matrix3;
use rod_kinematics::spatial::SpatialArm;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// COOMM's journal target, m.
pub const TARGET: [f64; 3] = [0.01, 0.15, 0.06];

/// COOMM's forward–backward step η (its journal example's `stepsize`).
pub const COOMM_STEP: f64 = 1e-8;

/// Runs of our Newton optimiser timed; the median is reported.
const NEWTON_RUNS: usize = 5;

fn compare_error(e: impl std::fmt::Display) -> Error {
    Error::Compare(e.to_string())
}

/// What `optimizers3d.py` wrote (the fields used here; the whole file is kept as
/// [`Optimizers3dReport::coomm`]).
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct CoommRun {
    /// Iterations taken.
    pub iterations: usize,
    /// Wall time of every iteration, the first (with numba's compilation) included, s.
    pub seconds: f64,
    /// Wall time of the first iteration (numba's compilation), s.
    pub first_iteration_seconds: f64,
    /// Wall time of the iterations after the first, s.
    pub seconds_after_first: f64,
    /// `"tolerance"` (COOMM's own stopping rule), `"max_iterations"` or `"time_cap"`.
    pub stopped_by: String,
    /// The activations per group (tm, lm1…lm4, om_right, om_left), N values each.
    pub activations: BTreeMap<String, Vec<f64>>,
    /// COOMM's own static tip of them (its model), m.
    pub coomm_static_tip_m: [f64; 3],
}

/// Parses `optimizers3d.py`'s output.
pub fn parse_coomm(text: &str) -> Result<(CoommRun, Value), Error> {
    let value: Value = serde_json::from_str(text).map_err(compare_error)?;
    let run = serde_json::from_value(value.clone()).map_err(compare_error)?;
    Ok((run, value))
}

/// One optimiser's answer, evaluated in our model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Optimizer3dRow {
    /// Who and how.
    pub name: String,
    /// Iterations taken.
    pub iterations: usize,
    /// Wall time, s (ours: the median of several runs; COOMM's: its one run without the
    /// first iteration, which holds numba's compilation).
    pub seconds: f64,
    /// How it stopped: converged to its own tolerance, or a cap.
    pub stopped_by: String,
    /// Our static tip of its activations, m.
    pub tip_m: [f64; 3],
    /// Distance of that tip from the target, m.
    pub tip_error_m: f64,
    /// Our `J` of its activations, m.
    pub cost_m: f64,
    /// Its activation part `½ Σ ℓ α²`, m.
    pub activation_cost_m: f64,
    /// Our KKT residual `‖Π(α − ∇J/ℓ) − α‖∞` at its activations.
    pub kkt_residual: f64,
}

/// Everything `bench-optimizers-3d` measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Optimizers3dReport {
    /// The target, m.
    pub target_m: [f64; 3],
    /// `μ_tip` of our cost, 1/m.
    pub mu_tip: f64,
    /// One row per optimiser: ours (Newton, forward–backward), COOMM's.
    pub rows: Vec<Optimizer3dRow>,
    /// COOMM's wall time over our Newton optimiser's.
    pub speedup: f64,
    /// 1-minute load average before and after (the machine may be shared).
    pub load_average: [f64; 2],
    /// COOMM's run as its script wrote it (every parameter).
    pub coomm: Value,
}

/// The `coomm` arm at N = 100 and our reach of COOMM's journal target.
pub fn problem() -> Result<SpatialProblem, Error> {
    let energy = SpatialEnergy::preset_on(Preset::Coomm, SpatialArm::coomm())?;
    let task = SpatialReach::paper(TARGET).map_err(|source| Error::Task { target: 0, source })?;
    SpatialProblem::new(energy, task).map_err(compare_error)
}

/// `activations` evaluated in our model as row `name`.
pub fn evaluate(
    problem: &SpatialProblem,
    name: &str,
    activations: &Activations,
    iterations: usize,
    seconds: f64,
    stopped_by: &str,
) -> Result<Optimizer3dRow, Error> {
    let eval = problem.evaluate(activations).map_err(Error::SpatialStatics)?;
    let tip = eval.equilibrium.tip();
    Ok(Optimizer3dRow {
        name: name.to_string(),
        iterations,
        seconds,
        stopped_by: stopped_by.to_string(),
        tip_m: tip.position.into(),
        tip_error_m: problem.task().tip_error(&tip),
        cost_m: eval.cost.total,
        activation_cost_m: eval.cost.activation,
        kkt_residual: spatial_kkt_residual(
            activations.as_slice(),
            &eval.gradient,
            &problem.upper_bounds(),
            problem.element_length(),
        ),
    })
}

/// COOMM's activations (keyed by our group names) as our [`Activations`].
pub fn coomm_activations(problem: &SpatialProblem, run: &CoommRun) -> Result<Activations, Error> {
    let n = problem.elements();
    let profiles = problem
        .energy()
        .groups()
        .iter()
        .map(|g| match run.activations.get(g.name) {
            Some(p) if p.len() == n && p.iter().all(|a| (0.0..=1.0).contains(a)) => Ok(p.clone()),
            Some(p) => Err(Error::Compare(format!(
                "COOMM's activations of {}: {} values, allowed {n} in [0, 1]",
                g.name,
                p.len()
            ))),
            None => Err(Error::Compare(format!("COOMM's output has no activations of {}", g.name))),
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Activations::from_profiles(&profiles).map_err(compare_error)
}

/// Our projected Newton (the default) from `α = 0`, timed over several runs.
pub fn ours_newton(problem: &SpatialProblem) -> Result<Optimizer3dRow, Error> {
    let options = OptimizerOptions::new(Method::ProjectedNewton);
    let mut seconds = Vec::with_capacity(NEWTON_RUNS);
    let mut last = None;
    for _ in 0..NEWTON_RUNS {
        let sol = optimize_spatial(problem, &options)
            .map_err(|source| Error::SpatialOptimization { target: 0, source })?;
        seconds.push(sol.report.seconds);
        last = Some(sol);
    }
    seconds.sort_by(f64::total_cmp);
    let sol = last.expect("at least one run");
    let stopped = if sol.report.converged { "tolerance (KKT ≤ 1e-8)" } else { "max_iterations" };
    evaluate(
        problem,
        "octoarm projected Newton (exact Hessian), Rust",
        &sol.activations,
        sol.report.iterations,
        seconds[NEWTON_RUNS / 2],
        stopped,
    )
}

/// Our forward–backward sweep (the paper's Algorithm 1) with COOMM's η from `α = 0`,
/// at most `max_iterations`.
pub fn ours_forward_backward(
    problem: &SpatialProblem,
    max_iterations: usize,
) -> Result<Optimizer3dRow, Error> {
    let options = OptimizerOptions {
        step: COOMM_STEP,
        max_iterations,
        ..OptimizerOptions::new(Method::ForwardBackward)
    };
    let sol = optimize_spatial(problem, &options)
        .map_err(|source| Error::SpatialOptimization { target: 0, source })?;
    let stopped = if sol.report.converged { "tolerance (KKT ≤ 1e-8)" } else { "max_iterations" };
    evaluate(
        problem,
        "octoarm forward–backward (η = 1e-8, exact gradient), Rust",
        &sol.activations,
        sol.report.iterations,
        sol.report.seconds,
        stopped,
    )
}

/// COOMM's target frame as its script wrote it (`target_director_rows`), normalised: its
/// journal example builds mutually orthogonal rows `d1*, d2*, d3*` (`d3*` along the rest
/// tip-to-target direction) without normalising them.
pub fn coomm_target_frame(coomm: &Value) -> Result<Matrix3<f64>, Error> {
    let bad = || Error::Compare("COOMM's output: target_director_rows is not 3 × 3 numbers".into());
    let rows = coomm["target_director_rows"].as_array().filter(|r| r.len() == 3).ok_or_else(bad)?;
    let mut m = Matrix3::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = row.as_array().filter(|r| r.len() == 3).ok_or_else(bad)?;
        for (c, v) in row.iter().enumerate() {
            m[(r, c)] = v.as_f64().ok_or_else(bad)?;
        }
    }
    for r in 0..3 {
        let n = m.row(r).norm();
        if !(n > 0.0) {
            return Err(bad());
        }
        m.set_row(r, &(m.row(r) / n));
    }
    Ok(m)
}

/// Our projected Newton on COOMM's weights as far as our model has them: `μ_tip = 1e6` on
/// the tip node (COOMM weighs the last element's centre) and its orientation term
/// `μ_Q = 1e3` toward `frame`; its answer evaluated in our paper cost like every row.
pub fn ours_newton_on_coomm_weights(
    problem: &SpatialProblem,
    frame: Matrix3<f64>,
) -> Result<Optimizer3dRow, Error> {
    let task_error = |source| Error::Task { target: 0, source };
    let task = SpatialReach::new(TARGET, 1e6)
        .and_then(|t| t.with_orientation(frame, 1e3))
        .map_err(task_error)?;
    let coomm_problem =
        SpatialProblem::new(problem.energy().clone(), task).map_err(compare_error)?;
    let sol = optimize_spatial(&coomm_problem, &OptimizerOptions::new(Method::ProjectedNewton))
        .map_err(|source| Error::SpatialOptimization { target: 0, source })?;
    let stopped = if sol.report.converged { "tolerance (KKT ≤ 1e-8)" } else { "max_iterations" };
    evaluate(
        problem,
        "octoarm projected Newton on COOMM's weights (μ 1e6 at the tip node, μ_Q 1e3 to its frame)",
        &sol.activations,
        sol.report.iterations,
        sol.report.seconds,
        stopped,
    )
}

/// Runs `optimizers3d.py` with `python` (output in `dir`), COOMM capped at
/// `max_iterations` and `time_cap` wall seconds.
pub fn run_coomm(
    python: &Path,
    script: &Path,
    dir: &Path,
    max_iterations: usize,
    time_cap: f64,
) -> Result<(CoommRun, Value), Error> {
    let output = dir.join("coomm-forward-backward.json");
    let status = Command::new(python)
        .arg(script)
        .arg("--output")
        .arg(&output)
        .args(["--max-iterations", &max_iterations.to_string()])
        .args(["--time-cap", &time_cap.to_string()])
        .env("NUMBA_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        // numba's cache and Python's bytecode go to the output folder, not the venv.
        .env("NUMBA_CACHE_DIR", dir.join("numba-cache"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .status()
        .map_err(|e| Error::Compare(format!("{}: {e}", python.display())))?;
    if !status.success() {
        return Err(Error::Compare(format!("{} failed: {status}", script.display())));
    }
    let text = std::fs::read_to_string(&output)
        .map_err(|e| Error::Output { path: output.clone(), source: e })?;
    parse_coomm(&text)
}

/// The report of `rows` (ours first, COOMM's last) and COOMM's raw output.
pub fn report(
    rows: Vec<Optimizer3dRow>,
    coomm: Value,
    load_average: [f64; 2],
) -> Optimizers3dReport {
    let newton = rows.first().map_or(f64::NAN, |r| r.seconds);
    let theirs = rows.last().map_or(f64::NAN, |r| r.seconds);
    Optimizers3dReport {
        target_m: TARGET,
        mu_tip: SpatialReach::PAPER_MU_TIP,
        rows,
        speedup: theirs / newton,
        load_average,
        coomm,
    }
}

/// The report as a Markdown table.
pub fn markdown(r: &Optimizers3dReport) -> String {
    let [x, y, z] = r.target_m;
    let mut s = format!(
        "COOMM's journal reach ({x}, {y}, {z}) m, `coomm` arm N = 100, from α = 0; every answer evaluated in octoarm's model (J = ½ Σ ℓ α² + ½ μ_tip |r_N − r*|², μ_tip = {:e} 1/m). Load average {:.1} → {:.1}.\n\n",
        r.mu_tip, r.load_average[0], r.load_average[1]
    );
    s.push_str("| optimiser | iterations | wall time | stopped by | tip error (our model) | J (our model) | KKT residual (our model) |\n");
    s.push_str("|---|---|---|---|---|---|---|\n");
    for row in &r.rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} mm | {:.6e} m | {:.2e} |\n",
            row.name,
            row.iterations,
            if row.seconds < 1.0 {
                format!("{:.1} ms", row.seconds * 1e3)
            } else {
                format!("{:.2} s", row.seconds)
            },
            row.stopped_by,
            row.tip_error_m * 1e3,
            row.cost_m,
            row.kkt_residual
        ));
    }
    s.push_str(&format!("\nCOOMM's wall time / octoarm Newton's: {:.0}×.\n", r.speedup));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_activations_evaluate_to_the_straight_arm_cost_in_our_model() {
        let problem = problem().unwrap();
        let zero = Activations::zeros(7, 100);
        let row = evaluate(&problem, "rest", &zero, 0, 0.0, "-").unwrap();
        // The straight rest arm's tip is (0.2, 0, 0): J = ½ μ |(0.2, 0, 0) − r*|².
        let d2 = (0.2 - TARGET[0]).powi(2) + TARGET[1].powi(2) + TARGET[2].powi(2);
        assert!((row.cost_m - 0.5 * 1e5 * d2).abs() < 1e-9 * row.cost_m, "{row:?}");
        assert!((row.tip_error_m - d2.sqrt()).abs() < 1e-12);
        assert_eq!(row.activation_cost_m, 0.0);
        assert!(row.kkt_residual > 0.1, "α = 0 is not optimal: {}", row.kkt_residual);
    }

    #[test]
    fn coomms_target_frame_is_normalised_into_a_rotation_with_d3_toward_the_target() {
        // The rows COOMM's journal example builds (as its script wrote them).
        let raw = serde_json::json!({ "target_director_rows": [
            [-0.5184769726661453, -0.5661530161296989, -0.2264612064518796],
            [0.0, -0.2972592707606696, 0.743148176901674],
            [-0.488053274869637, 0.385305217002345, 0.154122086800938]
        ]});
        let q = coomm_target_frame(&raw).unwrap();
        assert!((q * q.transpose() - Matrix3::identity()).amax() < 1e-12, "{q}");
        assert!((q.determinant() - 1.0).abs() < 1e-12);
        let t = nalgebra::Vector3::new(TARGET[0] - 0.2, TARGET[1], TARGET[2]).normalize();
        assert!((q.row(2).transpose() - t).amax() < 1e-12, "d3* = {}", q.row(2));
        for rows in [
            serde_json::json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
            serde_json::json!([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]),
            serde_json::json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]),
        ] {
            let bad = serde_json::json!({ "target_director_rows": rows });
            assert!(coomm_target_frame(&bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn coomms_output_maps_onto_our_groups_by_name_and_bad_profiles_are_refused() {
        let problem = problem().unwrap();
        let names = ["tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left"];
        let profile =
            |k: usize| -> Vec<f64> { (0..100).map(|j| (k * 100 + j) as f64 / 1e3).collect() };
        let acts: serde_json::Map<String, Value> =
            names.iter().enumerate().map(|(k, n)| (n.to_string(), profile(k).into())).collect();
        let text = serde_json::json!({
            "iterations": 12, "seconds": 3.5, "first_iteration_seconds": 3.0,
            "seconds_after_first": 0.5,
            "stopped_by": "time_cap", "activations": acts,
            "coomm_static_tip_m": [0.1, 0.1, 0.0], "coomm_version": "0.1.1"
        })
        .to_string();
        let (run, raw) = parse_coomm(&text).unwrap();
        assert_eq!((run.iterations, raw["coomm_version"].as_str()), (12, Some("0.1.1")));
        let a = coomm_activations(&problem, &run).unwrap();
        for (g, group) in problem.energy().groups().iter().enumerate() {
            let k = names.iter().position(|n| *n == group.name).unwrap();
            assert_eq!(a.profile(g), profile(k), "{}", group.name);
        }
        let mut short = run.clone();
        short.activations.insert("lm3".into(), vec![0.0; 99]);
        let err = coomm_activations(&problem, &short).unwrap_err().to_string();
        assert!(err.contains("lm3") && err.contains("99"), "{err}");
        let mut missing = run;
        missing.activations.remove("om_left");
        let err = coomm_activations(&problem, &missing).unwrap_err().to_string();
        assert!(err.contains("om_left"), "{err}");
    }
}
