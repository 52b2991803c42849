//! `motion.gif` of the 3D arm: the frames of a [`SpatialScene`] in four orthographic views
//! — top (x–y), side (x–z), end (y–z), as the 3D arm figure draws them, and the oblique
//! view `viewer.html` opens its orbit with. The arm is drawn with its width (its outline,
//! a tube of the node radii), the transverse group's activation on the centreline and
//! every other fibre on the surface, `x = r + ρ φ(s) (cos ψ d1 + sin ψ d2)`, coloured by
//! its group and shaded by its activation; fibres behind the centreline drawn faint.

use super::super::spatial::GROUP_COLOURS;
use super::{TRANSPARENT_INDEX, encode_frames, ramp};
use crate::figures::{TARGET, fonts_ready, style_for};
use crate::io::viewer::spatial::SpatialScene;
use plotters::prelude::*;

/// Width and height of the 3D animation, px (four panels of 320 × 240).
pub const SPATIAL_SIZE: (u32, u32) = (640, 480);

/// The oblique view's azimuth and elevation of the viewer, degrees (the page's orbit
/// starts there too).
pub const OBLIQUE_DEG: (f64, f64) = (-120.0, 20.0);

/// Height of a panel's caption strip, px.
const CAPTION: i32 = 18;

type Vec3 = [f64; 3];

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// An orthographic view: screen axes `right`, `up` and `toward` the viewer (right × up).
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Screen x, a unit vector.
    pub right: Vec3,
    /// Screen y, a unit vector.
    pub up: Vec3,
    /// Toward the viewer.
    pub toward: Vec3,
}

impl View {
    /// The view with screen axes `right` and `up`.
    pub fn axes(right: Vec3, up: Vec3) -> Self {
        Self { right, up, toward: cross(right, up) }
    }

    /// The view from azimuth `yaw` and elevation `pitch` (rad), `z` up on the screen.
    pub fn orbit(yaw: f64, pitch: f64) -> Self {
        let toward = [pitch.cos() * yaw.cos(), pitch.cos() * yaw.sin(), pitch.sin()];
        let r = cross([0.0, 0.0, 1.0], toward);
        let n = dot(r, r).sqrt();
        let right = [r[0] / n, r[1] / n, r[2] / n];
        Self { right, up: cross(toward, right), toward }
    }

    fn project(&self, p: Vec3) -> [f64; 2] {
        [dot(p, self.right), dot(p, self.up)]
    }
}

/// The four views: caption and axes.
fn views() -> [(&'static str, View); 4] {
    let (yaw, pitch) = OBLIQUE_DEG;
    [
        ("top (x–y, from +z)", View::axes([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])),
        ("side (x–z, from −y)", View::axes([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])),
        ("end (y–z, from +x)", View::axes([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])),
        ("oblique", View::orbit(yaw.to_radians(), pitch.to_radians())),
    ]
}

/// The rotation of the unit quaternion `[w, x, y, z]` (renormalised): its columns `d1`,
/// `d2` (`d3` is not needed).
fn d1_d2(q: &[f64; 4]) -> (Vec3, Vec3) {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
    let [w, x, y, z] = q.map(|v| v / n);
    (
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)],
        [2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)],
    )
}

/// The drawn arm of frame `k`: centreline, and each fibre's points and offsets from the
/// centreline (for depth).
struct SpatialShape {
    centreline: Vec<Vec3>,
    fibres: Vec<Vec<(Vec3, Vec3)>>,
}

fn shape(scene: &SpatialScene, k: usize) -> SpatialShape {
    let arm = &scene.arm;
    let frame = &scene.frames[k].arms[0];
    let centreline: Vec<Vec3> = frame.centerline_m.iter().map(|p| [p[0], p[1], p[2]]).collect();
    let frames: Vec<(Vec3, Vec3)> =
        frame.orientations_wxyz.as_deref().unwrap_or_default().iter().map(d1_d2).collect();
    let fibres = arm
        .fibres
        .iter()
        .map(|f| {
            centreline
                .iter()
                .zip(&frames)
                .enumerate()
                .map(|(i, (p, (d1, d2)))| {
                    let s = arm.nodes_s_m[i];
                    let psi = f.angle_rad + std::f64::consts::TAU * f.turns * s / arm.length_m;
                    let rho = f.offset_fraction * arm.radii_m[i];
                    let o: Vec3 =
                        std::array::from_fn(|c| rho * (psi.cos() * d1[c] + psi.sin() * d2[c]));
                    ([p[0] + o[0], p[1] + o[1], p[2] + o[2]], o)
                })
                .collect()
        })
        .collect();
    SpatialShape { centreline, fibres }
}

/// Each group's activation in element `j` at time `t` (s), ramps mixed linearly.
fn activation(scene: &SpatialScene, t: f64, group: usize, j: usize) -> f64 {
    let sch = &scene.schedule;
    let k = sch.partition_point(|p| p.start_s <= t).saturating_sub(1);
    let Some(p) = sch.get(k) else { return 0.0 };
    let at = |piece: &crate::io::viewer::PieceView| {
        piece.activations.get(group).and_then(|row| row.get(j)).copied().unwrap_or(0.0)
    };
    match k.checked_sub(1).map(|q| &sch[q]) {
        Some(q) if p.ramp_s > 0.0 && t < p.start_s + p.ramp_s => {
            at(q) + (t - p.start_s) / p.ramp_s * (at(p) - at(q))
        }
        _ => at(p),
    }
}

/// Screen mapping of one panel: world `(u, v)` in the view to pixels of the panel.
#[derive(Clone, Copy, Debug)]
struct Window {
    centre: [f64; 2],
    scale: f64,
    size: (i32, i32),
}

impl Window {
    /// A window holding every point of the motion, the targets and the base, the same
    /// scale on both axes.
    fn of(scene: &SpatialScene, view: &View, size: (i32, i32)) -> Self {
        let pad = scene.arm.radii_m.iter().copied().fold(0.0, f64::max) + 0.01;
        let mut lo = [-pad; 2];
        let mut hi = [pad; 2];
        let points = scene
            .frames
            .iter()
            .flat_map(|f| f.arms[0].centerline_m.iter().map(|p| [p[0], p[1], p[2]]))
            .chain(scene.targets_m.iter().copied());
        for p in points {
            let q = view.project(p);
            for c in 0..2 {
                lo[c] = lo[c].min(q[c] - pad);
                hi[c] = hi[c].max(q[c] + pad);
            }
        }
        let (w, h) = (f64::from(size.0), f64::from(size.1 - CAPTION));
        let scale = (w / (hi[0] - lo[0])).min(h / (hi[1] - lo[1]));
        Self { centre: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])], scale, size }
    }

    fn px(&self, q: [f64; 2]) -> (i32, i32) {
        let (w, h) = (f64::from(self.size.0), f64::from(self.size.1 - CAPTION));
        (
            (0.5 * w + (q[0] - self.centre[0]) * self.scale).round() as i32,
            (f64::from(CAPTION) + 0.5 * h - (q[1] - self.centre[1]) * self.scale).round() as i32,
        )
    }
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Frame `k` of `scene` drawn into `rgb` (`SPATIAL_SIZE`, 3 bytes a pixel).
fn render(
    scene: &SpatialScene,
    k: usize,
    panels: &[(&'static str, View, Window)],
    rgb: &mut [u8],
) -> Result<(), String> {
    let text = fonts_ready();
    let t = scene.frames[k].t_s;
    let arm = &scene.arm;
    let shape = shape(scene, k);
    let n = shape.centreline.len();
    let element = |i: usize| {
        let s = 0.5 * (arm.nodes_s_m[i] + arm.nodes_s_m[i + 1]);
        ((s / arm.length_m * arm.elements as f64) as usize).min(arm.elements.saturating_sub(1))
    };
    let root = BitMapBackend::with_buffer(rgb, SPATIAL_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((2, 2));
    let current = scene.schedule.partition_point(|p| p.start_s <= t).saturating_sub(1);
    for (area, (caption, view, window)) in areas.iter().zip(panels) {
        area.draw(&Rectangle::new(
            [(0, 0), (window.size.0 - 1, window.size.1 - 1)],
            RGBColor(200, 200, 200).stroke_width(1),
        ))
        .map_err(err)?;
        area.draw(&Text::new(*caption, (6, 3), style_for(text, 13))).map_err(err)?;
        let px = |p: Vec3| window.px(view.project(p));
        let (bx, by) = px([0.0; 3]);
        area.draw(&Circle::new((bx, by), 4, BLACK.filled())).map_err(err)?;
        let (w, h) = (f64::from(window.size.0 - 1), f64::from(window.size.1 - 1));
        let pixel = |p: Vec3| {
            let (x, y) = px(p);
            (f64::from(x), f64::from(y))
        };
        for pair in scene.object_lines_m.iter().flat_map(|line| line.windows(2)) {
            let clipped = super::super::spatial::clip_segment(
                pixel(pair[0]),
                pixel(pair[1]),
                (0.0, f64::from(CAPTION)),
                (w, h),
            );
            if let Some((p, q)) = clipped {
                let ends = vec![(p.0 as i32, p.1 as i32), (q.0 as i32, q.1 as i32)];
                area.draw(&PathElement::new(ends, RGBColor(85, 85, 85).mix(0.7))).map_err(err)?;
            }
        }
        for (i, target) in scene.targets_m.iter().enumerate() {
            let (x, y) = px(*target);
            let a = if i == current.min(scene.targets_m.len() - 1) { 7 } else { 5 };
            let style = TARGET.stroke_width(2);
            area.draw(&PathElement::new(vec![(x - a, y - a), (x + a, y + a)], style))
                .map_err(err)?;
            area.draw(&PathElement::new(vec![(x - a, y + a), (x + a, y - a)], style))
                .map_err(err)?;
        }
        let fibres = |front: bool| -> Result<(), String> {
            for (f, points) in arm.fibres.iter().zip(&shape.fibres) {
                let colour = GROUP_COLOURS[f.group % GROUP_COLOURS.len()];
                for i in 0..n.saturating_sub(1) {
                    let depth = dot(points[i].1, view.toward) + dot(points[i + 1].1, view.toward);
                    if (depth >= 0.0) != front {
                        continue;
                    }
                    let u = activation(scene, t, f.group, element(i));
                    let alpha = (0.15 + 0.85 * u) * if front { 1.0 } else { 0.3 };
                    let width = if u > 0.0 { 2 } else { 1 };
                    area.draw(&PathElement::new(
                        vec![px(points[i].0), px(points[i + 1].0)],
                        colour.mix(alpha).stroke_width(width),
                    ))
                    .map_err(err)?;
                }
            }
            Ok(())
        };
        fibres(false)?;
        // The outline: each node offset by its radius across the projected centreline.
        let q: Vec<[f64; 2]> = shape.centreline.iter().map(|p| view.project(*p)).collect();
        let side = |sign: f64| -> Vec<(i32, i32)> {
            (0..n)
                .map(|i| {
                    let (a, b) = (q[i.saturating_sub(1)], q[(i + 1).min(n - 1)]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    let l = dx.hypot(dy);
                    let normal = if l > 1e-12 { [-dy / l, dx / l] } else { [0.0, 1.0] };
                    let r = sign * arm.radii_m[i];
                    window.px([q[i][0] + r * normal[0], q[i][1] + r * normal[1]])
                })
                .collect()
        };
        let mut outline = side(1.0);
        outline.extend(side(-1.0).into_iter().rev());
        area.draw(&Polygon::new(outline.clone(), RGBColor(110, 110, 110).mix(0.18).filled()))
            .map_err(err)?;
        outline.push(outline[0]);
        area.draw(&PathElement::new(outline, RGBColor(110, 110, 110).stroke_width(1)))
            .map_err(err)?;
        if let Some(g) = arm.transverse {
            let colour = GROUP_COLOURS[g % GROUP_COLOURS.len()];
            for i in 0..n.saturating_sub(1) {
                let u = activation(scene, t, g, element(i));
                if u > 0.0 {
                    area.draw(&PathElement::new(
                        vec![px(shape.centreline[i]), px(shape.centreline[i + 1])],
                        colour.mix(u).stroke_width(3),
                    ))
                    .map_err(err)?;
                }
            }
        }
        fibres(true)?;
        let (x, y) = px(shape.centreline[n - 1]);
        area.draw(&Circle::new((x, y), 3, BLACK.filled())).map_err(err)?;
    }
    root.draw(&Text::new(
        format!("t = {t:.2} s"),
        (SPATIAL_SIZE.0 as i32 - 90, SPATIAL_SIZE.1 as i32 / 2 + 3),
        style_for(text, 14),
    ))
    .map_err(err)?;
    root.present().map_err(err)
}

/// The 3D animation's palette: ramps from white to each group's colour, the outline's grey,
/// the targets' orange and black, then greys up to the transparent slot.
fn palette() -> Vec<u8> {
    let mut p: Vec<u8> = vec![255, 255, 255];
    for c in GROUP_COLOURS {
        ramp(&mut p, c, 24);
    }
    ramp(&mut p, RGBColor(110, 110, 110), 40);
    ramp(&mut p, TARGET, 16);
    ramp(&mut p, BLACK, 24);
    let used = p.len() / 3;
    for k in used..usize::from(TRANSPARENT_INDEX) {
        let v = (255 * (k - used) / (usize::from(TRANSPARENT_INDEX) - used)) as u8;
        p.extend([v, v, v]);
    }
    p.truncate(usize::from(TRANSPARENT_INDEX) * 3);
    p.extend([255, 255, 255]);
    p
}

/// Encodes the 3D `scene` as a GIF into `out`: at most [`super::FRAME_RATE`] frames per
/// simulated second, played in real time, the last held for 1 s.
pub fn encode(scene: &SpatialScene, out: impl std::io::Write) -> Result<(), String> {
    let size = ((SPATIAL_SIZE.0 / 2) as i32, (SPATIAL_SIZE.1 / 2) as i32);
    let panels: Vec<(&'static str, View, Window)> = views()
        .into_iter()
        .map(|(caption, view)| (caption, view, Window::of(scene, &view, size)))
        .collect();
    let times: Vec<f64> = scene.frames.iter().map(|f| f.t_s).collect();
    encode_frames(out, SPATIAL_SIZE, &palette(), &times, |k, rgb| render(scene, k, &panels, rgb))
}
