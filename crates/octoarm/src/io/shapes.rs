//! `shapes.npz`: the arm over time in PyElastica's layout for one rod
//! (`position_collection` (1, n_t, 3, N + 1), `radius_collection` (1, n_t, N + 1): per
//! node) and the keys GazzolaLab's Blender converter reads (`position_history`
//! (n_t, 3, N + 1), `radius_history` (n_t, N): per element), with `time` (n_t,), s.

use super::{NpyArray, write_npz};
use crate::Error;
use rod_kinematics::Arm;
use std::path::{Path, PathBuf};

/// Writes `dir/name` for the arm `arm` sampled at `time` (s), with `positions` its node
/// positions in the `(n_t, 3, N + 1)` layout of
/// [`dynamics_sim::Recording::position_collection`], m.
pub fn write_shapes(
    dir: &Path,
    name: &str,
    arm: &Arm,
    time: &[f64],
    positions: &[f64],
) -> Result<PathBuf, Error> {
    let n_t = time.len();
    let n_nodes = arm.elements + 1;
    if positions.len() != n_t * 3 * n_nodes {
        return Err(Error::Output {
            path: dir.join(name),
            source: std::io::Error::other(format!(
                "{} positions for {n_t} times of {n_nodes} nodes: expected {} in the (n_t, 3, N + 1) layout",
                positions.len(),
                n_t * 3 * n_nodes
            )),
        });
    }
    let node_radii = arm.node_radii();
    let element_radii: Vec<f64> = (0..arm.elements).map(|j| arm.section(j).radius).collect();
    let rad_nodes: Vec<f64> = (0..n_t).flat_map(|_| node_radii.iter().copied()).collect();
    let rad_elements: Vec<f64> = (0..n_t).flat_map(|_| element_radii.iter().copied()).collect();
    write_npz(
        dir,
        name,
        &[
            NpyArray { name: "time", shape: vec![n_t], data: time },
            NpyArray {
                name: "position_collection",
                shape: vec![1, n_t, 3, n_nodes],
                data: positions,
            },
            NpyArray { name: "radius_collection", shape: vec![1, n_t, n_nodes], data: &rad_nodes },
            NpyArray { name: "position_history", shape: vec![n_t, 3, n_nodes], data: positions },
            NpyArray {
                name: "radius_history",
                shape: vec![n_t, arm.elements],
                data: &rad_elements,
            },
        ],
    )
}
