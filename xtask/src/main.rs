//! `cargo xtask`: the command line of the octoarm pipeline. Parses arguments, calls
//! the library (`xtask::*`), prints.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use xtask::paths::{default_out, default_scenario};

#[derive(Parser)]
#[command(name = "cargo xtask", about = "octoarm: muscle-actuated octopus arm, statics, optimal control and dynamics")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Static equilibrium of the arm for given activations (default scenarios/statics.toml).
    Statics {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output folder (default out/statics).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Statics { scenario, out } => {
            let scenario = scenario.unwrap_or_else(|| default_scenario("statics"));
            let out = out.unwrap_or_else(|| default_out("statics"));
            xtask::statics::run_file(&scenario, &out).map(|(s, path)| {
                println!("statics: {}", scenario.display());
                println!(
                    "  tip  x = {:.6} m   y = {:.6} m   θ = {:.6} rad",
                    s.tip[0], s.tip[1], s.tip[2]
                );
                println!("  arm length {:.6} m, max residual |P| = {:.3e} (N, N·m)", s.arm_length, s.max_residual);
                if !s.indefinite_elements.is_empty() {
                    println!(
                        "  warning: Q is not positive definite in elements {:?} (Proposition 2's condition fails)",
                        s.indefinite_elements
                    );
                }
                println!("  solved in {:.1} µs; wrote {}", s.seconds * 1e6, path.display());
            })
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
