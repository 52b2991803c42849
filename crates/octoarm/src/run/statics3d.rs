//! The spatial arm's equilibrium for the activations of a 3D statics scenario: one 6×6
//! Newton solve per element, the shape integrated from the clamped base.

use crate::Error;
use crate::scenario::SpatialScenario;
use muscle_energy::spatial::{FibreLaw, GroupKind, MuscleGroup, SpatialEnergy, TransverseLaw};
use rod_kinematics::spatial::SpatialArm;
use serde::Serialize;
use statics_solver::spatial::{SpatialEquilibrium, solve_spatial};
use std::collections::BTreeMap;
use std::time::Instant;

/// What `summary.json` of a 3D statics run holds.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialStaticsSummary {
    /// Tip position `[x, y, z]`, m.
    pub tip: [f64; 3],
    /// Tip orientation, the unit quaternion `[w, x, y, z]` of the director frame
    /// (`d_k = q e_k`).
    pub tip_quaternion: [f64; 4],
    /// Tip directors, rows `d1, d2, d3` (lab components).
    pub tip_directors: [[f64; 3]; 3],
    /// Every nodal position `[x, y, z]` (m), base first (N + 1 rows).
    pub nodes: Vec<[f64; 3]>,
    /// Every nodal orientation `[w, x, y, z]`, base first (N + 1 rows).
    pub node_quaternions: Vec<[f64; 4]>,
    /// Largest `|P|` component over the elements (N or N·m).
    pub max_residual: f64,
    /// Length of the deformed centreline, m.
    pub arm_length: f64,
    /// Elements where `Q` is not positive definite (Proposition 2 fails there).
    pub indefinite_elements: Vec<usize>,
    /// Newton iterations summed over the elements.
    pub newton_iterations: usize,
    /// Wall time of the solve, s.
    pub seconds: f64,
    /// Activations used, per group (N values each).
    pub activations: BTreeMap<&'static str, Vec<f64>>,
    /// The model parameters used.
    pub parameters: SpatialParameters,
}

/// The spatial model a run used (echoed into its summary).
#[derive(Clone, Debug, Serialize)]
pub struct SpatialParameters {
    /// Always 3.
    pub dimension: u8,
    /// `[arm] preset`.
    pub preset: &'static str,
    /// The arm (SI).
    pub arm: SpatialArm,
    /// The muscle groups, in activation order.
    pub groups: Vec<GroupParameters>,
}

/// One muscle group as the summary echoes it.
#[derive(Clone, Debug, Serialize)]
pub struct GroupParameters {
    /// Its activation key.
    pub name: &'static str,
    /// `"transverse"`, `"longitudinal"` or `"oblique"`.
    pub kind: &'static str,
    /// Maximum stress, Pa.
    pub max_stress: f64,
    /// Area of each fibre as a fraction of the section area.
    pub area_fraction: f64,
    /// Angle of each fibre around the section from `d1` toward `d2`, rad (empty for TM).
    pub angles: Vec<f64>,
    /// Radial offset as a fraction of the local radius (0 for TM).
    pub offset_fraction: f64,
    /// Signed turns over the rest length (positive: right-handed; 0: longitudinal).
    pub turns: f64,
    /// `"exact"` (COOMM's stretch) or `"linear"` (the seed paper's).
    pub law: &'static str,
}

impl GroupParameters {
    pub(crate) fn of(group: &MuscleGroup) -> Self {
        let (kind, angles, offset_fraction, turns, law) = match &group.kind {
            GroupKind::Transverse { law } => (
                "transverse",
                Vec::new(),
                0.0,
                0.0,
                match law {
                    TransverseLaw::Exact => "exact",
                    TransverseLaw::Linear => "linear",
                },
            ),
            GroupKind::Helical { angles, offset_fraction, turns, law } => (
                if *turns == 0.0 { "longitudinal" } else { "oblique" },
                angles.clone(),
                *offset_fraction,
                *turns,
                match law {
                    FibreLaw::Exact => "exact",
                    FibreLaw::Linear => "linear",
                },
            ),
        };
        Self {
            name: group.name,
            kind,
            max_stress: group.max_stress,
            area_fraction: group.area_fraction,
            angles,
            offset_fraction,
            turns,
            law,
        }
    }
}

/// A 3D statics run: the summary, and the equilibrium and energy it came from (for
/// figures).
#[derive(Clone, Debug)]
pub struct SpatialStaticsReport {
    /// What `summary.json` holds.
    pub summary: SpatialStaticsSummary,
    /// The equilibrium.
    pub equilibrium: SpatialEquilibrium,
    /// The stored energy solved.
    pub energy: SpatialEnergy,
}

/// Solves the 3D statics scenario `scenario`.
pub fn statics3d(scenario: &SpatialScenario) -> Result<SpatialStaticsReport, Error> {
    let energy = scenario.energy()?;
    let activations = &scenario.activations;
    let start = Instant::now();
    let eq = solve_spatial(&energy, activations)?;
    let seconds = start.elapsed().as_secs_f64();
    let tip = eq.tip();
    let directors = tip.directors();
    let summary = SpatialStaticsSummary {
        tip: tip.position.into(),
        tip_quaternion: tip.quaternion_wxyz(),
        tip_directors: std::array::from_fn(|k| std::array::from_fn(|c| directors[(k, c)])),
        nodes: eq.poses.iter().map(|p| p.position.into()).collect(),
        node_quaternions: eq.poses.iter().map(|p| p.quaternion_wxyz()).collect(),
        max_residual: eq.max_residual(),
        arm_length: eq.arm_length(),
        indefinite_elements: eq.indefinite_elements.clone(),
        newton_iterations: eq.iterations,
        seconds,
        activations: energy
            .groups()
            .iter()
            .enumerate()
            .map(|(g, group)| (group.name, activations.profile(g)))
            .collect(),
        parameters: SpatialParameters {
            dimension: 3,
            preset: scenario.preset.name(),
            arm: scenario.arm.clone(),
            groups: energy.groups().iter().map(GroupParameters::of).collect(),
        },
    };
    Ok(SpatialStaticsReport { summary, equilibrium: eq, energy })
}
