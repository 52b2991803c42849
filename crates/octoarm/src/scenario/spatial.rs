//! Spatial scenarios: `[arm] dimension = 3`, a `preset` (`"coomm"`, the default, or
//! `"cdc2021"`) whose arm any `[arm]` key overrides one value of, and `[activations]` keyed
//! by the preset's muscle groups (`tm`, `lm1`…`lm4`, `om_right`, `om_left`), each a number
//! or an array of N, in [0, 1].
//!
//! - `[task] kind = "statics"` (the default): the equilibrium for `[activations]`.
//! - `[task] kind = "simulate"`: the damped arm from rest under `[activations]` from
//!   `t = 0`, then each `[[switch]]` (`at`, s; `ramp`, s; activation keys, unnamed groups
//!   0) in turn; `[simulation]` (`dt`, `final_time`, `record_fps`,
//!   `allow_unstable_time_step`), `[damping]` (`model` = `"mass-proportional"` with `rate`,
//!   1/s, or `"coomm"`) and `[environment] drag` (`"none"` or `"coomm"`).
//!
//! The planar `[muscles]` and `[optimizer]` are refused, and the simulation's sections
//! outside `kind = "simulate"`.

use super::reader::{Problems, Section, show};
use super::{ScenarioError, Simulation, read_simulation};
use bilevel_opt::spatial::{SpatialGrasp, SpatialReach};
use bilevel_opt::{Method, OptimizerOptions};
use dynamics_sim::spatial::{Drag, SpatialDamping, SpatialObstacle};
use muscle_energy::spatial::{Preset, SpatialEnergy};
use muscle_energy::{Activations, MUSCLE_NAMES};
use nalgebra::{Matrix3, Vector3};
use rod_kinematics::ArmError;
use rod_kinematics::spatial::{Cylinder, SpatialArm};
use std::path::{Path, PathBuf};

/// Every activation key of the 3D presets, in the `coomm` preset's group order.
pub const ACTIVATION_KEYS: [&str; 7] = ["tm", "lm1", "lm2", "lm3", "lm4", "om_right", "om_left"];

/// Sections a planar scenario has and a spatial one refuses.
const PLANAR_SECTIONS: [&str; 2] = ["muscles", "optimizer"];

/// Sections only a `kind = "simulate"` spatial scenario has.
const SIMULATION_SECTIONS: [&str; 4] = ["damping", "simulation", "environment", "switch"];

/// A change of the activations during a 3D simulation (`[[switch]]`).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialSwitch {
    /// `at`: when the change begins, s.
    pub at: f64,
    /// `ramp`: duration of the linear ramp to the new activations, s (0: a jump).
    pub ramp: f64,
    /// The activations held after it, one profile per group of the preset.
    pub activations: Activations,
}

/// How a 3D arm is simulated: `[simulation]`, `[damping]` and `[environment]`, and the
/// grasp's object when it is in the simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialDynamics {
    /// `[simulation]`: time step, duration, recording rate.
    pub simulation: Simulation,
    /// `[damping]`.
    pub damping: SpatialDamping,
    /// `[environment] drag`.
    pub drag: Option<Drag>,
    /// A 3D grasp's cylinder with `[task] contact_stiffness > 0`: the object the arm
    /// touches (`None` elsewhere).
    pub obstacle: Option<SpatialObstacle>,
}

/// `[task] kind = "simulate"`: the damped arm under given activations.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialSimulation {
    /// How it is simulated.
    pub dynamics: SpatialDynamics,
    /// `[[switch]]`, in time order.
    pub switches: Vec<SpatialSwitch>,
}

/// A spatial statics scenario, checked and with the preset's defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialScenario {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// `[arm] preset`: the muscle groups and the default arm.
    pub preset: Preset,
    /// `[arm]`: the preset's arm with the keys given overriding its values.
    pub arm: SpatialArm,
    /// `[activations]`: one profile per group of the preset, in its order, N values each
    /// (with `kind = "simulate"`: those held from `t = 0`).
    pub activations: Activations,
    /// `[task] kind = "simulate"`: what to simulate (`None`: statics).
    pub simulation: Option<SpatialSimulation>,
}

impl SpatialScenario {
    /// The stored energy of the preset's muscles on this arm.
    pub fn energy(&self) -> Result<SpatialEnergy, ArmError> {
        SpatialEnergy::preset_on(self.preset, self.arm.clone())
    }
}

/// Reads `[arm]` of a 3D scenario: `dimension`, `preset` and the preset's arm with the
/// section's overrides.
fn read_arm_section(root: &mut Section<'_>, p: &mut Problems) -> (Preset, SpatialArm) {
    let mut arm_section = root.section("arm", p);
    arm_section.integer("dimension", 2, 2, 3, p);
    let preset_name = arm_section.choice("preset", Preset::NAMES[0], &Preset::NAMES, p);
    let preset = Preset::from_name(preset_name).expect("a name from Preset::NAMES");
    let arm = read_arm(&mut arm_section, preset, p);
    arm_section.finish(p);
    (preset, arm)
}

/// Refuses each table of `tables` (name, why it does not belong) that `root` has.
fn refuse_tables<const K: usize>(
    root: &mut Section<'_>,
    tables: [(&str, &str); K],
    p: &mut Problems,
) {
    for (name, why) in tables {
        if root.raw(name).is_some() {
            p.push(name, "(a table)", why);
        }
    }
}

/// Reads a scenario whose `[arm] dimension` is 3.
pub(super) fn from_table(
    table: &toml::Table,
    path: &Path,
) -> Result<SpatialScenario, ScenarioError> {
    let mut problems = Problems::default();
    let p = &mut problems;
    let mut root = Section::root(table);

    let (preset, arm) = read_arm_section(&mut root, p);

    let mut task = root.section("task", p);
    let kind = task.choice("kind", "statics", &["statics", "simulate"], p);
    task.finish(p);

    for name in PLANAR_SECTIONS {
        if root.raw(name).is_some() {
            p.push(
                name,
                "(a table)",
                "only with [arm] dimension = 2 (the 3D arm's preset fixes the muscles)",
            );
        }
    }
    if kind != "simulate" {
        for name in SIMULATION_SECTIONS {
            if root.raw(name).is_some() {
                p.push(name, "(a table)", "only with [task] kind = \"simulate\"");
            }
        }
    }

    let mut section = root.section("activations", p);
    let activations = read_activations(&mut section, preset, arm.elements, p);
    section.finish(p);
    let simulation =
        (kind == "simulate").then(|| read_spatial_simulation(&mut root, preset, &arm, p));
    root.finish(p);

    if problems.0.is_empty() {
        Ok(SpatialScenario { source: path.to_path_buf(), preset, arm, activations, simulation })
    } else {
        Err(ScenarioError::Invalid { file: path.to_path_buf(), problems: problems.0 })
    }
}

/// A 3D reach scenario: `[arm] dimension = 3` with `[task] kind = "reach"`, `targets` an
/// array of points `[x, y, z]` (m) reached in turn, `mu_tip` (1/m), `switch_times` (s) and
/// `ramp` (s), the planar `[optimizer]` keys (`extra_starts` aside), and the simulation's
/// `[simulation]`, `[damping]` and `[environment]` as a `kind = "simulate"` scenario has them.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialReachScenario {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// `[arm] preset`.
    pub preset: Preset,
    /// `[arm]`: the preset's arm with the keys given overriding its values.
    pub arm: SpatialArm,
    /// `[task] targets`, m, in the order they are reached.
    pub targets: Vec<[f64; 3]>,
    /// `[task] mu_tip`, 1/m.
    pub mu_tip: f64,
    /// `[task] target_tangent`, `target_normal`, `mu_q`: the tip frame every target asks
    /// for (COOMM's orientation term), if given.
    pub orientation: Option<TargetFrame>,
    /// `[task] switch_times`, s: when each target's activations begin to act (the first
    /// at 0; default: `final_time` divided evenly among the targets).
    pub switch_times: Vec<f64>,
    /// `[task] ramp`, s: each target's activations are ramped in linearly over this time
    /// from the previous ones (from rest for the first; COOMM ramps over 1 s), 0 a jump.
    pub ramp: f64,
    /// `[optimizer]`.
    pub optimizer: OptimizerOptions,
    /// `[simulation]`, `[damping]`, `[environment]`: how the optima are simulated.
    pub dynamics: SpatialDynamics,
}

/// The tip frame a 3D reach asks for: COOMM's `μ_Q (3 − tr(Q_N Q*ᵀ))` added to the tip
/// cost, `Q*` with rows `d1* = normal`, `d2* = tangent × normal`, `d3* = tangent`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetFrame {
    /// `target_tangent`: the unit vector the tip's `d3` (the arm's axis) should point along.
    pub tangent: [f64; 3],
    /// `target_normal`: the unit vector, orthogonal to the tangent, the tip's `d1` should
    /// point along.
    pub normal: [f64; 3],
    /// `mu_q`: the weight `μ_Q`, m (default `1e-3 m² × mu_tip`, COOMM's ratio of its
    /// `μ_Q = 1e3` to its `μ_r = 1e6`).
    pub mu_q: f64,
}

impl TargetFrame {
    /// `Q*`: rows `d1*, d2*, d3*`.
    pub fn directors(&self) -> Matrix3<f64> {
        let d1 = Vector3::from(self.normal);
        let d3 = Vector3::from(self.tangent);
        Matrix3::from_rows(&[d1.transpose(), d3.cross(&d1).transpose(), d3.transpose()])
    }

    /// The reach of `target` with weight `mu_tip` and this frame.
    pub fn reach(
        &self,
        target: [f64; 3],
        mu_tip: f64,
    ) -> Result<SpatialReach, bilevel_opt::TaskError> {
        SpatialReach::new(target, mu_tip)?.with_orientation(self.directors(), self.mu_q)
    }
}

impl SpatialReachScenario {
    /// The task of target `k`: its point and, if given, the tip frame.
    pub fn task(&self, k: usize) -> Result<SpatialReach, bilevel_opt::TaskError> {
        match &self.orientation {
            Some(frame) => frame.reach(self.targets[k], self.mu_tip),
            None => SpatialReach::new(self.targets[k], self.mu_tip),
        }
    }

    /// The stored energy of the preset's muscles on this arm.
    pub fn energy(&self) -> Result<SpatialEnergy, ArmError> {
        SpatialEnergy::preset_on(self.preset, self.arm.clone())
    }

    /// Switches the optimiser to `method` (the command line's `--method`) with that
    /// method's defaults, keeping the scenario's tolerance.
    pub fn set_method(&mut self, method: Method) {
        let tolerance = self.optimizer.tolerance;
        self.optimizer = OptimizerOptions { tolerance, ..OptimizerOptions::new(method) };
    }

    /// Reads `path` as a 3D reach scenario if its `[arm] dimension` is 3 and its
    /// `[task] kind` is `"reach"`; `None` otherwise.
    pub fn load_if_spatial(path: &Path) -> Result<Option<Self>, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        Self::parse_if_spatial(&text, path)
    }

    /// Checks the scenario text `text` (naming `path` in messages) as a 3D reach
    /// scenario if its `[arm] dimension` is 3 and its `[task] kind` is `"reach"`; `None`
    /// otherwise.
    pub fn parse_if_spatial(text: &str, path: &Path) -> Result<Option<Self>, ScenarioError> {
        let table = super::parse_table(text, path)?;
        if super::dimension_and_kind(&table) == (Some(3), Some("reach")) {
            reach_from_table(&table, path).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// A 3D workspace map: `[arm] dimension = 3` with `[task] kind = "workspace"`, the targets
/// the centres of the cells of a sphere shell about the base (`grid = "sphere-shell"`,
/// `radius` m, `n_polar` bands of the angle from +x, `n_azimuth` sectors about +x),
/// `mu_tip` (1/m), `reach_tolerance` (m) and `[optimizer]` (projected Newton).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialWorkspaceScenario {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// `[arm] preset`.
    pub preset: Preset,
    /// `[arm]`: the preset's arm with the keys given overriding its values.
    pub arm: SpatialArm,
    /// The shell of targets.
    pub shell: SphereShell,
    /// `[task] mu_tip`, 1/m.
    pub mu_tip: f64,
    /// `[task] reach_tolerance`: a target is reachable when the static tip is this close, m.
    pub reach_tolerance: f64,
    /// `[optimizer]`.
    pub optimizer: OptimizerOptions,
}

/// A sphere shell of radius `radius` (m) about the base, cut into `n_polar` bands of the
/// polar angle `θ ∈ [0, π]` from +x (the rest arm's axis) and `n_azimuth` sectors of the
/// azimuth `φ ∈ [−π, π)` about +x, from +y toward +z; a cell's target is its centre
/// `(R cos θ, R sin θ cos φ, R sin θ sin φ)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SphereShell {
    /// `radius`, m.
    pub radius: f64,
    /// `n_polar`: bands (rows of the map).
    pub n_polar: usize,
    /// `n_azimuth`: sectors (columns of the map).
    pub n_azimuth: usize,
}

impl SphereShell {
    /// The target (centre) of cell (`row`, `col`), m.
    pub fn target(&self, row: usize, col: usize) -> [f64; 3] {
        let (theta, phi) = self.angles(row, col);
        let r = self.radius;
        [r * theta.cos(), r * theta.sin() * phi.cos(), r * theta.sin() * phi.sin()]
    }

    /// The area of cell (`row`, `_col`) on the shell, `R² (cos θ₀ − cos θ₁) Δφ`, m².
    pub fn area(&self, row: usize, _col: usize) -> f64 {
        let dt = std::f64::consts::PI / self.n_polar as f64;
        let (t0, t1) = (row as f64 * dt, (row + 1) as f64 * dt);
        self.radius.powi(2) * (t0.cos() - t1.cos()) * std::f64::consts::TAU / self.n_azimuth as f64
    }

    /// The corners of cell (`row`, `col`) as (azimuth φ, polar angle θ), degrees:
    /// `[φ0, θ0], [φ1, θ0], [φ1, θ1], [φ0, θ1]`.
    pub fn cell_degrees(&self, row: usize, col: usize) -> [[f64; 2]; 4] {
        let (dt, dp) = (180.0 / self.n_polar as f64, 360.0 / self.n_azimuth as f64);
        let (t0, p0) = (row as f64 * dt, -180.0 + col as f64 * dp);
        [[p0, t0], [p0 + dp, t0], [p0 + dp, t0 + dt], [p0, t0 + dt]]
    }

    fn angles(&self, row: usize, col: usize) -> (f64, f64) {
        let pi = std::f64::consts::PI;
        let theta = (row as f64 + 0.5) * pi / self.n_polar as f64;
        let phi = -pi + (col as f64 + 0.5) * 2.0 * pi / self.n_azimuth as f64;
        (theta, phi)
    }
}

impl SpatialWorkspaceScenario {
    /// The stored energy of the preset's muscles on this arm.
    pub fn energy(&self) -> Result<SpatialEnergy, ArmError> {
        SpatialEnergy::preset_on(self.preset, self.arm.clone())
    }

    /// Reads `path` as a 3D workspace scenario if its `[arm] dimension` is 3 and its
    /// `[task] kind` is `"workspace"`; `None` otherwise.
    pub fn load_if_spatial(path: &Path) -> Result<Option<Self>, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        Self::parse_if_spatial(&text, path)
    }

    /// Checks `text` (naming `path` in messages) as a 3D workspace scenario if its
    /// `[arm] dimension` is 3 and its `[task] kind` is `"workspace"`; `None` otherwise.
    pub fn parse_if_spatial(text: &str, path: &Path) -> Result<Option<Self>, ScenarioError> {
        let table = super::parse_table(text, path)?;
        if super::dimension_and_kind(&table) == (Some(3), Some("workspace")) {
            workspace_from_table(&table, path).map(Some)
        } else {
            Ok(None)
        }
    }
}

fn workspace_from_table(
    table: &toml::Table,
    path: &Path,
) -> Result<SpatialWorkspaceScenario, ScenarioError> {
    let mut problems = Problems::default();
    let p = &mut problems;
    let mut root = Section::root(table);
    let (preset, arm) = read_arm_section(&mut root, p);
    let why = "not in a 3D workspace map ([task] and [optimizer] only)";
    refuse_tables(
        &mut root,
        ["muscles", "activations", "simulation", "damping", "environment", "switch"]
            .map(|n| (n, why)),
        p,
    );
    let mut task = root.section("task", p);
    task.raw("kind");
    task.choice("grid", "sphere-shell", &["sphere-shell"], p);
    let shell = SphereShell {
        radius: task.number("radius", 0.12, "a finite number > 0 (m)", |x| x > 0.0, p),
        n_polar: task.integer("n_polar", 6, 1, 2000, p) as usize,
        n_azimuth: task.integer("n_azimuth", 12, 1, 2000, p) as usize,
    };
    if shell.radius <= arm.radius_base {
        p.push(
            task.field("radius"),
            shell.radius.to_string(),
            format!("a radius above the base radius {} m", arm.radius_base),
        );
    }
    let positive = |x: f64| x > 0.0;
    let mu_tip =
        task.number("mu_tip", SpatialReach::PAPER_MU_TIP, "a finite number > 0 (1/m)", positive, p);
    let reach_tolerance =
        task.number("reach_tolerance", 1e-3, "a finite number > 0 (m)", positive, p);
    task.finish(p);
    let mut optimizer_section = root.section("optimizer", p);
    let (optimizer, _) = super::read_optimizer(&mut optimizer_section, p);
    if optimizer.method != Method::ProjectedNewton {
        p.push(
            optimizer_section.field("method"),
            format!("{:?}", optimizer.method.name()),
            "\"projected-newton\" for a workspace map (forward-backward takes up to 100,000 iterations per target)",
        );
    }
    if optimizer.extra_starts != 0 {
        p.push(
            optimizer_section.field("extra_starts"),
            optimizer.extra_starts.to_string(),
            "0 with [arm] dimension = 3 (the 3D optimiser starts from α = 0)",
        );
    }
    optimizer_section.finish(p);
    root.finish(p);
    if problems.0.is_empty() {
        Ok(SpatialWorkspaceScenario {
            source: path.to_path_buf(),
            preset,
            arm,
            shell,
            mu_tip,
            reach_tolerance,
            optimizer,
        })
    } else {
        Err(ScenarioError::Invalid { file: path.to_path_buf(), problems: problems.0 })
    }
}

/// Reads a 3D reach scenario.
fn reach_from_table(
    table: &toml::Table,
    path: &Path,
) -> Result<SpatialReachScenario, ScenarioError> {
    let mut problems = Problems::default();
    let p = &mut problems;
    let mut root = Section::root(table);

    let (preset, arm) = read_arm_section(&mut root, p);

    refuse_tables(
        &mut root,
        [
            ("muscles", "only with [arm] dimension = 2 (the 3D arm's preset fixes the muscles)"),
            ("activations", "only in a statics scenario (a reach optimises the activations)"),
            (
                "switch",
                "only with [task] kind = \"simulate\" (a reach switches at task.switch_times)",
            ),
        ],
        p,
    );
    let dynamics = read_spatial_dynamics(&mut root, &arm, p);
    let sim = &dynamics.simulation;

    let mut task = root.section("task", p);
    // `kind = "reach"`: how this reader was chosen (SpatialReachScenario::parse_if_spatial).
    task.raw("kind");
    let targets = read_targets(&mut task, p);
    let mu_tip = task.number(
        "mu_tip",
        SpatialReach::PAPER_MU_TIP,
        "a finite number > 0 (1/m)",
        |x| x > 0.0,
        p,
    );
    let field = task.field("targets");
    for (i, t) in targets.iter().enumerate() {
        if let Err(e) = SpatialReach::new(*t, mu_tip).and_then(|r| r.validate(&arm)) {
            p.push(format!("{field}[{i}]"), format!("{t:?}"), e.to_string());
        }
    }
    let orientation = read_target_frame(&mut task, mu_tip, p);
    let count = targets.len().max(1);
    let switch_times =
        super::read_switch_times(&mut task, count, sim.final_time / count as f64, sim, p);
    let ramp = task.number("ramp", 0.0, "a finite number ≥ 0 (s)", |x| x >= 0.0, p);
    let mut ends: Vec<f64> = switch_times.iter().skip(1).copied().collect();
    ends.push(sim.final_time);
    if let Some(shortest) = switch_times.iter().zip(&ends).map(|(a, b)| b - a).reduce(f64::min)
        && ramp > shortest
    {
        p.push(
            task.field("ramp"),
            ramp.to_string(),
            format!(
                "a duration ≥ 0 s no longer than the shortest interval between switches (and before simulation.final_time): {shortest} s"
            ),
        );
    }
    task.finish(p);

    let mut optimizer_section = root.section("optimizer", p);
    let (optimizer, _) = super::read_optimizer(&mut optimizer_section, p);
    if optimizer.extra_starts != 0 {
        p.push(
            optimizer_section.field("extra_starts"),
            optimizer.extra_starts.to_string(),
            "0 with [arm] dimension = 3 (the 3D optimiser starts from α = 0)",
        );
    }
    optimizer_section.finish(p);
    root.finish(p);

    if problems.0.is_empty() {
        Ok(SpatialReachScenario {
            source: path.to_path_buf(),
            preset,
            arm,
            targets,
            mu_tip,
            orientation,
            switch_times,
            ramp,
            optimizer,
            dynamics,
        })
    } else {
        Err(ScenarioError::Invalid { file: path.to_path_buf(), problems: problems.0 })
    }
}

/// A 3D grasp scenario: `[arm] dimension = 3` with `[task] kind = "grasp"`: the cylinder
/// (`object_center` `[x, y, z]` m, `object_axis` a finite non-zero direction, normalised,
/// `object_radius` m, `object_length` m; COOMM's by default), the cost's weights
/// (`mu_grasp` 1/m, `mu_turn` dimensionless, `grasp_from` a fraction of `L0`; bilevel-opt's
/// `SpatialGrasp`), `contact_stiffness` (N/m²; 0 leaves the object out of the simulation),
/// `ramp` (s, the ghost object's ramp into the optimum), the planar `[optimizer]` keys
/// (`extra_starts` aside; the grasp's tolerance 1e-6 and 400 iterations by default) and the
/// simulation's
/// `[simulation]`, `[damping]` and `[environment]`. With the object in the simulation the
/// arm follows the staged plan, which sets the duration (`[simulation] final_time` is
/// refused).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialGraspScenario {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// `[arm] preset`.
    pub preset: Preset,
    /// `[arm]`: the preset's arm with the keys given overriding its values.
    pub arm: SpatialArm,
    /// `[task]`: the object (`object_*`) and the cost's weights.
    pub grasp: SpatialGrasp,
    /// `[task] contact_stiffness`, N/m² per unit length of arm (0: the paper's ghost
    /// object, in the cost only).
    pub contact_stiffness: f64,
    /// `[task] ramp`, s: with the ghost object, the optimum is ramped in from rest over this
    /// time (COOMM: 1 s).
    pub ramp: f64,
    /// `[optimizer]`.
    pub optimizer: OptimizerOptions,
    /// `[simulation]`, `[damping]`, `[environment]`, and the obstacle when
    /// `contact_stiffness > 0`.
    pub dynamics: SpatialDynamics,
}

/// COOMM's grasp object: centre (0.06, −0.05, 0.02) m, axis ẑ, radius 0.02 m, length 0.4 m.
pub const COOMM_CYLINDER: ([f64; 3], [f64; 3], f64, f64) =
    ([0.06, -0.05, 0.02], [0.0, 0.0, 1.0], 0.02, 0.4);

impl SpatialGraspScenario {
    /// The stored energy of the preset's muscles on this arm.
    pub fn energy(&self) -> Result<SpatialEnergy, ArmError> {
        SpatialEnergy::preset_on(self.preset, self.arm.clone())
    }

    /// Whether the object is in the simulation (and the arm follows the staged plan).
    pub fn planned(&self) -> bool {
        self.contact_stiffness > 0.0
    }

    /// Switches the optimiser to `method` (the command line's `--method`) with that
    /// method's defaults, keeping the scenario's tolerance.
    pub fn set_method(&mut self, method: Method) {
        let tolerance = self.optimizer.tolerance;
        self.optimizer = OptimizerOptions { tolerance, ..OptimizerOptions::new(method) };
    }

    /// Reads `path` as a 3D grasp scenario if its `[arm] dimension` is 3 and its
    /// `[task] kind` is `"grasp"`; `None` otherwise.
    pub fn load_if_spatial(path: &Path) -> Result<Option<Self>, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        Self::parse_if_spatial(&text, path)
    }

    /// Checks `text` (naming `path` in messages) as a 3D grasp scenario if its
    /// `[arm] dimension` is 3 and its `[task] kind` is `"grasp"`; `None` otherwise.
    pub fn parse_if_spatial(text: &str, path: &Path) -> Result<Option<Self>, ScenarioError> {
        let table = super::parse_table(text, path)?;
        if super::dimension_and_kind(&table) == (Some(3), Some("grasp")) {
            grasp_from_table(&table, path).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// A point or direction `[x, y, z]` of three finite numbers (`default` when absent).
fn read_vector3(
    s: &mut Section<'_>,
    name: &str,
    default: [f64; 3],
    allowed: &str,
    p: &mut Problems,
) -> [f64; 3] {
    let field = s.field(name);
    let Some(v) = s.raw(name) else { return default };
    match s.numbers(name, p) {
        Some(xs) if xs.len() == 3 => [xs[0], xs[1], xs[2]],
        Some(_) => {
            p.push(field, show(v), allowed);
            default
        }
        None => default,
    }
}

/// Reads a 3D grasp scenario.
fn grasp_from_table(
    table: &toml::Table,
    path: &Path,
) -> Result<SpatialGraspScenario, ScenarioError> {
    let mut problems = Problems::default();
    let p = &mut problems;
    let mut root = Section::root(table);

    let (preset, arm) = read_arm_section(&mut root, p);

    refuse_tables(
        &mut root,
        [
            ("muscles", "only with [arm] dimension = 2 (the 3D arm's preset fixes the muscles)"),
            ("activations", "only in a statics scenario (a grasp optimises the activations)"),
            ("switch", "only with [task] kind = \"simulate\" (a grasp follows its plan)"),
        ],
        p,
    );
    let final_time_given = table
        .get("simulation")
        .and_then(|s| s.as_table())
        .is_some_and(|s| s.contains_key("final_time"));
    let mut dynamics = read_spatial_dynamics(&mut root, &arm, p);

    let mut task = root.section("task", p);
    // `kind = "grasp"`: how this reader was chosen (SpatialGraspScenario::parse_if_spatial).
    task.raw("kind");
    let (c, a, r, l) = COOMM_CYLINDER;
    let center = read_vector3(
        &mut task,
        "object_center",
        c,
        "a point [x, y, z] of three finite numbers (m)",
        p,
    );
    let axis = read_vector3(
        &mut task,
        "object_axis",
        a,
        "a direction [x, y, z] of three finite numbers, not all 0 (it is normalised)",
        p,
    );
    let radius = task.number("object_radius", r, "a finite number > 0 (m)", |x| x > 0.0, p);
    let length = task.number("object_length", l, "a finite number > 0 (m)", |x| x > 0.0, p);
    let d = SpatialGrasp::new(SpatialGrasp::coomm_cylinder()).expect("COOMM's grasp is valid");
    let mu_grasp = task.number("mu_grasp", d.mu_grasp, "a finite number > 0 (1/m)", |x| x > 0.0, p);
    let mu_turn = task.number(
        "mu_turn",
        d.mu_turn,
        "a finite number ≥ 0 (dimensionless; 0 leaves d1's turn toward the axis out)",
        |x| x >= 0.0,
        p,
    );
    let grasp_from = task.number(
        "grasp_from",
        d.from_fraction,
        "a fraction of the arm length in [0, 1)",
        |x| (0.0..1.0).contains(&x),
        p,
    );
    let cylinder = match Cylinder::new(center, axis, radius, length) {
        Ok(cylinder) => Some(cylinder),
        Err(e) => {
            let field = match e.field {
                "axis" => "object_axis",
                "radius" => "object_radius",
                "length" => "object_length",
                _ => "object_center",
            };
            p.push(task.field(field), e.value, e.allowed);
            None
        }
    };
    let contact_stiffness = task.number(
        "contact_stiffness",
        SpatialObstacle::DEFAULT_STIFFNESS,
        "a finite number ≥ 0 (N/m² per unit length of arm; 0 leaves the object out of the simulation)",
        |x| x >= 0.0,
        p,
    );
    let ramp = task.number("ramp", 1.0, "a finite number ≥ 0 (s)", |x| x >= 0.0, p);
    if let Some(cylinder) = &cylinder {
        if cylinder.overlaps_base(&arm) {
            p.push(
                task.field("object_center"),
                format!("{center:?} with object_radius {radius} m, object_length {length} m"),
                format!(
                    "a cylinder clear of the clamped base (it comes within the base radius {} m of the origin)",
                    arm.radius_base
                ),
            );
        } else if contact_stiffness > 0.0 {
            // The simulation starts from the straight arm at rest: the penalty contact must
            // not start inside the object.
            let l = arm.element_length();
            let overlap = (1..=arm.elements).find(|&i| {
                let s = i as f64 * l;
                cylinder.surface_gap(&Vector3::new(s, 0.0, 0.0), arm.radius_at(s)) < 0.0
            });
            if let Some(i) = overlap {
                p.push(
                    task.field("object_center"),
                    format!("{center:?} with object_radius {radius} m, object_length {length} m"),
                    format!(
                        "an object clear of the arm at rest (straight along +x; this one overlaps node {i} at x = {:.4} m), or contact_stiffness = 0 for the paper's ghost object",
                        i as f64 * l
                    ),
                );
            }
        }
    }
    if contact_stiffness > 0.0 {
        if task.raw_present("ramp") {
            p.push(task.field("ramp"), ramp.to_string(), PLANNED_GRASP);
        }
        if final_time_given {
            p.push(
                "simulation.final_time",
                dynamics.simulation.final_time.to_string(),
                PLANNED_GRASP,
            );
        }
    }
    task.finish(p);

    let mut optimizer_section = root.section("optimizer", p);
    let tolerance_given = optimizer_section.raw_present("tolerance");
    let (mut optimizer, iterations_given) = super::read_optimizer(&mut optimizer_section, p);
    if optimizer.extra_starts != 0 {
        p.push(
            optimizer_section.field("extra_starts"),
            optimizer.extra_starts.to_string(),
            "0 with [arm] dimension = 3 (the 3D optimiser starts from α = 0)",
        );
    }
    if optimizer.method == Method::ProjectedNewton {
        let own = SpatialGrasp::optimizer_options();
        if !tolerance_given {
            optimizer.tolerance = own.tolerance;
        }
        if !iterations_given {
            optimizer.max_iterations = own.max_iterations;
        }
    }
    optimizer_section.finish(p);
    root.finish(p);

    match cylinder {
        Some(cylinder) if problems.0.is_empty() => {
            dynamics.obstacle = (contact_stiffness > 0.0)
                .then_some(SpatialObstacle { cylinder, stiffness: contact_stiffness });
            Ok(SpatialGraspScenario {
                source: path.to_path_buf(),
                preset,
                arm,
                grasp: SpatialGrasp { cylinder, mu_grasp, mu_turn, from_fraction: grasp_from, ..d },
                contact_stiffness,
                ramp,
                optimizer,
                dynamics,
            })
        }
        _ => Err(ScenarioError::Invalid { file: path.to_path_buf(), problems: problems.0 }),
    }
}

/// Why a planned 3D grasp refuses a key.
const PLANNED_GRASP: &str = "only with task.contact_stiffness = 0: a grasp with the object in the simulation follows its reach-then-wrap plan, which sets the switch times and the duration";

/// `target_tangent`, `target_normal` (both or neither: unit vectors to 1e-9, orthogonal to
/// 1e-9) and `mu_q` (m, > 0; only with the frame).
fn read_target_frame(s: &mut Section<'_>, mu_tip: f64, p: &mut Problems) -> Option<TargetFrame> {
    let mut unit = |name: &str, p: &mut Problems| -> Option<Vector3<f64>> {
        let field = s.field(name);
        let v = s.raw(name)?;
        let xs = s.numbers(name, p)?;
        let ok = xs.len() == 3 && (Vector3::new(xs[0], xs[1], xs[2]).norm() - 1.0).abs() <= 1e-9;
        if !ok {
            p.push(field, show(v), "a unit vector [x, y, z] (length 1 to 1e-9)");
            return None;
        }
        Some(Vector3::new(xs[0], xs[1], xs[2]))
    };
    let tangent = unit("target_tangent", p);
    let normal = unit("target_normal", p);
    let mu_q_given = s.raw_present("mu_q");
    let mu_q = s.number("mu_q", 1e-3 * mu_tip, "a finite number > 0 (m)", |x| x > 0.0, p);
    let (tangent_given, normal_given) =
        (s.raw_present("target_tangent"), s.raw_present("target_normal"));
    match (tangent_given, normal_given) {
        (false, false) => {
            if mu_q_given {
                p.push(
                    s.field("mu_q"),
                    mu_q.to_string(),
                    "only with target_tangent and target_normal (the tip frame it weighs)",
                );
            }
            return None;
        }
        (true, false) | (false, true) => {
            let missing = if tangent_given { "target_normal" } else { "target_tangent" };
            p.push(
                s.field(missing),
                "(missing)",
                "a unit vector [x, y, z]: the tip frame needs both target_tangent and target_normal",
            );
            return None;
        }
        (true, true) => {}
    }
    let (tangent, normal) = (tangent?, normal?);
    if tangent.dot(&normal).abs() > 1e-9 {
        p.push(
            s.field("target_normal"),
            format!("{:?}", [normal.x, normal.y, normal.z]),
            format!(
                "a unit vector orthogonal to target_tangent (to 1e-9; the dot product is {:e})",
                tangent.dot(&normal)
            ),
        );
        return None;
    }
    Some(TargetFrame { tangent: tangent.into(), normal: normal.into(), mu_q })
}

/// `targets`: at least one point `[x, y, z]` of finite numbers (m).
fn read_targets(s: &mut Section<'_>, p: &mut Problems) -> Vec<[f64; 3]> {
    let field = s.field("targets");
    let allowed = "an array of at least 1 point [x, y, z] (m), finite";
    let list = match s.raw("targets") {
        None => {
            p.push(field, "(missing)", allowed);
            return Vec::new();
        }
        Some(toml::Value::Array(a)) if !a.is_empty() => a,
        Some(v) => {
            p.push(field, show(v), allowed);
            return Vec::new();
        }
    };
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) if x.is_finite() => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let mut out = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        let point = match v {
            toml::Value::Array(a) if a.len() == 3 => {
                a.iter().map(number).collect::<Option<Vec<f64>>>().map(|c| [c[0], c[1], c[2]])
            }
            _ => None,
        };
        match point {
            Some(xyz) => out.push(xyz),
            None => p.push(
                format!("{field}[{i}]"),
                show(v),
                "a point [x, y, z] of three finite numbers (m)",
            ),
        }
    }
    out
}

fn read_arm(s: &mut Section<'_>, preset: Preset, p: &mut Problems) -> SpatialArm {
    let d = preset.arm();
    let before = p.0.len();
    let pos = |x: f64| x > 0.0;
    let arm = SpatialArm {
        elements: s.integer("elements", d.elements as i64, 2, 100_000, p) as usize,
        length: s.number("length", d.length, "a finite number > 0 (m)", pos, p),
        radius_base: s.number("radius_base", d.radius_base, "a finite number > 0 (m)", pos, p),
        radius_tip: s.number("radius_tip", d.radius_tip, "a finite number > 0 (m)", pos, p),
        youngs_modulus: s.number(
            "youngs_modulus",
            d.youngs_modulus,
            "a finite number > 0 (Pa)",
            pos,
            p,
        ),
        shear_modulus: s.number(
            "shear_modulus",
            d.shear_modulus,
            "a finite number > 0 (Pa)",
            pos,
            p,
        ),
        shear_coefficient: s.number(
            "shear_coefficient",
            d.shear_coefficient,
            "a finite number > 0 (the shear stiffness is shear_coefficient · G A)",
            pos,
            p,
        ),
        density: s.number("density", d.density, "a finite number > 0 (kg/m³)", pos, p),
    };
    if p.0.len() == before
        && let Err(e) = arm.validate()
    {
        p.push(s.field(e.field), e.value, e.allowed);
    }
    arm
}

/// `[simulation]`, `[damping]` (`model` = `"mass-proportional"` with `rate`, or `"coomm"`)
/// and `[environment] drag` (`"none"` or `"coomm"`) of a 3D scenario that simulates its arm.
pub(super) fn read_spatial_dynamics(
    root: &mut Section<'_>,
    arm: &SpatialArm,
    p: &mut Problems,
) -> SpatialDynamics {
    let mut s = root.section("simulation", p);
    let simulation = read_simulation(&mut s, p);
    s.finish(p);

    let mut s = root.section("damping", p);
    let model = s.choice("model", "mass-proportional", &["mass-proportional", "coomm"], p);
    let rate_given = s.raw_present("rate");
    let default_rate = SpatialDamping::default().translational;
    let rate = s.number("rate", default_rate, "a finite number ≥ 0 (1/s)", |x| x >= 0.0, p);
    let damping = if model == "coomm" {
        if rate_given {
            p.push(s.field("rate"), rate.to_string(), "only with model = \"mass-proportional\" (COOMM's rates follow from its coefficients)");
        }
        SpatialDamping::coomm(arm)
    } else {
        SpatialDamping::mass_proportional(rate)
    };
    s.finish(p);

    let mut s = root.section("environment", p);
    let drag = (s.choice("drag", "none", &["none", "coomm"], p) == "coomm").then_some(Drag::COOMM);
    s.finish(p);
    SpatialDynamics { simulation, damping, drag, obstacle: None }
}

fn read_spatial_simulation(
    root: &mut Section<'_>,
    preset: Preset,
    arm: &SpatialArm,
    p: &mut Problems,
) -> SpatialSimulation {
    let dynamics = read_spatial_dynamics(root, arm, p);
    let simulation = &dynamics.simulation;
    let mut switches: Vec<SpatialSwitch> = Vec::new();
    for mut s in root.tables("switch", p) {
        let at_field = s.field("at");
        let at = match s.raw("at") {
            None => {
                p.push(
                    &at_field,
                    "(missing)",
                    "the time the switch begins, a finite number > 0 (s)",
                );
                0.0
            }
            Some(_) => s.number("at", 0.0, "a finite number > 0 (s)", |x| x > 0.0, p),
        };
        let ramp = s.number("ramp", 0.0, "a finite number ≥ 0 (s)", |x| x >= 0.0, p);
        let earliest = switches.last().map_or(0.0, |w| w.at + w.ramp);
        if at < earliest || at >= simulation.final_time {
            p.push(
                &at_field,
                at.to_string(),
                format!(
                    "a time after the previous switch's ramp ends ({earliest} s) and before simulation.final_time = {} s",
                    simulation.final_time
                ),
            );
        }
        let activations = read_activations(&mut s, preset, arm.elements, p);
        s.finish(p);
        switches.push(SpatialSwitch { at, ramp, activations });
    }
    SpatialSimulation { dynamics, switches }
}

fn read_activations(
    s: &mut Section<'_>,
    preset: Preset,
    n: usize,
    p: &mut Problems,
) -> Activations {
    let names: Vec<&str> = preset.groups().iter().map(|g| g.name).collect();
    let listed = names.join(", ");
    for key in ACTIVATION_KEYS.iter().filter(|k| !names.contains(k)) {
        if let Some(v) = s.raw(key) {
            p.push(
                s.field(key),
                show(v),
                format!("a group of preset {:?}: {listed} (it has no {key})", preset.name()),
            );
        }
    }
    for key in MUSCLE_NAMES.iter().filter(|k| !names.contains(k)) {
        if let Some(v) = s.raw(key) {
            p.push(
                s.field(key),
                show(v),
                format!(
                    "only with [arm] dimension = 2; the groups of preset {:?} are {listed} \
                     (lm2 is the planar lm_top, lm4 lm_bottom)",
                    preset.name()
                ),
            );
        }
    }
    let profiles: Vec<Vec<f64>> = names
        .iter()
        .map(|name| {
            s.number_or_array(name, 0.0, n, "a number in [0, 1]", |x| (0.0..=1.0).contains(&x), p)
        })
        .collect();
    Activations::from_profiles(&profiles).unwrap_or_else(|_| Activations::zeros(names.len(), n))
}

#[cfg(test)]
mod tests {
    use super::super::StaticsScenario;
    use super::*;

    fn parse(text: &str) -> Result<SpatialScenario, ScenarioError> {
        match StaticsScenario::parse(text, Path::new("arm3d.toml"))? {
            StaticsScenario::Spatial(s) => Ok(s),
            StaticsScenario::Planar(_) => panic!("read as planar: {text}"),
        }
    }

    fn grasp(task: &str) -> Result<SpatialGraspScenario, ScenarioError> {
        let text = format!("[arm]\ndimension = 3\n[task]\nkind = \"grasp\"\n{task}");
        SpatialGraspScenario::parse_if_spatial(&text, Path::new("grasp-3d.toml"))
            .map(|s| s.expect("a 3D grasp"))
    }

    fn fields(e: ScenarioError) -> Vec<String> {
        match e {
            ScenarioError::Invalid { problems, .. } => {
                problems.into_iter().map(|p| p.field).collect()
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_3d_grasp_defaults_to_coomms_cylinder_in_the_simulation() {
        let s = grasp("").unwrap();
        let (c, a, r, l) = COOMM_CYLINDER;
        assert_eq!(s.grasp.cylinder, Cylinder::new(c, a, r, l).unwrap());
        assert_eq!(s.grasp, SpatialGrasp::new(s.grasp.cylinder).unwrap());
        assert_eq!(s.optimizer.tolerance, SpatialGrasp::TOLERANCE);
        assert!(s.planned());
        assert_eq!(s.dynamics.obstacle.map(|o| o.stiffness), Some(1e4));
        let ghost = grasp("contact_stiffness = 0\nramp = 0.5\n").unwrap();
        assert_eq!(ghost.dynamics.obstacle, None);
        assert_eq!(ghost.ramp, 0.5);
    }

    #[test]
    fn bad_3d_grasp_objects_name_the_field() {
        assert_eq!(fields(grasp("object_axis = [0, 0, 0]\n").unwrap_err()), ["task.object_axis"]);
        assert_eq!(fields(grasp("object_axis = [1, 2]\n").unwrap_err()), ["task.object_axis"]);
        assert_eq!(fields(grasp("object_radius = -0.02\n").unwrap_err()), ["task.object_radius"]);
        // Within the base radius of the clamped base.
        let base = grasp("object_center = [0.0, 0.025, 0.0]\n").unwrap_err();
        assert_eq!(fields(base), ["task.object_center"]);
        // Across the resting arm: refused with contact, a ghost otherwise.
        let across = "object_center = [0.1, 0.0, 0.02]\nobject_axis = [0, 1, 0]\n";
        assert_eq!(fields(grasp(across).unwrap_err()), ["task.object_center"]);
        assert!(grasp(&format!("{across}contact_stiffness = 0\n")).is_ok());
        let planned_ramp = grasp("ramp = 2.0\n").unwrap_err();
        assert_eq!(fields(planned_ramp), ["task.ramp"]);
    }

    #[test]
    fn dimension_three_defaults_to_the_coomm_arm_at_rest() {
        let s = parse("[arm]\ndimension = 3\n").unwrap();
        assert_eq!(s.preset, Preset::Coomm);
        assert_eq!(s.arm, SpatialArm::coomm());
        assert_eq!(s.activations, Activations::zeros(7, 100));
    }

    #[test]
    fn arm_keys_override_one_value_of_the_preset() {
        let s = parse(
            "[arm]\ndimension = 3\npreset = \"cdc2021\"\nelements = 20\n[activations]\nlm2 = 0.5\n",
        )
        .unwrap();
        assert_eq!(s.arm, SpatialArm { elements: 20, ..SpatialArm::cdc2021() });
        assert_eq!(s.activations.profile(2), vec![0.5; 20]);
        assert_eq!(s.activations.muscles(), 5);
    }
}
