//! The files of a 3D statics run: `summary.json` and (feature `figures`) the arm in three
//! views, `arm3d.svg` and `arm3d.png`.

use crate::Error;
use crate::run::{SpatialStaticsSummary, statics3d};
use crate::scenario::SpatialScenario;
use std::path::{Path, PathBuf};

/// Solves the 3D statics scenario `scenario` and writes its files into `out_dir`
/// (nothing is written if the solve fails).
pub fn write_statics3d(
    scenario: &SpatialScenario,
    out_dir: &Path,
) -> Result<(SpatialStaticsSummary, Vec<PathBuf>), Error> {
    let report = statics3d(scenario)?;
    let mut files = vec![super::write_json(out_dir, "summary.json", &report.summary)?];
    #[cfg(feature = "figures")]
    {
        use crate::figures::{Figure, save, spatial::SpatialArmFigure};
        let title = format!(
            "3D equilibrium, preset {} — tip ({:.4}, {:.4}, {:.4}) m",
            scenario.preset.name(),
            report.summary.tip[0],
            report.summary.tip[1],
            report.summary.tip[2]
        );
        let figure =
            SpatialArmFigure::of(title, &report.energy, &report.equilibrium, &scenario.activations);
        files.extend(save(&Figure::Spatial(&figure), out_dir, "arm3d")?);
    }
    Ok((report.summary, files))
}
