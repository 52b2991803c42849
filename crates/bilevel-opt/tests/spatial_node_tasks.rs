//! A node-wise 3D task (a cost on every node's position and director frame): the costate
//! sweep's gradient against central differences of `J`, the Hessian operator against
//! differences of that gradient and its symmetry, and the Newton optimum's KKT residual.

use bilevel_opt::spatial::{
    NodeCurvature, NodeGradient, SpatialCurvatureRow, SpatialProblem, SpatialTask, optimize_spatial,
};
use bilevel_opt::{OptimizerOptions, TaskError};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use rod_kinematics::spatial::rotation::hat;
use rod_kinematics::spatial::{SpatialArm, SpatialPose};
use test_support::config;

const ELEMENTS: usize = 10;

/// At every node `i ≥ 1`: `½ μ_i |r_i − p|² + ½ η_i (d1_i · (r_i − c))²` (m), a cost that
/// couples each node's position and frame. With `e = r − c`, `s = d1 · e`, `δd1 = δθ × d1`:
/// `∂/∂r = μ (r − p) + η s d1`, `∂/∂θ = η s (d1 × e)`.
#[derive(Clone, Debug)]
struct NodeFrames {
    point: Vector3<f64>,
    center: Vector3<f64>,
    /// `μ_i`, `η_i` per node (1/m).
    weights: Vec<(f64, f64)>,
}

impl NodeFrames {
    fn terms(&self, i: usize, q: &SpatialPose) -> (f64, f64, Vector3<f64>, Vector3<f64>, f64) {
        let (mu, eta) = self.weights[i];
        (
            mu,
            eta,
            q.director(1),
            q.position - self.center,
            q.director(1).dot(&(q.position - self.center)),
        )
    }
}

impl SpatialTask for NodeFrames {
    fn validate(&self, _arm: &SpatialArm) -> Result<(), TaskError> {
        Ok(())
    }

    fn cost(&self, _arm: &SpatialArm, poses: &[SpatialPose]) -> f64 {
        (1..poses.len())
            .map(|i| {
                let (mu, eta, _, _, s) = self.terms(i, &poses[i]);
                0.5 * mu * (poses[i].position - self.point).norm_squared() + 0.5 * eta * s * s
            })
            .sum()
    }

    fn add_gradient(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        gradient: &mut [NodeGradient],
    ) {
        for i in 1..poses.len() {
            let (mu, eta, d1, e, s) = self.terms(i, &poses[i]);
            gradient[i].position += (poses[i].position - self.point) * mu + d1 * (eta * s);
            gradient[i].rotation += d1.cross(&e) * (eta * s);
        }
    }

    /// `K_rr = μ I + η d1 d1ᵀ`, `K_rθ = η (d1 (d1 × e)ᵀ − s [d1]×)`,
    /// `K_θr = η ((d1 × e) d1ᵀ + s [d1]×)`, `K_θθ = η ((d1 × e)(d1 × e)ᵀ + s [e]× [d1]×)`.
    fn add_curvature(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        blocks: &mut Vec<NodeCurvature>,
    ) {
        for i in 1..poses.len() {
            let (mu, eta, d1, e, s) = self.terms(i, &poses[i]);
            let m = d1.cross(&e);
            let mut k = Matrix6::zeros();
            k.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Matrix3::identity() * mu + d1 * d1.transpose() * eta));
            k.fixed_view_mut::<3, 3>(0, 3).copy_from(&((d1 * m.transpose() - hat(&d1) * s) * eta));
            k.fixed_view_mut::<3, 3>(3, 0).copy_from(&((m * d1.transpose() + hat(&d1) * s) * eta));
            k.fixed_view_mut::<3, 3>(3, 3)
                .copy_from(&((m * m.transpose() + hat(&e) * hat(&d1) * s) * eta));
            blocks.push(NodeCurvature { node: i, matrix: k });
        }
    }

    fn add_rows(
        &self,
        _arm: &SpatialArm,
        poses: &[SpatialPose],
        rows: &mut Vec<SpatialCurvatureRow>,
    ) {
        for i in 1..poses.len() {
            let (mu, eta, d1, e, _) = self.terms(i, &poses[i]);
            for k in 0..3 {
                rows.push(SpatialCurvatureRow { node: i, direction: Vector6::ith(k, mu.sqrt()) });
            }
            let m = d1.cross(&e);
            let direction = Vector6::new(d1.x, d1.y, d1.z, m.x, m.y, m.z) * eta.sqrt();
            rows.push(SpatialCurvatureRow { node: i, direction });
        }
    }
}

fn energy(elements: usize) -> SpatialEnergy {
    SpatialEnergy::preset_on(Preset::Coomm, SpatialArm { elements, ..SpatialArm::coomm() }).unwrap()
}

fn task() -> impl Strategy<Value = NodeFrames> {
    (
        prop::array::uniform3(-0.1..0.15f64),
        prop::array::uniform3(-0.1..0.1f64),
        prop::collection::vec((0.0..1e3f64, 0.0..1e4f64), ELEMENTS + 1),
    )
        .prop_map(|(p, c, weights)| NodeFrames {
            point: Vector3::from(p),
            center: Vector3::from(c),
            weights,
        })
}

/// Activations of the 7 COOMM groups strictly inside (0.05, 0.45).
fn activations() -> impl Strategy<Value = Activations> {
    prop::collection::vec(0.05..0.45f64, 7 * ELEMENTS)
        .prop_map(|v| Activations::from_element_major(7, v).unwrap())
}

fn shifted(a: &Activations, i: usize, d: f64) -> Activations {
    let mut v = a.as_slice().to_vec();
    v[i] += d;
    Activations::from_element_major(a.muscles(), v).unwrap()
}

proptest! {
    #![proptest_config(config(32))]

    /// `∂J/∂α` of the costate sweep, with a gradient at every node, equals fourth-order
    /// central differences of `J` through the 3D statics.
    #[test]
    fn adjoint_gradient_of_a_node_wise_cost_equals_central_differences(a in activations(), t in task()) {
        let p = SpatialProblem::new(energy(ELEMENTS), t).unwrap();
        let eval = p.evaluate(&a).unwrap();
        let scale = eval.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        let mut worst = 0.0f64;
        for i in 0..a.as_slice().len() {
            let fd = test_support::central_difference_4(1e-4, |d| {
                p.cost(&shifted(&a, i, d)).unwrap().0.total
            });
            worst = worst.max((fd - eval.gradient[i]).abs() / (eval.gradient[i].abs() + 1e-3 * scale));
        }
        // Observed ≤ 6.7e-9 (32 cases).
        prop_assert!(worst <= 3e-8, "adjoint vs central differences: {worst:e}");
    }

    /// `∇²J v` equals the central difference of the exact gradient along `v` (every node's
    /// curvature block in the costate's variation), and `uᵀ H v = vᵀ H u`.
    #[test]
    fn hessian_of_a_node_wise_cost_equals_differences_of_the_gradient_and_is_symmetric(
        a in activations(), t in task(),
        v in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
        u in prop::collection::vec(-1.0..1.0f64, 7 * ELEMENTS),
    ) {
        let p = SpatialProblem::new(energy(ELEMENTS), t).unwrap();
        let h = p.hessian(&p.evaluate(&a).unwrap());
        let hv = h.apply(&v);
        // Fourth-order differences: the node weights make the gradient curve fast enough
        // that second-order ones at a step of 1e-5 are off by ~1e-7 (they fall as h²).
        let step = 1e-4;
        let moved = |s: f64| {
            let x: Vec<f64> = a.as_slice().iter().zip(&v).map(|(x, d)| x + s * d).collect();
            p.evaluate(&Activations::from_element_major(7, x).unwrap()).unwrap().gradient
        };
        let (g2, g1, m1, m2) = (moved(2.0 * step), moved(step), moved(-step), moved(-2.0 * step));
        let scale = hv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst = 0.0f64;
        for i in 0..hv.len() {
            let fd = (m2[i] - g2[i] + 8.0 * (g1[i] - m1[i])) / (12.0 * step);
            worst = worst.max((fd - hv[i]).abs() / (hv[i].abs() + 1e-3 * scale));
        }
        // Observed ≤ 1.1e-9 (32 cases).
        prop_assert!(worst <= 5e-9, "Hv vs differences of the gradient: {worst:e}");
        let uhv: f64 = u.iter().zip(&hv).map(|(a, b)| a * b).sum();
        let vhu: f64 = v.iter().zip(&h.apply(&u)).map(|(a, b)| a * b).sum();
        // Observed ≤ 2.8e-14 relative.
        prop_assert!((uhv - vhu).abs() <= 1e-12 * (uhv.abs() + vhu.abs()), "{uhv:e} vs {vhu:e}");
    }
}

/// The Newton optimiser on a node-wise task reaches a point whose KKT residual, from a
/// fresh evaluation there, is within its tolerance.
#[test]
fn the_newton_optimum_of_a_node_wise_task_satisfies_the_kkt_conditions() {
    let n = 20;
    let t = NodeFrames {
        point: Vector3::new(0.08, 0.08, 0.04),
        center: Vector3::new(0.05, -0.05, 0.0),
        weights: (0..=n).map(|i| (2e2 * i as f64 / n as f64, 1e3)).collect(),
    };
    let p = SpatialProblem::new(energy(n), t).unwrap();
    let s = optimize_spatial(&p, &OptimizerOptions::default()).unwrap();
    assert!(s.report.converged, "{:?}", s.report);
    let e = p.evaluate(&s.activations).unwrap();
    let (l, upper) = (p.element_length(), p.upper_bounds());
    let worst = s
        .activations
        .as_slice()
        .iter()
        .zip(&e.gradient)
        .zip(&upper)
        .map(|((&x, &g), &u)| ((x - g / l).clamp(0.0, u) - x).abs())
        .fold(0.0, f64::max);
    eprintln!("{:?}; fresh KKT {worst:e}", s.report);
    assert!(worst <= 1e-8, "KKT residual {worst:e}");
}
