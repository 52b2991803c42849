//! The arm as a spatial Cosserat rod (docs/model.md, "The arm in 3D").
//!
//! - Configuration: centreline `r(s) ∈ R³` and directors `Q(s) ∈ SO(3)` with rows
//!   `d1, d2, d3` (material components `v̂ = Q v`). Rest: straight along `+x`,
//!   `d3 = x̂`, `d2 = ŷ`, `d1 = −ẑ`.
//! - Strains `w = (ν, κ) ∈ R⁶`: `ν = Q ∂s r` (shear ν1, ν2, stretch ν3) and
//!   `∂s Q = −[κ]× Q` (bending κ1, κ2, twist κ3); rest `ν° = e3`, `κ° = 0`.
//! - Discretisation: nodes `i = 0..=N` carry `r_i` and `Q_i` (stored as unit quaternions
//!   of the director frame, `d_k = q_i e_k`, i.e. the rotation `Q_iᵀ`). Element `j`:
//!   `φ_j = −log(Q_{j+1} Q_jᵀ)^∨`, `κ_j = φ_j/ℓ`, midpoint frame
//!   `Q̄_j = exp(−½[φ_j]×) Q_j`, `ν_j = Q̄_j (r_{j+1} − r_j)/ℓ`. With the base clamped the
//!   inverse map `Q_{j+1} = exp(−ℓ[κ_j]×) Q_j`, `r_{j+1} = r_j + ℓ Q̄_jᵀ ν_j`
//!   ([`integrate`]) is a bijection for `ℓ|κ_j| < π`.
//!
//! These are parallel to the planar modules rather than a dimension-generic layer: the
//! planar code is specialised to its three scalar strains (closed-form 3×3 Jacobians,
//! an angle instead of a rotation), and a shared trait would either slow it down or
//! hide that specialisation.

pub mod geometry;
pub mod kinematics;
pub mod rotation;
pub mod sensitivity;
pub mod shapes;
pub mod types;

pub use geometry::{SpatialArm, SpatialSection};
pub use kinematics::{integrate, integrate_into, midpoint_frames, strains_from_poses};
pub use sensitivity::{node_jacobian, tip_jacobian};
pub use shapes::{Cylinder, CylinderError};
pub use types::{SpatialPose, SpatialStrain};
