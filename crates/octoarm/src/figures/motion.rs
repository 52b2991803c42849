//! `motion.gif`: the motion of a run's [`Scene`] (the frames `viewer.html` plays), for a
//! slide or a paper's supplement. Each frame is drawn as the arm figure draws a static arm
//! (width, LM_t red above, LM_b blue below, TM green along the centreline, the targets
//! or the object), rasterised by plotters, mapped onto one fixed 256-colour palette (ramps
//! of the colours drawn and a small colour cube: no per-frame quantiser to run) and encoded by
//! the `gif` crate; each frame after the first stores only the rectangle that changed,
//! its unchanged pixels transparent. [`spatial`]: the 3D arm's motion in four views.

pub mod spatial;

use super::{ArmShape, BOTTOM, TARGET, TOP, TRANSVERSE, draw_shape, fonts_ready, style_for};
use crate::Error;
use crate::io::viewer::Scene;
use crate::io::viewer::spatial::SpatialScene;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Width and height of the animation, px.
pub const SIZE: (u32, u32) = (480, 360);

/// Most frames per simulated second; played at this rate the animation runs in real time.
pub const FRAME_RATE: f64 = 12.5;

/// The palette's index left out of the colours: "unchanged since the last frame".
const TRANSPARENT_INDEX: u8 = 255;

/// The fixed palette, `[r, g, b, …]`: ramps from white to each colour the frames use
/// (the muscles' tints, the targets, the object's and the outline's greys), a 4-level
/// colour cube for the rest, then the transparent slot.
fn palette() -> Vec<u8> {
    let mut p: Vec<u8> = Vec::with_capacity(256 * 3);
    p.extend([255, 255, 255]);
    ramp(&mut p, TOP, 44);
    ramp(&mut p, BOTTOM, 44);
    ramp(&mut p, TRANSVERSE, 24);
    ramp(&mut p, TARGET, 16);
    ramp(&mut p, BLACK, 48);
    for r in 0..4u8 {
        for g in 0..4u8 {
            for b in 0..4u8 {
                p.extend([r * 85, g * 85, b * 85]);
            }
        }
    }
    p.truncate(255 * 3);
    p.extend([255, 255, 255]);
    p
}

/// Appends to the palette `p` `levels` colours from white (excluded) to `c`.
fn ramp(p: &mut Vec<u8>, c: RGBColor, levels: u32) {
    for k in 1..=levels {
        let mix = |v: u8| (255 - (255 - u32::from(v)) * k / levels) as u8;
        p.extend([mix(c.0), mix(c.1), mix(c.2)]);
    }
}

/// Nearest palette entries of the colours met so far (a frame holds a few thousand).
struct Quantizer {
    palette: Vec<[i32; 3]>,
    cache: std::collections::HashMap<[u8; 3], u8>,
}

impl Quantizer {
    fn new(palette: &[u8]) -> Self {
        let colours = palette.chunks_exact(3).take(usize::from(TRANSPARENT_INDEX));
        Self {
            palette: colours.map(|c| [c[0], c[1], c[2]].map(i32::from)).collect(),
            cache: std::collections::HashMap::new(),
        }
    }

    fn index(&mut self, rgb: [u8; 3]) -> u8 {
        *self.cache.entry(rgb).or_insert_with(|| {
            let c = rgb.map(i32::from);
            let distance = |p: &[i32; 3]| (0..3).map(|i| (p[i] - c[i]).pow(2)).sum::<i32>();
            let (best, _) = self
                .palette
                .iter()
                .enumerate()
                .min_by_key(|(_, p)| distance(p))
                .expect("the palette has colours");
            best as u8
        })
    }
}

/// The arm of a frame as the figures draw it: poses from the centreline (θ its direction)
/// and each element's activations at `t` (s).
fn shape(scene: &Scene, frame: usize, t: f64) -> ArmShape {
    let points = &scene.frames[frame].arms[0].centerline_m;
    let n = points.len();
    let nodes: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let (a, b) = (&points[i.saturating_sub(1)], &points[(i + 1).min(n - 1)]);
            [points[i][0], points[i][1], (b[1] - a[1]).atan2(b[0] - a[0])]
        })
        .collect();
    let piece = scene.schedule.partition_point(|p| p.start_s <= t).saturating_sub(1);
    let held = scene.schedule.get(piece);
    let before = piece.checked_sub(1).and_then(|k| scene.schedule.get(k));
    let at = |m: usize, j: usize| -> f64 {
        let Some(p) = held else { return 0.0 };
        let value = p.activations.get(m).and_then(|row| row.get(j)).copied().unwrap_or(0.0);
        match before {
            Some(q) if p.ramp_s > 0.0 && t < p.start_s + p.ramp_s => {
                let from = q.activations.get(m).and_then(|row| row.get(j)).copied().unwrap_or(0.0);
                from + (t - p.start_s) / p.ramp_s * (value - from)
            }
            _ => value,
        }
    };
    let (s, length, elements) = (&scene.arm.nodes_s_m, scene.arm.length_m, scene.arm.elements);
    let activations = (0..n.saturating_sub(1))
        .map(|k| {
            let j = ((0.5 * (s[k] + s[k + 1]) / length * elements as f64) as usize)
                .min(elements.saturating_sub(1));
            [at(0, j), at(1, j), at(2, j)]
        })
        .collect();
    ArmShape { nodes, radii: scene.arm.radii_m.clone(), activations, label: String::new() }
}

/// The world box every frame is drawn in: the motion, the targets, the object and the
/// base, padded, stretched to the animation's aspect ratio.
fn bounds(scene: &Scene) -> (f64, f64, f64, f64) {
    let mut pts: Vec<[f64; 2]> = vec![[0.0, 0.0]];
    for f in &scene.frames {
        pts.extend(f.arms[0].centerline_m.iter().map(|p| [p[0], p[1]]));
    }
    pts.extend(scene.targets_m.iter().copied());
    if let Some(o) = &scene.object {
        let (c, r) = (o.center_m, o.radius_m);
        pts.extend([[c[0] - r, c[1] - r], [c[0] + r, c[1] + r]]);
    }
    let pad = 0.02;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pts {
        (x0, x1, y0, y1) = (x0.min(p[0]), x1.max(p[0]), y0.min(p[1]), y1.max(p[1]));
    }
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let aspect = f64::from(SIZE.0) / f64::from(SIZE.1);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half_w = 0.5 * (x1 - x0).max((y1 - y0) * aspect);
    let half_h = half_w / aspect;
    (cx - half_w, cx + half_w, cy - half_h, cy + half_h)
}

/// Frame `k` of `scene` drawn into `rgb` (`SIZE`, 3 bytes a pixel).
fn render(
    scene: &Scene,
    k: usize,
    box_m: (f64, f64, f64, f64),
    rgb: &mut [u8],
) -> Result<(), String> {
    let (x0, x1, y0, y1) = box_m;
    let t = scene.frames[k].t_s;
    let text = fonts_ready();
    let root = BitMapBackend::with_buffer(rgb, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .margin(4)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(-0.006, -0.02), (0.0, 0.02)],
            RGBColor(136, 136, 136).filled(),
        )))
        .map_err(|e| e.to_string())?;
    if let Some(o) = &scene.object {
        let r_px = (o.radius_m / (x1 - x0) * f64::from(SIZE.0 - 8)).round() as i32;
        let c = (o.center_m[0], o.center_m[1]);
        chart
            .draw_series([
                Circle::new(c, r_px, RGBColor(190, 190, 190).filled()),
                Circle::new(c, r_px, RGBColor(85, 85, 85).stroke_width(1)),
            ])
            .map_err(|e| e.to_string())?;
    }
    chart
        .draw_series(
            scene.targets_m.iter().map(|p| Cross::new((p[0], p[1]), 6, TARGET.stroke_width(2))),
        )
        .map_err(|e| e.to_string())?;
    draw_shape(&mut chart, &shape(scene, k, t)).map_err(|e| e.to_string())?;
    root.draw(&Text::new(format!("t = {t:.2} s"), (10, 8), style_for(text, 16)))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// The frames the animation shows of frames at `times` (s): at most [`FRAME_RATE`] per
/// simulated second, the last kept.
fn shown(times: &[f64]) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::new();
    for (k, &t) in times.iter().enumerate() {
        match kept.last() {
            Some(&j) if t - times[j] < (1.0 - 1e-9) / FRAME_RATE => {}
            _ => kept.push(k),
        }
    }
    if let (Some(&last), n) = (kept.last(), times.len())
        && n > 0
        && last != n - 1
    {
        kept.push(n - 1);
    }
    kept
}

/// Encodes `scene` as a GIF into `out`.
pub fn encode(scene: &Scene, out: impl std::io::Write) -> Result<(), String> {
    let box_m = bounds(scene);
    let times: Vec<f64> = scene.frames.iter().map(|f| f.t_s).collect();
    encode_frames(out, SIZE, &palette(), &times, |k, rgb| render(scene, k, box_m, rgb))
}

/// Encodes as a GIF of `size` px on `palette` (255 colours and the transparent slot) the
/// frames at `times` (s) that [`shown`] keeps, frame `k` drawn by `render(k, rgb)` into a
/// buffer of 3 bytes a pixel.
fn encode_frames(
    out: impl std::io::Write,
    size: (u32, u32),
    palette: &[u8],
    times: &[f64],
    mut render: impl FnMut(usize, &mut [u8]) -> Result<(), String>,
) -> Result<(), String> {
    let (w, h) = (size.0 as usize, size.1 as usize);
    let mut quantizer = Quantizer::new(palette);
    let mut encoder =
        gif::Encoder::new(out, size.0 as u16, size.1 as u16, palette).map_err(|e| e.to_string())?;
    encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| e.to_string())?;
    let frames = shown(times);
    let mut rgb = vec![0u8; w * h * 3];
    let mut previous: Option<Vec<u8>> = None;
    for (n, &k) in frames.iter().enumerate() {
        render(k, &mut rgb)?;
        let indexed: Vec<u8> =
            rgb.chunks_exact(3).map(|p| quantizer.index([p[0], p[1], p[2]])).collect();
        // Shown until the next frame's time (the last one for a second).
        let until = frames.get(n + 1).map_or(times[k] + 1.0, |&j| times[j]);
        let delay = ((until - times[k]) * 100.0).round().clamp(2.0, 6000.0) as u16;
        let mut frame = gif::Frame {
            delay,
            dispose: gif::DisposalMethod::Keep,
            width: size.0 as u16,
            height: size.1 as u16,
            ..gif::Frame::default()
        };
        match &previous {
            None => frame.buffer = std::borrow::Cow::Borrowed(&indexed),
            Some(prev) => {
                // The rectangle that changed; unchanged pixels inside it are transparent.
                let changed = |i: usize| indexed[i] != prev[i];
                let rows: Vec<usize> =
                    (0..h).filter(|&y| (0..w).any(|x| changed(y * w + x))).collect();
                let (top, bottom) = match (rows.first(), rows.last()) {
                    (Some(&a), Some(&b)) => (a, b),
                    _ => (0, 0),
                };
                let cols: Vec<usize> =
                    (0..w).filter(|&x| (top..=bottom).any(|y| changed(y * w + x))).collect();
                let (left, right) =
                    (cols.first().copied().unwrap_or(0), cols.last().copied().unwrap_or(0));
                let mut buffer = Vec::with_capacity((bottom - top + 1) * (right - left + 1));
                for y in top..=bottom {
                    for x in left..=right {
                        let i = y * w + x;
                        buffer.push(if changed(i) { indexed[i] } else { TRANSPARENT_INDEX });
                    }
                }
                frame.top = top as u16;
                frame.left = left as u16;
                frame.width = (right - left + 1) as u16;
                frame.height = (bottom - top + 1) as u16;
                frame.transparent = Some(TRANSPARENT_INDEX);
                frame.buffer = std::borrow::Cow::Owned(buffer);
            }
        }
        encoder.write_frame(&frame).map_err(|e| e.to_string())?;
        previous = Some(indexed);
    }
    Ok(())
}

/// Writes `dir/motion.gif` of `scene` (atomically).
pub fn write_motion_gif(dir: &Path, scene: &Scene) -> Result<PathBuf, Error> {
    write_gif(dir, |bytes| encode(scene, bytes))
}

/// Writes `dir/motion.gif` of the 3D `scene` (atomically).
pub fn write_spatial_motion_gif(dir: &Path, scene: &SpatialScene) -> Result<PathBuf, Error> {
    write_gif(dir, |bytes| spatial::encode(scene, bytes))
}

fn write_gif(
    dir: &Path,
    encode: impl FnOnce(&mut Vec<u8>) -> Result<(), String>,
) -> Result<PathBuf, Error> {
    let path = dir.join("motion.gif");
    let mut bytes = Vec::new();
    encode(&mut bytes)
        .map_err(|e| Error::Output { path: path.clone(), source: std::io::Error::other(e) })?;
    crate::io::write_atomic(dir, "motion.gif", &bytes)
}
