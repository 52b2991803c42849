//! The arm as a planar Cosserat rod: its tapered geometry and its discrete kinematics.
//!
//! Paper (Chang et al., CDC 2021), Sec. II-B and Sec. V-A; docs/model.md (Arm, Discretisation).
//!
//! - Configuration `q = (x, y, θ)`, frame `a = (cos θ, sin θ)`, `b = (−sin θ, cos θ)`.
//! - Strains `w = (ν1, ν2, κ)` through eq. (1): `∂s r = ν1 a + ν2 b`, `∂s θ = κ`.
//! - Radius `φ(s) = (φ_tip s + φ_base (L0 − s)) / L0`, `A = π φ²`, `I = A² / (4π)`.
//!
//! The discretisation (docs/model.md) has nodes `i = 0..=N` at `s_i = iℓ`, the base node
//! clamped at the origin pointing along `+x`. Element `j` joins nodes `j` and `j + 1`
//! and carries one strain evaluated at its midpoint:
//! `κ_j = (θ_{j+1} − θ_j)/ℓ`, `(ν1, ν2)_j = R(θ̄_j)ᵀ (r_{j+1} − r_j)/ℓ`,
//! `θ̄_j = (θ_j + θ_{j+1})/2`. With the base clamped this map is a bijection, inverted
//! by [`integrate`]. [`sensitivity`] holds the derivatives of the poses with respect
//! to the strains that the adjoint (costate) sweep of the upper level needs.
//!
//! [`spatial`] is the same scheme in three dimensions: strains `w = (ν, κ) ∈ R⁶`, nodal
//! positions and unit quaternions, the midpoint frame (docs/model.md, "The arm in 3D").

pub mod geometry;
pub mod kinematics;
pub mod sensitivity;
pub mod shapes;
pub mod spatial;
pub mod types;

pub use geometry::{Arm, ArmError, Section};
pub use kinematics::{integrate, strains_from_poses};
pub use sensitivity::{node_jacobian, pull_back, tip_jacobian};
pub use shapes::{Disc, ShapeError};
pub use types::{Pose, Strain};
