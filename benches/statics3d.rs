//! The full 3D statics solve of the `coomm` arm (N 6×6 Newton solves and one kinematics
//! sweep), N = 100, random activations of all seven groups from a fixed seed.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use statics_solver::spatial::solve_spatial;
use std::hint::black_box;

/// Deterministic pseudo-random activations in [0, 1] of `groups` groups (xorshift).
fn random_activations(groups: usize, n: usize, seed: u64) -> Activations {
    let mut x = seed.max(1);
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let values: Vec<f64> = (0..groups * n).map(|_| next()).collect();
    Activations::from_element_major(groups, values).expect("values in [0, 1]")
}

fn statics3d(c: &mut Criterion) {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let acts = random_activations(energy.group_count(), energy.elements(), 42);
    let eq = solve_spatial(&energy, &acts).unwrap();
    println!(
        "random activations: {} Newton iterations over 100 elements, {} indefinite",
        eq.iterations,
        eq.indefinite_elements.len()
    );
    c.bench_function("statics3d_coomm_n100_random", |b| {
        b.iter(|| solve_spatial(black_box(&energy), black_box(&acts)).unwrap())
    });
    c.bench_function("statics3d_coomm_n100_random_with_sensitivity", |b| {
        b.iter(|| {
            let eq = solve_spatial(black_box(&energy), black_box(&acts)).unwrap();
            eq.sensitivity(&energy)
        })
    });
}

criterion_group!(benches, statics3d);
criterion_main!(benches);
