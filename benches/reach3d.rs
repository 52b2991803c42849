//! One 3D reach optimisation (COOMM's arm, N = 100, 7 groups: 700 unknowns, default method
//! from α = 0) on COOMM's journal target (0.01, 0.15, 0.06) m and its second target
//! (0.02, 0.02, 0.02) m, single-shot — a fresh `SpatialProblem` per call — and the
//! building blocks: one cost-and-gradient evaluation, one Hessian set-up, one
//! Hessian-vector product. With `REACH3D_FORWARD_BACKWARD=1` it first runs the paper's
//! forward–backward sweep once (COOMM's η = 1e-8, up to 100,000 iterations, from α = 0)
//! and prints its iterations, time and distance from the Newton optimum's J.
//!
//! `grasp3d/single-shot/coomm`: COOMM's grasp (cylinder centre (0.06, −0.05, 0.02) m, axis
//! ẑ, radius 0.02 m, length 0.4 m) with `SpatialGrasp`'s default weights, solved from
//! α = 0 to `SpatialGrasp::TOLERANCE`; its iterations and diagnostics are printed first
//! (also with the d1 turn term, `μ_turn` = 1).

use bilevel_opt::spatial::{SpatialGrasp, SpatialProblem, SpatialReach, optimize_spatial};
use bilevel_opt::{Method, OptimizerOptions};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use std::hint::black_box;

/// COOMM's sequential reach targets, m.
const TARGETS: [(&str, [f64; 3]); 2] =
    [("coomm-journal", [0.01, 0.15, 0.06]), ("coomm-second", [0.02, 0.02, 0.02])];

fn problem(energy: &SpatialEnergy, target: [f64; 3]) -> SpatialProblem {
    SpatialProblem::new(energy.clone(), SpatialReach::paper(target).expect("finite target"))
        .expect("a target away from the base")
}

fn report(energy: &SpatialEnergy) {
    println!("| target | iterations | evaluations | KKT | tip error | J (m) |");
    println!("|---|---|---|---|---|---|");
    for (name, t) in TARGETS {
        let p = problem(energy, t);
        let s = optimize_spatial(&p, &OptimizerOptions::default()).expect("optimum");
        println!(
            "| {name} {t:?} | {} | {} | {:.2e} | {:.4} mm | {:.9e} |",
            s.report.iterations,
            s.report.evaluations,
            s.report.kkt_residual,
            p.task().tip_error(&s.equilibrium.tip()) * 1e3,
            s.cost.total
        );
    }
    if std::env::var_os("REACH3D_FORWARD_BACKWARD").is_some() {
        let p = problem(energy, TARGETS[0].1);
        let newton = optimize_spatial(&p, &OptimizerOptions::default()).expect("optimum");
        let fb = optimize_spatial(&p, &OptimizerOptions::new(Method::ForwardBackward))
            .expect("forward-backward runs");
        println!(
            "forward-backward (η = {:e}): {} iterations, {:.2} s, converged {}, KKT {:.2e}, tip {:.3} mm off, J = {:.9e} m ({:+.3e} relative to Newton's {:.9e})",
            OptimizerOptions::new(Method::ForwardBackward).step,
            fb.report.iterations,
            fb.report.seconds,
            fb.report.converged,
            fb.report.kkt_residual,
            p.task().tip_error(&fb.equilibrium.tip()) * 1e3,
            fb.cost.total,
            (fb.cost.total - newton.cost.total) / newton.cost.total,
            newton.cost.total
        );
    }
}

fn grasp(energy: &SpatialEnergy, mu_turn: f64) -> SpatialProblem<SpatialGrasp> {
    let grasp = SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).expect("COOMM's cylinder");
    SpatialProblem::new(energy.clone(), SpatialGrasp { mu_turn, ..grasp })
        .expect("a cylinder clear of the base")
}

fn grasp_report(energy: &SpatialEnergy) {
    println!(
        "| grasp | iterations | evaluations | KKT | contact | max penetration | wrap | J (m) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for mu_turn in [0.0, 1.0] {
        let p = grasp(energy, mu_turn);
        let s = optimize_spatial(&p, &SpatialGrasp::optimizer_options()).expect("optimum");
        let d = p.task().diagnostics(p.energy().arm(), &s.equilibrium.poses);
        println!(
            "| coomm, μ_turn = {mu_turn} | {} | {} | {:.2e} | {:.3} | {:.2} µm | {:.2} rad | {:.9e} |",
            s.report.iterations,
            s.report.evaluations,
            s.report.kkt_residual,
            d.contact_fraction,
            d.max_penetration * 1e6,
            d.wrap_angle,
            s.cost.total
        );
    }
}

fn reach3d(c: &mut Criterion) {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    report(&energy);
    grasp_report(&energy);
    c.bench_function("grasp3d/single-shot/coomm", |b| {
        b.iter_batched(
            || grasp(&energy, 0.0),
            |p| {
                black_box(
                    optimize_spatial(&p, &SpatialGrasp::optimizer_options()).expect("optimum"),
                )
            },
            BatchSize::PerIteration,
        )
    });
    for (name, t) in TARGETS {
        c.bench_function(&format!("reach3d/single-shot/{name}"), |b| {
            b.iter_batched(
                || problem(&energy, t),
                |p| black_box(optimize_spatial(&p, &OptimizerOptions::default()).expect("optimum")),
                BatchSize::PerIteration,
            )
        });
    }
    let p = problem(&energy, TARGETS[0].1);
    let optimum = optimize_spatial(&p, &OptimizerOptions::default()).expect("optimum");
    let at: &Activations = &optimum.activations;
    c.bench_function("reach3d/evaluate", |b| {
        b.iter(|| black_box(p.evaluate(at).expect("statics")))
    });
    let eval = p.evaluate(at).expect("statics");
    c.bench_function("reach3d/hessian-setup", |b| b.iter(|| black_box(p.hessian(&eval))));
    let h = p.hessian(&eval);
    let v: Vec<f64> = (0..p.variables()).map(|i| ((i * 37 % 101) as f64 / 101.0) - 0.5).collect();
    let mut out = vec![0.0; v.len()];
    c.bench_function("reach3d/hessian-vector", |b| {
        b.iter(|| {
            h.apply_into(black_box(&v), &mut out);
            black_box(&out);
        })
    });
}

criterion_group!(benches, reach3d);
criterion_main!(benches);
