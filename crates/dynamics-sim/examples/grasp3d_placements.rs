//! The 3D grasp as physics on several cylinders: each optimised (bilevel-opt's
//! `SpatialGrasp`, default weights), brought on by the staged plan and simulated with the
//! cylinder present (Δt = 1e-4 s, default damping and contact), then measured against the
//! static grasp. `cargo run --release -p dynamics-sim --example grasp3d_placements`; one
//! Markdown row per placement (docs/performance.md, "The 3D grasp end to end").

use bilevel_opt::grasp_plan::PlanOptions;
use bilevel_opt::spatial::{SpatialGrasp, SpatialGraspPlan, SpatialProblem, optimize_spatial};
use dynamics_sim::spatial::{
    SpatialObstacle, SpatialParameters, SpatialRecording, SpatialSimulator,
};
use dynamics_sim::{RecordOptions, Sampling, Schedule};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use rod_kinematics::spatial::Cylinder;
use std::time::Instant;

fn main() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let tilt = 30f64.to_radians();
    // (what, centre m, axis, radius m); the first six are the optimiser's table's. "above,
    // tilted" cuts the arm at rest (where every plan starts); the next is the same cylinder
    // clear of it.
    let placements: [(&str, [f64; 3], [f64; 3], f64); 12] = [
        ("COOMM's", [0.06, -0.05, 0.02], [0.0, 0.0, 1.0], 0.02),
        ("mirror", [0.06, 0.05, 0.0], [0.0, 0.0, 1.0], 0.02),
        ("above, across", [0.08, 0.0, 0.05], [0.0, 1.0, 0.0], 0.02),
        ("thin, beside", [0.1, 0.06, 0.0], [0.0, 0.0, 1.0], 0.01),
        ("below, oblique", [0.05, -0.04, -0.06], [s, s, 0.0], 0.015),
        ("thick, below", [0.12, 0.0, -0.05], [0.0, 1.0, 0.0], 0.03),
        ("COOMM's tilted 30°", [0.06, -0.05, 0.02], [tilt.sin(), 0.0, tilt.cos()], 0.02),
        ("below, across", [0.1, 0.0, -0.04], [0.0, 1.0, 0.0], 0.015),
        ("near the base", [0.03, -0.04, 0.0], [0.0, 0.0, 1.0], 0.02),
        ("thick, beside", [0.08, 0.06, 0.0], [0.0, 0.0, 1.0], 0.03),
        // Across the resting arm (`cargo xtask grasp` refuses it; here past that check).
        ("above, tilted", [0.1, 0.03, 0.04], [0.0, s, s], 0.01),
        ("above, tilted, 2 cm higher", [0.1, 0.03, 0.06], [0.0, s, s], 0.01),
    ];
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let arm = energy.arm().clone();
    let nodes = arm.elements + 1;
    println!(
        "| placement | centre (m), axis, radius (m) | iterations, optimiser s | contact static → simulated | deepest static / over the motion | max node error vs static | gap at rest | plan: stages, smallest static gap, clears | H in every hold | simulation s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (what, center, axis, radius) in placements {
        let cylinder = Cylinder::new(center, axis, radius, 0.4).unwrap();
        let grasp = SpatialGrasp::new(cylinder).unwrap();
        let problem = SpatialProblem::new(energy.clone(), grasp).unwrap();
        let sol = optimize_spatial(&problem, &SpatialGrasp::optimizer_options()).unwrap();
        let statics = grasp.diagnostics(&arm, &sol.equilibrium.poses);
        let plan =
            SpatialGraspPlan::new(&energy, &cylinder, &sol.activations, &PlanOptions::default())
                .unwrap();
        let schedule = Schedule::from_pieces(plan.pieces(7, arm.elements)).unwrap();
        let params = SpatialParameters {
            time_step: 1e-4,
            obstacle: Some(SpatialObstacle::new(cylinder)),
            ..Default::default()
        };
        let mut sim = SpatialSimulator::new(&energy, schedule, params).unwrap();
        let mut rec = SpatialRecording::new(RecordOptions {
            sampling: Sampling::EverySteps(10),
            shape: true,
            probe_times: vec![],
        });
        let clock = Instant::now();
        let run = sim.run_until(plan.final_time, &mut rec);
        let seconds = clock.elapsed().as_secs_f64();
        let shapes = rec.shapes.len() / nodes;
        let deepest = (0..shapes)
            .map(|k| {
                grasp.diagnostics(&arm, &rec.shapes[k * nodes..(k + 1) * nodes]).max_penetration
            })
            .fold(0.0, f64::max);
        let last = sim.state().poses();
        let simulated = grasp.diagnostics(&arm, &last);
        let error = last
            .iter()
            .zip(&sol.equilibrium.poses)
            .map(|(a, b)| (a.position - b.position).norm())
            .fold(0.0, f64::max);
        let rise =
            rec.monotonicity().iter().map(|m| m.relative_rise).fold(f64::NEG_INFINITY, f64::max);
        let r = &sol.report;
        println!(
            "| {what} | ({}, {}, {}), ({:.3}, {:.3}, {:.3}), {radius} | {}{}, {:.2} | {:.3} → {:.3} | {:.1} / {:.1} µm | {:.1} µm | {:.1} mm | {}, {:.1} µm, {} | {} | {:.2}{} |",
            center[0],
            center[1],
            center[2],
            cylinder.axis.x,
            cylinder.axis.y,
            cylinder.axis.z,
            r.iterations,
            if r.converged { "" } else { " (not converged)" },
            r.seconds,
            statics.contact_fraction,
            simulated.contact_fraction,
            statics.max_penetration * 1e6,
            deepest * 1e6,
            error * 1e6,
            plan.rest_gap() * 1e3,
            plan.stages.len(),
            plan.min_gap() * 1e6,
            if plan.clears() { "clears" } else { "cuts" },
            if rise <= 1e-15 {
                format!("non-increasing ({rise:.0e})")
            } else {
                format!("rises {rise:.1e}")
            },
            seconds,
            match run {
                Ok(()) => String::new(),
                Err(e) => format!(" ({e})"),
            }
        );
    }
}
