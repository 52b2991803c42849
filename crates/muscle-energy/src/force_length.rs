//! The Hill force–length curve `f_l` and its antiderivative `F_l` (Definition 1).

/// Highest polynomial degree a force–length curve may have.
pub const MAX_DEGREE: usize = 5;

/// A force–length curve: a polynomial `p(z)` on `[lower, upper]`, clipped at zero, and
/// zero outside. The paper's curve is [`ForceLength::hill_cubic`]; an experimentally
/// fitted polynomial is another value of this type.
///
/// `f_l` jumps from 0 to `p(lower)` at `z = lower`, so `F_l` is continuous with a kink
/// there; [`ForceLength::kinks`] lists such points for solvers and tests.
#[derive(Clone, Copy, Debug)]
pub struct ForceLength {
    /// Coefficients of `p` in ascending powers of `z`.
    coefficients: [f64; MAX_DEGREE + 1],
    /// Where the active range begins (fibre stretch, dimensionless).
    lower: f64,
    /// Where the active range ends: `upper`, or the first root of `p` before it.
    upper: f64,
    /// Coefficients `c_k / (k + 1)` of the antiderivative `∫ p` (less its factor `z`).
    antiderivative_coefficients: [f64; MAX_DEGREE + 1],
    /// `∫ p` at `lower`, through the antiderivative polynomial.
    antiderivative_at_lower: f64,
    /// Degree of `p` (index of the last non-zero coefficient).
    degree: usize,
}

/// Two curves are equal when their polynomials and active ranges are: everything else a
/// curve holds is derived from those (and comparing less keeps the check cheap for
/// solvers that compare every element's curves).
impl PartialEq for ForceLength {
    fn eq(&self, other: &Self) -> bool {
        self.coefficients == other.coefficients
            && self.lower == other.lower
            && self.upper == other.upper
    }
}

/// A polynomial force–length curve that is not a single non-negative lobe.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("force–length curve: {0}")]
pub struct CurveError(pub String);

impl ForceLength {
    /// The paper's curve (Sec. V-A):
    /// `f_l(z) = max(0, 3.06 z³ − 13.64 z² + 18.01 z − 6.44)` on `[0.6, 1.6]`, else 0.
    /// The cubic dips below zero for `z > 1.59597`, where it is clipped.
    pub fn hill_cubic() -> Self {
        Self::polynomial(&[-6.44, 18.01, -13.64, 3.06], 0.6, 1.6)
            .expect("the paper's cubic is a single positive lobe")
    }

    /// A curve `max(0, Σ_k c_k z^k)` on `[lower, upper]` (zero elsewhere), with
    /// `coefficients` in ascending powers. The polynomial must be non-negative at `lower`
    /// and change sign at most once on the range (one active lobe).
    pub fn polynomial(coefficients: &[f64], lower: f64, upper: f64) -> Result<Self, CurveError> {
        if coefficients.is_empty() || coefficients.len() > MAX_DEGREE + 1 {
            return Err(CurveError(format!(
                "{} coefficients given; allowed 1 to {}",
                coefficients.len(),
                MAX_DEGREE + 1
            )));
        }
        if !(lower.is_finite() && upper.is_finite() && 0.0 <= lower && lower < upper) {
            return Err(CurveError(format!(
                "range [{lower}, {upper}]; allowed finite 0 ≤ lower < upper"
            )));
        }
        let mut c = [0.0; MAX_DEGREE + 1];
        c[..coefficients.len()].copy_from_slice(coefficients);
        let p = |z: f64| horner(&c, z);
        if p(lower) < 0.0 {
            return Err(CurveError(format!("p(lower = {lower}) = {} < 0", p(lower))));
        }
        // First sign change after `lower`, then check that p stays ≤ 0 beyond it.
        const SAMPLES: usize = 4096;
        let dz = (upper - lower) / SAMPLES as f64;
        let mut end = upper;
        for i in 1..=SAMPLES {
            let z = lower + i as f64 * dz;
            if p(z) < 0.0 {
                let (mut a, mut b) = (z - dz, z);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if p(m) >= 0.0 { a = m } else { b = m }
                }
                end = a;
                if (i..=SAMPLES).any(|k| p(lower + k as f64 * dz) > 0.0) {
                    return Err(CurveError("more than one positive lobe on the range".into()));
                }
                break;
            }
        }
        let degree = (0..=MAX_DEGREE).rev().find(|&k| c[k] != 0.0).unwrap_or(0);
        let antiderivative_coefficients = std::array::from_fn(|k| c[k] / (k + 1) as f64);
        let mut curve = Self {
            coefficients: c,
            lower,
            upper: end,
            antiderivative_coefficients,
            antiderivative_at_lower: 0.0,
            degree,
        };
        curve.antiderivative_at_lower = curve.antiderivative(lower);
        Ok(curve)
    }

    fn antiderivative(&self, z: f64) -> f64 {
        let mut acc = 0.0;
        for k in (0..=self.degree).rev() {
            acc = acc * z + self.antiderivative_coefficients[k];
        }
        acc * z
    }

    /// `f_l(z)`: the active force per unit of maximum force at fibre stretch `z`.
    #[inline]
    pub fn force(&self, z: f64) -> f64 {
        if z >= self.lower && z <= self.upper { self.horner(z) } else { 0.0 }
    }

    /// Degree of the polynomial `p` (index of its last non-zero coefficient).
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The coefficients of `p` in ascending powers of `z`, up to its degree.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients[..=self.degree]
    }

    /// [`ForceLength::force`] for a curve whose [`degree`](ForceLength::degree) is `D`,
    /// with the polynomial unrolled and the range test a select instead of a branch, so
    /// that loops over many fibres vectorise. Equal bit for bit to `force` when `D` is
    /// the curve's degree.
    #[inline(always)]
    pub fn force_of_degree<const D: usize>(&self, z: f64) -> f64 {
        let mut acc = 0.0;
        for k in (0..=D.min(MAX_DEGREE)).rev() {
            acc = acc * z + self.coefficients[k];
        }
        if (z >= self.lower) & (z <= self.upper) { acc } else { 0.0 }
    }

    /// `max(0, max f_l')` over the active range: the steepest rise of the curve (for the
    /// Hill cubic, 4.95 at `z = 0.6`). `p'` is sampled at 4096 points and both ends, and
    /// refined by golden-section search around the largest sample.
    pub fn max_slope(&self) -> f64 {
        const SAMPLES: usize = 4096;
        let slope = |z: f64| self.force_and_slope(z).1;
        let dz = (self.upper - self.lower) / SAMPLES as f64;
        let (mut best_z, mut best) = (self.lower, slope(self.lower));
        for i in 1..=SAMPLES {
            let z = if i == SAMPLES { self.upper } else { self.lower + i as f64 * dz };
            if slope(z) > best {
                (best_z, best) = (z, slope(z));
            }
        }
        let (mut a, mut b) = ((best_z - dz).max(self.lower), (best_z + dz).min(self.upper));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..100 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if slope(c) > slope(d) { b = d } else { a = c }
        }
        best.max(slope(0.5 * (a + b))).max(0.0)
    }

    /// `(f_l(z), f_l'(z))` in one pass.
    #[inline]
    pub fn force_and_slope(&self, z: f64) -> (f64, f64) {
        // The Horner loop unrolled for the degree (one branch, predictable, instead of a
        // loop counter per coefficient); the same operations in the same order.
        match self.degree {
            0 => self.force_and_slope_of_degree::<0>(z),
            1 => self.force_and_slope_of_degree::<1>(z),
            2 => self.force_and_slope_of_degree::<2>(z),
            3 => self.force_and_slope_of_degree::<3>(z),
            4 => self.force_and_slope_of_degree::<4>(z),
            _ => self.force_and_slope_of_degree::<MAX_DEGREE>(z),
        }
    }

    /// [`ForceLength::force_and_slope`] for a curve of degree `D`: evaluated everywhere,
    /// then selected, so it is branch-free.
    #[inline(always)]
    fn force_and_slope_of_degree<const D: usize>(&self, z: f64) -> (f64, f64) {
        let (mut p, mut dp) = (0.0, 0.0);
        for k in (0..=D.min(MAX_DEGREE)).rev() {
            dp = dp * z + p;
            p = p * z + self.coefficients[k];
        }
        let inside = z >= self.lower && z <= self.upper;
        (if inside { p } else { 0.0 }, if inside { dp } else { 0.0 })
    }

    /// [`ForceLength::force_and_slope`] at `L` stretches at once, bit for bit the same
    /// per lane; written lane-wise so that it vectorises.
    #[inline]
    pub fn force_and_slope_lanes<const L: usize>(&self, z: &[f64; L]) -> ([f64; L], [f64; L]) {
        match self.degree {
            0 => self.force_and_slope_lanes_of_degree::<0, L>(z),
            1 => self.force_and_slope_lanes_of_degree::<1, L>(z),
            2 => self.force_and_slope_lanes_of_degree::<2, L>(z),
            3 => self.force_and_slope_lanes_of_degree::<3, L>(z),
            4 => self.force_and_slope_lanes_of_degree::<4, L>(z),
            _ => self.force_and_slope_lanes_of_degree::<MAX_DEGREE, L>(z),
        }
    }

    #[inline(always)]
    fn force_and_slope_lanes_of_degree<const D: usize, const L: usize>(
        &self,
        z: &[f64; L],
    ) -> ([f64; L], [f64; L]) {
        let (mut p, mut dp) = ([0.0; L], [0.0; L]);
        for k in (0..=D.min(MAX_DEGREE)).rev() {
            for l in 0..L {
                dp[l] = dp[l] * z[l] + p[l];
                p[l] = p[l] * z[l] + self.coefficients[k];
            }
        }
        for l in 0..L {
            let inside = (z[l] >= self.lower) & (z[l] <= self.upper);
            p[l] = if inside { p[l] } else { 0.0 };
            dp[l] = if inside { dp[l] } else { 0.0 };
        }
        (p, dp)
    }

    /// [`ForceLength::integral`] at `L` stretches at once, bit for bit the same per lane.
    #[inline]
    pub fn integral_lanes<const L: usize>(&self, z: &[f64; L]) -> [f64; L] {
        let mut y = [0.0; L];
        for l in 0..L {
            // `f64::clamp`, without its check of the bounds (valid by construction).
            let (lo, hi) = (self.lower, self.upper);
            y[l] = if z[l] < lo {
                lo
            } else if z[l] > hi {
                hi
            } else {
                z[l]
            };
        }
        let mut acc = [0.0; L];
        for k in (0..=self.degree).rev() {
            let c = self.antiderivative_coefficients[k];
            for l in 0..L {
                acc[l] = acc[l] * y[l] + c;
            }
        }
        for l in 0..L {
            acc[l] = acc[l] * y[l] - self.antiderivative_at_lower;
        }
        acc
    }

    /// `f_l'(z)` (zero outside the active range; undefined at the kinks, where the
    /// value from inside the range is returned).
    #[inline]
    pub fn slope(&self, z: f64) -> f64 {
        if z >= self.lower && z <= self.upper { self.force_and_slope(z).1 } else { 0.0 }
    }

    /// `f_l''(z)` (zero outside the active range; at the kinks, the value from inside).
    #[inline]
    pub fn second_slope(&self, z: f64) -> f64 {
        if !(z >= self.lower && z <= self.upper) {
            return 0.0;
        }
        let (mut p, mut dp, mut ddp) = (0.0, 0.0, 0.0);
        for k in (0..=self.degree).rev() {
            ddp = ddp * z + 2.0 * dp;
            dp = dp * z + p;
            p = p * z + self.coefficients[k];
        }
        ddp
    }

    /// `(f_l'(z), f_l''(z))` in one pass: bit for bit [`ForceLength::slope`] and
    /// [`ForceLength::second_slope`] (the same Horner recurrences), unrolled for the degree.
    #[inline]
    pub fn slope_and_second_slope(&self, z: f64) -> (f64, f64) {
        match self.degree {
            0 => self.slopes_of_degree::<0>(z),
            1 => self.slopes_of_degree::<1>(z),
            2 => self.slopes_of_degree::<2>(z),
            3 => self.slopes_of_degree::<3>(z),
            4 => self.slopes_of_degree::<4>(z),
            _ => self.slopes_of_degree::<MAX_DEGREE>(z),
        }
    }

    /// [`ForceLength::slope_and_second_slope`] for a curve of degree `D`, branch-free.
    #[inline(always)]
    fn slopes_of_degree<const D: usize>(&self, z: f64) -> (f64, f64) {
        let (mut p, mut dp, mut ddp) = (0.0, 0.0, 0.0);
        for k in (0..=D.min(MAX_DEGREE)).rev() {
            ddp = ddp * z + 2.0 * dp;
            dp = dp * z + p;
            p = p * z + self.coefficients[k];
        }
        let inside = z >= self.lower && z <= self.upper;
        (if inside { dp } else { 0.0 }, if inside { ddp } else { 0.0 })
    }

    /// `F_l(z) = ∫_0^z f_l`.
    #[inline]
    pub fn integral(&self, z: f64) -> f64 {
        self.antiderivative(z.clamp(self.lower, self.upper)) - self.antiderivative_at_lower
    }

    /// The points where `f_l` is discontinuous or clipped (`F_l` has a kink or a
    /// curvature jump there).
    pub fn kinks(&self) -> [f64; 2] {
        [self.lower, self.upper]
    }
}

impl ForceLength {
    #[inline]
    fn horner(&self, z: f64) -> f64 {
        let mut acc = 0.0;
        for k in (0..=self.degree).rev() {
            acc = acc * z + self.coefficients[k];
        }
        acc
    }
}

fn horner(c: &[f64; MAX_DEGREE + 1], z: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * z + ck)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hill_cubic_matches_the_paper_and_is_clipped() {
        let f = ForceLength::hill_cubic();
        assert_eq!(f.force(0.59), 0.0);
        assert!((f.force(0.6) - 0.11656).abs() < 1e-12, "jump at the kink: {}", f.force(0.6));
        assert!((f.force(1.0) - 0.99).abs() < 1e-12);
        let [lo, hi] = f.kinks();
        assert_eq!(lo, 0.6);
        assert!((hi - 1.59597).abs() < 1e-5, "clip root {hi}");
        assert_eq!(f.force(1.598), 0.0);
        assert_eq!(f.force(2.0), 0.0);
        assert_eq!(f.integral(0.3), 0.0);
        assert!(f.integral(3.0) > 0.0 && f.integral(3.0) == f.integral(1.7));
        for z in [0.0, 0.6, 0.9, 1.2, 1.59, 1.7, 2.5] {
            assert!(f.force(z) >= 0.0);
        }
    }

    #[test]
    fn max_slope_of_the_hill_cubic_is_at_the_lower_end() {
        // p'(z) = 9.18 z² − 27.28 z + 18.01 falls on [0.6, 1.486]: largest at z = 0.6.
        let f = ForceLength::hill_cubic();
        let expect = 9.18 * 0.36 - 27.28 * 0.6 + 18.01;
        assert!((f.max_slope() - expect).abs() < 1e-12, "{}", f.max_slope());
        // An interior maximum: p = z − (z − 1)³/3 on [0, 2] has p' = 1 − (z − 1)², max 1 at z = 1.
        let g = ForceLength::polynomial(&[1.0 / 3.0, 0.0, 1.0, -1.0 / 3.0], 0.0, 2.0).unwrap();
        assert!((g.max_slope() - 1.0).abs() < 1e-12, "{}", g.max_slope());
    }

    #[test]
    fn force_of_degree_equals_force_bit_for_bit() {
        let f = ForceLength::hill_cubic();
        assert_eq!(f.degree(), 3);
        for i in 0..=2200 {
            let z = i as f64 * 1e-3;
            assert_eq!(f.force_of_degree::<3>(z).to_bits(), f.force(z).to_bits(), "z = {z}");
            assert_eq!(f.force_of_degree::<MAX_DEGREE>(z).to_bits(), f.force(z).to_bits());
        }
        assert_eq!(f.force_of_degree::<3>(f64::NAN), 0.0);
    }

    /// The fused slopes are `slope` and `second_slope` bit for bit, inside the active range
    /// and out of it, for a curve of each degree.
    #[test]
    fn fused_slopes_equal_slope_and_second_slope_bit_for_bit() {
        let curves = [
            ForceLength::polynomial(&[0.5], 0.2, 1.8).unwrap(),
            ForceLength::polynomial(&[0.2, 0.5], 0.2, 1.8).unwrap(),
            ForceLength::polynomial(&[0.5, 1.0, -0.5], 0.2, 1.8).unwrap(),
            ForceLength::hill_cubic(),
            ForceLength::polynomial(&[0.1, 0.4, 0.3, -0.2, 0.05], 0.3, 1.9).unwrap(),
            ForceLength::polynomial(&[0.1, 0.4, 0.3, -0.2, 0.05, -0.01], 0.3, 1.9).unwrap(),
        ];
        for (degree, f) in curves.iter().enumerate() {
            assert_eq!(f.degree(), degree);
            for i in 0..=2200 {
                let z = i as f64 * 1e-3;
                let (d1, d2) = f.slope_and_second_slope(z);
                assert_eq!(d1.to_bits(), f.slope(z).to_bits(), "degree {degree}, z = {z}");
                assert_eq!(d2.to_bits(), f.second_slope(z).to_bits(), "degree {degree}, z = {z}");
            }
        }
    }

    #[test]
    fn curves_with_two_lobes_or_negative_start_are_refused() {
        assert!(ForceLength::polynomial(&[-1.0, 1.0], 0.0, 2.0).is_err());
        // (z − 0.5)² − 0.01: positive, negative, positive on [0, 1].
        assert!(ForceLength::polynomial(&[0.24, -1.0, 1.0], 0.0, 1.0).is_err());
        assert!(ForceLength::polynomial(&[1.0], 1.0, 0.5).is_err());
    }

    proptest! {
        #[test]
        fn integral_derivative_is_force(z in 0.0..2.2f64) {
            let f = ForceLength::hill_cubic();
            let h = 1e-6;
            let [lo, hi] = f.kinks();
            prop_assume!((z - lo).abs() > 2.0 * h && (z - hi).abs() > 2.0 * h);
            let fd = (f.integral(z + h) - f.integral(z - h)) / (2.0 * h);
            prop_assert!((fd - f.force(z)).abs() < 1e-8, "z={z} fd={fd} f={}", f.force(z));
            let fd2 = (f.force(z + h) - f.force(z - h)) / (2.0 * h);
            prop_assert!((fd2 - f.slope(z)).abs() < 1e-6);
            let fd3 = (f.slope(z + h) - f.slope(z - h)) / (2.0 * h);
            prop_assert!((fd3 - f.second_slope(z)).abs() < 1e-6, "z={z} fd={fd3} f''={}", f.second_slope(z));
        }

        /// The lane-wise evaluations equal the scalar ones bit for bit.
        #[test]
        fn lanes_equal_the_scalar_curve_bit_for_bit(z in prop::array::uniform8(0.0..2.2f64)) {
            let f = ForceLength::hill_cubic();
            let (force, slope) = f.force_and_slope_lanes(&z);
            let integral = f.integral_lanes(&z);
            for l in 0..8 {
                prop_assert_eq!((force[l], slope[l]), f.force_and_slope(z[l]));
                prop_assert_eq!(integral[l], f.integral(z[l]));
            }
        }
    }
}
