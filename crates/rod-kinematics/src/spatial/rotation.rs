//! Rotations: the hat map, the exponential and an atan2-based logarithm on unit
//! quaternions, and the right and left Jacobians of SO(3).
//!
//! Conventions: `exp(φ)` is the rotation by `|φ|` about `φ/|φ|`;
//! `exp([φ + δ]×) = exp([φ]×) exp([J_r(φ) δ]×) = exp([J_l(φ) δ]×) exp([φ]×)` to first
//! order in `δ`.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Below this angle (rad) the trigonometric ratios use their Taylor series.
const SMALL_ANGLE: f64 = 1e-4;

/// `[v]×`, the matrix with `[v]× a = v × a`.
#[inline]
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The unit quaternion of the rotation by `|φ|` (rad) about `φ`.
#[inline]
pub fn exp_quaternion(phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt();
    let (w, s) = if theta < SMALL_ANGLE {
        // sin(θ/2)/θ and cos(θ/2) to O(θ⁴).
        (1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0, 0.5 - theta2 / 48.0)
    } else {
        let (sin, cos) = (0.5 * theta).sin_cos();
        (cos, sin / theta)
    };
    UnitQuaternion::new_unchecked(Quaternion::new(w, s * phi.x, s * phi.y, s * phi.z))
}

/// The rotation vector `φ` (|φ| ≤ π) with `exp(φ) = q`, by `θ = 2 atan2(|v|, w)` on the
/// hemisphere `w ≥ 0` (accurate at small angles, unlike an `acos`).
#[inline]
pub fn log_quaternion(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut w, mut v) = (q.scalar(), q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let n = v.norm();
    let scale = if n < 1e-8 { 2.0 / w } else { 2.0 * n.atan2(w) / n };
    v * scale
}

/// `(1 − cos θ)/θ²` and `(θ − sin θ)/θ³` for `θ = |φ|`.
#[inline]
fn jacobian_coefficients(theta2: f64) -> (f64, f64) {
    if theta2 < SMALL_ANGLE * SMALL_ANGLE {
        (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
    } else {
        let theta = theta2.sqrt();
        let (sin, cos) = theta.sin_cos();
        ((1.0 - cos) / theta2, (theta - sin) / (theta2 * theta))
    }
}

/// The right Jacobian `J_r(φ) = I − (1 − cos θ)/θ² [φ]× + (θ − sin θ)/θ³ [φ]×²`.
#[inline]
pub fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let (a, b) = jacobian_coefficients(phi.norm_squared());
    let k = hat(phi);
    Matrix3::identity() - k * a + k * k * b
}

/// The left Jacobian `J_l(φ) = J_r(−φ) = J_r(φ)ᵀ`.
#[inline]
pub fn left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    right_jacobian(&-phi)
}

/// `J_r(φ)⁻¹ = I + ½[φ]× + (1/θ² − (1 + cos θ)/(2θ sin θ)) [φ]×²` (for `θ < π`).
#[inline]
pub fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let c = if theta2 < SMALL_ANGLE * SMALL_ANGLE {
        1.0 / 12.0 + theta2 / 720.0
    } else {
        let theta = theta2.sqrt();
        let (sin, cos) = theta.sin_cos();
        1.0 / theta2 - (1.0 + cos) / (2.0 * theta * sin)
    };
    let k = hat(phi);
    Matrix3::identity() + k * 0.5 + k * k * c
}

/// `J_l(φ)⁻¹ = J_r(−φ)⁻¹`.
#[inline]
pub fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    right_jacobian_inverse(&-phi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vector(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-scale..scale).prop_map(|a| Vector3::new(a[0], a[1], a[2]))
    }

    #[test]
    fn hat_is_the_cross_product() {
        let (a, b) = (Vector3::new(0.3, -1.2, 2.0), Vector3::new(-0.7, 0.4, 1.1));
        assert!((hat(&a) * b - a.cross(&b)).norm() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn exp_agrees_with_rodrigues_and_log_inverts_it(phi in vector(1.8), tiny in vector(1e-5)) {
            for p in [phi, tiny] {
                let r = exp_quaternion(&p).to_rotation_matrix().into_inner();
                let (a, b) = jacobian_coefficients(p.norm_squared());
                let k = hat(&p);
                // Rodrigues: exp([φ]×) = I + sinθ/θ [φ]× + (1 − cosθ)/θ² [φ]×², sinθ/θ = 1 − θ² b.
                let rodrigues = Matrix3::identity() + k * (1.0 - p.norm_squared() * b) + k * k * a;
                prop_assert!((r - rodrigues).norm() < 1e-14);
                let back = log_quaternion(&exp_quaternion(&p));
                prop_assert!((back - p).norm() <= 1e-15 * (1.0 + p.norm()) + 1e-22, "{p} {back}");
            }
        }

        #[test]
        fn jacobians_match_finite_differences(phi in vector(1.8), delta in vector(1.0)) {
            let h = 1e-6;
            let q = exp_quaternion(&phi);
            let fd_right = (log_quaternion(&(q.inverse() * exp_quaternion(&(phi + delta * h))))
                - log_quaternion(&(q.inverse() * exp_quaternion(&(phi - delta * h))))) / (2.0 * h);
            let fd_left = (log_quaternion(&(exp_quaternion(&(phi + delta * h)) * q.inverse()))
                - log_quaternion(&(exp_quaternion(&(phi - delta * h)) * q.inverse()))) / (2.0 * h);
            prop_assert!((fd_right - right_jacobian(&phi) * delta).norm() < 1e-8);
            prop_assert!((fd_left - left_jacobian(&phi) * delta).norm() < 1e-8);
            prop_assert!((right_jacobian_inverse(&phi) * right_jacobian(&phi) - Matrix3::identity()).norm() < 1e-13);
            prop_assert!((left_jacobian_inverse(&phi) * left_jacobian(&phi) - Matrix3::identity()).norm() < 1e-13);
        }
    }
}
