//! `cargo xtask bench-optimizers-3d`: COOMM's forward–backward optimiser (its own Python
//! code, `benches/pyelastica/optimizers3d.py`) and ours on COOMM's journal reach, in one
//! run, every answer evaluated in our model ([`octoarm::compare::optimizers3d`]).

use crate::compare::load_average;
use crate::paths::{default_out, workspace_root};
use octoarm::Error;
use octoarm::compare::optimizers3d::{
    coomm_activations, coomm_target_frame, evaluate, markdown, ours_forward_backward, ours_newton,
    ours_newton_on_coomm_weights, problem, report, run_coomm,
};
use std::path::PathBuf;

/// Command-line options of `cargo xtask bench-optimizers-3d`.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// Wall-time cap of COOMM's optimiser, s (a full run takes 85 s or more: 56,587
    /// iterations at ≈ 1.5 ms on a quiet core).
    #[arg(long, default_value_t = 120.0)]
    pub time_cap: f64,
    /// Iteration cap of COOMM's optimiser (its example's 100,000).
    #[arg(long, default_value_t = 100_000)]
    pub max_iterations: usize,
    /// Iterations of our forward–backward sweep with COOMM's η (0: skip it).
    #[arg(long, default_value_t = 20_000)]
    pub forward_backward_iterations: usize,
    /// Output folder (default out/bench-optimizers-3d).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Python with PyElastica and COOMM 0.1.1 (default benches/pyelastica/.venv/bin/python,
    /// which `cargo xtask bench-compare` creates).
    #[arg(long)]
    pub python: Option<PathBuf>,
}

/// Runs both sides, prints the table and writes `report.md` and `report.json`.
pub fn run(args: Args) -> Result<(), Error> {
    if !(args.time_cap.is_finite() && args.time_cap > 0.0) {
        return Err(Error::Compare(format!(
            "--time-cap {}: allowed a finite number of seconds > 0",
            args.time_cap
        )));
    }
    let dir = workspace_root().join("benches").join("pyelastica");
    let python =
        args.python.clone().unwrap_or_else(|| dir.join(".venv").join("bin").join("python"));
    if !python.exists() {
        return Err(Error::Compare(format!(
            "no Python at {}: run `cargo xtask bench-compare` once to create the venv (then pip install coomm==0.1.1 --no-deps), or pass --python",
            python.display()
        )));
    }
    let out = args.out.clone().unwrap_or_else(|| default_out("bench-optimizers-3d"));
    std::fs::create_dir_all(&out).map_err(|e| Error::Output { path: out.clone(), source: e })?;
    let load_before = load_average();
    let problem = problem()?;
    let mut rows = vec![ours_newton(&problem)?];
    println!("octoarm Newton: {:.1} ms", rows[0].seconds * 1e3);
    if args.forward_backward_iterations > 0 {
        rows.push(ours_forward_backward(&problem, args.forward_backward_iterations)?);
        println!("octoarm forward–backward: {:.2} s", rows[1].seconds);
    }
    println!(
        "COOMM's forward–backward (capped at {} s, {} iterations) …",
        args.time_cap, args.max_iterations
    );
    let (run, raw) =
        run_coomm(&python, &dir.join("optimizers3d.py"), &out, args.max_iterations, args.time_cap)?;
    rows.push(ours_newton_on_coomm_weights(&problem, coomm_target_frame(&raw)?)?);
    let activations = coomm_activations(&problem, &run)?;
    rows.push(evaluate(
        &problem,
        "COOMM 0.1.1 ForwardBackwardMuscle (its cost, η = 1e-8), Python + numba; time without the first iteration (numba's compilation)",
        &activations,
        run.iterations,
        run.seconds_after_first,
        &run.stopped_by,
    )?);
    let r = report(rows, raw, [load_before, load_average()]);
    let text = markdown(&r);
    println!("{text}");
    let md = out.join("report.md");
    std::fs::write(&md, &text).map_err(|e| Error::Output { path: md.clone(), source: e })?;
    let json = out.join("report.json");
    let body = serde_json::to_string_pretty(&r).map_err(|e| Error::Compare(e.to_string()))?;
    std::fs::write(&json, body).map_err(|e| Error::Output { path: json.clone(), source: e })?;
    println!("wrote {} and {}", md.display(), json.display());
    Ok(())
}
