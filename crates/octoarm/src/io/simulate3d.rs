//! The files of a 3D simulation: `summary.json`, and `shapes.npz` in PyElastica's layout
//! for one rod — `position_collection` (1, n_t, 3, N + 1) per node, m;
//! `director_collection` (1, n_t, 3, 3, N) per element, rows `d1, d2, d3` of the element's
//! midpoint frame (`director_collection[0, t, i, :, j]` is `d_{i+1}` of element `j`), as
//! PyElastica stores its directors; `radius_collection` (1, n_t, N) per element, m; and
//! `time` (n_t,), s. Then `viewer.html` and `motion.gif` of the motion ([`super::viewer::spatial`]).

use super::{NpyArray, write_npz};
use crate::Error;
use crate::run::{RunOptions, Silent, SpatialSimulationReport, simulate3d};
use crate::scenario::SpatialScenario;
use dynamics_sim::spatial::SpatialRecording;
use rod_kinematics::spatial::{SpatialArm, midpoint_frames};
use std::path::{Path, PathBuf};

/// Simulates `scenario` and writes its files into `out_dir`; a run that diverged writes what
/// it recorded and returns its failure in the report.
pub fn write_simulate3d(
    scenario: &SpatialScenario,
    options: &RunOptions,
    out_dir: &Path,
) -> Result<(SpatialSimulationReport, Vec<PathBuf>), Error> {
    let report = simulate3d(scenario, options, &mut Silent)?;
    let files = write_simulation3d_files(&report, scenario.arm.clone(), out_dir)?;
    Ok((report, files))
}

/// Writes `summary.json`, `shapes.npz`, `viewer.html` and (with the `figures` feature)
/// `motion.gif` of `report` (arm `arm`) into `out_dir`.
pub fn write_simulation3d_files(
    report: &SpatialSimulationReport,
    arm: SpatialArm,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, Error> {
    let shapes = write_spatial_shapes(out_dir, "shapes.npz", &arm, &report.recording)?;
    let summary = super::write_json(out_dir, "summary.json", &report.summary)?;
    let mut files = vec![summary, shapes];
    files.extend(super::viewer::spatial::write_spatial_viewer(out_dir, report, &[])?);
    Ok(files)
}

/// Writes `dir/name` from the shapes of `recording` (arm `arm`).
pub fn write_spatial_shapes(
    dir: &Path,
    name: &str,
    arm: &SpatialArm,
    recording: &SpatialRecording,
) -> Result<PathBuf, Error> {
    let (n, nodes) = (arm.elements, arm.elements + 1);
    let n_t = recording.samples.len().min(recording.shapes.len() / nodes);
    let time: Vec<f64> = recording.samples[..n_t].iter().map(|s| s.time).collect();
    let mut positions = vec![0.0; n_t * 3 * nodes];
    let mut directors = vec![0.0; n_t * 9 * n];
    for t in 0..n_t {
        let poses = &recording.shapes[t * nodes..(t + 1) * nodes];
        for (i, pose) in poses.iter().enumerate() {
            for k in 0..3 {
                positions[(t * 3 + k) * nodes + i] = pose.position[k];
            }
        }
        for (j, frame) in midpoint_frames(poses).iter().enumerate() {
            // Columns of the rotation are d1, d2, d3: row r of Q is column r of it.
            let m = frame.to_rotation_matrix().into_inner();
            for r in 0..3 {
                for c in 0..3 {
                    directors[((t * 3 + r) * 3 + c) * n + j] = m[(c, r)];
                }
            }
        }
    }
    let radii: Vec<f64> =
        (0..n_t).flat_map(|_| arm.sections().into_iter().map(|s| s.radius)).collect();
    write_npz(
        dir,
        name,
        &[
            NpyArray { name: "time", shape: vec![n_t], data: &time },
            NpyArray {
                name: "position_collection",
                shape: vec![1, n_t, 3, nodes],
                data: &positions,
            },
            NpyArray {
                name: "director_collection",
                shape: vec![1, n_t, 3, 3, n],
                data: &directors,
            },
            NpyArray { name: "radius_collection", shape: vec![1, n_t, n], data: &radii },
        ],
    )
}
