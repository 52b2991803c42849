//! dynamics-sim's spatial arm: one time step of the `coomm` arm (N = 100, all seven groups
//! active, unequally along the arm), with and without COOMM's drag, with COOMM's cylinder as
//! a contact obstacle, and a batch of eight arms on one and two threads.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use dynamics_sim::Schedule;
use dynamics_sim::spatial::{
    Drag, SpatialJob, SpatialObstacle, SpatialParameters, SpatialRecording, SpatialSimulator,
    run_spatial_batch,
};
use dynamics_sim::{RecordOptions, Sampling};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use rod_kinematics::spatial::Cylinder;
use std::hint::black_box;
use std::time::Duration;

/// Every group active, each with its own profile along the arm.
fn activations(n: usize) -> Activations {
    let p = |a: f64, b: f64| (0..n).map(|j| a + b * j as f64 / n as f64).collect::<Vec<_>>();
    Activations::from_profiles(&[
        p(0.3, 0.2),
        p(0.2, 0.3),
        p(0.4, -0.2),
        p(0.1, 0.1),
        p(0.05, 0.2),
        p(0.3, -0.1),
        p(0.1, 0.2),
    ])
    .unwrap()
}

/// A simulator already moving (0.02 s into the response), Δt = 1e-5.
fn moving(drag: Option<Drag>, obstacle: Option<SpatialObstacle>) -> SpatialSimulator {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let params = SpatialParameters { drag, obstacle, ..Default::default() };
    let mut sim =
        SpatialSimulator::new(&energy, Schedule::constant(activations(100)), params).unwrap();
    for _ in 0..2000 {
        sim.step().unwrap();
    }
    sim
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("dynamics3d_step");
    // COOMM's grasp object beside the arm (not yet touched 0.02 s in): what every step pays
    // for the gaps of all nodes.
    let cylinder = Cylinder::new([0.06, -0.05, 0.02], [0.0, 0.0, 1.0], 0.02, 0.4).unwrap();
    let obstacle = SpatialObstacle::new(cylinder);
    for (name, drag, obstacle) in [
        ("coomm_n100_all_groups", None, None),
        ("coomm_n100_all_groups_drag", Some(Drag::COOMM), None),
        ("coomm_n100_all_groups_cylinder", None, Some(obstacle)),
    ] {
        let mut sim = moving(drag, obstacle);
        g.bench_function(name, |b| b.iter(|| black_box(&mut sim).step().unwrap()));
    }
    g.finish();
}

fn batch(c: &mut Criterion) {
    let template = moving(None, None);
    let jobs: Vec<SpatialJob> = (0..8)
        .map(|_| SpatialJob {
            simulator: template.clone(),
            recording: SpatialRecording::new(RecordOptions {
                sampling: Sampling::EverySteps(1000),
                shape: false,
                probe_times: vec![],
            }),
            end_time: template.time() + 0.01,
        })
        .collect();
    let mut g = c.benchmark_group("dynamics3d_batch8_1000_steps");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(threads), &threads, |b, _| {
            b.iter(|| {
                let mut jobs = jobs.clone();
                pool.install(|| run_spatial_batch(&mut jobs))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step, batch);
criterion_main!(benches);
