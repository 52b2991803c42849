//! One reach optimisation (the paper's first target (0.12, 0.14) m, N = 100, default
//! method from α = 0), and its building blocks: one cost-and-adjoint-gradient evaluation,
//! one Hessian-operator set-up and one Hessian-vector product.

use bilevel_opt::{OptimizerOptions, Problem, Reach, optimize};
use criterion::{Criterion, criterion_group, criterion_main};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use std::hint::black_box;

fn reach(c: &mut Criterion) {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let problem = Problem::new(energy, Reach::paper([0.12, 0.14]).unwrap()).unwrap();
    let options = OptimizerOptions::default();
    let sol = optimize(&problem, &options).unwrap();
    println!(
        "reach (0.12, 0.14): J = {:.7e} m, {} iterations, {} statics solves, converged {}",
        sol.cost.total, sol.report.iterations, sol.report.evaluations, sol.report.converged
    );
    c.bench_function("reach_optimize_n100_default", |b| {
        b.iter(|| optimize(black_box(&problem), black_box(&options)).unwrap())
    });
    let at = Activations::uniform(&[0.3, 0.0, 0.2], 100).unwrap();
    c.bench_function("reach_evaluate_cost_and_adjoint_gradient_n100", |b| {
        b.iter(|| problem.evaluate(black_box(&at)).unwrap())
    });
    let eval = problem.evaluate(&at).unwrap();
    c.bench_function("reach_hessian_operator_n100", |b| {
        b.iter(|| problem.hessian_operator(black_box(&eval)))
    });
    let op = problem.hessian_operator(&eval);
    let v: Vec<f64> = (0..300).map(|i| (i as f64).sin()).collect();
    c.bench_function("reach_hessian_apply_n100", |b| b.iter(|| op.apply(black_box(&v))));
}

criterion_group!(benches, reach);
criterion_main!(benches);
