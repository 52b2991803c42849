//! The files of a reach or grasp: `activations.csv`, `trajectory.csv`, `shapes.npz`,
//! `viewer.html`, the figures, `motion.gif` and `summary.json` (written last: its `timing.output_seconds` covers the
//! others).

use super::{write_json, write_with};
use crate::Error;
use crate::run::{TaskReport, pose_array};
use muscle_energy::MUSCLE_NAMES;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Writes every file of `report` into `dir` (and sets its `timing.output_seconds`); the
/// files written, `summary.json` last.
pub fn write_task(dir: &Path, report: &mut TaskReport) -> Result<Vec<PathBuf>, Error> {
    let clock = Instant::now();
    let mut files = write_outputs(dir, report)?;
    let scene = super::viewer::scene(report);
    files.push(super::viewer::write_scene(dir, &scene)?);
    #[cfg(feature = "figures")]
    if report.recording.is_some() {
        files.push(crate::figures::motion::write_motion_gif(dir, &scene)?);
    }
    report.summary.timing.output_seconds = clock.elapsed().as_secs_f64();
    files.push(write_json(dir, "summary.json", &report.summary)?);
    Ok(files)
}

fn csv_error(e: csv::Error) -> std::io::Error {
    std::io::Error::other(e)
}

/// Writes `dir/name` as CSV: the header, then each row.
pub(super) fn write_csv(
    dir: &Path,
    name: &str,
    header: &[String],
    rows: impl Iterator<Item = Vec<String>>,
) -> Result<PathBuf, Error> {
    write_with(dir, name, |f| {
        let mut w = csv::Writer::from_writer(f);
        w.write_record(header).map_err(csv_error)?;
        for row in rows {
            w.write_record(&row).map_err(csv_error)?;
        }
        w.flush()
    })
}

#[cfg(feature = "figures")]
use crate::figures::{ActivationFigure, ArmFigure, ArmShape, EnergyFigure, Figure};

/// Most targets the figures draw.
#[cfg(feature = "figures")]
const FIGURE_TARGETS: usize = 24;

/// The targets the figures draw: all up to [`FIGURE_TARGETS`], else that many evenly
/// spread, the first and last among them.
#[cfg(feature = "figures")]
fn shown_targets(count: usize) -> Vec<usize> {
    if count <= FIGURE_TARGETS {
        return (0..count).collect();
    }
    (0..FIGURE_TARGETS).map(|i| i * (count - 1) / (FIGURE_TARGETS - 1)).collect()
}

fn write_outputs(dir: &Path, report: &TaskReport) -> Result<Vec<PathBuf>, Error> {
    let (summary, solutions, rec) = (&report.summary, &report.solutions, report.recording.as_ref());
    let arm = report.energy.arm();
    let mut files = Vec::new();
    let mut header = vec!["s_m".to_string()];
    for k in 0..solutions.len() {
        header.extend(MUSCLE_NAMES.iter().map(|name| format!("{}_{}", name, k + 1)));
    }
    let rows = (0..arm.elements).map(|j| {
        let mut row = vec![format!("{:.9}", arm.element_s(j))];
        for sol in solutions {
            row.extend(sol.activations.element(j).iter().map(|a| format!("{a:.12}")));
        }
        row
    });
    files.push(write_csv(dir, "activations.csv", &header, rows)?);

    // Figures draw at most FIGURE_TARGETS targets (evenly spread, first and last kept):
    // thousands of overlaid arms are unreadable and their SVG would be hundreds of MB.
    #[cfg(feature = "figures")]
    let shown: Vec<usize> = shown_targets(solutions.len());
    #[cfg(feature = "figures")]
    let drawn = if shown.len() < solutions.len() {
        format!(" ({} of {} targets drawn)", shown.len(), solutions.len())
    } else {
        String::new()
    };
    #[cfg(feature = "figures")]
    let shapes: Vec<ArmShape> = shown
        .iter()
        .map(|&k| (k, &solutions[k]))
        .map(|(k, sol)| ArmShape {
            nodes: sol.equilibrium.poses.iter().map(pose_array).collect(),
            radii: arm.node_radii(),
            activations: (0..arm.elements)
                .map(|j| {
                    let a = sol.activations.element(j);
                    [a[0], a[1], a[2]]
                })
                .collect(),
            label: format!("target {}", k + 1),
        })
        .collect();
    #[cfg(feature = "figures")]
    let mut arm_fig = ArmFigure {
        title: match summary.task {
            "grasp" if summary.plan.is_some() => {
                "Grasp: static arm and activations; motion, reach then wrap (darker: later)".into()
            }
            "grasp" => {
                "Grasp: static arm, activations (red LM_t, blue LM_b, green TM) and motion".into()
            }
            _ => format!(
                "Reach: static arms, activations (red LM_t, blue LM_b, green TM) and motion{drawn}"
            ),
        },
        targets: report.targets.iter().flatten().copied().collect(),
        object: summary.object.as_ref().map(|o| (o.center, o.radius)),
        shapes,
        snapshots: Vec::new(),
    };
    #[cfg(feature = "figures")]
    let act_fig = ActivationFigure {
        title: format!("Optimal activations along the arm{drawn}"),
        s: (0..arm.elements).map(|j| arm.element_s(j)).collect(),
        sets: shown
            .iter()
            .map(|&k| (k, &solutions[k]))
            .map(|(k, sol)| {
                let label = match report.targets[k] {
                    Some(p) => format!("target {} ({:.2}, {:.2}) m", k + 1, p[0], p[1]),
                    None => "grasp".to_string(),
                };
                (
                    label,
                    [
                        sol.activations.profile(0),
                        sol.activations.profile(1),
                        sol.activations.profile(2),
                    ],
                )
            })
            .collect(),
    };
    if let Some(rec) = rec {
        let header: Vec<String> =
            ["t_s", "tip_x_m", "tip_y_m", "tip_theta_rad", "H_J", "T_J", "V_J"]
                .map(String::from)
                .into();
        let rows = rec.samples.iter().map(|x| {
            let e = [
                x.tip.x,
                x.tip.y,
                x.tip.theta,
                x.energy.total(),
                x.energy.kinetic(),
                x.energy.potential,
            ];
            std::iter::once(format!("{:.6}", x.time))
                .chain(e.iter().map(|v| format!("{v:.12e}")))
                .collect()
        });
        files.push(write_csv(dir, "trajectory.csv", &header, rows)?);
        let time = rec.times();
        files.push(super::write_shapes(dir, "shapes.npz", arm, &time, &rec.position_collection())?);
        #[cfg(feature = "figures")]
        {
            let n_t = rec.samples.len();
            let time = rec.times();
            let picked: Vec<usize> = match &summary.plan {
                // A planned grasp: the arm at the start, middle and end of every ramp, so
                // the approach and each step of the wrap can be seen.
                Some(plan) => {
                    let times: Vec<f64> = plan
                        .stages
                        .iter()
                        .flat_map(|st| [st.start, st.start + 0.5 * st.ramp, st.start + st.ramp])
                        .chain(std::iter::once(plan.final_time))
                        .collect();
                    let mut picked: Vec<usize> = times
                        .iter()
                        .map(|&t| time.partition_point(|&x| x < t).min(n_t.saturating_sub(1)))
                        .collect();
                    picked.dedup();
                    picked
                }
                None => (0..n_t).step_by((n_t / 24).max(1)).collect(),
            };
            arm_fig.snapshots = picked
                .into_iter()
                .filter(|&k| k < n_t)
                .map(|k| rec.shape(k).iter().map(|p| [p.x, p.y]).collect())
                .collect();
            let energy_fig = EnergyFigure {
                title: "Energy H = T + V_h(α) of the simulated arm; activation switches marked"
                    .into(),
                t: rec.times(),
                h: rec.hamiltonian(),
                kinetic: rec.samples.iter().map(|x| x.energy.kinetic()).collect(),
                switches: summary
                    .simulation
                    .as_ref()
                    .map_or(Vec::new(), |s| s.switch_times.iter().skip(1).copied().collect()),
            };
            files.extend(crate::figures::save(&Figure::Energy(&energy_fig), dir, "energy")?);
        }
    }
    #[cfg(feature = "figures")]
    {
        files.extend(crate::figures::save(&Figure::Arm(&arm_fig), dir, "arm")?);
        files.extend(crate::figures::save(&Figure::Activations(&act_fig), dir, "activations")?);
    }
    Ok(files)
}
