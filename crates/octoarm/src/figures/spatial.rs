//! The spatial arm in three orthographic views (top x–y, side x–z, end y–z), every
//! muscle fibre drawn along the deformed arm and shaded by its activation.

use super::{DrawResult, style_for};
use muscle_energy::Activations;
use muscle_energy::spatial::{GroupKind, SpatialEnergy};
use plotters::coord::Shift;
use plotters::prelude::*;
use statics_solver::spatial::SpatialEquilibrium;

/// One fibre traced along the deformed arm.
#[derive(Clone, Debug)]
pub struct FibreLine {
    /// Index of its group in [`SpatialArmFigure::groups`].
    pub group: usize,
    /// Its position at every node, m (N + 1 points, base first).
    pub points: Vec<[f64; 3]>,
    /// Its group's activation in every element, in [0, 1] (N values).
    pub activations: Vec<f64>,
}

/// Everything the 3D arm figure shows.
#[derive(Clone, Debug, Default)]
pub struct SpatialArmFigure {
    /// Title.
    pub title: String,
    /// Centreline nodes, m.
    pub centreline: Vec<[f64; 3]>,
    /// The group names, in colour order.
    pub groups: Vec<String>,
    /// The transverse group's index and its activation per element, if the arm has one
    /// (drawn on the centreline).
    pub transverse: Option<(usize, Vec<f64>)>,
    /// The off-centre fibres (longitudinal and oblique).
    pub fibres: Vec<FibreLine>,
    /// Targets to mark (a reach), m, each with the direction the tip should point along,
    /// if asked for.
    pub targets: Vec<TargetMark>,
    /// A grasp's object as polylines, m (its cap circles and side lines,
    /// [`crate::io::viewer::spatial::cylinder_lines`]); drawn in grey, clipped to the view.
    pub object_lines: Vec<Vec<[f64; 3]>>,
}

/// A reach target drawn as a red cross, with its target tangent as a short red line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetMark {
    /// The target point, m.
    pub position: [f64; 3],
    /// The unit vector the tip's `d3` should point along, if any.
    pub tangent: Option<[f64; 3]>,
}

/// Length of the drawn target tangent, m.
const TANGENT_LENGTH: f64 = 0.02;

/// One colour per group: TM green, LM1–LM4, OM right and left.
pub(crate) const GROUP_COLOURS: [RGBColor; 7] = [
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(214, 39, 40),
    RGBColor(140, 86, 75),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn colour(group: usize) -> RGBColor {
    GROUP_COLOURS[group % GROUP_COLOURS.len()]
}

/// The three views: axes (indices into `[x, y, z]`) and captions.
const VIEWS: [(usize, usize, &str, &str, &str); 3] = [
    (0, 1, "top view (from +z)", "x (m)", "y (m)"),
    (0, 2, "side view (from −y)", "x (m)", "z (m)"),
    (1, 2, "end view (from +x)", "y (m)", "z (m)"),
];

impl SpatialArmFigure {
    /// The equilibrium `eq` of `energy` under `activations`: the centreline, and each
    /// fibre at `x = ρ φ(s) (cos ψ d1 + sin ψ d2)` from it at every node,
    /// `ψ = θ₀ + 2π turns s/L0`.
    pub fn of(
        title: impl Into<String>,
        energy: &SpatialEnergy,
        eq: &SpatialEquilibrium,
        activations: &Activations,
    ) -> Self {
        let arm = energy.arm();
        let l = arm.element_length();
        let mut figure = Self {
            title: title.into(),
            centreline: eq.poses.iter().map(|p| p.position.into()).collect(),
            groups: energy.groups().iter().map(|g| g.name.to_string()).collect(),
            ..Self::default()
        };
        for (g, group) in energy.groups().iter().enumerate() {
            match &group.kind {
                GroupKind::Transverse { .. } => {
                    figure.transverse = Some((g, activations.profile(g)));
                }
                GroupKind::Helical { angles, offset_fraction, turns, .. } => {
                    for &theta in angles {
                        let points = eq
                            .poses
                            .iter()
                            .enumerate()
                            .map(|(i, pose)| {
                                let s = i as f64 * l;
                                let psi = theta + std::f64::consts::TAU * turns * s / arm.length;
                                let rho = offset_fraction * arm.radius_at(s);
                                let p = pose.position
                                    + pose.director(1) * (rho * psi.cos())
                                    + pose.director(2) * (rho * psi.sin());
                                p.into()
                            })
                            .collect();
                        figure.fibres.push(FibreLine {
                            group: g,
                            points,
                            activations: activations.profile(g),
                        });
                    }
                }
            }
        }
        figure
    }

    /// A square-ish window around every point of the view with axes `(a, b)`, padded,
    /// with equal scales for an aspect ratio `aspect` (width / height) of the plot area.
    fn window(&self, a: usize, b: usize, aspect: f64) -> ((f64, f64), (f64, f64)) {
        let marks: Vec<[f64; 3]> = self.targets.iter().map(|t| t.position).collect();
        let pts = self
            .centreline
            .iter()
            .chain(self.fibres.iter().flat_map(|f| &f.points))
            .chain(marks.iter());
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in pts.chain(std::iter::once(&[0.0; 3])) {
            for (k, axis) in [a, b].into_iter().enumerate() {
                lo[k] = lo[k].min(p[axis]);
                hi[k] = hi[k].max(p[axis]);
            }
        }
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half_height =
            (0.5 * (hi[1] - lo[1])).max(0.5 * (hi[0] - lo[0]) / aspect) * 1.08 + 0.005;
        let half_width = half_height * aspect;
        (
            (centre[0] - half_width, centre[0] + half_width),
            (centre[1] - half_height, centre[1] + half_height),
        )
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, style_for(text, 22))?;
        let panels = root.split_evenly((2, 2));
        for (panel, &(a, b, caption, xd, yd)) in panels.iter().zip(VIEWS.iter()) {
            let (w, h) = panel.dim_in_pixel();
            let (label_x, label_y) = if text { (36, 56) } else { (0, 0) };
            let aspect = (w as f64 - label_y as f64 - 16.0) / (h as f64 - label_x as f64 - 46.0);
            let (xr, yr) = self.window(a, b, aspect.max(0.2));
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, style_for(text, 16))
                .margin(8)
                .x_label_area_size(label_x)
                .y_label_area_size(label_y)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            chart
                .configure_mesh()
                .x_desc(xd)
                .y_desc(yd)
                .label_style(style_for(text, 12))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            let at = |p: &[f64; 3]| (p[a], p[b]);
            chart.draw_series(LineSeries::new(
                self.centreline.iter().map(at),
                BLACK.mix(0.5).stroke_width(1),
            ))?;
            if let Some((g, acts)) = &self.transverse {
                for (j, u) in acts.iter().enumerate().filter(|(_, u)| **u > 0.0) {
                    chart.draw_series(LineSeries::new(
                        [at(&self.centreline[j]), at(&self.centreline[j + 1])],
                        colour(*g).mix(*u).stroke_width(4),
                    ))?;
                }
            }
            for fibre in &self.fibres {
                for (j, u) in fibre.activations.iter().enumerate() {
                    let width = if *u > 0.0 { 2 } else { 1 };
                    chart.draw_series(LineSeries::new(
                        [at(&fibre.points[j]), at(&fibre.points[j + 1])],
                        colour(fibre.group).mix(0.15 + 0.85 * u).stroke_width(width),
                    ))?;
                }
            }
            chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
            for line in &self.object_lines {
                for pair in line.windows(2) {
                    let clipped =
                        clip_segment(at(&pair[0]), at(&pair[1]), (xr.0, yr.0), (xr.1, yr.1));
                    if let Some((p, q)) = clipped {
                        chart.draw_series(LineSeries::new(
                            [p, q],
                            RGBColor(85, 85, 85).mix(0.7).stroke_width(1),
                        ))?;
                    }
                }
            }
            for mark in &self.targets {
                chart.draw_series(std::iter::once(Cross::new(
                    at(&mark.position),
                    6,
                    RED.stroke_width(2),
                )))?;
                if let Some(t) = mark.tangent {
                    let p = mark.position;
                    let end = [0, 1, 2].map(|k| p[k] + TANGENT_LENGTH * t[k]);
                    chart.draw_series(LineSeries::new([at(&p), at(&end)], RED.stroke_width(2)))?;
                }
            }
        }
        if text {
            let legend = &panels[3];
            let (w, h) = legend.dim_in_pixel();
            let (x, mut y) = ((w / 8) as i32, (h / 6) as i32);
            legend.draw(&Text::new(
                "muscle groups (shade: activation 0 → 1)",
                (x, y),
                style_for(true, 15),
            ))?;
            for (g, name) in self.groups.iter().enumerate() {
                y += 26;
                legend.draw(&Rectangle::new([(x, y), (x + 24, y + 12)], colour(g).filled()))?;
                let how = if self.transverse.as_ref().is_some_and(|(t, _)| *t == g) {
                    " (on the centreline)"
                } else {
                    ""
                };
                legend.draw(&Text::new(
                    format!("{name}{how}"),
                    (x + 34, y - 1),
                    style_for(true, 14),
                ))?;
            }
            y += 34;
            legend.draw(&Text::new("black dot: the clamped base", (x, y), style_for(true, 13)))?;
            if !self.object_lines.is_empty() {
                y += 20;
                legend.draw(&Text::new("grey: the object", (x, y), style_for(true, 13)))?;
            }
            if !self.targets.is_empty() {
                y += 20;
                let what = if self.targets.iter().any(|t| t.tangent.is_some()) {
                    "red cross: the target (line: its tip direction)"
                } else {
                    "red cross: the target"
                };
                legend.draw(&Text::new(what, (x, y), style_for(true, 13)))?;
            }
        }
        root.present()
    }
}

/// The part of the segment `a`–`b` inside the rectangle `lo`–`hi` (Liang–Barsky), if any:
/// what a view draws of an object larger than its window.
pub(crate) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - lo.0), (dx, hi.0 - a.0), (-dy, a.1 - lo.1), (dy, hi.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    (t0 <= t1).then(|| ((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

#[cfg(test)]
mod tests {
    use super::clip_segment;

    #[test]
    fn segments_are_clipped_to_the_window() {
        let (lo, hi) = ((0.0, 0.0), (1.0, 1.0));
        assert_eq!(clip_segment((-1.0, 0.5), (2.0, 0.5), lo, hi), Some(((0.0, 0.5), (1.0, 0.5))));
        assert_eq!(clip_segment((0.2, 0.2), (0.8, 0.4), lo, hi), Some(((0.2, 0.2), (0.8, 0.4))));
        assert_eq!(clip_segment((-1.0, 2.0), (2.0, 2.0), lo, hi), None);
        assert_eq!(clip_segment((0.5, -1.0), (0.5, 3.0), lo, hi), Some(((0.5, 0.0), (0.5, 1.0))));
    }
}
