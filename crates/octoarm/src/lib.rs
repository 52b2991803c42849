//! octoarm: the muscle-actuated octopus arm of Chang et al., "Controlling a CyberOctopus
//! Soft Arm with Muscle-like Actuation" (CDC 2021), as one library — read a scenario,
//! optimise the muscle activations, simulate the arm, write the results.
//!
//! It joins the five layers, each a crate of its own and re-exported here:
//! [`rod_kinematics`] (the planar Cosserat rod, eq. (1)) < [`muscle_energy`] (the stored
//! energy `W = W^e + Σ_m α_m W^m`, eqs. (5)–(7)) < [`statics_solver`] (the pointwise
//! equilibrium `P(w; α) = 0`, Proposition 3) < [`bilevel_opt`] (optimal constant
//! activations, eq. (14), with the exact adjoint) < [`dynamics_sim`] (the damped
//! Hamiltonian arm, eq. (3), that settles on the statics, Proposition 2).
//!
//! - [`scenario`]: TOML scenarios (docs/scenarios.md), every problem reported at once,
//!   read into the layers' own types with their defaults and checks.
//! - [`run`]: [`run::statics`], [`run::reach`], [`run::grasp`], [`run::workspace_map`]
//!   return typed reports; no files, no printing; an [`run::Observer`] sees progress.
//! - [`io`] (feature `io`): `summary.json`, CSV and NumPy `.npz` files, written atomically.
//! - [`figures`] (feature `figures`): SVG and PNG figures.
//! - [`compare`]: the cross-check against PyElastica.
//!
//! A numerics-only user turns the default features off
//! (`octoarm = { version = "0.1", default-features = false }`) and compiles neither
//! plotters, zip nor csv.
//!
//! ```
//! use octoarm::Scenario;
//!
//! // Two targets in turn on a coarse arm, 2 s each.
//! let scenario = Scenario::parse(
//!     r#"
//!     [arm]
//!     elements = 20
//!     [task]
//!     kind = "reach"
//!     targets = [[0.12, 0.14], [0.16, 0.06]]
//!     [simulation]
//!     dt = 1e-4
//!     final_time = 4.0
//!     "#,
//!     "two-targets.toml".as_ref(),
//! )?;
//! let report = octoarm::run::reach(&scenario)?;
//! for solution in &report.summary.solutions {
//!     // The optimal activations hold the tip within 1 mm of each target ...
//!     assert!(solution.static_tip_error.unwrap() < 1e-3);
//! }
//! // ... and the simulated arm settles there, its energy never rising.
//! let simulation = report.summary.simulation.as_ref().unwrap();
//! assert!(simulation.settled_tip_error.iter().all(|e| *e < 1e-3));
//! assert!(simulation.energy_monotone.iter().all(|m| *m));
//! # Ok::<(), octoarm::Error>(())
//! ```

pub mod compare;
mod error;
#[cfg(feature = "figures")]
pub mod figures;
#[cfg(feature = "io")]
pub mod io;
pub mod run;
pub mod scenario;

pub use error::Error;
pub use scenario::Scenario;

pub use bilevel_opt;
pub use dynamics_sim;
pub use muscle_energy;
pub use rod_kinematics;
pub use statics_solver;
