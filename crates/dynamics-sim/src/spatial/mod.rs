//! The damped Hamiltonian arm in space (docs/model.md, "Dynamics in 3D"), on exactly the
//! discrete energy the 3D statics minimises.
//!
//! - State: nodal positions `r_i`, director quaternions `q_i` (`d_k = q_i e_k`, as the
//!   statics store them), velocities `ṙ_i` and material angular velocities `ω_i`
//!   (`q̇ = ½ q ω`), node 0 clamped.
//! - Eq. (3) in 3D: `m_i r̈_i = −∂V_h/∂r_i − D ṙ_i`,
//!   `J_i ω̇_i = J_i ω_i × ω_i − ∂V_h/∂θ_i − D ω_i`, `V_h = Σ_j ℓ W(w_j; u_j)` with `W`
//!   from muscle-energy's spatial stored energy, lumped masses `ρAℓ` and inertias
//!   `ρℓ diag(I, I, 2I)` ([`SpatialMass`]); `∂V_h/∂θ_i` through the SO(3) variations of
//!   the midpoint scheme (module `forces`).
//! - Prop. 2: with `u ≡ α` constant, `dH/dt = −q̇ᵀ D q̇ − (drag power) ≤ 0`, and the arm
//!   settles on the 3D statics' equilibrium `P(w_j; α_j) = 0`.
//! - Integrator: Lie-group position Verlet whose rotational drift is the exact free
//!   rotation of each node, with the exact damped kick ([`SpatialSimulator`]); damping
//!   mass-proportional, `c = 6 s⁻¹` by default or COOMM's rates
//!   ([`SpatialDamping::coomm`]); COOMM's water drag optional ([`Drag`]).
//! - [`SpatialStability`] bounds the stable `Δt` about the initial state, and a larger one
//!   is refused.

mod batch;
mod contact;
mod environment;
mod forces;
mod integrator;
mod lanes;
mod recorder;
pub mod stability;
mod state;

pub use batch::{SpatialJob, run_spatial_batch};
pub use contact::SpatialObstacle;
pub use environment::{Drag, SpatialDamping};
pub use integrator::{SpatialParameters, SpatialSimulator};
pub use recorder::{SpatialProbe, SpatialRecording, SpatialSample};
pub use stability::SpatialStability;
pub use state::{SpatialMass, SpatialState, SpatialVelocity};
