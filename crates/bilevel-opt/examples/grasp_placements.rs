//! The grasp optimiser and its reach-then-wrap plan on a set of object placements:
//! `cargo run --release -p bilevel-opt --example grasp_placements`.
//!
//! Per placement: iterations, KKT residual and wall time of the default optimiser (N =
//! 100), the static grasp's contact fraction and penetration, and the plan's stages and
//! smallest sampled static gap to the object. The simulated motion with the object present
//! is checked by dynamics-sim's `grasp_plan` tests.

use bilevel_opt::{Grasp, GraspPlan, OptimizerOptions, PlanOptions, Problem, optimize};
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
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    println!(
        "| object centre (m), radius (m) | iterations | KKT residual | optimiser time (s) | J (m) | static contact | static penetration (m) | plan stages | plan min gap (m) | clears |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (center, radius) in PLACEMENTS {
        let grasp = Grasp::paper(center, radius).unwrap();
        let problem = Problem::new(energy.clone(), grasp).unwrap();
        let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
        let d = grasp.diagnostics(problem.arm(), &sol.equilibrium.poses);
        let plan = GraspPlan::new(&energy, grasp.disc(), &sol.activations, &PlanOptions::default())
            .unwrap();
        println!(
            "| ({}, {}), {} | {} | {:.1e} | {:.2} | {:.6e} | {:.3} | {:.1e} | {} | {:.1e} | {} |",
            center[0],
            center[1],
            radius,
            sol.report.iterations,
            sol.report.kkt_residual,
            sol.report.seconds,
            sol.cost.total,
            d.contact_fraction,
            d.max_penetration,
            plan.stages.len(),
            plan.min_gap(),
            plan.clears(),
        );
    }
}
