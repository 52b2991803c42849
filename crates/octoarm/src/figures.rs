//! Figures, SVG and PNG: the arm with its targets and activations (the paper's Fig. 4a
//! and 4c), activation profiles (Fig. 4b and 4d) and the energy `H(t)`; [`spatial`]: the
//! 3D arm in three views; [`motion`]: `motion.gif`, the simulated motion animated.
//!
//! Text is laid out and rasterised with ab_glyph from the DejaVu Sans font embedded in
//! the library (`assets/DejaVuSans.ttf`), so figures look the same on every machine.

pub mod motion;
pub mod spatial;

use crate::Error;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// DejaVu Sans (Bitstream Vera license, see `assets/README.md`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// A static arm shape to draw: nodal poses and radii, and per-element activations.
#[derive(Clone, Debug)]
pub struct ArmShape {
    /// Node positions `[x, y]` and angles θ (m, rad), base first.
    pub nodes: Vec<[f64; 3]>,
    /// Radius at each node, m.
    pub radii: Vec<f64>,
    /// Per element: LM_t, LM_b, TM activations in [0, 1].
    pub activations: Vec<[f64; 3]>,
    /// Legend label.
    pub label: String,
}

/// Everything the arm figure shows.
#[derive(Clone, Debug, Default)]
pub struct ArmFigure {
    /// Title.
    pub title: String,
    /// Targets `[x, y]`, m.
    pub targets: Vec<[f64; 2]>,
    /// A circular object: centre (m) and radius (m).
    pub object: Option<([f64; 2], f64)>,
    /// The static shapes, drawn solid with their activations.
    pub shapes: Vec<ArmShape>,
    /// Centrelines along the simulated motion, drawn faint.
    pub snapshots: Vec<Vec<[f64; 2]>>,
}

/// Activation profiles along the arm, one set per target.
#[derive(Clone, Debug, Default)]
pub struct ActivationFigure {
    /// Title.
    pub title: String,
    /// Arc length of each element midpoint, m.
    pub s: Vec<f64>,
    /// Per set: label and the three profiles (LM_t, LM_b, TM).
    pub sets: Vec<(String, [Vec<f64>; 3])>,
}

/// `H`, `T`, `V` over time with the activation switches marked.
#[derive(Clone, Debug, Default)]
pub struct EnergyFigure {
    /// Title.
    pub title: String,
    /// Time, s.
    pub t: Vec<f64>,
    /// Total energy `H = T + V_h(α)`, J.
    pub h: Vec<f64>,
    /// Kinetic energy, J.
    pub kinetic: Vec<f64>,
    /// Switch times, s.
    pub switches: Vec<f64>,
}

fn fonts_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    })
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

const TOP: RGBColor = RGBColor(214, 39, 40);
const BOTTOM: RGBColor = RGBColor(31, 119, 180);
const TRANSVERSE: RGBColor = RGBColor(44, 160, 44);
/// The planar muscles' colours, in `MUSCLE_NAMES` order.
pub(crate) const MUSCLE_COLOURS: [RGBColor; 3] = [TOP, BOTTOM, TRANSVERSE];
const TARGET: RGBColor = RGBColor(255, 127, 14);
const SNAPSHOT: RGBColor = RGBColor(148, 103, 189);

fn style_for(text: bool, size: u32) -> TextStyle<'static> {
    if text {
        ("sans-serif", size).into_font().color(&BLACK)
    } else {
        ("sans-serif", 0).into_font().color(&TRANSPARENT)
    }
}

impl ArmFigure {
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut pts: Vec<[f64; 2]> = self.targets.clone();
        for s in &self.shapes {
            pts.extend(s.nodes.iter().map(|n| [n[0], n[1]]));
        }
        for s in &self.snapshots {
            pts.extend(s.iter().copied());
        }
        if let Some((c, r)) = self.object {
            pts.push([c[0] - r, c[1] - r]);
            pts.push([c[0] + r, c[1] + r]);
        }
        pts.push([0.0, 0.0]);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &pts {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let pad = 0.03;
        (x0 - pad, x1 + pad, y0 - pad, y1 + pad)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (x0, x1, y0, y1) = self.bounds();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, style_for(text, 22))
            .margin(12)
            .x_label_area_size(if text { 36 } else { 0 })
            .y_label_area_size(if text { 50 } else { 0 })
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(style_for(text, 14))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        // Faint early, darker later: the order of the motion can be read off.
        let last = self.snapshots.len().saturating_sub(1).max(1) as f64;
        for (k, snap) in self.snapshots.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                snap.iter().map(|p| (p[0], p[1])),
                SNAPSHOT.mix(0.1 + 0.4 * k as f64 / last).stroke_width(2),
            ))?;
        }
        if let Some((c, r)) = self.object {
            let ring: Vec<(f64, f64)> = (0..=120)
                .map(|k| {
                    let a = k as f64 / 120.0 * std::f64::consts::TAU;
                    (c[0] + r * a.cos(), c[1] + r * a.sin())
                })
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                ring.clone(),
                TARGET.mix(0.35).filled(),
            )))?;
            chart.draw_series(LineSeries::new(ring, TARGET.stroke_width(2)))?;
        }
        for shape in &self.shapes {
            draw_shape(&mut chart, shape)?;
        }
        for (i, t) in self.targets.iter().enumerate() {
            chart.draw_series(std::iter::once(Circle::new((t[0], t[1]), 7, TARGET.filled())))?;
            if text {
                chart.draw_series(std::iter::once(Text::new(
                    format!("{}", i + 1),
                    (t[0] + 0.006, t[1] + 0.006),
                    style_for(text, 16),
                )))?;
            }
        }
        if text {
            let legend = [
                ("LM_t activation", TOP),
                ("LM_b activation", BOTTOM),
                ("TM activation", TRANSVERSE),
                ("target / object", TARGET),
                ("simulated motion", SNAPSHOT),
            ];
            for (k, (name, color)) in legend.iter().enumerate() {
                let y = y1 - (y1 - y0) * (0.04 + 0.05 * k as f64);
                let x = x0 + (x1 - x0) * 0.03;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x, y), (x + (x1 - x0) * 0.03, y - (y1 - y0) * 0.025)],
                    color.filled(),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    name.to_string(),
                    (x + (x1 - x0) * 0.045, y),
                    style_for(text, 14),
                )))?;
            }
        }
        root.present()
    }
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The series legend every figure uses: a light box with a black border.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    font_size: u32,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .label_font(style_for(true, font_size))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

fn draw_shape<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, shape: &ArmShape) -> DrawResult<DB> {
    let side = |i: usize, sign: f64, frac: f64| {
        let [x, y, th] = shape.nodes[i];
        let r = shape.radii[i] * frac * sign;
        (x - r * th.sin(), y + r * th.cos())
    };
    for (j, a) in shape.activations.iter().enumerate() {
        let top = vec![
            side(j, 0.0, 1.0),
            side(j, 1.0, 1.0),
            side(j + 1, 1.0, 1.0),
            side(j + 1, 0.0, 1.0),
        ];
        let bottom = vec![
            side(j, 0.0, 1.0),
            side(j, -1.0, 1.0),
            side(j + 1, -1.0, 1.0),
            side(j + 1, 0.0, 1.0),
        ];
        chart.draw_series(std::iter::once(Polygon::new(
            top,
            TOP.mix(0.12 + 0.88 * a[0]).filled(),
        )))?;
        chart.draw_series(std::iter::once(Polygon::new(
            bottom,
            BOTTOM.mix(0.12 + 0.88 * a[1]).filled(),
        )))?;
    }
    for (j, a) in shape.activations.iter().enumerate() {
        if a[2] > 0.0 {
            chart.draw_series(LineSeries::new(
                [side(j, 0.0, 1.0), side(j + 1, 0.0, 1.0)],
                TRANSVERSE.mix(a[2]).stroke_width(3),
            ))?;
        }
    }
    let outline: Vec<(f64, f64)> = (0..shape.nodes.len())
        .map(|i| side(i, 1.0, 1.0))
        .chain((0..shape.nodes.len()).rev().map(|i| side(i, -1.0, 1.0)))
        .collect();
    chart.draw_series(LineSeries::new(outline, BLACK.mix(0.6).stroke_width(1)))?;
    Ok(())
}

impl ActivationFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, style_for(text, 22))?;
        let panels = root.split_evenly((3, 1));
        let names = ["LM_t (top longitudinal)", "LM_b (bottom longitudinal)", "TM (transverse)"];
        let colors = [TOP, BOTTOM, TRANSVERSE];
        let s_max = self.s.last().copied().unwrap_or(1.0) * 1.02;
        for (m, panel) in panels.iter().enumerate() {
            let mut chart = ChartBuilder::on(panel)
                .caption(names[m], style_for(text, 16))
                .margin(8)
                .x_label_area_size(if text { 30 } else { 0 })
                .y_label_area_size(if text { 40 } else { 0 })
                .build_cartesian_2d(0.0..s_max, -0.02..1.05)?;
            chart
                .configure_mesh()
                .x_desc("s (m)")
                .y_desc("activation")
                .label_style(style_for(text, 12))
                .draw()?;
            for (k, (label, profiles)) in self.sets.iter().enumerate() {
                // The paper's Fig. 4b: dotted, dashed, then solid lines, one per target.
                let shade = colors[m]
                    .mix(1.0 - 0.4 * (self.sets.len() - 1 - k) as f64 / self.sets.len() as f64);
                let points = self.s.iter().copied().zip(profiles[m].iter().copied());
                let style = shade.stroke_width(2);
                let series = match self.sets.len() - 1 - k {
                    0 => chart.draw_series(LineSeries::new(points, style))?,
                    1 => chart.draw_series(DashedLineSeries::new(points, 9, 5, style))?,
                    _ => chart.draw_series(DashedLineSeries::new(points, 2, 4, style))?,
                };
                if text {
                    let dash = self.sets.len() - 1 - k;
                    series.label(label.clone()).legend(move |(x, y)| {
                        let pts: Vec<(i32, i32)> = match dash {
                            0 => vec![(x, y), (x + 18, y)],
                            _ => vec![(x, y), (x + 6, y)],
                        };
                        PathElement::new(pts, shade.stroke_width(3))
                    });
                }
            }
            if text && !self.sets.is_empty() {
                draw_legend(&mut chart, 12)?;
            }
        }
        root.present()
    }
}

impl EnergyFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let t1 = self.t.last().copied().unwrap_or(1.0);
        let lo = self.h.iter().chain(&self.kinetic).copied().fold(f64::MAX, f64::min);
        let hi = self.h.iter().chain(&self.kinetic).copied().fold(f64::MIN, f64::max);
        let pad = 0.05 * (hi - lo).abs().max(1e-12);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, style_for(text, 22))
            .margin(12)
            .x_label_area_size(if text { 36 } else { 0 })
            .y_label_area_size(if text { 70 } else { 0 })
            .build_cartesian_2d(0.0..t1, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("energy (J)")
            .label_style(style_for(text, 14))
            .draw()?;
        for &s in &self.switches {
            chart.draw_series(LineSeries::new(
                [(s, lo - pad), (s, hi + pad)],
                BLACK.mix(0.4).stroke_width(1),
            ))?;
        }
        let h = chart.draw_series(LineSeries::new(
            self.t.iter().copied().zip(self.h.iter().copied()),
            SNAPSHOT.stroke_width(2),
        ))?;
        if text {
            h.label("H = T + V_h(α)")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], SNAPSHOT.stroke_width(3)));
        }
        let k = chart.draw_series(LineSeries::new(
            self.t.iter().copied().zip(self.kinetic.iter().copied()),
            TARGET.stroke_width(1),
        ))?;
        if text {
            k.label("T (kinetic)")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], TARGET.stroke_width(3)));
            draw_legend(&mut chart, 14)?;
        }
        root.present()
    }
}

/// A map over a grid of targets: each cell filled by a value (a colour scale) or by a
/// category (a muscle), a contour, and the straight arm for scale.
#[derive(Clone, Debug, Default)]
pub struct MapFigure {
    /// Title.
    pub title: String,
    /// The axes' labels (x, y), with their units.
    pub axis_labels: [String; 2],
    /// Corners of every cell, in the axes' units.
    pub cells: Vec<[[f64; 2]; 4]>,
    /// A value per cell (continuous colour scale), or empty.
    pub values: Vec<f64>,
    /// A category (muscle or group) index per cell (`None` grey), or empty.
    pub categories: Vec<Option<usize>>,
    /// The categories' names, coloured as in the arm figures, drawn as a legend (empty: none).
    pub category_names: Vec<String>,
    /// The categories' colours.
    pub palette: Vec<RGBColor>,
    /// What the values are.
    pub legend: String,
    /// Segments drawn in black (e.g. the reachability contour), m.
    pub contour: Vec<([f64; 2], [f64; 2])>,
    /// Length of the straight arm drawn for scale, m (0: none, for maps not in metres).
    pub arm_length: f64,
    /// Its base and tip radii, m.
    pub arm_radius: [f64; 2],
}

/// The edges between a reachable and an unreachable neighbour of a `rows × cols` map
/// (`reach[r · cols + c]`, `None`: not mapped), with cell corners counter-clockwise from
/// `corners(r, c)`; with `wrap_cols` the last column neighbours the first (an azimuth),
/// the edge drawn on the last column's side.
pub(crate) fn reach_contour(
    rows: usize,
    cols: usize,
    reach: &[Option<bool>],
    corners: impl Fn(usize, usize) -> [[f64; 2]; 4],
    wrap_cols: bool,
) -> Vec<([f64; 2], [f64; 2])> {
    let mut contour = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let Some(here) = reach[r * cols + c] else {
                continue;
            };
            let k = corners(r, c);
            let right = if c + 1 < cols { Some(c + 1) } else { wrap_cols.then_some(0) };
            if right.is_some_and(|n| n != c && reach[r * cols + n].is_some_and(|n| n != here)) {
                contour.push((k[1], k[2]));
            }
            if r + 1 < rows && reach[(r + 1) * cols + c].is_some_and(|n| n != here) {
                contour.push((k[2], k[3]));
            }
        }
    }
    contour
}

/// A perceptually ordered colour scale (viridis-like) at `t ∈ [0, 1]`.
fn scale(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * 4.0;
    let k = (t.floor() as usize).min(3);
    let f = t - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl MapFigure {
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = if self.arm_length > 0.0 {
            (0.0f64, self.arm_length, -self.arm_radius[0], self.arm_radius[0])
        } else {
            (f64::MAX, f64::MIN, f64::MAX, f64::MIN)
        };
        for c in &self.cells {
            for p in c {
                x0 = x0.min(p[0]);
                x1 = x1.max(p[0]);
                y0 = y0.min(p[1]);
                y1 = y1.max(p[1]);
            }
        }
        (x0, x1, y0, y1)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (x0, x1, y0, y1) = self.bounds();
        let (lo, hi) =
            self.values.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        let caption = if self.values.is_empty() {
            self.title.clone()
        } else {
            format!(
                "{} — colour: {} from {:.3} (dark) to {:.3} (yellow)",
                self.title, self.legend, lo, hi
            )
        };
        let mut chart = ChartBuilder::on(root)
            .caption(caption, style_for(text, 16))
            .margin(12)
            .x_label_area_size(if text { 36 } else { 0 })
            .y_label_area_size(if text { 62 } else { 0 })
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.axis_labels[0].as_str())
            .y_desc(self.axis_labels[1].as_str())
            .label_style(style_for(text, 14))
            .draw()?;
        let grey = RGBColor(200, 200, 200);
        for (k, c) in self.cells.iter().enumerate() {
            let colour = if let Some(v) = self.values.get(k) {
                scale((v - lo) / (hi - lo).max(1e-300))
            } else {
                self.categories
                    .get(k)
                    .copied()
                    .flatten()
                    .and_then(|m| self.palette.get(m).copied())
                    .unwrap_or(grey)
            };
            chart.draw_series(std::iter::once(Polygon::new(
                c.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                colour.filled(),
            )))?;
        }
        for (a, b) in &self.contour {
            chart.draw_series(LineSeries::new(
                [(a[0], a[1]), (b[0], b[1])],
                BLACK.stroke_width(2),
            ))?;
        }
        if text && !self.category_names.is_empty() {
            for (name, &colour) in self.category_names.iter().zip(&self.palette) {
                chart
                    .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                    });
            }
            draw_legend(&mut chart, 13)?;
        }
        if self.arm_length > 0.0 {
            let [rb, rt] = self.arm_radius;
            let outline =
                vec![(0.0, rb), (self.arm_length, rt), (self.arm_length, -rt), (0.0, -rb)];
            chart.draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                WHITE.mix(0.85).filled(),
            )))?;
            chart.draw_series(LineSeries::new(
                outline.into_iter().chain(std::iter::once((0.0, rb))),
                BLACK.stroke_width(1),
            ))?;
        }
        root.present()
    }
}

/// A tracking run: the target's path and the tip's, and the tip-to-target distance over
/// time, moving and held still.
#[derive(Clone, Debug, Default)]
pub struct TrackingFigure {
    /// Title.
    pub title: String,
    /// The target's path `[x, y]`, m.
    pub path: Vec<[f64; 2]>,
    /// The tip's path `[x, y]` after the first lap, m.
    pub tip: Vec<[f64; 2]>,
    /// `[t, distance]` (s, m) for the moving target.
    pub error: Vec<[f64; 2]>,
    /// `[t, distance]` (s, m) for the target held still.
    pub held_still_error: Vec<[f64; 2]>,
    /// Where the measured window starts, s.
    pub window_start: f64,
}

impl TrackingFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, style_for(text, 20))?;
        let (top, bottom) = root.split_vertically(420);
        let pts = self.path.iter().chain(&self.tip);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in pts {
            (x0, x1, y0, y1) = (x0.min(p[0]), x1.max(p[0]), y0.min(p[1]), y1.max(p[1]));
        }
        // Equal scales on both axes, centred on the paths.
        let half = 0.5 * (x1 - x0).max(y1 - y0).max(1e-3) + 0.01;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut chart = ChartBuilder::on(&top)
            .margin(12)
            .x_label_area_size(if text { 36 } else { 0 })
            .y_label_area_size(if text { 56 } else { 0 })
            .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(style_for(text, 14))
            .draw()?;
        let paths = [
            (&self.path, TARGET, "target path"),
            (&self.tip, SNAPSHOT, "tip, after the first lap"),
        ];
        draw_labelled_lines(&mut chart, &paths, 1.0, text)?;
        let t1 = self.error.iter().chain(&self.held_still_error).map(|e| e[0]).fold(1e-9, f64::max);
        let hi = 1e3
            * self.error.iter().chain(&self.held_still_error).map(|e| e[1]).fold(1e-9, f64::max);
        let mut chart = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(if text { 36 } else { 0 })
            .y_label_area_size(if text { 56 } else { 0 })
            .build_cartesian_2d(0.0..t1, 0.0..1.05 * hi)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("tip to target (mm)")
            .label_style(style_for(text, 14))
            .draw()?;
        chart.draw_series(LineSeries::new(
            [(self.window_start, 0.0), (self.window_start, 1.05 * hi)],
            BLACK.mix(0.4).stroke_width(1),
        ))?;
        let errors = [
            (&self.error, SNAPSHOT, "moving target"),
            (&self.held_still_error, TRANSVERSE, "target held still"),
        ];
        draw_labelled_lines(&mut chart, &errors, 1e3, text)?;
        root.present()
    }
}

/// Draws each `(points, colour, label)` as a line through `[x, y · y_scale]`, with a legend.
fn draw_labelled_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    lines: &[(&Vec<[f64; 2]>, RGBColor, &str)],
    y_scale: f64,
    text: bool,
) -> DrawResult<DB> {
    for &(points, colour, name) in lines {
        let drawn = chart.draw_series(LineSeries::new(
            points.iter().map(|p| (p[0], y_scale * p[1])),
            colour.stroke_width(2),
        ))?;
        if text {
            drawn.label(name).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(3))
            });
        }
    }
    if text {
        draw_legend(chart, 14)?;
    }
    Ok(())
}

/// A figure of any kind.
pub enum Figure<'a> {
    /// The arm.
    Arm(&'a ArmFigure),
    /// Activation profiles.
    Activations(&'a ActivationFigure),
    /// Energy over time.
    Energy(&'a EnergyFigure),
    /// A map over a grid of targets.
    Map(&'a MapFigure),
    /// The spatial arm in three views.
    Spatial(&'a spatial::SpatialArmFigure),
    /// A tracking run.
    Tracking(&'a TrackingFigure),
}

impl Figure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> DrawResult<DB> {
        match self {
            Figure::Arm(f) => f.draw(root, text),
            Figure::Activations(f) => f.draw(root, text),
            Figure::Energy(f) => f.draw(root, text),
            Figure::Map(f) => f.draw(root, text),
            Figure::Spatial(f) => f.draw(root, text),
            Figure::Tracking(f) => f.draw(root, text),
        }
    }

    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Arm(f) => {
                let (x0, x1, y0, y1) = f.bounds();
                let w = 900u32;
                let h = ((w as f64) * (y1 - y0) / (x1 - x0)).clamp(300.0, 1400.0) as u32 + 40;
                (w, h)
            }
            Figure::Activations(_) => (800, 900),
            Figure::Energy(_) => (900, 500),
            Figure::Spatial(_) => (1200, 980),
            Figure::Tracking(_) => (700, 760),
            Figure::Map(f) => {
                let (x0, x1, y0, y1) = f.bounds();
                (900, ((860.0 * (y1 - y0) / (x1 - x0)).clamp(300.0, 1400.0)) as u32 + 60)
            }
        }
    }
}

/// Writes `dir/name.svg` and `dir/name.png` (each to a temporary file, then renamed).
pub fn save(figure: &Figure<'_>, dir: &Path, name: &str) -> Result<Vec<PathBuf>, Error> {
    crate::io::ensure_dir(dir)?;
    let size = figure.size();
    let fail = |path: &Path, e: String| Error::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let svg_path = dir.join(format!("{name}.svg"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        figure.draw(&root, fonts_ready()).map_err(|e| fail(&svg_path, e.to_string()))?;
    }
    crate::io::write_atomic(dir, &format!("{name}.svg"), svg.as_bytes())?;
    let png_path = dir.join(format!("{name}.png"));
    let io_err = |source| Error::Output { path: png_path.clone(), source };
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".partial.png")
        .tempfile_in(dir)
        .map_err(io_err)?;
    {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        figure.draw(&root, fonts_ready()).map_err(|e| fail(&png_path, e.to_string()))?;
    }
    tmp.persist(&png_path).map_err(|e| io_err(e.error))?;
    Ok(vec![svg_path, png_path])
}

#[cfg(test)]
mod tests {
    use super::reach_contour;

    #[test]
    fn the_reach_contour_separates_reachable_cells_and_wraps_in_azimuth() {
        // Two rows of four cells, only the first column reachable.
        let reach: Vec<Option<bool>> = (0..8).map(|k| Some(k % 4 == 0)).collect();
        let corners = |r: usize, c: usize| {
            let (x, y) = (c as f64, r as f64);
            [[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]]
        };
        let open = reach_contour(2, 4, &reach, corners, false);
        assert_eq!(open, [([1.0, 0.0], [1.0, 1.0]), ([1.0, 1.0], [1.0, 2.0])]);
        let wrapped = reach_contour(2, 4, &reach, corners, true);
        assert_eq!(wrapped.len(), 4);
        assert!(wrapped.contains(&([4.0, 0.0], [4.0, 1.0])), "{wrapped:?}");
        let mut unmapped = reach.clone();
        unmapped[3] = None;
        assert_eq!(reach_contour(2, 4, &unmapped, corners, true).len(), 3);
    }
}
