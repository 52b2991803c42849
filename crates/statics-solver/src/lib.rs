//! The lower level: the arm's static equilibrium for given constant activations.
//!
//! Paper (Chang et al., CDC 2021), Sec. IV-B.1, Proposition 3; docs/model.md (Statics, Discretisation).
//!
//! With the base clamped and the tip free, the minimiser of `V(α) = ∫ W(w; α) ds`
//! (eq. (10)) satisfies `P(w_α(s); α(s)) = 0` pointwise (eq. (13)). In the discrete
//! model `V_h = Σ_j ℓ W(w_j; α_j)` the map from nodal unknowns to element strains is a
//! bijection, so `∇V_h = 0` holds exactly when `P(w_j; α_j) = 0` in every element: one
//! small safeguarded Newton solve per element ([`element`]; sixteen at a time in SIMD lanes,
//! [`lockstep`], with bit-for-bit the same results), then the kinematics integrated from
//! the base. [`Equilibrium::sensitivity`] gives
//! `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j` for the upper level, and the equilibrium records
//! where `Q` fails to be positive definite (the condition of Proposition 2).
//!
//! [`spatial`] is the same pointwise statics for the 3D arm: one 6×6 Newton solve per
//! element (docs/model.md, "The arm in 3D").

pub mod element;
pub mod equilibrium;
mod ldlt;
pub mod lockstep;
pub mod spatial;

pub use element::{ElementSolution, NewtonOptions, NotConverged, solve_element};
pub use equilibrium::{
    Equilibrium, Sensitivity, StaticsError, solve, solve_reusing, solve_stiffness,
    solve_stiffnesses, solve_with,
};
pub use lockstep::solve_elements;
