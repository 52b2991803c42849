//! The full statics solve (N Newton solves and one kinematics sweep), N = 100, random
//! activations from a fixed seed.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use std::hint::black_box;

/// Deterministic pseudo-random activations in [0, 1] (xorshift; no rand dependency).
pub fn random_activations(n: usize, seed: u64) -> Activations {
    let mut x = seed.max(1);
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let values: Vec<f64> = (0..3 * n).map(|_| next()).collect();
    Activations::from_element_major(3, values).expect("values in [0, 1]")
}

fn statics(c: &mut Criterion) {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let acts = random_activations(100, 42);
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
