//! The grasp optimiser and its reach-then-wrap plan on a set of object placements:
//! `cargo run --release -p bilevel-opt --example grasp_placements`.
//!
//! Per placement: iterations, KKT residual and wall time of the default optimiser (N =
//! 100), the static grasp's contact fraction and penetration, and the plan's stages and
//! smallest sampled static gap to the object. The simulated motion with the object present
//! is checked by dynamics-sim's `grasp_plan` tests. With `-- --optimizer-only` the plan is
//! skipped (its static solves cost more than the optimiser); `-- --placement K` runs only
//! the K-th placement of the table (from 0), e.g. under a profiler.

use bilevel_opt::{Grasp, GraspPlan, PlanOptions, Problem, optimize};
use muscle_energy::{MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;

/// Object centre (m) and radius (m).
const PLACEMENTS: [([f64; 2], f64); 12] = [
    ([0.12, 0.12], 0.02),
    ([0.10, 0.08], 0.015),
    ([0.14, 0.05], 0.02),
    ([0.08, 0.12], 0.025),
    ([0.15, -0.05], 0.02),
    ([0.06, -0.08], 0.01),
    ([0.10, -0.04], 0.01),
    ([0.07, 0.06], 0.012),
    ([0.10, 0.03], 0.01),
    ([0.13, 0.09], 0.03),
    ([0.12, -0.10], 0.03),
    ([0.05, 0.05], 0.015),
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let plan_too = !args.iter().any(|a| a == "--optimizer-only");
    let only = args.iter().position(|a| a == "--placement").map(|k| {
        let value = args.get(k + 1).map(String::as_str).unwrap_or("");
        value.parse::<usize>().ok().filter(|&k| k < PLACEMENTS.len()).unwrap_or_else(|| {
            eprintln!("--placement `{value}`: allowed an index from 0 to {}", PLACEMENTS.len() - 1);
            std::process::exit(2)
        })
    });
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    println!(
        "| object centre (m), radius (m) | iterations | evaluations | KKT residual | optimiser time (s) | J (m) | static contact | static penetration (m) | plan stages | plan min gap (m) | clears |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (k, &(center, radius)) in PLACEMENTS.iter().enumerate() {
        if only.is_some_and(|only| only != k) {
            continue;
        }
        let grasp = Grasp::paper(center, radius).unwrap();
        let problem = Problem::new(energy.clone(), grasp).unwrap();
        let sol = optimize(&problem, &Grasp::optimizer_options()).unwrap();
        let d = grasp.diagnostics(problem.arm(), &sol.equilibrium.poses);
        let plan = if plan_too {
            let plan =
                GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default())
                    .unwrap();
            format!("{} | {:.1e} | {}", plan.stages.len(), plan.min_gap(), plan.clears())
        } else {
            "– | – | –".to_string()
        };
        println!(
            "| ({}, {}), {} | {} | {} | {:.1e} | {:.3} | {:.9e} | {:.3} | {:.1e} | {plan} |",
            center[0],
            center[1],
            radius,
            sol.report.iterations,
            sol.report.evaluations,
            sol.report.kkt_residual,
            sol.report.seconds,
            sol.cost.total,
            d.contact_fraction,
            d.max_penetration,
        );
    }
}
