//! The 3D arm's scene for `viewer.html` (the same page, `"dimension": 3`): the spatial
//! recording decimated as the planar one, each drawn node's position `[x, y, z]` and its
//! director frame (a unit quaternion, 3 decimals), so the page can place every muscle
//! fibre of the seven groups on the deformed arm, `x = r + ρ φ(s) (cos ψ d1 + sin ψ d2)`,
//! `ψ = θ₀ + 2π turns s/L0`, and draw it in the top, side and end views and in a view the
//! user orbits. docs/viewer.md gives the JSON.

use super::{
    ArmFrame, Curves, FORMAT, FRAME_RATE, Frame, MAX_CURVE_POINTS, MAX_FRAMES, PieceView, decimals,
    decimate, drawn_nodes, round, significant,
};
use crate::Error;
use crate::run::{SpatialSimulationReport, SpatialSolutionSummary};
use muscle_energy::spatial::{GroupKind, SpatialEnergy};
use rod_kinematics::spatial::{Cylinder, SpatialPose};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Quaternion components in the page are rounded to this many decimals (1e-3: a fibre
/// 12 mm off the centreline moves by at most ≈ 25 µm).
pub const QUATERNION_DECIMALS: usize = 3;

/// Everything the page shows of a 3D run.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialScene {
    /// [`FORMAT`].
    pub format: &'static str,
    /// 3: points are `[x, y, z]` and frames carry the director frames.
    pub dimension: u8,
    /// `"simulate"` (given activations) or `"reach"`.
    pub task: &'static str,
    /// Shown above the arm.
    pub title: String,
    /// The arm's fixed geometry and its fibres.
    pub arm: SpatialArmView,
    /// The reach targets `[x, y, z]`, m, in order (target `k` in force from piece `k`).
    pub targets_m: Vec<[f64; 3]>,
    /// A grasp's cylinder as polylines `[[x, y, z], …]`, m: its two cap circles and
    /// [`CYLINDER_GENERATORS`] lines along its side (absent without an object).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub object_lines_m: Vec<Vec<[f64; 3]>>,
    /// The activations over time, as in the planar scene (per group, `N` values).
    pub schedule: Vec<PieceView>,
    /// The optimiser's result for each target (a reach).
    pub solutions: Vec<SpatialSolutionView>,
    /// Per piece of the schedule: the 3D statics of its activations and how close the
    /// simulated tip came to it before the next piece.
    pub intervals: Vec<IntervalView>,
    /// The motion, in time order: `centerline_m` and `tip_m` are `[x, y, z]`,
    /// `orientations_wxyz` one quaternion per drawn node.
    pub frames: Vec<Frame>,
    /// `H`, and the tip's distance to the target in force (reach) or to the statics of the
    /// piece in force (simulate).
    pub curves: Curves,
}

/// The spatial arm's fixed geometry.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialArmView {
    /// Rest length `L0`, m.
    pub length_m: f64,
    /// Elements `N`.
    pub elements: usize,
    /// Group names, in the order of [`PieceView::activations`].
    pub muscles: Vec<&'static str>,
    /// The transverse group's index (drawn on the centreline), if the arm has one.
    pub transverse: Option<usize>,
    /// The off-centre fibres (longitudinal and oblique), each drawn along the arm.
    pub fibres: Vec<FibreView>,
    /// Arc length of each drawn node, m, base first.
    pub nodes_s_m: Vec<f64>,
    /// Radius at each drawn node, m.
    pub radii_m: Vec<f64>,
}

/// One fibre: at `ρ = offset_fraction φ(s)` from the centreline, angle
/// `ψ = angle_rad + 2π turns s/L0` from `d1` toward `d2`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FibreView {
    /// Its group's index in [`SpatialArmView::muscles`].
    pub group: usize,
    /// `θ₀`, rad.
    pub angle_rad: f64,
    /// `ρ / φ`.
    pub offset_fraction: f64,
    /// Signed turns over the rest length (0: longitudinal).
    pub turns: f64,
}

/// The optimiser's numbers for one 3D target.
#[derive(Clone, Debug, Serialize)]
pub struct SpatialSolutionView {
    /// The target `[x, y, z]`, m.
    pub target_m: [f64; 3],
    /// `J`, m.
    pub cost_m: f64,
    /// The static tip `[x, y, z]`, m.
    pub static_tip_m: [f64; 3],
    /// Static tip to target, m.
    pub tip_error_m: f64,
    /// Optimiser wall time, s.
    pub optimizer_seconds: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Whether the optimiser met its tolerance.
    pub converged: bool,
}

/// One constant interval of the run.
#[derive(Clone, Debug, Serialize)]
pub struct IntervalView {
    /// Its start, s.
    pub start_s: f64,
    /// The tip of the 3D statics of its activations, m (`null`: not solved).
    pub static_tip_m: Option<[f64; 3]>,
    /// The simulated tip's distance from it at the interval's end, m.
    pub settled_tip_error_m: Option<f64>,
}

impl SpatialArmView {
    /// The geometry of `energy`'s arm drawn at `nodes` (from [`drawn_nodes`]), and its fibres.
    pub fn of(energy: &SpatialEnergy, nodes: &[usize]) -> Self {
        let arm = energy.arm();
        let ell = arm.element_length();
        let mut transverse = None;
        let mut fibres = Vec::new();
        for (g, group) in energy.groups().iter().enumerate() {
            match &group.kind {
                GroupKind::Transverse { .. } => transverse = Some(g),
                GroupKind::Helical { angles, offset_fraction, turns, .. } => {
                    fibres.extend(angles.iter().map(|&a| FibreView {
                        group: g,
                        angle_rad: decimals(a, 9),
                        offset_fraction: *offset_fraction,
                        turns: *turns,
                    }))
                }
            }
        }
        Self {
            length_m: arm.length,
            elements: arm.elements,
            muscles: energy.groups().iter().map(|g| g.name).collect(),
            transverse,
            fibres,
            nodes_s_m: nodes.iter().map(|&i| decimals(i as f64 * ell, 9)).collect(),
            radii_m: nodes.iter().map(|&i| decimals(arm.radius_at(i as f64 * ell), 9)).collect(),
        }
    }
}

/// The 3D frame at `t_s` of the arm at `poses`, drawn at `nodes`.
pub fn spatial_frame(t_s: f64, poses: &[SpatialPose], nodes: &[usize]) -> Frame {
    let point = |p: &SpatialPose| p.position.iter().map(|&v| round(v)).collect::<Vec<f64>>();
    let quaternion =
        |p: &SpatialPose| p.quaternion_wxyz().map(|v| decimals(v, QUATERNION_DECIMALS));
    Frame {
        t_s: decimals(t_s, 6),
        arms: vec![ArmFrame {
            centerline_m: nodes.iter().map(|&i| point(&poses[i])).collect(),
            tip_m: poses.last().map_or(vec![0.0; 3], point),
            orientations_wxyz: Some(nodes.iter().map(|&i| quaternion(&poses[i])).collect()),
        }],
        target_m: None,
    }
}

/// Segments of each drawn cap circle of a cylinder.
pub const CYLINDER_SEGMENTS: usize = 48;

/// Lines drawn along a cylinder's side, evenly around it.
pub const CYLINDER_GENERATORS: usize = 12;

/// `cylinder` as polylines (m): its two cap circles, then [`CYLINDER_GENERATORS`] straight
/// lines from cap to cap. In an orthographic view the outermost of them trace its outline.
pub fn cylinder_lines(cylinder: &Cylinder) -> Vec<Vec<[f64; 3]>> {
    let a = cylinder.axis;
    let e = nalgebra::Vector3::ith(a.iamin(), 1.0);
    let u = (e - e.dot(&a) * a).normalize();
    let v = a.cross(&u);
    let half = 0.5 * cylinder.length * a;
    let rim = |k: usize, n: usize| {
        let t = std::f64::consts::TAU * k as f64 / n as f64;
        cylinder.radius * (t.cos() * u + t.sin() * v)
    };
    let point = |p: nalgebra::Vector3<f64>| p.map(round).into();
    let mut lines: Vec<Vec<[f64; 3]>> = [-1.0, 1.0]
        .iter()
        .map(|&side| {
            (0..=CYLINDER_SEGMENTS)
                .map(|k| point(cylinder.center + side * half + rim(k, CYLINDER_SEGMENTS)))
                .collect()
        })
        .collect();
    lines.extend((0..CYLINDER_GENERATORS).map(|k| {
        let r = rim(k, CYLINDER_GENERATORS);
        vec![point(cylinder.center - half + r), point(cylinder.center + half + r)]
    }));
    lines
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// The scene of the 3D run `run`; `solutions` are the reach's optima, one per target in
/// the order of the run's pieces (empty for a simulation under given activations).
pub fn spatial_scene(
    run: &SpatialSimulationReport,
    solutions: &[SpatialSolutionSummary],
) -> SpatialScene {
    scene_of(run, solutions, None)
}

/// The scene of a 3D grasp's run `run` with its object `cylinder` drawn; the tip-error
/// curve measures the distance to the static tip of the plan's stage in force.
pub fn spatial_grasp_scene(run: &SpatialSimulationReport, cylinder: &Cylinder) -> SpatialScene {
    scene_of(run, &[], Some(cylinder))
}

fn scene_of(
    run: &SpatialSimulationReport,
    solutions: &[SpatialSolutionSummary],
    object: Option<&Cylinder>,
) -> SpatialScene {
    let energy = &run.energy;
    let nodes = drawn_nodes(energy.elements() + 1);
    let schedule: Vec<PieceView> = run
        .schedule
        .pieces()
        .iter()
        .map(|p| PieceView::of(p.start, p.ramp, &p.activations))
        .collect();
    let summary = &run.summary;
    let intervals: Vec<IntervalView> = schedule
        .iter()
        .enumerate()
        .map(|(k, p)| IntervalView {
            start_s: p.start_s,
            static_tip_m: summary.static_tip.get(k).copied().flatten().map(|t| t.map(round)),
            settled_tip_error_m: summary.settled_tip_error.get(k).copied().flatten(),
        })
        .collect();
    let targets: Vec<[f64; 3]> = solutions.iter().map(|s| s.target).collect();
    // What the tip-error curve measures at time t: the target, or the statics, in force.
    let aim = |t: f64| -> Option<[f64; 3]> {
        let k = schedule.partition_point(|p| p.start_s <= t).saturating_sub(1);
        if targets.is_empty() {
            intervals.get(k).and_then(|i| i.static_tip_m)
        } else {
            targets.get(k.min(targets.len() - 1)).copied()
        }
    };
    let rec = &run.recording;
    let times: Vec<f64> = rec.samples.iter().map(|s| s.time).collect();
    let frames = decimate(&times, FRAME_RATE, MAX_FRAMES)
        .into_iter()
        .filter_map(|k| rec.shape(k).map(|poses| spatial_frame(times[k], poses, &nodes)))
        .collect();
    let curve_points = decimate(&times, f64::INFINITY, MAX_CURVE_POINTS);
    let curves = Curves {
        t_s: curve_points.iter().map(|&k| decimals(times[k], 6)).collect(),
        energy_j: curve_points
            .iter()
            .map(|&k| significant(rec.samples[k].energy.total()))
            .collect(),
        tip_error_m: curve_points
            .iter()
            .map(|&k| {
                aim(times[k])
                    .map_or(0.0, |a| significant(distance(rec.samples[k].tip.position.into(), a)))
            })
            .collect(),
    };
    let (task, title) = if object.is_some() {
        ("grasp", format!("octoarm 3D grasp of a cylinder: {} stages", schedule.len() - 1))
    } else if solutions.is_empty() {
        ("simulate", format!("octoarm 3D simulation: {} intervals", schedule.len()))
    } else {
        ("reach", format!("octoarm 3D reach: {} targets", solutions.len()))
    };
    SpatialScene {
        format: FORMAT,
        dimension: 3,
        task,
        title,
        arm: SpatialArmView::of(energy, &nodes),
        targets_m: targets,
        object_lines_m: object.map_or(Vec::new(), cylinder_lines),
        schedule,
        solutions: solutions
            .iter()
            .map(|s| SpatialSolutionView {
                target_m: s.target,
                cost_m: s.cost.total,
                static_tip_m: s.static_tip,
                tip_error_m: s.static_tip_error,
                optimizer_seconds: s.optimizer.seconds,
                iterations: s.optimizer.iterations,
                converged: s.optimizer.converged,
            })
            .collect(),
        intervals,
        frames,
        curves,
    }
}

/// The page of `scene`.
pub fn spatial_viewer_html(scene: &SpatialScene) -> String {
    super::page(&serde_json::to_string(scene).expect("a scene serialises: string keys only"))
}

/// Writes `dir/viewer.html` (and, with the `figures` feature, `dir/motion.gif`) of the 3D
/// run `run`; `solutions` as in [`spatial_scene`]. The files written.
pub fn write_spatial_viewer(
    dir: &Path,
    run: &SpatialSimulationReport,
    solutions: &[SpatialSolutionSummary],
) -> Result<Vec<PathBuf>, Error> {
    write_scene(dir, &spatial_scene(run, solutions))
}

/// Writes `dir/viewer.html` (and, with the `figures` feature, `dir/motion.gif`) of the 3D
/// grasp's run `run` with its object `cylinder`. The files written.
pub fn write_spatial_grasp_viewer(
    dir: &Path,
    run: &SpatialSimulationReport,
    cylinder: &Cylinder,
) -> Result<Vec<PathBuf>, Error> {
    write_scene(dir, &spatial_grasp_scene(run, cylinder))
}

fn write_scene(dir: &Path, scene: &SpatialScene) -> Result<Vec<PathBuf>, Error> {
    let page = super::write_atomic(dir, "viewer.html", spatial_viewer_html(scene).as_bytes())?;
    #[cfg(feature = "figures")]
    let files = vec![page, crate::figures::motion::write_spatial_motion_gif(dir, scene)?];
    #[cfg(not(feature = "figures"))]
    let files = vec![page];
    Ok(files)
}
