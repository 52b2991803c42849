//! The matrix-free Hessian operator against its dense assembly and symmetry.

use bilevel_opt::adjoint::node_row;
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

proptest! {
    #![proptest_config(config(32))]

    /// The Gauss–Newton rows of the Hessian are exactly the costate sweep
    /// (`adjoint::node_row`, through `rod_kinematics::pull_back`) of each curvature row of
    /// the task (equal as numbers: the sweep writes −0.0 where the rows hold 0.0 beyond
    /// the row's node); the grasp's rows sit at many nodes, the reach's at the tip.
    #[test]
    fn curvature_rows_are_exactly_the_costate_sweep_of_each_row(
        alpha in prop::collection::vec(0.0..1.0f64, 45),
        grasp in any::<bool>()
    ) {
        let p = if grasp {
            Problem::new(energy(15), Grasp::paper([0.1, 0.08], 0.02).unwrap()).unwrap()
        } else {
            Problem::new(energy(15), Reach::paper([0.1, 0.1]).unwrap()).unwrap()
        };
        let a = Activations::from_element_major(3, alpha).unwrap();
        let eval = p.evaluate(&a).unwrap();
        let mut rows = Vec::new();
        p.task().add_curvature(p.arm(), &eval.equilibrium.poses, &mut rows);
        let (count, jacobian) = p.curvature_jacobian(&eval);
        prop_assert_eq!(count, rows.len());
        let l = p.arm().element_length();
        for (r, row) in rows.iter().enumerate() {
            let swept =
                node_row(l, &eval.equilibrium, &eval.sensitivity, row.node, &row.direction);
            let got = &jacobian[r * 45..(r + 1) * 45];
            prop_assert!(
                got.iter().zip(&swept).all(|(a, b)| a == b),
                "row {} (node {}): {:?} vs {:?}", r, row.node, got, swept
            );
        }
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// The operator's row extents hold what its products skip: every entry of a
    /// Gauss–Newton row from its extent on is zero (the row of node `i` depends on the
    /// elements before it only), and the extent is that of the row's node, `M · i`.
    #[test]
    fn gauss_newton_rows_are_zero_beyond_their_extents(
        alpha in prop::collection::vec(0.0..1.0f64, 45),
        grasp in any::<bool>()
    ) {
        let p = if grasp {
            Problem::new(energy(15), Grasp::paper([0.1, 0.08], 0.02).unwrap()).unwrap()
        } else {
            Problem::new(energy(15), Reach::paper([0.1, 0.1]).unwrap()).unwrap()
        };
        let a = Activations::from_element_major(3, alpha).unwrap();
        let eval = p.evaluate(&a).unwrap();
        let op = p.hessian_operator(&eval);
        let mut rows = Vec::new();
        p.task().add_curvature(p.arm(), &eval.equilibrium.poses, &mut rows);
        let (count, g) = op.rows();
        prop_assert_eq!(count, rows.len());
        prop_assert_eq!(op.row_extents().len(), count);
        for (r, (row, &extent)) in rows.iter().zip(op.row_extents()).enumerate() {
            prop_assert_eq!(extent, 3 * row.node);
            let beyond = &g[r * 45 + extent..(r + 1) * 45];
            prop_assert!(beyond.iter().all(|&x| x == 0.0), "row {} (node {}): {:?}", r, row.node, beyond);
        }
    }
}
