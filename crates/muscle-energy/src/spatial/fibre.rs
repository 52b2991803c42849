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
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rod_kinematics::spatial::SpatialStrain;
use rod_kinematics::spatial::rotation::hat;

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

    /// Adds `u P` to `p` and `u Q` to `q` (upper and lower triangles both).
    #[inline]
    pub fn accumulate(
        &self,
        w: &SpatialStrain,
        u: f64,
        p: &mut Vector6<f64>,
        q: &mut Matrix6<f64>,
    ) {
        let f = &self.curve.force_length;
        let c = u * self.capacity;
        match self.geometry {
            FibreGeometry::Offset { x, dx, rest, law: FibreLaw::Exact } => {
                let g = w.nu + w.kappa.cross(&x) + dx;
                let r = g.norm();
                let t = g / r;
                let (force, slope) = f.force_and_slope(r / rest);
                let n = t * (c * force);
                let tt = t * t.transpose();
                let k = tt * (c * slope / rest) + (Matrix3::identity() - tt) * (c * force / r);
                let xh = hat(&x);
                let kx = k * xh;
                add_block(p, q, &n, &x.cross(&n), &k, &(-kx), &(-(xh * kx)));
            }
            FibreGeometry::Offset { x, law: FibreLaw::Linear, .. } => {
                let (force, slope) = f.force_and_slope(self.stretch(w));
                let a = Vector6::new(0.0, 0.0, 1.0, x.y, -x.x, 0.0);
                *p += a * (c * force);
                *q += a * a.transpose() * (c * slope);
            }
            FibreGeometry::Transverse(TransverseLaw::Exact) => {
                let r = w.nu.norm();
                let t = w.nu / r;
                let z = 1.0 / r.sqrt();
                let (force, slope) = f.force_and_slope(z);
                let tt = t * t.transpose();
                let k = tt * (0.5 * c * z * z * z * slope)
                    - (Matrix3::identity() - tt) * (c * force / r);
                let zero = Matrix3::zeros();
                add_block(p, q, &(t * (-c * force)), &Vector3::zeros(), &k, &zero, &zero);
            }
            FibreGeometry::Transverse(TransverseLaw::Linear) => {
                let (force, slope) = f.force_and_slope(2.0 - w.nu.z);
                p[2] -= c * force;
                q[(2, 2)] += c * slope;
            }
        }
    }

    /// Whether the stretch lies within `margin` of a kink of the force–length curve.
    pub fn near_kink(&self, w: &SpatialStrain, margin: f64) -> Option<f64> {
        let z = self.stretch(w);
        self.curve.force_length.kinks().into_iter().find(|k| (z - k).abs() < margin)
    }
}

/// `p += (n, m)`, `q += [nn, nk; nkᵀ, kk]`.
#[inline]
fn add_block(
    p: &mut Vector6<f64>,
    q: &mut Matrix6<f64>,
    n: &Vector3<f64>,
    m: &Vector3<f64>,
    nn: &Matrix3<f64>,
    nk: &Matrix3<f64>,
    kk: &Matrix3<f64>,
) {
    for i in 0..3 {
        p[i] += n[i];
        p[i + 3] += m[i];
        for j in 0..3 {
            q[(i, j)] += nn[(i, j)];
            q[(i, j + 3)] += nk[(i, j)];
            q[(j + 3, i)] += nk[(i, j)];
            q[(i + 3, j + 3)] += kk[(i, j)];
        }
    }
}
