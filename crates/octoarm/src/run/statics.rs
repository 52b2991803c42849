//! The arm's equilibrium for the activations of a statics scenario (Proposition 3).

use crate::Error;
use crate::scenario::{Scenario, Task};
use muscle_energy::{MUSCLE_NAMES, MuscleParameters, StoredEnergy};
use rod_kinematics::{Arm, Pose};
use serde::Serialize;
use std::time::Instant;

/// What `summary.json` of a statics run holds.
#[derive(Clone, Debug, Serialize)]
pub struct StaticsSummary {
    /// Tip pose `[x, y, θ]` (m, m, rad).
    pub tip: [f64; 3],
    /// Every nodal pose `[x, y, θ]`, base first (N + 1 rows).
    pub nodes: Vec<[f64; 3]>,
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
    /// Activations used, per muscle (N values each).
    pub activations: std::collections::BTreeMap<&'static str, Vec<f64>>,
    /// The model parameters used.
    pub parameters: Parameters,
}

/// The model parameters a run used (echoed into every summary).
#[derive(Clone, Debug, Serialize)]
pub struct Parameters {
    /// The arm (SI).
    pub arm: Arm,
    /// Muscle maximum stresses, Pa.
    pub muscles: MuscleParameters,
}

/// The pose as `[x, y, θ]`.
pub fn pose_array(p: &Pose) -> [f64; 3] {
    [p.x, p.y, p.theta]
}

/// Solves the statics scenario `scenario`.
pub fn statics(scenario: &Scenario) -> Result<StaticsSummary, Error> {
    let Task::Statics { activations } = &scenario.task else {
        return Err(Error::WrongTask {
            file: scenario.source.clone(),
            expected: "statics",
            found: scenario.task.kind(),
        });
    };
    let energy = StoredEnergy::octopus(scenario.arm.clone(), &scenario.muscles)?;
    let start = Instant::now();
    let eq = statics_solver::solve(&energy, activations)?;
    let seconds = start.elapsed().as_secs_f64();
    Ok(StaticsSummary {
        tip: pose_array(&eq.tip()),
        nodes: eq.poses.iter().map(pose_array).collect(),
        max_residual: eq.max_residual(),
        arm_length: eq.arm_length(),
        indefinite_elements: eq.indefinite_elements.clone(),
        newton_iterations: eq.iterations,
        seconds,
        activations: MUSCLE_NAMES
            .iter()
            .enumerate()
            .map(|(m, n)| (*n, activations.profile(m)))
            .collect(),
        parameters: Parameters { arm: scenario.arm.clone(), muscles: scenario.muscles },
    })
}
