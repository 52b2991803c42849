//! The spatial arm against a rigid cylinder: the contact's forces are the exact negative
//! gradient of its penalty, `H = T + V_h + V_c` never rises within an interval, the arm
//! does not pass through the object, a zero stiffness is a ghost and the stable `Δt`
//! counts the contact's springs.

use dynamics_sim::spatial::{
    SpatialObstacle, SpatialParameters, SpatialRecording, SpatialSimulator, SpatialState,
    SpatialVelocity,
};
use dynamics_sim::{RecordOptions, Sampling, Schedule, SimError};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use rod_kinematics::spatial::rotation::exp_quaternion;
use rod_kinematics::spatial::{Cylinder, SpatialArm, SpatialPose, SpatialStrain, integrate};
use statics_solver::spatial::solve_spatial;

const ELEMENTS: usize = 6;

fn simulator(
    energy: &SpatialEnergy,
    u: &Activations,
    poses: &[SpatialPose],
    obstacle: SpatialObstacle,
) -> SpatialSimulator {
    let params = SpatialParameters {
        obstacle: Some(obstacle),
        allow_unstable_time_step: true,
        ..Default::default()
    };
    let sim = SpatialSimulator::new(energy, Schedule::constant(u.clone()), params).unwrap();
    let v = vec![SpatialVelocity::default(); poses.len()];
    sim.with_state(SpatialState::from_poses(energy.arm(), poses, &v).unwrap()).unwrap()
}

/// `V_h + V_c`, J.
fn potential(
    energy: &SpatialEnergy,
    u: &Activations,
    poses: &[SpatialPose],
    obstacle: SpatialObstacle,
) -> (f64, f64) {
    let e = simulator(energy, u, poses, obstacle).energy();
    (e.potential + e.contact_potential, e.contact_potential)
}

fn strains() -> impl Strategy<Value = Vec<SpatialStrain>> {
    prop::collection::vec(
        (prop::array::uniform3(-0.1..0.1f64), prop::array::uniform3(-6.0..6.0f64)),
        ELEMENTS,
    )
    .prop_map(|v| {
        v.into_iter()
            .map(|(n, k)| {
                SpatialStrain::new(
                    Vector3::new(n[0], n[1], 1.0 + n[2]),
                    Vector3::new(k[0], k[1], k[2]),
                )
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2021),
        ..ProptestConfig::default()
    })]

    /// `−∂(V_h + V_c)/∂r_i` and `−∂/∂θ_i` by central differences of the total potential,
    /// for random arms pressed 0–3 mm into random cylinders (random axis, radius and
    /// length, so that sides, caps and rims all press), at a stiffness that makes the
    /// contact forces as large as the elastic ones.
    #[test]
    fn contact_forces_are_the_negative_gradient_of_the_total_energy(
        w in strains(),
        u in prop::collection::vec(0.0..1.0f64, 7 * ELEMENTS),
        node in 2..=ELEMENTS,
        direction in prop::array::uniform3(-1.0..1.0f64),
        axis in prop::array::uniform3(-1.0..1.0f64),
        radius in 0.01..0.03f64,
        length in 0.01..0.2f64,
        depth in 0.0..0.003f64,
    ) {
        let arm = SpatialArm { elements: ELEMENTS, ..SpatialArm::coomm() };
        let energy = SpatialEnergy::preset_on(Preset::Coomm, arm.clone()).unwrap();
        let u = Activations::from_element_major(7, u).unwrap();
        let poses = integrate(arm.element_length(), &w);
        let direction = Vector3::from(direction);
        prop_assume!(direction.norm() > 0.1 && Vector3::from(axis).norm() > 0.1);
        // A cylinder whose surface lies `depth` inside node `node`'s surface, its centre
        // beyond the node along `direction` (the distance by bisection: the gap grows from
        // −min(R, L/2) − φ at the node).
        let probe = Cylinder::new([0.0; 3], axis, radius, length).unwrap();
        let phi = arm.radius_at(node as f64 * arm.element_length());
        let at = |t: f64| Cylinder { center: poses[node].position + direction.normalize() * t, ..probe };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if at(mid).surface_gap(&poses[node].position, phi) < -depth { lo = mid } else { hi = mid }
        }
        let cylinder = at(lo);
        let obstacle = SpatialObstacle { cylinder, stiffness: 3e4 };
        let (_, contact) = potential(&energy, &u, &poses, obstacle);
        prop_assume!(contact > 0.0);
        let loads = simulator(&energy, &u, &poses, obstacle).forces();
        let (hr, ht) = (1e-7, 1e-6);
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        let mut contact_scale = 0.0f64;
        for i in 1..=ELEMENTS {
            let mut fd = Vector6::zeros();
            for k in 0..6 {
                let shifted = |sign: f64| {
                    let mut p = poses.clone();
                    if k < 3 {
                        p[i].position[k] += sign * hr;
                    } else {
                        p[i].orientation =
                            p[i].orientation * exp_quaternion(&Vector3::ith(k - 3, sign * ht));
                    }
                    potential(&energy, &u, &p, obstacle).0
                };
                let h = if k < 3 { hr } else { ht };
                fd[k] = -(shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            }
            let (f, tau) = loads[i - 1];
            let analytic = Vector6::new(f.x, f.y, f.z, tau.x, tau.y, tau.z);
            let l = arm.element_length();
            let s = Vector6::new(1.0, 1.0, 1.0, 1.0 / l, 1.0 / l, 1.0 / l);
            worst = worst.max(((analytic - fd).component_mul(&s)).amax());
            scale = scale.max(analytic.component_mul(&s).amax());
            let gap = cylinder.surface_gap(&poses[i].position, arm.radius_at(i as f64 * l));
            let share = if i == ELEMENTS { 0.5 * l } else { l };
            contact_scale = contact_scale.max(3e4 * share * (-gap).max(0.0));
        }
        // Observed ≤ 1e-8 of the largest load (as the elastic loads alone).
        prop_assert!(contact_scale > 0.0);
        prop_assert!(worst <= 3e-8 * scale.max(1e-3), "worst {worst:e} of {scale:e}");
    }
}

fn coomm(elements: usize) -> SpatialEnergy {
    SpatialEnergy::preset_on(Preset::Coomm, SpatialArm { elements, ..SpatialArm::coomm() }).unwrap()
}

/// Longitudinal muscle 1 alone at 0.3: the arm bends in a plane.
fn bend(energy: &SpatialEnergy) -> Activations {
    Activations::uniform(&[0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0], energy.elements()).unwrap()
}

/// A cylinder 1 mm off the straight arm's side at mid-length, on the side `u` bends the
/// arm to, its axis normal to the bending plane: the bending arm runs into it.
fn in_the_way(energy: &SpatialEnergy, u: &Activations) -> Cylinder {
    let tip = solve_spatial(energy, u).unwrap().tip().position;
    let side = Vector3::new(0.0, tip.y, tip.z).normalize();
    let arm = energy.arm();
    let (s, radius) = (0.1, 0.02);
    let center = Vector3::new(s, 0.0, 0.0) + side * (radius + arm.radius_at(s) + 1e-3);
    let axis = Vector3::x().cross(&side);
    Cylinder::new(center.into(), axis.into(), radius, 0.1).unwrap()
}

fn recording(every: u64) -> SpatialRecording {
    SpatialRecording::new(RecordOptions {
        sampling: Sampling::EverySteps(every),
        shape: true,
        probe_times: vec![],
    })
}

/// The deepest penetration of any node into `cylinder` over the recording, m.
fn max_penetration(rec: &SpatialRecording, cylinder: &Cylinder) -> f64 {
    (0..rec.samples.len())
        .flat_map(|k| {
            let shape = rec.shape(k).unwrap();
            shape.iter().zip(&rec.radii).map(|(p, r)| -cylinder.surface_gap(&p.position, *r))
        })
        .fold(0.0, f64::max)
}

/// The arm bends into a cylinder in its way under the default damping and contact
/// stiffness: `H = T + V_h + V_c` never rises from step to step (Proposition 2 with the
/// contact part of the energy), the contact did work (`V_c > 0` at the end) and no node
/// goes more than 0.5 mm into the object; with stiffness 0 (a ghost) the arm passes
/// through it by millimetres.
#[test]
fn hamiltonian_with_contact_never_rises_and_the_arm_stays_out_of_the_cylinder() {
    let energy = coomm(40);
    let u = bend(&energy);
    let cylinder = in_the_way(&energy, &u);
    let obstacle = SpatialObstacle::new(cylinder);
    let params = SpatialParameters { obstacle: Some(obstacle), ..Default::default() };
    let mut sim = SpatialSimulator::new(&energy, Schedule::constant(u.clone()), params).unwrap();
    let mut rec = recording(1);
    sim.run_until(0.3, &mut rec).unwrap();
    let pieces = rec.monotonicity();
    let end = rec.samples.last().unwrap().energy;
    let penetration = max_penetration(&rec, &cylinder);
    println!(
        "{pieces:?}; V_c at the end {:.3e} J, penetration {penetration:.3e} m",
        end.contact_potential
    );
    assert_eq!(pieces.len(), 1);
    // Observed: relative rise ≤ 0 (every step lowers H); asserted at round-off.
    assert!(pieces[0].relative_rise <= 1e-15, "{:?}", pieces[0]);
    assert!(end.contact_potential > 0.0);
    // Observed 0.22 mm.
    assert!(penetration <= 5e-4, "{penetration:e} m");

    let ghost = SpatialObstacle { stiffness: 0.0, ..obstacle };
    let params = SpatialParameters { obstacle: Some(ghost), ..Default::default() };
    let mut sim = SpatialSimulator::new(&energy, Schedule::constant(u), params).unwrap();
    let mut rec = recording(100);
    sim.run_until(0.3, &mut rec).unwrap();
    let ghost_penetration = max_penetration(&rec, &cylinder);
    println!("ghost: penetration {ghost_penetration:.3e} m");
    // Observed 6.2 mm.
    assert!(ghost_penetration > 5e-3);
}

/// A stiffness-0 obstacle is the paper's ghost object: the run is bit for bit the run
/// without one, and `V_c = 0`.
#[test]
fn zero_stiffness_is_a_ghost_and_leaves_the_trajectory_unchanged() {
    let energy = coomm(20);
    let u = bend(&energy);
    let ghost = SpatialObstacle { stiffness: 0.0, ..SpatialObstacle::new(in_the_way(&energy, &u)) };
    let run = |obstacle: Option<SpatialObstacle>| {
        let params = SpatialParameters { obstacle, ..Default::default() };
        let mut sim =
            SpatialSimulator::new(&energy, Schedule::constant(u.clone()), params).unwrap();
        let mut rec = recording(500);
        sim.run_until(0.1, &mut rec).unwrap();
        (sim.state().poses(), rec.samples.last().unwrap().energy)
    };
    let (with, e) = run(Some(ghost));
    let (without, _) = run(None);
    assert_eq!(with, without);
    assert_eq!(e.contact_potential, 0.0);
}

/// The contact's springs `k w_i / m_i` enter `ω_max²`: a stiff enough object lowers the
/// accepted `Δt` below COOMM's 1e-5 s, and a bad cylinder or stiffness names the field.
#[test]
fn stable_time_step_counts_the_contact_and_bad_obstacles_name_the_field() {
    let energy = coomm(40);
    let u = bend(&energy);
    let cylinder = in_the_way(&energy, &u);
    let limit = |stiffness: f64| {
        let params = SpatialParameters {
            obstacle: Some(SpatialObstacle { cylinder, stiffness }),
            allow_unstable_time_step: true,
            ..Default::default()
        };
        SpatialSimulator::new(&energy, Schedule::constant(u.clone()), params)
            .unwrap()
            .stability()
            .max_time_step
    };
    let (free, default, stiff) =
        (limit(0.0), limit(SpatialObstacle::DEFAULT_STIFFNESS), limit(1e9));
    println!("Δt limits: no contact {free:e}, default {default:e}, k = 1e9 N/m²: {stiff:e} s");
    assert!(default <= free && default > 0.8 * free, "the default costs little");
    assert!(stiff < 1e-5 && stiff < 0.5 * free);
    let refused = SpatialSimulator::new(
        &energy,
        Schedule::constant(u.clone()),
        SpatialParameters {
            obstacle: Some(SpatialObstacle { cylinder, stiffness: 1e9 }),
            ..Default::default()
        },
    );
    assert!(matches!(refused, Err(SimError::UnstableTimeStep { .. })));
    for (obstacle, field) in [
        (
            SpatialObstacle { stiffness: -1.0, ..SpatialObstacle::new(cylinder) },
            "obstacle.stiffness",
        ),
        (
            SpatialObstacle::new(Cylinder { radius: f64::NAN, ..cylinder }),
            "obstacle.cylinder.radius",
        ),
        (
            SpatialObstacle::new(Cylinder { axis: Vector3::new(0.0, 0.0, 2.0), ..cylinder }),
            "obstacle.cylinder.axis",
        ),
    ] {
        let params = SpatialParameters { obstacle: Some(obstacle), ..Default::default() };
        match SpatialSimulator::new(&energy, Schedule::constant(u.clone()), params) {
            Err(SimError::Parameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}
