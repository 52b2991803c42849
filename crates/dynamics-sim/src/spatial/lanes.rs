//! The element loop of module `forces`, eight elements side by side: the same strains and
//! loads with every quantity an `[f64; L]`, so that the loop vectorises, and the stress of
//! muscle-energy's [`SpatialLanes`].
//!
//! The rotation functions are evaluated from the relative quaternion
//! `p = q_j⁻¹ q_{j+1} = (w, v)` (`w ≥ 0`, `s = |v| = sin(θ/2)`, `w = cos(θ/2)`) without
//! trigonometric calls: `h = exp(φ/2) = (1 + w, v)/√(2(1 + w))`; `θ/2 = 2 atan(t)` with
//! `t = s/(1 + w)`, so `φ = (θ/s) v`, `θ/s = 4 atan(t)/t / (1 + w)`; and the coefficients of
//! `J_r(φ/2)` and `J_r⁻¹(φ)` as power series in `θ²`. Truncated where the next term is below
//! 1e-16 for `θ ≤ 0.4` rad (`ℓ|κ| ≤ 0.4`); a block holding a larger angle is left to the
//! exact scalar code.

use super::forces::{ElementFrame, element_frame, element_loads};
use muscle_energy::spatial::{SpatialEnergy, SpatialLanes};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rod_kinematics::spatial::SpatialStrain;

/// Elements per block.
pub(crate) const L: usize = 8;

/// `t² = tan²(θ/4)` up to which the series are used (`θ ≤ 0.4` rad).
const SERIES_LIMIT: f64 = 0.010_067_046_422_494_89;

/// The lanes of every block of `L` elements, loaded with their activations.
#[derive(Clone, Debug)]
pub(crate) struct ElementBlocks {
    blocks: Vec<SpatialLanes<L>>,
    elements: usize,
}

type Lane = [f64; L];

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

    /// Strains, midpoint frames and loads (`F_j`, `G_j`, `H_j` of module `forces`) of every
    /// element at displacements `d` and orientations `q`, into the given columns.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn evaluate(
        &self,
        energy: &SpatialEnergy,
        u: &[f64],
        length: f64,
        d: &[Vector3<f64>],
        q: &[UnitQuaternion<f64>],
        strains: &mut [SpatialStrain],
        mids: &mut [UnitQuaternion<f64>],
        force: &mut [Vector3<f64>],
        tail: &mut [Vector3<f64>],
        head: &mut [Vector3<f64>],
    ) {
        let n = self.elements;
        let inv_l = 1.0 / length;
        let g = energy.group_count();
        for (b, lanes) in self.blocks.iter().enumerate() {
            let first = b * L;
            let count = L.min(n - first);
            // Gather: unused lanes hold the rest state.
            let mut q0 = [[0.0; L]; 4];
            let mut q1 = [[0.0; L]; 4];
            let mut e = [[0.0; L]; 3];
            for l in 0..L {
                let (a, c, de) = if l < count {
                    let j = first + l;
                    (q[j].coords, q[j + 1].coords, (d[j + 1] - d[j]) * inv_l)
                } else {
                    (q[0].coords, q[0].coords, Vector3::zeros())
                };
                // nalgebra stores (i, j, k, w).
                for k in 0..4 {
                    q0[k][l] = a[(k + 3) % 4];
                    q1[k][l] = c[(k + 3) % 4];
                }
                e[0][l] = 1.0 + de.x;
                e[1][l] = de.y;
                e[2][l] = de.z;
            }
            let Some(frame) = block_frame(&q0, &q1, &e, inv_l) else {
                for j in first..first + count {
                    let f = element_frame(&q[j], &q[j + 1], &d[j], &d[j + 1], inv_l);
                    let p = energy.element(j).stress(&f.strain, &u[j * g..(j + 1) * g]);
                    let (fj, tj, hj) = element_loads(&f, &p, length);
                    scatter(j, &f, fj, tj, hj, strains, mids, force, tail, head);
                }
                continue;
            };
            let p = lanes.stress(&frame.w);
            let (fl, tl, hl) = block_loads(&frame, &p, length);
            for l in 0..count {
                let j = first + l;
                let f = ElementFrame {
                    strain: SpatialStrain::new(
                        Vector3::new(frame.w[0][l], frame.w[1][l], frame.w[2][l]),
                        Vector3::new(frame.w[3][l], frame.w[4][l], frame.w[5][l]),
                    ),
                    phi: Vector3::zeros(),
                    half: UnitQuaternion::identity(),
                    mid: UnitQuaternion::new_unchecked(Quaternion::new(
                        frame.mid[0][l],
                        frame.mid[1][l],
                        frame.mid[2][l],
                        frame.mid[3][l],
                    )),
                };
                let v = |c: &[Lane; 3]| Vector3::new(c[0][l], c[1][l], c[2][l]);
                scatter(j, &f, v(&fl), v(&tl), v(&hl), strains, mids, force, tail, head);
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn scatter(
    j: usize,
    f: &ElementFrame,
    fj: Vector3<f64>,
    tj: Vector3<f64>,
    hj: Vector3<f64>,
    strains: &mut [SpatialStrain],
    mids: &mut [UnitQuaternion<f64>],
    force: &mut [Vector3<f64>],
    tail: &mut [Vector3<f64>],
    head: &mut [Vector3<f64>],
) {
    strains[j] = f.strain;
    mids[j] = f.mid;
    force[j] = fj;
    tail[j] = tj;
    head[j] = hj;
}

/// A block's strains and frames, lane-wise.
struct BlockFrame {
    /// `(ν, κ)`.
    w: [Lane; 6],
    /// `φ`.
    phi: [Lane; 3],
    /// `h = exp(φ/2)` as `(w, x, y, z)`.
    half: [Lane; 4],
    /// `q̄ = q_j h`.
    mid: [Lane; 4],
    /// `θ²/4 = |φ/2|²`.
    half_angle2: Lane,
}

/// `a ⊗ b` for quaternions `(w, x, y, z)`, lane-wise.
#[inline(always)]
fn product(a: &[Lane; 4], b: &[Lane; 4]) -> [Lane; 4] {
    let mut o = [[0.0; L]; 4];
    for l in 0..L {
        let (aw, ax, ay, az) = (a[0][l], a[1][l], a[2][l], a[3][l]);
        let (bw, bx, by, bz) = (b[0][l], b[1][l], b[2][l], b[3][l]);
        o[0][l] = aw * bw - ax * bx - ay * by - az * bz;
        o[1][l] = aw * bx + ax * bw + ay * bz - az * by;
        o[2][l] = aw * by - ax * bz + ay * bw + az * bx;
        o[3][l] = aw * bz + ax * by - ay * bx + az * bw;
    }
    o
}

/// `v` rotated by the unit quaternion `q` (`sign = 1`) or by its inverse (`sign = −1`):
/// `v + 2w (u × v) + 2 u × (u × v)`.
#[inline(always)]
fn rotate(q: &[Lane; 4], v: &[Lane; 3], sign: f64) -> [Lane; 3] {
    let mut o = [[0.0; L]; 3];
    for l in 0..L {
        let w = q[0][l];
        let u = [sign * q[1][l], sign * q[2][l], sign * q[3][l]];
        let x = [v[0][l], v[1][l], v[2][l]];
        let t = [
            2.0 * (u[1] * x[2] - u[2] * x[1]),
            2.0 * (u[2] * x[0] - u[0] * x[2]),
            2.0 * (u[0] * x[1] - u[1] * x[0]),
        ];
        o[0][l] = x[0] + w * t[0] + (u[1] * t[2] - u[2] * t[1]);
        o[1][l] = x[1] + w * t[1] + (u[2] * t[0] - u[0] * t[2]);
        o[2][l] = x[2] + w * t[2] + (u[0] * t[1] - u[1] * t[0]);
    }
    o
}

/// `a × b`, lane-wise.
#[inline(always)]
fn cross(a: &[Lane; 3], b: &[Lane; 3]) -> [Lane; 3] {
    let mut o = [[0.0; L]; 3];
    for l in 0..L {
        o[0][l] = a[1][l] * b[2][l] - a[2][l] * b[1][l];
        o[1][l] = a[2][l] * b[0][l] - a[0][l] * b[2][l];
        o[2][l] = a[0][l] * b[1][l] - a[1][l] * b[0][l];
    }
    o
}

/// `Σ_k c_k x^k` by Horner.
#[inline(always)]
fn series(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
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
fn block_frame(q0: &[Lane; 4], q1: &[Lane; 4], e: &[Lane; 3], inv_l: f64) -> Option<BlockFrame> {
    let conj = [q0[0], q0[1].map(|x| -x), q0[2].map(|x| -x), q0[3].map(|x| -x)];
    let mut p = product(&conj, q1);
    let mut t2 = [0.0; L];
    let mut ratio = [0.0; L];
    let mut half = [[0.0; L]; 4];
    let mut phi = [[0.0; L]; 3];
    let mut half_angle2 = [0.0; L];
    let mut outside = false;
    for l in 0..L {
        let sign = if p[0][l] < 0.0 { -1.0 } else { 1.0 };
        for k in 0..4 {
            p[k][l] *= sign;
        }
        let (w, x, y, z) = (p[0][l], p[1][l], p[2][l], p[3][l]);
        let s2 = x * x + y * y + z * z;
        let one_w = 1.0 + w;
        t2[l] = s2 / (one_w * one_w);
        outside |= t2[l] > SERIES_LIMIT;
        ratio[l] = 4.0 * series(&ATAN_OVER_T, t2[l]) / one_w;
        let r = 1.0 / (2.0 * one_w).sqrt();
        half[0][l] = one_w * r;
        half[1][l] = x * r;
        half[2][l] = y * r;
        half[3][l] = z * r;
        phi[0][l] = ratio[l] * x;
        phi[1][l] = ratio[l] * y;
        phi[2][l] = ratio[l] * z;
        half_angle2[l] =
            0.25 * (phi[0][l] * phi[0][l] + phi[1][l] * phi[1][l] + phi[2][l] * phi[2][l]);
    }
    if outside {
        return None;
    }
    let mid = product(q0, &half);
    let nu = rotate(&mid, e, -1.0);
    let mut w = [[0.0; L]; 6];
    for l in 0..L {
        for k in 0..3 {
            w[k][l] = nu[k][l];
            w[k + 3][l] = phi[k][l] * inv_l;
        }
    }
    Some(BlockFrame { w, phi, half, mid, half_angle2 })
}

/// `(F, G, H)` of module `forces`, lane-wise.
#[inline(always)]
fn block_loads(f: &BlockFrame, p: &[Lane; 6], l: f64) -> ([Lane; 3], [Lane; 3], [Lane; 3]) {
    let n = [p[0], p[1], p[2]];
    let nu = [f.w[0], f.w[1], f.w[2]];
    let mut a = cross(&n, &nu);
    for c in a.iter_mut() {
        for x in c.iter_mut() {
            *x *= l;
        }
    }
    let mut psi = f.phi;
    for c in psi.iter_mut() {
        for x in c.iter_mut() {
            *x *= 0.5;
        }
    }
    // b = m + ½ J_r(−ψ) a = m + ½ (a + α ψ × a + β ψ × (ψ × a)).
    let pa = cross(&psi, &a);
    let ppa = cross(&psi, &pa);
    let mut b = [[0.0; L]; 3];
    let mut c_inv = [0.0; L];
    for k in 0..L {
        let y = f.half_angle2[k];
        let alpha = series(&ONE_MINUS_COS, y);
        let beta = series(&X_MINUS_SIN, y);
        c_inv[k] = series(&INVERSE_JACOBIAN, 4.0 * y);
        for i in 0..3 {
            b[i][k] = p[i + 3][k] + 0.5 * (a[i][k] + alpha * pa[i][k] + beta * ppa[i][k]);
        }
    }
    // J_r⁻¹(φ) b = b + ½ φ × b + c φ × (φ × b); J_l⁻¹(φ) b = b − ½ φ × b + c φ × (φ × b).
    let pb = cross(&f.phi, &b);
    let ppb = cross(&f.phi, &pb);
    let ha = rotate(&f.half, &a, 1.0);
    let force = rotate(&f.mid, &n, 1.0);
    let mut tail = [[0.0; L]; 3];
    let mut head = [[0.0; L]; 3];
    for k in 0..L {
        for i in 0..3 {
            let even = b[i][k] + c_inv[k] * ppb[i][k];
            tail[i][k] = ha[i][k] - (even + 0.5 * pb[i][k]);
            head[i][k] = even - 0.5 * pb[i][k];
        }
    }
    (force, tail, head)
}

#[cfg(test)]
mod tests {
    use super::*;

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
