//! The forces and couples are the exact negative gradient of the discrete potential.

use dynamics_sim::{NodeVelocity, Parameters, Schedule, Simulator, State};
use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
use proptest::prelude::*;
use rod_kinematics::{Arm, Pose, Strain, integrate, strains_from_poses};

/// A random arm of `n` elements bent into a physically reachable shape (strains with
/// `φ κ` bounded, as in muscle-energy's tests), plus random activations.
fn case() -> impl Strategy<Value = (usize, Vec<(f64, f64, f64)>, Vec<f64>)> {
    (3usize..10).prop_flat_map(|n| {
        (
            Just(n),
            prop::collection::vec((0.7..1.4f64, -0.05..0.05f64, -0.9..0.9f64), n),
            prop::collection::vec(0.0..=1.0f64, 3 * n),
        )
    })
}

fn potential(energy: &StoredEnergy, poses: &[Pose], act: &Activations) -> f64 {
    energy.potential(&strains_from_poses(energy.arm().element_length(), poses), act)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// `f = −∂V_h/∂q` against central differences of `V_h` computed the independent way
    /// (rod-kinematics' strain map with libm trigonometry, muscle-energy's per-element
    /// energy), at every free node and component, to 1e-6 of the force scale.
    #[test]
    fn forces_and_couples_are_the_negative_gradient_of_the_discrete_potential(
        (n, ws, u) in case()
    ) {
        let arm = Arm { elements: n, ..Arm::default() };
        let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
        let l = arm.element_length();
        let strains: Vec<Strain> = ws
            .iter()
            .enumerate()
            .map(|(j, &(a, b, c))| Strain::new(a, b, c / arm.section(j).radius))
            .collect();
        let act = Activations::from_element_major(3, u).unwrap();
        for (j, w) in strains.iter().enumerate() {
            prop_assume!(!energy.element(j).near_kink(w, 1e-4));
        }
        let poses = integrate(l, &strains);
        let state = State::from_poses(&arm, &poses, &vec![NodeVelocity::default(); n + 1]).unwrap();
        let params = Parameters { allow_unstable_time_step: true, ..Parameters::default() };
        let mut sim = Simulator::new(&energy, Schedule::constant(act.clone()), params)
            .unwrap()
            .with_state(state)
            .unwrap();
        let forces = sim.forces();
        let ea = energy.element(0).elastic.ea;
        for i in 1..=n {
            for (k, &analytic) in forces[i - 1].iter().enumerate() {
                // Step: 1e-6 of an element length for positions, 1e-6 rad for angles.
                let h = if k == 2 { 1e-6 } else { 1e-6 * l };
                let shifted = |d: f64| {
                    let mut p = poses.clone();
                    match k {
                        0 => p[i].x += d,
                        1 => p[i].y += d,
                        _ => p[i].theta += d,
                    }
                    potential(&energy, &p, &act)
                };
                let fd = -(shifted(h) - shifted(-h)) / (2.0 * h);
                let scale = if k == 2 { ea * l } else { ea };
                prop_assert!(
                    (fd - analytic).abs() <= 1e-6 * scale,
                    "node {i} component {k}: analytic {analytic} finite difference {fd}"
                );
            }
        }
    }
}

/// The nodal forces telescope (`Σ_i (F_i − F_{i−1}) = −F_0`): their sum is minus the first
/// element's internal force in the lab frame, the reaction at the clamped base.
#[test]
fn nodal_forces_sum_to_the_base_reaction() {
    let arm = Arm { elements: 12, ..Arm::default() };
    let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
    let act = Activations::uniform(&[0.6, 0.1, 0.3], 12).unwrap();
    let strains: Vec<Strain> =
        (0..12).map(|j| Strain::new(1.0 + 0.01 * j as f64, 0.01, 8.0 - j as f64)).collect();
    let poses = integrate(arm.element_length(), &strains);
    let state = State::from_poses(&arm, &poses, &[NodeVelocity::default(); 13]).unwrap();
    let mut sim = Simulator::new(&energy, Schedule::constant(act.clone()), Parameters::default())
        .unwrap()
        .with_state(state)
        .unwrap();
    let f = sim.forces();
    // Element 0's internal force, from muscle-energy directly.
    let w0 = strains_from_poses(arm.element_length(), &poses)[0];
    let p = energy.element(0).stress(&w0, act.element(0));
    let t = 0.5 * poses[1].theta;
    let base = (t.cos() * p.x - t.sin() * p.y, t.sin() * p.x + t.cos() * p.y);
    let sum = f.iter().fold((0.0, 0.0), |a, v| (a.0 + v[0], a.1 + v[1]));
    assert!(
        (sum.0 + base.0).abs() < 1e-12 && (sum.1 + base.1).abs() < 1e-12,
        "{sum:?} vs {base:?}"
    );
}

/// With an obstacle the arm overlaps, the nodal forces are still `−∂(V_h + V_c)/∂q`.
#[test]
fn contact_forces_are_the_negative_gradient_of_the_penalty_potential() {
    use dynamics_sim::Obstacle;
    use rod_kinematics::Disc;
    let n = 8;
    let arm = Arm { elements: n, ..Arm::default() };
    let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
    let act = Activations::uniform(&[0.3, 0.1, 0.2], n).unwrap();
    let strains: Vec<Strain> = (0..n).map(|j| Strain::new(1.02, 0.01, 3.0 + j as f64)).collect();
    let poses = integrate(arm.element_length(), &strains);
    // A disc overlapping nodes 5..=8 by a few mm.
    let mid = poses[6];
    let obstacle =
        Obstacle { disc: Disc::new([mid.x, mid.y + 0.02], 0.018).unwrap(), stiffness: 50.0 };
    let params = Parameters { obstacle: Some(obstacle), ..Parameters::default() };
    let state = State::from_poses(&arm, &poses, &vec![NodeVelocity::default(); n + 1]).unwrap();
    let mut sim = Simulator::new(&energy, Schedule::constant(act.clone()), params)
        .unwrap()
        .with_state(state)
        .unwrap();
    let forces = sim.forces();
    let total = |p: &[Pose]| {
        let s = State::from_poses(&arm, p, &vec![NodeVelocity::default(); n + 1]).unwrap();
        let mut probe = Simulator::new(&energy, Schedule::constant(act.clone()), params)
            .unwrap()
            .with_state(s)
            .unwrap();
        let e = probe.energy();
        e.potential + e.contact_potential
    };
    assert!(sim.energy().contact_potential > 0.0, "the disc must overlap the arm");
    for (i, f) in forces.iter().enumerate().map(|(k, f)| (k + 1, f)) {
        for (k, &analytic) in f.iter().enumerate().take(2) {
            let h = 1e-7;
            let shifted = |d: f64| {
                let mut p = poses.clone();
                if k == 0 {
                    p[i].x += d
                } else {
                    p[i].y += d
                }
                total(&p)
            };
            let fd = -(shifted(h) - shifted(-h)) / (2.0 * h);
            assert!(
                (fd - analytic).abs() < 1e-6 * (1.0 + analytic.abs()),
                "node {i} {k}: {analytic} vs {fd}"
            );
        }
    }
}
