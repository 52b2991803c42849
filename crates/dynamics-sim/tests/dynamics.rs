//! The simulator against Proposition 2, the statics, and its own promises.

use dynamics_sim::{
    Damping, Job, Parameters, RecordOptions, Recording, RunStatus, Sampling, Schedule, SimError,
    Simulator, State, run_batch,
};
use muscle_energy::Activations;
use std::ops::ControlFlow;
use test_support::energy;

/// All three muscles active with profiles varying along the arm.
fn activations(n: usize, a: f64) -> Activations {
    let p = |x: f64, y: f64| (0..n).map(|j| a * (x + y * j as f64 / n as f64)).collect::<Vec<_>>();
    Activations::from_profiles(&[p(0.5, 0.3), p(0.2, -0.1), p(0.4, 0.2)]).unwrap()
}

fn every(k: u64) -> Recording {
    Recording::new(RecordOptions {
        sampling: Sampling::EverySteps(k),
        shape: false,
        probe_times: vec![],
    })
}

fn distance(a: rod_kinematics::Pose, b: rod_kinematics::Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// Position Verlet is symplectic: without damping `H` is not conserved exactly but stays
/// within `O(Δt²)` of a conserved modified energy, with no secular drift — as long as the
/// force is smooth. `f_l` jumps at `z = 0.6` (MODEL.md §1), and each time a fibre crosses
/// the jump the energy error takes an `O(Δt)` kick, so with such crossings the error
/// random-walks instead.
///
/// Observed (N = 100, Δt = 1e-5, 1e5 steps from rest, relative to the largest kinetic
/// energy): LM_t = 0.1, no crossing: `|H − H_0|` ≤ 1.0e-7 in every tenth of the run, no
/// drift (asserted: 2e-7, and no tenth 1.5× the first); LM_t = 0.3, TM = 0.1, crossings
/// after 0.4 s: 1.2e-7 before, up to 7.5e-6 after (asserted: 1.5e-5).
#[test]
fn undamped_energy_stays_bounded_over_1e5_steps() {
    let e = energy(100);
    let run = |act: Activations| {
        let p = Parameters { damping: Damping::NONE, ..Parameters::default() };
        let mut sim = Simulator::new(&e, Schedule::constant(act), p).unwrap();
        let mut rec = every(10);
        sim.run_until(1.0, &mut rec).unwrap();
        assert_eq!(sim.steps(), 100_000);
        let h = rec.hamiltonian();
        let t_max = rec.samples.iter().map(|s| s.energy.kinetic()).fold(0.0, f64::max);
        assert!(t_max > 1e-5, "the arm must move: T_max = {t_max}");
        let tenths: Vec<f64> = h
            .chunks(h.len() / 10)
            .map(|c| c.iter().map(|x| (x - h[0]).abs()).fold(0.0, f64::max) / t_max)
            .collect();
        println!(
            "relative |H − H0| per tenth of the run: {:?}",
            tenths.iter().map(|d| format!("{d:.2e}")).collect::<Vec<_>>()
        );
        tenths
    };
    let smooth = run(Activations::uniform(&[0.1, 0.0, 0.0], 100).unwrap());
    let first = smooth[0];
    assert!(smooth.iter().all(|&d| d < 2e-7 && d < 1.5 * first), "{smooth:?}");
    let kinked = run(Activations::uniform(&[0.3, 0.0, 0.1], 100).unwrap());
    assert!(kinked.iter().all(|&d| d < 1.5e-5), "{kinked:?}");
}

/// Prop. 2 in discrete form: with damping and constant activations `H` never rises
/// between steps beyond the integrator's wiggle (position Verlet's `H` at full steps is
/// within `O(Δt²)` of a modified energy that the damping makes decrease; observed: the
/// largest rise per step is about 4e-12 of `H` at Δt = 1e-5, 2e-6 at 2e-4), and the arm
/// settles on the statics solution. The fixed point of the scheme is exactly `∇V_h = 0`,
/// so a Δt close to the limit (and the default damping) reaches it as well as a small one.
#[test]
fn damped_arm_loses_energy_and_settles_on_the_statics_solution() {
    let e = energy(100);
    let act = activations(100, 0.6);
    let p = Parameters { time_step: 1e-4, ..Parameters::default() };
    let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p).unwrap();
    let mut rec = every(1);
    sim.run_until(8.0, &mut rec).unwrap();
    let statics = statics_solver::solve(&e, &act).unwrap();
    let err = distance(sim.state().tip(), statics.tip());
    println!("tip error after 8 s: {err:.3e} m; static tip {:?}", statics.tip());
    assert!(err < 1e-6, "tip {err} m from the static tip");
    let mono = rec.monotonicity();
    assert_eq!(mono.len(), 1);
    let t_max = rec.samples.iter().map(|s| s.energy.kinetic()).fold(0.0, f64::max);
    let omega_dt = sim.stability().max_frequency * 1e-4;
    println!(
        "largest rise {:.3e} J ({:.3e} of H); T_max {t_max:.3e} J",
        mono[0].max_rise, mono[0].relative_rise
    );
    // Allowed wiggle: 1e-3 (ω_max Δt)² T_max.
    assert!(mono[0].max_rise <= 1e-3 * omega_dt * omega_dt * t_max);
    // And over 10 ms windows H strictly falls while the arm moves.
    let h = rec.hamiltonian();
    assert!(h.windows(101).step_by(100).take(100).all(|w| w[100] < w[0]));
}

/// The paper's per-length damping (γ = 0.02) is dissipative too. Its rotational decay
/// rate at the tip is ~1e7 s⁻¹ (λΔt ≫ 1): the exact damped kick lets the tip angle creep
/// at its terminal rate `f/(λm)` instead of freezing it (a bare `e^(−λΔt)` factor leaves
/// it at ~1e-24 rad, MODEL.md §5). The creep is slow — minutes — which is why it is not
/// the default.
#[test]
fn per_length_damping_dissipates_without_freezing_the_tip() {
    let e = energy(50);
    let act = activations(50, 0.5);
    let p = Parameters { time_step: 1e-4, damping: Damping::PAPER, ..Parameters::default() };
    let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p).unwrap();
    let mut rec = every(10);
    sim.run_until(1.0, &mut rec).unwrap();
    let mono = rec.monotonicity();
    let h = rec.hamiltonian();
    println!(
        "tip θ after 1 s: {} rad; H {} → {} J; {mono:?}",
        sim.state().tip().theta,
        h[0],
        h[h.len() - 1]
    );
    assert!(mono[0].relative_rise < 1e-6, "{mono:?}");
    assert!(h[h.len() - 1] < h[0]);
    assert!(sim.state().tip().theta > 1e-3);
}

#[test]
fn zero_activation_from_rest_stays_exactly_at_rest() {
    let e = energy(100);
    let mut sim =
        Simulator::new(&e, Schedule::constant(Activations::zeros(3, 100)), Parameters::default())
            .unwrap();
    let mut rec = every(100);
    sim.run_until(0.05, &mut rec).unwrap();
    assert_eq!(sim.state(), &State::rest(e.arm()));
    assert!(rec.samples.iter().all(|s| s.energy.total() == 0.0));
}

fn schedule(n: usize) -> Schedule {
    let mut s = Schedule::constant(activations(n, 1.0));
    s.switch_to(0.01, activations(n, 0.3), 0.005).unwrap();
    s.switch_to(0.02, Activations::uniform(&[0.0, 0.7, 0.2], n).unwrap(), 0.0).unwrap();
    s
}

#[test]
fn two_runs_are_bit_identical() {
    let e = energy(40);
    let run = || {
        let mut sim = Simulator::new(&e, schedule(40), Parameters::default()).unwrap();
        let mut rec = Recording::new(RecordOptions {
            sampling: Sampling::Rate(1000.0),
            shape: true,
            probe_times: vec![0.01, 0.02],
        });
        sim.run_until(0.03, &mut rec).unwrap();
        (sim.state().clone(), rec)
    };
    let (a, ra) = run();
    let (b, rb) = run();
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    assert_eq!(ra.samples.len(), 31);
}

#[test]
fn a_run_in_chunks_equals_one_run() {
    let e = energy(30);
    let mut one = Simulator::new(&e, schedule(30), Parameters::default()).unwrap();
    let mut r1 = every(50);
    one.run_until(0.03, &mut r1).unwrap();
    let mut chunked = Simulator::new(&e, schedule(30), Parameters::default()).unwrap();
    let mut r2 = every(50);
    for t in [0.007, 0.0125, 0.03] {
        chunked.run_until(t, &mut r2).unwrap();
    }
    assert_eq!(one.state(), chunked.state());
    assert_eq!(r1, r2);
}

#[test]
fn batch_equals_one_by_one() {
    let e = energy(30);
    let make = |k: usize| {
        let p = Parameters {
            damping: Damping::MassProportional { rate: 2.0 + k as f64 },
            ..Parameters::default()
        };
        Job {
            simulator: Simulator::new(&e, schedule(30), p).unwrap(),
            recording: every(25),
            end_time: 0.025,
        }
    };
    let mut jobs: Vec<Job> = (0..6).map(make).collect();
    let results = run_batch(&mut jobs);
    for (k, (job, res)) in jobs.iter().zip(results).enumerate() {
        assert_eq!(res.unwrap(), RunStatus::Finished);
        let mut alone = make(k);
        alone.simulator.run_until(alone.end_time, &mut alone.recording).unwrap();
        assert_eq!(job.simulator.state(), alone.simulator.state());
        assert_eq!(job.recording, alone.recording);
    }
}

#[test]
fn probes_hold_the_state_just_before_each_switch() {
    let e = energy(30);
    let s = schedule(30);
    let mut sim = Simulator::new(&e, s.clone(), Parameters::default()).unwrap();
    let mut times = s.switch_times();
    times.push(0.03);
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::Rate(1000.0),
        shape: true,
        probe_times: times,
    });
    sim.run_until(0.03, &mut rec).unwrap();
    assert_eq!(rec.probes.len(), 3);
    assert_eq!(rec.probes[0].step, 1000);
    assert_eq!(rec.probes[2].tip, sim.state().tip());
    // The sample at the switch still belongs to the piece before it.
    let at_switch = rec.samples.iter().find(|x| x.step == 1000).unwrap();
    assert_eq!(at_switch.piece, Some(0));
    assert_eq!(rec.probes[0].tip, at_switch.tip);
    // Shapes: N + 1 poses per sample, in PyElastica's layout too.
    assert_eq!(rec.shapes.len(), 31 * rec.samples.len());
    assert_eq!(rec.position_collection().len(), rec.samples.len() * 3 * 31);
    assert_eq!(rec.radius_collection().len(), rec.samples.len() * 31);
    assert_eq!(rec.shape(3).last().copied(), Some(rec.samples[3].tip));
}

#[test]
fn progress_callback_stops_a_run_and_keeps_the_recording() {
    let e = energy(30);
    let mut sim = Simulator::new(&e, schedule(30), Parameters::default()).unwrap();
    let mut rec = every(100);
    let mut calls = 0;
    let status = sim
        .run_until_with(1.0, &mut rec, 500, |p| {
            calls += 1;
            if p.step >= 1500 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        })
        .unwrap();
    assert_eq!(status, RunStatus::Stopped);
    assert_eq!((calls, sim.steps()), (3, 1500));
    assert_eq!(rec.samples.len(), 16);
    // It can go on from there.
    assert_eq!(sim.run_until(0.02, &mut rec).unwrap(), RunStatus::Finished);
    assert_eq!(rec.samples.len(), 21);
}

#[test]
fn time_step_above_the_estimate_is_refused_with_the_estimate() {
    let e = energy(100);
    let sched = Schedule::constant(Activations::zeros(3, 100));
    let est = Simulator::new(&e, sched.clone(), Parameters::default()).unwrap().stability();
    // MODEL.md §5: 2/ω_max ≈ 5.64e-4 s for the paper's arm (ω_max ≈ 3545 rad/s).
    assert!((est.max_time_step / 5.64e-4 - 1.0).abs() < 2e-3, "{est:?}");
    let above = Parameters { time_step: 1.01 * est.max_time_step, ..Parameters::default() };
    match Simulator::new(&e, sched.clone(), above) {
        Err(SimError::UnstableTimeStep { limit, .. }) => assert_eq!(limit, est.max_time_step),
        other => panic!("expected a refusal, got {other:?}"),
    }
    let msg = Simulator::new(&e, sched.clone(), above).unwrap_err().to_string();
    assert!(msg.contains("5.64"), "{msg}");
    let below = Parameters { time_step: 0.99 * est.max_time_step, ..Parameters::default() };
    assert!(Simulator::new(&e, sched, below).is_ok());
}

#[test]
fn forced_unstable_run_ends_with_the_non_finite_error() {
    let e = energy(50);
    let est = Simulator::new(&e, Schedule::constant(activations(50, 0.5)), Parameters::default())
        .unwrap()
        .stability();
    let p = Parameters {
        time_step: 1.5 * est.max_time_step,
        allow_unstable_time_step: true,
        ..Parameters::default()
    };
    let mut sim = Simulator::new(&e, Schedule::constant(activations(50, 0.5)), p).unwrap();
    let mut rec = every(10);
    let err = sim.run_until(100.0, &mut rec).unwrap_err();
    let SimError::NonFinite { step, element, .. } = err.clone() else { panic!("{err}") };
    println!("{err}");
    assert!(step > 0 && step < 1_000_000 && element < 50);
    assert!(rec.samples.iter().all(|s| s.energy.total().is_finite() && s.tip.x.is_finite()));
    // The simulator stays failed.
    assert_eq!(sim.step().unwrap_err(), err);
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    let e = energy(10);
    let s = || Schedule::constant(Activations::zeros(3, 10));
    for p in [
        Parameters { time_step: 0.0, ..Parameters::default() },
        Parameters { time_step: f64::NAN, ..Parameters::default() },
        Parameters { density: Some(-1.0), ..Parameters::default() },
        Parameters {
            damping: Damping::MassProportional { rate: f64::INFINITY },
            ..Parameters::default()
        },
    ] {
        assert!(matches!(Simulator::new(&e, s(), p), Err(SimError::Parameter { .. })));
    }
    assert!(
        Simulator::new(&e, Schedule::constant(Activations::zeros(3, 11)), Parameters::default())
            .is_err()
    );
    let mut sim = Simulator::new(&e, s(), Parameters::default()).unwrap();
    let mut bad = Recording::new(RecordOptions {
        sampling: Sampling::Rate(-1.0),
        shape: false,
        probe_times: vec![],
    });
    assert!(sim.run_until(0.01, &mut bad).is_err());
    assert!(sim.run_until(f64::NAN, &mut every(1)).is_err());
}

/// The grasp's disc in the path of a curling arm: the arm wraps against it without
/// passing through, `H = T + V_h + V_c` keeps falling, and an obstacle out of reach
/// changes nothing at all.
#[test]
fn obstacle_stops_the_arm_and_keeps_energy_non_increasing() {
    use dynamics_sim::Obstacle;
    use rod_kinematics::Disc;
    let e = energy(50);
    let act = Activations::uniform(&[0.4, 0.0, 0.0], 50).unwrap();
    let free_tip = statics_solver::solve(&e, &act).unwrap().tip();
    let disc = Disc::new([0.14, 0.06], 0.02).unwrap();
    let obstacle = Obstacle { disc, stiffness: 2e4 };
    let p = Parameters { time_step: 5e-5, obstacle: Some(obstacle), ..Parameters::default() };
    let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p).unwrap();
    let mut rec = Recording::new(RecordOptions {
        sampling: Sampling::EverySteps(1),
        shape: true,
        probe_times: vec![],
    });
    sim.run_until(3.0, &mut rec).unwrap();
    let mono = rec.monotonicity();
    println!("{mono:?}; tip {:?} (free static tip {free_tip:?})", sim.state().tip());
    assert!(mono[0].relative_rise < 1e-6);
    let contact = rec.samples.iter().map(|s| s.energy.contact_potential).fold(0.0, f64::max);
    assert!(contact > 0.0, "the arm must touch the disc");
    let radii = e.arm().node_radii();
    let deepest = rec
        .shapes
        .chunks(51)
        .flat_map(|shape| {
            shape.iter().zip(&radii).map(|(q, r)| 0.02 + r - (q.x - 0.14).hypot(q.y - 0.06))
        })
        .fold(f64::MIN, f64::max);
    println!("deepest overlap {deepest:.3e} m");
    assert!(deepest > 0.0 && deepest < 1e-3);
    assert!(distance(sim.state().tip(), free_tip) > 0.01, "the disc must change the outcome");

    let far = Obstacle { disc: Disc { center: [5.0, 0.06].into(), ..disc }, ..obstacle };
    let run = |obstacle| {
        let p = Parameters { time_step: 5e-5, obstacle, ..Parameters::default() };
        let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p).unwrap();
        sim.run_until(0.05, &mut every(100)).unwrap();
        sim.state().clone()
    };
    assert_eq!(run(Some(far)), run(None));
}

/// The estimate tracks the real limit of the nonlinear arm (N = 100, strong and weak
/// activations of all three muscles, from rest): 8000 steps at 0.97 × the estimate stay
/// bounded, at 1.25 × they diverge into the non-finite error. (Bisection in the bench
/// finds the measured limit at 1.01–1.08 × the estimate for N = 100 and 200, and at
/// 0.91 × for N = 50 under the strongest activations: see docs/performance.md.)
#[test]
fn stability_estimate_separates_stable_from_unstable_steps() {
    let e = energy(100);
    for scale in [0.25, 1.0] {
        let act = activations(100, scale);
        let est = Simulator::new(&e, Schedule::constant(act.clone()), Parameters::default())
            .unwrap()
            .stability();
        let run = |factor: f64| {
            let p = Parameters {
                time_step: factor * est.max_time_step,
                allow_unstable_time_step: true,
                ..Parameters::default()
            };
            let mut sim = Simulator::new(&e, Schedule::constant(act.clone()), p).unwrap();
            for _ in 0..8000 {
                if sim.step().is_err() || sim.state().tip().x.abs() > 1.0 {
                    return false;
                }
            }
            true
        };
        assert!(run(0.97), "scale {scale}: unstable below the estimate {est:?}");
        assert!(!run(1.25), "scale {scale}: stable well above the estimate {est:?}");
    }
}
