//! Strains → poses (integration from the clamped base) and poses → strains.

use crate::types::{Pose, Strain};

/// The nodal poses (N + 1, base first) of an arm with element strains `strains`,
/// element length `element_length` (m), base clamped at [`Pose::BASE`].
///
/// `θ_{j+1} = θ_j + ℓκ_j`, `r_{j+1} = r_j + ℓ R(θ̄_j) (ν1, ν2)_j`, `θ̄_j = θ_j + ℓκ_j/2`.
pub fn integrate(element_length: f64, strains: &[Strain]) -> Vec<Pose> {
    let mut poses = Vec::with_capacity(strains.len() + 1);
    integrate_into(element_length, strains, &mut poses);
    poses
}

/// [`integrate`] into a caller-owned buffer (cleared first).
fn integrate_into(element_length: f64, strains: &[Strain], poses: &mut Vec<Pose>) {
    let l = element_length;
    poses.clear();
    let mut q = Pose::BASE;
    poses.push(q);
    for w in strains {
        let mid = q.theta + 0.5 * l * w.kappa;
        let (s, c) = mid.sin_cos();
        q = Pose {
            x: q.x + l * (w.nu1 * c - w.nu2 * s),
            y: q.y + l * (w.nu1 * s + w.nu2 * c),
            theta: q.theta + l * w.kappa,
        };
        poses.push(q);
    }
}

/// The element strains (N) of the nodal poses `poses` (N + 1, base first).
pub fn strains_from_poses(element_length: f64, poses: &[Pose]) -> Vec<Strain> {
    let l = element_length;
    poses
        .windows(2)
        .map(|pair| {
            let (a, b) = (pair[0], pair[1]);
            let (s, c) = (0.5 * (a.theta + b.theta)).sin_cos();
            let (dx, dy) = ((b.x - a.x) / l, (b.y - a.y) / l);
            Strain { nu1: c * dx + s * dy, nu2: -s * dx + c * dy, kappa: (b.theta - a.theta) / l }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn strain() -> impl Strategy<Value = Strain> {
        (0.5..1.7f64, -0.2..0.2f64, -100.0..100.0f64).prop_map(|(a, b, c)| Strain::new(a, b, c))
    }

    #[test]
    fn rest_strains_give_the_straight_arm() {
        let poses = integrate(0.002, &[Strain::REST; 100]);
        let tip = poses[100];
        assert!((tip.x - 0.2).abs() < 1e-15 && tip.y == 0.0 && tip.theta == 0.0);
    }

    #[test]
    fn constant_curvature_closes_a_circle() {
        // κ = 2π/L0 bends the arm into one full circle: the tip returns to the base.
        let n = 64;
        let l = 1.0 / n as f64;
        let poses = integrate(l, &vec![Strain::new(1.0, 0.0, 2.0 * std::f64::consts::PI); n]);
        let tip = poses[n];
        assert!(tip.x.abs() < 1e-12 && tip.y.abs() < 1e-12, "{tip:?}");
    }

    proptest! {
        #[test]
        fn strains_to_poses_to_strains_round_trips(ws in prop::collection::vec(strain(), 2..60)) {
            let l = 0.2 / ws.len() as f64;
            let back = strains_from_poses(l, &integrate(l, &ws));
            for (a, b) in ws.iter().zip(&back) {
                prop_assert!((a.nu1 - b.nu1).abs() < 1e-12);
                prop_assert!((a.nu2 - b.nu2).abs() < 1e-12);
                prop_assert!((a.kappa - b.kappa).abs() < 1e-9 * (1.0 + a.kappa.abs()));
            }
        }
    }
}
