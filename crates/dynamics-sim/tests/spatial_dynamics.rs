//! The spatial arm in motion: energy, Proposition 2, symmetry, the planar special case,
//! determinism and the time-step limit.

use dynamics_sim::spatial::{
    Drag, SpatialDamping, SpatialJob, SpatialParameters, SpatialRecording, SpatialSimulator,
    SpatialState, SpatialVelocity, run_spatial_batch,
};
use dynamics_sim::{Parameters, RecordOptions, Recording, Sampling, Schedule, SimError, Simulator};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use nalgebra::{UnitQuaternion, Vector3};
use rod_kinematics::Arm;
use rod_kinematics::spatial::{SpatialArm, SpatialPose};
use statics_solver::spatial::solve_spatial;

/// Per group (tm, lm1..lm4, om_right, om_left): every one of the seven active.
const ALL_SEVEN: [f64; 7] = [0.3, 0.2, 0.4, 0.1, 0.05, 0.3, 0.1];

fn coomm(elements: usize) -> SpatialEnergy {
    SpatialEnergy::preset_on(Preset::Coomm, SpatialArm { elements, ..SpatialArm::coomm() }).unwrap()
}

fn uniform(energy: &SpatialEnergy, u: &[f64]) -> Activations {
    Activations::uniform(u, energy.elements()).unwrap()
}

fn every(k: u64) -> SpatialRecording {
    SpatialRecording::new(RecordOptions {
        sampling: Sampling::EverySteps(k),
        shape: false,
        probe_times: vec![],
    })
}

/// The arm at the static equilibrium of `u0`, at rest: a bent, twisted start.
fn bent_start(energy: &SpatialEnergy, u0: &[f64]) -> SpatialState {
    let eq = solve_spatial(energy, &uniform(energy, u0)).unwrap();
    let v = vec![SpatialVelocity::default(); eq.poses.len()];
    SpatialState::from_poses(energy.arm(), &eq.poses, &v).unwrap()
}

fn largest_drift(energy: &SpatialEnergy, start: &SpatialState, h: f64) -> f64 {
    let params =
        SpatialParameters { time_step: h, damping: SpatialDamping::NONE, ..Default::default() };
    let schedule = Schedule::constant(uniform(energy, &[0.0; 7]));
    let mut sim =
        SpatialSimulator::new(energy, schedule, params).unwrap().with_state(start.clone()).unwrap();
    let mut rec = every((1e-3 / h).round() as u64);
    sim.run_until(1.0, &mut rec).unwrap();
    let h0 = rec.samples[0].energy.total();
    rec.samples.iter().map(|s| (s.energy.total() - h0).abs()).fold(0.0, f64::max) / h0
}

/// Released from a bent, twisted equilibrium with every muscle off, undamped: `H` over 1 s
/// varies by O(Δt²) (halving Δt divides the largest deviation by ≈ 4).
#[test]
fn hamiltonian_is_conserved_to_second_order_without_damping() {
    let energy = coomm(50);
    let start = bent_start(&energy, &ALL_SEVEN);
    let coarse = largest_drift(&energy, &start, 8e-5);
    let fine = largest_drift(&energy, &start, 4e-5);
    let ratio = coarse / fine;
    println!("relative H deviation {coarse:.3e} at 8e-5 s, {fine:.3e} at 4e-5 s, ratio {ratio:.3}");
    assert!(coarse < 1e-3 && (3.6..4.4).contains(&ratio), "{coarse:e} {fine:e} {ratio}");
}

/// Damping (COOMM's or the default) with and without COOMM's water drag, activations
/// switched twice: within each constant interval `H` never rises between consecutive
/// steps. (Drag alone, without damping, is too weak at first to hide the integrator's
/// O(Δt²) fluctuation of `H`: relative 5e-13 from rest.)
#[test]
fn hamiltonian_never_rises_within_an_interval_with_damping_and_drag() {
    let energy = coomm(40);
    let mut schedule = Schedule::constant(uniform(&energy, &ALL_SEVEN));
    schedule.switch_to(0.05, uniform(&energy, &[0.0, 0.6, 0.0, 0.0, 0.3, 0.0, 0.5]), 0.0).unwrap();
    schedule.switch_to(0.1, uniform(&energy, &[0.5, 0.0, 0.0, 0.8, 0.0, 0.2, 0.0]), 0.0).unwrap();
    for (damping, drag) in [
        (SpatialDamping::coomm(energy.arm()), Some(Drag::COOMM)),
        (SpatialDamping::default(), Some(Drag::COOMM)),
        (SpatialDamping::coomm(energy.arm()), None),
    ] {
        let params = SpatialParameters { damping, drag, ..Default::default() };
        let mut sim = SpatialSimulator::new(&energy, schedule.clone(), params).unwrap();
        let mut rec = every(1);
        sim.run_until(0.15, &mut rec).unwrap();
        let pieces = rec.monotonicity();
        assert_eq!(pieces.len(), 3);
        for p in &pieces {
            println!(
                "{damping:?} {drag:?}: piece {} rise {:.3e} J ({:.3e})",
                p.piece, p.max_rise, p.relative_rise
            );
            // Observed: every piece's largest step-to-step change is a fall (relative
            // −2e-13 or less); the bound is the round-off of summing H.
            assert!(p.relative_rise <= 1e-15, "{damping:?} {drag:?} {p:?}");
        }
        // It did dissipate: H fell by more than round-off over the last interval.
        let last: Vec<f64> =
            rec.samples.iter().filter(|s| s.piece == Some(2)).map(|s| s.energy.total()).collect();
        assert!(last[0] - last[last.len() - 1] > 1e-6 * last[0].abs());
    }
}

/// Proposition 2 in 3D: every one of the seven groups held on, the default damping, and
/// after 8 s the tip is within 1e-6 m of the 3D statics' equilibrium (observed 7.2e-12 m
/// and 1.4e-10 rad at Δt = 1e-4 s, a quarter of the stable step; asserted at 5e-11 m).
#[test]
fn constant_activations_of_all_seven_groups_settle_on_the_spatial_statics() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let u = uniform(&energy, &ALL_SEVEN);
    let eq = solve_spatial(&energy, &u).unwrap();
    assert!(eq.indefinite_elements.is_empty());
    let params = SpatialParameters { time_step: 1e-4, ..Default::default() };
    let mut sim = SpatialSimulator::new(&energy, Schedule::constant(u), params).unwrap();
    let mut rec = every(10_000);
    sim.run_until(8.0, &mut rec).unwrap();
    let tip = sim.state().tip();
    let distance = (tip.position - eq.tip().position).norm();
    let turn = tip.orientation.angle_to(&eq.tip().orientation);
    println!(
        "tip {:?} vs statics {:?}: {distance:.3e} m, {turn:.3e} rad",
        tip.position,
        eq.tip().position
    );
    assert!((eq.tip().position - SpatialPose::BASE.position).norm() > 0.05);
    assert!(distance <= 5e-11 && turn <= 1e-9, "{distance:e} m, {turn:e} rad");
}

/// `R = BASE r BASE⁻¹` (+90° about `x̂`) and `r` (+90° about `e3`).
fn quarter_turns() -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let base = SpatialPose::BASE.orientation;
    (base * r * base.inverse(), r)
}

/// Turning a moving, bent state by 90° about the base axis and moving each group's
/// activation one fibre on (LM1 → LM2 → LM3 → LM4 → LM1, TM and OM onto themselves)
/// turns the whole trajectory: the two runs agree to round-off.
#[test]
fn quarter_turn_about_the_base_axis_commutes_with_the_simulation() {
    let energy = coomm(30);
    let start = bent_start(&energy, &ALL_SEVEN);
    let (big_r, r) = quarter_turns();
    let n = energy.elements();
    let velocities: Vec<SpatialVelocity> = (0..=n)
        .map(|i| {
            let s = i as f64 / n as f64;
            if i == 0 {
                SpatialVelocity::default()
            } else {
                SpatialVelocity {
                    linear: Vector3::new(0.01 * s, -0.02 * s * s, 0.015 * s),
                    angular: Vector3::new(0.3 * s, -0.2 * s, 0.5 * s),
                }
            }
        })
        .collect();
    let poses = start.poses();
    let turned_poses: Vec<SpatialPose> = poses
        .iter()
        .map(|p| SpatialPose {
            position: big_r * p.position,
            orientation: big_r * p.orientation * r.inverse(),
        })
        .collect();
    let turned_velocities: Vec<SpatialVelocity> = velocities
        .iter()
        .map(|v| SpatialVelocity { linear: big_r * v.linear, angular: r * v.angular })
        .collect();
    let u = [0.1, 0.5, 0.0, 0.2, 0.0, 0.4, 0.05];
    let turned_u = [u[0], u[4], u[1], u[2], u[3], u[5], u[6]];
    let run = |poses: &[SpatialPose], vel: &[SpatialVelocity], u: &[f64]| {
        let state = SpatialState::from_poses(energy.arm(), poses, vel).unwrap();
        let mut sim = SpatialSimulator::new(
            &energy,
            Schedule::constant(uniform(&energy, u)),
            Default::default(),
        )
        .unwrap()
        .with_state(state)
        .unwrap();
        sim.run_until(0.05, &mut every(1000)).unwrap();
        sim.state().clone()
    };
    let a = run(&poses, &velocities, &u);
    let b = run(&turned_poses, &turned_velocities, &turned_u);
    let mut worst = 0.0f64;
    let mut moved = 0.0f64;
    for (pa, pb) in a.poses().iter().zip(b.poses()) {
        worst = worst.max((big_r * pa.position - pb.position).norm());
        worst = worst.max((big_r * pa.orientation * r.inverse()).angle_to(&pb.orientation) * 0.01);
        moved = moved.max((pa.position - start.tip().position).norm());
    }
    println!("turned runs differ by {worst:.3e} m");
    // Observed 1.4e-15 m (3.7e-16 to 5e-16 m before the SIMD blocks rounded their
    // reciprocal square roots and products otherwise).
    assert!(moved > 1e-3 && worst <= 5e-15, "{worst:e}");
}

/// The cdc2021 arm embedded in 3D with its in-plane muscles (lm2 = LM_t, lm4 = LM_b, tm)
/// follows the planar simulator's trajectory.
#[test]
fn planar_arm_embedded_in_3d_reproduces_the_planar_trajectory() {
    let spatial = SpatialEnergy::preset(Preset::Cdc2021);
    let planar = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
    let (lm_t, lm_b, tm) = (0.3, 0.05, 0.2);
    let mut s3 = Schedule::constant(uniform(&spatial, &[tm, 0.0, lm_t, 0.0, lm_b]));
    s3.switch_to(0.2, uniform(&spatial, &[0.0, 0.0, 0.1, 0.0, 0.4]), 0.05).unwrap();
    let mut s2 = Schedule::constant(Activations::uniform(&[lm_t, lm_b, tm], 100).unwrap());
    s2.switch_to(0.2, Activations::uniform(&[0.1, 0.4, 0.0], 100).unwrap(), 0.05).unwrap();
    let mut sim3 = SpatialSimulator::new(&spatial, s3, Default::default()).unwrap();
    let mut sim2 = Simulator::new(&planar, s2, Parameters::default()).unwrap();
    let mut rec2 = Recording::new(RecordOptions {
        sampling: Sampling::EverySteps(1000),
        shape: false,
        probe_times: vec![],
    });
    let mut worst = 0.0f64;
    for k in 1..=40 {
        let t = 0.01 * k as f64;
        sim3.run_until(t, &mut every(1000)).unwrap();
        sim2.run_until(t, &mut rec2).unwrap();
        for (a, b) in sim3.state().poses().iter().zip(sim2.state().poses()) {
            worst = worst.max((a.position.x - b.x).abs()).max((a.position.y - b.y).abs());
            worst = worst.max(a.position.z.abs());
        }
    }
    println!("3D vs planar: {worst:.3e} m over 0.4 s; tip at {:?}", sim3.state().tip().position);
    assert!(sim3.state().tip().position.y.abs() > 0.01);
    // Asked: 1e-9 m; observed 1.5e-15 m.
    assert!(worst <= 2e-14, "{worst:e}");
}

/// The batch gives bit-identical results on one and two threads, and the same as runs
/// alone.
#[test]
fn batch_is_deterministic_across_thread_counts() {
    let energy = coomm(20);
    let jobs: Vec<SpatialJob> = (0..4)
        .map(|k| {
            let mut u = ALL_SEVEN;
            u[k + 1] = 0.9;
            let params = SpatialParameters {
                drag: (k % 2 == 0).then_some(Drag::COOMM),
                ..Default::default()
            };
            SpatialJob {
                simulator: SpatialSimulator::new(
                    &energy,
                    Schedule::constant(uniform(&energy, &u)),
                    params,
                )
                .unwrap(),
                recording: every(100),
                end_time: 0.02,
            }
        })
        .collect();
    let run = |threads: usize| {
        let mut jobs = jobs.clone();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let out = pool.install(|| run_spatial_batch(&mut jobs));
        assert!(out.iter().all(|r| r.is_ok()));
        jobs.into_iter()
            .map(|j| (j.simulator.state().clone(), j.recording.hamiltonian()))
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    let mut alone = jobs[3].simulator.clone();
    alone.run_until(0.02, &mut every(100)).unwrap();
    assert_eq!(&one[3].0, alone.state());
}

/// A time step above the bound is refused with the bound in the message; the bound is
/// tight (15 % above `2/ω̂` the arm diverges, at the accepted step it does not), and a
/// diverging run names the step, time and node.
#[test]
fn unstable_time_step_is_refused_and_divergence_names_the_node() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let u = uniform(&energy, &ALL_SEVEN);
    let sim =
        SpatialSimulator::new(&energy, Schedule::constant(u.clone()), Default::default()).unwrap();
    let bound = sim.stability();
    let limit = bound.max_time_step;
    println!("{bound:?}; 2/ω̂ = {:.4e} s", 2.0 / bound.max_frequency);
    let too_big = SpatialParameters { time_step: 1.01 * limit, ..Default::default() };
    let err = SpatialSimulator::new(&energy, Schedule::constant(u.clone()), too_big).unwrap_err();
    assert!(matches!(err, SimError::UnstableTimeStep { .. }));
    assert!(err.to_string().contains(&format!("{limit:e}")), "{err}");
    let run = |h: f64| {
        let p = SpatialParameters {
            time_step: h,
            allow_unstable_time_step: true,
            ..Default::default()
        };
        let mut sim = SpatialSimulator::new(&energy, Schedule::constant(u.clone()), p).unwrap();
        sim.run_until(1.0, &mut every(1)).map(|_| sim.energy().total())
    };
    let h_ok = run(limit).unwrap();
    assert!(h_ok.is_finite() && h_ok < 1.0);
    match run(1.15 * 2.0 / bound.max_frequency) {
        Err(e @ SimError::NonFiniteNode { .. }) => {
            println!("{e}");
            assert!(e.to_string().contains("node") && e.to_string().contains("step"));
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

/// Reading the state, the loads and `H` between steps does not change the trajectory (the
/// simulator holds each step's closing half drift over to the next step and makes the
/// state at the step's time on demand): bit-identical to a run read only at its end.
#[test]
fn reading_the_state_between_steps_leaves_the_trajectory_unchanged() {
    let energy = coomm(20);
    let schedule = Schedule::constant(uniform(&energy, &ALL_SEVEN));
    let params = SpatialParameters { drag: Some(Drag::COOMM), ..Default::default() };
    let mut read = SpatialSimulator::new(&energy, schedule.clone(), params).unwrap();
    let mut unread = read.clone();
    let mut tips = Vec::new();
    for _ in 0..500 {
        read.step().unwrap();
        tips.push(read.state().tip().position);
        read.energy();
        read.forces();
        unread.step().unwrap();
    }
    assert_eq!(read.state(), unread.state());
    // It did move, and the state read after each step is the step's own.
    assert!((tips[499] - tips[0]).norm() > 1e-5);
    assert_eq!(tips[499], unread.state().tip().position);
}
