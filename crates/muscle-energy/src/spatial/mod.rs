//! Stored energy of the spatial arm (docs/model.md, "The arm in 3D").
//!
//! - Elastic: `Wᵉ = ½ (ν − e3)ᵀ S (ν − e3) + ½ κᵀ B κ`, `S = diag(α_c G A, α_c G A, E A)`,
//!   `B = diag(E I, E I, G J)`.
//! - Fibres at `x = ρ φ (cos ψ, sin ψ, 0)` in the section (ψ from `d1` toward `d2`,
//!   `ψ = θ₀ + 2π turns s/L0`), stretch `z = |ν + κ × x + ∂s x| / z°`, stored energy
//!   `W_m = σ A_m z° F_l(z)` with `F_l' = f_l`, so that `n_m = σ A_m f_l(z) t` and
//!   `m_m = x × n_m` (Proposition 1 in 3D). Area and offset are held at their rest values
//!   so that the loads are the exact gradient of one stored energy.
//! - Transverse: `z = |ν|^(−1/2)`, `W_TM = 2 σ A_TM ∫₁^z f_l(ζ) ζ⁻³ dζ`.
//! - Total `W(w; u) = Wᵉ + Σ_g u_g W_g`, `P = ∂W/∂w ∈ R⁶`, `Q = ∂²W/∂w² ∈ R⁶ˣ⁶`,
//!   `∂P/∂u_g = ∂W_g/∂w`.
//!
//! Two presets ([`Preset`]): `coomm` (COOMM's journal arm: TM, LM1–LM4, OM right and
//! left) and `cdc2021` (the seed paper's parameters and linear fibre laws, four LM, no
//! OM), whose `lm2`, `lm4`, `tm` reproduce the planar arm's LM_t, LM_b and TM.

pub mod chunk;
pub mod curve;
pub mod element_lanes;
pub mod fibre;
pub mod groups;
pub mod simd;
pub mod stored_energy;

pub use chunk::FibreChunk;
pub use curve::SpatialCurve;
pub use element_lanes::{
    SpatialLanes, SpatialStiffnessLanes, SpatialStrainLanes, SpatialStressLanes, upper_index,
};
pub use fibre::{Fibre, FibreGeometry};
pub use groups::{
    FibreLaw, GroupKind, LM_NAMES, MuscleGroup, Preset, TransverseLaw, UnknownPreset,
};
pub use stored_energy::{SpatialElement, SpatialEnergy, SpatialStiffness, symmetric};
