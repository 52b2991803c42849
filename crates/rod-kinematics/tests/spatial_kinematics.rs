//! The spatial strain map: rest pose, closed circles, round trips and the pose Jacobians.

use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use rod_kinematics::spatial::rotation::log_quaternion;
use rod_kinematics::spatial::{
    SpatialPose, SpatialStrain, integrate, node_jacobian, strains_from_poses, tip_jacobian,
};

fn strain() -> impl Strategy<Value = SpatialStrain> {
    (prop::array::uniform3(-0.3..0.3f64), 0.5..1.7f64, prop::array::uniform3(-60.0..60.0f64))
        .prop_map(|(s, n3, k)| {
            SpatialStrain::new(Vector3::new(s[0], s[1], n3), Vector3::new(k[0], k[1], k[2]))
        })
}

#[test]
fn rest_strains_give_the_straight_arm_along_x_with_d1_down() {
    let poses = integrate(0.002, &[SpatialStrain::REST; 100]);
    let tip = poses[100];
    assert!((tip.position - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-15);
    let q = tip.directors();
    assert!((q.row(0).transpose() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
    assert!((q.row(1).transpose() - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    assert!((q.row(2).transpose() - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
    // ν = Q ∂s r: the rest strain is e3.
    assert!((q * Vector3::x() - Vector3::z()).norm() < 1e-15);
}

#[test]
fn constant_bending_closes_a_circle_in_the_plane_it_bends() {
    // κ1 = −2π/L0 about d1 = −ẑ bends toward +y in the x–y plane, one full turn.
    let n = 64;
    let l = 1.0 / n as f64;
    let w = SpatialStrain::new(Vector3::z(), Vector3::new(-2.0 * std::f64::consts::PI, 0.0, 0.0));
    let poses = integrate(l, &vec![w; n]);
    assert!(poses[n].position.norm() < 1e-12, "{}", poses[n].position);
    assert!(poses[n / 4].position.y > 0.1 && poses.iter().all(|p| p.position.z.abs() < 1e-15));
}

#[test]
fn pure_twist_does_not_move_the_centreline() {
    let w = SpatialStrain::new(Vector3::z(), Vector3::new(0.0, 0.0, 40.0));
    let poses = integrate(0.01, &[w; 20]);
    assert!((poses[20].position - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-15);
    // d1 has turned by 0.2·40 = 8 rad about x̂.
    let d1 = poses[20].director(1);
    assert!((d1 - Vector3::new(0.0, 8f64.sin(), -(8f64.cos()))).norm() < 1e-13, "{d1}");
}

fn fd_pose(l: f64, ws: &[SpatialStrain], node: usize, j: usize, k: usize) -> Vector6<f64> {
    let h = if k < 3 { 1e-6 } else { 1e-4 };
    let shifted = |d: f64| {
        let mut w = ws.to_vec();
        let mut v = w[j].to_vector();
        v[k] += d;
        w[j] = SpatialStrain::from_vector(&v);
        integrate(l, &w)[node]
    };
    let (a, b): (SpatialPose, SpatialPose) = (shifted(h), shifted(-h));
    let dr = (a.position - b.position) / (2.0 * h);
    // The lab-frame rotation taking b's directors to a's.
    let dtheta = log_quaternion(&(a.orientation * b.orientation.inverse())) / (2.0 * h);
    Vector6::new(dr.x, dr.y, dr.z, dtheta.x, dtheta.y, dtheta.z)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn strains_to_poses_to_strains_round_trips(ws in prop::collection::vec(strain(), 8..60)) {
        // N ≥ 8 keeps ℓ|κ| ≤ 0.025 · 60√3 < π, where the map is a bijection.
        let l = 0.2 / ws.len() as f64;
        let back = strains_from_poses(l, &integrate(l, &ws));
        for (a, b) in ws.iter().zip(&back) {
            prop_assert!((a.nu - b.nu).norm() < 1e-12, "{} {}", a.nu, b.nu);
            prop_assert!((a.kappa - b.kappa).norm() < 1e-10 * (1.0 + a.kappa.norm()), "{} {}", a.kappa, b.kappa);
        }
    }

    #[test]
    fn tip_jacobian_matches_finite_differences(ws in prop::collection::vec(strain(), 2..16)) {
        let l = 0.2 / ws.len() as f64;
        let poses = integrate(l, &ws);
        let jac = tip_jacobian(l, &ws, &poses);
        for j in 0..ws.len() {
            for k in 0..6 {
                let fd = fd_pose(l, &ws, ws.len(), j, k);
                let an = jac[j].column(k).into_owned();
                prop_assert!((fd - an).norm() <= 2e-7 * (1.0 + an.norm()), "j={j} k={k} fd={fd} an={an}");
            }
        }
    }

    #[test]
    fn node_jacobian_matches_finite_differences_and_vanishes_beyond_the_node(
        ws in prop::collection::vec(strain(), 3..12), pick in 0.0..1.0f64,
    ) {
        let l = 0.2 / ws.len() as f64;
        let node = 1 + ((ws.len() - 1) as f64 * pick) as usize;
        let poses = integrate(l, &ws);
        let jac = node_jacobian(l, &ws, &poses, node);
        for j in 0..ws.len() {
            for k in 0..6 {
                let fd = fd_pose(l, &ws, node, j, k);
                let an = jac[j].column(k).into_owned();
                prop_assert!((fd - an).norm() <= 2e-7 * (1.0 + an.norm()), "node={node} j={j} k={k}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Constant strains wind the centreline into a circular helix: the distance between
    /// nodes i and i + k depends on k only.
    #[test]
    fn constant_strains_give_a_helix(w in strain()) {
        let poses = integrate(0.004, &[w; 50]);
        for k in [1, 5, 17] {
            let d0 = (poses[k].position - poses[0].position).norm();
            for i in 0..=50 - k {
                let d = (poses[i + k].position - poses[i].position).norm();
                prop_assert!((d - d0).abs() <= 1e-14, "k={k} i={i}");
            }
        }
    }
}
