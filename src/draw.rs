//! Debug pictures of the pipeline stages.
//!
//! A [`Scene`] collects what one stage wants to show (scan points, slice
//! centres, skeleton segments, joint markers, names) in 3D.
//! [`render_views`] projects it orthographically into two panels placed side
//! by side in one PNG:
//!
//! * **front**: a camera in front of the person: screen-up is `up`,
//!   screen-right is the person's *left*, `up × front`;
//! * **side**: a camera at the person's right: screen-up is `up`,
//!   screen-right is `front`.
//!
//! Both panels use one scale, so lengths can be compared between them.
//! Small grey letters in the bottom corners of each panel repeat which way is
//! which (`L`/`R` in the front panel, `B`/`F` for back/front in the side
//! panel).
//!
//! The raster work is done by [`Canvas`], a plain RGB buffer whose drawing
//! calls clip against the picture (or a clip rectangle) and ignore
//! non-finite coordinates, so any input can be drawn without panicking.

use glam::{DVec2, DVec3, Vec3};
use std::io::{self, Write};
use std::path::Path;

/// An 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// Background colour of every picture.
pub const WHITE: Rgb = [255, 255, 255];
/// Opacity of one scene point; overlapping points darken, so a dense cloud
/// reads as shading.
pub const POINT_ALPHA: f32 = 0.3;
/// Thickness of scene lines, in pixels.
pub const LINE_WIDTH: f32 = 2.0;

const FRAME: Rgb = [200, 200, 200];
const INK: Rgb = [25, 25, 25];
const PANEL_NAME: Rgb = [110, 110, 110];
const HINT: Rgb = [165, 165, 165];
/// Largest side of a [`Canvas`], in pixels.
const MAX_SIDE: u32 = 16_384;
/// Range accepted for the width of one panel.
const MIN_PANEL: u32 = 32;
const MAX_PANEL: u32 = 4_096;
/// A panel is never taller than this many times its width.
const MAX_ASPECT: f64 = 3.0;
/// Margin around the content, as a fraction of the panel width.
const MARGIN: f64 = 0.05;

/// A scene in 3D: what to draw.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Drawn as 1-px dots, blended with [`POINT_ALPHA`].
    pub points: Vec<(Vec3, Rgb)>,
    /// Drawn [`LINE_WIDTH`] pixels thick.
    pub lines: Vec<(Vec3, Vec3, Rgb)>,
    /// Filled discs; the radius is in pixels.
    pub markers: Vec<(Vec3, Rgb, f32)>,
    /// Short text drawn next to a 3D point (to its right, or to its left
    /// near the panel's right edge) with the built-in font.
    pub labels: Vec<(Vec3, String, Rgb)>,
    /// Drawn at the top-left of the picture.
    pub title: String,
}

/// Renders `scene` into a PNG at `path` with a front and a side panel (see
/// the module documentation for the orientation).
///
/// Each panel is `panel_px` pixels wide (kept within 32..=4096); the height
/// follows the aspect of the content, capped at three times the width.
pub fn render_views(
    path: &Path,
    scene: &Scene,
    up: Vec3,
    front: Vec3,
    panel_px: u32,
) -> io::Result<()> {
    render_canvas(scene, up, front, panel_px).save_png(path)
}

/// Does the work of [`render_views`] without writing a file.
pub fn render_canvas(scene: &Scene, up: Vec3, front: Vec3, panel_px: u32) -> Canvas {
    let layout = Layout::new(scene, up, front, panel_px);
    let mut canvas = Canvas::new(layout.width(), layout.height(), WHITE);
    let ts = layout.text_scale;
    let tsf = ts as f32;
    // Labels start right of the largest marker so they do not cover it.
    let label_gap = scene
        .markers
        .iter()
        .map(|m| m.2)
        .filter(|r| r.is_finite())
        .fold(0.0_f32, f32::max)
        .min(20.0)
        + 3.0 * tsf;
    let (pw, ph) = (i64::from(layout.panel_w), i64::from(layout.panel_h));

    for view in [View::Front, View::Side] {
        let (ox, oy) = layout.panel_origin(view);
        let (ox, oy) = (i64::from(ox), i64::from(oy));
        canvas.set_clip(ox + 1, oy + 1, pw - 2, ph - 2);

        for &(p, colour) in &scene.points {
            if let Some([x, y]) = layout.to_pixel(view, p) {
                canvas.dot(x, y, colour, POINT_ALPHA);
            }
        }
        for &(a, b, colour) in &scene.lines {
            if let (Some(a), Some(b)) = (layout.to_pixel(view, a), layout.to_pixel(view, b)) {
                canvas.line(a[0], a[1], b[0], b[1], colour, LINE_WIDTH);
            }
        }
        for &(p, colour, radius) in &scene.markers {
            if let Some([x, y]) = layout.to_pixel(view, p) {
                canvas.disc(x, y, radius, colour);
            }
        }
        for (p, text, colour) in &scene.labels {
            let Some([x, y]) = layout.to_pixel(view, *p) else {
                continue;
            };
            let (w, h) = text_size(text, ts);
            // Right of the point, or left of it where the panel ends.
            let mut left = x + label_gap;
            if left + w as f32 > (ox + pw - 2) as f32 {
                left = x - label_gap - w as f32;
            }
            let top = y - 3.5 * tsf;
            let (Some(l), Some(t)) = (to_px(left), to_px(top)) else {
                continue;
            };
            canvas.fill_rect(l - 1, t - 1, i64::from(w) + 2, i64::from(h) + 2, WHITE, 0.7);
            canvas.text(left, top, text, *colour, ts);
        }

        canvas.reset_clip();
        canvas.rect_outline(ox, oy, pw, ph, FRAME);
        let pad = (4 * ts) as f32;
        let (oxf, oyf, pwf, phf) = (ox as f32, oy as f32, pw as f32, ph as f32);
        canvas.text(oxf + pad, oyf + pad, view.name(), PANEL_NAME, ts);
        let (hint_left, hint_right) = view.hints();
        let hint_y = oyf + phf - pad - 7.0 * tsf;
        canvas.text(oxf + pad, hint_y, hint_left, HINT, ts);
        let right_w = text_size(hint_right, ts).0 as f32;
        canvas.text(oxf + pwf - pad - right_w, hint_y, hint_right, HINT, ts);
    }

    canvas.text(4.0, 3.0, &scene.title, INK, ts);
    canvas
}

/// A distinct colour for index `i` (for regions/parts), readable on white.
///
/// The first 16 are picked by hand to be far apart; after them hues advance
/// by the golden ratio (so neighbouring indices still differ strongly) with
/// saturation and value cycling, and light results are darkened.
pub fn palette(i: usize) -> Rgb {
    const FIRST: [Rgb; 16] = [
        [200, 30, 30],
        [30, 90, 200],
        [30, 150, 50],
        [215, 110, 0],
        [130, 50, 170],
        [0, 150, 160],
        [180, 40, 130],
        [120, 90, 30],
        [100, 145, 0],
        [20, 40, 120],
        [220, 70, 100],
        [0, 100, 80],
        [150, 100, 215],
        [70, 100, 130],
        [90, 40, 20],
        [80, 0, 210],
    ];
    if let Some(&c) = FIRST.get(i) {
        return c;
    }
    const GOLDEN: f64 = 0.618_033_988_749_895;
    let hue = (i as f64 * GOLDEN).fract();
    let sat = [0.80, 0.95, 0.65][i % 3];
    let val = [0.85, 0.65, 0.75][(i / 3) % 3];
    let rgb = hsv_to_rgb(hue, sat, val);
    // Luma of the colour; keep it well below white.
    let luma = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    let k = if luma > 0.5 { 0.5 / luma } else { 1.0 };
    rgb.map(|c| (c * k * 255.0).round().clamp(0.0, 255.0) as u8)
}

fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [f64; 3] {
    let h6 = h.rem_euclid(1.0) * 6.0;
    let sector = h6.floor();
    let f = h6 - sector;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match sector as u8 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// One of the two panels of [`render_views`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Screen-right is the person's right, screen-up is `up`.
    Front,
    /// Screen-right is `front`, screen-up is `up`.
    Side,
}

impl View {
    fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
        }
    }

    /// Corner hints: what lies at screen-left and at screen-right.
    fn hints(self) -> (&'static str, &'static str) {
        match self {
            View::Front => ("R", "L"),
            View::Side => ("B", "F"),
        }
    }

    fn index(self) -> u32 {
        match self {
            View::Front => 0,
            View::Side => 1,
        }
    }
}

/// Where things land in the picture made by [`render_views`]: the view axes,
/// the shared scale and the panel geometry.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    right: DVec3,
    up: DVec3,
    front: DVec3,
    /// Pixels per scene unit, shared by both panels.
    scale: f64,
    mid_front: f64,
    mid_side: f64,
    mid_up: f64,
    panel_w: u32,
    panel_h: u32,
    header_h: u32,
    text_scale: u32,
}

impl Layout {
    /// Fits the content of `scene` (every finite position in it) into two
    /// panels of width `panel_px`.
    ///
    /// A zero or non-finite `up` falls back to +Y; a `front` that is zero,
    /// non-finite or parallel to `up` falls back to some direction
    /// perpendicular to `up`.
    pub fn new(scene: &Scene, up: Vec3, front: Vec3, panel_px: u32) -> Self {
        let (right, up, front) = view_basis(up, front);
        let panel_w = panel_px.clamp(MIN_PANEL, MAX_PANEL);
        let text_scale = (panel_w / 400).clamp(1, 4);
        let width = f64::from(panel_w);
        let margin = (width * MARGIN).round();

        let (mut fx, mut sx, mut sy) = (Span::EMPTY, Span::EMPTY, Span::EMPTY);
        for p in positions(scene) {
            let p = p.as_dvec3();
            let (a, b, c) = (p.dot(right), p.dot(front), p.dot(up));
            if a.is_finite() && b.is_finite() && c.is_finite() {
                fx.add(a);
                sx.add(b);
                sy.add(c);
            }
        }

        let max_h = width * MAX_ASPECT;
        let wide = fx.extent().max(sx.extent());
        let tall = sy.extent();
        let mut scale = f64::INFINITY;
        if wide > 0.0 {
            scale = scale.min((width - 2.0 * margin).max(1.0) / wide);
        }
        if tall > 0.0 {
            scale = scale.min((max_h - 2.0 * margin).max(1.0) / tall);
        }
        if !(scale.is_finite() && scale > 0.0) {
            scale = 1.0;
        }
        let min_h = (width / 4.0).max(f64::from(30 * text_scale));
        let panel_h = (tall * scale + 2.0 * margin).ceil().max(min_h).min(max_h) as u32;

        Layout {
            right,
            up,
            front,
            scale,
            mid_front: fx.mid(),
            mid_side: sx.mid(),
            mid_up: sy.mid(),
            panel_w,
            panel_h,
            header_h: 12 * text_scale + 2,
            text_scale,
        }
    }

    /// Width of the whole picture.
    pub fn width(&self) -> u32 {
        2 * self.panel_w
    }

    /// Height of the whole picture (title band plus panels).
    pub fn height(&self) -> u32 {
        self.header_h + self.panel_h
    }

    /// Size of one panel, frame included.
    pub fn panel_size(&self) -> (u32, u32) {
        (self.panel_w, self.panel_h)
    }

    /// Top-left pixel of a panel's frame.
    pub fn panel_origin(&self, view: View) -> (u32, u32) {
        (view.index() * self.panel_w, self.header_h)
    }

    /// Pixels per scene unit.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Unit vectors for screen-right in the front panel, screen-up, and
    /// screen-right in the side panel (= front).
    pub fn axes(&self) -> (Vec3, Vec3, Vec3) {
        (
            self.right.as_vec3(),
            self.up.as_vec3(),
            self.front.as_vec3(),
        )
    }

    /// Pixel position (x right, y down) of `p` in the picture, or `None`
    /// when it is not finite.
    pub fn to_pixel(&self, view: View, p: Vec3) -> Option<[f32; 2]> {
        let p = p.as_dvec3();
        let (across, mid) = match view {
            View::Front => (p.dot(self.right), self.mid_front),
            View::Side => (p.dot(self.front), self.mid_side),
        };
        let (ox, oy) = self.panel_origin(view);
        let x = f64::from(ox) + f64::from(self.panel_w) / 2.0 + (across - mid) * self.scale;
        let y = f64::from(oy) + f64::from(self.panel_h) / 2.0
            - (p.dot(self.up) - self.mid_up) * self.scale;
        let (x, y) = (x as f32, y as f32);
        (x.is_finite() && y.is_finite()).then_some([x, y])
    }
}

/// Orthonormal (right, up, front) with right = -(up × front).
fn view_basis(up: Vec3, front: Vec3) -> (DVec3, DVec3, DVec3) {
    let u = up.as_dvec3().try_normalize().unwrap_or(DVec3::Y);
    let f0 = front.as_dvec3();
    let f = (f0 - u * f0.dot(u))
        .try_normalize()
        .unwrap_or_else(|| u.any_orthonormal_vector());
    let left = u.cross(f);
    (left, u, f)
}

fn positions(scene: &Scene) -> impl Iterator<Item = Vec3> + '_ {
    scene
        .points
        .iter()
        .map(|p| p.0)
        .chain(scene.lines.iter().flat_map(|l| [l.0, l.1]))
        .chain(scene.markers.iter().map(|m| m.0))
        .chain(scene.labels.iter().map(|l| l.0))
}

/// A closed interval that grows to cover the values added to it.
#[derive(Clone, Copy, Debug)]
struct Span {
    lo: f64,
    hi: f64,
}

impl Span {
    const EMPTY: Span = Span {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }

    fn extent(&self) -> f64 {
        if self.hi >= self.lo {
            self.hi - self.lo
        } else {
            0.0
        }
    }

    fn mid(&self) -> f64 {
        if self.hi >= self.lo {
            self.lo + (self.hi - self.lo) / 2.0
        } else {
            0.0
        }
    }
}

/// An RGB picture with clipped drawing calls.
///
/// Coordinates are in pixels, x to the right and y down; pixel (i, j)
/// covers `[i, i+1) × [j, j+1)`. Every call ignores non-finite coordinates
/// and draws only inside the clip rectangle (the whole picture unless
/// [`Canvas::set_clip`] narrowed it).
#[derive(Clone, Debug)]
pub struct Canvas {
    width: u32,
    height: u32,
    data: Vec<u8>,
    clip: Clip,
}

/// Half-open pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug)]
struct Clip {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
}

impl Canvas {
    /// A picture filled with `background`; each side is kept within
    /// 1..=16384 pixels.
    pub fn new(width: u32, height: u32, background: Rgb) -> Self {
        let width = width.clamp(1, MAX_SIDE);
        let height = height.clamp(1, MAX_SIDE);
        let data = background.repeat(width as usize * height as usize);
        Canvas {
            width,
            height,
            data,
            clip: Clip {
                x0: 0,
                y0: 0,
                x1: i64::from(width),
                y1: i64::from(height),
            },
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row-major RGB bytes, three per pixel.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The colour at (x, y), or `None` outside the picture.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }

    /// Restricts drawing to the rectangle at (x, y) of size w × h (within the
    /// picture).
    pub fn set_clip(&mut self, x: i64, y: i64, w: i64, h: i64) {
        let (cw, ch) = (i64::from(self.width), i64::from(self.height));
        let x0 = x.clamp(0, cw);
        let y0 = y.clamp(0, ch);
        self.clip = Clip {
            x0,
            y0,
            x1: x.saturating_add(w.max(0)).clamp(x0, cw),
            y1: y.saturating_add(h.max(0)).clamp(y0, ch),
        };
    }

    /// Lets drawing reach the whole picture again.
    pub fn reset_clip(&mut self) {
        self.set_clip(0, 0, i64::from(self.width), i64::from(self.height));
    }

    /// Mixes `colour` into pixel (x, y) with opacity `alpha` (0..=1).
    pub fn blend(&mut self, x: i64, y: i64, colour: Rgb, alpha: f32) {
        let c = self.clip;
        if !(c.x0..c.x1).contains(&x) || !(c.y0..c.y1).contains(&y) || !alpha.is_finite() {
            return;
        }
        let a = alpha.clamp(0.0, 1.0);
        let i = (y as usize * self.width as usize + x as usize) * 3;
        for (dst, &src) in self.data[i..i + 3].iter_mut().zip(&colour) {
            let mixed = f32::from(src) * a + f32::from(*dst) * (1.0 - a);
            *dst = mixed.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// A one-pixel dot at (x, y) with opacity `alpha`.
    pub fn dot(&mut self, x: f32, y: f32, colour: Rgb, alpha: f32) {
        if let (Some(x), Some(y)) = (to_px(x), to_px(y)) {
            self.blend(x, y, colour, alpha);
        }
    }

    /// An opaque straight line about `width` pixels thick (1..=64).
    pub fn line(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, colour: Rgb, width: f32) {
        if ![x0, y0, x1, y1, width].iter().all(|v| v.is_finite()) {
            return;
        }
        let w = f64::from(width.clamp(1.0, 64.0));
        let c = self.clip;
        let pad = w + 2.0;
        let lo = DVec2::new(c.x0 as f64 - pad, c.y0 as f64 - pad);
        let hi = DVec2::new(c.x1 as f64 + pad, c.y1 as f64 + pad);
        let a = DVec2::new(f64::from(x0), f64::from(y0));
        let b = DVec2::new(f64::from(x1), f64::from(y1));
        // After clipping the segment is at most a picture diagonal long, so
        // the loop below is bounded whatever the input was.
        let Some((a, b)) = clip_segment(a, b, lo, hi) else {
            return;
        };
        let d = b - a;
        let major = d.x.abs().max(d.y.abs());
        // Spans are laid across the minor axis; widen them on diagonals so
        // the thickness measured across the line stays about `w`.
        let span = if major > 0.0 {
            (w * d.length() / major).round().max(1.0) as i64
        } else {
            w.round().max(1.0) as i64
        };
        let half = span as f64 / 2.0;
        let steps = major.ceil().max(1.0) as i64;
        let x_major = d.x.abs() >= d.y.abs();
        for i in 0..=steps {
            let p = a + d * (i as f64 / steps as f64);
            if x_major {
                let (col, start) = (p.x.floor() as i64, (p.y - half).round() as i64);
                for k in 0..span {
                    self.blend(col, start + k, colour, 1.0);
                }
            } else {
                let (row, start) = (p.y.floor() as i64, (p.x - half).round() as i64);
                for k in 0..span {
                    self.blend(start + k, row, colour, 1.0);
                }
            }
        }
    }

    /// A filled disc of `radius` pixels centred at (cx, cy); discs of
    /// radius 3 or more get a darker one-pixel rim so they stand out on
    /// lines and clouds of the same colour.
    pub fn disc(&mut self, cx: f32, cy: f32, radius: f32, colour: Rgb) {
        if !(cx.is_finite() && cy.is_finite() && radius.is_finite()) || radius <= 0.0 {
            return;
        }
        if radius < 1.0 {
            self.dot(cx, cy, colour, 1.0);
            return;
        }
        let r = f64::from(radius.min(1.0e5));
        let (cx, cy) = (f64::from(cx), f64::from(cy));
        let c = self.clip;
        let x_lo = (cx - r).floor().max(c.x0 as f64);
        let x_hi = (cx + r).ceil().min(c.x1 as f64);
        let y_lo = (cy - r).floor().max(c.y0 as f64);
        let y_hi = (cy + r).ceil().min(c.y1 as f64);
        if x_lo >= x_hi || y_lo >= y_hi {
            return;
        }
        let rim = colour.map(|v| (f32::from(v) * 0.55) as u8);
        let inner = if r >= 3.0 {
            (r - 1.0) * (r - 1.0)
        } else {
            f64::INFINITY
        };
        for y in y_lo as i64..y_hi as i64 {
            let dy = y as f64 + 0.5 - cy;
            for x in x_lo as i64..x_hi as i64 {
                let dx = x as f64 + 0.5 - cx;
                let d2 = dx * dx + dy * dy;
                if d2 <= r * r {
                    let paint = if d2 > inner { rim } else { colour };
                    self.blend(x, y, paint, 1.0);
                }
            }
        }
    }

    /// Fills the rectangle at (x, y) of size w × h with opacity `alpha`.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, colour: Rgb, alpha: f32) {
        let c = self.clip;
        let (x0, x1) = (x.max(c.x0), x.saturating_add(w).min(c.x1));
        let (y0, y1) = (y.max(c.y0), y.saturating_add(h).min(c.y1));
        for py in y0..y1 {
            for px in x0..x1 {
                self.blend(px, py, colour, alpha);
            }
        }
    }

    /// A one-pixel outline just inside the rectangle at (x, y) of size w × h.
    pub fn rect_outline(&mut self, x: i64, y: i64, w: i64, h: i64, colour: Rgb) {
        if w <= 0 || h <= 0 {
            return;
        }
        let (right, bottom) = (x.saturating_add(w - 1), y.saturating_add(h - 1));
        self.fill_rect(x, y, w, 1, colour, 1.0);
        self.fill_rect(x, bottom, w, 1, colour, 1.0);
        self.fill_rect(x, y, 1, h, colour, 1.0);
        self.fill_rect(right, y, 1, h, colour, 1.0);
    }

    /// Writes `s` with the built-in 5×7 font, `scale` pixels per font dot
    /// (1..=16), its first cell's top-left corner at (x, y). `'\n'` starts a
    /// new line; characters the font lacks are drawn as `?`. See
    /// [`text_size`] for the metrics.
    pub fn text(&mut self, x: f32, y: f32, s: &str, colour: Rgb, scale: u32) {
        let (Some(x0), Some(y0)) = (to_px(x), to_px(y)) else {
            return;
        };
        let k = i64::from(scale.clamp(1, 16));
        let (mut pen_x, mut pen_y) = (x0, y0);
        for ch in s.chars() {
            if ch == '\n' {
                pen_x = x0;
                pen_y = pen_y.saturating_add(LINE_ADVANCE * k);
                continue;
            }
            if pen_x < self.clip.x1 && pen_y < self.clip.y1 {
                let rows = glyph(ch).unwrap_or_else(|| rows_of(QUESTION));
                let drop = i64::from(descent(ch));
                for (row, bits) in (0_i64..).zip(rows) {
                    for col in 0..5_i64 {
                        if bits & (0b10000 >> col) != 0 {
                            let px = pen_x + col * k;
                            let py = pen_y + (row + drop) * k;
                            self.fill_rect(px, py, k, k, colour, 1.0);
                        }
                    }
                }
            }
            pen_x = pen_x.saturating_add(CHAR_ADVANCE * k);
        }
    }

    /// Writes the picture as an 8-bit RGB PNG.
    pub fn save_png(&self, path: &Path) -> io::Result<()> {
        let mut out = io::BufWriter::new(std::fs::File::create(path)?);
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(png_error)?;
            writer.write_image_data(&self.data).map_err(png_error)?;
            writer.finish().map_err(png_error)?;
        }
        out.flush()
    }
}

/// Keeps the kind of an I/O error; wraps the rest.
fn png_error(e: png::EncodingError) -> io::Error {
    match e {
        png::EncodingError::IoError(e) => e,
        other => io::Error::other(other.to_string()),
    }
}

/// The pixel index holding coordinate `v`, if `v` is finite and not absurdly
/// far away.
fn to_px(v: f32) -> Option<i64> {
    (v.is_finite() && v.abs() < 1.0e9).then(|| v.floor() as i64)
}

/// Liang–Barsky: the part of segment a–b inside the box lo–hi.
fn clip_segment(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> Option<(DVec2, DVec2)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    let bounds = [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ];
    for (p, q) in bounds {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((a + d * t0, a + d * t1))
}

/// Horizontal advance of one character, in font dots.
const CHAR_ADVANCE: i64 = 6;
/// Vertical advance of one line, in font dots (7 rows, 2 for descenders, 1
/// gap).
const LINE_ADVANCE: i64 = 10;

/// Width and height in pixels of `s` written by [`Canvas::text`] at `scale`:
/// 6 dots per character less the last gap, and 9 dots for one line (7 for the
/// glyph, 2 below for descenders) plus 10 for each further line.
pub fn text_size(s: &str, scale: u32) -> (u32, u32) {
    if s.is_empty() {
        return (0, 0);
    }
    let k = scale.clamp(1, 16);
    let lines = s.split('\n');
    let (mut count, mut widest) = (0_u32, 0_u32);
    for line in lines {
        count = count.saturating_add(1);
        widest = widest.max(u32::try_from(line.chars().count()).unwrap_or(u32::MAX));
    }
    let w = widest.saturating_mul(6).saturating_sub(1).saturating_mul(k);
    let h = (count - 1)
        .saturating_mul(10)
        .saturating_add(9)
        .saturating_mul(k);
    (w, h)
}

/// How many dots a glyph is drawn below its cell's top, for letters that
/// hang under the baseline.
fn descent(c: char) -> u32 {
    match c {
        'g' | 'p' | 'q' | 'y' => 2,
        ',' => 1,
        _ => 0,
    }
}

/// Bitmap of `?`, drawn for characters the font lacks.
const QUESTION: &str = ".###. #...# ....# ..##. ..#.. ..... ..#..";

/// The 5×7 bitmap of `c` as seven rows of five dots, top row first, `#` for
/// ink and `.` for paper, rows separated by spaces.
fn glyph_art(c: char) -> Option<&'static str> {
    let art = match c {
        ' ' => "..... ..... ..... ..... ..... ..... .....",
        '0' => ".###. #...# #..## #.#.# ##..# #...# .###.",
        '1' => "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.",
        '2' => ".###. #...# ....# ...#. ..#.. .#... #####",
        '3' => "##### ...#. ..#.. ...#. ....# #...# .###.",
        '4' => "...#. ..##. .#.#. #..#. ##### ...#. ...#.",
        '5' => "##### #.... ####. ....# ....# #...# .###.",
        '6' => "..##. .#... #.... ####. #...# #...# .###.",
        '7' => "##### ....# ...#. ..#.. .#... .#... .#...",
        '8' => ".###. #...# #...# .###. #...# #...# .###.",
        '9' => ".###. #...# #...# .#### ....# ...#. .##..",
        'A' => ".###. #...# #...# ##### #...# #...# #...#",
        'B' => "####. #...# #...# ####. #...# #...# ####.",
        'C' => ".###. #...# #.... #.... #.... #...# .###.",
        'D' => "###.. #..#. #...# #...# #...# #..#. ###..",
        'E' => "##### #.... #.... ####. #.... #.... #####",
        'F' => "##### #.... #.... ####. #.... #.... #....",
        'G' => ".###. #...# #.... #.### #...# #...# .####",
        'H' => "#...# #...# #...# ##### #...# #...# #...#",
        'I' => ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
        'J' => "..### ...#. ...#. ...#. ...#. #..#. .##..",
        'K' => "#...# #..#. #.#.. ##... #.#.. #..#. #...#",
        'L' => "#.... #.... #.... #.... #.... #.... #####",
        'M' => "#...# ##.## #.#.# #.#.# #...# #...# #...#",
        'N' => "#...# #...# ##..# #.#.# #..## #...# #...#",
        'O' => ".###. #...# #...# #...# #...# #...# .###.",
        'P' => "####. #...# #...# ####. #.... #.... #....",
        'Q' => ".###. #...# #...# #...# #.#.# #..#. .##.#",
        'R' => "####. #...# #...# ####. #.#.. #..#. #...#",
        'S' => ".#### #.... #.... .###. ....# ....# ####.",
        'T' => "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#..",
        'U' => "#...# #...# #...# #...# #...# #...# .###.",
        'V' => "#...# #...# #...# #...# #...# .#.#. ..#..",
        'W' => "#...# #...# #...# #.#.# #.#.# #.#.# .#.#.",
        'X' => "#...# #...# .#.#. ..#.. .#.#. #...# #...#",
        'Y' => "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#..",
        'Z' => "##### ....# ...#. ..#.. .#... #.... #####",
        'a' => "..... ..... .###. ....# .#### #...# .####",
        'b' => "#.... #.... #.##. ##..# #...# #...# ####.",
        'c' => "..... ..... .###. #.... #.... #...# .###.",
        'd' => "....# ....# .##.# #..## #...# #...# .####",
        'e' => "..... ..... .###. #...# ##### #.... .###.",
        'f' => "..##. .#..# .#... ###.. .#... .#... .#...",
        'g' => ".#### #...# #...# #...# .#### ....# .###.",
        'h' => "#.... #.... #.##. ##..# #...# #...# #...#",
        'i' => "..#.. ..... .##.. ..#.. ..#.. ..#.. .###.",
        'j' => "...#. ..... ..##. ...#. ...#. #..#. .##..",
        'k' => "#.... #.... #..#. #.#.. ##... #.#.. #..#.",
        'l' => ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
        'm' => "..... ..... ##.#. #.#.# #.#.# #.#.# #.#.#",
        'n' => "..... ..... #.##. ##..# #...# #...# #...#",
        'o' => "..... ..... .###. #...# #...# #...# .###.",
        'p' => "####. #...# #...# #...# ####. #.... #....",
        'q' => ".#### #...# #...# #...# .#### ....# ....#",
        'r' => "..... ..... #.##. ##..# #.... #.... #....",
        's' => "..... ..... .#### #.... .###. ....# ####.",
        't' => ".#... .#... ###.. .#... .#... .#..# ..##.",
        'u' => "..... ..... #...# #...# #...# #..## .##.#",
        'v' => "..... ..... #...# #...# #...# .#.#. ..#..",
        'w' => "..... ..... #...# #...# #.#.# #.#.# .#.#.",
        'x' => "..... ..... #...# .#.#. ..#.. .#.#. #...#",
        'y' => "#...# #...# #...# #...# .#### ....# .###.",
        'z' => "..... ..... ##### ...#. ..#.. .#... #####",
        '.' => "..... ..... ..... ..... ..... .##.. .##..",
        ',' => "..... ..... ..... ..... .##.. ..#.. .#...",
        '_' => "..... ..... ..... ..... ..... ..... #####",
        '-' => "..... ..... ..... ##### ..... ..... .....",
        ':' => "..... .##.. .##.. ..... .##.. .##.. .....",
        '(' => "...#. ..#.. .#... .#... .#... ..#.. ...#.",
        ')' => ".#... ..#.. ...#. ...#. ...#. ..#.. .#...",
        '/' => "..... ....# ...#. ..#.. .#... #.... .....",
        '+' => "..... ..#.. ..#.. ##### ..#.. ..#.. .....",
        '=' => "..... ..... ##### ..... ##### ..... .....",
        '<' => "...#. ..#.. .#... #.... .#... ..#.. ...#.",
        '>' => ".#... ..#.. ...#. ....# ...#. ..#.. .#...",
        '?' => QUESTION,
        _ => return None,
    };
    Some(art)
}

/// Rows of the glyph for `c`, top first, leftmost dot in bit 4.
fn glyph(c: char) -> Option<[u8; 7]> {
    glyph_art(c).map(rows_of)
}

/// Turns glyph art into row bit masks; anything but `#` is paper.
fn rows_of(art: &str) -> [u8; 7] {
    let mut rows = [0_u8; 7];
    for (row, text) in rows.iter_mut().zip(art.split(' ')) {
        for (col, dot) in text.bytes().take(5).enumerate() {
            if dot == b'#' {
                *row |= 0b10000 >> col;
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A fresh directory under the system temp dir for one test.
    fn temp_dir(name: &str) -> io::Result<PathBuf> {
        let dir =
            std::env::temp_dir().join(format!("slicerig-draw-{}-{}", std::process::id(), name));
        std::fs::create_dir_all(&dir)?;
        Ok(dir)
    }

    /// Tiny deterministic generator (xorshift) so the tests need no crate.
    struct Rand(u64);

    impl Rand {
        fn next_f32(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    const HEAD: Vec3 = Vec3::new(0.0, 1.72, 0.0);
    const NOSE: Vec3 = Vec3::new(0.0, 1.72, 0.1);
    const RIGHT_HAND: Vec3 = Vec3::new(-0.45, 1.1, 0.35);
    const LEFT_HAND: Vec3 = Vec3::new(0.4, 0.95, 0.0);

    /// A person standing along +Y and facing +Z, so their left is +X
    /// (Y × Z) and their right -X. The right arm reaches forward, the feet
    /// point forward, the torso is a cloud of points on a cylinder.
    fn stick_figure() -> Scene {
        let mut s = Scene {
            title: [
                "stick figure 0123456789",
                "ABCDEFGHIJKLMNOPQRSTUVWXYZ",
                "abcdefghijklmnopqrstuvwxyz . _ - : (ok?) ~",
            ]
            .join(" "),
            ..Scene::default()
        };
        let bone = palette(0);
        let chain = |s: &mut Scene, pts: &[Vec3], c: Rgb| {
            for w in pts.windows(2) {
                s.lines.push((w[0], w[1], c));
            }
        };
        let pelvis = Vec3::new(0.0, 1.0, 0.0);
        let chest = Vec3::new(0.0, 1.45, 0.0);
        let neck = Vec3::new(0.0, 1.58, 0.0);
        chain(&mut s, &[pelvis, chest, neck, HEAD], bone);
        let right_arm = [
            chest,
            Vec3::new(-0.2, 1.45, 0.0),
            Vec3::new(-0.35, 1.2, 0.1),
            RIGHT_HAND,
        ];
        chain(&mut s, &right_arm, palette(1));
        let left_arm = [
            chest,
            Vec3::new(0.2, 1.45, 0.0),
            Vec3::new(0.33, 1.2, 0.0),
            LEFT_HAND,
        ];
        chain(&mut s, &left_arm, palette(2));
        for (side, colour) in [(-1.0_f32, palette(3)), (1.0, palette(4))] {
            let leg = [
                pelvis,
                Vec3::new(0.1 * side, 1.0, 0.0),
                Vec3::new(0.12 * side, 0.5, 0.03),
                Vec3::new(0.12 * side, 0.08, 0.0),
                Vec3::new(0.12 * side, 0.0, 0.15),
            ];
            chain(&mut s, &leg, colour);
            s.markers.push((leg[4], colour, 4.0));
        }
        s.markers.push((HEAD, palette(5), 7.0));
        s.markers.push((NOSE, palette(6), 3.0));
        s.markers.push((RIGHT_HAND, palette(1), 5.0));
        s.markers.push((LEFT_HAND, palette(2), 5.0));
        s.labels.push((HEAD, "head".into(), INK));
        s.labels.push((RIGHT_HAND, "hand_R".into(), palette(1)));
        s.labels.push((LEFT_HAND, "hand_L".into(), palette(2)));
        s.labels
            .push((Vec3::new(-0.12, 0.0, 0.15), "toe_R".into(), palette(3)));
        s.labels.push((pelvis, "pelvis: y=1.0".into(), INK));
        let mut rng = Rand(0x2545_f491_4f6c_dd1d);
        for _ in 0..4000 {
            let a = rng.next_f32() * std::f32::consts::TAU;
            let y = 1.0 + 0.45 * rng.next_f32();
            let p = Vec3::new(0.15 * a.cos(), y, 0.1 * a.sin());
            s.points.push((p, [90, 90, 90]));
        }
        s
    }

    fn decode(path: &Path) -> io::Result<(png::OutputInfo, Vec<u8>)> {
        let decoder = png::Decoder::new(std::fs::File::open(path)?);
        let mut reader = decoder.read_info().map_err(io::Error::other)?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(io::Error::other)?;
        buf.truncate(info.buffer_size());
        Ok((info, buf))
    }

    fn rgb_at(info: &png::OutputInfo, buf: &[u8], [x, y]: [f32; 2]) -> Rgb {
        let i = (y as usize * info.width as usize + x as usize) * 3;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    #[test]
    fn stick_figure_png_decodes_with_markers_drawn() -> io::Result<()> {
        let scene = stick_figure();
        let dir = temp_dir("stick")?;
        let path = dir.join("stick.png");
        render_views(&path, &scene, Vec3::Y, Vec3::Z, 400)?;
        assert!(path.exists());

        let layout = Layout::new(&scene, Vec3::Y, Vec3::Z, 400);
        let (info, buf) = decode(&path)?;
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        assert_eq!((info.width, info.height), (800, layout.height()));
        // The figure is 1.72 tall and at most 0.85 wide: the height follows
        // the content.
        assert!(layout.height() > 700, "height {}", layout.height());

        for view in [View::Front, View::Side] {
            // Inside the head disc but clear of the nose marker and the rim.
            let [x, y] = layout.to_pixel(view, HEAD).expect("finite");
            assert_eq!(rgb_at(&info, &buf, [x - 4.0, y]), palette(5), "{view:?}");
            let hand = layout.to_pixel(view, LEFT_HAND).expect("finite");
            assert_ne!(rgb_at(&info, &buf, hand), WHITE, "{view:?}");
        }
        // Top-left corner holds the title, the rest of the margin is white.
        let (w, h) = text_size(&scene.title, 1);
        let inked = (3..3 + h as usize)
            .flat_map(|y| (4..4 + w as usize).map(move |x| (x, y)))
            .filter(|&(x, y)| rgb_at(&info, &buf, [x as f32, y as f32]) != WHITE)
            .count();
        assert!(inked > 500, "title pixels {inked}");

        if let Some(example) = std::env::var_os("SLICERIG_DRAW_EXAMPLE") {
            render_views(Path::new(&example), &scene, Vec3::Y, Vec3::Z, 400)?;
        }
        std::fs::remove_dir_all(&dir)
    }

    #[test]
    fn orientation_front_right_is_persons_right_side_right_is_front() {
        let scene = stick_figure();
        // Up and front need not be unit or orthogonal.
        let layout = Layout::new(&scene, Vec3::Y * 3.0, Vec3::new(0.0, 0.4, 2.0), 300);
        let px = |v, p| layout.to_pixel(v, p).expect("finite");
        let (right, up, front) = layout.axes();
        assert!(right.abs_diff_eq(Vec3::X, 1e-6), "{right}");
        assert!(up.abs_diff_eq(Vec3::Y, 1e-6) && front.abs_diff_eq(Vec3::Z, 1e-6));
        // Front panel, seen from the front: the left hand (+X) is on screen-right.
        assert!(px(View::Front, LEFT_HAND)[0] > px(View::Front, RIGHT_HAND)[0]);
        // Side panel: the nose (+Z) is right of the head centre.
        assert!(px(View::Side, NOSE)[0] > px(View::Side, HEAD)[0]);
        // Up is up in both.
        for v in [View::Front, View::Side] {
            assert!(px(v, HEAD)[1] < px(v, LEFT_HAND)[1]);
        }
        // One scale: the head-to-hand height is the same in both panels.
        let dy = |v| px(v, LEFT_HAND)[1] - px(v, HEAD)[1];
        assert!((dy(View::Front) - dy(View::Side)).abs() < 1e-3);
        // Side panel lies right of the front panel.
        assert!(px(View::Side, HEAD)[0] >= 300.0 && px(View::Front, HEAD)[0] < 300.0);
    }

    #[test]
    fn non_finite_and_huge_inputs_do_not_panic() -> io::Result<()> {
        let (nan, inf, big) = (f32::NAN, f32::INFINITY, f32::MAX);
        let mut s = stick_figure();
        s.points.push((Vec3::splat(nan), [0, 0, 0]));
        s.points.push((Vec3::new(inf, 0.0, -inf), [0, 0, 0]));
        s.lines.push((Vec3::splat(nan), Vec3::ZERO, [0, 0, 0]));
        s.lines
            .push((Vec3::splat(-inf), Vec3::splat(inf), [0, 0, 0]));
        s.markers.push((Vec3::ZERO, [0, 0, 0], nan));
        s.markers.push((Vec3::ZERO, [0, 0, 0], -3.0));
        s.markers.push((Vec3::ZERO, [0, 0, 0], inf));
        s.markers.push((Vec3::ZERO, [0, 0, 0], 1.0e30));
        s.labels.push((Vec3::splat(nan), "nan".into(), [0, 0, 0]));
        s.labels
            .push((Vec3::ZERO, "\u{e9}\u{1F600}\n\n".into(), [0, 0, 0]));
        let dir = temp_dir("nan")?;
        let bad_axes = [
            (Vec3::splat(nan), Vec3::Z),
            (Vec3::ZERO, Vec3::ZERO),
            (Vec3::Y, Vec3::Y),
            (Vec3::splat(inf), Vec3::splat(-inf)),
        ];
        for (i, (up, front)) in bad_axes.into_iter().enumerate() {
            render_views(&dir.join(format!("axes{i}.png")), &s, up, front, 64)?;
        }
        // Finite but enormous coordinates dominate the fit without
        // overflowing it.
        s.lines
            .push((Vec3::splat(-big), Vec3::splat(big), [0, 0, 0]));
        render_views(&dir.join("huge.png"), &s, Vec3::Y, Vec3::Z, 0)?;
        // Empty and single-point scenes.
        render_views(
            &dir.join("empty.png"),
            &Scene::default(),
            Vec3::Y,
            Vec3::Z,
            1,
        )?;
        let one = Scene {
            markers: vec![(Vec3::ONE, [200, 0, 0], 4.0)],
            ..Scene::default()
        };
        render_views(&dir.join("one.png"), &one, Vec3::Y, Vec3::Z, 100)?;

        let mut c = Canvas::new(40, 30, WHITE);
        for v in [nan, inf, -inf, big, -big, 1.0e20, -1.0e20, -0.5, 39.999] {
            c.dot(v, 5.0, [0, 0, 0], 0.5);
            c.dot(5.0, v, [0, 0, 0], nan);
            c.line(v, 0.0, 20.0, v, [0, 0, 0], 2.0);
            c.line(-big, v, big, 15.0, [0, 0, 0], v);
            c.disc(v, 10.0, 5.0, [0, 0, 0]);
            c.disc(10.0, 10.0, v, [0, 0, 0]);
            c.text(v, 0.0, "x", [0, 0, 0], 1);
            c.text(0.0, 0.0, "xy", [0, 0, 0], u32::MAX);
        }
        c.set_clip(i64::MIN, i64::MAX, i64::MAX, i64::MIN);
        c.fill_rect(i64::MIN, i64::MIN, i64::MAX, i64::MAX, [0, 0, 0], 1.0);
        c.rect_outline(i64::MAX, i64::MAX, i64::MAX, i64::MAX, [0, 0, 0]);
        c.reset_clip();
        c.rect_outline(i64::MIN, i64::MIN, i64::MAX, i64::MAX, [0, 0, 0]);
        assert_eq!(Canvas::new(0, u32::MAX, WHITE).width(), 1);
        std::fs::remove_dir_all(&dir)
    }

    #[test]
    fn canvas_primitives_draw_and_clip() -> io::Result<()> {
        let mut c = Canvas::new(50, 40, WHITE);
        c.disc(10.0, 10.0, 4.0, [200, 0, 0]);
        assert_eq!(c.pixel(10, 10), Some([200, 0, 0]));
        assert_eq!(c.pixel(16, 10), Some(WHITE));
        // A horizontal 2-px line is two rows thick.
        c.line(20.0, 30.5, 45.0, 30.5, [0, 0, 255], 2.0);
        let column: Vec<_> = (25..36)
            .filter(|&y| c.pixel(30, y) != Some(WHITE))
            .collect();
        assert_eq!(column.len(), 2, "{column:?}");
        // A diagonal stays about as thick measured across it.
        c.line(0.0, 39.0, 39.0, 0.0, [0, 120, 0], 2.0);
        let row: Vec<_> = (0..50)
            .filter(|&x| c.pixel(x, 20) == Some([0, 120, 0]))
            .collect();
        assert!((2..=4).contains(&row.len()), "{row:?}");
        // Dots blend.
        let mut d = Canvas::new(4, 4, WHITE);
        d.dot(1.5, 1.5, [0, 0, 0], 0.5);
        assert_eq!(d.pixel(1, 1), Some([128, 128, 128]));
        d.dot(1.5, 1.5, [0, 0, 0], 0.5);
        assert_eq!(d.pixel(1, 1), Some([64, 64, 64]));
        // Clipping keeps drawing inside the rectangle.
        let mut e = Canvas::new(20, 20, WHITE);
        e.set_clip(5, 5, 10, 10);
        e.fill_rect(-100, -100, 1000, 1000, [0, 0, 0], 1.0);
        e.line(-1e6, 2.0, 1e6, 2.0, [0, 0, 0], 4.0);
        assert_eq!(e.pixel(4, 4), Some(WHITE));
        assert_eq!(e.pixel(5, 5), Some([0, 0, 0]));
        assert_eq!(e.pixel(15, 15), Some(WHITE));
        assert_eq!(e.pixel(14, 14), Some([0, 0, 0]));
        assert_eq!(e.pixel(20, 0), None);
        // Saving into a missing directory is an error, not a panic.
        let missing = std::env::temp_dir().join("slicerig-draw-no-such-dir/x/y.png");
        assert!(e.save_png(&missing).is_err());
        Ok(())
    }

    #[test]
    fn font_covers_the_promised_characters() {
        let set = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz ._-:";
        let mut seen = std::collections::HashSet::new();
        for ch in set.chars().chain("?()/+=<>,".chars()) {
            let art = glyph_art(ch).unwrap_or_else(|| panic!("no glyph for {ch:?}"));
            let groups: Vec<&str> = art.split(' ').collect();
            assert_eq!(groups.len(), 7, "{ch:?}");
            assert!(
                groups
                    .iter()
                    .all(|g| g.len() == 5 && g.bytes().all(|b| b == b'#' || b == b'.')),
                "{ch:?} art {art:?}"
            );
            let rows = glyph(ch).unwrap_or_else(|| panic!("no glyph for {ch:?}"));
            assert!(rows.iter().all(|r| r >> 5 == 0), "{ch:?} wider than 5");
            assert_eq!(rows == [0; 7], ch == ' ', "{ch:?}");
            // No two characters share a bitmap.
            assert!(seen.insert(rows), "{ch:?} duplicates another glyph");
        }
        assert_eq!(glyph('\u{e9}'), None);
        assert_eq!(text_size("", 1), (0, 0));
        assert_eq!(text_size("ab", 1), (11, 9));
        assert_eq!(text_size("ab\nxyz", 2), (34, 38));

        let mut c = Canvas::new(30, 12, WHITE);
        c.text(1.0, 1.0, "Ag", [0, 0, 0], 1);
        // 'A' apex row, 'g' descender drawn below the baseline (row 7..8).
        assert_eq!(c.pixel(2, 1), Some([0, 0, 0]));
        assert_eq!(c.pixel(1, 1), Some(WHITE));
        assert_eq!(c.pixel(8, 9), Some([0, 0, 0]));
    }

    #[test]
    fn palette_is_distinct_and_dark_enough() {
        let colours: Vec<Rgb> = (0..64).map(palette).collect();
        let dist = |a: &Rgb, b: &Rgb| -> i32 {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| (i32::from(x) - i32::from(y)).abs())
                .sum()
        };
        for (i, a) in colours.iter().enumerate() {
            let luma =
                0.2126 * f32::from(a[0]) + 0.7152 * f32::from(a[1]) + 0.0722 * f32::from(a[2]);
            assert!(luma <= 0.5 * 255.0 + 1.0, "palette({i}) = {a:?} too light");
            for (j, b) in colours.iter().enumerate().skip(i + 1) {
                // The hand-picked ones are all far apart; later ones at
                // least differ from their near neighbours.
                if j < 16 || j - i < 4 {
                    assert!(dist(a, b) >= 80, "palette({i}) {a:?} ~ palette({j}) {b:?}");
                }
            }
        }
        let _ = palette(usize::MAX);
    }
}
