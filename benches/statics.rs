//! The full statics solve (N Newton solves and one kinematics sweep), N = 100, random
//! activations from a fixed seed.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle_energy::{MuscleParameters, StoredEnergy};
use octoarm_benches::random_activations;
use rod_kinematics::Arm;
use std::hint::black_box;

fn statics(c: &mut Criterion) {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let acts = random_activations(3, 100, 42);
    let eq = statics_solver::solve(&energy, &acts).unwrap();
    println!("random activations: {} Newton iterations over 100 elements", eq.iterations);
    c.bench_function("statics_solve_n100_random", |b| {
        b.iter(|| statics_solver::solve(black_box(&energy), black_box(&acts)).unwrap())
    });
    c.bench_function("statics_solve_and_sensitivity_n100_random", |b| {
        b.iter(|| {
            let eq = statics_solver::solve(black_box(&energy), black_box(&acts)).unwrap();
            eq.sensitivity(&energy)
        })
    });
}

criterion_group!(benches, statics);
criterion_main!(benches);
