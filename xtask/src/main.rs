//! `cargo xtask`: the command line of octoarm. Parses arguments, calls the library
//! (the `octoarm` crate), shows progress and prints the results.

mod compare;
mod optimizers3d;
mod paths;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use octoarm::bilevel_opt::Method;
use octoarm::run::{Observer, RunOptions, Shard, TaskReport, WorkspaceSummary};
use octoarm::scenario::{SpatialGraspScenario, SpatialReachScenario, StaticsScenario};
use octoarm::{Error, Scenario, io};
use paths::{default_out, default_scenario};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "octoarm: muscle-actuated octopus arm — statics, optimal activations, dynamics"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Common {
    /// Scenario file (TOML; see docs/scenarios.md).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print nothing but errors (no progress bars, no result table).
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct TaskArgs {
    #[command(flatten)]
    common: Common,
    /// Optimise only: no simulation.
    #[arg(long)]
    statics_only: bool,
    /// Optimiser: `projected-newton` (default) or `forward-backward` (the paper's Algorithm 1).
    #[arg(long)]
    method: Option<Method>,
    /// Largest recording the simulation may make, GiB (a finite number ≥ 0).
    #[arg(long, default_value_t = 2.0, value_parser = non_negative_gib, allow_negative_numbers = true)]
    max_recording_gib: f64,
}

/// Parses `--max-recording-gib`: a finite number of GiB ≥ 0.
fn non_negative_gib(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} GiB: allowed a finite number ≥ 0")),
        Err(e) => Err(format!("{text:?}: {e}; allowed a finite number ≥ 0 (GiB)")),
    }
}

#[derive(Subcommand)]
enum Command {
    /// Static equilibrium of the arm for given activations (default scenarios/statics.toml → out/statics).
    Statics(Common),
    /// Reach targets in turn: optimise, then simulate (default scenarios/reach.toml → out/reach).
    Reach(TaskArgs),
    /// Grasp a sphere: optimise, then simulate (default scenarios/grasp.toml → out/grasp).
    Grasp(TaskArgs),
    /// Simulate a 3D arm under given activations and switches (default
    /// scenarios/simulate-3d.toml → out/simulate).
    Simulate(TaskArgs),
    /// Follow a target moving on a circle, re-planning the reach while the arm moves
    /// (default scenarios/track.toml → out/track).
    Track(Common),
    /// Cross-check against PyElastica: same arm, activations, Δt and N in both (→ out/bench-compare).
    BenchCompare(compare::BenchCompareArgs),
    /// COOMM's optimiser (its Python code) and ours side by side on its journal reach
    /// (→ out/bench-optimizers-3d).
    #[command(name = "bench-optimizers-3d")]
    BenchOptimizers3d(optimizers3d::Args),
    /// Map the reachable workspace: the optimal reach of every target of a grid
    /// (default scenarios/workspace.toml → out/workspace).
    Workspace {
        #[command(flatten)]
        common: Common,
        /// Run only the I-th of N disjoint parts of the grid (rows r with r mod N = I), e.g. 0/4.
        #[arg(long, default_value = "0/1")]
        shard: Shard,
    },
    /// The live viewer: a local page where a click or drag sets the target and the arm
    /// re-plans and moves (default scenarios/reach.toml; docs/viewer.md).
    Serve {
        /// Port to listen on (0: any free port).
        #[arg(long, default_value_t = 8080)]
        port: u16,
        /// Address to bind (127.0.0.1: this machine only).
        #[arg(long, default_value = "127.0.0.1")]
        bind: String,
        /// Scenario file (a reach or grasp; its arm, muscles, damping, optimiser and Δt).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// A workspace map to draw under the arm (default out/workspace/workspace.csv, if it exists).
        #[arg(long)]
        map: Option<PathBuf>,
    },
    /// Join the shards written by `workspace --shard I/N` into one map.
    WorkspaceMerge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default out/workspace).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
}

fn print_workspace3d(
    s: &octoarm::run::SpatialWorkspaceSummary,
    files: usize,
    out: &Path,
    quiet: bool,
) -> ExitCode {
    if !quiet {
        println!(
            "3D workspace: {} targets on the shell of radius {} m (shard {}/{}), {} converged, {} reachable within {:.1} mm: {:.5} of {:.5} m² in {:.2} s ({} threads)",
            s.targets,
            s.shell.radius,
            s.shard.index,
            s.shard.count,
            s.converged,
            s.reachable,
            s.reach_tolerance_m * 1e3,
            s.reachable_area_m2,
            s.area_m2,
            s.seconds,
            s.threads
        );
        println!("wrote {files} files to {}", out.display());
    }
    ExitCode::SUCCESS
}

fn print_workspace(s: &WorkspaceSummary, files: usize, out: &Path) {
    println!(
        "workspace: {} targets (shard {}/{}), {} converged, {} reachable within {:.1} mm: {:.5} m²",
        s.targets,
        s.shard.index,
        s.shard.count,
        s.converged,
        s.reachable,
        s.reach_tolerance_m * 1e3,
        s.reachable_area_m2
    );
    println!(
        "  {:.2} s of optimisation on {} threads, peak memory {:.1} MiB; wrote {files} files to {}",
        s.seconds,
        s.threads,
        s.peak_memory_bytes as f64 / (1u64 << 20) as f64,
        out.display()
    );
}

struct Bars {
    bar: Option<ProgressBar>,
    show: bool,
    stop: Arc<AtomicBool>,
}

impl Observer for Bars {
    fn begin(&mut self, stage: &str, total: u64) {
        if self.show {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stdout());
            let style = ProgressStyle::with_template(
                "{prefix:>11} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
            )
            .expect("a valid template")
            .progress_chars("=> ");
            bar.set_style(style);
            bar.set_prefix(stage.to_string());
            self.bar = Some(bar);
        }
    }
    fn advance(&mut self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        }
    }
    fn end(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Targets up to which the console lists each one; above, it prints counts and quantiles.
const LISTED_TARGETS: usize = 20;

/// `"median …, 90 % …, worst …"` of `values` (in `unit`), or `"–"` if there are none.
fn quantiles(values: &mut [f64], unit: &str) -> String {
    if values.is_empty() {
        return "–".into();
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[(q * (values.len() - 1) as f64).round() as usize];
    format!(
        "median {:.3e} {unit}, 90 % {:.3e} {unit}, worst {:.3e} {unit}",
        at(0.5),
        at(0.9),
        at(1.0)
    )
}

/// The per-target table as counts and quantiles, for many targets.
fn print_target_summary(s: &octoarm::run::Summary) {
    let n = s.solutions.len();
    let converged = s.solutions.iter().filter(|x| x.optimizer.converged).count();
    println!("{n} targets; the optimiser converged on {converged}");
    let mut static_err: Vec<f64> = s.solutions.iter().filter_map(|x| x.static_tip_error).collect();
    println!("  static tip error: {}", quantiles(&mut static_err, "m"));
    let mut opt: Vec<f64> = s.solutions.iter().map(|x| x.optimizer.seconds * 1e3).collect();
    println!("  optimiser time: {}", quantiles(&mut opt, "ms"));
    if let Some(sim) = &s.simulation {
        let mut err = sim.settled_tip_error.clone();
        println!("  simulated tip error before each switch: {}", quantiles(&mut err, "m"));
        let mut settle: Vec<f64> = sim.settling_time.iter().flatten().copied().collect();
        println!(
            "  settled on {} of {n}; settling time: {}",
            settle.len(),
            quantiles(&mut settle, "s")
        );
    }
}

fn print_report(o: &TaskReport, files: usize, out: &Path) {
    let s = &o.summary;
    println!("{}: {}", s.task, s.status);
    if s.solutions.len() > LISTED_TARGETS {
        print_target_summary(s);
    } else {
        print_target_table(s);
    }
    print_plan(s);
    print_simulation(s);
    let t = &s.timing;
    let plan = s.plan.as_ref().map_or(String::new(), |p| format!(", plan {:.3} s", p.seconds));
    println!(
        "wall time: optimisation {:.3} s{plan}, simulation {:.3} s, outputs {:.3} s",
        t.optimization_seconds, t.simulation_seconds, t.output_seconds
    );
    println!("wrote {files} files to {}", out.display());
}

fn print_target_table(s: &octoarm::run::Summary) {
    println!(
        "{:>6} {:>18} {:>14} {:>14} {:>12} {:>6} {:>10} {:>11}",
        "target",
        "position (m)",
        "static err (m)",
        "sim. err (m)",
        "settle (s)",
        "iters",
        "opt (ms)",
        "J (m)"
    );
    for (k, sol) in s.solutions.iter().enumerate() {
        let pos = sol.target.map_or("grasp".to_string(), |t| format!("({:.3}, {:.3})", t[0], t[1]));
        let static_err = sol.static_tip_error.map_or("–".to_string(), |e| format!("{e:.3e}"));
        let (sim_err, settle) = match &s.simulation {
            Some(sim) => (
                sim.settled_tip_error.get(k).map_or("–".into(), |e| format!("{e:.3e}")),
                sim.settling_time
                    .get(k)
                    .copied()
                    .flatten()
                    .map_or("not settled".into(), |t| format!("{t:.2}")),
            ),
            None => ("–".into(), "–".into()),
        };
        println!(
            "{:>6} {:>18} {:>14} {:>14} {:>12} {:>6} {:>10.2} {:>11.4e}{}",
            k + 1,
            pos,
            static_err,
            sim_err,
            settle,
            sol.optimizer.iterations,
            sol.optimizer.seconds * 1e3,
            sol.cost.total,
            if sol.optimizer.converged { "" } else { "  (not converged)" }
        );
        if let (Some(c), Some(p)) = (sol.contact_fraction, sol.max_penetration) {
            println!(
                "       static grasp: contact fraction {c:.3}, max penetration {p:.2e} m, wrap angle {:.1}°",
                sol.wrap_angle.unwrap_or(0.0).to_degrees()
            );
        }
    }
}

fn print_plan(s: &octoarm::run::Summary) {
    let Some(plan) = &s.plan else { return };
    let count = |kind| plan.stages.iter().filter(|st| st.kind == kind).count();
    println!(
        "plan: {} reach and {} wrap stages, settled by t = {:.2} s; static gap to the object along the plan ≥ {:.2e} m{}",
        count("reach"),
        count("wrap"),
        plan.final_time,
        plan.min_static_gap,
        if plan.clears_statically { "" } else { " (the contact-free statics would enter it)" }
    );
}

fn print_simulation(s: &octoarm::run::Summary) {
    if let Some(sim) = &s.simulation {
        let monotone = sim.energy_monotone.iter().filter(|&&m| m).count();
        println!(
            "simulation: {} steps of {:.0e} s to t = {:.3} s; H non-increasing in {monotone} of {} intervals",
            sim.steps,
            sim.dt,
            sim.time_reached,
            sim.energy_monotone.len()
        );
        if let (Some(c), Some(p)) = (sim.final_contact_fraction, sim.max_penetration) {
            let k =
                s.parameters.task.get("contact_stiffness").and_then(|v| v.as_f64()).unwrap_or(0.0);
            let how = if k > 0.0 {
                format!("the object pushes back through a penalty contact of stiffness {k:e} N/m²")
            } else {
                "the object is not in the simulation (contact_stiffness = 0)".to_string()
            };
            println!(
                "simulated grasp: final contact fraction {c:.3}, max penetration {p:.2e} m ({how})"
            );
            if let Some(e) = sim.settled_shape_error {
                println!(
                    "simulated grasp: every node within {e:.2e} m of the static grasp at the end"
                );
            }
        }
    }
}

/// Progress bars (unless `quiet` or not on a terminal) that also carry Ctrl-C: the first
/// asks the run to stop (it writes its honest partial outputs), a second exits at once.
fn interruptible_bars(quiet: bool) -> Bars {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A failure to install the handler leaves Ctrl-C's default.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    Bars { bar: None, show: !quiet && std::io::stdout().is_terminal(), stop }
}

/// Exit code 130 (as for SIGINT) when Ctrl-C stopped the run, after the honest partial
/// outputs are written, so that scripts and job arrays see the interruption.
fn exit_code(
    failure: Option<octoarm::dynamics_sim::SimError>,
    bars: &Bars,
    out: PathBuf,
) -> Result<ExitCode, Error> {
    match failure {
        Some(source) => Err(Error::SimulationFailed { out, source }),
        None if bars.stop_requested() => Ok(ExitCode::from(130)),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Runs a reach or grasp.
fn run_task(kind: &'static str, args: TaskArgs) -> Result<ExitCode, Error> {
    let name = if kind == "simulate" { "simulate-3d" } else { kind };
    let path = args.common.scenario.unwrap_or_else(|| default_scenario(name));
    let out = args.common.out.unwrap_or_else(|| default_out(kind));
    let quiet = args.common.quiet;
    if kind == "reach"
        && let Some(mut scenario) = SpatialReachScenario::load_if_spatial(&path)?
    {
        let options = run_options(args.statics_only, args.max_recording_gib);
        return reach3d(&mut scenario, args.method, &options, quiet, &path, &out);
    }
    if kind == "grasp"
        && let Some(mut scenario) = SpatialGraspScenario::load_if_spatial(&path)?
    {
        let options = run_options(args.statics_only, args.max_recording_gib);
        return grasp3d(&mut scenario, args.method, &options, quiet, &path, &out);
    }
    let mut scenario = match StaticsScenario::load(&path)? {
        StaticsScenario::Planar(_) if kind == "simulate" => {
            return Err(Error::Simulation(octoarm::dynamics_sim::SimError::Parameter {
                field: "arm.dimension",
                value: "2".into(),
                allowed: "3 for cargo xtask simulate (a planar scenario runs with cargo xtask reach or grasp)",
            }));
        }
        StaticsScenario::Planar(scenario) => scenario,
        StaticsScenario::Spatial(scenario) => {
            return run_spatial(kind, &scenario, &path, out, quiet, args.max_recording_gib);
        }
    };
    if let Some(method) = args.method {
        scenario.set_method(method);
    }
    let mut bars = interruptible_bars(quiet);
    let options = run_options(args.statics_only, args.max_recording_gib);
    let mut report = octoarm::run::task(kind, &scenario, &options, &mut bars)?;
    let files = io::write_task(&out, &mut report)?;
    if !quiet {
        println!("scenario {}", path.display());
        print_report(&report, files.len(), &out);
    }
    exit_code(report.failure, &bars, out)
}

/// Runs a 3D reach scenario: the optimisation, then (without `--statics-only`) the
/// simulation of the optima.
fn reach3d(
    scenario: &mut SpatialReachScenario,
    method: Option<Method>,
    options: &RunOptions,
    quiet: bool,
    path: &Path,
    out: &Path,
) -> Result<ExitCode, Error> {
    if let Some(method) = method {
        scenario.set_method(method);
    }
    let mut bars = interruptible_bars(quiet);
    let (s, files) = io::write_reach3d(scenario, options, &mut bars, out)?;
    if !quiet {
        println!("scenario {} (3D, preset {})", path.display(), scenario.preset.name());
        println!("reach: {}", s.status);
        println!(
            "{:>6} {:>26} {:>11} {:>12} {:>6} {:>6} {:>9} {:>9}",
            "target", "position (m)", "tip error", "J (m)", "iters", "evals", "KKT", "time"
        );
        for (k, x) in s.solutions.iter().enumerate() {
            let [tx, ty, tz] = x.target;
            println!(
                "{:>6} {:>26} {:>8.3} mm {:>12.6e} {:>6} {:>6} {:>9.2e} {:>6.1} ms{}",
                k + 1,
                format!("({tx:.3}, {ty:.3}, {tz:.3})"),
                x.static_tip_error * 1e3,
                x.cost.total,
                x.optimizer.iterations,
                x.optimizer.evaluations,
                x.optimizer.kkt_residual,
                x.optimizer.seconds * 1e3,
                if x.optimizer.converged { "" } else { "  (not converged)" }
            );
        }
        if let Some(sim) = &s.simulation {
            println!(
                "simulation: {} steps of {:.0e} s to t = {:.3} s in {:.2} s, ramp {} s",
                sim.steps, sim.dt, sim.time_reached, sim.seconds, sim.ramp
            );
            for (k, tip) in sim.tip_before_switch.iter().enumerate() {
                println!(
                    "  target {} from t = {:.2} s: tip before the next switch ({:.5}, {:.5}, {:.5}) m, {:.3} mm from the target, {:.3} mm from its statics; settled (1 mm) after {}; H non-increasing: {}",
                    k + 1,
                    sim.switch_times[k],
                    tip[0],
                    tip[1],
                    tip[2],
                    sim.tip_error[k] * 1e3,
                    sim.settled_tip_error[k] * 1e3,
                    sim.settling_time[k].map_or("never".into(), |t| format!("{t:.2} s")),
                    sim.energy_monotone[k]
                );
            }
        }
        println!(
            "wall time: optimisation {:.3} s, simulation {:.3} s",
            s.optimization_seconds,
            s.simulation.as_ref().map_or(0.0, |sim| sim.seconds)
        );
        println!("wrote {} files to {}", files.len(), out.display());
    }
    match s.simulation.as_ref().and_then(|sim| sim.failure.as_ref()) {
        Some(failure) => {
            eprintln!("the simulation failed (files in {}): {failure}", out.display());
            Ok(ExitCode::FAILURE)
        }
        None if bars.stop_requested() => Ok(ExitCode::from(130)),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Runs a 3D grasp scenario: the optimisation, then (without `--statics-only`) the plan
/// and the simulation with the cylinder.
fn grasp3d(
    scenario: &mut SpatialGraspScenario,
    method: Option<Method>,
    options: &RunOptions,
    quiet: bool,
    path: &Path,
    out: &Path,
) -> Result<ExitCode, Error> {
    if let Some(method) = method {
        scenario.set_method(method);
    }
    let mut bars = interruptible_bars(quiet);
    let (s, files) = io::write_grasp3d(scenario, options, &mut bars, out)?;
    if !quiet {
        let o = &s.object;
        println!("scenario {} (3D, preset {})", path.display(), scenario.preset.name());
        println!("grasp: {}", s.status);
        println!(
            "object: cylinder at ({:.3}, {:.3}, {:.3}) m, axis ({:.3}, {:.3}, {:.3}), radius {} m, length {} m, contact stiffness {} N/m²",
            o.center[0],
            o.center[1],
            o.center[2],
            o.axis[0],
            o.axis[1],
            o.axis[2],
            o.radius,
            o.length,
            o.contact_stiffness
        );
        let x = &s.solutions[0];
        let d = &x.diagnostics;
        println!(
            "static grasp: J = {:.6e} m, {} iterations, KKT {:.2e}, {:.1} ms{}; contact fraction {:.3}, max penetration {:.2e} m, wrap angle {:.1}°",
            x.cost.total,
            x.optimizer.iterations,
            x.optimizer.kkt_residual,
            x.optimizer.seconds * 1e3,
            if x.optimizer.converged { "" } else { " (not converged)" },
            d.contact_fraction,
            d.max_penetration,
            d.wrap_angle.to_degrees()
        );
        if let Some(plan) = &s.plan {
            println!(
                "plan: {} stages ({} reach), first contact at s = {:.3} m, {:.2} s; smallest static gap {:.2e} m ({}), gap at rest {:.2e} m, built in {:.2} s",
                plan.stages.len(),
                plan.stages.iter().filter(|st| st.kind == "reach").count(),
                plan.first_contact,
                plan.final_time,
                plan.min_static_gap,
                if plan.clears_statically { "clears" } else { "cuts the object" },
                plan.rest_gap,
                plan.seconds
            );
        }
        if let Some(sim) = &s.simulation {
            println!(
                "simulation: {} steps of {:.0e} s to t = {:.3} s in {:.2} s; final contact fraction {:.3}, max penetration over the motion {:.2e} m, tip {:.2e} m and every node within {:.2e} m of the static grasp; H non-increasing in every hold: {}",
                sim.steps,
                sim.dt,
                sim.time_reached,
                sim.seconds,
                sim.final_contact_fraction,
                sim.max_penetration,
                sim.settled_tip_error,
                sim.settled_shape_error,
                sim.energy_monotone.iter().all(|m| *m)
            );
        }
        println!(
            "wall time: optimisation {:.3} s, plan {:.3} s, simulation {:.3} s",
            s.optimization_seconds,
            s.plan.as_ref().map_or(0.0, |p| p.seconds),
            s.simulation.as_ref().map_or(0.0, |sim| sim.seconds)
        );
        println!("wrote {} files to {}", files.len(), out.display());
    }
    match s.simulation.as_ref().and_then(|sim| sim.failure.as_ref()) {
        Some(failure) => {
            eprintln!("the simulation failed (files in {}): {failure}", out.display());
            Ok(ExitCode::FAILURE)
        }
        None if bars.stop_requested() => Ok(ExitCode::from(130)),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Runs a tracking scenario.
fn run_track(args: Common) -> Result<ExitCode, Error> {
    let path = args.scenario.unwrap_or_else(|| default_scenario("track"));
    let out = args.out.unwrap_or_else(|| default_out("track"));
    let scenario = Scenario::load(&path)?;
    let mut bars = interruptible_bars(args.quiet);
    let mut report = octoarm::run::track(&scenario, &RunOptions::default(), &mut bars)?;
    let files = io::write_track(&out, &mut report)?;
    if !args.quiet {
        let s = &report.summary;
        println!("scenario {}", path.display());
        println!(
            "track: {}; target on a circle of {} m about ({}, {}) m, {} s per lap",
            s.status, s.path.radius, s.path.center[0], s.path.center[1], s.path.period
        );
        let line = |name: &str, t: &octoarm::run::TrackingSummary| {
            println!(
                "  {name:<17} tip to target over t ∈ [{:.1}, {:.1}] s: mean {:.2e} m, median {:.2e} m, 95 % {:.2e} m, worst {:.2e} m; {} re-plans ({} failed, {} not converged), {:.2} ms each (max {:.2})",
                t.window[0],
                t.window[1],
                t.mean_error,
                t.median_error,
                t.p95_error,
                t.worst_error,
                t.replans,
                t.failed_replans,
                t.unconverged_replans,
                1e3 * t.replan_seconds[0],
                1e3 * t.replan_seconds[1]
            )
        };
        line("moving target:", &s.tracking);
        if let Some(h) = &s.held_still {
            line("held still:", h);
        }
        let sim = &s.simulation;
        println!(
            "simulation: {} steps of {:.0e} s to t = {:.3} s, re-planned every {} steps; H non-increasing in {} of {} intervals",
            sim.steps,
            sim.dt,
            sim.time_reached,
            sim.steps_per_replan,
            sim.energy_monotone_intervals,
            sim.intervals
        );
        let t = &s.timing;
        println!(
            "wall time: re-planning {:.3} s, simulation {:.3} s, outputs {:.3} s",
            t.optimization_seconds, t.simulation_seconds, t.output_seconds
        );
        println!("wrote {} files to {}", files.len(), out.display());
    }
    exit_code(report.failure, &bars, out)
}

/// The run options of `--statics-only` and `--max-recording-gib` (GiB).
fn run_options(statics_only: bool, max_recording_gib: f64) -> RunOptions {
    RunOptions {
        statics_only,
        max_recording_bytes: (max_recording_gib * (1u64 << 30) as f64) as u64,
    }
}

/// `cargo xtask reach|grasp|simulate` of a 3D scenario: its `kind = "simulate"` task
/// (given activations and switches), written as `summary.json` and `shapes.npz`.
fn run_spatial(
    command: &str,
    scenario: &octoarm::scenario::SpatialScenario,
    path: &Path,
    out: PathBuf,
    quiet: bool,
    max_recording_gib: f64,
) -> Result<ExitCode, Error> {
    if scenario.simulation.is_none() {
        return Err(Error::Simulation(octoarm::dynamics_sim::SimError::Parameter {
            field: "task.kind",
            value: "\"statics\"".into(),
            allowed: "\"simulate\" for cargo xtask reach, grasp or simulate of a 3D arm (a 3D statics scenario runs with cargo xtask statics)",
        }));
    }
    let mut bars = interruptible_bars(quiet);
    let options = run_options(false, max_recording_gib);
    let report = octoarm::run::simulate3d(scenario, &options, &mut bars)?;
    let files = io::write_simulation3d_files(&report, scenario.arm.clone(), &out)?;
    if !quiet {
        let s = &report.summary;
        println!("{command} (3D, preset {}, simulate): {}", scenario.preset.name(), path.display());
        println!(
            "simulation: {} steps of {:.0e} s to t = {:.3} s in {:.2} s ({:.2} µs a step); stable Δt ≤ {:.3e} s",
            s.steps,
            s.dt,
            s.time_reached,
            s.seconds,
            1e6 * s.seconds / s.steps.max(1) as f64,
            s.stable_dt_estimate
        );
        for (k, t) in s.switch_times.iter().enumerate() {
            let tip = s.tip_before_switch.get(k);
            let err = s.settled_tip_error.get(k).copied().flatten();
            println!(
                "  interval {k} from t = {t:.3} s: tip at its end {}, {} from its statics; H non-increasing: {}",
                tip.map_or("-".into(), |p| format!("({:.5}, {:.5}, {:.5}) m", p[0], p[1], p[2])),
                err.map_or("-".into(), |e| format!("{e:.2e} m")),
                s.energy_monotone[k]
            );
        }
        println!("wrote {} files to {}", files.len(), out.display());
    }
    exit_code(report.failure, &bars, out)
}

/// `cargo xtask statics`: the planar or the spatial arm, as `[arm] dimension` says.
fn statics(common: Common) -> Result<ExitCode, Error> {
    let path = common.scenario.unwrap_or_else(|| default_scenario("statics"));
    let out = common.out.unwrap_or_else(|| default_out("statics"));
    match StaticsScenario::load(&path)? {
        StaticsScenario::Planar(scenario) => {
            let (s, file) = io::write_statics(&scenario, &out)?;
            if !common.quiet {
                println!("statics: {}", path.display());
                println!(
                    "  tip  x = {:.6} m   y = {:.6} m   θ = {:.6} rad",
                    s.tip[0], s.tip[1], s.tip[2]
                );
                print_statics_footer(s.arm_length, s.max_residual, &s.indefinite_elements);
                println!("  solved in {:.1} µs; wrote {}", s.seconds * 1e6, file.display());
            }
        }
        StaticsScenario::Spatial(scenario) => {
            let (s, files) = io::write_statics3d(&scenario, &out)?;
            if !common.quiet {
                println!("statics (3D, preset {}): {}", scenario.preset.name(), path.display());
                println!(
                    "  tip  x = {:.6} m   y = {:.6} m   z = {:.6} m   q = [{:.6}, {:.6}, {:.6}, {:.6}]",
                    s.tip[0],
                    s.tip[1],
                    s.tip[2],
                    s.tip_quaternion[0],
                    s.tip_quaternion[1],
                    s.tip_quaternion[2],
                    s.tip_quaternion[3]
                );
                print_statics_footer(s.arm_length, s.max_residual, &s.indefinite_elements);
                println!(
                    "  solved in {:.1} µs; wrote {} files to {}",
                    s.seconds * 1e6,
                    files.len(),
                    out.display()
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_statics_footer(arm_length: f64, max_residual: f64, indefinite: &[usize]) {
    println!("  arm length {arm_length:.6} m, max residual |P| = {max_residual:.3e} (N, N·m)");
    if !indefinite.is_empty() {
        println!(
            "  warning: Q is not positive definite in elements {indefinite:?} (Proposition 2's condition fails)"
        );
    }
}

/// `cargo xtask serve`: starts the server and serves until interrupted.
fn serve(
    port: u16,
    bind: String,
    scenario: Option<PathBuf>,
    map: Option<PathBuf>,
) -> Result<ExitCode, Error> {
    let path = scenario.unwrap_or_else(|| default_scenario("reach"));
    let scenario = Scenario::load(&path)?;
    let default_map = default_out("workspace").join("workspace.csv");
    let map = match map {
        Some(p) => Some(octoarm_serve::read_map(&p)?),
        None if default_map.is_file() => Some(octoarm_serve::read_map(&default_map)?),
        None => None,
    };
    let config = octoarm_serve::Config {
        presets: octoarm_serve::presets(&scenario),
        scenario,
        limits: octoarm_serve::Limits::default(),
        map,
    };
    let server = match octoarm_serve::Server::start(&format!("{bind}:{port}"), config) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::FAILURE);
        }
    };
    println!(
        "octoarm live viewer: http://{} (scenario {}; Ctrl-C stops)",
        server.addr(),
        path.display()
    );
    server.wait();
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Statics(common) => statics(common),
        Command::Reach(args) => run_task("reach", args),
        Command::Grasp(args) => run_task("grasp", args),
        Command::Simulate(args) => run_task("simulate", args),
        Command::Track(args) => run_track(args),
        Command::BenchCompare(args) => compare::run_cli(args).map(|()| ExitCode::SUCCESS),
        Command::BenchOptimizers3d(args) => optimizers3d::run(args).map(|()| ExitCode::SUCCESS),
        Command::Workspace { common, shard } => {
            let scenario = common.scenario.unwrap_or_else(|| default_scenario("workspace"));
            let out = common.out.unwrap_or_else(|| default_out("workspace"));
            match octoarm::scenario::SpatialWorkspaceScenario::load_if_spatial(&scenario) {
                Ok(Some(s3)) => io::write_spatial_workspace(&s3, &out, shard)
                    .map(|(s, files)| print_workspace3d(&s, files.len(), &out, common.quiet)),
                Err(e) => Err(e.into()),
                Ok(None) => io::workspace_file(&scenario, &out, shard).map(|(s, files)| {
                    if !common.quiet {
                        print_workspace(&s, files.len(), &out)
                    }
                    ExitCode::SUCCESS
                }),
            }
        }
        Command::Serve { port, bind, scenario, map } => serve(port, bind, scenario, map),
        Command::WorkspaceMerge { dirs, out, quiet } => {
            let out = out.unwrap_or_else(|| default_out("workspace"));
            if dirs.first().is_some_and(|d| io::is_spatial_workspace(d)) {
                io::merge_spatial_workspace(&dirs, &out)
                    .map(|(s, files)| print_workspace3d(&s, files.len(), &out, quiet))
            } else {
                io::merge_workspace(&dirs, &out).map(|(s, files)| {
                    if !quiet {
                        print_workspace(&s, files.len(), &out)
                    }
                    ExitCode::SUCCESS
                })
            }
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
