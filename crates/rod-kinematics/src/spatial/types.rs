//! Spatial value types: a nodal pose (position and director frame) and an element strain.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector6};
use std::f64::consts::FRAC_1_SQRT_2;

/// Position and orientation of a cross-section.
///
/// `orientation` is the unit quaternion of the director frame: `d_k = orientation · e_k`,
/// so its rotation matrix has columns `d1, d2, d3` and is `Qᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialPose {
    /// Centreline position `r`, m.
    pub position: Vector3<f64>,
    /// The director frame as a unit quaternion (see the type's documentation).
    pub orientation: UnitQuaternion<f64>,
}

impl SpatialPose {
    /// The clamped base: at the origin, `d3 = x̂`, `d2 = ŷ`, `d1 = −ẑ` (a rotation by
    /// +90° about `ŷ`).
    pub const BASE: SpatialPose = SpatialPose {
        position: Vector3::new(0.0, 0.0, 0.0),
        orientation: UnitQuaternion::new_unchecked(Quaternion::from_vector(
            nalgebra::Vector4::new(0.0, FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2),
        )),
    };

    /// `Q`: the matrix whose rows are the directors `d1, d2, d3` (lab components).
    pub fn directors(&self) -> Matrix3<f64> {
        self.orientation.to_rotation_matrix().into_inner().transpose()
    }

    /// The director `d_k`, `k ∈ {1, 2, 3}`, in lab components.
    pub fn director(&self, k: usize) -> Vector3<f64> {
        assert!((1..=3).contains(&k), "directors are d1, d2, d3");
        self.orientation * Vector3::ith(k - 1, 1.0)
    }

    /// The orientation as `[w, x, y, z]`.
    pub fn quaternion_wxyz(&self) -> [f64; 4] {
        let q = self.orientation.quaternion();
        [q.w, q.i, q.j, q.k]
    }
}

/// The strains `w = (ν, κ)` of one element in material components: shear ν1, ν2 and
/// stretch ν3 (dimensionless), bending κ1, κ2 and twist κ3 (1/m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialStrain {
    /// `ν = Q ∂s r` (rest `e3`).
    pub nu: Vector3<f64>,
    /// `κ` with `∂s Q = −[κ]× Q`, 1/m (rest 0).
    pub kappa: Vector3<f64>,
}

impl Default for SpatialStrain {
    fn default() -> Self {
        Self::REST
    }
}

impl SpatialStrain {
    /// The straight, unstretched rest state `ν = e3`, `κ = 0`.
    pub const REST: SpatialStrain =
        SpatialStrain { nu: Vector3::new(0.0, 0.0, 1.0), kappa: Vector3::new(0.0, 0.0, 0.0) };

    /// A strain from `ν` (–) and `κ` (1/m).
    pub const fn new(nu: Vector3<f64>, kappa: Vector3<f64>) -> Self {
        Self { nu, kappa }
    }

    /// `(ν1, ν2, ν3, κ1, κ2, κ3)`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.nu.x, self.nu.y, self.nu.z, self.kappa.x, self.kappa.y, self.kappa.z)
    }

    /// The strain whose components are `v = (ν1, ν2, ν3, κ1, κ2, κ3)`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self { nu: Vector3::new(v[0], v[1], v[2]), kappa: Vector3::new(v[3], v[4], v[5]) }
    }
}
