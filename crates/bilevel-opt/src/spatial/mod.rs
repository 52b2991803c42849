//! The upper level for the arm in 3D: optimal activations of the 3D arm's muscle groups
//! (docs/model.md, "The 3D upper level").
//!
//! - Problem ([`SpatialProblem`]): `J(α) = ½ Σ_j ℓ Σ_g α_gj² + T(q_0, …, q_N)` over
//!   `0 ≤ α ≤ 1` (G = 7 groups × N for `coomm`, 5 × N for `cdc2021`; a group can be held
//!   at 0), with a node-wise task `T = Σ_i T_i(r_i, Q_i)` ([`SpatialTask`]): the reach
//!   [`SpatialReach`], `T = ½ μ_tip |r_N − r*|²`, optionally `+ μ_Q (3 − tr(Q_N Q*ᵀ))`;
//!   the grasp of a cylinder [`SpatialGrasp`], `Σ ℓ μ_grasp Φ_ε(g_i)` on the distal arm's
//!   surface gaps plus the obstacle `Ψ ≤ 0` as a penalty `ξ/2 Σ ℓ max(0, −g_i)²`, optionally
//!   COOMM's term turning `d1` toward the axis.
//! - Lower level: the pointwise 3D statics `P(w_j; α_j) = 0` (statics_solver::spatial)
//!   and `∂w_j/∂α_j = −Q_j⁻¹ ∂P_j/∂α_j`.
//! - Gradient ([`adjoint`]): the discrete costate in position and orientation, swept from
//!   the tip (eqs. (15)–(16) in 3D), times `∂w/∂α`: exact for the discrete `J`, O(N G).
//! - Hessian ([`SpatialHessian`]): `ℓ I + Sᵀ H_ww S + D`, see [`hessian`].
//! - Optimisers ([`optimize_spatial`]): projected Newton (default, [`newton`]) and the
//!   paper's forward–backward sweep (Algorithm 1), both stopping on the planar KKT
//!   residual `‖Π(α − ∇_L J) − α‖∞`, `∇_L J = ∇J/ℓ`.
//!
//! Units are SI; costs are in m (the unit of `½ ∫ α² ds`).

pub mod adjoint;
mod forward_backward;
pub mod grasp;
pub mod grasp_plan;
pub mod hessian;
pub mod newton;
pub mod optimizer;
pub mod problem;
pub mod reach;
pub mod task;

pub use grasp::{Cylinder, SpatialGrasp, SpatialGraspDiagnostics};
pub use grasp_plan::{SpatialGraspPlan, SpatialPlanError, SpatialStage};
pub use hessian::SpatialHessian;
pub use optimizer::{
    SpatialOptimizeError, SpatialSolution, optimize_spatial, optimize_spatial_from,
    spatial_kkt_residual,
};
pub use problem::{SpatialEvaluation, SpatialProblem, SpatialProblemError};
pub use reach::{SpatialReach, TipOrientation};
pub use task::{NodeCurvature, NodeGradient, SpatialCurvatureRow, SpatialTask};
