//! The files of a 3D reach: `summary.json`; `shapes.npz`, `viewer.html` and `motion.gif` of
//! the simulation (as a 3D simulation writes them; not with `--statics-only`); and (feature
//! `figures`) the optimal arm of each target in three views, `arm3d-target1.svg`/`.png`, ….

use super::write_spatial_shapes;
use crate::Error;
use crate::run::{Observer, RunOptions, SpatialReachSummary, reach3d};
use crate::scenario::SpatialReachScenario;
use std::path::{Path, PathBuf};

/// Optimises (and simulates) the 3D reach scenario `scenario`, reporting the simulation's
/// progress to `observer`, and writes its files into `out_dir` (nothing is written if any
/// target fails).
pub fn write_reach3d(
    scenario: &SpatialReachScenario,
    options: &RunOptions,
    observer: &mut dyn Observer,
    out_dir: &Path,
) -> Result<(SpatialReachSummary, Vec<PathBuf>), Error> {
    let report = reach3d(scenario, options, observer)?;
    let mut files = vec![super::write_json(out_dir, "summary.json", &report.summary)?];
    if let Some(simulation) = &report.simulation {
        files.push(write_spatial_shapes(
            out_dir,
            "shapes.npz",
            &scenario.arm,
            &simulation.recording,
        )?);
        files.extend(super::viewer::spatial::write_spatial_viewer(
            out_dir,
            simulation,
            &report.summary.solutions,
        )?);
    }
    #[cfg(feature = "figures")]
    {
        use crate::figures::spatial::{SpatialArmFigure, TargetMark};
        use crate::figures::{Figure, save};
        for (k, (sol, s)) in report.solutions.iter().zip(&report.summary.solutions).enumerate() {
            let [x, y, z] = s.target;
            let title = format!(
                "3D reach of ({x:.3}, {y:.3}, {z:.3}) m, preset {}: tip {:.3} mm off, J = {:.4e} m",
                scenario.preset.name(),
                s.static_tip_error * 1e3,
                s.cost.total
            );
            let mut figure =
                SpatialArmFigure::of(title, &report.energy, &sol.equilibrium, &sol.activations);
            figure.targets = vec![TargetMark {
                position: s.target,
                tangent: scenario.orientation.map(|f| f.tangent),
            }];
            files.extend(save(
                &Figure::Spatial(&figure),
                out_dir,
                &format!("arm3d-target{}", k + 1),
            )?);
        }
    }
    Ok((report.summary, files))
}
