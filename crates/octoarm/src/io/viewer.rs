//! `viewer.html`: one self-contained page (no network, no build step) that plays a run
//! back — the arm drawn with its width and its muscles' activations coloured, the targets
//! or the object, play/pause, a time slider, speed, and the energy and tip-error curves
//! with a cursor at the current time. The page is `assets/viewer.html` (hand-written
//! JavaScript on a canvas); the run is inlined into it as the JSON of a [`Scene`]
//! (docs/viewer.md). `cargo xtask serve` serves the same page with a live scene.
//!
//! The recording is decimated for the page: at most [`FRAME_RATE`] frames per simulated
//! second (and [`MAX_FRAMES`] in all), at most [`MAX_DRAWN_NODES`] nodes per frame (the
//! tip always kept), positions rounded to [`POSITION_RESOLUTION`].

use super::write_atomic;
use crate::Error;
use crate::run::{TaskReport, TrackReport};
use dynamics_sim::Recording;
use muscle_energy::MUSCLE_NAMES;
use rod_kinematics::{Arm, Pose};
use serde::Serialize;
use std::path::{Path, PathBuf};

pub mod spatial;

/// The page, with `/*OCTOARM_SCENE*/null` where the scene's JSON goes.
pub const VIEWER_PAGE: &str = include_str!("../../assets/viewer.html");

/// What the page replaces with the scene.
const SCENE_SLOT: &str = "/*OCTOARM_SCENE*/null";

/// The version tag of the scene JSON.
pub const FORMAT: &str = "octoarm-viewer/1";

/// Most frames per simulated second the page gets, Hz.
pub const FRAME_RATE: f64 = 25.0;

/// Most frames in one page.
pub const MAX_FRAMES: usize = 1500;

/// Most points of a curve (energy, tip error).
pub const MAX_CURVE_POINTS: usize = 1500;

/// Most nodes drawn per frame.
pub const MAX_DRAWN_NODES: usize = 51;

/// Positions in the page are rounded to this, m (10 µm: far below a pixel).
pub const POSITION_RESOLUTION: f64 = 1e-5;

/// Everything the page shows.
#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    /// [`FORMAT`].
    pub format: &'static str,
    /// `"reach"`, `"grasp"` or `"track"`.
    pub task: &'static str,
    /// Shown above the arm.
    pub title: String,
    /// The arm's fixed geometry.
    pub arm: ArmView,
    /// The reach targets `[x, y]`, m, in order.
    pub targets_m: Vec<[f64; 2]>,
    /// The grasped object.
    pub object: Option<ObjectView>,
    /// The activations over time: piece `k` ramps linearly from piece `k − 1`'s over
    /// `ramp_s` from `start_s`, then holds.
    pub schedule: Vec<PieceView>,
    /// The optimiser's result for each target (one for a grasp).
    pub solutions: Vec<SolutionView>,
    /// The motion, in time order.
    pub frames: Vec<Frame>,
    /// Energy and tip error at the recorded samples.
    pub curves: Curves,
}

/// The arm's fixed geometry: the drawn nodes' arc length and radius.
#[derive(Clone, Debug, Serialize)]
pub struct ArmView {
    /// Rest length `L0`, m.
    pub length_m: f64,
    /// Elements `N` (the activations have `N` values per muscle).
    pub elements: usize,
    /// Muscle names, in the order of [`PieceView::activations`].
    pub muscles: Vec<&'static str>,
    /// Arc length of each drawn node, m, base first (a frame's centreline has one point each).
    pub nodes_s_m: Vec<f64>,
    /// Radius at each drawn node, m.
    pub radii_m: Vec<f64>,
}

/// A circular object, m.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ObjectView {
    /// Centre `[x, y]`, m.
    pub center_m: [f64; 2],
    /// Radius, m.
    pub radius_m: f64,
}

/// One piece of the activation schedule.
#[derive(Clone, Debug, Serialize)]
pub struct PieceView {
    /// When its ramp begins, s.
    pub start_s: f64,
    /// Ramp duration, s (0: a switch).
    pub ramp_s: f64,
    /// Per muscle, `N` activations in [0, 1], base first.
    pub activations: Vec<Vec<f64>>,
}

/// The optimiser's numbers for one target.
#[derive(Clone, Debug, Serialize)]
pub struct SolutionView {
    /// The target `[x, y]`, m (reach only).
    pub target_m: Option<[f64; 2]>,
    /// `J`, m.
    pub cost_m: f64,
    /// The static tip `[x, y]`, m.
    pub static_tip_m: [f64; 2],
    /// Static tip to target, m (reach only).
    pub tip_error_m: Option<f64>,
    /// Optimiser wall time, s.
    pub optimizer_seconds: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Whether the optimiser met its tolerance.
    pub converged: bool,
}

/// The arm at one time: the frame of the `scene_state`-like message (docs/viewer.md).
#[derive(Clone, Debug, Serialize)]
pub struct Frame {
    /// Simulated time, s.
    pub t_s: f64,
    /// One entry per arm (one planar arm today).
    pub arms: Vec<ArmFrame>,
    /// A moving target's position at `t_s` `[x, y]`, m (a tracking run); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_m: Option<[f64; 2]>,
}

/// One arm in a frame.
#[derive(Clone, Debug, Serialize)]
pub struct ArmFrame {
    /// The drawn nodes `[x, y]` (planar arm) or `[x, y, z]`, m, base first.
    pub centerline_m: Vec<Vec<f64>>,
    /// The tip `[x, y]` or `[x, y, z]`, m.
    pub tip_m: Vec<f64>,
    /// The 3D arm: each drawn node's director frame, a unit quaternion `[w, x, y, z]`
    /// (`d_k = q e_k`); absent for the planar arm, whose frame its centreline gives.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientations_wxyz: Option<Vec<[f64; 4]>>,
}

/// Curves over time.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Curves {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// `H = T + V_h(α)`, J.
    #[serde(rename = "energy_J")]
    pub energy_j: Vec<f64>,
    /// Reach: the tip's distance to the current target; grasp: to the static grasp's tip, m.
    pub tip_error_m: Vec<f64>,
}

/// `v` rounded to `decimals` decimal places, as the shortest number that prints so.
fn decimals(v: f64, decimals: usize) -> f64 {
    format!("{v:.decimals$}").parse().unwrap_or(v)
}

/// `v` rounded to [`POSITION_RESOLUTION`] (5 decimal places of a metre).
fn round(v: f64) -> f64 {
    decimals(v, 5)
}

/// `v` to 4 significant digits.
fn significant(v: f64) -> f64 {
    format!("{v:.3e}").parse().unwrap_or(v)
}

/// The nodes drawn of an arm of `nodes` nodes: every `k`-th, the tip always.
pub fn drawn_nodes(nodes: usize) -> Vec<usize> {
    let stride = nodes.saturating_sub(1).div_ceil(MAX_DRAWN_NODES - 1).max(1);
    let mut kept: Vec<usize> = (0..nodes).step_by(stride).collect();
    if kept.last() != Some(&(nodes - 1)) {
        kept.push(nodes - 1);
    }
    kept
}

impl ArmView {
    /// The geometry of `arm`, drawn at `nodes` (from [`drawn_nodes`]).
    pub fn of(arm: &Arm, nodes: &[usize]) -> Self {
        let radii = arm.node_radii();
        let ell = arm.element_length();
        Self {
            length_m: arm.length,
            elements: arm.elements,
            muscles: MUSCLE_NAMES.to_vec(),
            nodes_s_m: nodes.iter().map(|&i| decimals(i as f64 * ell, 9)).collect(),
            radii_m: nodes.iter().map(|&i| decimals(radii[i], 9)).collect(),
        }
    }
}

impl Frame {
    /// The frame at `t_s` of the arm at `poses`, drawn at `nodes`.
    pub fn of(t_s: f64, poses: &[Pose], nodes: &[usize]) -> Self {
        let centerline_m: Vec<Vec<f64>> =
            nodes.iter().map(|&i| vec![round(poses[i].x), round(poses[i].y)]).collect();
        let tip = poses.last().map_or(vec![0.0; 2], |p| vec![round(p.x), round(p.y)]);
        Self {
            t_s: decimals(t_s, 6),
            arms: vec![ArmFrame { centerline_m, tip_m: tip, orientations_wxyz: None }],
            target_m: None,
        }
    }
}

impl PieceView {
    /// The piece starting at `start_s`, ramping over `ramp_s`, to `activations`.
    pub fn of(start_s: f64, ramp_s: f64, activations: &muscle_energy::Activations) -> Self {
        Self {
            start_s,
            ramp_s,
            activations: (0..activations.muscles())
                .map(|m| activations.profile(m).into_iter().map(|a| decimals(a, 4)).collect())
                .collect(),
        }
    }
}

/// The sample indices a page shows of `times` (s): at most one per `1 / rate` and `most`
/// in all, the first and last kept.
fn decimate(times: &[f64], rate: f64, most: usize) -> Vec<usize> {
    let n = times.len();
    if n == 0 {
        return Vec::new();
    }
    let span = times[n - 1] - times[0];
    let interval = (1.0 / rate).max(span / (most.max(2) - 1) as f64);
    let mut kept = vec![0];
    for k in 1..n {
        if times[k] - times[*kept.last().expect("kept is not empty")] >= interval * (1.0 - 1e-9) {
            kept.push(k);
        }
    }
    if *kept.last().expect("kept is not empty") != n - 1 {
        kept.push(n - 1);
    }
    kept
}

/// The scene of a finished (or stopped) reach or grasp.
pub fn scene(report: &TaskReport) -> Scene {
    let summary = &report.summary;
    let arm = report.energy.arm();
    let nodes = drawn_nodes(arm.elements + 1);
    let schedule: Vec<PieceView> = match &summary.plan {
        Some(plan) => {
            let rest = muscle_energy::Activations::zeros(
                report.energy.muscle_count(),
                report.energy.elements(),
            );
            std::iter::once(PieceView::of(0.0, 0.0, &rest))
                .chain(plan.stages.iter().map(|st| {
                    PieceView {
                        start_s: st.start,
                        ramp_s: st.ramp,
                        activations: MUSCLE_NAMES
                            .iter()
                            .filter_map(|m| st.activations.get(m))
                            .map(|row| row.iter().map(|&a| decimals(a, 4)).collect())
                            .collect(),
                    }
                }))
                .collect()
        }
        None => {
            let switches = summary
                .parameters
                .task
                .get("switch_times")
                .and_then(|v| serde_json::from_value::<Vec<f64>>(v.clone()).ok())
                .unwrap_or_default();
            switches
                .iter()
                .zip(&report.solutions)
                .map(|(&at, s)| PieceView::of(at, 0.0, &s.activations))
                .collect()
        }
    };
    let solutions = summary
        .solutions
        .iter()
        .map(|s| SolutionView {
            target_m: s.target,
            cost_m: s.cost.total,
            static_tip_m: [s.static_tip[0], s.static_tip[1]],
            tip_error_m: s.static_tip_error,
            optimizer_seconds: s.optimizer.seconds,
            iterations: s.optimizer.iterations,
            converged: s.optimizer.converged,
        })
        .collect();
    let (frames, curves) = match &report.recording {
        Some(rec) => motion(rec, &nodes, &schedule, report),
        None => {
            // Optimised only: the static arms, one frame per target at its switch time.
            let frames = report
                .solutions
                .iter()
                .zip(&schedule)
                .map(|(s, p)| Frame::of(p.start_s, &s.equilibrium.poses, &nodes))
                .collect();
            (frames, Curves::default())
        }
    };
    let title = match summary.task {
        "grasp" => "octoarm grasp".to_string(),
        _ => format!("octoarm reach: {} targets", report.solutions.len()),
    };
    Scene {
        format: FORMAT,
        task: summary.task,
        title,
        arm: ArmView::of(arm, &nodes),
        targets_m: report.targets.iter().flatten().copied().collect(),
        object: summary
            .object
            .as_ref()
            .map(|o| ObjectView { center_m: o.center, radius_m: o.radius }),
        schedule,
        solutions,
        frames,
        curves,
    }
}

/// The scene of a tracking run: the moving-target motion, each frame with the target
/// where it was then, and the tip's distance to it. The re-planned activations are not
/// recorded, so the arm is drawn uncoloured.
pub fn track_scene(report: &TrackReport) -> Scene {
    let arm = report.energy.arm();
    let nodes = drawn_nodes(arm.elements + 1);
    let (rec, path) = (&report.recording, report.summary.path);
    let times = rec.times();
    let frames = decimate(&times, FRAME_RATE, MAX_FRAMES)
        .into_iter()
        .filter(|&k| !rec.shape(k).is_empty())
        .map(|k| Frame {
            target_m: Some(path.at(times[k]).map(round)),
            ..Frame::of(times[k], rec.shape(k), &nodes)
        })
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
                let (tip, q) = (rec.samples[k].tip, path.at(times[k]));
                significant((tip.x - q[0]).hypot(tip.y - q[1]))
            })
            .collect(),
    };
    Scene {
        format: FORMAT,
        task: "track",
        title: format!(
            "octoarm track: a target on a {:.0} mm circle, {} s per lap",
            1e3 * path.radius,
            path.period
        ),
        arm: ArmView::of(arm, &nodes),
        targets_m: Vec::new(),
        object: None,
        schedule: Vec::new(),
        solutions: Vec::new(),
        frames,
        curves,
    }
}

/// The decimated frames and curves of `rec`.
fn motion(
    rec: &Recording,
    nodes: &[usize],
    schedule: &[PieceView],
    report: &TaskReport,
) -> (Vec<Frame>, Curves) {
    let times = rec.times();
    let frames = decimate(&times, FRAME_RATE, MAX_FRAMES)
        .into_iter()
        .filter(|&k| !rec.shape(k).is_empty())
        .map(|k| Frame::of(times[k], rec.shape(k), nodes))
        .collect();
    let aim = |t: f64| -> [f64; 2] {
        let k = schedule.partition_point(|p| p.start_s <= t).saturating_sub(1);
        match report.targets.get(k).copied().flatten() {
            Some(target) => target,
            None => report.solutions.first().map_or([0.0; 2], |s| {
                let tip = s.static_tip();
                [tip.x, tip.y]
            }),
        }
    };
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
                let (tip, a) = (rec.samples[k].tip, aim(times[k]));
                significant((tip.x - a[0]).hypot(tip.y - a[1]))
            })
            .collect(),
    };
    (frames, curves)
}

/// The page with `scene_json` (the JSON of a [`Scene`], or of the server's live scene)
/// inlined.
pub fn page(scene_json: &str) -> String {
    // Inside <script>, "</" could close the element: JSON allows it escaped as "<\/".
    VIEWER_PAGE.replacen(SCENE_SLOT, &scene_json.replace("</", "<\\/"), 1)
}

/// The page of `scene`.
pub fn viewer_html(scene: &Scene) -> String {
    page(&serde_json::to_string(scene).expect("a scene serialises: string keys only"))
}

/// Writes `dir/viewer.html` of `report`.
pub fn write_viewer(dir: &Path, report: &TaskReport) -> Result<PathBuf, Error> {
    write_scene(dir, &scene(report))
}

/// Writes `dir/viewer.html` of `scene`.
pub fn write_scene(dir: &Path, scene: &Scene) -> Result<PathBuf, Error> {
    write_atomic(dir, "viewer.html", viewer_html(scene).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_nodes_keep_base_and_tip_within_the_limit() {
        for nodes in [3, 11, 51, 52, 101, 201, 1001] {
            let kept = drawn_nodes(nodes);
            assert_eq!(kept[0], 0);
            assert_eq!(*kept.last().unwrap(), nodes - 1);
            assert!(kept.len() <= MAX_DRAWN_NODES + 1, "{nodes}: {}", kept.len());
            assert!(kept.windows(2).all(|w| w[0] < w[1]));
        }
        assert_eq!(drawn_nodes(51).len(), 51);
    }

    #[test]
    fn decimation_keeps_ends_and_spacing() {
        let times: Vec<f64> = (0..=600).map(|k| k as f64 * 0.01).collect();
        let kept = decimate(&times, 25.0, 1500);
        assert_eq!(kept.first(), Some(&0));
        assert_eq!(kept.last(), Some(&600));
        assert_eq!(kept.len(), 151);
        let few = decimate(&times, 1e9, 11);
        assert_eq!(few.len(), 11);
    }

    #[test]
    fn page_inlines_the_scene_once_and_cannot_close_its_script() {
        let html = page(r#"{"title":"</script><b>"}"#);
        assert!(!html.contains(SCENE_SLOT));
        assert!(html.contains(r#"{"title":"<\/script><b>"}"#));
        assert_eq!(html.matches("</script>").count(), VIEWER_PAGE.matches("</script>").count());
    }
}
