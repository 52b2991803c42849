//! Muscles (Sec. III-A–D, Table II): each maps a cross-section to a [`Fiber`].

use crate::force_length::ForceLength;
use nalgebra::Vector3;
use rod_kinematics::{Section, Strain};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// Index of the top longitudinal muscle LM_t in [`octopus_muscles`].
pub const LM_TOP: usize = 0;
/// Index of the bottom longitudinal muscle LM_b in [`octopus_muscles`].
pub const LM_BOTTOM: usize = 1;
/// Index of the transverse muscle TM in [`octopus_muscles`].
pub const TM: usize = 2;
/// Names of [`octopus_muscles`], in order, as used in scenario and output files.
pub const MUSCLE_NAMES: [&str; 3] = ["lm_top", "lm_bottom", "tm"];

/// One muscle in one cross-section: fibre stretch `ν^m = offset + gradient · w`
/// (affine in the strains, as every muscle of Table II), force capacity
/// `n^m_max A^m` (N) and force–length curve. Its stored energy is
/// `W^m(w) = capacity · F_l(ν^m(w))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fiber {
    /// `ν^m` at `w = 0`.
    pub offset: f64,
    /// `∂ν^m/∂w` (the `κ` entry is the muscle's signed lever arm, m).
    pub gradient: Vector3<f64>,
    /// `n^m_max A^m`, N.
    pub capacity: f64,
    /// `f_l` of this muscle.
    pub curve: ForceLength,
}

impl Fiber {
    /// Fibre stretch `ν^m(w)`.
    #[inline]
    pub fn stretch(&self, w: &Strain) -> f64 {
        self.offset + self.gradient.x * w.nu1 + self.gradient.y * w.nu2 + self.gradient.z * w.kappa
    }

    /// Tension `|n^m| = capacity · f_l(ν^m)` at full activation, N (eq. (5) with u = 1).
    #[inline]
    pub fn tension(&self, w: &Strain) -> f64 {
        self.capacity * self.curve.force(self.stretch(w))
    }
}

/// A muscle of the arm. Adding a muscle is one new implementation of this trait.
pub trait Muscle: Send + Sync + Debug {
    /// Short name used in files (`"lm_top"`, ...).
    fn name(&self) -> &str;
    /// This muscle's fibre in `section`.
    fn fiber(&self, section: &Section) -> Fiber;
}

/// Which side of the centreline a longitudinal muscle runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    /// `+φ_LM b`: contracting it bends the arm toward `+y` (κ > 0).
    Top,
    /// `−φ_LM b`.
    Bottom,
}

/// A longitudinal muscle at `±φ_LM b`, `φ_LM = lever_fraction · φ`:
/// `ν^LM = ν1 ∓ φ_LM κ`, `A^LM = area_fraction · A`.
#[derive(Clone, Debug, PartialEq)]
pub struct Longitudinal {
    /// Top or bottom.
    pub side: Side,
    /// `n^LM_max`, Pa.
    pub max_stress: f64,
    /// `A^LM / A` (Table II: 1/9).
    pub area_fraction: f64,
    /// `φ_LM / φ` (Table II: 2/3).
    pub lever_fraction: f64,
    /// Force–length curve.
    pub curve: ForceLength,
}

impl Longitudinal {
    /// Table II's longitudinal muscle on `side` with maximum stress `max_stress` (Pa).
    pub fn table_ii(side: Side, max_stress: f64) -> Self {
        Self {
            side,
            max_stress,
            area_fraction: 1.0 / 9.0,
            lever_fraction: 2.0 / 3.0,
            curve: ForceLength::hill_cubic(),
        }
    }

    /// Signed offset of the muscle from the centreline along `b`, m (`+φ_LM` on top).
    pub fn lever(&self, section: &Section) -> f64 {
        let d = self.lever_fraction * section.radius;
        match self.side {
            Side::Top => d,
            Side::Bottom => -d,
        }
    }
}

impl Muscle for Longitudinal {
    fn name(&self) -> &str {
        match self.side {
            Side::Top => MUSCLE_NAMES[LM_TOP],
            Side::Bottom => MUSCLE_NAMES[LM_BOTTOM],
        }
    }

    fn fiber(&self, section: &Section) -> Fiber {
        Fiber {
            offset: 0.0,
            gradient: Vector3::new(1.0, 0.0, -self.lever(section)),
            capacity: self.max_stress * self.area_fraction * section.area,
            curve: self.curve,
        }
    }
}

/// The transverse muscle around the nerve cord: `ν^TM = 2 − ν1` (the paper's
/// linearisation of `1/ν1`), `A^TM = area_fraction · A`, no lever.
#[derive(Clone, Debug, PartialEq)]
pub struct Transverse {
    /// `n^TM_max`, Pa.
    pub max_stress: f64,
    /// `A^TM / A` (Table II: 1/12).
    pub area_fraction: f64,
    /// Force–length curve.
    pub curve: ForceLength,
}

impl Transverse {
    /// Table II's transverse muscle with maximum stress `max_stress` (Pa).
    pub fn table_ii(max_stress: f64) -> Self {
        Self { max_stress, area_fraction: 1.0 / 12.0, curve: ForceLength::hill_cubic() }
    }
}

impl Muscle for Transverse {
    fn name(&self) -> &str {
        MUSCLE_NAMES[TM]
    }

    fn fiber(&self, section: &Section) -> Fiber {
        Fiber {
            offset: 2.0,
            gradient: Vector3::new(-1.0, 0.0, 0.0),
            capacity: self.max_stress * self.area_fraction * section.area,
            curve: self.curve,
        }
    }
}

/// Maximum stresses of the paper's muscles (Table II), Pa.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MuscleParameters {
    /// `n^LM_max`, Pa (19.89 kPa).
    pub lm_max_stress: f64,
    /// `n^TM_max`, Pa (13.26 kPa).
    pub tm_max_stress: f64,
}

impl Default for MuscleParameters {
    fn default() -> Self {
        Self { lm_max_stress: 19_890.0, tm_max_stress: 13_260.0 }
    }
}

/// The paper's three muscles, in the order [`LM_TOP`], [`LM_BOTTOM`], [`TM`].
pub fn octopus_muscles(p: &MuscleParameters) -> Vec<Box<dyn Muscle>> {
    vec![
        Box::new(Longitudinal::table_ii(Side::Top, p.lm_max_stress)),
        Box::new(Longitudinal::table_ii(Side::Bottom, p.lm_max_stress)),
        Box::new(Transverse::table_ii(p.tm_max_stress)),
    ]
}
