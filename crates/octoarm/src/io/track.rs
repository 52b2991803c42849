//! The files of a tracking run: `tracking.csv`, `shapes.npz`, `viewer.html`, the figures and
//! `summary.json` (written last).

use super::task::write_csv;
use super::write_json;
use crate::Error;
use crate::run::TrackReport;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Writes every file of `report` into `dir` (and sets its `timing.output_seconds`); the
/// files written, `summary.json` last.
pub fn write_track(dir: &Path, report: &mut TrackReport) -> Result<Vec<PathBuf>, Error> {
    let clock = Instant::now();
    let mut files = Vec::new();
    let path = report.summary.path;
    let still = path.held_still();
    let (moving, held) = (&report.recording, &report.still_recording);
    let header: Vec<String> = [
        "t_s",
        "target_x_m",
        "target_y_m",
        "tip_x_m",
        "tip_y_m",
        "tip_error_m",
        "held_still_tip_error_m",
        "H_J",
    ]
    .map(String::from)
    .into();
    let rows = moving.samples.iter().enumerate().map(|(k, x)| {
        let q = path.at(x.time);
        let still_error = held.samples.get(k).map_or(f64::NAN, |y| {
            let q = still.at(y.time);
            (y.tip.x - q[0]).hypot(y.tip.y - q[1])
        });
        let values =
            [q[0], q[1], x.tip.x, x.tip.y, (x.tip.x - q[0]).hypot(x.tip.y - q[1]), still_error];
        std::iter::once(format!("{:.6}", x.time))
            .chain(values.iter().map(|v| format!("{v:.9e}")))
            .chain(std::iter::once(format!("{:.12e}", x.energy.total())))
            .collect()
    });
    files.push(write_csv(dir, "tracking.csv", &header, rows)?);
    let (time, positions) = (moving.times(), moving.position_collection());
    files.push(super::write_shapes(dir, "shapes.npz", report.energy.arm(), &time, &positions)?);
    files.push(super::viewer::write_scene(dir, &super::viewer::track_scene(report))?);
    #[cfg(feature = "figures")]
    {
        use crate::figures::{EnergyFigure, Figure, TrackingFigure};
        let error = |rec: &dynamics_sim::Recording, p: crate::scenario::CirclePath| {
            rec.samples
                .iter()
                .map(|x| {
                    let q = p.at(x.time);
                    [x.time, (x.tip.x - q[0]).hypot(x.tip.y - q[1])]
                })
                .collect()
        };
        let s = &report.summary;
        let figure = TrackingFigure {
            title: format!(
                "Tracking a target on a {:.0} mm circle, {} s per lap, re-planned every {:.0} ms",
                1e3 * path.radius,
                path.period,
                1e3 * s.simulation.steps_per_replan as f64 * s.simulation.dt
            ),
            path: (0..=128).map(|k| path.at(path.period * k as f64 / 128.0)).collect(),
            tip: moving
                .samples
                .iter()
                .filter(|x| x.time >= path.period)
                .map(|x| [x.tip.x, x.tip.y])
                .collect(),
            error: error(moving, path),
            held_still_error: error(held, still),
            window_start: path.period,
        };
        files.extend(crate::figures::save(&Figure::Tracking(&figure), dir, "tracking")?);
        let energy = EnergyFigure {
            title: "Energy H = T + V_h(α) while tracking (constant between re-plans)".into(),
            t: moving.times(),
            h: moving.hamiltonian(),
            kinetic: moving.samples.iter().map(|x| x.energy.kinetic()).collect(),
            switches: Vec::new(),
        };
        files.extend(crate::figures::save(&Figure::Energy(&energy), dir, "energy")?);
    }
    report.summary.timing.output_seconds = clock.elapsed().as_secs_f64();
    files.push(write_json(dir, "summary.json", &report.summary)?);
    Ok(files)
}
