//! `cargo xtask bench-compare`: runs PyElastica's side in its venv
//! (`benches/pyelastica/.venv`, created from `requirements.txt` if missing), our side
//! through [`octoarm::compare`], and prints and writes the report.

use crate::paths::{default_out, workspace_root};
use muscle_energy::MuscleParameters;
use octoarm::Error;
use octoarm::compare::{
    Case, CaseResult, CompareReport, PyRun, cases, combine, dist, energy, markdown_optimizers,
    markdown_report, markdown_table, optimizer_race, parse_pyelastica, run_ours,
    static_tip_resampled,
};
use octoarm::{dynamics_sim, muscle_energy};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Environment variables that pin numba / BLAS / OpenMP to one thread.
const SINGLE_THREAD_ENV: [(&str, &str); 5] = [
    ("NUMBA_NUM_THREADS", "1"),
    ("OMP_NUM_THREADS", "1"),
    ("MKL_NUM_THREADS", "1"),
    ("OPENBLAS_NUM_THREADS", "1"),
    ("RAYON_NUM_THREADS", "1"),
];

fn compare_error(e: impl std::fmt::Display) -> Error {
    Error::Compare(e.to_string())
}

/// Command-line options of `cargo xtask bench-compare`.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchCompareArgs {
    /// Simulated time of every run, s.
    #[arg(long, default_value_t = 5.0)]
    pub final_time: f64,
    /// Time step of both simulators, s.
    #[arg(long, default_value_t = 1e-5)]
    pub dt: f64,
    /// Elements N of both arms.
    #[arg(long, default_value_t = 100)]
    pub elements: usize,
    /// PyElastica elastic law: `model` (MODEL.md's W^e, the same model as ours) or
    /// `stock` (PyElastica's own volume-conserving law and shear coefficient 27/28).
    #[arg(long, default_value = "model")]
    pub law: String,
    /// Elements of the PyElastica arm, if different from `--elements` (a refinement study;
    /// activations are resampled piecewise constant). Ours keeps `--elements`.
    #[arg(long)]
    pub pyelastica_elements: Option<usize>,
    /// Also time the optimisers (Algorithm 1 vs projected Newton) on the three targets.
    #[arg(long)]
    pub optimizers: bool,
    /// Output folder (default out/bench-compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Python interpreter to use instead of benches/pyelastica/.venv/bin/python.
    #[arg(long)]
    pub python: Option<PathBuf>,
}

/// The venv's Python, creating the venv from `requirements.txt` if it is missing.
fn ensure_venv() -> Result<PathBuf, Error> {
    let dir = workspace_root().join("benches").join("pyelastica");
    let venv = dir.join(".venv");
    let python = venv.join("bin").join("python");
    if python.exists() {
        return Ok(python);
    }
    println!("creating {} (python3 -m venv; pip install -r requirements.txt)", venv.display());
    let ok = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .map_err(compare_error)?
        .success()
        && Command::new(venv.join("bin").join("pip"))
            .args(["install", "-r"])
            .arg(dir.join("requirements.txt"))
            .status()
            .map_err(compare_error)?
            .success();
    if !ok {
        return Err(Error::Compare(format!(
            "could not set up {}; see README.md, \"Cross-check against PyElastica\"",
            venv.display()
        )));
    }
    Ok(python)
}

/// Runs `compare.py` on `cases`; returns `(warm-up s, parameters, runs)`.
fn run_pyelastica(
    python: &Path,
    cases: &[Case],
    dir: &Path,
    law: &str,
    elements: usize,
    final_time: f64,
    dt: f64,
) -> Result<(f64, Value, Vec<PyRun>), Error> {
    let input = dir.join("cases.json");
    let output = dir.join(format!("pyelastica-{law}-n{elements}.json"));
    let text = serde_json::to_string(&json!({ "cases": cases })).map_err(compare_error)?;
    std::fs::write(&input, text).map_err(|e| Error::Output { path: input.clone(), source: e })?;
    let script = workspace_root().join("benches").join("pyelastica").join("compare.py");
    let mut cmd = Command::new(python);
    cmd.arg(&script)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .args(["--law", law])
        .args(["--elements", &elements.to_string()])
        .args(["--final-time", &final_time.to_string()])
        .args(["--dt", &dt.to_string()]);
    for (k, v) in SINGLE_THREAD_ENV {
        cmd.env(k, v);
    }
    let status = cmd.status().map_err(compare_error)?;
    if !status.success() {
        return Err(Error::Compare(format!("{} failed: {status}", script.display())));
    }
    let text = std::fs::read_to_string(&output)
        .map_err(|e| Error::Output { path: output.clone(), source: e })?;
    parse_pyelastica(&text)
}

/// The 1-minute load average from /proc/loadavg (NaN where unavailable): the machine is
/// shared, and timings are only comparable at similar load.
fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// `cargo xtask bench-compare`: runs everything, prints the table, writes
/// `report.md` and `report.json` to the output folder.
pub fn run_cli(args: BenchCompareArgs) -> Result<(), Error> {
    if !matches!(args.law.as_str(), "model" | "stock") {
        return Err(Error::Compare(format!(
            "--law {:?}: allowed \"model\" or \"stock\"",
            args.law
        )));
    }
    let out = args.out.clone().unwrap_or_else(|| default_out("bench-compare"));
    std::fs::create_dir_all(&out).map_err(|e| Error::Output { path: out.clone(), source: e })?;
    let python = match &args.python {
        Some(p) => p.clone(),
        None => ensure_venv()?,
    };
    let n = args.elements;
    let py_n = args.pyelastica_elements.unwrap_or(n);
    let steps = (args.final_time / args.dt).round() as u64;
    let dynamics_sim::Damping::MassProportional { rate } = dynamics_sim::Damping::default() else {
        unreachable!("the default damping is mass-proportional")
    };
    let energy = energy(n)?;
    let load_before = load_average();
    let t0 = Instant::now();
    let cases = cases(&energy, n)?;
    println!("optimised the three reach targets in {:.2} s", t0.elapsed().as_secs_f64());

    let mut ours = Vec::new();
    for c in &cases {
        let r = run_ours(&energy, c, args.dt, steps, rate)?;
        println!(
            "  ours {:<28} {:10.0} steps/s  tip ({:.6}, {:.6}) m",
            c.name, r.steps_per_s, r.tip_position_m[0], r.tip_position_m[1]
        );
        ours.push(r);
    }
    let (warmup, py_params, py_runs) =
        run_pyelastica(&python, &cases, &out, &args.law, py_n, args.final_time, args.dt)?;
    if py_runs.len() != cases.len() {
        return Err(Error::Compare(format!(
            "PyElastica returned {} cases for {}",
            py_runs.len(),
            cases.len()
        )));
    }
    let results: Vec<CaseResult> =
        cases.iter().zip(ours).zip(py_runs).map(|((c, o), p)| combine(&c.name, o, p)).collect();
    let mut results = results;
    if py_n != n {
        for (r, c) in results.iter_mut().zip(&cases) {
            let t = static_tip_resampled(c, py_n)?;
            println!(
                "  {:<28} our static tip at N = {py_n}: ({:.6}, {:.6}) m; PyElastica N = {py_n} is {:.3} mm from it, ours N = {n} static {:.3} mm",
                c.name,
                t[0],
                t[1],
                dist(t, &r.pyelastica.tip_position_m) * 1e3,
                dist(t, &r.ours.static_tip_m) * 1e3
            );
            r.static_tip_at_pyelastica_elements_m = Some(t);
        }
    }
    let optimizers = if args.optimizers { optimizer_race(&energy)? } else { Vec::new() };
    let parameters = json!({
        "elements": n,
        "pyelastica_elements": py_n,
        "time_step_s": args.dt,
        "final_time_s": args.final_time,
        "steps": steps,
        "damping": "mass-proportional (force density −c ρA ṙ, couple density −c ρI θ̇)",
        "damping_rate_per_s": rate,
        "threads": "one each: our simulation is single-threaded; PyElastica with NUMBA/OMP/MKL/OPENBLAS_NUM_THREADS=1",
        "initial_state": "straight, at rest",
        "load_average_1min_before_and_after": [load_before, load_average()],
        "machine_cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
        "ours": {
            "length_m": energy.arm().length,
            "radius_base_m": energy.arm().radius_base,
            "radius_tip_m": energy.arm().radius_tip,
            "youngs_modulus_pa": energy.arm().youngs_modulus,
            "shear_modulus_pa": energy.arm().shear_modulus,
            "density_kg_per_m3": energy.arm().density,
            "lm_max_stress_pa": MuscleParameters::default().lm_max_stress,
            "tm_max_stress_pa": MuscleParameters::default().tm_max_stress,
            "integrator": "position Verlet, damping integrated exactly with the force over each step",
            "discretisation": "docs/model.md §4: nodal (r, θ), midpoint element strains",
            "reach_optimizer": "projected Newton, μ_tip = 1e5 1/m, tolerance 1e-8, start α = 0",
        },
        "pyelastica": py_params,
        "pyelastica_law": args.law,
    });
    let report =
        CompareReport { cases: results, parameters, pyelastica_warmup_seconds: warmup, optimizers };
    let md = markdown_report(&report);
    println!("\n{}", markdown_table(&report.cases));
    println!("PyElastica numba warm-up (excluded): {warmup:.1} s");
    if !report.optimizers.is_empty() {
        println!("\n{}", markdown_optimizers(&report.optimizers));
    }
    let md_path = out.join("report.md");
    std::fs::write(&md_path, md).map_err(|e| Error::Output { path: md_path.clone(), source: e })?;
    let json_path = out.join("report.json");
    let text = serde_json::to_string_pretty(&report).map_err(compare_error)?;
    std::fs::write(&json_path, text)
        .map_err(|e| Error::Output { path: json_path.clone(), source: e })?;
    println!("wrote {} and {}", md_path.display(), json_path.display());
    Ok(())
}
