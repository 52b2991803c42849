//! Stored-energy functions of the arm: elastic tissue plus activated muscles.
//!
//! Paper (Chang et al., CDC 2021), Sec. III and Table II; docs/model.md (Stored energy).
//!
//! - Elastic: `W^e(w) = ½ (EA (ν1 − 1)² + GA ν2² + EI κ²)` (the integrand of eq. (2)).
//! - Muscle `m`: `W^m(w) = n^m_max A^m F_l(ν^m(w))`, `F_l' = f_l` (Proposition 1, eq. (6)),
//!   with the Hill force–length curve `f_l` ([`ForceLength`]) and the fibre stretches of
//!   Table II: `ν^{LM_t} = ν1 − φ_LM κ`, `ν^{LM_b} = ν1 + φ_LM κ`, `ν^{TM} = 2 − ν1`.
//! - Total: `W(w; u) = W^e(w) + Σ_m u^m W^m(w)` (eq. (7)), its gradient
//!   `P = ∂W/∂w` (internal force and couple) and Hessian `Q = ∂²W/∂w²` (Definition 2),
//!   and `∂P/∂u^m = ∂W^m/∂w` for the upper level.
//!
//! A muscle is a value implementing [`Muscle`]: it maps a cross-section to a [`Fiber`]
//! (an affine fibre stretch, a force capacity `n_max A^m` and a force–length curve).
//! Everything else is generic over the muscles an arm carries. [`StressBatch`] evaluates
//! `P` of all elements at once in structure-of-arrays form for the dynamics' hot loop,
//! with the same arithmetic as [`ElementEnergy::stress`]; [`ElementLanes`] evaluates `W`,
//! `P` and `Q` of several elements at once, one per SIMD lane, bit for bit the scalar law.
//!
//! [`spatial`] holds the 3D arm's stored energy: fibres at an angle and offset in the
//! section (longitudinal, transverse, oblique), `P ∈ R⁶`, `Q ∈ R⁶ˣ⁶`, and the presets
//! `coomm` and `cdc2021` (docs/model.md, "The arm in 3D").

pub mod activation;
pub mod batch;
pub mod elastic;
pub mod force_length;
pub mod lanes;
pub mod muscle;
pub mod spatial;
pub mod stored_energy;

pub use activation::{ActivationError, Activations};
pub use batch::{BatchError, StrainColumns, StressBatch, StressColumns};
pub use elastic::ElasticStiffness;
pub use force_length::{CurveError, ForceLength};
pub use lanes::{ElementLanes, StiffnessLanes, StrainLanes, StressLanes};
pub use muscle::{
    Fiber, LM_BOTTOM, LM_TOP, Longitudinal, MUSCLE_NAMES, Muscle, MuscleParameters, Side, TM,
    Transverse, octopus_muscles,
};
pub use stored_energy::{ElementEnergy, StoredEnergy};
