//! The files of a 3D grasp: `summary.json`; `shapes.npz`, `viewer.html` and `motion.gif` of
//! the simulation with the cylinder drawn (not with `--statics-only`); and (feature
//! `figures`) the optimal grasp in three views with the cylinder, `arm3d-grasp.svg`/`.png`.

use super::write_spatial_shapes;
use crate::Error;
use crate::run::{Observer, RunOptions, SpatialGraspSummary, grasp3d};
use crate::scenario::SpatialGraspScenario;
use std::path::{Path, PathBuf};

/// Optimises, plans and simulates the 3D grasp scenario `scenario`, reporting progress to
/// `observer`, and writes its files into `out_dir` (nothing is written if the run fails
/// before the simulation).
pub fn write_grasp3d(
    scenario: &SpatialGraspScenario,
    options: &RunOptions,
    observer: &mut dyn Observer,
    out_dir: &Path,
) -> Result<(SpatialGraspSummary, Vec<PathBuf>), Error> {
    let report = grasp3d(scenario, options, observer)?;
    let cylinder = &scenario.grasp.cylinder;
    let mut files = vec![super::write_json(out_dir, "summary.json", &report.summary)?];
    if let Some(simulation) = &report.simulation {
        files.push(write_spatial_shapes(
            out_dir,
            "shapes.npz",
            &scenario.arm,
            &simulation.recording,
        )?);
        files.extend(super::viewer::spatial::write_spatial_grasp_viewer(
            out_dir, simulation, cylinder,
        )?);
    }
    #[cfg(feature = "figures")]
    {
        use crate::figures::spatial::SpatialArmFigure;
        use crate::figures::{Figure, save};
        let s = &report.summary.solutions[0];
        let title = format!(
            "3D grasp of a cylinder, preset {}: contact fraction {:.3}, deepest {:.2e} m, J = {:.4e} m",
            scenario.preset.name(),
            s.diagnostics.contact_fraction,
            s.diagnostics.max_penetration,
            s.cost.total
        );
        let sol = &report.solution;
        let mut figure =
            SpatialArmFigure::of(title, &report.energy, &sol.equilibrium, &sol.activations);
        figure.object_lines = super::viewer::spatial::cylinder_lines(cylinder);
        files.extend(save(&Figure::Spatial(&figure), out_dir, "arm3d-grasp")?);
    }
    Ok((report.summary, files))
}
