//! The 3D cross-check (`cargo xtask bench-compare --spatial`): COOMM's arm (preset `coomm`,
//! seven muscle groups) in octoarm's spatial simulator and in PyElastica 1.0, same
//! activations, `Δt`, final time, `N`, damping (mass-proportional, both velocities), one
//! thread each, from straight at rest.
//!
//! - Cases: the optimal activations of COOMM's journal reach (0.01, 0.15, 0.06) m (our 3D
//!   optimiser), and two fixed profiles with every group active.
//! - PyElastica runs `benches/pyelastica/compare3d.py` twice: with our stored energy as a
//!   forcing class (the same model: its settled tip is compared with ours and with our
//!   statics), and with COOMM 0.1.1's own muscles and water drag on the journal-reach case
//!   only (what a COOMM user runs: its loads are not a gradient, so its tip is information;
//!   its steps/s is the speed reference, against ours with the same drag).
//!
//! Nothing here is run by `cargo test` except the report formatting and parsing.

use crate::Error;
use bilevel_opt::OptimizerOptions;
use bilevel_opt::spatial::{SpatialProblem, SpatialReach, optimize_spatial};
use dynamics_sim::Schedule;
use dynamics_sim::spatial::{Drag, SpatialDamping, SpatialParameters, SpatialSimulator};
use muscle_energy::Activations;
use muscle_energy::spatial::{Preset, SpatialEnergy};
use rod_kinematics::spatial::SpatialArm;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Instant;

/// COOMM's journal reach target, m.
pub const COOMM_JOURNAL_TARGET: [f64; 3] = [0.01, 0.15, 0.06];

/// One set of constant activations of the spatial arm: one profile (dimensionless, one
/// value per element, base first) per muscle group, keyed by the group's name.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpatialCase {
    /// Case name.
    pub name: String,
    /// Activation profile per group (`tm`, `lm1`, …, `om_left`).
    pub activations: BTreeMap<String, Vec<f64>>,
}

/// Our simulation of one case.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpatialOursRun {
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping loop, s.
    pub wall_seconds: f64,
    /// Wall time per step, µs.
    pub us_per_step: f64,
    /// Tip position at the final time, m.
    pub tip_position_m: [f64; 3],
    /// Static tip of the same activations, m.
    pub static_tip_m: [f64; 3],
    /// Whether COOMM's water drag was on.
    pub drag: bool,
}

/// One PyElastica run of `compare3d.py`, as it writes it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpatialPyRun {
    /// Case name.
    pub name: String,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping loop, s.
    pub wall_seconds: f64,
    /// Wall time per step, µs.
    pub us_per_step: f64,
    /// Tip position (x, y, z), m.
    pub tip_position_m: Vec<f64>,
    /// Largest nodal speed at the final time, m/s.
    pub max_node_speed_m_per_s: f64,
}

/// One row of the 3D comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpatialCaseResult {
    /// Case name.
    pub name: String,
    /// Ours without drag.
    pub ours: SpatialOursRun,
    /// PyElastica with our stored energy as a forcing class, without drag.
    pub pyelastica: SpatialPyRun,
    /// `pyelastica.us_per_step / ours.us_per_step`.
    pub ratio: f64,
    /// Distance between the two settled tips, m.
    pub tip_distance_m: f64,
    /// Our settled tip − our static tip, m.
    pub ours_to_static_m: f64,
    /// PyElastica's settled tip − our static tip, m.
    pub pyelastica_to_static_m: f64,
    /// COOMM's own muscles and drag in PyElastica, and ours with the same drag, when run.
    pub coomm: Option<CoommRow>,
    /// Our static tip at PyElastica's `N` (activations resampled), m, when that `N` differs
    /// from ours (a refinement run).
    pub static_tip_at_pyelastica_elements_m: Option<[f64; 3]>,
}

/// COOMM's full arm (its muscles, PyElastica's stock rod, its drag) against ours with drag.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CoommRow {
    /// Ours with COOMM's drag.
    pub ours_with_drag: SpatialOursRun,
    /// PyElastica + COOMM 0.1.1.
    pub pyelastica_coomm: SpatialPyRun,
    /// `pyelastica_coomm.us_per_step / ours_with_drag.us_per_step`.
    pub ratio: f64,
    /// COOMM's tip − ours with the same drag, both at the final time, m (another model:
    /// information; drag slows the approach, so neither need have settled).
    pub coomm_to_ours_m: f64,
    /// COOMM's tip at the final time − our static tip, m.
    pub coomm_to_static_m: f64,
}

/// Everything the 3D comparison measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpatialCompareReport {
    /// One per case.
    pub cases: Vec<SpatialCaseResult>,
    /// Every parameter used (ours and PyElastica's).
    pub parameters: Value,
    /// PyElastica's numba warm-up per script run (compilation), s; excluded from steps/s.
    pub pyelastica_warmup_seconds: Vec<f64>,
}

/// COOMM's arm with `elements` elements, and its stored energy (preset `coomm`).
pub fn spatial_energy(elements: usize) -> Result<SpatialEnergy, Error> {
    let arm = SpatialArm { elements, ..Preset::Coomm.arm() };
    SpatialEnergy::preset_on(Preset::Coomm, arm)
        .map_err(|e| Error::Compare(format!("--elements {elements}: {e}")))
}

/// The cases: COOMM's journal reach optimum, then two profiles with every group active.
pub fn spatial_cases(energy: &SpatialEnergy) -> Result<Vec<SpatialCase>, Error> {
    let task_error = |source| Error::Task { target: 0, source };
    let problem = SpatialProblem::new(
        energy.clone(),
        SpatialReach::paper(COOMM_JOURNAL_TARGET).map_err(task_error)?,
    )
    .map_err(|e| Error::Compare(format!("the journal reach: {e}")))?;
    let optimum = optimize_spatial(&problem, &OptimizerOptions::default())
        .map_err(|source| Error::SpatialOptimization { target: 0, source })?;
    let n = energy.elements();
    let named = |name: &str, profiles: Vec<Vec<f64>>| SpatialCase {
        name: name.to_string(),
        activations: energy.groups().iter().map(|g| g.name.to_string()).zip(profiles).collect(),
    };
    let linear = |a: f64, b: f64| (0..n).map(|j| a + b * j as f64 / n as f64).collect::<Vec<_>>();
    let journal = (0..energy.group_count()).map(|g| optimum.activations.profile(g)).collect();
    Ok(vec![
        named("COOMM journal reach, optimal", journal),
        named(
            "every group, linear profiles",
            vec![
                linear(0.3, 0.2),
                linear(0.2, 0.3),
                linear(0.4, -0.2),
                linear(0.1, 0.1),
                linear(0.05, 0.2),
                linear(0.3, -0.1),
                linear(0.1, 0.2),
            ],
        ),
        named(
            "TM 0.4, LM1 0.3, OM_left 0.2",
            energy
                .groups()
                .iter()
                .map(|g| match g.name {
                    "tm" => vec![0.4; n],
                    "lm1" => vec![0.3; n],
                    "om_left" => vec![0.2; n],
                    _ => vec![0.05; n],
                })
                .collect(),
        ),
    ])
}

/// The activations of `case` in the group order of `energy`.
pub fn case_activations(energy: &SpatialEnergy, case: &SpatialCase) -> Result<Activations, Error> {
    let profiles = energy
        .groups()
        .iter()
        .map(|g| {
            case.activations.get(g.name).cloned().ok_or_else(|| {
                Error::Compare(format!(
                    "case {:?}: no activations of group {:?}",
                    case.name, g.name
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Activations::from_profiles(&profiles)
        .map_err(|e| Error::Compare(format!("case {:?}: {e}", case.name)))
}

/// Runs our spatial simulator on `case` for `steps` steps of `dt` (s) with `damping`,
/// COOMM's drag if `drag`; and solves the statics of the same activations.
pub fn run_ours_spatial(
    energy: &SpatialEnergy,
    case: &SpatialCase,
    dt: f64,
    steps: u64,
    damping: SpatialDamping,
    drag: bool,
) -> Result<SpatialOursRun, Error> {
    let act = case_activations(energy, case)?;
    let static_tip = statics_solver::spatial::solve_spatial(energy, &act)?.tip().position;
    let params = SpatialParameters {
        time_step: dt,
        damping,
        drag: drag.then_some(Drag::COOMM),
        ..SpatialParameters::default()
    };
    let mut sim = SpatialSimulator::new(energy, Schedule::constant(act), params)?;
    let start = Instant::now();
    for _ in 0..steps {
        sim.step()?;
    }
    let wall = start.elapsed().as_secs_f64();
    let tip = sim.state().tip().position;
    Ok(SpatialOursRun {
        steps,
        wall_seconds: wall,
        us_per_step: 1e6 * wall / steps as f64,
        tip_position_m: tip.into(),
        static_tip_m: static_tip.into(),
        drag,
    })
}

/// Our static tip (m) of `case` on COOMM's arm with `elements` elements, the activations
/// resampled (as `compare3d.py` resamples): the refinement reference for a PyElastica run
/// at that `N`.
pub fn static_tip_resampled_spatial(
    case: &SpatialCase,
    elements: usize,
) -> Result<[f64; 3], Error> {
    let energy = spatial_energy(elements)?;
    let resampled = SpatialCase {
        name: case.name.clone(),
        activations: case
            .activations
            .iter()
            .map(|(g, p)| (g.clone(), super::resample(p, elements)))
            .collect(),
    };
    let act = case_activations(&energy, &resampled)?;
    Ok(statics_solver::spatial::solve_spatial(&energy, &act)?.tip().position.into())
}

/// The distance between `a` and `b` (3 coordinates), m.
pub fn dist3(a: [f64; 3], b: &[f64]) -> f64 {
    (0..3).map(|k| (a[k] - b.get(k).copied().unwrap_or(f64::NAN)).powi(2)).sum::<f64>().sqrt()
}

/// Combines our run and PyElastica's (our energy) of one case, and COOMM's row if run.
pub fn combine_spatial(
    ours: SpatialOursRun,
    py: SpatialPyRun,
    coomm: Option<(SpatialOursRun, SpatialPyRun)>,
) -> SpatialCaseResult {
    SpatialCaseResult {
        name: py.name.clone(),
        ratio: py.us_per_step / ours.us_per_step,
        tip_distance_m: dist3(ours.tip_position_m, &py.tip_position_m),
        ours_to_static_m: dist3(ours.tip_position_m, &ours.static_tip_m),
        pyelastica_to_static_m: dist3(ours.static_tip_m, &py.tip_position_m),
        coomm: coomm.map(|(o, c)| CoommRow {
            ratio: c.us_per_step / o.us_per_step,
            coomm_to_ours_m: dist3(o.tip_position_m, &c.tip_position_m),
            coomm_to_static_m: dist3(o.static_tip_m, &c.tip_position_m),
            ours_with_drag: o,
            pyelastica_coomm: c,
        }),
        static_tip_at_pyelastica_elements_m: None,
        ours,
        pyelastica: py,
    }
}

/// Parses the output file of `compare3d.py`: `(warm-up s, parameters, runs)`.
pub fn parse_pyelastica_spatial(text: &str) -> Result<(f64, Value, Vec<SpatialPyRun>), Error> {
    let v: Value = serde_json::from_str(text).map_err(|e| Error::Compare(e.to_string()))?;
    let warmup = v["warmup_seconds"].as_f64().unwrap_or(f64::NAN);
    let runs =
        serde_json::from_value(v["cases"].clone()).map_err(|e| Error::Compare(e.to_string()))?;
    Ok((warmup, v["parameters"].clone(), runs))
}

/// The tables as Markdown (the rows `bench-compare --spatial` prints).
pub fn markdown_spatial(cases: &[SpatialCaseResult]) -> String {
    let mut s = String::from(
        "| case | ours (µs/step) | PyElastica, our energy (µs/step) | ratio | tip distance (mm) | ours − static (mm) | PyElastica − static (mm) | PyElastica tip speed (m/s) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for c in cases {
        s.push_str(&format!(
            "| {} | {:.2} | {:.1} | {:.0}× | {:.3} | {:.2e} | {:.3} | {:.1e} |\n",
            c.name,
            c.ours.us_per_step,
            c.pyelastica.us_per_step,
            c.ratio,
            c.tip_distance_m * 1e3,
            c.ours_to_static_m * 1e3,
            c.pyelastica_to_static_m * 1e3,
            c.pyelastica.max_node_speed_m_per_s,
        ));
    }
    let coomm: Vec<_> =
        cases.iter().filter_map(|c| c.coomm.as_ref().map(|r| (&c.name, r))).collect();
    if !coomm.is_empty() {
        s.push_str("\nCOOMM's full arm (its muscles, PyElastica's stock rod, its water drag) against ours with the same drag:\n\n| case | ours + drag (µs/step) | PyElastica + COOMM 0.1.1 (µs/step) | ratio | COOMM − ours + drag (mm) | ours + drag − static (mm) | COOMM tip speed (m/s) |\n|---|---:|---:|---:|---:|---:|---:|\n");
        for (name, r) in coomm {
            s.push_str(&format!(
                "| {} | {:.2} | {:.1} | {:.0}× | {:.2} | {:.2} | {:.1e} |\n",
                name,
                r.ours_with_drag.us_per_step,
                r.pyelastica_coomm.us_per_step,
                r.ratio,
                r.coomm_to_ours_m * 1e3,
                dist3(r.ours_with_drag.tip_position_m, &r.ours_with_drag.static_tip_m) * 1e3,
                r.pyelastica_coomm.max_node_speed_m_per_s,
            ));
        }
    }
    s
}

/// The whole 3D report as Markdown.
pub fn markdown_spatial_report(r: &SpatialCompareReport) -> String {
    let mut s = String::from("# Cross-check against PyElastica: the arm in 3D\n\n");
    s.push_str(&markdown_spatial(&r.cases));
    s.push_str(&format!(
        "\nPyElastica numba warm-up per run (excluded): {:?} s.\n\nParameters:\n\n```json\n{}\n```\n",
        r.pyelastica_warmup_seconds,
        serde_json::to_string_pretty(&r.parameters).unwrap_or_default()
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ours(tip: [f64; 3], us: f64, drag: bool) -> SpatialOursRun {
        SpatialOursRun {
            steps: 10,
            wall_seconds: us * 1e-5,
            us_per_step: us,
            tip_position_m: tip,
            static_tip_m: [0.1, 0.0, 0.0],
            drag,
        }
    }

    fn py(tip: [f64; 3], us: f64) -> SpatialPyRun {
        SpatialPyRun {
            name: "c".into(),
            steps: 10,
            wall_seconds: us * 1e-5,
            us_per_step: us,
            tip_position_m: tip.to_vec(),
            max_node_speed_m_per_s: 1e-6,
        }
    }

    #[test]
    fn combine_spatial_measures_three_dimensional_distances_and_ratios() {
        let r = combine_spatial(
            ours([0.1, 0.0, 0.003], 10.0, false),
            py([0.1, 0.004, 0.003], 500.0),
            Some((ours([0.1, 0.0, 0.0], 12.0, true), py([0.1, 0.0, 0.012], 600.0))),
        );
        assert!((r.tip_distance_m - 0.004).abs() < 1e-15);
        assert!((r.ours_to_static_m - 0.003).abs() < 1e-15);
        assert!((r.pyelastica_to_static_m - 0.005).abs() < 1e-15);
        assert_eq!(r.ratio, 50.0);
        let c = r.coomm.as_ref().unwrap();
        assert_eq!(c.ratio, 50.0);
        assert!((c.coomm_to_static_m - 0.012).abs() < 1e-15);
        assert!((c.coomm_to_ours_m - 0.012).abs() < 1e-15);
        let md = markdown_spatial(std::slice::from_ref(&r));
        assert!(md.contains("| 50× | 4.000 |"), "{md}");
        assert!(md.contains("| 12.00 | 600.0 | 50× | 12.00 | 0.00 |"), "{md}");
    }

    #[test]
    fn parses_the_spatial_script_output() {
        let text = r#"{"parameters": {"elements": 100}, "warmup_seconds": 2.5,
            "cases": [{"name": "a", "steps": 5, "final_time_s": 5e-5, "wall_seconds": 0.001,
            "steps_per_s": 5000.0, "us_per_step": 200.0, "tip_position_m": [0.1, 0.02, 0.03],
            "max_node_speed_m_per_s": 1e-7, "arm_length_m": 0.2}]}"#;
        let (w, p, runs) = parse_pyelastica_spatial(text).unwrap();
        assert_eq!(w, 2.5);
        assert_eq!(p["elements"], 100);
        assert_eq!(runs[0].tip_position_m, vec![0.1, 0.02, 0.03]);
        assert!(parse_pyelastica_spatial(r#"{"cases": [{"name": 1}]}"#).is_err());
    }

    #[test]
    fn every_case_fits_the_arm_and_names_every_group() {
        let energy = spatial_energy(12).unwrap();
        let n = 12;
        let linear = SpatialCase {
            name: "x".into(),
            activations: energy
                .groups()
                .iter()
                .map(|g| (g.name.to_string(), vec![0.1; n]))
                .collect(),
        };
        assert_eq!(case_activations(&energy, &linear).unwrap().elements(), n);
        let mut missing = linear.clone();
        missing.activations.remove("om_left");
        let e = case_activations(&energy, &missing).unwrap_err().to_string();
        assert!(e.contains("om_left"), "{e}");
    }
}
