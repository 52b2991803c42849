//! The spatial arm's static equilibrium (docs/model.md, "The arm in 3D").
//!
//! With the base clamped the strain map is a bijection (for `ℓ|κ_j| < π`), so
//! `V_h = Σ_j ℓ W(w_j; α_j)` is stationary exactly when `P(w_j; α_j) = 0 ∈ R⁶` in every
//! element: one safeguarded 6×6 Newton solve per element ([`element`]), then the shape
//! integrated from the base. [`SpatialEquilibrium::sensitivity`] gives
//! `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j`, and the equilibrium records where `Q` is not positive
//! definite (Proposition 2's condition; the transverse muscle's negative geometric
//! stiffness can break it).

pub mod element;
pub mod equilibrium;
pub mod lockstep;

pub use element::{Ldlt6, SpatialElementSolution, SpatialNotConverged, solve_spatial_element};
pub use equilibrium::{
    SpatialEquilibrium, SpatialSensitivity, SpatialStaticsError, solve_spatial, solve_spatial_with,
};
