//! The element loop of module `forces`, eight elements side by side: the same strains and
//! loads with every quantity an [`F64x8`] of eight elements, read from and written to the
//! state's and the loads' columns, and the stress of muscle-energy's [`SpatialLanes`].
//!
//! The rotation functions are evaluated from the relative quaternion
//! `p = q_j⁻¹ q_{j+1} = (w, v)` (`w ≥ 0`, `s = |v| = sin(θ/2)`, `w = cos(θ/2)`) without
//! trigonometric calls: `h = exp(φ/2) = (1 + w, v)/√(2(1 + w))`; `θ/2 = 2 atan(t)` with
//! `t = s/(1 + w)`, so `φ = (θ/s) v`, `θ/s = 4 atan(t)/t / (1 + w)`; and the coefficients of
//! `J_r(φ/2)` and `J_r⁻¹(φ)` as power series in `θ²`. Truncated where the next term is below
//! 1e-16 for `θ ≤ 0.4` rad (`ℓ|κ| ≤ 0.4`); a block holding a larger angle is left to the
//! exact scalar code.

use super::forces::{DragLoad, LoadColumns, element_scalar};
use super::state::SpatialState;
use muscle_energy::spatial::simd::{self, F64x8};
use muscle_energy::spatial::{SpatialEnergy, SpatialLanes};

/// Elements per block.
pub(crate) const L: usize = 8;

/// `t² = tan²(θ/4)` up to which the series are used (`θ ≤ 0.4` rad).
const SERIES_LIMIT: f64 = 0.010_067_046_422_494_89;

type V = F64x8;
type V3 = [V; 3];
type V4 = [V; 4];

/// The lanes of every block of `L` elements, loaded with their activations.
#[derive(Clone, Debug)]
pub(crate) struct ElementBlocks {
    blocks: Vec<SpatialLanes<L>>,
    elements: usize,
}

/// All-ones lanes below `count`, zero lanes from it: a mask for `&` and `select`.
#[inline(always)]
pub(crate) fn lanes_below(count: usize) -> V {
    V::new(std::array::from_fn(|l| if l < count { f64::from_bits(u64::MAX) } else { 0.0 }))
}

impl ElementBlocks {
    /// Blocks for `energy`, if its fibres fit lanes.
    pub(crate) fn new(energy: &SpatialEnergy) -> Option<Self> {
        let template = SpatialLanes::<L>::new(energy)?;
        let n = energy.elements();
        Some(Self { blocks: vec![template; n.div_ceil(L)], elements: n })
    }

    /// Loads element-major activations `u` (one per group and element).
    pub(crate) fn load(&mut self, energy: &SpatialEnergy, u: &[f64]) {
        let g = energy.group_count();
        for j in 0..self.elements {
            self.blocks[j / L].load(j % L, &energy.element(j), &u[j * g..(j + 1) * g]);
        }
    }

    /// `F_j`, `G_j`, `H_j` of module `forces` (and the drag) of every element at `state`,
    /// into `out`. A block with a relative rotation beyond the series' range is done by
    /// the exact scalar code.
    pub(crate) fn evaluate(
        &self,
        energy: &SpatialEnergy,
        u: &[f64],
        state: &SpatialState,
        drag: Option<DragLoad<'_>>,
        out: &mut LoadColumns<'_>,
    ) {
        let n = self.elements;
        let length = state.element_length;
        let inv_l = V::splat(1.0 / length);
        let (q, d) = (&state.orientation, &state.displacement);
        for (b, lanes) in self.blocks.iter().enumerate() {
            let first = b * L;
            let count = L.min(n - first);
            let q0: V4 = std::array::from_fn(|k| simd::load(&q[k], first));
            let mut q1: V4 = std::array::from_fn(|k| simd::load(&q[k], first + 1));
            let mut e: V3 = std::array::from_fn(|k| {
                (simd::load(&d[k], first + 1) - simd::load(&d[k], first)) * inv_l
            });
            e[0] += V::ONE;
            let used = lanes_below(count);
            if count < L {
                // The lanes past the tip: the rest strain of the first node's frame.
                for k in 0..4 {
                    q1[k] = used.select(q1[k], q0[k]);
                }
                e[0] = used.select(e[0], V::ONE);
                e[1] &= used;
                e[2] &= used;
            }
            let Some(frame) = block_frame(&q0, &q1, &e, inv_l) else {
                for j in first..first + count {
                    out.set(j, element_scalar(energy, u, state, drag, j));
                }
                continue;
            };
            let p = lanes.stress_x8(&frame.w);
            let (force, tail, head) = block_loads(&frame, &p, V::splat(length));
            let drag_force = drag.map(|drag| {
                let v = &state.velocity;
                let mean: V3 = std::array::from_fn(|k| {
                    (simd::load(&v[k], first) + simd::load(&v[k], first + 1)) * V::splat(0.5)
                });
                let local = rotate(&frame.mid, &mean, true);
                let nu = [frame.w[0], frame.w[1], frame.w[2]];
                let nu2 = dot(&nu, &nu);
                let s =
                    simd::load(drag.scale, first) * V::splat(length) * nu2 * simd::recip_sqrt(nu2);
                let c = [drag.law.normal, drag.law.normal, drag.law.tangential];
                let f: V3 =
                    std::array::from_fn(|k| -(V::splat(c[k]) * s * local[k].abs() * local[k]));
                rotate(&frame.mid, &f, false)
            });
            let at = first + 1;
            for k in 0..3 {
                simd::store(&mut out.force[k], at, force[k] & used);
                simd::store(&mut out.tail[k], at, tail[k] & used);
                simd::store(&mut out.head[k], at, head[k] & used);
                if let Some(f) = &drag_force {
                    simd::store(&mut out.drag[k], at, f[k] & used);
                }
            }
        }
    }
}

/// A block's strains and frames, lane-wise.
struct BlockFrame {
    /// `(ν, κ)`.
    w: [V; 6],
    /// `φ`.
    phi: V3,
    /// `h = exp(φ/2)` as `(w, x, y, z)`.
    half: V4,
    /// `q̄ = q_j h`.
    mid: V4,
    /// `θ²/4 = |φ/2|²`.
    half_angle2: V,
}

/// `a ⊗ b` for quaternions `(w, x, y, z)`, lane-wise.
#[inline(always)]
pub(crate) fn product(a: &V4, b: &V4) -> V4 {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        az.mul_neg_add(bz, ay.mul_neg_add(by, ax.mul_neg_add(bx, aw * bw))),
        az.mul_neg_add(by, ay.mul_add(bz, ax.mul_add(bw, aw * bx))),
        az.mul_add(bx, ay.mul_add(bw, ax.mul_neg_add(bz, aw * by))),
        az.mul_add(bw, ay.mul_neg_add(bx, ax.mul_add(by, aw * bz))),
    ]
}

/// `a × b`, lane-wise.
#[inline(always)]
fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[2].mul_neg_add(b[1], a[1] * b[2]),
        a[0].mul_neg_add(b[2], a[2] * b[0]),
        a[1].mul_neg_add(b[0], a[0] * b[1]),
    ]
}

#[inline(always)]
fn dot(a: &V3, b: &V3) -> V {
    a[0].mul_add(b[0], a[1].mul_add(b[1], a[2] * b[2]))
}

/// `v` rotated by the unit quaternion `q`, or by its inverse:
/// `v + w t + u × t`, `t = 2 u × v`, `u = ±(x, y, z)`.
#[inline(always)]
fn rotate(q: &V4, v: &V3, inverse: bool) -> V3 {
    let u = if inverse { [-q[1], -q[2], -q[3]] } else { [q[1], q[2], q[3]] };
    let two = V::splat(2.0);
    let t = cross(&u, v).map(|c| c * two);
    let ut = cross(&u, &t);
    std::array::from_fn(|k| q[0].mul_add(t[k], v[k] + ut[k]))
}

/// `atan(t)/t` in `t²`: `1 − t²/3 + t⁴/5 − …`, to `t¹⁶` (next term below 1e-17 for
/// `t² ≤ SERIES_LIMIT`).
const ATAN_OVER_T: [f64; 9] = [
    1.0,
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
    -1.0 / 15.0,
    1.0 / 17.0,
];

/// `(1 − cos x)/x²` and `(x − sin x)/x³` in `y = x²` (to `y⁵`).
const ONE_MINUS_COS: [f64; 6] =
    [1.0 / 2.0, -1.0 / 24.0, 1.0 / 720.0, -1.0 / 40320.0, 1.0 / 3628800.0, -1.0 / 479001600.0];
const X_MINUS_SIN: [f64; 6] =
    [1.0 / 6.0, -1.0 / 120.0, 1.0 / 5040.0, -1.0 / 362880.0, 1.0 / 39916800.0, -1.0 / 6227020800.0];

/// `1/θ² − (1 + cos θ)/(2θ sin θ)` of `J_r⁻¹` in `θ²` (to `θ¹⁰`).
const INVERSE_JACOBIAN: [f64; 6] =
    [1.0 / 12.0, 1.0 / 720.0, 1.0 / 30240.0, 1.0 / 1209600.0, 1.0 / 47900160.0, 1.0 / 1892437580.3];

/// The block's frames, or `None` when a lane's relative rotation exceeds the series' range.
#[inline(always)]
fn block_frame(q0: &V4, q1: &V4, e: &V3, inv_l: V) -> Option<BlockFrame> {
    let conj = [q0[0], -q0[1], -q0[2], -q0[3]];
    let p = product(&conj, q1);
    // The hemisphere w ≥ 0.
    let w = p[0].abs();
    let v = [p[1].flip_signs(p[0]), p[2].flip_signs(p[0]), p[3].flip_signs(p[0])];
    let s2 = dot(&v, &v);
    let one_w = V::ONE + w;
    // r = 1/√(2(1 + w)), so 1/(1 + w) = 2r².
    let r = simd::recip_sqrt(one_w * V::splat(2.0));
    let inv_one_w = r * r * V::splat(2.0);
    let t2 = s2 * inv_one_w * inv_one_w;
    if t2.simd_gt(V::splat(SERIES_LIMIT)).any() {
        return None;
    }
    let ratio = V::splat(4.0) * simd::horner(&ATAN_OVER_T, t2) * inv_one_w;
    let half = [one_w * r, v[0] * r, v[1] * r, v[2] * r];
    let phi = v.map(|c| c * ratio);
    let half_angle2 = dot(&phi, &phi) * V::splat(0.25);
    let mid = product(q0, &half);
    let nu = rotate(&mid, e, true);
    let w = [nu[0], nu[1], nu[2], phi[0] * inv_l, phi[1] * inv_l, phi[2] * inv_l];
    Some(BlockFrame { w, phi, half, mid, half_angle2 })
}

/// `(F, G, H)` of module `forces`, lane-wise.
#[inline(always)]
fn block_loads(f: &BlockFrame, p: &[V; 6], l: V) -> (V3, V3, V3) {
    let n = [p[0], p[1], p[2]];
    let nu = [f.w[0], f.w[1], f.w[2]];
    let a = cross(&n, &nu).map(|c| c * l);
    let psi = f.phi.map(|c| c * V::splat(0.5));
    // b = m + ½ J_r(−ψ) a = m + ½ (a + α ψ × a + β ψ × (ψ × a)).
    let pa = cross(&psi, &a);
    let ppa = cross(&psi, &pa);
    let y = f.half_angle2;
    let alpha = simd::horner(&ONE_MINUS_COS, y);
    let beta = simd::horner(&X_MINUS_SIN, y);
    let c_inv = simd::horner(&INVERSE_JACOBIAN, y * V::splat(4.0));
    let half = V::splat(0.5);
    let b: V3 = std::array::from_fn(|i| {
        (beta.mul_add(ppa[i], alpha.mul_add(pa[i], a[i]))).mul_add(half, p[i + 3])
    });
    // J_r⁻¹(φ) b = b + ½ φ × b + c φ × (φ × b); J_l⁻¹(φ) b = b − ½ φ × b + c φ × (φ × b).
    let pb = cross(&f.phi, &b);
    let ppb = cross(&f.phi, &pb);
    let ha = rotate(&f.half, &a, false);
    let force = rotate(&f.mid, &n, false);
    let mut tail = [V::ZERO; 3];
    let mut head = [V::ZERO; 3];
    for i in 0..3 {
        let even = c_inv.mul_add(ppb[i], b[i]);
        tail[i] = ha[i] - half.mul_add(pb[i], even);
        head[i] = half.mul_neg_add(pb[i], even);
    }
    (force, tail, head)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `c(x) = Σ c_k x^k` by Horner, one lane.
    fn series(c: &[f64], x: f64) -> f64 {
        simd::horner(c, V::splat(x)).to_array()[0]
    }

    #[test]
    fn series_coefficients_reproduce_the_closed_forms() {
        // The closed forms cancel (error ≈ 1e-16/θ²), so they are compared where that is
        // small; (1 − cos x) is taken as 2 sin²(x/2), which does not cancel.
        for theta in [0.05f64, 0.2, 0.4] {
            let x = 0.5 * theta;
            let y = x * x;
            let one_minus_cos = 2.0 * (0.5 * x).sin().powi(2) / y;
            assert!((series(&ONE_MINUS_COS, y) - one_minus_cos).abs() < 2e-16);
            let cancel = 4e-16 / (theta * theta);
            assert!((series(&X_MINUS_SIN, y) - (x - x.sin()) / (y * x)).abs() < 4.0 * cancel);
            let c = 1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin());
            assert!((series(&INVERSE_JACOBIAN, theta * theta) - c).abs() < cancel);
            let t = (0.25 * theta).tan();
            assert!((series(&ATAN_OVER_T, t * t) - t.atan() / t).abs() < 1e-16);
        }
        assert!(((0.1f64).tan().powi(2) - SERIES_LIMIT).abs() < 1e-12);
    }
}
