//! One planar grasp optimisation (N = 100, `Grasp::optimizer_options()`, from α = 0), as a
//! user meets it: a fresh `Problem` per call, on the five placements of the sphere
//! (the paper's first) and on the slowest of bilevel-opt's `grasp_placements` example, a
//! 3 cm sphere at (0.13, 0.09) m. Before the first bench, each placement's iterations,
//! statics solves, KKT residual and J are printed (deterministic).

use bilevel_opt::{Grasp, OptimizerOptions, Problem, optimize};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use muscle_energy::{MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use std::time::Duration;

/// Object centre (m) and radius (m).
const PLACEMENTS: [([f64; 2], f64); 6] = [
    ([0.12, 0.12], 0.02),
    ([0.10, 0.08], 0.015),
    ([0.14, 0.05], 0.02),
    ([0.08, 0.12], 0.025),
    ([0.15, -0.05], 0.02),
    ([0.13, 0.09], 0.03),
];

fn problem(energy: &StoredEnergy, (center, radius): ([f64; 2], f64)) -> Problem {
    Problem::new(energy.clone(), Grasp::paper(center, radius).unwrap()).unwrap()
}

fn grasp(c: &mut Criterion) {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let options: OptimizerOptions = Grasp::optimizer_options();
    println!("| object centre (m), radius (m) | iterations | statics solves | KKT | J (m) |");
    println!("|---|---|---|---|---|");
    for placement in PLACEMENTS {
        let sol = optimize(&problem(&energy, placement), &options).unwrap();
        let ([x, y], r) = placement;
        println!(
            "| ({x}, {y}), {r} | {} | {} | {:.1e} | {:.6e} |",
            sol.report.iterations, sol.report.evaluations, sol.report.kkt_residual, sol.cost.total
        );
    }
    let mut group = c.benchmark_group("grasp_single_shot_n100");
    group.sample_size(10).warm_up_time(Duration::from_millis(500));
    for placement in PLACEMENTS {
        let ([x, y], r) = placement;
        group.bench_function(format!("({x}, {y}), {r}"), |b| {
            b.iter_batched(
                || problem(&energy, placement),
                |p| optimize(&p, &options).unwrap(),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, grasp);
criterion_main!(benches);
