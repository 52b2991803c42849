//! The forces and couples are the exact negative gradient of the discrete potential.

use dynamics_sim::{NodeVelocity, Parameters, Schedule, Simulator, State};
use muscle_energy::{Activations, StoredEnergy};
use proptest::prelude::*;
use rod_kinematics::{Pose, Strain, integrate, strains_from_poses};
use test_support::strategies::{activations, strains};
use test_support::{arm, config, energy};

/// A random arm of `n` elements bent into a physically reachable shape (`ν1 ∈ [0.7, 1.4]`,
/// `|ν2| ≤ 0.05`, `|φ κ| ≤ 0.9`), plus random activations.
fn case(n: impl Strategy<Value = usize>) -> impl Strategy<Value = (Vec<Strain>, Activations)> {
    n.prop_flat_map(|n| (strains(&arm(n), 0.7..1.4, 0.05, 0.9), activations(n)))
}

fn potential(energy: &StoredEnergy, poses: &[Pose], act: &Activations) -> f64 {
    energy.potential(&strains_from_poses(energy.arm().element_length(), poses), act)
}

/// `f = −∂V_h/∂q` against central differences of `V_h` computed the independent way
/// (rod-kinematics' strain map with libm trigonometry, muscle-energy's per-element
/// energy), at every free node and component. Scales per node: the largest `EA` of the
/// elements meeting there (N) for forces, times `ℓ` for couples (N·m), so the thin distal
/// nodes are held to the same relative accuracy as the base. Returns the worst error over
/// its scale.
fn check_forces(
    strains: &[Strain],
    act: &Activations,
    tolerance: f64,
) -> Result<f64, TestCaseError> {
    let n = strains.len();
    let energy = energy(n);
    let arm = energy.arm().clone();
    let l = arm.element_length();
    for (j, w) in strains.iter().enumerate() {
        prop_assume!(!energy.element(j).near_kink(w, 1e-4));
    }
    let poses = integrate(l, strains);
    let state = State::from_poses(&arm, &poses, &vec![NodeVelocity::default(); n + 1]).unwrap();
    let params = Parameters { allow_unstable_time_step: true, ..Parameters::default() };
    let mut sim = Simulator::new(&energy, Schedule::constant(act.clone()), params)
        .unwrap()
        .with_state(state)
        .unwrap();
    let forces = sim.forces();
    let mut worst = 0.0f64;
    for i in 1..=n {
        let ea = energy.element(i - 1).elastic.ea.max(energy.element(i.min(n - 1)).elastic.ea);
        for (k, &analytic) in forces[i - 1].iter().enumerate() {
            // Step: 1e-6 of an element length for positions, 1e-6 rad for angles.
            let h = if k == 2 { 1e-6 } else { 1e-6 * l };
            let fd = -test_support::central_difference(h, |d| {
                let mut p = poses.clone();
                match k {
                    0 => p[i].x += d,
                    1 => p[i].y += d,
                    _ => p[i].theta += d,
                }
                potential(&energy, &p, act)
            });
            let scale = if k == 2 { ea * l } else { ea };
            worst = worst.max((fd - analytic).abs() / scale);
            prop_assert!(
                (fd - analytic).abs() <= tolerance * scale,
                "node {i} component {k}: analytic {analytic} finite difference {fd}"
            );
        }
    }
    Ok(worst)
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn forces_and_couples_are_the_negative_gradient_of_the_discrete_potential(
        (ws, u) in case(3usize..10)
    ) {
        let worst = check_forces(&ws, &u, 1e-8)?;
        println!("observed: N = {}, worst {worst:.1e} of the node's scale", ws.len());
    }
}

proptest! {
    #![proptest_config(config(8))]

    /// The same on the paper's mesh, N = 100, where the last element's `EA` is 1/90 of the first's.
    #[test]
    fn forces_and_couples_of_the_100_element_arm_are_the_negative_gradient_of_the_potential(
        (ws, u) in case(Just(100usize))
    ) {
        let worst = check_forces(&ws, &u, 2e-7)?;
        println!("observed: N = 100, worst {worst:.1e} of the node's scale");
    }
}

/// The nodal forces telescope (`Σ_i (F_i − F_{i−1}) = −F_0`): their sum is minus the first
/// element's internal force in the lab frame, the reaction at the clamped base.
#[test]
fn nodal_forces_sum_to_the_base_reaction() {
    let energy = energy(12);
    let arm = energy.arm().clone();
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
    let energy = energy(n);
    let arm = energy.arm().clone();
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
