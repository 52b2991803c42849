//! One fibre in one element: its stretch, stored energy, load and stiffness.
//!
//! For a fibre at `x` (material components, m) with `x' = ∂s x`, `g = ν + κ × x + x'`:
//! - exact law: `z = |g|/z°`, `W = c z° F_l(z)`, `n = c f_l(z) t` (`t = g/|g|`),
//!   `m = x × n`, and with `K = c (f_l'(z)/z° t tᵀ + f_l(z)/|g| (I − t tᵀ))`,
//!   `Q = [K, −K[x]×; [x]× K, −[x]× K [x]×]`;
//! - linear law: `z = ν3 + (κ × x)₃ = a · w`, `W = c F_l(z)`, `P = c f_l a`,
//!   `Q = c f_l' a aᵀ`;
//! - transverse, exact: `z = |ν|^(−1/2)`, `W = 2c ∫₁^z f_l ζ⁻³ dζ`, `n = −c f_l(z) ν/|ν|`,
//!   `K = c (½ z³ f_l'(z) t tᵀ − f_l(z)/|ν| (I − t tᵀ))` (the second term is TM's negative
//!   geometric stiffness);
//! - transverse, linear: `z = 2 − ν3`, `W = c F_l(z)`.
//!
//! `c = σ A_m` (N) is the fibre's capacity, with area and offset at their rest values.

use super::curve::SpatialCurve;
use super::groups::{FibreLaw, TransverseLaw};
use nalgebra::{Vector3, Vector6};
use rod_kinematics::spatial::SpatialStrain;

/// How a fibre's stretch depends on the strains, with its section geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FibreGeometry {
    /// A fibre off the centreline (longitudinal or oblique).
    Offset {
        /// Position in the section `x`, m (material components).
        x: Vector3<f64>,
        /// `∂s x` at the element midpoint (dimensionless).
        dx: Vector3<f64>,
        /// `z° = |e3 + ∂s x|`, the stretch of the straight rest arm (exact law).
        rest: f64,
        /// Stretch law.
        law: FibreLaw,
    },
    /// The transverse muscle.
    Transverse(TransverseLaw),
}

/// One fibre of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fibre {
    /// Index of the group whose activation drives it.
    pub group: usize,
    /// Capacity `c = σ A_m`, N.
    pub capacity: f64,
    /// Where it runs and how it stretches.
    pub geometry: FibreGeometry,
    /// Its force–length curve.
    pub curve: SpatialCurve,
}

impl Fibre {
    /// The fibre stretch `z(w)` (dimensionless).
    #[inline]
    pub fn stretch(&self, w: &SpatialStrain) -> f64 {
        match self.geometry {
            FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } => {
                (w.nu + w.kappa.cross(&x) + dx).norm() / rest
            }
            FibreGeometry::Offset { x, law: FibreLaw::Linear, .. } => {
                w.nu.z + w.kappa.x * x.y - w.kappa.y * x.x
            }
            FibreGeometry::Transverse(TransverseLaw::Exact) => 1.0 / w.nu.norm().sqrt(),
            FibreGeometry::Transverse(TransverseLaw::Linear) => 2.0 - w.nu.z,
        }
    }

    /// Stored energy at full activation, J/m.
    #[inline]
    pub fn energy(&self, w: &SpatialStrain) -> f64 {
        let f = &self.curve.force_length;
        let z = self.stretch(w);
        self.capacity
            * match self.geometry {
                FibreGeometry::Offset { rest, law: FibreLaw::Exact, .. } => rest * f.integral(z),
                FibreGeometry::Transverse(TransverseLaw::Exact) => {
                    2.0 * (self.curve.inverse_cube_integral(z)
                        - self.curve.inverse_cube_integral(1.0))
                }
                _ => f.integral(z),
            }
    }

    /// The force `n` (N) and couple `m` (N·m) at full activation: `∂W/∂w`.
    #[inline]
    pub fn load(&self, w: &SpatialStrain) -> (Vector3<f64>, Vector3<f64>) {
        let f = &self.curve.force_length;
        match self.geometry {
            FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } => {
                let g = w.nu + w.kappa.cross(&x) + dx;
                let r = g.norm();
                let n = g * (self.capacity * f.force(r / rest) / r);
                (n, x.cross(&n))
            }
            FibreGeometry::Offset { x, law: FibreLaw::Linear, .. } => {
                let n = Vector3::new(0.0, 0.0, self.capacity * f.force(self.stretch(w)));
                (n, x.cross(&n))
            }
            FibreGeometry::Transverse(TransverseLaw::Exact) => {
                let r = w.nu.norm();
                let n = w.nu * (-self.capacity * f.force(1.0 / r.sqrt()) / r);
                (n, Vector3::zeros())
            }
            FibreGeometry::Transverse(TransverseLaw::Linear) => {
                let n = Vector3::new(0.0, 0.0, -self.capacity * f.force(2.0 - w.nu.z));
                (n, Vector3::zeros())
            }
        }
    }

    /// `P = ∂W/∂w = (n, m)` at full activation.
    #[inline]
    pub fn stress(&self, w: &SpatialStrain) -> Vector6<f64> {
        let (n, m) = self.load(w);
        Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z)
    }

    /// Adds `u P` to `p` and `u Q` to the upper triangle of `q` (`q[i][k]`, `i ≤ k`).
    ///
    /// With `J = ∂g/∂w = [I, −[x]×]`, `Q = Jᵀ K J = (α − β) v vᵀ + β JᵀJ` for
    /// `K = α t tᵀ + β (I − t tᵀ)` and `v = Jᵀ t = (t, x × t)`: one rank-one update and
    /// the fixed pattern `JᵀJ = [I, −[x]×; [x]×, |x|² I − x xᵀ]`.
    #[inline]
    pub fn accumulate(
        &self,
        w: &SpatialStrain,
        u: f64,
        p: &mut Vector6<f64>,
        q: &mut [[f64; 6]; 6],
    ) {
        let f = &self.curve.force_length;
        let c = u * self.capacity;
        match self.geometry {
            FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } => {
                let g = w.nu + w.kappa.cross(&x) + dx;
                let r = g.norm();
                let t = g / r;
                let (force, slope) = f.force_and_slope(r / rest);
                let tension = c * force;
                let beta = tension / r;
                let v = {
                    let m = x.cross(&t);
                    [t.x, t.y, t.z, m.x, m.y, m.z]
                };
                for i in 0..6 {
                    p[i] += tension * v[i];
                }
                rank_one(q, c * slope / rest - beta, &v);
                // β JᵀJ, upper triangle.
                let x2 = x.norm_squared();
                for i in 0..3 {
                    q[i][i] += beta;
                    q[i + 3][i + 3] += beta * (x2 - x[i] * x[i]);
                }
                q[3][4] -= beta * x.x * x.y;
                q[3][5] -= beta * x.x * x.z;
                q[4][5] -= beta * x.y * x.z;
                // −β [x]× in the (ν, κ) block.
                q[0][4] += beta * x.z;
                q[0][5] -= beta * x.y;
                q[1][3] -= beta * x.z;
                q[1][5] += beta * x.x;
                q[2][3] += beta * x.y;
                q[2][4] -= beta * x.x;
            }
            FibreGeometry::Offset { x, law: FibreLaw::Linear, .. } => {
                let (force, slope) = f.force_and_slope(self.stretch(w));
                let a = [0.0, 0.0, 1.0, x.y, -x.x, 0.0];
                for i in 0..6 {
                    p[i] += c * force * a[i];
                }
                rank_one(q, c * slope, &a);
            }
            FibreGeometry::Transverse(TransverseLaw::Exact) => {
                let r = w.nu.norm();
                let t = w.nu / r;
                let z = 1.0 / r.sqrt();
                let (force, slope) = f.force_and_slope(z);
                // K = α t tᵀ + β (I − t tᵀ), α = ½ c z³ f_l', β = −c f_l/|ν|.
                let beta = -c * force / r;
                let s = 0.5 * c * z * z * z * slope - beta;
                for i in 0..3 {
                    p[i] -= c * force * t[i];
                    q[i][i] += beta;
                    for k in i..3 {
                        q[i][k] += s * t[i] * t[k];
                    }
                }
            }
            FibreGeometry::Transverse(TransverseLaw::Linear) => {
                let (force, slope) = f.force_and_slope(2.0 - w.nu.z);
                p[2] -= c * force;
                q[2][2] += c * slope;
            }
        }
    }

    /// Whether the fibre is evaluated in a [`FibreChunk`](super::chunk::FibreChunk) (the
    /// exact law off the centreline).
    #[inline]
    pub fn is_chunked(&self) -> bool {
        matches!(self.geometry, FibreGeometry::Offset { law: FibreLaw::Exact, .. })
    }

    /// Whether the stretch lies within `margin` of a kink of the force–length curve.
    pub fn near_kink(&self, w: &SpatialStrain, margin: f64) -> Option<f64> {
        let z = self.stretch(w);
        self.curve.force_length.kinks().into_iter().find(|k| (z - k).abs() < margin)
    }
}

/// `q += s v vᵀ`, upper triangle.
#[inline(always)]
fn rank_one(q: &mut [[f64; 6]; 6], s: f64, v: &[f64; 6]) {
    for i in 0..6 {
        let si = s * v[i];
        for k in i..6 {
            q[i][k] += si * v[k];
        }
    }
}
