//! The off-centre fibres of the exact law, four side by side: the same operations as
//! [`Fibre::accumulate`] and [`Fibre::energy`], lane-wise over `[f64; 4]` so that the
//! loop over an element's fibres vectorises (the `coomm` arm's twelve LM and OM fibres
//! are three chunks). Lanes past the last fibre hold no capacity and add zero.

use super::fibre::{Fibre, FibreGeometry};
use super::groups::FibreLaw;
use crate::force_length::ForceLength;
use nalgebra::Vector6;
use rod_kinematics::spatial::SpatialStrain;

/// Fibres per chunk.
pub const LANES: usize = 4;

/// Up to [`LANES`] exact-law fibres of one element sharing one force–length curve.
#[derive(Clone, Copy, Debug)]
pub struct FibreChunk {
    /// Section positions `x` (m), component-major: `x[k][lane]`.
    x: [[f64; LANES]; 3],
    /// `∂s x` (dimensionless), component-major.
    dx: [[f64; LANES]; 3],
    /// `1/z°`.
    inverse_rest: [f64; LANES],
    /// `z°`.
    rest: [f64; LANES],
    /// `c = σ A_m`, N (0 in unused lanes).
    capacity: [f64; LANES],
    /// The group of each lane's fibre (0 in unused lanes).
    group: [usize; LANES],
    /// The shared curve.
    curve: ForceLength,
}

/// Lane-wise running sums over an element's chunks: `u P`, the rank-one parts of `u Q`
/// (upper triangle, row by row) and the `β` moments `Σβ`, `Σβx`, `Σβ x xᵀ` of `Q`'s fixed
/// pattern. Each chunk adds lane by lane (vertical operations); [`LaneSums::finish`]
/// sums the lanes once.
#[derive(Clone, Copy, Debug)]
pub struct LaneSums {
    p: [[f64; LANES]; 6],
    q: [[f64; LANES]; 21],
    /// `[β, βx, βy, βz, βxx, βyy, βzz, βxy, βxz, βyz]`.
    beta: [[f64; LANES]; 10],
}

impl Default for LaneSums {
    fn default() -> Self {
        Self { p: [[0.0; LANES]; 6], q: [[0.0; LANES]; 21], beta: [[0.0; LANES]; 10] }
    }
}

impl FibreChunk {
    /// The exact-law off-centre fibres of `fibres`, in order, in chunks of [`LANES`] of
    /// one curve each.
    pub fn pack(fibres: &[Fibre]) -> Vec<FibreChunk> {
        let mut chunks: Vec<(FibreChunk, usize)> = Vec::new();
        let mut open: Option<usize> = None;
        for f in fibres {
            let FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } = f.geometry else {
                continue;
            };
            let curve = f.curve.force_length;
            let fits = open.is_some_and(|i| chunks[i].0.curve == curve && chunks[i].1 < LANES);
            let i = if fits {
                open.expect("fits implies an open chunk")
            } else {
                chunks.push((FibreChunk::empty(curve), 0));
                chunks.len() - 1
            };
            open = Some(i);
            let (chunk, used) = &mut chunks[i];
            let l = *used;
            for k in 0..3 {
                chunk.x[k][l] = x[k];
                chunk.dx[k][l] = dx[k];
            }
            chunk.rest[l] = rest;
            chunk.inverse_rest[l] = 1.0 / rest;
            chunk.capacity[l] = f.capacity;
            chunk.group[l] = f.group;
            *used += 1;
        }
        chunks.into_iter().map(|(c, _)| c).collect()
    }

    fn empty(curve: ForceLength) -> Self {
        Self {
            x: [[0.0; LANES]; 3],
            dx: [[0.0; LANES]; 3],
            inverse_rest: [1.0; LANES],
            rest: [1.0; LANES],
            capacity: [0.0; LANES],
            group: [0; LANES],
            curve,
        }
    }

    /// `g = ν + κ × x + ∂s x`, lane-wise, and the activation-scaled capacities `u c`.
    #[inline(always)]
    fn strain(&self, w: &SpatialStrain, u: &[f64]) -> ([[f64; LANES]; 3], [f64; LANES]) {
        let (nu, k) = (w.nu, w.kappa);
        let (x, dx) = (&self.x, &self.dx);
        let mut g = [[0.0; LANES]; 3];
        let mut drive = [0.0; LANES];
        for l in 0..LANES {
            g[0][l] = nu.x + (k.y * x[2][l] - k.z * x[1][l]) + dx[0][l];
            g[1][l] = nu.y + (k.z * x[0][l] - k.x * x[2][l]) + dx[1][l];
            g[2][l] = nu.z + (k.x * x[1][l] - k.y * x[0][l]) + dx[2][l];
            drive[l] = u[self.group[l]] * self.capacity[l];
        }
        (g, drive)
    }

    /// `Σ u c z° F_l(|g|/z°)` over the lanes, J/m.
    #[inline]
    pub fn energy(&self, w: &SpatialStrain, u: &[f64]) -> f64 {
        let (g, drive) = self.strain(w, u);
        let mut z = [0.0; LANES];
        for l in 0..LANES {
            z[l] = (g[0][l] * g[0][l] + g[1][l] * g[1][l] + g[2][l] * g[2][l]).sqrt()
                * self.inverse_rest[l];
        }
        let big_f = self.curve.integral_lanes(&z);
        let mut e = 0.0;
        for l in 0..LANES {
            e += drive[l] * self.rest[l] * big_f[l];
        }
        e
    }

    /// Adds the lanes' `u P`, the rank-one parts `(α − β) v vᵀ` of their `u Q` and their
    /// `β` moments to `sums`.
    #[inline]
    pub fn accumulate(&self, w: &SpatialStrain, u: &[f64], sums: &mut LaneSums) {
        let (g, drive) = self.strain(w, u);
        let x = &self.x;
        let mut z = [0.0; LANES];
        let mut inv_r = [0.0; LANES];
        for l in 0..LANES {
            let r = (g[0][l] * g[0][l] + g[1][l] * g[1][l] + g[2][l] * g[2][l]).sqrt();
            inv_r[l] = 1.0 / r;
            z[l] = r * self.inverse_rest[l];
        }
        let (force, slope) = self.curve.force_and_slope_lanes(&z);
        let mut v = [[0.0; LANES]; 6];
        let mut tension = [0.0; LANES];
        let mut rank = [0.0; LANES];
        let mut beta = [0.0; LANES];
        for l in 0..LANES {
            let t = [g[0][l] * inv_r[l], g[1][l] * inv_r[l], g[2][l] * inv_r[l]];
            v[0][l] = t[0];
            v[1][l] = t[1];
            v[2][l] = t[2];
            v[3][l] = x[1][l] * t[2] - x[2][l] * t[1];
            v[4][l] = x[2][l] * t[0] - x[0][l] * t[2];
            v[5][l] = x[0][l] * t[1] - x[1][l] * t[0];
            tension[l] = drive[l] * force[l];
            beta[l] = tension[l] * inv_r[l];
            rank[l] = drive[l] * slope[l] * self.inverse_rest[l] - beta[l];
        }
        let mut e = 0;
        for i in 0..6 {
            for l in 0..LANES {
                sums.p[i][l] += tension[l] * v[i][l];
            }
            for k in i..6 {
                for l in 0..LANES {
                    sums.q[e][l] += rank[l] * v[i][l] * v[k][l];
                }
                e += 1;
            }
        }
        for l in 0..LANES {
            let b = beta[l];
            let m = &mut sums.beta;
            m[0][l] += b;
            m[1][l] += b * x[0][l];
            m[2][l] += b * x[1][l];
            m[3][l] += b * x[2][l];
            m[4][l] += b * x[0][l] * x[0][l];
            m[5][l] += b * x[1][l] * x[1][l];
            m[6][l] += b * x[2][l] * x[2][l];
            m[7][l] += b * x[0][l] * x[1][l];
            m[8][l] += b * x[0][l] * x[2][l];
            m[9][l] += b * x[1][l] * x[2][l];
        }
    }
}

impl LaneSums {
    /// Sums the lanes into `p` and the upper triangle of `q`, with the fixed pattern
    /// `Σ_f β_f JᵀJ_f = Σ β [I, −[x]×; [x]×, |x|² I − x xᵀ]`.
    #[inline]
    pub fn finish(&self, p: &mut Vector6<f64>, q: &mut [[f64; 6]; 6]) {
        let total = |a: &[f64; LANES]| a.iter().sum::<f64>();
        for i in 0..6 {
            p[i] += total(&self.p[i]);
        }
        let mut e = 0;
        for i in 0..6 {
            for k in i..6 {
                q[i][k] += total(&self.q[e]);
                e += 1;
            }
        }
        let m: [f64; 10] = std::array::from_fn(|k| total(&self.beta[k]));
        let (b, bx, bxx) = (m[0], [m[1], m[2], m[3]], [m[4], m[5], m[6], m[7], m[8], m[9]]);
        let trace = bxx[0] + bxx[1] + bxx[2];
        for i in 0..3 {
            q[i][i] += b;
            q[i + 3][i + 3] += trace - bxx[i];
        }
        q[3][4] -= bxx[3];
        q[3][5] -= bxx[4];
        q[4][5] -= bxx[5];
        q[0][4] += bx[2];
        q[0][5] -= bx[1];
        q[1][3] -= bx[2];
        q[1][5] += bx[0];
        q[2][3] += bx[1];
        q[2][4] -= bx[0];
    }
}
