//! dynamics-sim: the damped Hamiltonian arm of Chang et al. (CDC 2021) under
//! muscle activations that may change while it moves, on the discrete energy the statics
//! uses.
//!
//! - Eq. (3): `q̇ = M⁻¹p`, `ṗ = −∂V_h/∂q − D M⁻¹p`, with
//!   `V_h(q; u) = Σ_j ℓ W(w_j(q); u_j)` (eq. (7), docs/model.md), `W` from muscle-energy and
//!   the element strains `w_j(q)` of the midpoint scheme: nodes `i = 0..=N`, base clamped,
//!   `θ̄_j = (θ_j + θ_{j+1})/2`, `κ_j = (θ_{j+1} − θ_j)/ℓ`,
//!   `(ν1, ν2)_j = R(θ̄_j)ᵀ (r_{j+1} − r_j)/ℓ`; lumped masses `ρAℓ`, inertias `ρIℓ`.
//! - Prop. 2 (energy shaping): with `u ≡ α` constant, `H = T + V_h(α)` has
//!   `dH/dt = −q̇ᵀ D q̇ ≤ 0` and the arm settles on the minimiser of `V_h(α)`, which is
//!   exactly the statics solution (`P(w_j; α_j) = 0` in every element).
//! - Damping `D` (docs/model.md, Dynamics): mass-proportional `c M`, `c = 6 s⁻¹` by default, or the
//!   paper's per-length `γ`; integrated exactly with the force over each step,
//!   `v ← e^(−λΔt) v + (1 − e^(−λΔt))/λ · f/m`, inside position Verlet.
//!
//! Forces are the exact gradient of `V_h` (module `forces`), evaluated through
//! [`muscle_energy::StressBatch`]; [`stability`] bounds the largest stable `Δt` once, for
//! every activation in `[0, 1]`, and a larger one is refused; [`Recording`] keeps `H`, its
//! parts, the tip and the shape.
//!
//! Activations follow a [`Schedule`] (constant pieces, optional ramps), or change while the
//! arm moves: [`Simulator::set_activations`] (`O(M·N)`, no new estimate) or a
//! [`Controller`] asked every `k` steps ([`Simulator::run_controlled`]); a schedule is the
//! same mechanism at its switch steps. Between changes `u` is constant and Prop. 2 holds:
//! [`Recording::monotonicity`] checks `H` within each constant interval.
//! An optional rigid disc ([`Obstacle`]) acts through a penalty potential added to `V_h`.
//!
//! ```no_run
//! use dynamics_sim::{Parameters, RecordOptions, Recording, Sampling, Schedule, Simulator};
//! use muscle_energy::{Activations, MuscleParameters, StoredEnergy};
//! use rod_kinematics::Arm;
//!
//! let energy = StoredEnergy::octopus(Arm::default(), &MuscleParameters::default())?;
//! let a = |u: [f64; 3]| Activations::uniform(&u, 100);
//! let mut schedule = Schedule::constant(a([0.3, 0.0, 0.1])?);
//! schedule.switch_to(2.0, a([0.0, 0.2, 0.0])?, 0.0)?.switch_to(4.0, a([0.1, 0.0, 0.5])?, 0.0)?;
//! let mut probe_times = schedule.switch_times(); // the state just before each switch
//! probe_times.push(6.0);
//! let params = Parameters { time_step: 1e-5, ..Parameters::default() };
//! let mut sim = Simulator::new(&energy, schedule, params)?; // refuses an unstable Δt
//! let mut rec =
//!     Recording::new(RecordOptions { sampling: Sampling::Rate(100.0), shape: true, probe_times });
//! sim.run_until(6.0, &mut rec)?;
//! for p in &rec.probes {
//!     println!("t = {} s: tip {:?}, H = {} J", p.time, p.tip, p.energy.total());
//! }
//! let h: Vec<f64> = rec.hamiltonian(); // one per sample, 100 per second
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod batch;
mod contact;
mod controller;
mod damping;
mod error;
mod fma;
mod forces;
mod integrator;
mod recorder;
mod schedule;
pub mod spatial;
pub mod stability;
mod state;
mod trig;

pub use batch::{Job, run_batch};
pub use contact::Obstacle;
pub use controller::Controller;
pub use damping::Damping;
pub use error::SimError;
pub use integrator::{Parameters, Progress, RunStatus, Simulator};
pub use recorder::{Energy, PieceMonotonicity, Probe, RecordOptions, Recording, Sample, Sampling};
pub use schedule::{Piece, Schedule, Segment};
pub use stability::StabilityEstimate;
pub use state::{LumpedMass, NodeVelocity, State};
