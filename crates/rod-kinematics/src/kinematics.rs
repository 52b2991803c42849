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

    proptest! {
        #![proptest_config(ProptestConfig {
            rng_seed: proptest::test_runner::RngSeed::Fixed(2021),
            ..ProptestConfig::default()
        })]

        /// A constant strain makes one element an exact circular arc of the continuum
        /// (eq. (1)): `θ` turns by `ℓκ` and the tip lies at
        /// `(1/κ) [sin ℓκ, −(1 − cos ℓκ); 1 − cos ℓκ, sin ℓκ] (ν1, ν2)`. The midpoint rule
        /// keeps the angle and the chord's direction `ℓκ/2` exactly and takes the chord's
        /// length as `ℓ|ν|` instead of `ℓ|ν| sinc(ℓκ/2)`: scaled by that sinc, its tip is
        /// the exact one to 4 ε ℓ (observed 2.1 ε ℓ). Any other angle rule turns the chord.
        #[test]
        fn one_element_is_the_exact_arc_up_to_its_chord_length(
            w in strain(), l in 1e-3..0.05f64
        ) {
            let q = integrate(l, &[w])[1];
            let t = l * w.kappa;
            let (sin, one_minus_cos) = (t.sin(), 2.0 * (0.5 * t).sin().powi(2));
            let (exact, sinc) = if t == 0.0 {
                ((l * w.nu1, l * w.nu2), 1.0)
            } else {
                (
                    (
                        (sin * w.nu1 - one_minus_cos * w.nu2) / w.kappa,
                        (one_minus_cos * w.nu1 + sin * w.nu2) / w.kappa,
                    ),
                    (0.5 * t).sin() / (0.5 * t),
                )
            };
            prop_assert_eq!(q.theta, t);
            let err = (q.x * sinc - exact.0).hypot(q.y * sinc - exact.1);
            println!("observed: {:.2} ε ℓ", err / (f64::EPSILON * l));
            prop_assert!(err <= 4.0 * f64::EPSILON * l, "tip {q:?}, exact arc {exact:?}, error {err:e} m");
        }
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
