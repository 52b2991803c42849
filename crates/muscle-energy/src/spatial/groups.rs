//! The muscle groups of the spatial arm and the two presets, `coomm` and `cdc2021`.

use super::curve::SpatialCurve;
use rod_kinematics::spatial::SpatialArm;
use std::f64::consts::{FRAC_PI_2, PI};

/// How a fibre's stretch follows the strains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FibreLaw {
    /// COOMM's: `z = |ν + κ × x + ∂s x| / z°`, `z°` the straight rest arm's value.
    Exact,
    /// The seed paper's linearisation: `z = ν3 + (κ × x)₃`.
    Linear,
}

/// How the transverse muscle's stretch follows the strains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransverseLaw {
    /// COOMM's: `z = |ν|^(−1/2)` (the section shrinks as the arm lengthens).
    Exact,
    /// The seed paper's linearisation: `z = 2 − ν3`.
    Linear,
}

/// The fibres of a group.
#[derive(Clone, Debug, PartialEq)]
pub enum GroupKind {
    /// One fibre on the centreline squeezing the section.
    Transverse {
        /// Its stretch law.
        law: TransverseLaw,
    },
    /// Fibres at `x = offset φ (cos ψ, sin ψ, 0)` in the section, `ψ = θ₀ + 2π turns s/L0`
    /// (ψ from `d1` toward `d2`): longitudinal with `turns = 0`, oblique (helical)
    /// otherwise, right-handed for `turns > 0`.
    Helical {
        /// `θ₀` of each fibre, rad.
        angles: Vec<f64>,
        /// Radial offset as a fraction of the local radius `φ`.
        offset_fraction: f64,
        /// Signed turns of the helix over the rest length (0: longitudinal).
        turns: f64,
        /// Stretch law.
        law: FibreLaw,
    },
}

/// A muscle group: fibres sharing one activation field.
#[derive(Clone, Debug, PartialEq)]
pub struct MuscleGroup {
    /// Name in scenario and output files (`"tm"`, `"lm1"`, …).
    pub name: &'static str,
    /// Maximum stress `σ`, Pa.
    pub max_stress: f64,
    /// Area of each fibre as a fraction of the local section area `A`.
    pub area_fraction: f64,
    /// Force–length curve.
    pub curve: SpatialCurve,
    /// Where the fibres run and how they stretch.
    pub kind: GroupKind,
}

/// Names of the longitudinal groups, fibres at `θ₀ = 0°, 90°, 180°, 270°` from `d1`
/// (`lm2`, at `+d2`, is the planar LM_t and `lm4` LM_b).
pub const LM_NAMES: [&str; 4] = ["lm1", "lm2", "lm3", "lm4"];

/// A parameter set of the spatial arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// COOMM's journal arm: TM, LM1–LM4, OM right and left, COOMM's fibre laws.
    Coomm,
    /// The seed paper's parameters and linear fibre laws: TM and LM1–LM4, no OM.
    Cdc2021,
}

/// A preset name that is not one of [`Preset::NAMES`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("preset `{0}` is unknown; allowed: \"coomm\" or \"cdc2021\"")]
pub struct UnknownPreset(pub String);

impl Preset {
    /// The names presets go by in scenario files.
    pub const NAMES: [&str; 2] = ["coomm", "cdc2021"];

    /// The preset called `name`.
    pub fn from_name(name: &str) -> Result<Self, UnknownPreset> {
        match name {
            "coomm" => Ok(Self::Coomm),
            "cdc2021" => Ok(Self::Cdc2021),
            other => Err(UnknownPreset(other.to_string())),
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Coomm => "coomm",
            Self::Cdc2021 => "cdc2021",
        }
    }

    /// The arm's geometry and material.
    pub fn arm(self) -> SpatialArm {
        match self {
            Self::Coomm => SpatialArm::coomm(),
            Self::Cdc2021 => SpatialArm::cdc2021(),
        }
    }

    /// The muscle groups, in activation order.
    pub fn groups(self) -> Vec<MuscleGroup> {
        match self {
            Self::Coomm => coomm_groups(),
            Self::Cdc2021 => cdc2021_groups(),
        }
    }
}

fn longitudinal(
    k: usize,
    max_stress: f64,
    area: f64,
    offset: f64,
    law: FibreLaw,
    curve: SpatialCurve,
) -> MuscleGroup {
    MuscleGroup {
        name: LM_NAMES[k],
        max_stress,
        area_fraction: area,
        curve,
        kind: GroupKind::Helical {
            angles: vec![k as f64 * FRAC_PI_2],
            offset_fraction: offset,
            turns: 0.0,
            law,
        },
    }
}

/// COOMM's journal arm: TM (15 kPa, area (0.0045² − 0.002²)/0.012² of A), LM1–LM4
/// (10 kPa, A/16, offset 0.625 φ), OM right/left (100 kPa, four fibres of A/256 at
/// 90° steps, offset 0.9375 φ, 6 turns).
fn coomm_groups() -> Vec<MuscleGroup> {
    let curve = SpatialCurve::coomm();
    let oblique = |name, turns: f64| MuscleGroup {
        name,
        max_stress: 100e3,
        area_fraction: 1.0 / 256.0,
        curve,
        kind: GroupKind::Helical {
            angles: (0..4).map(|m| m as f64 * FRAC_PI_2).collect(),
            offset_fraction: 0.9375,
            turns,
            law: FibreLaw::Exact,
        },
    };
    let mut groups = vec![MuscleGroup {
        name: "tm",
        max_stress: 15e3,
        area_fraction: (0.0045f64.powi(2) - 0.002f64.powi(2)) / 0.012f64.powi(2),
        curve,
        kind: GroupKind::Transverse { law: TransverseLaw::Exact },
    }];
    groups.extend((0..4).map(|k| longitudinal(k, 10e3, 1.0 / 16.0, 0.625, FibreLaw::Exact, curve)));
    groups.push(oblique("om_right", 6.0));
    groups.push(oblique("om_left", -6.0));
    groups
}

/// The seed paper's Table II in 3D: TM (13.26 kPa, A/12, `z = 2 − ν3`) and four LM
/// (19.89 kPa, A/9, offset 2/3 φ, `z = ν3 + (κ × x)₃`).
fn cdc2021_groups() -> Vec<MuscleGroup> {
    let curve = SpatialCurve::cdc2021();
    let mut groups = vec![MuscleGroup {
        name: "tm",
        max_stress: 13_260.0,
        area_fraction: 1.0 / 12.0,
        curve,
        kind: GroupKind::Transverse { law: TransverseLaw::Linear },
    }];
    groups.extend(
        (0..4).map(|k| longitudinal(k, 19_890.0, 1.0 / 9.0, 2.0 / 3.0, FibreLaw::Linear, curve)),
    );
    groups
}

/// `2π turns / L0`: the rate `ψ'` (rad/m) of a helix of `turns` over `length` (m).
pub(crate) fn helix_rate(turns: f64, length: f64) -> f64 {
    2.0 * PI * turns / length
}
