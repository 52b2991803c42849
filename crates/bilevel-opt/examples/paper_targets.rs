//! The per-target tables of docs/performance.md and docs/verification.md:
//! `cargo run --release -p bilevel-opt --example paper_targets`.
//!
//! Reach: the paper's three targets, N = 100, both methods from α = 0 (forward–backward
//! with the paper's η = 1e-8 and its default budget of 100,000 iterations), then the
//! default from its principled extra starts. Grasp: the paper's sphere.

use bilevel_opt::{
    Grasp, Method, OptimizerOptions, Problem, Reach, default_starts, optimize, optimize_from,
};
use muscle_energy::{MuscleParameters, StoredEnergy};
use nalgebra::Vector2;
use rod_kinematics::Arm;

/// Reference optimal costs of an independent implementation (docs/verification.md), m.
const PAPER: [([f64; 2], f64); 3] =
    [([0.12, 0.14], 1.824083e-3), ([0.16, 0.06], 5.549019e-4), ([0.02, -0.02], 1.031039e-2)];

fn main() {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    println!("reach, N = 100, mu_tip = 1e5 1/m, from alpha = 0");
    println!(
        "| target (m) | method | iterations | statics solves | converged | KKT residual | J (m) | J/J* - 1 | tip error (m) | time (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (t, j_ref) in PAPER {
        let problem = Problem::new(energy.clone(), Reach::paper(t).unwrap()).unwrap();
        for method in [Method::ProjectedNewton, Method::ForwardBackward] {
            let sol = optimize(&problem, &OptimizerOptions::new(method)).unwrap();
            let err = (sol.static_tip().position() - Vector2::from(t)).norm();
            println!(
                "| ({}, {}) | {} | {} | {} | {} | {:.2e} | {:.7e} | {:+.2e} | {:.2e} | {:.4} |",
                t[0],
                t[1],
                method.name(),
                sol.report.iterations,
                sol.report.evaluations,
                sol.report.converged,
                sol.report.kkt_residual,
                sol.cost.total,
                sol.cost.total / j_ref - 1.0,
                err,
                sol.report.seconds
            );
        }
    }
    println!("\nlocal minima: the default from each of its starts (0 = alpha = 0)");
    println!("| target (m) | start | J (m) | converged | iterations |");
    println!("|---|---|---|---|---|");
    for (t, _) in PAPER {
        let problem = Problem::new(energy.clone(), Reach::paper(t).unwrap()).unwrap();
        for (k, start) in default_starts(3, 100, 4).iter().enumerate() {
            let sol = optimize_from(&problem, &OptimizerOptions::default(), start).unwrap();
            println!(
                "| ({}, {}) | {k} | {:.7e} | {} | {} |",
                t[0], t[1], sol.cost.total, sol.report.converged, sol.report.iterations
            );
        }
    }

    let grasp = Grasp::paper([0.12, 0.12], 0.02).unwrap();
    let problem = Problem::new(energy.clone(), grasp).unwrap();
    let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
    let d = grasp.diagnostics(problem.arm(), &sol.equilibrium.poses);
    println!("\ngrasp: sphere r = 0.02 m at (0.12, 0.12) m, N = 100, default method");
    println!(
        "J = {:.4} m (activation {:.4e}, task {:.4}), iterations {}, statics solves {}, converged {}, KKT {:.2e}, {:.2} s",
        sol.cost.total,
        sol.cost.activation,
        sol.cost.task,
        sol.report.iterations,
        sol.report.evaluations,
        sol.report.converged,
        sol.report.kkt_residual,
        sol.report.seconds
    );
    println!(
        "contact_fraction {:.4}, max_penetration {:.3e} m, wrap angle {:.3} rad ({:.1} deg), first contact at s = {:.4} m, tip {:?}",
        d.contact_fraction,
        d.max_penetration,
        d.wrap_angle,
        d.wrap_angle.to_degrees(),
        d.first_contact_s.unwrap_or(f64::NAN),
        sol.static_tip()
    );
    // The geometric bound: the arm's surface cannot reach the sphere before the centreline
    // has covered |r_obj| − φ_obj − φ(s), stretched at most by uniform TM = 1.
    let stretch = statics_solver::solve(
        &energy,
        &muscle_energy::Activations::uniform(&[0.0, 0.0, 1.0], 100).unwrap(),
    )
    .unwrap()
    .arm_length()
        / 0.2;
    let arm = problem.arm();
    let mut s = 0.0;
    while s * stretch < 0.12f64.hypot(0.12) - 0.02 - arm.radius_at(s) {
        s += 1e-5;
    }
    println!(
        "bound: largest stretch nu1 = {stretch:.4}; earliest contact s >= {s:.4} m; contact_fraction <= {:.3}",
        (arm.length - s) / (0.6 * arm.length)
    );
}
