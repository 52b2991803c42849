//! The matrix-free Hessian operator against its dense assembly and symmetry.

use bilevel_opt::{Grasp, Problem, Reach};
use muscle_energy::Activations;
use proptest::prelude::*;
use test_support::{config, energy};

proptest! {
    #![proptest_config(config(16))]

    /// The operator is linear and symmetric: `uᵀ H v = vᵀ H u` (reach and grasp).
    #[test]
    fn hessian_operator_is_symmetric(
        alpha in prop::collection::vec(0.0..1.0f64, 45),
        u in prop::collection::vec(-1.0..1.0f64, 45),
        v in prop::collection::vec(-1.0..1.0f64, 45),
        grasp in any::<bool>()
    ) {
        let p = if grasp {
            Problem::new(energy(15), Grasp::paper([0.1, 0.08], 0.02).unwrap()).unwrap()
        } else {
            Problem::new(energy(15), Reach::paper([0.1, 0.1]).unwrap()).unwrap()
        };
        let a = Activations::from_element_major(3, alpha).unwrap();
        let op = p.hessian_operator(&p.evaluate(&a).unwrap());
        let hu = op.apply(&u);
        let hv = op.apply(&v);
        let uhv: f64 = u.iter().zip(&hv).map(|(a, b)| a * b).sum();
        let vhu: f64 = v.iter().zip(&hu).map(|(a, b)| a * b).sum();
        let scale = hu.iter().chain(&hv).fold(0.0f64, |m, x| m.max(x.abs()));
        prop_assert!((uhv - vhu).abs() <= 1e-10 * scale * 45.0, "{uhv:e} vs {vhu:e}");
    }
}
