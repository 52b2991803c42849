//! The spatial stored energy: `P = ∂W/∂w`, `Q = ∂P/∂w`, `∂P/∂u` by central differences,
//! and each group's load re-derived from Proposition 1 in 3D.

use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use rod_kinematics::spatial::SpatialStrain;
use std::f64::consts::{FRAC_PI_2, PI};

/// Strains with shear, stretch, bending and twist of the sizes statics visits.
fn strain() -> impl Strategy<Value = SpatialStrain> {
    (
        prop::array::uniform2(-0.2..0.2f64),
        0.6..1.4f64,
        prop::array::uniform2(-30.0..30.0f64),
        -120.0..120.0f64,
    )
        .prop_map(|(s, n3, b, t)| {
            SpatialStrain::new(Vector3::new(s[0], s[1], n3), Vector3::new(b[0], b[1], t))
        })
}

fn preset() -> impl Strategy<Value = Preset> {
    prop_oneof![Just(Preset::Coomm), Just(Preset::Cdc2021)]
}

fn shifted(w: &SpatialStrain, k: usize, d: f64) -> SpatialStrain {
    let mut v = w.to_vector();
    v[k] += d;
    SpatialStrain::from_vector(&v)
}

/// Step per strain component: ν dimensionless, κ in 1/m (a 100× larger scale).
fn step(k: usize) -> f64 {
    if k < 3 { 1e-6 } else { 1e-4 }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn stress_is_the_gradient_and_stiffness_the_hessian_of_the_stored_energy(
        preset in preset(), w in strain(), u in prop::array::uniform7(0.0..1.0f64), pick in 0.0..1.0f64,
    ) {
        let energy = SpatialEnergy::preset(preset);
        let j = (pick * energy.elements() as f64) as usize;
        let el = energy.element(j);
        let u = &u[..energy.group_count()];
        // Central differences straddle no kink of f_l.
        prop_assume!(el.fibres.iter().all(|f| f.near_kink(&w, 1e-3).is_none()));
        let (p, q) = el.stress_and_stiffness(&w, u);
        prop_assert!((el.stress(&w, u) - p).norm() <= 1e-14 * p.norm().max(1.0));
        let scale = el.elastic.diagonal();
        for k in 0..6 {
            let h = step(k);
            let fd = (el.energy(&shifted(&w, k, h), u) - el.energy(&shifted(&w, k, -h), u)) / (2.0 * h);
            prop_assert!((fd - p[k]).abs() <= 1e-7 * scale[k].max(scale[2]) * (1.0 + p[k].abs()), "P k={k} fd={fd} an={}", p[k]);
            let fdq = (el.stress(&shifted(&w, k, h), u) - el.stress(&shifted(&w, k, -h), u)) / (2.0 * h);
            for i in 0..6 {
                let tol = 1e-6 * (scale[i] * scale[k]).sqrt() + 1e-7 * q[(i, k)].abs();
                prop_assert!((fdq[i] - q[(i, k)]).abs() <= tol, "Q ({i},{k}) fd={} an={}", fdq[i], q[(i, k)]);
            }
        }
        prop_assert!((q - q.transpose()).norm() <= 1e-12 * q.norm());
    }

    #[test]
    fn stress_derivative_in_each_activation_is_the_group_stress(
        preset in preset(), w in strain(), u in prop::array::uniform7(0.05..0.95f64), pick in 0.0..1.0f64,
    ) {
        let energy = SpatialEnergy::preset(preset);
        let j = (pick * energy.elements() as f64) as usize;
        let el = energy.element(j);
        let u = &u[..energy.group_count()];
        for g in 0..energy.group_count() {
            let h = 1e-3;
            let (mut up, mut down) = (u.to_vec(), u.to_vec());
            up[g] += h;
            down[g] -= h;
            let fd = (el.stress(&w, &up) - el.stress(&w, &down)) / (2.0 * h);
            let an = el.group_stress(&w, g);
            prop_assert!((fd - an).norm() <= 1e-9 * (1.0 + an.norm()), "g={g} fd={fd} an={an}");
            let fde = (el.energy(&w, &up) - el.energy(&w, &down)) / (2.0 * h);
            prop_assert!((fde - el.group_energy(&w, g)).abs() <= 1e-9 * (1.0 + fde.abs()));
        }
    }

    /// Each fibre's force is `n = σ A f_l(z) t` along the fibre tangent and its couple
    /// `m = x × n`, re-derived here from the coomm table of docs/model.md, "The arm in 3D".
    #[test]
    fn group_loads_are_fibre_tensions_along_the_fibres_and_their_moments(
        w in strain(), pick in 0.0..1.0f64,
    ) {
        let energy = SpatialEnergy::preset(Preset::Coomm);
        let arm = energy.arm().clone();
        let j = (pick * arm.elements as f64) as usize;
        let el = energy.element(j);
        let s = (j as f64 + 0.5) * arm.element_length();
        let phi = arm.radius_at(s);
        let dphi = (arm.radius_tip - arm.radius_base) / arm.length;
        let area = PI * phi * phi;
        let curve = |z: f64| {
            let p = 3.06 * z * z * z - 13.64 * z * z + 18.01 * z - 6.44;
            if (0.5772..1.596).contains(&z) { p.max(0.0) } else { 0.0 }
        };
        let fibre = |theta: f64, rate: f64, rho: f64, cap: f64| {
            let psi = theta + rate * s;
            let e = Vector3::new(psi.cos(), psi.sin(), 0.0);
            let x = e * (rho * phi);
            let dx = e * (rho * dphi) + Vector3::new(-psi.sin(), psi.cos(), 0.0) * (rho * phi * rate);
            let g = w.nu + w.kappa.cross(&x) + dx;
            let z = g.norm() / (1.0 + dx.norm_squared()).sqrt();
            let n = g.normalize() * (cap * curve(z));
            let m = x.cross(&n);
            Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z)
        };
        let tm = {
            let z = 1.0 / w.nu.norm().sqrt();
            let n = -w.nu.normalize() * (15e3 * area * 0.1128472222 * curve(z));
            Vector6::new(n.x, n.y, n.z, 0.0, 0.0, 0.0)
        };
        let rate = 12.0 * PI / arm.length;
        let mut expect = vec![tm];
        for k in 0..4 {
            expect.push(fibre(k as f64 * FRAC_PI_2, 0.0, 0.625, 10e3 * area / 16.0));
        }
        for hand in [1.0, -1.0] {
            expect.push((0..4).map(|m| fibre(m as f64 * FRAC_PI_2, hand * rate, 0.9375, 100e3 * area / 256.0)).sum());
        }
        let names = ["tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left"];
        for (g, e) in expect.iter().enumerate() {
            prop_assert_eq!(energy.groups()[g].name, names[g]);
            let an = el.group_stress(&w, g);
            prop_assert!((an - e).norm() <= 1e-7 * (1.0 + e.norm()), "{}: an={an} expected={e}", names[g]);
        }
    }
}

#[test]
fn rest_strain_carries_no_elastic_load_and_rest_stretch_is_one() {
    let energy = SpatialEnergy::preset(Preset::Coomm);
    let el = energy.element(0);
    let w = SpatialStrain::REST;
    assert_eq!(el.stress(&w, &[0.0; 7]), Vector6::zeros());
    for f in el.fibres {
        assert!((f.stretch(&w) - 1.0).abs() < 1e-15, "{:?}", f.geometry);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Eight elements in SIMD lanes give each element's own `P` and `Q` (the scalar
    /// law's), at eight different strains and activations.
    #[test]
    fn lanes_evaluate_each_element_as_the_scalar_law_does(
        ws in prop::collection::vec(strain(), 8),
        us in prop::collection::vec(prop::collection::vec(0.0..1.0f64, 7), 8),
        first in 0usize..92,
    ) {
        use muscle_energy::spatial::{SpatialLanes, upper_index};
        let energy = SpatialEnergy::preset(Preset::Coomm);
        let mut lanes = SpatialLanes::<8>::new(&energy).expect("the coomm arm fits lanes");
        let mut w = [[0.0; 8]; 6];
        for l in 0..8 {
            lanes.load(l, &energy.element(first + l), &us[l]);
            let v = ws[l].to_vector();
            for k in 0..6 {
                w[k][l] = v[k];
            }
        }
        let (p, q) = lanes.stress_and_upper_stiffness(&w);
        let p_alone = lanes.stress(&w);
        // The AVX-512 stress: its reciprocal square roots and fused products round otherwise,
        // by an ulp of each fibre's stretch, which the curve's slope (up to 5) turns into
        // force, and the fibre loads cancel in some components; so it is compared on the
        // fibres' activated capacities `Σ u c` and the elastic load.
        let p_x8 = lanes.stress_x8(&w.map(muscle_energy::spatial::simd::F64x8::new)).map(|c| c.to_array());
        let magnitude = |l: usize| {
            let el = energy.element(first + l);
            el.fibres
                .iter()
                .map(|f| us[l][f.group] * f.capacity)
                .sum::<f64>()
                + el.stress(&ws[l], &[0.0; 7]).amax()
        };
        for l in 0..8 {
            let (ps, qs) = energy.element(first + l).stress_and_stiffness(&ws[l], &us[l]);
            for i in 0..6 {
                // Observed ≤ 1.5e-15 (P) and 5e-16 (Q) of the largest entry: the lanes sum the
                // fibres in another order.
                prop_assert!((p[i][l] - ps[i]).abs() <= 1e-14 * ps.amax().max(1e-6), "lane {l} P[{i}]");
                prop_assert!((p_alone[i][l] - ps[i]).abs() <= 1e-14 * ps.amax().max(1e-6), "lane {l} P[{i}] alone");
                // Observed up to 9e-16 of the magnitude (a few ulp).
                prop_assert!((p_x8[i][l] - ps[i]).abs() <= 2e-15 * magnitude(l), "lane {l} P[{i}] x8 {} vs {} of {}", p_x8[i][l], ps[i], magnitude(l));
                for k in i..6 {
                    prop_assert!(
                        (q[upper_index(i, k)][l] - qs[(i, k)]).abs() <= 5e-15 * qs.amax(),
                        "lane {l} Q[{i}][{k}] {} vs {}", q[upper_index(i, k)][l], qs[(i, k)]
                    );
                }
            }
        }
    }
}

#[test]
fn only_the_uniform_exact_law_arm_goes_into_lanes() {
    use muscle_energy::spatial::SpatialLanes;
    assert!(SpatialEnergy::preset(Preset::Coomm).uniform_layout());
    assert!(SpatialLanes::<8>::new(&SpatialEnergy::preset(Preset::Coomm)).is_some());
    // The seed paper's linear laws are left to the scalar law.
    assert!(SpatialLanes::<8>::new(&SpatialEnergy::preset(Preset::Cdc2021)).is_none());
}
