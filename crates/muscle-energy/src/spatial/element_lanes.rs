//! The stored energy of `L` spatial elements side by side, one element per lane: `P` and
//! the upper triangle of `Q` of [`SpatialElement::stress_and_upper_stiffness`] with
//! every quantity an `[f64; L]`, so that the loops over lanes vectorise. A solver that
//! treats many independent elements at once (the 3D statics' lockstep Newton solve)
//! loads elements into lanes and evaluates them together.
//!
//! Lanes hold elements of one fibre layout: the same exact-law off-centre fibres, each
//! slot with one force–length curve, and at most one exact-law transverse fibre (the
//! `coomm` preset's arm; [`SpatialLanes::new`] says whether an energy has one).

use super::fibre::{Fibre, FibreGeometry};
use super::groups::{FibreLaw, TransverseLaw};
use super::simd::{self, F64x8};
use super::stored_energy::{SpatialElement, SpatialEnergy};
use crate::force_length::{ForceLength, MAX_DEGREE};

/// `L` strains `[ν1, ν2, ν3, κ1, κ2, κ3]`, each an `[f64; L]` (κ in 1/m).
pub type SpatialStrainLanes<const L: usize> = [[f64; L]; 6];

/// `P = (n, m)` of `L` elements, each component an `[f64; L]` (N, N·m).
pub type SpatialStressLanes<const L: usize> = [[f64; L]; 6];

/// The upper triangle of `L` elements' `Q`, row by row (`(0,0), (0,1), …, (0,5), (1,1),
/// …, (5,5)`), each entry an `[f64; L]`.
pub type SpatialStiffnessLanes<const L: usize> = [[f64; L]; 21];

/// Index of `(i, k)`, `i ≤ k`, in [`SpatialStiffnessLanes`].
#[inline(always)]
pub const fn upper_index(i: usize, k: usize) -> usize {
    i * 6 - i * (i + 1) / 2 + k
}

/// One off-centre fibre slot in `L` elements.
#[derive(Clone, Debug)]
struct OffsetLanes<const L: usize> {
    x: [[f64; L]; 3],
    dx: [[f64; L]; 3],
    inverse_rest: [f64; L],
    /// `u c`, N.
    drive: [f64; L],
    curve: ForceLength,
    polynomial: Polynomial,
}

/// A force–length curve's polynomial, zero-padded to [`MAX_DEGREE`], and its active range.
#[derive(Clone, Copy, Debug)]
struct Polynomial {
    coefficients: [f64; MAX_DEGREE + 1],
    lower: f64,
    upper: f64,
}

impl Polynomial {
    fn of(curve: &ForceLength) -> Self {
        let mut coefficients = [0.0; MAX_DEGREE + 1];
        coefficients[..=curve.degree()].copy_from_slice(curve.coefficients());
        let [lower, upper] = curve.kinks();
        Self { coefficients, lower, upper }
    }

    /// `f_l(z)` lane-wise (zero outside the active range), by Horner from degree `D`
    /// (at least the curve's).
    #[inline(always)]
    fn force_x8<const D: usize>(&self, z: F64x8) -> F64x8 {
        let c = &self.coefficients;
        let mut f = F64x8::splat(c[D]);
        for k in (0..D).rev() {
            f = f.mul_add(z, F64x8::splat(c[k]));
        }
        let inside = z.simd_ge(F64x8::splat(self.lower)) & z.simd_le(F64x8::splat(self.upper));
        f & inside
    }
}

/// `L` elements' stored energies with their activations, lane-major.
#[derive(Clone, Debug)]
pub struct SpatialLanes<const L: usize> {
    elastic: [[f64; L]; 6],
    offsets: Vec<OffsetLanes<L>>,
    /// The transverse fibre's `u c` (N) and curve.
    transverse: Option<([f64; L], ForceLength)>,
    /// Per lane: whether a fibre of its element lies off the section plane (`x₃ ≠ 0` or
    /// `∂s x₃ ≠ 0`); the fibres of the presets all lie in it.
    off_plane: [bool; L],
}

fn offset_fibres<'a>(el: &'a SpatialElement<'_>) -> impl Iterator<Item = &'a Fibre> {
    el.fibres.iter().filter(|f| matches!(f.geometry, FibreGeometry::Offset { .. }))
}

fn transverse_fibre<'a>(el: &'a SpatialElement<'_>) -> Option<&'a Fibre> {
    el.fibres.iter().find(|f| matches!(f.geometry, FibreGeometry::Transverse(_)))
}

impl<const L: usize> SpatialLanes<L> {
    /// Lanes for the elements of `energy`, each lane an unloaded element (unit stiffness,
    /// no drive) until [`load`](Self::load)ed; `None` unless every element has the fibre
    /// layout of the first ([`SpatialEnergy::uniform_layout`]) and that layout is all of
    /// the exact laws with at most one transverse fibre.
    pub fn new(energy: &SpatialEnergy) -> Option<Self> {
        let template = energy.element(0);
        let exact = template.fibres.iter().all(|f| {
            matches!(
                f.geometry,
                FibreGeometry::Offset { law: FibreLaw::Exact, .. }
                    | FibreGeometry::Transverse(TransverseLaw::Exact)
            )
        });
        let transverse_count = template
            .fibres
            .iter()
            .filter(|f| matches!(f.geometry, FibreGeometry::Transverse(_)))
            .count();
        if !energy.uniform_layout() || !exact || transverse_count > 1 {
            return None;
        }
        let offsets = offset_fibres(&template)
            .map(|f| OffsetLanes {
                x: [[0.0; L]; 3],
                dx: [[0.0; L]; 3],
                inverse_rest: [1.0; L],
                drive: [0.0; L],
                curve: f.curve.force_length,
                polynomial: Polynomial::of(&f.curve.force_length),
            })
            .collect();
        let transverse = transverse_fibre(&template).map(|f| ([0.0; L], f.curve.force_length));
        Some(Self { elastic: [[1.0; L]; 6], offsets, transverse, off_plane: [false; L] })
    }

    /// Puts element `el` (one of the energy's) with activations `u` (one per group) into
    /// lane `lane`.
    pub fn load(&mut self, lane: usize, el: &SpatialElement<'_>, u: &[f64]) {
        let d = el.elastic.diagonal();
        for k in 0..6 {
            self.elastic[k][lane] = d[k];
        }
        self.off_plane[lane] = false;
        for (slot, f) in self.offsets.iter_mut().zip(offset_fibres(el)) {
            let FibreGeometry::Offset { x, dx, rest, .. } = f.geometry else {
                unreachable!("offset_fibres yields offset fibres")
            };
            self.off_plane[lane] |= x[2] != 0.0 || dx[2] != 0.0;
            for k in 0..3 {
                slot.x[k][lane] = x[k];
                slot.dx[k][lane] = dx[k];
            }
            slot.inverse_rest[lane] = 1.0 / rest;
            slot.drive[lane] = u[f.group] * f.capacity;
        }
        if let (Some((drive, _)), Some(f)) = (&mut self.transverse, transverse_fibre(el)) {
            drive[lane] = u[f.group] * f.capacity;
        }
    }

    /// `P` and the upper triangle of `Q` of every lane at its strain `w`.
    #[inline]
    pub fn stress_and_upper_stiffness(
        &self,
        w: &SpatialStrainLanes<L>,
    ) -> (SpatialStressLanes<L>, SpatialStiffnessLanes<L>) {
        let mut p = [[0.0; L]; 6];
        let mut q = [[0.0; L]; 21];
        let e = &self.elastic;
        for l in 0..L {
            p[0][l] = w[0][l] * e[0][l];
            p[1][l] = w[1][l] * e[1][l];
            p[2][l] = (w[2][l] - 1.0) * e[2][l];
            for k in 3..6 {
                p[k][l] = w[k][l] * e[k][l];
            }
            for k in 0..6 {
                q[upper_index(k, k)][l] = e[k][l];
            }
        }
        if let Some((drive, curve)) = &self.transverse {
            transverse(w, drive, curve, &mut p, &mut q);
        }
        let mut moments = [[0.0; L]; 10];
        for slot in &self.offsets {
            offset(w, slot, &mut p, &mut q, &mut moments);
        }
        let m = &moments;
        for l in 0..L {
            let trace = m[4][l] + m[5][l] + m[6][l];
            for i in 0..3 {
                q[upper_index(i, i)][l] += m[0][l];
                q[upper_index(i + 3, i + 3)][l] += trace - m[4 + i][l];
            }
            q[upper_index(3, 4)][l] -= m[7][l];
            q[upper_index(3, 5)][l] -= m[8][l];
            q[upper_index(4, 5)][l] -= m[9][l];
            q[upper_index(0, 4)][l] += m[3][l];
            q[upper_index(0, 5)][l] -= m[2][l];
            q[upper_index(1, 3)][l] -= m[3][l];
            q[upper_index(1, 5)][l] += m[1][l];
            q[upper_index(2, 3)][l] += m[2][l];
            q[upper_index(2, 4)][l] -= m[1][l];
        }
        (p, q)
    }
    /// `P` alone of every lane at its strain `w` (the loads of the dynamics need no `Q`).
    #[inline]
    pub fn stress(&self, w: &SpatialStrainLanes<L>) -> SpatialStressLanes<L> {
        let mut p = [[0.0; L]; 6];
        let e = &self.elastic;
        for l in 0..L {
            p[0][l] = w[0][l] * e[0][l];
            p[1][l] = w[1][l] * e[1][l];
            p[2][l] = (w[2][l] - 1.0) * e[2][l];
            for k in 3..6 {
                p[k][l] = w[k][l] * e[k][l];
            }
        }
        if let Some((drive, curve)) = &self.transverse {
            let mut z = [0.0; L];
            let mut inv_r = [0.0; L];
            for l in 0..L {
                let r = (w[0][l] * w[0][l] + w[1][l] * w[1][l] + w[2][l] * w[2][l]).sqrt();
                inv_r[l] = 1.0 / r;
                z[l] = 1.0 / r.sqrt();
            }
            let (force, _) = curve.force_and_slope_lanes(&z);
            for l in 0..L {
                let tension = drive[l] * force[l] * inv_r[l];
                for i in 0..3 {
                    p[i][l] -= tension * w[i][l];
                }
            }
        }
        for slot in &self.offsets {
            let (x, dx) = (&slot.x, &slot.dx);
            let mut g = [[0.0; L]; 3];
            let mut z = [0.0; L];
            let mut inv_r = [0.0; L];
            for l in 0..L {
                g[0][l] = w[0][l] + (w[4][l] * x[2][l] - w[5][l] * x[1][l]) + dx[0][l];
                g[1][l] = w[1][l] + (w[5][l] * x[0][l] - w[3][l] * x[2][l]) + dx[1][l];
                g[2][l] = w[2][l] + (w[3][l] * x[1][l] - w[4][l] * x[0][l]) + dx[2][l];
                let r = (g[0][l] * g[0][l] + g[1][l] * g[1][l] + g[2][l] * g[2][l]).sqrt();
                inv_r[l] = 1.0 / r;
                z[l] = r * slot.inverse_rest[l];
            }
            let (force, _) = slot.curve.force_and_slope_lanes(&z);
            let mut n = [[0.0; L]; 3];
            for k in 0..3 {
                for l in 0..L {
                    n[k][l] = g[k][l] * (slot.drive[l] * force[l] * inv_r[l]);
                    p[k][l] += n[k][l];
                }
            }
            for l in 0..L {
                p[3][l] += x[1][l] * n[2][l] - x[2][l] * n[1][l];
            }
            for l in 0..L {
                p[4][l] += x[2][l] * n[0][l] - x[0][l] * n[2][l];
            }
            for l in 0..L {
                p[5][l] += x[0][l] * n[1][l] - x[1][l] * n[0][l];
            }
        }
        p
    }
}

impl SpatialLanes<8> {
    /// [`SpatialLanes::stress`] at AVX-512 width: `P` of the eight lanes at their strains
    /// `w`, with the fibres' `1/|g|` from [`simd::recip_sqrt`] instead of a square root
    /// and a division (equal to [`SpatialLanes::stress`] to a few ulp).
    #[inline]
    pub fn stress_x8(&self, w: &[F64x8; 6]) -> [F64x8; 6] {
        let degree = self.offsets.iter().map(|s| s.curve.degree()).max().unwrap_or(0);
        // The polynomials are zero-padded, so any D at least the largest degree is exact.
        let in_plane = !self.off_plane.iter().any(|&b| b);
        match (degree <= 3, in_plane) {
            (true, true) => self.stress_x8_of::<3, true>(w),
            (true, false) => self.stress_x8_of::<3, false>(w),
            (false, true) => self.stress_x8_of::<MAX_DEGREE, true>(w),
            (false, false) => self.stress_x8_of::<MAX_DEGREE, false>(w),
        }
    }

    /// [`SpatialLanes::stress_x8`] for fibre curves of degree at most `D`, and with
    /// `IN_PLANE` for fibres whose `x₃` and `∂s x₃` are zero (the terms in them dropped).
    #[inline(always)]
    fn stress_x8_of<const D: usize, const IN_PLANE: bool>(&self, w: &[F64x8; 6]) -> [F64x8; 6] {
        let e = &self.elastic;
        let one = F64x8::ONE;
        let mut p = [
            w[0] * F64x8::new(e[0]),
            w[1] * F64x8::new(e[1]),
            (w[2] - one) * F64x8::new(e[2]),
            w[3] * F64x8::new(e[3]),
            w[4] * F64x8::new(e[4]),
            w[5] * F64x8::new(e[5]),
        ];
        if let Some((drive, curve)) = &self.transverse {
            let r2 = w[0].mul_add(w[0], w[1].mul_add(w[1], w[2] * w[2]));
            let inv_r = simd::recip_sqrt(r2);
            let z = simd::recip_sqrt(r2 * inv_r);
            let tension =
                F64x8::new(*drive) * Polynomial::of(curve).force_x8::<MAX_DEGREE>(z) * inv_r;
            for i in 0..3 {
                p[i] = tension.mul_neg_add(w[i], p[i]);
            }
        }
        let mut groups = self.offsets.chunks_exact(FIBRE_GROUP);
        for group in &mut groups {
            offset_x8::<D, IN_PLANE, FIBRE_GROUP>(group, w, &mut p);
        }
        for slot in groups.remainder() {
            offset_x8::<D, IN_PLANE, 1>(std::slice::from_ref(slot), w, &mut p);
        }
        p
    }
}

/// Off-centre fibres evaluated side by side in [`SpatialLanes::stress_x8`], so that the
/// long dependent chain of one fibre (strain, norm, reciprocal square root, curve, load)
/// overlaps with the others'.
const FIBRE_GROUP: usize = 3;

/// The loads of the `G` fibre slots `slots` added to `p`, stage by stage across the slots.
#[inline(always)]
fn offset_x8<const D: usize, const IN_PLANE: bool, const G: usize>(
    slots: &[OffsetLanes<8>],
    w: &[F64x8; 6],
    p: &mut [F64x8; 6],
) {
    let x: [[F64x8; 3]; G] = std::array::from_fn(|f| slots[f].x.map(F64x8::new));
    let g: [[F64x8; 3]; G] = std::array::from_fn(|f| {
        let (x, dx) = (&x[f], slots[f].dx.map(F64x8::new));
        if IN_PLANE {
            [
                w[5].mul_neg_add(x[1], w[0] + dx[0]),
                w[5].mul_add(x[0], w[1] + dx[1]),
                w[3].mul_add(x[1], w[4].mul_neg_add(x[0], w[2])),
            ]
        } else {
            [
                w[4].mul_add(x[2], w[5].mul_neg_add(x[1], w[0] + dx[0])),
                w[5].mul_add(x[0], w[3].mul_neg_add(x[2], w[1] + dx[1])),
                w[3].mul_add(x[1], w[4].mul_neg_add(x[0], w[2] + dx[2])),
            ]
        }
    });
    let r2: [F64x8; G] = std::array::from_fn(|f| {
        g[f][0].mul_add(g[f][0], g[f][1].mul_add(g[f][1], g[f][2] * g[f][2]))
    });
    let inv_r: [F64x8; G] = std::array::from_fn(|f| simd::recip_sqrt(r2[f]));
    let scale: [F64x8; G] = std::array::from_fn(|f| {
        let slot = &slots[f];
        let z = r2[f] * F64x8::new(slot.inverse_rest) * inv_r[f];
        slot.polynomial.force_x8::<D>(z) * (F64x8::new(slot.drive) * inv_r[f])
    });
    for f in 0..G {
        let (x, s) = (&x[f], scale[f]);
        let n = [g[f][0] * s, g[f][1] * s, g[f][2] * s];
        for k in 0..3 {
            p[k] += n[k];
        }
        if IN_PLANE {
            p[3] = x[1].mul_add(n[2], p[3]);
            p[4] = x[0].mul_neg_add(n[2], p[4]);
        } else {
            p[3] = x[1].mul_add(n[2], x[2].mul_neg_add(n[1], p[3]));
            p[4] = x[2].mul_add(n[0], x[0].mul_neg_add(n[2], p[4]));
        }
        p[5] = x[0].mul_add(n[1], x[1].mul_neg_add(n[0], p[5]));
    }
}

/// TM: `n = −c f_l(z) t`, `z = |ν|^(−1/2)`, `K = ½ c z³ f_l' t tᵀ − c f_l/|ν| (I − t tᵀ)`.
#[inline(always)]
fn transverse<const L: usize>(
    w: &SpatialStrainLanes<L>,
    drive: &[f64; L],
    curve: &ForceLength,
    p: &mut SpatialStressLanes<L>,
    q: &mut SpatialStiffnessLanes<L>,
) {
    let mut z = [0.0; L];
    let mut inv_r = [0.0; L];
    for l in 0..L {
        let r = (w[0][l] * w[0][l] + w[1][l] * w[1][l] + w[2][l] * w[2][l]).sqrt();
        inv_r[l] = 1.0 / r;
        z[l] = 1.0 / r.sqrt();
    }
    let (force, slope) = curve.force_and_slope_lanes(&z);
    for l in 0..L {
        let c = drive[l];
        let t = [w[0][l] * inv_r[l], w[1][l] * inv_r[l], w[2][l] * inv_r[l]];
        let beta = -c * force[l] * inv_r[l];
        let s = 0.5 * c * z[l] * z[l] * z[l] * slope[l] - beta;
        for i in 0..3 {
            p[i][l] -= c * force[l] * t[i];
            q[upper_index(i, i)][l] += beta;
            for k in i..3 {
                q[upper_index(i, k)][l] += s * t[i] * t[k];
            }
        }
    }
}

/// An off-centre fibre: `g = ν + κ × x + ∂s x`, `n = c f_l(|g|/z°) t`, `m = x × n`; the
/// rank-one part `(α − β) v vᵀ` of `Q` into `q`, its `β` moments into `moments`
/// (`[β, βx, βy, βz, βxx, βyy, βzz, βxy, βxz, βyz]`).
#[inline(always)]
fn offset<const L: usize>(
    w: &SpatialStrainLanes<L>,
    slot: &OffsetLanes<L>,
    p: &mut SpatialStressLanes<L>,
    q: &mut SpatialStiffnessLanes<L>,
    moments: &mut [[f64; L]; 10],
) {
    let (x, dx) = (&slot.x, &slot.dx);
    let mut g = [[0.0; L]; 3];
    let mut z = [0.0; L];
    let mut inv_r = [0.0; L];
    for l in 0..L {
        g[0][l] = w[0][l] + (w[4][l] * x[2][l] - w[5][l] * x[1][l]) + dx[0][l];
        g[1][l] = w[1][l] + (w[5][l] * x[0][l] - w[3][l] * x[2][l]) + dx[1][l];
        g[2][l] = w[2][l] + (w[3][l] * x[1][l] - w[4][l] * x[0][l]) + dx[2][l];
        let r = (g[0][l] * g[0][l] + g[1][l] * g[1][l] + g[2][l] * g[2][l]).sqrt();
        inv_r[l] = 1.0 / r;
        z[l] = r * slot.inverse_rest[l];
    }
    let (force, slope) = slot.curve.force_and_slope_lanes(&z);
    for l in 0..L {
        let c = slot.drive[l];
        let t = [g[0][l] * inv_r[l], g[1][l] * inv_r[l], g[2][l] * inv_r[l]];
        let v = [
            t[0],
            t[1],
            t[2],
            x[1][l] * t[2] - x[2][l] * t[1],
            x[2][l] * t[0] - x[0][l] * t[2],
            x[0][l] * t[1] - x[1][l] * t[0],
        ];
        let tension = c * force[l];
        let beta = tension * inv_r[l];
        let rank = c * slope[l] * slot.inverse_rest[l] - beta;
        let mut e = 0;
        for i in 0..6 {
            p[i][l] += tension * v[i];
            let ri = rank * v[i];
            for k in i..6 {
                q[e][l] += ri * v[k];
                e += 1;
            }
        }
        let m = &mut *moments;
        let xs = [x[0][l], x[1][l], x[2][l]];
        m[0][l] += beta;
        m[1][l] += beta * xs[0];
        m[2][l] += beta * xs[1];
        m[3][l] += beta * xs[2];
        m[4][l] += beta * xs[0] * xs[0];
        m[5][l] += beta * xs[1] * xs[1];
        m[6][l] += beta * xs[2] * xs[2];
        m[7][l] += beta * xs[0] * xs[1];
        m[8][l] += beta * xs[0] * xs[2];
        m[9][l] += beta * xs[1] * xs[2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::Preset;

    /// `stress_x8` equals the lane arrays' `stress`, for fibres in the section plane (the
    /// presets') and, with `x₃` and `∂s x₃` moved off it, for the general fibre.
    #[test]
    fn stress_x8_is_the_lanes_stress_in_and_off_the_section_plane() {
        let energy = SpatialEnergy::preset(Preset::Coomm);
        let mut lanes = SpatialLanes::<8>::new(&energy).unwrap();
        for l in 0..8 {
            let u: Vec<f64> = (0..7).map(|g| 0.1 + 0.1 * ((g + l) % 7) as f64).collect();
            lanes.load(l, &energy.element(10 * l + 3), &u);
        }
        let w: [[f64; 8]; 6] = std::array::from_fn(|k| {
            std::array::from_fn(|l| {
                let t = (k * 8 + l) as f64;
                if k == 2 { 1.0 + 0.05 * (0.7 * t).sin() } else { [0.04, 8.0][k / 3] * t.cos() }
            })
        });
        let compare = |lanes: &SpatialLanes<8>| {
            let exact = lanes.stress(&w);
            let fast = lanes.stress_x8(&w.map(F64x8::new));
            let scale = exact.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = (0..6)
                .flat_map(|k| (0..8).map(move |l| (k, l)))
                .map(|(k, l)| (fast[k].to_array()[l] - exact[k][l]).abs())
                .fold(0.0f64, f64::max);
            worst / scale
        };
        // Observed 1.5e-16 and 2e-16 of the largest entry.
        assert!(compare(&lanes) <= 2e-15);
        for slot in &mut lanes.offsets {
            slot.x[2] = std::array::from_fn(|l| 1e-3 * (l as f64 - 3.5));
            slot.dx[2] = [0.01; 8];
        }
        lanes.off_plane = [true; 8];
        assert!(compare(&lanes) <= 2e-15);
    }
}
