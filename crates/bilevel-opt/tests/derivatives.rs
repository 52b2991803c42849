//! The adjoint gradient and the Hessian against central finite differences of `J`.

use bilevel_opt::{Disc, Grasp, Problem, Reach, Task};
use muscle_energy::Activations;
use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use rod_kinematics::node_jacobian;
use test_support::strategies::activations_in;
use test_support::{config, energy};

/// Activations strictly inside (0.05, 0.95), so that ±h stays feasible.
fn interior(n: usize) -> impl Strategy<Value = Activations> {
    activations_in(n, 0.05, 0.95)
}

fn near_kink(p: &Problem, a: &Activations, margin: f64) -> bool {
    let eq = statics_solver::solve(p.energy(), a).unwrap();
    eq.strains.iter().enumerate().any(|(j, w)| p.energy().element(j).near_kink(w, margin))
}

fn shifted(a: &Activations, i: usize, d: f64) -> Activations {
    let mut v = a.as_slice().to_vec();
    v[i] += d;
    Activations::from_element_major(3, v).unwrap()
}

/// The adjoint gradient against fourth-order central differences of `J` (h = 1e-5; the
/// obstacle penalty's third derivative, ~ξ, spoils second-order ones), component by
/// component: `|adjoint − fd| ≤ tolerance (|adjoint| + 1e-2 g_max)` (the floor, at 1 % of
/// the largest component `g_max`, absorbs the differences' round-off on small
/// components). Returns the worst `|adjoint − fd| / (|adjoint| + 1e-2 g_max)`.
fn check_gradient(p: &Problem, a: &Activations, tolerance: f64) -> Result<f64, TestCaseError> {
    let eval = p.evaluate(a).unwrap();
    // h = 1e-5: the statics' own tolerance (scaled residual 1e-13) puts noise of ~1e-10
    // m on J, which a smaller step would amplify.
    let h = 1e-5;
    let scale = eval.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    let mut worst = 0.0f64;
    for i in 0..a.as_slice().len() {
        let fd =
            test_support::central_difference_4(h, |d| p.cost(&shifted(a, i, d)).unwrap().0.total);
        let an = eval.gradient[i];
        let rel = (fd - an).abs() / (an.abs() + 1e-2 * scale);
        worst = worst.max(rel);
        prop_assert!(
            rel <= tolerance,
            "i={i} fd={fd:e} adjoint={an:e} (largest component {scale:e}): {rel:e}"
        );
    }
    Ok(worst)
}

/// The paper's grasp of a disc of radius 2 cm placed against node `node` of the arm's
/// equilibrium for `a`, from direction `angle` (rad), overlapping the arm's surface there
/// by `depth` (m): the obstacle penalty is active by construction.
fn grasp_touching(
    p: &Problem,
    a: &Activations,
    node: usize,
    angle: f64,
    depth: f64,
) -> Option<Grasp> {
    let eq = statics_solver::solve(p.energy(), a).unwrap();
    let radius = 0.02;
    let reach = radius + p.arm().node_radii()[node] - depth;
    let c = eq.poses[node].position() + Vector2::new(angle.cos(), angle.sin()) * reach;
    Grasp::paper([c.x, c.y], radius).ok().filter(|g| Problem::new(p.energy().clone(), *g).is_ok())
}

fn penalty(grasp: &Grasp, p: &Problem, a: &Activations) -> f64 {
    grasp.obstacle.cost(p.arm(), &statics_solver::solve(p.energy(), a).unwrap().poses)
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn reach_adjoint_gradient_equals_central_differences(
        a in interior(12), x in -0.15..0.2f64, y in -0.15..0.2f64,
        mu in prop::sample::select(vec![1.0, 1e5])
    ) {
        prop_assume!(x.hypot(y) > 0.03);
        let p = Problem::new(energy(12), Reach::new([x, y], mu).unwrap()).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        let worst = check_gradient(&p, &a, 1e-7)?;
        println!("observed: reach gradient, worst relative error {worst:.1e}");
    }

    /// The grasp's pull and its obstacle penalty (the disc overlaps one node of the
    /// grasping part by 20 µm … 0.2 mm; the optimised grasp's is 0.1 mm), `ξ = 1e10` 1/m².
    #[test]
    fn grasp_adjoint_gradient_equals_central_differences(
        a in interior(12), node in 5usize..=12, angle in 0.0..std::f64::consts::TAU,
        depth in 2e-5..2e-4f64
    ) {
        let reach = Problem::new(energy(12), Reach::paper([0.1, 0.1]).unwrap()).unwrap();
        let grasp = grasp_touching(&reach, &a, node, angle, depth);
        prop_assume!(grasp.is_some());
        let grasp = grasp.unwrap();
        let p = Problem::new(energy(12), grasp).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        let active = penalty(&grasp, &p, &a);
        prop_assert!(active > 0.0, "the obstacle penalty must be active");
        let worst = check_gradient(&p, &a, 2e-8)?;
        println!("observed: grasp gradient (penalty {active:.1e} m), worst relative error {worst:.1e}");
    }

    #[test]
    fn reach_hessian_equals_central_differences_of_the_gradient(
        a in interior(8), x in -0.15..0.2f64, y in -0.15..0.2f64
    ) {
        prop_assume!(x.hypot(y) > 0.03);
        // A small tip weight keeps the rank-2 tip term from dwarfing the others.
        let p = Problem::new(energy(8), Reach::new([x, y], 10.0).unwrap()).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        let worst = check_hessian(&p, &a, |_, _| 0.0)?;
        println!("observed: reach Hessian, worst error {worst:.1e} of the largest entry");
    }

    /// The grasp's Hessian is exact but for the concave parts of the pose-space curvature
    /// at a penetrating node (penetration `p`, distance `d` from the centre, tangent `t`):
    /// of the obstacle it keeps `ξ ℓ n nᵀ` (Gauss–Newton) and leaves out `−ξ ℓ (p/d) t tᵀ`;
    /// of the smoothed pull `Φ_ε(g)` on a grasping node it keeps `μ ℓ Φ_ε'' n nᵀ` and leaves
    /// out `μ ℓ (Φ_ε'(g)/d) t tᵀ` (negative inside the surface, `g < 0`). Central
    /// differences of the gradient equal the Hessian plus that left-out part, carried to
    /// the activations by `∂r_i/∂α = (∂r_i/∂w)(∂w/∂α)`.
    #[test]
    fn grasp_hessian_is_central_differences_of_the_gradient_less_the_obstacle_concavity(
        a in interior(8), node in 4usize..=8, angle in 0.0..std::f64::consts::TAU,
        depth in 2e-5..2e-4f64
    ) {
        let reach = Problem::new(energy(8), Reach::paper([0.1, 0.1]).unwrap()).unwrap();
        let grasp = grasp_touching(&reach, &a, node, angle, depth);
        prop_assume!(grasp.is_some());
        // ξ = 1e7 and ε = 1e-2 m (the optimiser's softest relaxation): the same terms, a
        // matrix whose entries central differences resolve (at ε = 1e-4 m the pull's
        // third derivative, ~1/ε², puts the differences' own error near 2e-8).
        let mut grasp = grasp.unwrap();
        grasp.obstacle.xi = 1e7;
        grasp.smoothing = 1e-2;
        let p = Problem::new(energy(8), grasp).unwrap();
        prop_assume!(!near_kink(&p, &a, 1e-3));
        let eq = statics_solver::solve(p.energy(), &a).unwrap();
        let disc: Disc = *grasp.disc();
        let (l, radii) = (p.arm().element_length(), p.arm().node_radii());
        // The pull's curvature needs `d > 0`: no centreline node at the centre.
        prop_assume!(eq.poses.iter().all(|q| (q.position() - disc.center).norm() > disc.radius));
        let first_grasping = (grasp.from_fraction * p.arm().length / l - 1e-9).ceil().max(1.0) as usize;
        prop_assert!(penalty(&grasp, &p, &a) > 0.0, "the obstacle penalty must be active");
        let sens = eq.sensitivity(p.energy());
        // Per penetrating node: −ξ ℓ p/d and the row tᵀ ∂r_i/∂α.
        let mut concave: Vec<(f64, Vec<f64>)> = Vec::new();
        for i in 1..eq.poses.len() {
            let d = (eq.poses[i].position() - disc.center).norm();
            let depth = disc.radius + radii[i] - d;
            if depth > 0.0 {
                let n = (eq.poses[i].position() - disc.center) / d;
                let t = Vector3::new(-n.y, n.x, 0.0);
                let jac = node_jacobian(l, &eq.strains, &eq.poses, i);
                let row: Vec<f64> = (0..8)
                    .flat_map(|j| (0..3).map(move |m| (j, m)))
                    .map(|(j, m)| t.dot(&(jac[j] * sens.get(j, m))))
                    .collect();
                // Φ_ε'(g) = g/√(g² + ε²) at the surface gap g = −depth.
                let pull_slope = -depth / depth.hypot(grasp.smoothing);
                let pull = if i >= first_grasping { grasp.mu_grasp * l * pull_slope / d } else { 0.0 };
                concave.push((-grasp.obstacle.xi * l * depth / d + pull, row));
            }
        }
        let left_out = |r: usize, c: usize| concave.iter().map(|(w, row)| w * row[r] * row[c]).sum::<f64>();
        let worst = check_hessian(&p, &a, left_out)?;
        println!("observed: grasp Hessian, worst error {worst:.1e} of the largest entry");
    }
}

/// Central differences of the gradient (h = 1e-6) against `∇²J + left_out`, entry by
/// entry, within `3e-9` of the largest entry; returns the worst error over the largest
/// entry.
fn check_hessian(
    p: &Problem,
    a: &Activations,
    left_out: impl Fn(usize, usize) -> f64,
) -> Result<f64, TestCaseError> {
    let hess = p.hessian(&p.evaluate(a).unwrap());
    let h = 1e-6;
    let n = a.as_slice().len();
    let mut scale = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            scale = scale.max(hess[(i, j)].abs());
        }
    }
    let mut worst = 0.0f64;
    for j in 0..n {
        let gp = p.evaluate(&shifted(a, j, h)).unwrap().gradient;
        let gm = p.evaluate(&shifted(a, j, -h)).unwrap().gradient;
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let model = hess[(i, j)] + left_out(i, j);
            worst = worst.max((fd - model).abs() / scale);
            prop_assert!(
                (fd - model).abs() <= 3e-9 * scale,
                "H[{i},{j}] = {:e} (+ {:e} left out), fd {fd:e} (largest entry {scale:e})",
                hess[(i, j)],
                left_out(i, j)
            );
        }
    }
    Ok(worst)
}
