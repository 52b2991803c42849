//! `P = ∂W/∂w` of every element at once, in structure-of-arrays form, for hot loops
//! (the dynamics evaluates it every time step).
//!
//! The arithmetic is that of [`ElementEnergy::stress`](crate::ElementEnergy::stress),
//! term by term and in the same order, so the two agree bit for bit; only the memory
//! layout differs: one column per quantity, and one pass over the elements per fibre,
//! which the compiler can vectorise.

use crate::activation::Activations;
use crate::force_length::ForceLength;
use crate::stored_energy::StoredEnergy;

/// Element strains as columns: `nu1[j]`, `nu2[j]` (dimensionless), `kappa[j]` (1/m).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StrainColumns {
    /// Stretch `ν1` of each element.
    pub nu1: Vec<f64>,
    /// Shear `ν2` of each element.
    pub nu2: Vec<f64>,
    /// Curvature `κ` of each element, 1/m.
    pub kappa: Vec<f64>,
}

impl StrainColumns {
    /// `elements` elements at the rest strain `(1, 0, 0)`.
    pub fn rest(elements: usize) -> Self {
        Self { nu1: vec![1.0; elements], nu2: vec![0.0; elements], kappa: vec![0.0; elements] }
    }

    fn len_if_consistent(&self) -> Option<usize> {
        let n = self.nu1.len();
        (self.nu2.len() == n && self.kappa.len() == n).then_some(n)
    }
}

/// Internal forces and couples as columns: `n1[j]`, `n2[j]` (N), `m[j]` (N·m).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StressColumns {
    /// Force along `a`, N.
    pub n1: Vec<f64>,
    /// Force along `b`, N.
    pub n2: Vec<f64>,
    /// Couple, N·m.
    pub m: Vec<f64>,
}

impl StressColumns {
    /// `elements` elements, all zero.
    pub fn zeros(elements: usize) -> Self {
        Self { n1: vec![0.0; elements], n2: vec![0.0; elements], m: vec![0.0; elements] }
    }

    fn len_if_consistent(&self) -> Option<usize> {
        let n = self.n1.len();
        (self.n2.len() == n && self.m.len() == n).then_some(n)
    }
}

/// Why a [`StressBatch`] could not be built or evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// A muscle's force–length curve changes along the arm; the batch holds one curve
    /// per muscle.
    #[error(
        "muscle {muscle} has a different force–length curve in element {element} than in element 0"
    )]
    CurveVaries {
        /// Muscle index.
        muscle: usize,
        /// First element whose curve differs.
        element: usize,
    },
    /// Columns or activations whose length does not match the arm.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// Which input.
        what: &'static str,
        /// Length the arm needs.
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// One muscle's fibre in every element, as columns.
#[derive(Clone, Debug, PartialEq)]
struct FiberColumn {
    curve: ForceLength,
    offset: Vec<f64>,
    g_nu1: Vec<f64>,
    g_nu2: Vec<f64>,
    g_kappa: Vec<f64>,
    capacity: Vec<f64>,
    /// `u · capacity`, N: the activation-scaled capacity, set by
    /// [`StressBatch::set_activations`].
    drive: Vec<f64>,
    /// Whether `∂ν^m/∂ν2` is non-zero in some element.
    sees_nu2: bool,
    /// Whether `∂ν^m/∂κ` is non-zero in some element.
    sees_kappa: bool,
    /// Whether `drive` is non-zero in some element (a fibre without drive adds `±0`).
    driven: bool,
}

/// The stored energy's stiffnesses and fibres as columns, with the current activations
/// folded in: evaluates `P` of all elements in one call ([`StressBatch::stress_into`]).
#[derive(Clone, Debug, PartialEq)]
pub struct StressBatch {
    ea: Vec<f64>,
    ga: Vec<f64>,
    ei: Vec<f64>,
    fibers: Vec<FiberColumn>,
}

impl StressBatch {
    /// The columns of `energy`, with every activation zero.
    pub fn new(energy: &StoredEnergy) -> Result<Self, BatchError> {
        let n = energy.elements();
        let muscles = energy.muscle_count();
        let mut fibers = Vec::with_capacity(muscles);
        for m in 0..muscles {
            let curve = energy.element(0).fibers[m].curve;
            let mut col = FiberColumn {
                curve,
                offset: Vec::with_capacity(n),
                g_nu1: Vec::with_capacity(n),
                g_nu2: Vec::with_capacity(n),
                g_kappa: Vec::with_capacity(n),
                capacity: Vec::with_capacity(n),
                drive: vec![0.0; n],
                sees_nu2: false,
                sees_kappa: false,
                driven: false,
            };
            for j in 0..n {
                let f = &energy.element(j).fibers[m];
                if f.curve != curve {
                    return Err(BatchError::CurveVaries { muscle: m, element: j });
                }
                col.offset.push(f.offset);
                col.g_nu1.push(f.gradient.x);
                col.g_nu2.push(f.gradient.y);
                col.g_kappa.push(f.gradient.z);
                col.capacity.push(f.capacity);
            }
            col.sees_nu2 = col.g_nu2.iter().any(|&g| g != 0.0);
            col.sees_kappa = col.g_kappa.iter().any(|&g| g != 0.0);
            fibers.push(col);
        }
        let el = |j: usize| energy.element(j).elastic;
        Ok(Self {
            ea: (0..n).map(|j| el(j).ea).collect(),
            ga: (0..n).map(|j| el(j).ga).collect(),
            ei: (0..n).map(|j| el(j).ei).collect(),
            fibers,
        })
    }

    /// Number of elements N.
    pub fn elements(&self) -> usize {
        self.ea.len()
    }

    /// Number of muscles M.
    pub fn muscle_count(&self) -> usize {
        self.fibers.len()
    }

    /// Sets the activations from `activations` (M muscles × N elements).
    pub fn set_activations(&mut self, activations: &Activations) -> Result<(), BatchError> {
        if activations.muscles() != self.muscle_count() {
            return Err(BatchError::Length {
                what: "activation muscles",
                expected: self.muscle_count(),
                got: activations.muscles(),
            });
        }
        self.set_activation_values(activations.as_slice())
    }

    /// Sets the activations from element-major values `u[j * M + m]` (each in `[0, 1]`
    /// for a physical arm; not checked here, the hot loop of ramps calls this).
    pub fn set_activation_values(&mut self, values: &[f64]) -> Result<(), BatchError> {
        let muscles = self.muscle_count();
        let expected = muscles * self.elements();
        if values.len() != expected {
            return Err(BatchError::Length { what: "activations", expected, got: values.len() });
        }
        for (m, col) in self.fibers.iter_mut().enumerate() {
            for ((d, &cap), u) in
                col.drive.iter_mut().zip(&col.capacity).zip(values.iter().skip(m).step_by(muscles))
            {
                *d = u * cap;
            }
            col.driven = col.drive.iter().any(|&d| d != 0.0);
        }
        Ok(())
    }

    /// `P(w_j; u_j)` for every element into `out`: equal, bit for bit, to
    /// [`ElementEnergy::stress`](crate::ElementEnergy::stress) of each element.
    pub fn stress_into(
        &self,
        strains: &StrainColumns,
        out: &mut StressColumns,
    ) -> Result<(), BatchError> {
        let n = self.elements();
        let check = |what, got: Option<usize>| match got {
            Some(len) if len == n => Ok(()),
            other => Err(BatchError::Length { what, expected: n, got: other.unwrap_or(0) }),
        };
        check("strain columns", strains.len_if_consistent())?;
        check("stress columns", out.len_if_consistent())?;
        let (nu1, nu2, kappa) = (&strains.nu1[..n], &strains.nu2[..n], &strains.kappa[..n]);
        let (n1, n2, m) = (&mut out.n1[..n], &mut out.n2[..n], &mut out.m[..n]);
        let mut driven = self.fibers.iter().filter(|f| f.driven).peekable();
        if driven.peek().is_none() {
            for j in 0..n {
                n1[j] = self.ea[j] * (nu1[j] - 1.0);
                n2[j] = self.ga[j] * nu2[j];
                m[j] = self.ei[j] * kappa[j];
            }
        }
        for (k, f) in driven.enumerate() {
            // Specialised on the curve's degree, on which strains the fibre sees (a
            // gradient component zero in every element contributes exactly nothing) and
            // on whether the pass starts from the elastic part (the first one) or adds
            // to the stresses.
            macro_rules! pass {
                ($d:expr, $first:expr) => {
                    match (f.sees_nu2, f.sees_kappa) {
                        (false, false) => fiber_pass::<$d, false, false, $first>(
                            self, f, nu1, nu2, kappa, n1, n2, m,
                        ),
                        (false, true) => fiber_pass::<$d, false, true, $first>(
                            self, f, nu1, nu2, kappa, n1, n2, m,
                        ),
                        (true, false) => fiber_pass::<$d, true, false, $first>(
                            self, f, nu1, nu2, kappa, n1, n2, m,
                        ),
                        (true, true) => fiber_pass::<$d, true, true, $first>(
                            self, f, nu1, nu2, kappa, n1, n2, m,
                        ),
                    }
                };
            }
            const MAX: usize = crate::force_length::MAX_DEGREE;
            match (f.curve.degree() == 3, k == 0) {
                (true, true) => pass!(3, true),
                (true, false) => pass!(3, false),
                (false, true) => pass!(MAX, true),
                (false, false) => pass!(MAX, false),
            }
        }
        Ok(())
    }
}

/// One fibre's contribution `g · u cap f_l(z)` added to every element's stress (`FIRST`:
/// to its elastic part, computed here), for a curve of degree `D`; the same operations,
/// in the same order, as [`ElementEnergy::stress`](crate::ElementEnergy::stress), less
/// the terms of gradient components that are zero everywhere (`NU2`, `KAPPA` false):
/// those add `±0`, which changes no value.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fiber_pass<const D: usize, const NU2: bool, const KAPPA: bool, const FIRST: bool>(
    batch: &StressBatch,
    f: &FiberColumn,
    nu1: &[f64],
    nu2: &[f64],
    kappa: &[f64],
    n1: &mut [f64],
    n2: &mut [f64],
    m: &mut [f64],
) {
    let n = n1.len();
    let (nu1, nu2, kappa, n2, m) = (&nu1[..n], &nu2[..n], &kappa[..n], &mut n2[..n], &mut m[..n]);
    let (ea, ga, ei) = (&batch.ea[..n], &batch.ga[..n], &batch.ei[..n]);
    let (off, gx, gy, gz, drive) =
        (&f.offset[..n], &f.g_nu1[..n], &f.g_nu2[..n], &f.g_kappa[..n], &f.drive[..n]);
    for j in 0..n {
        let mut z = off[j] + gx[j] * nu1[j];
        if NU2 {
            z += gy[j] * nu2[j];
        }
        if KAPPA {
            z += gz[j] * kappa[j];
        }
        let t = drive[j] * f.curve.force_of_degree::<D>(z);
        let (p1, p2, p3) = if FIRST {
            (ea[j] * (nu1[j] - 1.0), ga[j] * nu2[j], ei[j] * kappa[j])
        } else {
            (n1[j], n2[j], m[j])
        };
        n1[j] = p1 + gx[j] * t;
        if NU2 {
            n2[j] = p2 + gy[j] * t;
        } else if FIRST {
            n2[j] = p2;
        }
        if KAPPA {
            m[j] = p3 + gz[j] * t;
        } else if FIRST {
            m[j] = p3;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::MuscleParameters;
    use proptest::prelude::*;
    use rod_kinematics::{Arm, Strain};

    fn columns(ws: &[Strain]) -> StrainColumns {
        StrainColumns {
            nu1: ws.iter().map(|w| w.nu1).collect(),
            nu2: ws.iter().map(|w| w.nu2).collect(),
            kappa: ws.iter().map(|w| w.kappa).collect(),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn batch_stress_equals_element_stress_bit_for_bit(
            n in 2usize..40,
            seed in prop::collection::vec((0.4..1.8f64, -0.1..0.1f64, -1.5..1.5f64, 0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64), 40),
            // A muscle at rest along the whole arm (3: none), which the batch skips.
            resting in 0usize..4,
        ) {
            let arm = Arm { elements: n, ..Arm::default() };
            let energy = StoredEnergy::octopus(arm.clone(), &MuscleParameters::default()).unwrap();
            let ws: Vec<Strain> = (0..n)
                .map(|j| Strain::new(seed[j].0, seed[j].1, seed[j].2 / arm.section(j).radius))
                .collect();
            let mut u: Vec<f64> = (0..n).flat_map(|j| [seed[j].3, seed[j].4, seed[j].5]).collect();
            if resting < 3 {
                u.iter_mut().skip(resting).step_by(3).for_each(|a| *a = 0.0);
            }
            let act = Activations::from_element_major(3, u).unwrap();
            let mut batch = StressBatch::new(&energy).unwrap();
            batch.set_activations(&act).unwrap();
            let mut out = StressColumns::zeros(n);
            batch.stress_into(&columns(&ws), &mut out).unwrap();
            for (j, w) in ws.iter().enumerate() {
                let p = energy.element(j).stress(w, act.element(j));
                prop_assert_eq!([out.n1[j], out.n2[j], out.m[j]], [p.x, p.y, p.z], "element {}", j);
            }
        }
    }

    #[test]
    fn wrong_lengths_are_refused_not_truncated() {
        let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
        let mut batch = StressBatch::new(&energy).unwrap();
        let mut out = StressColumns::zeros(100);
        let err = batch.stress_into(&StrainColumns::rest(99), &mut out).unwrap_err();
        assert_eq!(err, BatchError::Length { what: "strain columns", expected: 100, got: 99 });
        let mut short = StrainColumns::rest(100);
        short.kappa.pop();
        assert!(batch.stress_into(&short, &mut out).is_err());
        assert!(batch.set_activation_values(&[0.5; 299]).is_err());
        assert!(batch.set_activations(&Activations::zeros(2, 150)).is_err());
    }

    #[test]
    fn rest_strain_without_activation_carries_no_stress() {
        let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default()).unwrap();
        let batch = StressBatch::new(&energy).unwrap();
        let mut out = StressColumns::zeros(100);
        batch.stress_into(&StrainColumns::rest(100), &mut out).unwrap();
        assert!(out.n1.iter().chain(&out.n2).chain(&out.m).all(|&v| v == 0.0));
    }
}
