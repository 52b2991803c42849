//! dynamics-sim: one time step (N = 100, all three muscles active), cost against N,
//! batch throughput on one and two threads, and the measured stable Δt against the
//! estimate (printed before the benchmarks).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use dynamics_sim::{
    Job, NodeVelocity, Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator, State,
    run_batch,
};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::{Arm, Pose};
use std::hint::black_box;
use std::time::Duration;

fn energy(n: usize) -> StoredEnergy {
    StoredEnergy::octopus(Arm { elements: n, ..Arm::default() }, &MuscleParameters::default())
        .unwrap()
}

/// All three muscles active, unequally along the arm, so every fibre is in its active
/// range and the arm bends and stretches.
fn activations(n: usize) -> Activations {
    scaled_activations(n, 1.0)
}

/// [`activations`] times `scale`.
fn scaled_activations(n: usize, scale: f64) -> Activations {
    let p =
        |a: f64, b: f64| (0..n).map(|j| scale * (a + b * j as f64 / n as f64)).collect::<Vec<_>>();
    Activations::from_profiles(&[p(0.5, 0.3), p(0.2, -0.1), p(0.4, 0.2)]).unwrap()
}

/// A simulator already moving (0.02 s into the response), Δt = 1e-5.
fn moving(n: usize) -> Simulator {
    let mut sim =
        Simulator::new(&energy(n), Schedule::constant(activations(n)), Parameters::default())
            .unwrap();
    for _ in 0..2000 {
        sim.step().unwrap();
    }
    sim
}

fn quiet() -> Recording {
    Recording::new(RecordOptions {
        sampling: Sampling::EverySteps(u64::MAX),
        shape: false,
        probe_times: vec![],
    })
}

/// The rest state with every free node displaced by about 1e-9 m and 1e-9 rad, so that
/// every mode is excited (a symmetric arm left exactly straight never grows its bending
/// modes, however unstable).
fn seeded_rest(n: usize) -> State {
    let arm = Arm { elements: n, ..Arm::default() };
    let l = arm.element_length();
    let noise = |i: usize, k: usize| 1e-9 * (1.7 * i as f64 + 0.9 * k as f64).sin();
    let poses: Vec<Pose> = (0..=n)
        .map(|i| {
            if i == 0 {
                Pose::BASE
            } else {
                Pose::new(i as f64 * l + noise(i, 0), noise(i, 1), noise(i, 2))
            }
        })
        .collect();
    State::from_poses(&arm, &poses, &vec![NodeVelocity::default(); n + 1]).unwrap()
}

/// Largest Δt for which 8000 steps from (seeded) rest under `act` stay finite and on the
/// arm's scale, by bisection between `guess / 8` and `4 guess` (relative resolution 1e-4).
fn measured_stable_step(n: usize, act: &Activations, guess: f64) -> f64 {
    let e = energy(n);
    let stable = |dt: f64| {
        let p =
            Parameters { time_step: dt, allow_unstable_time_step: true, ..Parameters::default() };
        let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p)
            .unwrap()
            .with_state(seeded_rest(n))
            .unwrap();
        (0..8000).all(|_| sim.step().is_ok() && sim.state().tip().x.abs() < 1.0)
    };
    let (mut lo, mut hi) = (guess / 8.0, 4.0 * guess);
    assert!(stable(lo) && !stable(hi), "N = {n}: the limit is not within [{lo:e}, {hi:e}] s");
    while hi - lo > 1e-4 * lo {
        let mid = 0.5 * (lo + hi);
        if stable(mid) { lo = mid } else { hi = mid }
    }
    lo
}

/// The activations the stability report and test use at each scale: the unequal
/// profiles of [`scaled_activations`], and every muscle fully on, one muscle at a time and
/// all at once.
fn stability_cases(n: usize) -> Vec<(String, Activations)> {
    let mut cases: Vec<(String, Activations)> = [0.25, 1.0]
        .iter()
        .map(|&s| (format!("profiles × {s}"), scaled_activations(n, s)))
        .collect();
    for u in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]] {
        cases.push((format!("uniform {u:?}"), Activations::uniform(&u, n).unwrap()));
    }
    cases
}

fn report_stability() {
    if std::env::var_os("SKIP_STABILITY").is_some() {
        return;
    }
    for n in [25, 50, 100, 200, 400] {
        let est = Simulator::new(
            &energy(n),
            Schedule::constant(Activations::zeros(3, n)),
            Parameters::default(),
        )
        .unwrap()
        .stability();
        println!(
            "N = {n}: bound 2/ω̂ = {:.4e} s, accepted {:.4e} s (passive arm 2/ω = {:.4e} s), {} Lanczos steps",
            2.0 / est.max_frequency,
            est.max_time_step,
            2.0 / est.passive_frequency,
            est.lanczos_steps
        );
        for (name, act) in stability_cases(n) {
            let measured = measured_stable_step(n, &act, est.max_time_step);
            println!(
                "  {name}: measured {measured:.4e} s; measured × ω̂/2 = {:.3}, measured / accepted = {:.3}",
                measured * est.max_frequency / 2.0,
                measured / est.max_time_step
            );
        }
    }
}

fn step(c: &mut Criterion) {
    report_stability();
    let mut sim = moving(100);
    c.bench_function("dynamics_step_n100_all_muscles", |b| {
        b.iter(|| black_box(&mut sim).step().unwrap())
    });
    let mut group = c.benchmark_group("dynamics_step_vs_n");
    for n in [50, 100, 200, 400, 800] {
        let mut sim = moving(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| black_box(&mut sim).step().unwrap())
        });
    }
    group.finish();
}

/// One change of activations on a running N = 100 arm, alternating between two sets so
/// that every call is a real change.
fn activation_change(c: &mut Criterion) {
    let mut sim = moving(100);
    let sets = [scaled_activations(100, 0.3), scaled_activations(100, 0.9)];
    let mut k = 0;
    c.bench_function("dynamics_set_activations_n100", |b| {
        b.iter(|| {
            k ^= 1;
            black_box(&mut sim).set_activations(black_box(&sets[k])).unwrap()
        })
    });
}

/// 6 s (600,000 steps) of the N = 100 arm under a schedule of `pieces` equal pieces
/// cycling through three fixed sets of activations (no optimisation), recorded as the
/// pipeline records it: 100 samples per second with the shape, and (if `probed`) a probe
/// just before each switch.
fn schedule_run(pieces: usize, probed: bool) -> (Simulator, Recording) {
    let n = 100;
    let sets = [scaled_activations(n, 1.0), scaled_activations(n, 0.4), scaled_activations(n, 0.7)];
    let at = |k: usize| 6.0 * k as f64 / pieces as f64;
    let schedule =
        Schedule::from_pieces((0..pieces).map(|k| (at(k), 0.0, sets[k % 3].clone())).collect())
            .unwrap();
    let mut probe_times = if probed { schedule.switch_times() } else { Vec::new() };
    probe_times.push(6.0);
    let sim = Simulator::new(&energy(n), schedule, Parameters::default()).unwrap();
    let rec =
        Recording::new(RecordOptions { sampling: Sampling::Rate(100.0), shape: true, probe_times });
    (sim, rec)
}

fn long_schedule(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics_schedule_6s_n100");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(10));
    for (pieces, probed) in [(3, true), (20_000, true), (20_000, false)] {
        let id = format!("{pieces}{}", if probed { "" } else { "_unprobed" });
        group.bench_with_input(BenchmarkId::new("pieces", id), &pieces, |b, &pieces| {
            b.iter(|| {
                let (mut sim, mut rec) = schedule_run(pieces, probed);
                sim.run_until(6.0, &mut rec).unwrap();
                black_box(rec)
            })
        });
    }
    group.finish();
}

/// 8 arms × 5000 steps each, on a pool of one and of two threads.
fn batch(c: &mut Criterion) {
    let jobs: Vec<Job> = (0..8)
        .map(|k| {
            let mut sim = moving(100);
            let _ = k;
            sim.step().unwrap();
            Job { end_time: sim.time() + 0.05, simulator: sim, recording: quiet() }
        })
        .collect();
    let mut group = c.benchmark_group("dynamics_batch_8x5000_steps");
    group.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            b.iter_batched(
                || jobs.clone(),
                |mut jobs| pool.install(|| run_batch(&mut jobs)),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = step, activation_change, long_schedule, batch
}
criterion_main!(benches);
