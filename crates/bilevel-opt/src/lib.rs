//! bilevel-opt: the upper level of the paper's bilevel problem — optimal constant muscle
//! activations `α` for a task, with the exact adjoint gradient and two optimisers.
//!
//! Paper (Chang et al., CDC 2021), Sec. IV-B.2–3, Algorithm 1, Appendix B; docs/model.md (Upper level).
//!
//! - Lower level (eq. (13), [`statics_solver`]): `P(w_α; α) = 0` pointwise, kinematics
//!   (eq. (1)) integrated from the clamped base.
//! - Upper level (eq. (14)), discretised on the mesh of docs/model.md (Discretisation):
//!   `J(α) = ½ Σ_j ℓ Σ_m α_mj² + T(q_0, …, q_N)` over `0 ≤ α ≤ 1`, with the task cost
//!   `T` a value of [`Task`]: [`Reach`] `T = μ_tip ½ |r* − r_N|²`; [`Grasp`]
//!   `T = Σ_i ℓ μ_grasp(s_i) Φ_grasp(q_i)` plus the obstacle `Ψ ≤ 0` as a penalty (the
//!   paper's augmented state, [`Obstacle`]).
//! - Gradient ([`adjoint`]): the discrete costate sweep (Appendix B, eqs. (15)–(16)) times the
//!   pointwise sensitivity `∂w/∂α = −Q⁻¹ ∂P/∂α`: exact for the discrete `J`, O(N).
//! - Optimisers ([`optimizer`]): projected Newton with an active set on the Hessian of
//!   [`hessian`] (default) and
//!   the paper's forward–backward sweep (Algorithm 1), both stopping on the KKT residual
//!   `‖Π_[0,1](α − ∇_L J) − α‖∞` with `∇_L J = ∇J/ℓ`.
//! - Many targets ([`sweep_reach`]): a row of reach targets, each warm-started from its
//!   neighbour's optimum and retried past the mirror-symmetric saddle.
//!
//! Units are SI; costs are in m (the unit of `½ ∫ α² ds`).
//!
//! ```
//! use bilevel_opt::{OptimizerOptions, Problem, Reach, optimize};
//! use muscle_energy::{MuscleParameters, StoredEnergy};
//! use rod_kinematics::Arm;
//!
//! let arm = Arm { elements: 20, ..Arm::default() };
//! let energy = StoredEnergy::octopus(arm, &MuscleParameters::default()).unwrap();
//! let problem = Problem::new(energy, Reach::paper([0.12, 0.14]).unwrap()).unwrap();
//! let sol = optimize(&problem, &OptimizerOptions::default()).unwrap();
//! assert!(sol.report.converged);
//! ```

pub mod adjoint;
pub mod grasp;
pub mod grasp_plan;
pub mod hessian;
pub mod optimizer;
pub mod problem;
pub mod reach;
pub mod spatial;
pub mod sweep;
pub mod task;

pub use grasp::{Disc, Grasp, GraspDiagnostics, Obstacle};
pub use grasp_plan::{GraspPlan, PlanError, PlanOptions, Stage};
pub use hessian::HessianOperator;
pub use optimizer::{
    CancelFlag, Method, OptimizeError, OptimizerOptions, Report, Solution, UnknownMethod,
    default_starts, kkt_residual, optimize, optimize_from, optimize_from_starts, optimize_near,
};
pub use problem::{Cost, Evaluation, Problem};
pub use reach::Reach;
pub use sweep::{Sweep, SweepError, optimize_reach, sweep_reach};
pub use task::{CurvatureRow, Task, TaskError, TaskSum};
