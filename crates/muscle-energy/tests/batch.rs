//! The structure-of-arrays stress of the dynamics' hot loop on the path with no muscle
//! driven: the elastic law of eq. (2) at any strain, and the element stress bit for bit.

use muscle_energy::{Activations, StrainColumns, StressBatch, StressColumns};
use proptest::prelude::*;
use test_support::{arm, config, energy, strategies};

proptest! {
    #![proptest_config(config(64))]

    /// With every activation zero the batch takes its elastic-only branch:
    /// `n1 = EA (ν1 − 1)`, `n2 = GA ν2`, `m = EI κ` with `A = π φ²`, `I = A²/(4π)` of the
    /// element's own section (Table I), at random strains the arm reaches.
    #[test]
    fn unactivated_batch_stress_is_the_elastic_law_at_any_strain(
        (n, ws) in (2usize..120).prop_flat_map(|n| (Just(n), strategies::strains(&arm(n), 0.4..1.8, 0.1, 1.5)))
    ) {
        let energy = energy(n);
        let mut batch = StressBatch::new(&energy).unwrap();
        let zero = Activations::zeros(3, n);
        batch.set_activations(&zero).unwrap();
        let columns = StrainColumns {
            nu1: ws.iter().map(|w| w.nu1).collect(),
            nu2: ws.iter().map(|w| w.nu2).collect(),
            kappa: ws.iter().map(|w| w.kappa).collect(),
        };
        let mut out = StressColumns::zeros(n);
        batch.stress_into(&columns, &mut out).unwrap();
        let a = arm(n);
        let mut worst = 0.0f64;
        for (j, w) in ws.iter().enumerate() {
            let s = a.section(j);
            let area = std::f64::consts::PI * s.radius * s.radius;
            let inertia = area * area / (4.0 * std::f64::consts::PI);
            let (ea, ga, ei) = (a.youngs_modulus * area, a.shear_modulus * area, a.youngs_modulus * inertia);
            let expect = [ea * (w.nu1 - 1.0), ga * w.nu2, ei * w.kappa];
            let got = [out.n1[j], out.n2[j], out.m[j]];
            let scale = [ea, ea, ea * s.radius];
            for k in 0..3 {
                let rel = (got[k] - expect[k]).abs() / scale[k];
                worst = worst.max(rel);
                prop_assert!(rel <= 1e-15, "element {j} component {k}: batch {} elastic law {}", got[k], expect[k]);
            }
            let p = energy.element(j).stress(w, zero.element(j));
            prop_assert_eq!(got, [p.x, p.y, p.z], "element {}", j);
        }
        println!("observed: batch vs elastic law {worst:.1e} of EA (EA φ for the couple)");
    }
}
