//! Eight `f64` lanes in one register ([`F64x8`], AVX-512 where the build targets it) and
//! the few lane-wise functions the spatial element loops need beyond arithmetic.
//!
//! The element loops written over `[f64; 8]` arrays vectorise only at the width the
//! compiler prefers (256 bits on most AVX-512 cores); [`F64x8`] keeps every operation at
//! eight lanes, and [`recip_sqrt`] replaces a square root and a division, which do not
//! pipeline, by multiplications and fused multiply-adds that do.

/// Eight `f64` lanes.
pub type F64x8 = wide::f64x8;

/// Lane-wise `1/√x` for normal `x > 0`, to within 2 ulp of the correctly rounded value:
/// the exponent-halving first guess (relative error ≤ 3.5e-2) and four Newton steps
/// `y ← y (3/2 − x/2 · y²)`, each squaring the relative error (≤ 1.8e-3, 5e-6, 4e-11,
/// then round-off).
#[inline(always)]
pub fn recip_sqrt(x: F64x8) -> F64x8 {
    let bits = x.to_bits();
    let guess = wide::u64x8::splat(0x5fe6_eb50_c7b5_37a9) - (bits >> 1);
    let mut y = F64x8::from_bits(guess);
    let half_x = x * F64x8::splat(0.5);
    let three_halves = F64x8::splat(1.5);
    for _ in 0..4 {
        y *= (half_x * y).mul_neg_add(y, three_halves);
    }
    y
}

/// Lanes `at..at + 8` of `column`.
#[inline(always)]
pub fn load(column: &[f64], at: usize) -> F64x8 {
    let lanes: [f64; 8] = column[at..at + 8].try_into().expect("a slice of eight");
    F64x8::new(lanes)
}

/// Writes `v` into lanes `at..at + 8` of `column`.
#[inline(always)]
pub fn store(column: &mut [f64], at: usize, v: F64x8) {
    column[at..at + 8].copy_from_slice(v.as_array());
}

/// `Σ_k c_k x^k` by Horner, lane-wise.
#[inline(always)]
pub fn horner(c: &[f64], x: F64x8) -> F64x8 {
    c.iter().rev().fold(F64x8::ZERO, |acc, &k| acc.mul_add(x, F64x8::splat(k)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recip_sqrt_is_within_two_ulp_over_many_decades() {
        let mut worst = 0.0f64;
        let mut x = 1e-30f64;
        while x < 1e30 {
            let lanes = std::array::from_fn(|k| x * (1.0 + 0.37 * k as f64));
            let got = recip_sqrt(F64x8::new(lanes)).to_array();
            for (g, v) in got.iter().zip(lanes) {
                let exact = 1.0 / v.sqrt();
                worst = worst.max((g - exact).abs() / (exact * f64::EPSILON));
            }
            x *= 1.7;
        }
        // Observed: 1 ulp.
        assert!(worst <= 2.0, "{worst} ulp");
    }

    #[test]
    fn horner_evaluates_the_polynomial() {
        let c = [1.0, -2.0, 0.5, 3.0];
        let x = F64x8::new([0.0, 1.0, -1.0, 2.0, 0.5, 0.25, -3.0, 10.0]);
        for (got, x) in horner(&c, x).to_array().iter().zip(x.to_array()) {
            let exact = 1.0 - 2.0 * x + 0.5 * x * x + 3.0 * x * x * x;
            assert!((got - exact).abs() <= 1e-14 * exact.abs().max(1.0));
        }
    }
}
