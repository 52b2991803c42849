//! A branch-free `sin_cos` for the element loop: the libm call is not vectorised and
//! would cost more than all the rest of an element's work.
//!
//! Cody–Waite reduction by `π/2` in three parts (exact for `|x| < 2^20 π/2`, accurate
//! to a few ulp far beyond any angle a simulated arm reaches), then the fdlibm kernel
//! polynomials on `[−π/4, π/4]` and a quadrant swap done with bit masks.

// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

use crate::fma::mul_add;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `1.5 · 2^52`: adding and subtracting it rounds to the nearest integer, and the low
/// mantissa bits of the sum hold that integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
const PIO2_3: f64 = 2.022_266_248_795_950_631_54e-21;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)` within a few ulp of `f64::sin_cos` for `|x| ≤ 1e5` (tested: at most
/// 2 ε absolute, 4 ulp relative away from the zeros); NaN or infinite `x` gives NaN.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let shifted = mul_add(x, FRAC_2_PI, ROUNDER);
    let quadrant = shifted.to_bits();
    let k = shifted - ROUNDER;
    let r = mul_add(-k, PIO2_3, mul_add(-k, PIO2_2, mul_add(-k, PIO2_1, x)));
    let z = r * r;
    let horner = |c: [f64; 6]| c[..5].iter().rev().fold(c[5], |acc, &ck| mul_add(acc, z, ck));
    let sin_r = mul_add(r * z, horner([S1, S2, S3, S4, S5, S6]), r);
    let cos_r = mul_add(z * z, horner([C1, C2, C3, C4, C5, C6]), mul_add(-0.5, z, 1.0));
    // Quadrant q: sin x = ±(sin r | cos r), cos x = ±(cos r | sin r).
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
    let sin_bits = (cb & swap) | (sb & !swap);
    let cos_bits = (sb & swap) | (cb & !swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(sin_bits ^ sin_sign), f64::from_bits(cos_bits ^ cos_sign))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn exact_at_zero_and_quadrant_boundaries_are_right() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(std::f64::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-16 && c.abs() < 1e-16);
        let (s, c) = sin_cos(-std::f64::consts::PI);
        assert!(s.abs() < 1e-15 && (c + 1.0).abs() < 1e-16);
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
    }

    /// The angles the arm's nodes take (a spiral of the paper's arm turns its tip by
    /// 12.6 rad), every 1e-5 rad over [−13, 13]: the wide proptest below puts only about
    /// one case in 4000 there.
    #[test]
    fn sin_cos_agrees_with_libm_over_the_arms_angles() {
        let (mut abs, mut rel) = (0.0f64, 0.0f64);
        for i in 0..2_600_000 {
            let x = -13.0 + (i as f64 + 0.318_309_886) * 1e-5;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            abs = abs.max((s - s0).abs()).max((c - c0).abs());
            if s0.abs() > 1e-3 {
                rel = rel.max(ulps(s, s0));
            }
            if c0.abs() > 1e-3 {
                rel = rel.max(ulps(c, c0));
            }
        }
        println!(
            "observed over [−13, 13]: {:.2} ε absolute, {rel:.2} ulp relative",
            abs / f64::EPSILON
        );
        assert!(abs <= f64::EPSILON && rel <= 2.0, "{abs:e} absolute, {rel} ulp");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        #[test]
        fn sin_cos_agrees_with_libm_to_two_ulp_of_one(x in -1e5..1e5f64) {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Absolute error relative to 1 (the scale of the forces this feeds), and
            // relative error away from the zeros.
            prop_assert!((s - s0).abs() <= 2.0 * f64::EPSILON, "sin({x}) = {s}, libm {s0}");
            prop_assert!((c - c0).abs() <= 2.0 * f64::EPSILON, "cos({x}) = {c}, libm {c0}");
            if s0.abs() > 1e-3 { prop_assert!(ulps(s, s0) <= 4.0, "sin({x}): {} ulp", ulps(s, s0)); }
            if c0.abs() > 1e-3 { prop_assert!(ulps(c, c0) <= 4.0, "cos({x}): {} ulp", ulps(c, c0)); }
        }

        #[test]
        fn small_angles_keep_full_relative_accuracy(x in -1.0..1.0f64) {
            let (s, _) = sin_cos(x);
            prop_assert!(ulps(s, x.sin()) <= 2.0);
        }
    }
}
