//! The per-target table of docs/performance.md and docs/verification.md:
//! `cargo run --release -p bilevel-opt --example paper_targets`.

use bilevel_opt::{Grasp, Method, OptimizerOptions, Problem, Reach, optimize};
use muscle_energy::{MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;

fn main() {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let reference = [1.824083e-3, 5.549019e-4, 1.031039e-2];
    let targets = [[0.12, 0.14], [0.16, 0.06], [0.02, -0.02]];
    println!("reach, N = 100, mu_tip = 1e5 1/m");
    println!(
        "{:<16} {:<24} {:>6} {:>9} {:>13} {:>11} {:>10} {:>9} {:>10}",
        "target (m)",
        "method",
        "iters",
        "evals",
        "J (m)",
        "J/J* - 1",
        "tip err(m)",
        "kkt",
        "time (s)"
    );
    for (t, j_ref) in targets.iter().zip(reference) {
        let problem = Problem::new(energy.clone(), Reach::paper(*t).unwrap()).unwrap();
        for method in [Method::ProjectedNewton, Method::ForwardBackward] {
            let sol = optimize(&problem, &OptimizerOptions::new(method)).unwrap();
            let err = (sol.static_tip().position() - nalgebra::Vector2::from(*t)).norm();
            println!(
                "{:<16} {:<24} {:>6} {:>9} {:>13.7e} {:>11.3e} {:>10.3e} {:>9.2e} {:>10.4}",
                format!("({}, {})", t[0], t[1]),
                method.name(),
                sol.report.iterations,
                sol.report.evaluations,
                sol.cost.total,
                sol.cost.total / j_ref - 1.0,
                err,
                sol.report.kkt_residual,
                sol.report.seconds
            );
        }
    }
    let grasp = Grasp::paper([0.12, 0.12], 0.02).unwrap();
    let problem = Problem::new(energy.clone(), grasp).unwrap();
    let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
    let d = grasp.diagnostics(problem.arm(), &sol.equilibrium.poses);
    println!("\ngrasp: {:?}\n{:?}\n{:?}", sol.report, sol.cost, d);
}
