//! The body of a PLY file, record by record: one walker over the elements, reading from
//! binary bytes or ascii tokens through the `Records` trait, each source with its own errors.
//!
//! In: the header's elements, the plan and the body. Out: the geometry, or a message.

use glam::Vec3;

use super::{bytes, face_index, Element, Kind, Plan, Property, Res, Scalar};
use crate::geometry::{srgb_to_linear, Geometry};
use crate::io::{ordinal, push_fan, quote};

// ----- binary -----

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }

    fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }
}

fn claims_more(el: &Element, held: usize) -> String {
    format!(
        "header claims {} {} but the file holds only {held}",
        el.count,
        el.plural()
    )
}

fn truncated(el: &Element, record: usize) -> String {
    format!(
        "truncated binary data: the file ends inside the {} {} of {}",
        ordinal(record + 1),
        el.name,
        el.count
    )
}

/// Where the values of a PLY body come from, record by record — binary bytes or
/// ascii tokens — so that one walker reads both, with each source's own errors.
trait Records {
    /// How many records of `el` the data can hold at most (to reserve memory).
    fn capacity(&self, el: &Element) -> usize;
    /// The whole element at once when its records are fixed-size vertex records
    /// (binary only): the positions, or `None` to walk it.
    fn fixed_vertices(&mut self, _el: &Element, _xyz: [usize; 3]) -> Option<Res<Vec<Vec3>>> {
        None
    }
    /// Skips a fixed-size element that holds nothing needed (binary only).
    fn skip_fixed(&mut self, _el: &Element) -> Option<Res<()>> {
        None
    }
    /// Before record `r`: an error when the data ends before it.
    fn begin(&mut self, el: &Element, r: usize) -> Res<()>;
    fn scalar(&mut self, s: Scalar, el: &Element, r: usize, p: &Property) -> Res<f64>;
    fn skip_scalar(&mut self, s: Scalar, el: &Element, r: usize) -> Res<()>;
    /// Before reading a list of `n` items: an error when the data cannot hold them
    /// (binary: a truncation is told before any bad index inside the list).
    fn check_list(&self, _item: Scalar, _n: usize, _el: &Element, _r: usize) -> Res<()> {
        Ok(())
    }
    fn list_len(&mut self, count: Scalar, el: &Element, r: usize, p: &Property) -> Res<i64>;
    fn list_item(&mut self, item: Scalar, el: &Element, r: usize, p: &Property) -> Res<i64>;
    /// Skips `n` items of a list that is not needed.
    fn skip_items(&mut self, item: Scalar, n: usize, el: &Element, r: usize) -> Res<()>;
}

/// What a body holds: the geometry, and the vertex colours when the header has them.
pub(super) type Body = (Geometry, Option<Vec<[f32; 4]>>);

/// Reads every element of a PLY body: the vertices' x, y, z (and colour) and the faces.
fn walk(elements: &[Element], plan: &Plan, src: &mut impl Records) -> Res<Body> {
    let mut positions: Vec<Vec3> = Vec::new();
    let mut colors: Vec<[f32; 4]> = Vec::new();
    let want_color = !plan.color.is_empty();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let nverts = elements[plan.vertex].count;
    let mut poly: Vec<u32> = Vec::new();
    for (ei, el) in elements.iter().enumerate() {
        let is_vertex = ei == plan.vertex;
        let face_prop = plan.face.filter(|&(fe, _)| fe == ei).map(|(_, p)| p);
        if el.props.is_empty() {
            // A record without properties holds no data: nothing to read, and a
            // huge count must not become a huge empty loop.
            continue;
        }
        // The fixed-layout fast path reads positions only.
        if face_prop.is_none() && !(is_vertex && want_color) {
            let whole = if is_vertex {
                src.fixed_vertices(el, plan.xyz)
                    .map(|r| r.map(|v| positions = v))
            } else {
                src.skip_fixed(el)
            };
            if let Some(done) = whole {
                done?;
                continue;
            }
        }
        if is_vertex {
            positions.reserve(src.capacity(el));
        } else if face_prop.is_some() {
            triangles.reserve(src.capacity(el));
        }
        for r in 0..el.count {
            src.begin(el, r)?;
            let mut xyz = [0f64; 3];
            let mut rgba = [1f64; 4];
            for (pi, p) in el.props.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(s) => {
                        // Only x, y, z and the colour are read; other values are passed over.
                        let colour = plan.color.iter().position(|&(c, _)| c == pi && is_vertex);
                        match plan.xyz.iter().position(|&x| x == pi && is_vertex) {
                            Some(axis) => xyz[axis] = src.scalar(s, el, r, p)?,
                            None => match colour {
                                Some(k) => rgba[k] = src.scalar(s, el, r, p)? / plan.color[k].1,
                                None => src.skip_scalar(s, el, r)?,
                            },
                        }
                    }
                    Kind::List { count, item } => {
                        let n = src.list_len(count, el, r, p)?;
                        if n < 0 {
                            return Err(format!("{} {r} has a negative list length {n}", el.name));
                        }
                        let n = usize::try_from(n).unwrap_or(usize::MAX);
                        if face_prop == Some(pi) {
                            src.check_list(item, n, el, r)?;
                            poly.clear();
                            for _ in 0..n {
                                let raw = src.list_item(item, el, r, p)?;
                                poly.push(face_index(raw, r, nverts)?);
                            }
                            push_fan(&poly, &mut triangles);
                        } else {
                            src.skip_items(item, n, el, r)?;
                        }
                    }
                }
            }
            if is_vertex {
                positions.push(Vec3::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32));
                if want_color {
                    colors.push(vertex_colour(rgba));
                }
            }
        }
    }
    let geometry = Geometry {
        positions,
        triangles,
    };
    Ok((geometry, want_color.then_some(colors)))
}

/// A colour read as 0–1 sRGB (how scanners store it) to linear RGBA; alpha stays as is.
fn vertex_colour(rgba: [f64; 4]) -> [f32; 4] {
    let [r, g, b, a] = rgba.map(|c| c as f32);
    [
        srgb_to_linear(r),
        srgb_to_linear(g),
        srgb_to_linear(b),
        a.clamp(0.0, 1.0),
    ]
}

/// Binary records: values read by size from a cursor over the body's bytes.
struct BinaryRecords<'a> {
    cur: Cursor<'a>,
    big: bool,
}

impl BinaryRecords<'_> {
    /// A fixed-size element, checked whole: its bytes.
    fn fixed<'s>(&'s mut self, el: &Element) -> Option<Res<(&'s [u8], usize)>> {
        let stride = el.fixed_size()?;
        let need = el.count.checked_mul(stride);
        let have = self.cur.remaining();
        if need.is_none_or(|need| need > have) {
            let full = have.checked_div(stride).unwrap_or(0);
            return Some(Err(if have.is_multiple_of(stride.max(1)) {
                claims_more(el, full)
            } else {
                truncated(el, full)
            }));
        }
        Some(Ok((
            self.cur.take(el.count * stride).unwrap_or_default(),
            stride,
        )))
    }
}

impl Records for BinaryRecords<'_> {
    fn capacity(&self, el: &Element) -> usize {
        el.count.min(self.cur.remaining() / el.min_size().max(1))
    }
    fn fixed_vertices(&mut self, el: &Element, xyz: [usize; 3]) -> Option<Res<Vec<Vec3>>> {
        let big = self.big;
        Some(
            self.fixed(el)?
                .map(|(data, stride)| read_fixed_vertices(el, xyz, data, stride, big)),
        )
    }
    fn skip_fixed(&mut self, el: &Element) -> Option<Res<()>> {
        Some(self.fixed(el)?.map(|_| ()))
    }
    fn begin(&mut self, el: &Element, r: usize) -> Res<()> {
        if self.cur.remaining() == 0 {
            return Err(claims_more(el, r));
        }
        Ok(())
    }
    fn scalar(&mut self, s: Scalar, el: &Element, r: usize, _: &Property) -> Res<f64> {
        let b = self.cur.take(s.size()).ok_or_else(|| truncated(el, r))?;
        Ok(s.read_f64(b, 0, self.big))
    }
    fn skip_scalar(&mut self, s: Scalar, el: &Element, r: usize) -> Res<()> {
        self.cur.take(s.size()).ok_or_else(|| truncated(el, r))?;
        Ok(())
    }
    fn check_list(&self, item: Scalar, n: usize, el: &Element, r: usize) -> Res<()> {
        match n.checked_mul(item.size()) {
            Some(len) if len <= self.cur.remaining() => Ok(()),
            _ => Err(truncated(el, r)),
        }
    }
    fn list_len(&mut self, count: Scalar, el: &Element, r: usize, _: &Property) -> Res<i64> {
        let b = self
            .cur
            .take(count.size())
            .ok_or_else(|| truncated(el, r))?;
        Ok(count.read_int(b, 0, self.big).unwrap_or(0))
    }
    fn list_item(&mut self, item: Scalar, el: &Element, r: usize, _: &Property) -> Res<i64> {
        let b = self.cur.take(item.size()).ok_or_else(|| truncated(el, r))?;
        Ok(item.read_int(b, 0, self.big).unwrap_or(-1))
    }
    fn skip_items(&mut self, item: Scalar, n: usize, el: &Element, r: usize) -> Res<()> {
        let len = n.checked_mul(item.size()).ok_or_else(|| truncated(el, r))?;
        self.cur.take(len).ok_or_else(|| truncated(el, r))?;
        Ok(())
    }
}

pub(super) fn read_binary(elements: &[Element], plan: &Plan, body: &[u8], big: bool) -> Res<Body> {
    let mut src = BinaryRecords {
        cur: Cursor { data: body, pos: 0 },
        big,
    };
    walk(elements, plan, &mut src)
}

/// Vertices whose records are all scalars: x, y, z read by offset from the slice. The
/// common little-endian float layout gets its own loop.
fn read_fixed_vertices(
    el: &Element,
    xyz: [usize; 3],
    data: &[u8],
    stride: usize,
    big: bool,
) -> Vec<Vec3> {
    let mut offsets = [0usize; 3];
    let mut types = [Scalar::F32; 3];
    for (axis, &pi) in xyz.iter().enumerate() {
        offsets[axis] = el.props[..pi]
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { .. } => 0,
            })
            .sum();
        if let Kind::Scalar(s) = el.props[pi].kind {
            types[axis] = s;
        }
    }
    let mut out = Vec::with_capacity(el.count);
    if stride == 0 {
        return out;
    }
    let [ox, oy, oz] = offsets;
    if !big && types == [Scalar::F32; 3] {
        out.extend(data.chunks_exact(stride).map(|rec| {
            Vec3::new(
                f32::from_le_bytes(bytes::<4>(rec, ox)),
                f32::from_le_bytes(bytes::<4>(rec, oy)),
                f32::from_le_bytes(bytes::<4>(rec, oz)),
            )
        }));
    } else {
        let [tx, ty, tz] = types;
        out.extend(data.chunks_exact(stride).map(|rec| {
            Vec3::new(
                tx.read_f64(rec, ox, big) as f32,
                ty.read_f64(rec, oy, big) as f32,
                tz.read_f64(rec, oz, big) as f32,
            )
        }));
    }
    out
}

// ----- ascii -----

/// Ascii records: values parsed from whitespace-separated tokens.
struct AsciiRecords<'a> {
    tokens: std::iter::Peekable<std::str::SplitAsciiWhitespace<'a>>,
    len: usize,
}

impl<'a> AsciiRecords<'a> {
    fn next(&mut self, el: &Element, r: usize) -> Res<&'a str> {
        self.tokens.next().ok_or_else(|| {
            format!(
                "the file ends inside the {} {} of {}",
                ordinal(r + 1),
                el.name,
                el.count
            )
        })
    }
    fn integer(&mut self, el: &Element, r: usize, p: &Property) -> Res<i64> {
        let tok = self.next(el, r)?;
        match tok.parse::<i64>() {
            Ok(v) => Ok(v),
            Err(_) => match tok.parse::<f64>() {
                Ok(v) if v.fract() == 0.0 && v.abs() < 9.0e15 => Ok(v as i64),
                _ => Err(format!(
                    "malformed integer {} in the {} {}, property '{}'",
                    quote(tok),
                    ordinal(r + 1),
                    el.name,
                    p.name
                )),
            },
        }
    }
}

impl Records for AsciiRecords<'_> {
    fn capacity(&self, el: &Element) -> usize {
        el.count.min(self.len / 2)
    }
    fn begin(&mut self, el: &Element, r: usize) -> Res<()> {
        if self.tokens.peek().is_none() {
            return Err(claims_more(el, r));
        }
        Ok(())
    }
    fn scalar(&mut self, _: Scalar, el: &Element, r: usize, p: &Property) -> Res<f64> {
        let tok = self.next(el, r)?;
        tok.parse::<f64>().map_err(|_| {
            format!(
                "malformed number {} in the {} {}, property '{}'",
                quote(tok),
                ordinal(r + 1),
                el.name,
                p.name
            )
        })
    }
    fn skip_scalar(&mut self, _: Scalar, el: &Element, r: usize) -> Res<()> {
        self.next(el, r).map(|_| ())
    }
    fn list_len(&mut self, _: Scalar, el: &Element, r: usize, p: &Property) -> Res<i64> {
        self.integer(el, r, p)
    }
    fn list_item(&mut self, _: Scalar, el: &Element, r: usize, p: &Property) -> Res<i64> {
        self.integer(el, r, p)
    }
    fn skip_items(&mut self, _: Scalar, n: usize, el: &Element, r: usize) -> Res<()> {
        for _ in 0..n {
            self.next(el, r)?;
        }
        Ok(())
    }
}

pub(super) fn read_ascii(elements: &[Element], plan: &Plan, text: &str) -> Res<Body> {
    let mut src = AsciiRecords {
        tokens: text.split_ascii_whitespace().peekable(),
        len: text.len(),
    };
    walk(elements, plan, &mut src)
}
