//! The raster work: [`Canvas`], a plain RGB buffer whose drawing calls (dots,
//! lines, discs, rectangles, text) clip against the picture (or a clip
//! rectangle) and ignore non-finite coordinates, so any input can be drawn
//! without panicking.

use super::font::{descent, glyph, rows_of, CHAR_ADVANCE, LINE_ADVANCE, QUESTION};
use glam::DVec2;
use std::io::{self, Write};
use std::path::Path;

/// An 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// Background colour of every picture.
pub const WHITE: Rgb = [255, 255, 255];

/// Largest side of a [`Canvas`], in pixels.
const MAX_SIDE: u32 = 16_384;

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
pub(super) fn to_px(v: f32) -> Option<i64> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
