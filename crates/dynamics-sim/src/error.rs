//! Why a simulation could not be set up or did not finish.

use muscle_energy::{ActivationError, BatchError};

/// Everything that stops a simulation, with the values that caused it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A parameter outside what the model allows.
    #[error("parameter `{field}` = {value}; allowed: {allowed}")]
    Parameter {
        /// The parameter's name.
        field: &'static str,
        /// The value given, printed.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// An input of the wrong length.
    #[error("{what}: expected {expected} entries, got {got}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// Length the arm needs.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// Activations out of range or of the wrong shape.
    #[error(transparent)]
    Activation(#[from] ActivationError),
    /// The stored energy cannot be evaluated in batch form.
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// The time step exceeds the stability limit of position Verlet for this arm.
    #[error(
        "time step {time_step:e} s is above the stability limit {limit:e} s (2/ω_max, ω_max = {max_frequency:.1} rad/s); choose Δt ≤ {limit:e} s, or allow unstable steps explicitly"
    )]
    UnstableTimeStep {
        /// The Δt asked for, s.
        time_step: f64,
        /// The estimated largest stable Δt, s.
        limit: f64,
        /// The estimated highest undamped angular frequency, rad/s.
        max_frequency: f64,
    },
    /// The state became NaN or infinite.
    #[error(
        "the simulation diverged at step {step} (t = {time:.9} s): non-finite {quantity} in element {element} (s = {s:.6} m)"
    )]
    NonFinite {
        /// Index of the step that produced it (0 = the first step).
        step: u64,
        /// Time at the end of that step, s.
        time: f64,
        /// First element touched (its strain, stress, or one of its two nodes).
        element: usize,
        /// Arc length of that element's midpoint, m.
        s: f64,
        /// What was found non-finite first.
        quantity: &'static str,
    },
    /// The spatial arm's state became NaN or infinite.
    #[error(
        "the 3D simulation diverged at step {step} (t = {time:.9} s): non-finite {quantity} at node {node} (s = {s:.6} m)"
    )]
    NonFiniteNode {
        /// Index of the step that produced it (0 = the first step).
        step: u64,
        /// Time at the end of that step, s.
        time: f64,
        /// First node touched (1 = next to the base, N = the tip).
        node: usize,
        /// Its rest arc length, m.
        s: f64,
        /// What was found non-finite first.
        quantity: &'static str,
    },
}
