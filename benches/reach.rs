//! One reach optimisation (N = 100, default method from α = 0): warm, in a loop, on the
//! paper's first target; single-shot, as a user meets it — a fresh `Problem` per call with
//! the caches flushed before it — on each of the paper's three targets and on a fixed set
//! of 20 random reachable targets; and the building blocks: one cost-and-adjoint-gradient
//! evaluation, one Hessian-operator set-up and one Hessian-vector product.

use bilevel_opt::{OptimizerOptions, Problem, Reach, optimize};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use rod_kinematics::Arm;
use std::hint::black_box;
use std::time::Instant;

/// The paper's three reach targets, m.
const PAPER_TARGETS: [[f64; 2]; 3] = [[0.12, 0.14], [0.16, 0.06], [0.02, -0.02]];

/// 20 reachable targets (m): the static tips of activation profiles linear along the arm,
/// each end of each muscle drawn uniformly in [0, 1] (xorshift, fixed seed), so that every
/// target is reached exactly by some admissible activation.
fn random_reachable_targets(energy: &StoredEnergy) -> Vec<[f64; 2]> {
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = energy.elements();
    let mut targets = Vec::with_capacity(20);
    while targets.len() < 20 {
        let ends: Vec<[f64; 2]> = (0..energy.muscle_count()).map(|_| [next(), next()]).collect();
        let profiles: Vec<Vec<f64>> = ends
            .iter()
            .map(|[a, b]| (0..n).map(|j| a + (b - a) * (j as f64 + 0.5) / n as f64).collect())
            .collect();
        let activations = Activations::from_profiles(&profiles).expect("values in [0, 1]");
        let tip = statics_solver::solve(energy, &activations).expect("statics converge").tip();
        if tip.position().norm() > 2.0 * energy.arm().radius_base {
            targets.push([tip.x, tip.y]);
        }
    }
    targets
}

/// Overwrites a buffer larger than the last-level cache, so that the next call starts
/// with the caches of a process that has just started (or just done something else).
struct CacheFlush(Vec<u64>);

impl CacheFlush {
    fn new() -> Self {
        Self(vec![0; 64 << 20 >> 3])
    }

    fn flush(&mut self) {
        for (i, v) in self.0.iter_mut().enumerate().step_by(8) {
            *v = v.wrapping_add(i as u64);
        }
        black_box(&self.0);
    }
}

/// The wall time (s) of one single-shot optimisation of `target`: a fresh problem, the
/// caches flushed, then `optimize`.
fn single_shot(energy: &StoredEnergy, target: [f64; 2], flush: &mut CacheFlush) -> f64 {
    let problem = Problem::new(energy.clone(), Reach::paper(target).unwrap()).unwrap();
    flush.flush();
    let clock = Instant::now();
    black_box(optimize(&problem, &OptimizerOptions::default()).unwrap());
    clock.elapsed().as_secs_f64()
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Each of the 20 random targets' single-shot time over 5 calls (the least and the median:
/// on a shared machine the least is the one no other job slowed), as a table, then the
/// distribution of the least and of the medians over the targets.
fn print_random_table(
    energy: &StoredEnergy,
    targets: &[[f64; 2]],
    options: &OptimizerOptions,
    flush: &mut CacheFlush,
) {
    println!("single shot, 20 random reachable targets (5 calls each):");
    println!(
        "| target (m) | iterations | statics solves | converged | J (m) | least (ms) | median (ms) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let (mut medians, mut least) = (Vec::new(), Vec::new());
    for &t in targets {
        let problem = Problem::new(energy.clone(), Reach::paper(t).unwrap()).unwrap();
        let sol = optimize(&problem, options).unwrap();
        let mut times: Vec<f64> = (0..5).map(|_| single_shot(energy, t, flush)).collect();
        times.sort_by(f64::total_cmp);
        medians.push(times[2]);
        println!(
            "| ({:.4}, {:.4}) | {} | {} | {} | {:.6e} | {:.3} | {:.3} |",
            t[0],
            t[1],
            sol.report.iterations,
            sol.report.evaluations,
            sol.report.converged,
            sol.cost.total,
            times[0] * 1e3,
            times[2] * 1e3
        );
        least.push(times[0]);
    }
    for (name, times) in [("least", &mut least), ("median", &mut medians)] {
        times.sort_by(f64::total_cmp);
        println!(
            "{name} of 5 calls, over the 20 targets (ms): min {:.3}, quartile {:.3}, median {:.3}, quartile {:.3}, max {:.3}",
            times[0] * 1e3,
            quantile(times, 0.25) * 1e3,
            quantile(times, 0.5) * 1e3,
            quantile(times, 0.75) * 1e3,
            times[19] * 1e3
        );
    }
}

fn reach(c: &mut Criterion) {
    let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let problem = Problem::new(energy.clone(), Reach::paper([0.12, 0.14]).unwrap()).unwrap();
    let options = OptimizerOptions::default();
    let sol = optimize(&problem, &options).unwrap();
    println!(
        "reach (0.12, 0.14): J = {:.7e} m, {} iterations, {} statics solves, converged {}",
        sol.cost.total, sol.report.iterations, sol.report.evaluations, sol.report.converged
    );
    c.bench_function("reach_optimize_n100_default", |b| {
        b.iter(|| optimize(black_box(&problem), black_box(&options)).unwrap())
    });

    let mut flush = CacheFlush::new();
    let mut group = c.benchmark_group("reach_single_shot_n100");
    for t in PAPER_TARGETS {
        group.bench_function(format!("paper_({}, {})", t[0], t[1]), |b| {
            b.iter_batched(
                || {
                    let p = Problem::new(energy.clone(), Reach::paper(t).unwrap()).unwrap();
                    flush.flush();
                    p
                },
                |p| optimize(&p, &options).unwrap(),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();

    // The 20 random targets' table and distribution (`print_random_table`) are printed
    // when this bench runs, not when criterion is filtered to another one.
    let targets = random_reachable_targets(&energy);
    let mut table_pending = true;
    c.bench_function("reach_single_shot_n100_random20_all", |b| {
        if std::mem::take(&mut table_pending) {
            print_random_table(&energy, &targets, &options, &mut flush);
        }
        b.iter_batched(
            || {
                let p: Vec<Problem> = targets
                    .iter()
                    .map(|&t| Problem::new(energy.clone(), Reach::paper(t).unwrap()).unwrap())
                    .collect();
                flush.flush();
                p
            },
            |problems| {
                for p in &problems {
                    black_box(optimize(p, &options).unwrap());
                }
            },
            BatchSize::PerIteration,
        )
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
