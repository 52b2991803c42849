//! Scenario files: TOML, SI units, every key optional with the paper's default.
//! Every key is checked (type, range, consistency), every problem is reported at once
//! with its TOML path, and unknown keys are errors. See `docs/scenarios.md`.

mod reader;
pub mod spatial;

pub use reader::FieldError;
use reader::{Problems, Section};
pub use spatial::{
    SpatialDynamics, SpatialGraspScenario, SpatialReachScenario, SpatialScenario,
    SpatialSimulation, SpatialSwitch, SpatialWorkspaceScenario, SphereShell, TargetFrame,
};

use bilevel_opt::{Grasp, Method, OptimizerOptions, Reach, Task as _};
use dynamics_sim::{Damping, Obstacle, RecordOptions, Sampling};
use muscle_energy::{Activations, MUSCLE_NAMES, MuscleParameters};
use rod_kinematics::Arm;
use std::path::{Path, PathBuf};

/// A scenario, checked and with defaults filled in.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// `[arm]`.
    pub arm: Arm,
    /// `[muscles]`.
    pub muscles: MuscleParameters,
    /// `[damping]`: the model named by `model`, with its coefficient (`rate` or `gamma`).
    pub damping: Damping,
    /// `[task]` (and `[activations]` for statics).
    pub task: Task,
    /// `[optimizer]`.
    pub optimizer: OptimizerOptions,
    /// `[simulation]`.
    pub simulation: Simulation,
    /// Whether `[optimizer] max_iterations` was given (else it follows the method).
    max_iterations_given: bool,
}

/// `[task]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Task {
    /// `kind = "statics"`: the equilibrium for the activations of `[activations]`.
    Statics {
        /// One profile per muscle, N values each.
        activations: Activations,
    },
    /// `kind = "reach"`: the tip to each target in turn.
    Reach {
        /// `targets`, m.
        targets: Vec<[f64; 2]>,
        /// `mu_tip`: weight of `½|r* − r_N|²`, 1/m (paper: 1e5; J is in m).
        mu_tip: f64,
        /// `switch_times`, s: when each target's activations are applied.
        switch_times: Vec<f64>,
    },
    /// `kind = "workspace"`: the optimal reach of every target of a grid.
    Workspace {
        /// The grid of targets.
        grid: Grid,
        /// `mu_tip`, 1/m.
        mu_tip: f64,
        /// `reach_tolerance`: a target counts as reachable when the static tip is within
        /// this distance of it, m.
        reach_tolerance: f64,
        /// `warm_start`: start each target from its left neighbour's optimum (true, the
        /// default) or every target from α = 0.
        warm_start: bool,
    },
    /// `kind = "grasp"`: wrap the distal arm around a circular object.
    Grasp {
        /// `object_center` and `object_radius` (m), `mu_grasp` (1/m, the weight of the
        /// distance to the object's surface on `s ∈ [grasp_from · L0, L0]`) and
        /// `grasp_from` (fraction of L0).
        grasp: Grasp,
        /// `switch_times`, s: one entry (when the grasp activations are applied).
        switch_times: Vec<f64>,
        /// `contact_stiffness`: penalty stiffness of the object in the simulation, N/m²
        /// per unit length of arm (0: the object is absent from the simulation).
        contact_stiffness: f64,
    },
    /// `kind = "track"`: follow a target moving on a circle, re-planning the reach while
    /// the arm moves (feedback beyond the paper).
    Track {
        /// `center`, `radius`, `period`: where the target goes.
        path: CirclePath,
        /// `mu_tip`, 1/m.
        mu_tip: f64,
        /// `replan_rate`: re-plans per simulated second, 1/s.
        replan_rate: f64,
        /// `lead`: each re-plan aims where the target will be this long after it, s.
        lead: f64,
    },
}

/// A target going round a circle at constant speed, counter-clockwise from angle 0.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CirclePath {
    /// Centre `[x, y]`, m.
    pub center: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// Time per lap, s.
    pub period: f64,
}

impl CirclePath {
    /// Where the target is at time `t` (s), m.
    pub fn at(&self, t: f64) -> [f64; 2] {
        let phase = std::f64::consts::TAU * t / self.period;
        [self.center[0] + self.radius * phase.cos(), self.center[1] + self.radius * phase.sin()]
    }

    /// The same target held still where the path starts (angle 0).
    pub fn held_still(&self) -> Self {
        Self { radius: 0.0, center: self.at(0.0), ..*self }
    }
}

impl Task {
    /// The `[task] kind` of this task.
    pub fn kind(&self) -> &'static str {
        match self {
            Task::Statics { .. } => "statics",
            Task::Reach { .. } => "reach",
            Task::Grasp { .. } => "grasp",
            Task::Workspace { .. } => "workspace",
            Task::Track { .. } => "track",
        }
    }
}

/// A grid of targets, m.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Grid {
    /// `grid = "cartesian"`: `nx × ny` cells over `x_range × y_range`, targets at the
    /// cell centres.
    Cartesian {
        /// `x_range`, m.
        x_range: [f64; 2],
        /// `y_range`, m.
        y_range: [f64; 2],
        /// `nx`.
        nx: usize,
        /// `ny`.
        ny: usize,
    },
    /// `grid = "polar"`: `nr × ntheta` cells over `r_range × theta_range` about the base.
    Polar {
        /// `r_range`, m.
        r_range: [f64; 2],
        /// `theta_range`, rad from `+x`.
        theta_range: [f64; 2],
        /// `nr`.
        nr: usize,
        /// `ntheta`.
        ntheta: usize,
    },
}

/// `[simulation]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Simulation {
    /// `dt`: time step, s.
    pub dt: f64,
    /// `final_time`, s.
    pub final_time: f64,
    /// `record_fps`: recorded samples per simulated second, 1/s.
    pub record_fps: f64,
    /// `allow_unstable_time_step`: run even with `dt` above the stability estimate
    /// (for experiments; such a run usually ends with a divergence error).
    pub allow_unstable_time_step: bool,
}

/// A scenario that could not be used: the file and every problem found.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("scenario {file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not valid TOML.
    #[error("scenario {file}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// Valid TOML with fields out of range, of the wrong type, or unknown.
    #[error("scenario {file}: {} problem(s):\n{}", problems.len(), problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Every problem found.
        problems: Vec<FieldError>,
    },
}

impl ScenarioError {
    /// The field problems (empty for I/O and syntax errors).
    pub fn problems(&self) -> &[FieldError] {
        match self {
            ScenarioError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

impl Scenario {
    /// Uses `method` instead of `[optimizer] method`; the iteration budget becomes the
    /// method's own default unless the scenario sets `max_iterations`.
    pub fn set_method(&mut self, method: Method) {
        self.optimizer.method = method;
        if !self.max_iterations_given {
            self.optimizer.max_iterations = OptimizerOptions::new(method).max_iterations;
        }
    }

    /// Reads and checks the scenario in `path`.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Checks the scenario text `text`, naming `path` in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        Self::from_table(&parse_table(text, path)?, path)
    }

    /// Checks the parsed scenario `table`, naming `path` in messages.
    fn from_table(table: &toml::Table, path: &Path) -> Result<Self, ScenarioError> {
        let file = path.to_path_buf();
        let mut problems = Problems::default();
        let mut root = Section::root(table);
        let mut section = |name: &str, problems: &mut Problems| root.section(name, problems);
        let mut arm_section = section("arm", &mut problems);
        let arm = read_arm(&mut arm_section, &mut problems);
        refuse_spatial_arm_keys(&mut arm_section, &mut problems);
        arm_section.finish(&mut problems);
        let mut muscles_section = section("muscles", &mut problems);
        let muscles = read_muscles(&mut muscles_section, &mut problems);
        muscles_section.finish(&mut problems);
        let mut damping_section = section("damping", &mut problems);
        let damping = read_damping(&mut damping_section, &mut problems);
        damping_section.finish(&mut problems);
        let mut optimizer_section = section("optimizer", &mut problems);
        let mut optimizer = read_optimizer(&mut optimizer_section, &mut problems);
        let tolerance_given = optimizer_section.raw_present("tolerance");
        optimizer_section.finish(&mut problems);
        let mut simulation_section = section("simulation", &mut problems);
        let simulation = read_simulation(&mut simulation_section, &mut problems);
        let final_time_given = simulation_section.raw_present("final_time");
        simulation_section.finish(&mut problems);
        let mut task_section = root.section("task", &mut problems);
        let kind = task_section.choice(
            "kind",
            "statics",
            &["statics", "reach", "grasp", "workspace", "track"],
            &mut problems,
        );
        let mut activations_section = root.section("activations", &mut problems);
        let task = match kind {
            "reach" => read_reach(&mut task_section, &arm, &simulation, &mut problems),
            "grasp" => read_grasp(&mut task_section, &arm, &simulation, &mut problems),
            "workspace" => read_workspace(&mut task_section, &mut problems),
            "track" => read_track(&mut task_section, &arm, &simulation, &mut problems),
            _ => Task::Statics {
                activations: read_activations(
                    &mut activations_section,
                    arm.elements,
                    &mut problems,
                ),
            },
        };
        if kind != "statics" && activations_section.present() {
            problems.push(
                "activations",
                "(a table)",
                "only with [task] kind = \"statics\" (reach and grasp compute their activations)",
            );
        } else {
            activations_section.finish(&mut problems);
        }
        if kind == "grasp" && optimizer.0.method == Method::ProjectedNewton {
            // The grasp's own defaults (bilevel_opt::Grasp::TOLERANCE, MAX_ITERATIONS).
            if !tolerance_given {
                optimizer.0.tolerance = Grasp::TOLERANCE;
            }
            if !optimizer.1 {
                optimizer.0.max_iterations = Grasp::MAX_ITERATIONS;
            }
        }
        if final_time_given
            && matches!(task, Task::Grasp { contact_stiffness, .. } if contact_stiffness > 0.0)
        {
            problems.push(
                "simulation.final_time",
                simulation.final_time.to_string(),
                PLANNED_GRASP,
            );
        }
        task_section.finish(&mut problems);
        root.finish(&mut problems);
        if problems.0.is_empty() {
            let (optimizer, max_iterations_given) = optimizer;
            Ok(Scenario {
                source: file,
                arm,
                muscles,
                damping,
                task,
                optimizer,
                simulation,
                max_iterations_given,
            })
        } else {
            Err(ScenarioError::Invalid { file, problems: problems.0 })
        }
    }
}

/// A statics scenario of either dimension: `[arm] dimension` = 2 (the default, the
/// paper's planar arm) or 3 (the spatial arm of [`spatial`]).
#[derive(Clone, Debug)]
pub enum StaticsScenario {
    /// The planar arm.
    Planar(Scenario),
    /// The spatial arm.
    Spatial(SpatialScenario),
}

impl StaticsScenario {
    /// Reads and checks the scenario in `path`.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Checks the scenario text `text`, naming `path` in messages: a file with
    /// `[arm] dimension = 3` is read as a spatial scenario, any other as a planar one.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let table = parse_table(text, path)?;
        if dimension_and_kind(&table).0 == Some(3) {
            spatial::from_table(&table, path).map(Self::Spatial)
        } else {
            Scenario::from_table(&table, path).map(Self::Planar)
        }
    }
}

/// `[arm] dimension` and `[task] kind` of a parsed scenario, where given: what decides
/// which reader a file goes to.
fn dimension_and_kind(table: &toml::Table) -> (Option<i64>, Option<&str>) {
    let entry = |section: &str, key: &str| {
        table.get(section).and_then(|s| s.as_table()).and_then(|s| s.get(key))
    };
    (
        entry("arm", "dimension").and_then(|d| d.as_integer()),
        entry("task", "kind").and_then(|k| k.as_str()),
    )
}

fn parse_table(text: &str, path: &Path) -> Result<toml::Table, ScenarioError> {
    text.parse().map_err(|e: toml::de::Error| ScenarioError::Syntax {
        file: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// `[arm] dimension` (2 here) and `preset` (3D only) in a planar scenario.
fn refuse_spatial_arm_keys(s: &mut Section<'_>, p: &mut Problems) {
    if s.integer("dimension", 2, 2, 3, p) == 3 {
        p.push(
            s.field("dimension"),
            "3",
            "2 here: a 3D scenario is a statics scenario, read by `cargo xtask statics` \
             (octoarm::scenario::StaticsScenario)",
        );
    }
    if let Some(v) = s.raw("preset") {
        p.push(
            s.field("preset"),
            reader::show(v),
            "only with [arm] dimension = 3 (the planar arm is the paper's)",
        );
    }
}

const POSITIVE: &str = "a finite number > 0";

/// Why a grasp with the object in the simulation takes neither switch times nor a final
/// time.
const PLANNED_GRASP: &str = "only with task.contact_stiffness = 0: a grasp with the object in the simulation follows its reach-then-wrap plan, which sets the switch times and the duration";

/// The model's own check of a section once every field has the right type: the rules
/// that tie fields together (and any the field checks above do not restate) live in the
/// layer's `validate()`, so a library user cannot build what a scenario file cannot.
fn check_arm(s: &Section<'_>, arm: &Arm, p: &mut Problems) {
    if let Err(e) = arm.validate() {
        p.push(s.field(e.field), e.value, e.allowed);
    }
}

fn read_arm(s: &mut Section<'_>, p: &mut Problems) -> Arm {
    let d = Arm::default();
    let before = p.0.len();
    let elements = s.integer("elements", d.elements as i64, 2, 100_000, p) as usize;
    let pos = |x: f64| x > 0.0;
    let arm = Arm {
        elements,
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
        density: s.number("density", d.density, "a finite number > 0 (kg/m³)", pos, p),
    };
    if p.0.len() == before {
        check_arm(s, &arm, p);
    }
    arm
}

fn read_muscles(s: &mut Section<'_>, p: &mut Problems) -> MuscleParameters {
    let d = MuscleParameters::default();
    let nonneg = |x: f64| x >= 0.0;
    MuscleParameters {
        lm_max_stress: s.number(
            "lm_max_stress",
            d.lm_max_stress,
            "a finite number ≥ 0 (Pa)",
            nonneg,
            p,
        ),
        tm_max_stress: s.number(
            "tm_max_stress",
            d.tm_max_stress,
            "a finite number ≥ 0 (Pa)",
            nonneg,
            p,
        ),
    }
}

fn read_damping(s: &mut Section<'_>, p: &mut Problems) -> Damping {
    let model = s.choice("model", "mass-proportional", &["mass-proportional", "per-length"], p);
    let (Damping::MassProportional { rate }, Damping::PerLength { gamma }) =
        (Damping::default(), Damping::PAPER)
    else {
        unreachable!("the default damping is mass-proportional, the paper's per-length")
    };
    let nonneg = |x: f64| x >= 0.0;
    let rate = s.number("rate", rate, "a finite number ≥ 0 (1/s)", nonneg, p);
    let gamma = s.number("gamma", gamma, "a finite number ≥ 0 (kg/s)", nonneg, p);
    match model {
        "per-length" => Damping::PerLength { gamma },
        _ => Damping::MassProportional { rate },
    }
}

fn read_optimizer(s: &mut Section<'_>, p: &mut Problems) -> (OptimizerOptions, bool) {
    let names = [Method::ProjectedNewton.name(), Method::ForwardBackward.name()];
    let method = match s.choice("method", names[0], &names, p) {
        "forward-backward" => Method::ForwardBackward,
        _ => Method::ProjectedNewton,
    };
    let d = OptimizerOptions::new(method);
    let given = s.raw_present("max_iterations");
    let options = OptimizerOptions {
        method,
        tolerance: s.number(
            "tolerance",
            d.tolerance,
            "a finite number > 0 and < 1",
            |x| x > 0.0 && x < 1.0,
            p,
        ),
        max_iterations: s.integer("max_iterations", d.max_iterations as i64, 1, 100_000_000, p)
            as usize,
        extra_starts: s.integer("extra_starts", d.extra_starts as i64, 0, 4, p) as usize,
        step: s.number("step", d.step, POSITIVE, |x| x > 0.0, p),
        cancel: None,
    };
    (options, given)
}

fn read_simulation(s: &mut Section<'_>, p: &mut Problems) -> Simulation {
    let dt = dynamics_sim::Parameters::default().time_step;
    let Sampling::Rate(fps) = RecordOptions::default().sampling else {
        unreachable!("the default recording samples at a rate")
    };
    let sim = Simulation {
        dt: s.number("dt", dt, "a finite number > 0 (s)", |x| x > 0.0, p),
        final_time: s.number("final_time", 6.0, "a finite number > 0 (s)", |x| x > 0.0, p),
        record_fps: s.number("record_fps", fps, "a finite number > 0 (1/s)", |x| x > 0.0, p),
        allow_unstable_time_step: s.boolean("allow_unstable_time_step", false, p),
    };
    if sim.dt >= sim.final_time {
        p.push(
            s.field("dt"),
            sim.dt.to_string(),
            format!("a time step < final_time = {} s", sim.final_time),
        );
    }
    sim
}

fn read_switch_times(
    s: &mut Section<'_>,
    count: usize,
    default_spacing: f64,
    sim: &Simulation,
    p: &mut Problems,
) -> Vec<f64> {
    let field = s.field("switch_times");
    let times = match s.numbers("switch_times", p) {
        None => (0..count).map(|i| i as f64 * default_spacing).collect(),
        Some(t) => t,
    };
    if times.len() != count {
        p.push(&field, format!("{times:?}"), format!("{count} times (s), one per target"));
    } else if times.first().is_some_and(|t| *t != 0.0) {
        p.push(
            &field,
            format!("{times:?}"),
            "times starting at 0 s (the first activations act from the start)",
        );
    } else if times.windows(2).any(|w| w[1] <= w[0]) {
        p.push(&field, format!("{times:?}"), "strictly increasing times (s)");
    } else if times.last().is_some_and(|t| *t >= sim.final_time) {
        p.push(
            &field,
            format!("{times:?}"),
            format!("times below simulation.final_time = {} s", sim.final_time),
        );
    }
    times
}

fn read_reach(s: &mut Section<'_>, arm: &Arm, sim: &Simulation, p: &mut Problems) -> Task {
    let targets = s.points("targets", 1, p).unwrap_or_default();
    let mu_tip =
        s.number("mu_tip", Reach::PAPER_MU_TIP, "a finite number > 0 (1/m)", |x| x > 0.0, p);
    let field = s.field("targets");
    for (i, t) in targets.iter().enumerate() {
        if let Err(e) = Reach::new(*t, mu_tip).and_then(|r| r.validate(arm)) {
            p.push(format!("{field}[{i}]"), format!("{t:?}"), e.to_string());
        }
    }
    let count = targets.len().max(1);
    let switch_times = read_switch_times(s, count, sim.final_time / count as f64, sim, p);
    Task::Reach { targets, mu_tip, switch_times }
}

fn read_grasp(s: &mut Section<'_>, arm: &Arm, sim: &Simulation, p: &mut Problems) -> Task {
    let d = Grasp::default();
    let center = [d.disc().center.x, d.disc().center.y];
    let object_center = s.point("object_center", center, p);
    let object_radius =
        s.number("object_radius", d.disc().radius, "a finite number > 0 (m)", |x| x > 0.0, p);
    let mu_grasp = s.number("mu_grasp", d.mu_grasp, "a finite number > 0 (1/m)", |x| x > 0.0, p);
    let grasp_from = s.number(
        "grasp_from",
        d.from_fraction,
        "a fraction of the arm length in [0, 1)",
        |x| (0.0..1.0).contains(&x),
        p,
    );
    let grasp = match Grasp::paper(object_center, object_radius) {
        Ok(g) => Grasp { mu_grasp, from_fraction: grasp_from, ..g },
        Err(_) => d,
    };
    if let Err(e) = grasp.validate(arm) {
        p.push(s.field("object_center"), format!("{object_center:?}"), e.to_string());
    }
    let switch_times_given = s.raw_present("switch_times");
    let switch_times = read_switch_times(s, 1, 0.0, sim, p);
    let contact_stiffness = s.number(
        "contact_stiffness",
        Obstacle::DEFAULT_STIFFNESS,
        "a finite number ≥ 0 (N/m² per unit length of arm; 0 leaves the object out of the simulation)",
        |x| x >= 0.0,
        p,
    );
    if switch_times_given && contact_stiffness > 0.0 {
        p.push(s.field("switch_times"), format!("{switch_times:?}"), PLANNED_GRASP);
    }
    // A physical object must not overlap the arm at rest (straight along +x), where the
    // simulation starts: the penalty contact would start deep inside it.
    let disc = grasp.disc();
    let radii = arm.node_radii();
    let overlap = (0..=arm.elements).find(|&i| {
        let x = i as f64 * arm.element_length();
        (disc.center.x - x).hypot(disc.center.y) < disc.radius + radii[i]
    });
    if let (Some(i), true) = (overlap, contact_stiffness > 0.0) {
        p.push(
            s.field("object_center"),
            format!("{object_center:?} with object_radius {} m", disc.radius),
            format!(
                "an object clear of the arm at rest (straight along +x; this one overlaps node {i} at x = {:.4} m), or contact_stiffness = 0 for the paper's ghost object",
                i as f64 * arm.element_length()
            ),
        );
    }
    Task::Grasp { grasp, switch_times, contact_stiffness }
}

fn read_track(s: &mut Section<'_>, arm: &Arm, sim: &Simulation, p: &mut Problems) -> Task {
    let pos = |x: f64| x > 0.0;
    let path = CirclePath {
        center: s.point("center", [0.10, 0.10], p),
        radius: s.number("radius", 0.02, "a finite number > 0 (m)", pos, p),
        period: s.number("period", 4.0, "a finite number > 0 (s)", pos, p),
    };
    let mu_tip =
        s.number("mu_tip", Reach::PAPER_MU_TIP, "a finite number > 0 (1/m)", |x| x > 0.0, p);
    let max_rate = 1.0 / sim.dt;
    let replan_rate = s.number(
        "replan_rate",
        20.0,
        &format!("a finite number > 0 and ≤ 1/dt = {max_rate} (1/s)"),
        |x| x > 0.0 && x <= max_rate,
        p,
    );
    let lead = s.number("lead", 0.35, "a finite number ≥ 0 (s)", |x| x >= 0.0, p);
    // The target must be a valid reach all the way round (checked at 64 points).
    let field = s.field("center");
    if let Some(t) = (0..64)
        .map(|k| path.at(path.period * k as f64 / 64.0))
        .find(|t| Reach::new(*t, mu_tip).and_then(|r| r.validate(arm)).is_err())
    {
        p.push(
            &field,
            format!("{:?} with radius {} m", path.center, path.radius),
            format!("a circle whose every point is a valid reach target; {t:?} m is not"),
        );
    }
    if sim.final_time <= path.period {
        p.push(
            "simulation.final_time",
            sim.final_time.to_string(),
            format!(
                "a time > task.period = {} s (the error is measured after the first lap)",
                path.period
            ),
        );
    }
    Task::Track { path, mu_tip, replan_rate, lead }
}

fn read_range(s: &mut Section<'_>, name: &str, default: [f64; 2], p: &mut Problems) -> [f64; 2] {
    let r = s.point(name, default, p);
    if r[1] <= r[0] {
        p.push(s.field(name), format!("{r:?}"), "a range [low, high] with low < high");
    }
    r
}

fn read_workspace(s: &mut Section<'_>, p: &mut Problems) -> Task {
    let grid = match s.choice("grid", "cartesian", &["cartesian", "polar"], p) {
        "polar" => {
            let r_range = read_range(s, "r_range", [0.02, 0.24], p);
            if r_range[0] <= 0.0 {
                p.push(
                    s.field("r_range"),
                    format!("{r_range:?}"),
                    "radii > 0 m (the base itself is not a target)",
                );
            }
            Grid::Polar {
                r_range,
                theta_range: read_range(
                    s,
                    "theta_range",
                    [-std::f64::consts::PI, std::f64::consts::PI],
                    p,
                ),
                nr: s.integer("nr", 30, 1, 2000, p) as usize,
                ntheta: s.integer("ntheta", 90, 1, 2000, p) as usize,
            }
        }
        _ => Grid::Cartesian {
            x_range: read_range(s, "x_range", [-0.2, 0.2], p),
            y_range: read_range(s, "y_range", [-0.2, 0.2], p),
            nx: s.integer("nx", 60, 1, 2000, p) as usize,
            ny: s.integer("ny", 60, 1, 2000, p) as usize,
        },
    };
    Task::Workspace {
        grid,
        mu_tip: s.number(
            "mu_tip",
            Reach::PAPER_MU_TIP,
            "a finite number > 0 (1/m)",
            |x| x > 0.0,
            p,
        ),
        reach_tolerance: s.number(
            "reach_tolerance",
            1e-3,
            "a finite number > 0 (m)",
            |x| x > 0.0,
            p,
        ),
        warm_start: s.boolean("warm_start", true, p),
    }
}

fn read_activations(s: &mut Section<'_>, n: usize, p: &mut Problems) -> Activations {
    for key in spatial::ACTIVATION_KEYS.iter().filter(|k| !MUSCLE_NAMES.contains(k)) {
        if let Some(v) = s.raw(key) {
            p.push(
                s.field(key),
                reader::show(v),
                format!(
                    "only with [arm] dimension = 3; the planar keys are {}",
                    MUSCLE_NAMES.join(", ")
                ),
            );
        }
    }
    let profiles: Vec<Vec<f64>> = MUSCLE_NAMES
        .iter()
        .map(|name| {
            s.number_or_array(name, 0.0, n, "a number in [0, 1]", |x| (0.0..=1.0).contains(&x), p)
        })
        .collect();
    Activations::from_profiles(&profiles)
        .unwrap_or_else(|_| Activations::zeros(MUSCLE_NAMES.len(), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(text, Path::new("test.toml"))
    }

    #[test]
    fn empty_scenario_is_the_paper_arm_at_rest() {
        let s = parse("").unwrap();
        assert_eq!(s.arm, Arm::default());
        assert_eq!(s.task, Task::Statics { activations: Activations::zeros(3, 100) });
        assert_eq!(s.damping, Damping::default());
        assert_eq!(s.optimizer, OptimizerOptions::default());
    }

    #[test]
    fn every_problem_is_reported_with_file_field_value_and_allowed() {
        let err = parse(
            "[arm]\nlength = -0.2\nlenght = 3\nelements = 4\n[activations]\nlm_top = [0.1, 0.2]\ntm = 1.5\nlm_bottom = [0, 0, nan, 0]\n",
        )
        .unwrap_err();
        let msg = err.to_string();
        let fields: Vec<&str> = err.problems().iter().map(|p| p.field.as_str()).collect();
        assert!(msg.starts_with("scenario test.toml"), "{msg}");
        for f in [
            "arm.length",
            "arm.lenght",
            "activations.lm_top",
            "activations.tm",
            "activations.lm_bottom[2]",
        ] {
            assert!(fields.contains(&f), "{f} missing from {fields:?}");
        }
        assert!(msg.contains("-0.2") && msg.contains("> 0 (m)"), "{msg}");
        assert!(msg.contains("exactly 4 numbers"), "{msg}");
        assert!(msg.contains("known keys"), "{msg}");
    }

    #[test]
    fn reach_checks_targets_and_switch_times() {
        let err = parse("[task]\nkind = \"reach\"\ntargets = [[0.0, 0.0], [0.1, 0.1]]\nswitch_times = [0.0, 7.0]\n").unwrap_err();
        let fields: Vec<&str> = err.problems().iter().map(|p| p.field.as_str()).collect();
        assert!(
            fields.contains(&"task.targets[0]") && fields.contains(&"task.switch_times"),
            "{fields:?}"
        );
        let ok =
            parse("[task]\nkind = \"reach\"\ntargets = [[0.12, 0.14], [0.16, 0.06]]\n").unwrap();
        assert!(
            matches!(ok.task, Task::Reach { ref switch_times, .. } if switch_times == &vec![0.0, 3.0])
        );
    }

    #[test]
    fn a_physical_object_overlapping_the_resting_arm_is_refused_a_ghost_one_is_not() {
        let text = |k: f64| {
            format!(
                "[task]\nkind = \"grasp\"\nobject_center = [0.16, 0.0]\nobject_radius = 0.015\ncontact_stiffness = {k}\n"
            )
        };
        let err = parse(&text(1e4)).unwrap_err();
        let problem = err.problems().iter().find(|p| p.field == "task.object_center");
        assert!(problem.is_some_and(|p| p.allowed.contains("clear of the arm at rest")), "{err}");
        assert!(parse(&text(0.0)).is_ok());
        // Just clear of the tip's side: accepted.
        assert!(parse("[task]\nkind = \"grasp\"\nobject_center = [0.12, 0.12]\n").is_ok());
    }

    #[test]
    fn track_checks_its_path_rate_and_duration() {
        let err = parse("[task]\nkind = \"track\"\ncenter = [0.02, 0.0]\nreplan_rate = 1e9\n[simulation]\nfinal_time = 3.0\n").unwrap_err();
        let fields: Vec<&str> = err.problems().iter().map(|p| p.field.as_str()).collect();
        for f in ["task.center", "task.replan_rate", "simulation.final_time"] {
            assert!(fields.contains(&f), "{f} missing from {fields:?}");
        }
        let ok = parse("[task]\nkind = \"track\"\n[simulation]\nfinal_time = 8.0\n").unwrap();
        let Task::Track { path, replan_rate, .. } = ok.task else { panic!("{:?}", ok.task) };
        assert_eq!(
            (path.center, path.radius, path.period, replan_rate),
            ([0.1, 0.1], 0.02, 4.0, 20.0)
        );
    }

    #[test]
    fn wrong_types_and_syntax_errors_are_errors() {
        assert!(matches!(parse("[arm]\nelements = 10.5\n"), Err(ScenarioError::Invalid { .. })));
        assert!(matches!(parse("[arm\n"), Err(ScenarioError::Syntax { .. })));
        assert!(matches!(parse("arm = 3\n"), Err(ScenarioError::Invalid { .. })));
        assert!(matches!(parse("[task]\nkind = \"swim\"\n"), Err(ScenarioError::Invalid { .. })));
    }
}
