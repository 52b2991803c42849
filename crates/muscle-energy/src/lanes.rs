//! The stored energy of `L` elements side by side, one element per lane: `W`, `P` and
//! `Q` of [`ElementEnergy`] evaluated lane-wise, every quantity an `[f64; L]`, so that the
//! loops over lanes vectorise (with `L = 8`, one AVX-512 register per quantity).
//!
//! Each lane does the operations of [`ElementEnergy::energy`] and
//! [`ElementEnergy::stress_and_stiffness`] in the same order, so the results are bit for
//! bit the scalar law's; only the terms of a gradient component that is zero in every
//! element loaded are left out (they add `±0`; in the paper's arm no fibre sees the shear
//! `ν2` and the transverse muscle does not see `κ`). Solvers that treat many independent elements at once (the
//! statics' lockstep Newton solve) load elements into lanes and evaluate them together.

use crate::force_length::ForceLength;
use crate::stored_energy::ElementEnergy;

/// `L` strains: `[ν1, ν2, κ]`, each an `[f64; L]` (dimensionless, dimensionless, 1/m).
pub type StrainLanes<const L: usize> = [[f64; L]; 3];

/// `P = (n1, n2, m)` of `L` elements: `[n1, n2, m]`, each an `[f64; L]` (N, N, N·m).
pub type StressLanes<const L: usize> = [[f64; L]; 3];

/// The upper triangle of the symmetric `Q` of `L` elements, row by row:
/// `[q00, q01, q02, q11, q12, q22]` (units of `∂P/∂w`).
pub type StiffnessLanes<const L: usize> = [[f64; L]; 6];

/// One muscle's fibre in `L` elements.
#[derive(Clone, Debug)]
struct FibreLanes<const L: usize> {
    /// `ν^m` at `w = 0`.
    offset: [f64; L],
    /// `∂ν^m/∂w`, one row per strain component.
    gradient: [[f64; L]; 3],
    /// `u^m · capacity`, N: the activation-scaled force capacity.
    drive: [f64; L],
    /// The curve, one for all lanes.
    curve: ForceLength,
    /// Whether `∂ν^m/∂ν2` may be non-zero (it is zero in the template element, and then
    /// in every element loaded, the term is left out: it adds `±0`, which changes nothing).
    sees_nu2: bool,
    /// Whether `∂ν^m/∂κ` may be non-zero (likewise).
    sees_kappa: bool,
}

/// `L` elements' stored energies with their activations, lane-major.
#[derive(Clone, Debug)]
pub struct ElementLanes<const L: usize> {
    ea: [f64; L],
    ga: [f64; L],
    ei: [f64; L],
    fibres: Vec<FibreLanes<L>>,
}

impl<const L: usize> ElementLanes<L> {
    /// Lanes for elements with the muscles and force–length curves of `template`, each
    /// lane holding an unloaded element (unit stiffnesses, no drive) until
    /// [`load`](Self::load)ed.
    pub fn new(template: &ElementEnergy<'_>) -> Self {
        let fibres = template
            .fibers
            .iter()
            .map(|f| FibreLanes {
                offset: [0.0; L],
                gradient: [[0.0; L]; 3],
                drive: [0.0; L],
                curve: f.curve,
                sees_nu2: f.gradient.y != 0.0,
                sees_kappa: f.gradient.z != 0.0,
            })
            .collect();
        Self { ea: [1.0; L], ga: [1.0; L], ei: [1.0; L], fibres }
    }

    /// Whether element `el` with activations `u` fits these lanes: the same number of
    /// muscles, each with the same curve (one curve per muscle is shared by the lanes) and
    /// no strain component the template's fibre does not see.
    pub fn fits(&self, el: &ElementEnergy<'_>, u: &[f64]) -> bool {
        el.fibers.len() == self.fibres.len()
            && u.len() == self.fibres.len()
            && el.fibers.iter().zip(&self.fibres).all(|(f, lane)| {
                f.curve == lane.curve
                    && (lane.sees_nu2 || f.gradient.y == 0.0)
                    && (lane.sees_kappa || f.gradient.z == 0.0)
            })
    }

    /// Puts element `el` with activations `u` into lane `lane`. The element must
    /// [`fit`](Self::fits).
    pub fn load(&mut self, lane: usize, el: &ElementEnergy<'_>, u: &[f64]) {
        debug_assert!(self.fits(el, u), "element does not fit the lanes");
        self.ea[lane] = el.elastic.ea;
        self.ga[lane] = el.elastic.ga;
        self.ei[lane] = el.elastic.ei;
        for ((f, fibre), &a) in self.fibres.iter_mut().zip(el.fibers).zip(u) {
            f.offset[lane] = fibre.offset;
            f.gradient[0][lane] = fibre.gradient.x;
            f.gradient[1][lane] = fibre.gradient.y;
            f.gradient[2][lane] = fibre.gradient.z;
            f.drive[lane] = a * fibre.capacity;
        }
    }

    /// The axial stiffnesses `EA` of the lanes, N.
    pub fn ea(&self) -> &[f64; L] {
        &self.ea
    }

    /// The shear stiffnesses `GA` of the lanes, N.
    pub fn ga(&self) -> &[f64; L] {
        &self.ga
    }

    /// The bending stiffnesses `EI` of the lanes, N·m².
    pub fn ei(&self) -> &[f64; L] {
        &self.ei
    }

    /// `ν^m` of fibre `f` at the strains `w`, less the terms of the strain components it
    /// does not see (`NU2`, `KAPPA` false).
    #[inline(always)]
    fn stretch<const NU2: bool, const KAPPA: bool>(
        f: &FibreLanes<L>,
        w: &StrainLanes<L>,
    ) -> [f64; L] {
        let [gx, gy, gz] = &f.gradient;
        let [nu1, nu2, kappa] = w;
        let mut z = [0.0; L];
        for l in 0..L {
            z[l] = f.offset[l] + gx[l] * nu1[l];
            if NU2 {
                z[l] += gy[l] * nu2[l];
            }
            if KAPPA {
                z[l] += gz[l] * kappa[l];
            }
        }
        z
    }

    /// `u^m W^m` of fibre `f` added to `e`.
    #[inline(always)]
    fn add_energy<const NU2: bool, const KAPPA: bool>(
        f: &FibreLanes<L>,
        w: &StrainLanes<L>,
        e: &mut [f64; L],
    ) {
        let integral = f.curve.integral_lanes(&Self::stretch::<NU2, KAPPA>(f, w));
        for l in 0..L {
            e[l] += f.drive[l] * integral[l];
        }
    }

    /// The terms of fibre `f` added to `P` and `Q`.
    #[inline(always)]
    fn add_stress<const NU2: bool, const KAPPA: bool>(
        f: &FibreLanes<L>,
        w: &StrainLanes<L>,
        p: &mut StressLanes<L>,
        q: &mut StiffnessLanes<L>,
    ) {
        let [gx, gy, gz] = &f.gradient;
        let (force, slope) = f.curve.force_and_slope_lanes(&Self::stretch::<NU2, KAPPA>(f, w));
        for l in 0..L {
            let t = f.drive[l] * force[l];
            p[0][l] += gx[l] * t;
            if NU2 {
                p[1][l] += gy[l] * t;
            }
            if KAPPA {
                p[2][l] += gz[l] * t;
            }
            let s = f.drive[l] * slope[l];
            q[0][l] += gx[l] * gx[l] * s;
            if NU2 {
                q[1][l] += gx[l] * gy[l] * s;
            }
            if KAPPA {
                q[2][l] += gx[l] * gz[l] * s;
            }
            if NU2 {
                q[3][l] += gy[l] * gy[l] * s;
            }
            if NU2 && KAPPA {
                q[4][l] += gy[l] * gz[l] * s;
            }
            if KAPPA {
                q[5][l] += gz[l] * gz[l] * s;
            }
        }
    }

    /// [`ElementEnergy::secant_system`] of every lane: `Q̃` (upper triangle) and `P` at
    /// the rest strain.
    #[inline]
    pub fn secant_system(&self, shortening: f64) -> (StiffnessLanes<L>, StressLanes<L>) {
        let mut p = [[0.0; L]; 3];
        let mut q = [[0.0; L]; 6];
        (q[0], q[3], q[5]) = (self.ea, self.ga, self.ei);
        for f in &self.fibres {
            let [gx, gy, gz] = &f.gradient;
            let mut rest = [0.0; L];
            let mut shortened = [0.0; L];
            for l in 0..L {
                rest[l] = f.offset[l] + gx[l];
                shortened[l] = rest[l] - shortening;
            }
            let (force, _) = f.curve.force_and_slope_lanes(&rest);
            let (_, slope) = f.curve.force_and_slope_lanes(&shortened);
            for l in 0..L {
                let t = f.drive[l] * force[l];
                p[0][l] += gx[l] * t;
                p[1][l] += gy[l] * t;
                p[2][l] += gz[l] * t;
                let s = f.drive[l] * slope[l].max(0.0);
                q[0][l] += gx[l] * gx[l] * s;
                q[1][l] += gx[l] * gy[l] * s;
                q[2][l] += gx[l] * gz[l] * s;
                q[3][l] += gy[l] * gy[l] * s;
                q[4][l] += gy[l] * gz[l] * s;
                q[5][l] += gz[l] * gz[l] * s;
            }
        }
        (q, p)
    }

    /// [`ElementEnergy::energy`] of every lane at the strains `w`, J/m.
    #[inline]
    pub fn energy(&self, w: &StrainLanes<L>) -> [f64; L] {
        let [nu1, nu2, kappa] = w;
        let mut e = [0.0; L];
        for l in 0..L {
            let s = nu1[l] - 1.0;
            e[l] = 0.5
                * (self.ea[l] * s * s
                    + self.ga[l] * nu2[l] * nu2[l]
                    + self.ei[l] * kappa[l] * kappa[l]);
        }
        for f in &self.fibres {
            match (f.sees_nu2, f.sees_kappa) {
                (false, false) => Self::add_energy::<false, false>(f, w, &mut e),
                (false, true) => Self::add_energy::<false, true>(f, w, &mut e),
                (true, false) => Self::add_energy::<true, false>(f, w, &mut e),
                (true, true) => Self::add_energy::<true, true>(f, w, &mut e),
            }
        }
        e
    }

    /// [`ElementEnergy::stress_and_stiffness`] of every lane at the strains `w`: `P` and
    /// the upper triangle of `Q`.
    #[inline]
    pub fn stress_and_stiffness(&self, w: &StrainLanes<L>) -> (StressLanes<L>, StiffnessLanes<L>) {
        let [nu1, nu2, kappa] = w;
        let mut p = [[0.0; L]; 3];
        let mut q = [[0.0; L]; 6];
        for l in 0..L {
            p[0][l] = self.ea[l] * (nu1[l] - 1.0);
            p[1][l] = self.ga[l] * nu2[l];
            p[2][l] = self.ei[l] * kappa[l];
            q[0][l] = self.ea[l];
            q[3][l] = self.ga[l];
            q[5][l] = self.ei[l];
        }
        for f in &self.fibres {
            match (f.sees_nu2, f.sees_kappa) {
                (false, false) => Self::add_stress::<false, false>(f, w, &mut p, &mut q),
                (false, true) => Self::add_stress::<false, true>(f, w, &mut p, &mut q),
                (true, false) => Self::add_stress::<true, false>(f, w, &mut p, &mut q),
                (true, true) => Self::add_stress::<true, true>(f, w, &mut p, &mut q),
            }
        }
        (p, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::MuscleParameters;
    use crate::stored_energy::StoredEnergy;
    use proptest::prelude::*;
    use rod_kinematics::{Arm, Strain};

    fn activation() -> impl Strategy<Value = f64> {
        prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Every lane's `W`, `P`, `Q` and secant system are the scalar law's, bit for bit, whichever
        /// elements, activations and strains the lanes hold (stretches on both sides of
        /// the force–length curve's kinks included).
        #[test]
        fn lanes_equal_the_scalar_law_bit_for_bit(
            elements in prop::array::uniform8(0usize..100),
            u in prop::collection::vec(activation(), 24),
            strains in prop::array::uniform8((0.4..1.8f64, -0.2..0.2f64, -1.5..1.5f64)),
        ) {
            let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
            let mut lanes = ElementLanes::<8>::new(&energy.element(0));
            let mut w = [[0.0; 8]; 3];
            let mut scalar = Vec::new();
            for (l, &j) in elements.iter().enumerate() {
                let el = energy.element(j);
                let a = &u[3 * l..3 * l + 3];
                prop_assert!(lanes.fits(&el, a));
                lanes.load(l, &el, a);
                let (nu1, nu2, k) = strains[l];
                let s = Strain::new(nu1, nu2, k / el.section.radius);
                (w[0][l], w[1][l], w[2][l]) = (s.nu1, s.nu2, s.kappa);
                scalar.push((el.energy(&s, a), el.stress_and_stiffness(&s, a)));
            }
            let e = lanes.energy(&w);
            let (p, q) = lanes.stress_and_stiffness(&w);
            let (q_secant, p_rest) = lanes.secant_system(0.1);
            for (l, &j) in elements.iter().enumerate() {
                let (qs, ps) = energy.element(j).secant_system(&u[3 * l..3 * l + 3], 0.1);
                for k in 0..3 {
                    prop_assert_eq!(p_rest[k][l].to_bits(), ps[k].to_bits(), "P(rest)[{}], lane {}", k, l);
                }
                for k in 0..6 {
                    prop_assert_eq!(q_secant[k][l].to_bits(), qs[k].to_bits(), "Q~[{}], lane {}", k, l);
                }
            }
            for (l, (es, (ps, qs))) in scalar.iter().enumerate() {
                prop_assert_eq!(e[l].to_bits(), es.to_bits(), "energy, lane {}", l);
                for k in 0..3 {
                    prop_assert_eq!(p[k][l].to_bits(), ps[k].to_bits(), "P[{}], lane {}", k, l);
                }
                let upper = [qs[(0, 0)], qs[(0, 1)], qs[(0, 2)], qs[(1, 1)], qs[(1, 2)], qs[(2, 2)]];
                for k in 0..6 {
                    prop_assert_eq!(q[k][l].to_bits(), upper[k].to_bits(), "Q[{}], lane {}", k, l);
                }
            }
        }
    }

    #[test]
    fn elements_with_other_curves_or_muscle_counts_do_not_fit() {
        let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
        let lanes = ElementLanes::<4>::new(&energy.element(0));
        let el = energy.element(3);
        assert!(lanes.fits(&el, &[0.1, 0.2, 0.3]));
        assert!(!lanes.fits(&el, &[0.1, 0.2]));
        let mut fibers = el.fibers.to_vec();
        fibers[1].curve = ForceLength::polynomial(&[1.0, 0.5], 0.5, 1.5).unwrap();
        let other = ElementEnergy { fibers: &fibers, ..el };
        assert!(!lanes.fits(&other, &[0.1, 0.2, 0.3]));
    }
}
