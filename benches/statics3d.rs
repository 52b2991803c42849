//! The full 3D statics solve of the `coomm` arm (N 6×6 Newton solves and one kinematics
//! sweep), N = 100, random activations of all seven groups from a fixed seed.

use criterion::{Criterion, criterion_group, criterion_main};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use octoarm_benches::random_activations;
use statics_solver::spatial::solve_spatial;
use std::hint::black_box;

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
