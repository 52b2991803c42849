//! Eight `f64` lanes in one register ([`F64x8`], AVX-512 where the build targets it) and
//! the few lane-wise functions the spatial element loops need beyond arithmetic.
//!
//! The element loops written over `[f64; 8]` arrays vectorise only at the width the
//! compiler prefers (256 bits on most AVX-512 cores); [`F64x8`] keeps every operation at
//! eight lanes, and [`recip_sqrt`] replaces a square root and a division, which do not
//! pipeline, by multiplications and fused multiply-adds that do. The one `unsafe` call of
//! the workspace is here: AVX-512's reciprocal square root estimate, which `wide` does not
//! wrap.

/// Eight `f64` lanes.
pub type F64x8 = wide::f64x8;

/// Lane-wise `1/√x` for normal `x > 0`, to within 2 ulp of the correctly rounded value: a
/// first guess refined by Newton steps `y ← y (3/2 − x/2 · y²)`, each squaring the
/// relative error. With AVX-512 the guess is `vrsqrt14pd` (relative error below 2⁻¹⁴,
/// two steps); otherwise the exponent-halving guess (below 3.5e-2, four steps).
#[inline(always)]
pub fn recip_sqrt(x: F64x8) -> F64x8 {
    let (mut y, steps) = first_guess(x);
    let half_x = x * F64x8::splat(0.5);
    let three_halves = F64x8::splat(1.5);
    for _ in 0..steps {
        y *= (half_x * y).mul_neg_add(y, three_halves);
    }
    y
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[allow(unsafe_code)]
#[inline(always)]
fn first_guess(x: F64x8) -> (F64x8, usize) {
    use std::arch::x86_64::{_mm512_loadu_pd, _mm512_rsqrt14_pd, _mm512_storeu_pd};
    let lanes = x.to_array();
    let mut guess = [0.0; 8];
    // SAFETY: this function exists only when the build enables AVX-512F, and both
    // pointers address the eight f64 of a live array.
    unsafe {
        _mm512_storeu_pd(guess.as_mut_ptr(), _mm512_rsqrt14_pd(_mm512_loadu_pd(lanes.as_ptr())))
    };
    (F64x8::new(guess), 2)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
#[inline(always)]
fn first_guess(x: F64x8) -> (F64x8, usize) {
    let bits = wide::u64x8::splat(0x5fe6_eb50_c7b5_37a9) - (x.to_bits() >> 1);
    (F64x8::from_bits(bits), 4)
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
