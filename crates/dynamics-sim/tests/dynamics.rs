//! The simulator against Proposition 2, the statics, and its own promises.

use dynamics_sim::{
    Damping, Job, Parameters, RecordOptions, Recording, RunStatus, Sampling, Schedule, SimError,
    Simulator, State, run_batch,
};
use muscle_energy::{Activations, StoredEnergy};
use rod_kinematics::Arm;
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
fn time_step_above_the_bound_is_refused_with_the_bound() {
    let e = energy(100);
    let sched = Schedule::constant(Activations::zeros(3, 100));
    let est = Simulator::new(&e, sched.clone(), Parameters::default()).unwrap().stability();
    // MODEL.md §5: ω_max ≈ 3545 rad/s for the paper's passive arm, 2/ω_max ≈ 5.64e-4 s.
    assert!((est.passive_frequency / 3545.46 - 1.0).abs() < 1e-4, "{est:?}");
    assert!(est.max_frequency > est.passive_frequency);
    let above = Parameters { time_step: 1.01 * est.max_time_step, ..Parameters::default() };
    match Simulator::new(&e, sched.clone(), above) {
        Err(SimError::UnstableTimeStep { limit, max_frequency, .. }) => {
            assert_eq!((limit, max_frequency), (est.max_time_step, est.max_frequency))
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let msg = Simulator::new(&e, sched.clone(), above).unwrap_err().to_string();
    assert!(msg.contains(&format!("{:e}", est.max_time_step)), "{msg}");
    let below = Parameters { time_step: 0.99 * est.max_time_step, ..Parameters::default() };
    assert!(Simulator::new(&e, sched, below).is_ok());
}

#[test]
fn forced_unstable_run_ends_with_the_non_finite_error() {
    let e = energy(50);
    let est = Simulator::new(&e, Schedule::constant(activations(50, 0.5)), Parameters::default())
        .unwrap()
        .stability();
    // The accepted step is a bound with a margin: this arm's limit is ≈ 2.6 × it.
    let p = Parameters {
        time_step: 4.0 * est.max_time_step,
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

/// A deterministic stream of numbers in `[0, 1)` (xorshift64).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Activations of one of three kinds: a vertex of the box (every value 0 or 1),
    /// independent values in `[0, 1]`, or smooth profiles along the arm.
    fn activations(&mut self, n: usize) -> Activations {
        let kind = (3.0 * self.uniform()) as usize;
        let profiles: Vec<Vec<f64>> = (0..3)
            .map(|_| {
                let (a, b) = (self.uniform(), self.uniform());
                (0..n)
                    .map(|j| match kind {
                        0 => (self.uniform() < 0.5) as u8 as f64,
                        1 => self.uniform(),
                        _ => a + (b - a) * j as f64 / n as f64,
                    })
                    .collect()
            })
            .collect();
        Activations::from_profiles(&profiles).unwrap()
    }
}

#[test]
fn set_activations_at_the_switch_steps_equals_the_schedule_bit_for_bit() {
    let n = 30;
    let e = energy(n);
    let pieces = [
        (0.0, activations(n, 1.0)),
        (0.004, activations(n, 0.3)),
        (0.0105, Activations::uniform(&[0.0, 0.7, 0.2], n).unwrap()),
        (0.017, Activations::zeros(3, n)),
    ];
    let schedule =
        Schedule::from_pieces(pieces.iter().map(|(t, a)| (*t, 0.0, a.clone())).collect()).unwrap();
    let options = RecordOptions {
        sampling: Sampling::EverySteps(7),
        shape: true,
        probe_times: schedule.switch_times(),
    };
    let p = Parameters::default();
    let end = 0.025;
    let mut scheduled = Simulator::new(&e, schedule, p).unwrap();
    let mut r1 = Recording::new(options.clone());
    scheduled.run_until(end, &mut r1).unwrap();
    assert_eq!(r1.samples.last().unwrap().piece, Some(3));

    let mut by_hand = Simulator::new(&e, Schedule::constant(pieces[0].1.clone()), p).unwrap();
    let mut r2 = Recording::new(options.clone());
    for (t, a) in &pieces[1..] {
        by_hand.run_until(*t, &mut r2).unwrap();
        by_hand.set_activations(a).unwrap();
    }
    by_hand.run_until(end, &mut r2).unwrap();
    assert_eq!(scheduled.state(), by_hand.state());
    assert_eq!(r1, r2);

    // A controller asked at every step, answering what the schedule holds then.
    let h = p.time_step;
    let mut replay = |t: f64, _: &State, a: &mut Activations| {
        let k = pieces.iter().rposition(|(s, _)| (s / h).round() <= (t / h).round()).unwrap();
        *a = pieces[k].1.clone();
    };
    let mut controlled = Simulator::new(&e, Schedule::constant(pieces[0].1.clone()), p).unwrap();
    let mut r3 = Recording::new(options);
    controlled.run_controlled(end, 1, &mut replay, &mut r3).unwrap();
    assert_eq!(scheduled.state(), controlled.state());
    assert_eq!(r1, r3);
}

/// The arm at a bent, sheared and shortened configuration (strains varying along it).
fn deformed(n: usize) -> State {
    let arm = Arm { elements: n, ..Arm::default() };
    let l = arm.element_length();
    let mut poses = vec![rod_kinematics::Pose::BASE];
    for j in 0..n {
        let s = j as f64 / n as f64;
        let (nu1, nu2, kappa) = (0.7 + 0.25 * s, 0.03 * (1.0 - s), 8.0 * s);
        let q = poses[j];
        let mid = q.theta + 0.5 * l * kappa;
        poses.push(rod_kinematics::Pose::new(
            q.x + l * (mid.cos() * nu1 - mid.sin() * nu2),
            q.y + l * (mid.sin() * nu1 + mid.cos() * nu2),
            q.theta + l * kappa,
        ));
    }
    State::from_poses(&arm, &poses, &vec![dynamics_sim::NodeVelocity::default(); n + 1]).unwrap()
}

/// `ω_max` of the arm linearised about `state` under `act`, rebuilt from scratch: `K` by
/// central differences of the simulator's nodal forces, the largest eigenvalue of
/// `M^{-1/2} K M^{-1/2}` by a dense symmetric eigensolver.
fn linearised_frequency(e: &StoredEnergy, state: &State, act: &Activations) -> f64 {
    let n = e.elements();
    let arm = e.arm();
    let p = Parameters { allow_unstable_time_step: true, ..Parameters::default() };
    let sim = Simulator::new(e, Schedule::constant(act.clone()), p).unwrap();
    let mass = sim.mass().clone();
    let (poses, velocities) = (state.poses(), state.velocities());
    let forces = |col: usize, delta: f64| {
        let mut q = poses.clone();
        let node = &mut q[col / 3 + 1];
        match col % 3 {
            0 => node.x += delta,
            1 => node.y += delta,
            _ => node.theta += delta,
        }
        let s = State::from_poses(arm, &q, &velocities).unwrap();
        sim.clone().with_state(s).unwrap().forces()
    };
    let dim = 3 * n;
    let scale = |k: usize| if k % 3 == 2 { 1.0 } else { arm.element_length() };
    let mut k = nalgebra::DMatrix::zeros(dim, dim);
    for col in 0..dim {
        let eps = 1e-6 * scale(col);
        let (plus, minus) = (forces(col, eps), forces(col, -eps));
        for row in 0..dim {
            let (i, c) = (row / 3, row % 3);
            k[(row, col)] = -(plus[i][c] - minus[i][c]) / (2.0 * eps);
        }
    }
    let m = |k: usize| {
        let i = k / 3 + 1;
        if k % 3 == 2 { mass.rotational[i] } else { mass.translational[i] }
    };
    let a = nalgebra::DMatrix::from_fn(dim, dim, |r, c| {
        0.5 * (k[(r, c)] + k[(c, r)]) / (m(r) * m(c)).sqrt()
    });
    let top = nalgebra::SymmetricEigen::new(a).eigenvalues.max();
    top.max(0.0).sqrt()
}

/// The bound holds for the box: no activation in `[0, 1]` — its vertices, random values,
/// random profiles — gives the arm linearised about its initial state a higher frequency
/// than `ω̂`, at rest and at a deformed state (there the fibres sit on the steep part of
/// `f_l` and the elastic stress is large).
#[test]
fn no_activation_in_the_box_exceeds_the_stability_bound() {
    let n = 8;
    let e = energy(n);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (name, state) in [("rest", State::rest(e.arm())), ("deformed", deformed(n))] {
        let sim =
            Simulator::new(&e, Schedule::constant(Activations::zeros(3, n)), Parameters::default())
                .unwrap()
                .with_state(state.clone())
                .unwrap();
        let bound = sim.stability().max_frequency;
        let mut cases: Vec<Activations> = (0..8)
            .map(|v| {
                let u = [v & 1, (v >> 1) & 1, (v >> 2) & 1].map(|b| b as f64);
                Activations::uniform(&u, n).unwrap()
            })
            .collect();
        cases.extend((0..48).map(|_| rng.activations(n)));
        let worst = cases.iter().map(|a| linearised_frequency(&e, &state, a)).fold(0.0, f64::max);
        let passive = linearised_frequency(&e, &state, &Activations::zeros(3, n));
        println!(
            "{name}: largest ω_max {worst:.2} rad/s, bound {bound:.2} rad/s ({:.3}); passive {passive:.2} rad/s against {:.2}",
            worst / bound,
            sim.stability().passive_frequency
        );
        assert!(worst <= bound * (1.0 + 1e-6), "{name}: ω_max {worst} above the bound {bound}");
        assert!((passive / sim.stability().passive_frequency - 1.0).abs() < 1e-6);
    }
}

/// The measured stability limit is at least the accepted step, for N = 25 … 400 and
/// activations from a quarter of the profiles to every muscle fully on: 8000 steps at
/// `max_time_step` from a slightly disturbed rest (every mode excited) stay bounded, and
/// so do 20 000 steps under a controller jumping to random activations every 1000
/// steps. The margin is not idle: at 2 × `2/ω̂` the fully active LM_t diverges.
#[test]
fn accepted_time_step_is_stable_for_every_arm_size_and_activation() {
    let mut rng = Rng(42);
    for n in [25, 50, 100, 200, 400] {
        let e = energy(n);
        let arm = e.arm().clone();
        let l = arm.element_length();
        let noise = |i: usize, k: usize| 1e-9 * (1.7 * i as f64 + 0.9 * k as f64).sin();
        let poses: Vec<rod_kinematics::Pose> = (0..=n)
            .map(|i| match i {
                0 => rod_kinematics::Pose::BASE,
                _ => {
                    rod_kinematics::Pose::new(i as f64 * l + noise(i, 0), noise(i, 1), noise(i, 2))
                }
            })
            .collect();
        let seeded = State::from_poses(&arm, &poses, &vec![Default::default(); n + 1]).unwrap();
        let start = |act: &Activations, dt: f64| {
            let p = Parameters {
                time_step: dt,
                allow_unstable_time_step: true,
                ..Parameters::default()
            };
            Simulator::new(&e, Schedule::constant(act.clone()), p)
                .unwrap()
                .with_state(seeded.clone())
                .unwrap()
        };
        let bounded = |sim: &Simulator| sim.state().tip().x.abs() < 1.0;
        let limit = start(&Activations::zeros(3, n), 1e-5).stability().max_time_step;
        let mut cases: Vec<Activations> = [0.25, 1.0].map(|s| activations(n, s)).to_vec();
        for u in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]] {
            cases.push(Activations::uniform(&u, n).unwrap());
        }
        for (k, act) in cases.iter().enumerate() {
            let mut sim = start(act, limit);
            let stable = (0..8000).all(|_| sim.step().is_ok() && bounded(&sim));
            assert!(stable, "N = {n}, case {k}: diverged at the accepted Δt = {limit:e} s");
        }
        let mut sim = start(&cases[0], limit);
        let mut jump = |_: f64, _: &State, a: &mut Activations| *a = rng.activations(n);
        let mut rec = every(u64::MAX);
        let outcome = sim.run_controlled(20_000.0 * limit, 1000, &mut jump, &mut rec);
        assert!(outcome.is_ok() && bounded(&sim), "N = {n}: diverged under the controller");
        let beyond = 2.0 * limit / dynamics_sim::stability::SAFETY_FACTOR;
        let mut sim = start(&cases[2], beyond);
        let stable = (0..8000).all(|_| sim.step().is_ok() && bounded(&sim));
        assert!(!stable, "N = {n}: LM_t stable at {beyond:e} s, 2 × 2/ω̂");
    }
}

/// Prop. 2 between changes: under a controller that jumps to random activations every
/// 3 ms (box vertices, random values, random profiles), `H` never rises within a
/// constant interval beyond the integrator's error. Observed: 19 of the 20 intervals
/// never rise at all; one rises by 5.9e-6 T_max in one step — jagged activations drive
/// fibres across the jump of `f_l` at z = 0.6, where position Verlet's energy error is
/// O(Δt), not O(Δt²) (see the undamped test). Allowed: 1e-5 T_max per step.
#[test]
fn energy_never_rises_within_an_interval_under_a_random_controller() {
    let n = 40;
    let e = energy(n);
    let mut rng = Rng(7);
    let mut sim =
        Simulator::new(&e, Schedule::constant(Activations::zeros(3, n)), Parameters::default())
            .unwrap();
    let mut rec = every(1);
    let mut random = |_: f64, _: &State, a: &mut Activations| *a = rng.activations(n);
    sim.run_controlled(0.06, 300, &mut random, &mut rec).unwrap();
    let mono = rec.monotonicity();
    assert_eq!(mono.len(), 20, "one interval per change");
    // The sample at a change still belongs to the interval before it.
    assert!(mono.iter().all(|m| m.pairs >= 299), "{mono:?}");
    let t_max = rec.samples.iter().map(|s| s.energy.kinetic()).fold(0.0, f64::max);
    let worst = mono.iter().map(|m| m.max_rise).fold(f64::MIN, f64::max);
    let rising = mono.iter().filter(|m| m.max_rise > 0.0).count();
    println!(
        "largest rise within an interval {worst:.3e} J = {:.2e} T_max ({rising} of 20 intervals rise); T_max {t_max:.3e} J",
        worst / t_max
    );
    assert!(t_max > 1e-6, "the arm must move");
    assert!(worst <= 1e-5 * t_max && rising <= 2, "{mono:?}");
    // Across the changes H does jump (V_h(α) changes with α): the intervals matter.
    let h = rec.hamiltonian();
    let jumps = (1..20).map(|k| (h[300 * k + 1] - h[300 * k]).abs()).fold(0.0, f64::max);
    assert!(jumps > 1e3 * worst.max(0.0), "largest jump at a change {jumps:e} J");
}

/// Disturbance rejection: a blow on the tip mid-reach (0.3 s into the response) changes
/// the tip's momentum by exactly the impulse, sets the arm swinging, and the damped arm
/// returns to the same equilibrium, the statics solution of its activations (Prop. 2:
/// the equilibrium is the minimiser of `V_h`, whatever the state the arm starts from).
#[test]
fn a_blow_on_the_tip_mid_reach_decays_back_to_the_planned_equilibrium() {
    let n = 50;
    let e = energy(n);
    let act = activations(n, 0.6);
    let planned = statics_solver::solve(&e, &act).unwrap().tip();
    let p = Parameters { time_step: 5e-5, ..Parameters::default() };
    let mut sim = Simulator::new(&e, Schedule::constant(act), p).unwrap();
    let mut rec = every(20);
    sim.run_until(0.3, &mut rec).unwrap();
    let mut calm = sim.clone();
    let mut calm_rec = rec.clone();
    let before = sim.state().velocity(n).unwrap();
    let impulse = [2e-5, -3e-5, 1e-8];
    sim.apply_impulse(n, impulse).unwrap();
    let after = sim.state().velocity(n).unwrap();
    let m = sim.mass();
    assert_eq!(after.vx - before.vx, impulse[0] / m.translational[n]);
    assert_eq!(after.vy - before.vy, impulse[1] / m.translational[n]);
    assert_eq!(after.omega - before.omega, impulse[2] / m.rotational[n]);
    assert!(sim.apply_impulse(0, impulse).is_err() && sim.apply_impulse(n + 1, impulse).is_err());
    assert!(sim.apply_impulse(n, [f64::NAN, 0.0, 0.0]).is_err());
    let kicked = rec.samples.len();
    sim.run_until(8.0, &mut rec).unwrap();
    calm.run_until(8.0, &mut calm_rec).unwrap();
    // How far the blow throws the tip off the path it was on.
    let excursion = rec.samples[kicked..]
        .iter()
        .zip(&calm_rec.samples[kicked..])
        .map(|(a, b)| distance(a.tip, b.tip))
        .fold(0.0, f64::max);
    let err = distance(sim.state().tip(), planned);
    println!("largest tip excursion after the blow {excursion:.3e} m; final error {err:.3e} m");
    assert!(excursion > 1e-3, "the blow must move the tip");
    assert!(err < 1e-9, "tip {err} m from the planned equilibrium");
}
