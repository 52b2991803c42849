//! The force–length curves of the spatial presets, with the one extra integral the
//! transverse muscle's stored energy needs.

use crate::force_length::ForceLength;

/// COOMM's cubic `3.06 z³ − 13.64 z² + 18.01 z − 6.44`, ascending coefficients.
const HILL_CUBIC: [f64; 4] = [-6.44, 18.01, -13.64, 3.06];

/// A force–length curve `f_l` with its polynomial coefficients kept, so that
/// `∫ f_l(ζ) ζ⁻³ dζ` (the transverse muscle's energy) has a closed form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialCurve {
    /// The curve.
    pub force_length: ForceLength,
    coefficients: [f64; 4],
}

impl SpatialCurve {
    /// COOMM's curve: the cubic wherever it is ≥ 0, zero elsewhere (support
    /// 0.577292 < z < 1.595965, continuous).
    pub fn coomm() -> Self {
        let p = |z: f64| HILL_CUBIC.iter().rev().fold(0.0, |acc, c| acc * z + c);
        // The lower root by bisection, keeping p(hi) ≥ 0.
        let (mut lo, mut hi) = (0.5, 0.9);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p(mid) >= 0.0 { hi = mid } else { lo = mid }
        }
        let force_length = ForceLength::polynomial(&HILL_CUBIC, hi, 2.0)
            .expect("COOMM's cubic has one positive lobe above its lower root");
        Self { force_length, coefficients: HILL_CUBIC }
    }

    /// The seed paper's curve: the same cubic cut at `[0.6, 1.6]` (a jump at 0.6).
    pub fn cdc2021() -> Self {
        Self { force_length: ForceLength::hill_cubic(), coefficients: HILL_CUBIC }
    }

    /// `∫_{z_lo}^{clamp(z)} f_l(ζ) ζ⁻³ dζ`, the integral over the active range up to `z`.
    #[inline]
    pub fn inverse_cube_integral(&self, z: f64) -> f64 {
        let [lo, hi] = self.force_length.kinks();
        self.inverse_cube_antiderivative(z.clamp(lo, hi)) - self.inverse_cube_antiderivative(lo)
    }

    /// `∫ (c0 + c1 ζ + c2 ζ² + c3 ζ³) ζ⁻³ = −c0/(2ζ²) − c1/ζ + c2 ln ζ + c3 ζ`.
    #[inline]
    fn inverse_cube_antiderivative(&self, z: f64) -> f64 {
        let [c0, c1, c2, c3] = self.coefficients;
        -c0 / (2.0 * z * z) - c1 / z + c2 * z.ln() + c3 * z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coomm_curve_is_the_continuous_cubic_on_its_positive_lobe() {
        let c = SpatialCurve::coomm();
        let [lo, hi] = c.force_length.kinks();
        assert!((lo - 0.577292).abs() < 1e-6 && (hi - 1.595965).abs() < 1e-6, "{lo} {hi}");
        assert!(c.force_length.force(lo) < 1e-12 && c.force_length.force(lo - 1e-9) == 0.0);
        assert!((c.force_length.force(1.0) - 0.99).abs() < 1e-12);
    }

    #[test]
    fn inverse_cube_integral_differentiates_to_the_weighted_curve() {
        let c = SpatialCurve::coomm();
        for z in [0.6, 0.8, 1.0, 1.2, 1.5] {
            let h = 1e-6;
            let fd = (c.inverse_cube_integral(z + h) - c.inverse_cube_integral(z - h)) / (2.0 * h);
            assert!((fd - c.force_length.force(z) / (z * z * z)).abs() < 1e-8, "z = {z}");
        }
        assert_eq!(c.inverse_cube_integral(0.3), 0.0);
    }
}
