//! [`render_views`]: a [`Scene`] projected into two panels.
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

use super::font::text_size;
use super::labels::{place_labels, Placement, Rect};
use super::raster::{to_px, Canvas, Rgb, WHITE};
use super::scene::{positions, Scene, LINE_WIDTH, POINT_ALPHA};
use glam::{DVec3, Vec3};
use std::io;
use std::path::Path;

const FRAME: Rgb = [200, 200, 200];
const INK: Rgb = [25, 25, 25];
const PANEL_NAME: Rgb = [110, 110, 110];
const HINT: Rgb = [165, 165, 165];
/// Range accepted for the width of one panel.
const MIN_PANEL: u32 = 32;
const MAX_PANEL: u32 = 4_096;
/// A panel is never taller than this many times its width.
const MAX_ASPECT: f64 = 3.0;
/// Margin around the content, as a fraction of the panel width.
const MARGIN: f64 = 0.05;

/// The size of every debug picture, width and height in pixels: the same for every
/// stage and every scan, so pictures can be laid side by side or flipped through.
pub const PICTURE_SIZE: (u32, u32) = (1200, 1000);

/// Renders `scene` into a PNG at `path` with a front and a side panel (see
/// the module documentation for the orientation).
///
/// The picture is `size` (width, height) pixels, each panel half its width (kept
/// within 32..=4096) and the height left under the title band; the content is
/// scaled to fit both panels at one scale and centred in them.
pub fn render_views(
    path: &Path,
    scene: &Scene,
    up: Vec3,
    front: Vec3,
    size: (u32, u32),
) -> io::Result<()> {
    render_canvas(scene, up, front, size).save_png(path)
}

/// Does the work of [`render_views`] without writing a file.
pub fn render_canvas(scene: &Scene, up: Vec3, front: Vec3, size: (u32, u32)) -> Canvas {
    let layout = Layout::new(scene, up, front, size);
    let mut canvas = Canvas::new(layout.width(), layout.height(), WHITE);
    let ts = layout.text_scale;
    for view in [View::Front, View::Side] {
        draw_panel(&mut canvas, &layout, scene, view);
    }
    canvas.text(4.0, 3.0, &scene.title, INK, ts);
    draw_legend(&mut canvas, &scene.legend, ts);
    canvas
}

/// One panel: the scene's cells, points, lines, markers and labels, then its frame, its
/// name and the corner hints.
fn draw_panel(canvas: &mut Canvas, layout: &Layout, scene: &Scene, view: View) {
    let ts = layout.text_scale;
    let tsf = ts as f32;
    let (pw, ph) = (i64::from(layout.panel_w), i64::from(layout.panel_h));
    let (ox, oy) = layout.panel_origin(view);
    let (ox, oy) = (i64::from(ox), i64::from(oy));
    canvas.set_clip(ox + 1, oy + 1, pw - 2, ph - 2);

    // A cell at least a pixel wide, and never absurdly large.
    let cell_px = (f64::from(scene.cell_size) * layout.scale).clamp(1.0, 64.0) as f32;
    if scene.cell_size.is_finite() && scene.cell_size > 0.0 {
        let side = cell_px.ceil() as i64;
        for &(p, colour) in &scene.cells {
            if let Some([x, y]) = layout.to_pixel(view, p) {
                let (Some(l), Some(t)) = (to_px(x - 0.5 * cell_px), to_px(y - 0.5 * cell_px))
                else {
                    continue;
                };
                canvas.fill_rect(l, t, side, side, colour, 1.0);
            }
        }
    }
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

    let pad = (4 * ts) as f32;
    let (oxf, oyf, pwf, phf) = (ox as f32, oy as f32, pw as f32, ph as f32);
    let name_at = [oxf + pad, oyf + pad];
    let (hint_left, hint_right) = view.hints();
    let hint_y = oyf + phf - pad - 7.0 * tsf;
    let right_w = text_size(hint_right, ts).0 as f32;
    let texts = [
        (name_at, view.name()),
        ([oxf + pad, hint_y], hint_left),
        ([oxf + pwf - pad - right_w, hint_y], hint_right),
    ];
    // The panel's own words are obstacles too, so no label hides them.
    let mut keep_clear: Vec<Rect> = texts
        .iter()
        .map(|&([x, y], t)| {
            let (w, h) = text_size(t, ts);
            Rect {
                x: x - 1.0,
                y: y - 1.0,
                w: w as f32 + 2.0,
                h: h as f32 + 2.0,
            }
        })
        .collect();
    let bounds = Rect {
        x: (ox + 2) as f32,
        y: (oy + 2) as f32,
        w: (pw - 4) as f32,
        h: (ph - 4) as f32,
    };
    draw_labels(canvas, layout, scene, view, bounds, &mut keep_clear);

    canvas.reset_clip();
    canvas.rect_outline(ox, oy, pw, ph, FRAME);
    for ([x, y], t) in texts {
        let colour = if t == view.name() { PANEL_NAME } else { HINT };
        canvas.text(x, y, t, colour, ts);
    }
}

/// The scene's labels in one panel, kept apart by [`place_labels`] and off the markers
/// and `obstacles`; a label that had to move is tied to its point by a thin line.
fn draw_labels(
    canvas: &mut Canvas,
    layout: &Layout,
    scene: &Scene,
    view: View,
    bounds: Rect,
    obstacles: &mut Vec<Rect>,
) {
    let ts = layout.text_scale;
    // Labels keep clear of the largest marker so they do not cover it.
    let marker_r = scene
        .markers
        .iter()
        .map(|m| m.2)
        .filter(|r| r.is_finite())
        .fold(0.0_f32, f32::max)
        .min(20.0);
    let gap = marker_r + 3.0 * ts as f32;
    for &(p, _, radius) in &scene.markers {
        if let Some(at) = layout.to_pixel(view, p) {
            if radius.is_finite() && radius > 0.0 {
                obstacles.push(Rect::around(at, radius.min(20.0)));
            }
        }
    }
    let anchored: Vec<([f32; 2], &String, Rgb)> = scene
        .labels
        .iter()
        .filter_map(|(p, text, colour)| Some((layout.to_pixel(view, *p)?, text, *colour)))
        .collect();
    // Each box holds the text and a one-pixel margin of backing.
    let wanted: Vec<([f32; 2], [f32; 2])> = anchored
        .iter()
        .map(|(at, text, _)| {
            let (w, h) = text_size(text, ts);
            (*at, [w as f32 + 2.0, h as f32 + 2.0])
        })
        .collect();
    let placed = place_labels(&wanted, gap, bounds, obstacles);
    // Leaders first, so the labels' backing lies over where they cross.
    for ((at, _, colour), spot) in anchored.iter().zip(&placed) {
        if let Some(Placement { rect, moved: true }) = spot {
            let [x, y] = rect.nearest(*at);
            canvas.line(at[0], at[1], x, y, *colour, 1.0);
        }
    }
    for ((_, text, colour), spot) in anchored.iter().zip(&placed) {
        let Some(Placement { rect, .. }) = spot else {
            continue;
        };
        let (Some(l), Some(t)) = (to_px(rect.x), to_px(rect.y)) else {
            continue;
        };
        canvas.fill_rect(l, t, rect.w as i64, rect.h as i64, WHITE, 0.7);
        canvas.text(rect.x + 1.0, rect.y + 1.0, text, *colour, ts);
    }
}

/// What the colours mean: a swatch and a word per key, right-aligned in the title band.
pub(super) fn draw_legend(canvas: &mut Canvas, keys: &[(String, Rgb)], ts: u32) {
    let k = ts as f32;
    let swatch = 7.0 * k;
    let widths: Vec<f32> = keys
        .iter()
        .map(|(t, _)| swatch + 3.0 * k + text_size(t, ts).0 as f32)
        .collect();
    let total: f32 = widths.iter().sum::<f32>() + 10.0 * k * keys.len() as f32;
    let mut x = canvas.width() as f32 - total;
    for ((text, colour), w) in keys.iter().zip(&widths) {
        canvas.fill_rect(
            x as i64,
            (3.0 * k) as i64,
            swatch as i64,
            swatch as i64,
            *colour,
            1.0,
        );
        canvas.text(x + swatch + 3.0 * k, 3.0 * k, text, INK, ts);
        x += w + 10.0 * k;
    }
}

/// One of the two panels of [`render_views`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Screen-right is the person's left, screen-up is `up`.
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
    /// panels side by side in a picture of `size` (width, height): each panel half
    /// the width (32..=4096) and as tall as the picture less the title band (at
    /// least 32, at most three times the panel's width).
    ///
    /// A zero or non-finite `up` falls back to +Y; a `front` that is zero,
    /// non-finite or parallel to `up` falls back to some direction
    /// perpendicular to `up`.
    pub fn new(scene: &Scene, up: Vec3, front: Vec3, size: (u32, u32)) -> Self {
        let (right, up, front) = view_basis(up, front);
        let panel_w = (size.0 / 2).clamp(MIN_PANEL, MAX_PANEL);
        let text_scale = (panel_w / 400).clamp(1, 4);
        let header_h = 12 * text_scale + 2;
        let max_h = (f64::from(panel_w) * MAX_ASPECT) as u32;
        let panel_h = size.1.saturating_sub(header_h).clamp(MIN_PANEL, max_h);
        let (width, height) = (f64::from(panel_w), f64::from(panel_h));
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

        let wide = fx.extent().max(sx.extent());
        let tall = sy.extent();
        let mut scale = f64::INFINITY;
        if wide > 0.0 {
            scale = scale.min((width - 2.0 * margin).max(1.0) / wide);
        }
        if tall > 0.0 {
            scale = scale.min((height - 2.0 * margin).max(1.0) / tall);
        }
        if !(scale.is_finite() && scale > 0.0) {
            scale = 1.0;
        }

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
            header_h,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::debug::palette::palette;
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
        render_views(&path, &scene, Vec3::Y, Vec3::Z, (800, 900))?;
        assert!(path.exists());

        let layout = Layout::new(&scene, Vec3::Y, Vec3::Z, (800, 900));
        let (info, buf) = decode(&path)?;
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        assert_eq!((info.width, info.height), (800, 900));
        assert_eq!((layout.width(), layout.height()), (800, 900));
        // The figure is 1.72 tall and 0.85 wide: scaled to fit the 400-wide
        // panels (less their margins), it spans most of their height.
        let foot = Vec3::new(0.12, 0.0, 0.0);
        let span = |v| {
            layout.to_pixel(v, foot).expect("finite")[1]
                - layout.to_pixel(v, HEAD).expect("finite")[1]
        };
        assert!(
            span(View::Front) > 700.0,
            "figure {} px tall",
            span(View::Front)
        );
        assert!(
            (layout.scale() * 0.85 - 360.0).abs() < 1.0,
            "scale {}",
            layout.scale()
        );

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
            render_views(Path::new(&example), &scene, Vec3::Y, Vec3::Z, (800, 900))?;
        }
        std::fs::remove_dir_all(&dir)
    }

    #[test]
    fn orientation_front_right_is_persons_right_side_right_is_front() {
        let scene = stick_figure();
        // Up and front need not be unit or orthogonal.
        let layout = Layout::new(&scene, Vec3::Y * 3.0, Vec3::new(0.0, 0.4, 2.0), (600, 500));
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
        s.cells.push((Vec3::splat(nan), [0, 0, 0]));
        s.cells.push((Vec3::new(0.0, inf, 0.0), [0, 0, 0]));
        s.legend.push(("\u{e9}".repeat(500), [0, 0, 0]));
        s.labels
            .push((Vec3::ZERO, "\u{e9}\u{1F600}\n\n".into(), [0, 0, 0]));
        let dir = temp_dir("nan")?;
        let bad_axes = [
            (Vec3::splat(nan), Vec3::Z),
            (Vec3::ZERO, Vec3::ZERO),
            (Vec3::Y, Vec3::Y),
            (Vec3::splat(inf), Vec3::splat(-inf)),
        ];
        for (i, size) in [nan, inf, -1.0, 0.0, 1.0e30].into_iter().enumerate() {
            s.cell_size = size;
            render_views(
                &dir.join(format!("cell{i}.png")),
                &s,
                Vec3::Y,
                Vec3::Z,
                (90, 90),
            )?;
        }
        s.cell_size = 0.05;
        for (i, (up, front)) in bad_axes.into_iter().enumerate() {
            render_views(&dir.join(format!("axes{i}.png")), &s, up, front, (128, 90))?;
        }
        // Finite but enormous coordinates dominate the fit without
        // overflowing it.
        s.lines
            .push((Vec3::splat(-big), Vec3::splat(big), [0, 0, 0]));
        render_views(&dir.join("huge.png"), &s, Vec3::Y, Vec3::Z, (0, 0))?;
        // Empty and single-point scenes.
        render_views(
            &dir.join("empty.png"),
            &Scene::default(),
            Vec3::Y,
            Vec3::Z,
            (1, u32::MAX),
        )?;
        let one = Scene {
            markers: vec![(Vec3::ONE, [200, 0, 0], 4.0)],
            ..Scene::default()
        };
        render_views(&dir.join("one.png"), &one, Vec3::Y, Vec3::Z, (200, 150))?;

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
    fn later_cells_cover_earlier_ones_and_the_legend_is_drawn() {
        let at = Vec3::new(0.0, 1.0, 0.0);
        let scene = Scene {
            cells: vec![(at, [200, 0, 0]), (at, [0, 0, 200])],
            cell_size: 0.1,
            // Something to fit the view to around the cells.
            points: vec![
                (Vec3::ZERO, [0, 0, 0]),
                (Vec3::new(1.0, 2.0, 1.0), [0, 0, 0]),
            ],
            legend: vec![
                ("left".into(), [20, 90, 215]),
                ("right".into(), [215, 45, 25]),
            ],
            ..Scene::default()
        };
        let c = render_canvas(&scene, Vec3::Y, Vec3::Z, (600, 500));
        let layout = Layout::new(&scene, Vec3::Y, Vec3::Z, (600, 500));
        let cell_px = (0.1 * layout.scale()) as u32;
        assert!(cell_px >= 10, "{cell_px}");
        for v in [View::Front, View::Side] {
            let [x, y] = layout.to_pixel(v, at).expect("finite");
            // The whole square is the later cell's colour, opaque.
            for (dx, dy) in [(0, 0), (-3, -3), (3, 3), (-3, 3)] {
                let px = c.pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32);
                assert_eq!(px, Some([0, 0, 200]), "{v:?} {dx} {dy}");
            }
        }
        // The swatches sit at the top right, in the title band.
        let swatch = |rgb: Rgb| (400..600).any(|x| (0..14).any(|y| c.pixel(x, y) == Some(rgb)));
        assert!(swatch([20, 90, 215]) && swatch([215, 45, 25]));
    }
}
