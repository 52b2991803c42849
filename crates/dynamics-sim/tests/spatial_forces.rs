//! The spatial arm's nodal loads are the exact negative gradient of `V_h`.

use dynamics_sim::Schedule;
use dynamics_sim::spatial::{SpatialParameters, SpatialSimulator, SpatialState, SpatialVelocity};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use rod_kinematics::spatial::rotation::exp_quaternion;
use rod_kinematics::spatial::{SpatialArm, SpatialPose, SpatialStrain, integrate};

const ELEMENTS: usize = 6;

fn simulator(energy: &SpatialEnergy, u: &Activations, poses: &[SpatialPose]) -> SpatialSimulator {
    let params = SpatialParameters { allow_unstable_time_step: true, ..Default::default() };
    let sim = SpatialSimulator::new(energy, Schedule::constant(u.clone()), params).unwrap();
    let v = vec![SpatialVelocity::default(); poses.len()];
    sim.with_state(SpatialState::from_poses(energy.arm(), poses, &v).unwrap()).unwrap()
}

fn potential(energy: &SpatialEnergy, u: &Activations, poses: &[SpatialPose]) -> f64 {
    simulator(energy, u, poses).energy().potential
}

/// Random strains; `|κ_k| < kappa` (1/m). At `kappa = 6` every element turns by less
/// than 0.4 rad and the loads come from the SIMD blocks' series; at 40 most do not and
/// come from the exact scalar code.
fn strains(kappa: f64) -> impl Strategy<Value = Vec<SpatialStrain>> {
    prop::collection::vec(
        (prop::array::uniform3(-0.15..0.15f64), prop::array::uniform3(-kappa..kappa)),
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
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `−∂V_h/∂r_i` and `−∂V_h/∂θ_i` (material rotations `q_i ← q_i exp(δθ)`) by central
    /// differences of the potential, for random bent, twisted, sheared arms and random
    /// activations of all seven groups.
    #[test]
    fn loads_are_the_negative_gradient_of_the_discrete_energy(
        w in prop_oneof![strains(6.0), strains(40.0)],
        u in prop::collection::vec(0.0..1.0f64, 7 * ELEMENTS),
        preset in prop::sample::select(vec![Preset::Coomm, Preset::Cdc2021]),
    ) {
        let arm = SpatialArm { elements: ELEMENTS, ..preset.arm() };
        let energy = SpatialEnergy::preset_on(preset, arm.clone()).unwrap();
        let g = energy.group_count();
        let u = Activations::from_element_major(g, u[..g * ELEMENTS].to_vec()).unwrap();
        let poses = integrate(arm.element_length(), &w);
        let loads = simulator(&energy, &u, &poses).forces();
        let (hr, ht) = (1e-7, 1e-6);
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for i in 1..=ELEMENTS {
            let mut fd = Vector6::zeros();
            for k in 0..6 {
                let shifted = |sign: f64| {
                    let mut p = poses.clone();
                    if k < 3 {
                        p[i].position[k] += sign * hr;
                    } else {
                        p[i].orientation = p[i].orientation * exp_quaternion(&(Vector3::ith(k - 3, sign * ht)));
                    }
                    potential(&energy, &u, &p)
                };
                let h = if k < 3 { hr } else { ht };
                fd[k] = -(shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            }
            let (f, tau) = loads[i - 1];
            let analytic = Vector6::new(f.x, f.y, f.z, tau.x, tau.y, tau.z);
            let s = Vector6::new(1.0, 1.0, 1.0, 1.0 / arm.element_length(), 1.0 / arm.element_length(), 1.0 / arm.element_length());
            worst = worst.max(((analytic - fd).component_mul(&s)).amax());
            scale = scale.max(analytic.component_mul(&s).amax());
        }
        // Observed ≤ 6.4e-9 of the largest load (central differences at 1e-7 m, 1e-6 rad).
        prop_assert!(worst <= 3e-8 * scale.max(1e-3), "worst {worst:e} of {scale:e}");
    }
}
