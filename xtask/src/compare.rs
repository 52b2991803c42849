//! `cargo xtask bench-compare`: runs PyElastica's side in its venv
//! (`benches/pyelastica/.venv`, created from `requirements.txt` if missing), our side
//! through [`octoarm::compare`], and prints and writes the report.

use crate::paths::{default_out, workspace_root};
use muscle_energy::MuscleParameters;
use octoarm::Error;
use octoarm::compare::spatial::{
    SpatialCase, SpatialCompareReport, SpatialPyRun, combine_spatial, dist3, markdown_spatial,
    markdown_spatial_report, parse_pyelastica_spatial, run_ours_spatial, spatial_cases,
    spatial_energy, static_tip_resampled_spatial,
};
use octoarm::compare::{
    Case, CaseResult, CompareReport, PyRun, SINGLE_THREAD_ENV, cases, combine, dist, energy,
    markdown_optimizers, markdown_report, markdown_table, optimizer_race, parse_pyelastica,
    run_ours, static_tip_resampled,
};
use octoarm::{dynamics_sim, muscle_energy};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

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
    /// PyElastica elastic law: `model` (docs/model.md's W^e, the same model as ours) or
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
    /// The arm in 3D instead (COOMM's arm, seven groups): ours against PyElastica with our
    /// energy on three cases, and against PyElastica + COOMM 0.1.1's own muscles and drag on
    /// the first.
    #[arg(long)]
    pub spatial: bool,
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
    println!(
        "creating {} (python3 -m venv; pip install -r requirements.txt; coomm 0.1.1 --no-deps)",
        venv.display()
    );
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
            .success()
        // COOMM 0.1.1 declares Python < 3.11 and would pull an older PyElastica; it runs on
        // 3.11 beside PyElastica 1.0, its other needs are in requirements.txt.
        && Command::new(venv.join("bin").join("pip"))
            .args(["install", "--no-deps", "--ignore-requires-python", "coomm==0.1.1"])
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

/// What every PyElastica run shares: elements `N`, final time (s), time step (s).
#[derive(Clone, Copy)]
struct Run {
    elements: usize,
    final_time: f64,
    dt: f64,
}

/// Runs `benches/pyelastica/<script>` on `cases` (written as `dir/cases-<output>`) with
/// `flags` and `run`'s, one thread, and returns the text of its output file `dir/<output>`.
fn run_script(
    python: &Path,
    script: &str,
    cases: Value,
    dir: &Path,
    output: &str,
    flags: &[(&str, &str)],
    run: Run,
) -> Result<String, Error> {
    let input_path = dir.join(format!("cases-{output}"));
    let output = dir.join(output);
    let text = serde_json::to_string(&json!({ "cases": cases })).map_err(compare_error)?;
    std::fs::write(&input_path, text)
        .map_err(|e| Error::Output { path: input_path.clone(), source: e })?;
    let script = workspace_root().join("benches").join("pyelastica").join(script);
    let mut cmd = Command::new(python);
    cmd.arg(&script).arg("--input").arg(&input_path).arg("--output").arg(&output);
    for (flag, value) in flags {
        cmd.arg(flag).arg(value);
    }
    cmd.args(["--elements", &run.elements.to_string()])
        .args(["--final-time", &run.final_time.to_string()])
        .args(["--dt", &run.dt.to_string()]);
    for (k, v) in SINGLE_THREAD_ENV {
        cmd.env(k, v);
    }
    let status = cmd.status().map_err(compare_error)?;
    if !status.success() {
        return Err(Error::Compare(format!("{} failed: {status}", script.display())));
    }
    std::fs::read_to_string(&output).map_err(|e| Error::Output { path: output.clone(), source: e })
}

/// Runs `compare.py` on `cases` with elastic law `law`; returns `(warm-up s, parameters, runs)`.
fn run_pyelastica(
    python: &Path,
    cases: &[Case],
    dir: &Path,
    law: &str,
    run: Run,
) -> Result<(f64, Value, Vec<PyRun>), Error> {
    let output = format!("pyelastica-{law}-n{}.json", run.elements);
    let cases = serde_json::to_value(cases).map_err(compare_error)?;
    parse_pyelastica(&run_script(
        python,
        "compare.py",
        cases,
        dir,
        &output,
        &[("--law", law)],
        run,
    )?)
}

/// Runs `compare3d.py` on `cases` with `--muscles muscles --drag drag --law law`; returns
/// `(warm-up s, parameters, runs)`.
fn run_pyelastica_spatial(
    python: &Path,
    cases: &[SpatialCase],
    dir: &Path,
    [muscles, drag, law]: [&str; 3],
    run: Run,
) -> Result<(f64, Value, Vec<SpatialPyRun>), Error> {
    let output = format!("pyelastica3d-{muscles}-{law}-drag-{drag}-n{}.json", run.elements);
    let cases = serde_json::to_value(cases).map_err(compare_error)?;
    let flags = [("--muscles", muscles), ("--drag", drag), ("--law", law)];
    parse_pyelastica_spatial(&run_script(python, "compare3d.py", cases, dir, &output, &flags, run)?)
}

/// The 1-minute load average from /proc/loadavg (NaN where unavailable): the machine is
/// shared, and timings are only comparable at similar load.
pub(crate) fn load_average() -> f64 {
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
    if args.spatial {
        return run_spatial_cli(args);
    }
    let (out, python) = out_and_python(&args)?;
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
    let run = Run { elements: py_n, final_time: args.final_time, dt: args.dt };
    let (warmup, py_params, py_runs) = run_pyelastica(&python, &cases, &out, &args.law, run)?;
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
    write_report(&out, &md, &report)
}

/// The output folder (created) and the Python interpreter (the venv set up if needed).
fn out_and_python(args: &BenchCompareArgs) -> Result<(PathBuf, PathBuf), Error> {
    let out = args.out.clone().unwrap_or_else(|| default_out("bench-compare"));
    std::fs::create_dir_all(&out).map_err(|e| Error::Output { path: out.clone(), source: e })?;
    let python = match &args.python {
        Some(p) => p.clone(),
        None => ensure_venv()?,
    };
    Ok((out, python))
}

/// Writes `report.md` (`md`) and `report.json` (`report`) to `out`.
fn write_report(out: &Path, md: &str, report: &impl serde::Serialize) -> Result<(), Error> {
    let md_path = out.join("report.md");
    std::fs::write(&md_path, md).map_err(|e| Error::Output { path: md_path.clone(), source: e })?;
    let json_path = out.join("report.json");
    let text = serde_json::to_string_pretty(report).map_err(compare_error)?;
    std::fs::write(&json_path, text)
        .map_err(|e| Error::Output { path: json_path.clone(), source: e })?;
    println!("wrote {} and {}", md_path.display(), json_path.display());
    Ok(())
}

/// `cargo xtask bench-compare --spatial`: the arm in 3D (see [`octoarm::compare::spatial`]).
fn run_spatial_cli(args: BenchCompareArgs) -> Result<(), Error> {
    if args.optimizers {
        return Err(Error::Compare(
            "--optimizers is for the planar comparison; the 3D optimisers' is `cargo xtask bench-optimizers-3d`".into(),
        ));
    }
    let (out, python) = out_and_python(&args)?;
    let n = args.elements;
    let steps = (args.final_time / args.dt).round() as u64;
    // The default damping, mass-proportional on both velocities: compare3d.py's damper.
    let damping = octoarm::dynamics_sim::spatial::SpatialDamping::default();
    let energy = spatial_energy(n)?;
    let load_before = load_average();
    let t0 = Instant::now();
    let cases = spatial_cases(&energy)?;
    println!("optimised COOMM's journal reach in {:.3} s", t0.elapsed().as_secs_f64());
    let mut ours = Vec::new();
    for c in &cases {
        let r = run_ours_spatial(&energy, c, args.dt, steps, damping, false)?;
        println!(
            "  ours {:<32} {:8.2} µs/step  tip {:.6?} m",
            c.name, r.us_per_step, r.tip_position_m
        );
        ours.push(r);
    }
    let ours_drag = run_ours_spatial(&energy, &cases[0], args.dt, steps, damping, true)?;
    println!(
        "  ours {:<32} {:8.2} µs/step  tip {:.6?} m (COOMM's drag)",
        cases[0].name, ours_drag.us_per_step, ours_drag.tip_position_m
    );
    let py_n = args.pyelastica_elements.unwrap_or(n);
    let run = |cases: &[SpatialCase], flags, elements| {
        let run = Run { elements, final_time: args.final_time, dt: args.dt };
        run_pyelastica_spatial(&python, cases, &out, flags, run)
    };
    let (warm_ours, params_ours, py) = run(&cases, ["ours", "off", &args.law], py_n)?;
    let (warm_coomm, params_coomm, coomm) = run(&cases[..1], ["coomm", "coomm", "stock"], n)?;
    if py.len() != cases.len() || coomm.len() != 1 {
        return Err(Error::Compare(format!(
            "compare3d.py returned {} and {} cases for {} and 1",
            py.len(),
            coomm.len(),
            cases.len()
        )));
    }
    let mut coomm = coomm.into_iter().map(|c| (ours_drag.clone(), c));
    let mut results: Vec<_> =
        ours.into_iter().zip(py).map(|(o, p)| combine_spatial(o, p, coomm.next())).collect();
    if py_n != n {
        for (r, c) in results.iter_mut().zip(&cases) {
            let t = static_tip_resampled_spatial(c, py_n)?;
            println!(
                "  {:<32} our static tip at N = {py_n}: {t:.6?} m; PyElastica N = {py_n} is {:.3} mm from it, ours N = {n} static {:.3} mm",
                c.name,
                dist3(t, &r.pyelastica.tip_position_m) * 1e3,
                dist3(t, &r.ours.static_tip_m) * 1e3
            );
            r.static_tip_at_pyelastica_elements_m = Some(t);
        }
    }
    let parameters = json!({
        "elements": n,
        "pyelastica_elements": py_n,
        "time_step_s": args.dt,
        "final_time_s": args.final_time,
        "steps": steps,
        "damping": "mass-proportional on the translational and the angular velocity (both sides)",
        "damping_rates_per_s": [damping.translational, damping.bending, damping.twist],
        "threads": "one each: our simulation is single-threaded; PyElastica with NUMBA/OMP/MKL/OPENBLAS_NUM_THREADS=1",
        "initial_state": "straight along +x, at rest",
        "load_average_1min_before_and_after": [load_before, load_average()],
        "ours": {
            "preset": "coomm",
            "arm": format!("{:?}", energy.arm()),
            "groups": energy.groups().iter().map(|g| g.name).collect::<Vec<_>>(),
            "integrator": "Lie-group position Verlet, exact free rotation, exact damped kick",
            "reach_optimizer": "projected Newton, exact Hessian, μ_tip = 1e5 1/m, from α = 0",
        },
        "pyelastica_our_energy": params_ours,
        "pyelastica_coomm": params_coomm,
        "pyelastica_law": args.law,
    });
    let report = SpatialCompareReport {
        cases: results,
        parameters,
        pyelastica_warmup_seconds: vec![warm_ours, warm_coomm],
    };
    println!("\n{}", markdown_spatial(&report.cases));
    write_report(&out, &markdown_spatial_report(&report), &report)
}
