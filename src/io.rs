//! Reading scans from disk, checking them, and sampling points on mesh surfaces.
//!
//! Supported inputs: PLY (ascii and binary, either byte order), Wavefront OBJ, glTF 2.0
//! (`.glb` and `.gltf`), and plain point lists (`.xyz`, `.pts`, `.csv`, `.txt`, `.asc`).
//! The format comes from the extension (any case); when the extension is unknown, or the
//! content plainly belongs to another format, the content decides.
//!
//! Positions are kept in file order and count (OBJ and PLY vertices are never reordered,
//! deduplicated or dropped), because the rig is written back onto the input's vertices.

use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::geometry::Geometry;

/// The fewest points a scan may have to be worth rigging.
pub const MIN_POINTS: usize = 100;

/// Reads a scan: format by extension (case-insensitive) and, where the extension is unknown
/// or wrong, by sniffing the content ("ply\n" magic, "glTF" magic, "v " lines for OBJ,
/// numeric columns for xyz). The result has passed [`validate`].
pub fn load(path: &Path) -> Result<Geometry> {
    let bytes = read_file(path)?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        let msg = if bytes.is_empty() {
            "empty file"
        } else {
            "empty file (only whitespace)"
        };
        return Err(Error::bad_input(path, msg));
    }
    let geometry = match detect(path, &bytes) {
        Ok(Format::Ply) => ply::parse(&bytes),
        Ok(Format::Obj) => obj::parse(&String::from_utf8_lossy(&bytes)),
        Ok(Format::Gltf) => gltf_scan::parse(&bytes, path.parent()),
        Ok(Format::Xyz) => xyz::parse(&String::from_utf8_lossy(&bytes)),
        Err(msg) => Err(msg),
    }
    .map_err(|msg| Error::bad_input(path, one_line(&msg)))?;
    validate(path, &geometry)?;
    Ok(geometry)
}

/// Checks what every later stage relies on: finite coordinates, at least [`MIN_POINTS`]
/// points, and triangles that only use existing vertices. Vertex numbers in messages are
/// 0-based, in file order.
pub fn validate(path: &Path, g: &Geometry) -> Result<()> {
    for (i, p) in g.positions.iter().enumerate() {
        if p.is_nan() {
            return Err(Error::bad_input(
                path,
                format!("vertex {i} has a NaN coordinate"),
            ));
        }
        if !p.is_finite() {
            return Err(Error::bad_input(
                path,
                format!("vertex {i} has an infinite coordinate"),
            ));
        }
    }
    let n = g.positions.len();
    // A mesh is sampled over its faces for the skeleton: a low-poly body has few
    // vertices but a whole surface.
    let sampled = n >= 4 && !g.triangles.is_empty();
    if n < MIN_POINTS && !sampled {
        let what = if n == 0 {
            "no points".to_string()
        } else {
            format!("only {n} point{}", if n == 1 { "" } else { "s" })
        };
        return Err(Error::bad_input(
            path,
            format!("{what}; a human scan needs at least {MIN_POINTS}"),
        ));
    }
    for (t, tri) in g.triangles.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(Error::bad_input(
                path,
                format!("triangle {t} uses vertex {i}, past the {n} vertices"),
            ));
        }
    }
    Ok(())
}

/// Area-weighted, deterministic uniform sampling of `n` points on a mesh's triangles: the
/// same geometry, `n` and `seed` always give the same points. Degenerate triangles (zero or
/// non-finite area) and triangles with out-of-range indices contribute nothing. Returns an
/// empty `Vec` when no triangle has positive area (a point cloud, for instance); use the
/// positions directly then.
pub fn sample_surface(g: &Geometry, n: usize, seed: u64) -> Vec<Vec3> {
    let mut tris: Vec<[Vec3; 3]> = Vec::with_capacity(g.triangles.len());
    let mut cumulative: Vec<f64> = Vec::with_capacity(g.triangles.len());
    let mut total = 0.0f64;
    for t in &g.triangles {
        let corner = |k: usize| g.positions.get(t[k] as usize).copied();
        let (Some(a), Some(b), Some(c)) = (corner(0), corner(1), corner(2)) else {
            continue;
        };
        let (ad, bd, cd) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let area = 0.5 * (bd - ad).cross(cd - ad).length();
        if !(area.is_finite() && area > 0.0) {
            continue;
        }
        total += area;
        tris.push([a, b, c]);
        cumulative.push(total);
    }
    if tris.is_empty() || n == 0 {
        return Vec::new();
    }
    let last = tris.len() - 1;
    let mut rng = SplitMix64(seed);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let u = rng.next_f64() * total;
        let k = cumulative.partition_point(|&c| c <= u).min(last);
        let [a, b, c] = tris[k];
        // Square-root warp of two uniforms gives a uniform point in the triangle.
        let s = rng.next_f64().sqrt();
        let r = rng.next_f64();
        let p = a.as_dvec3() * (1.0 - s) + b.as_dvec3() * (s * (1.0 - r)) + c.as_dvec3() * (s * r);
        out.push(p.as_vec3());
    }
    out
}

/// SplitMix64: tiny, fast, and good enough for sampling; any seed (0 included) is fine.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

// ---------------------------------------------------------------------------------------
// Reading and format detection
// ---------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ply,
    Obj,
    Gltf,
    Xyz,
}

const KNOWN_EXTENSIONS: &str = "ply, obj, glb, gltf, xyz, pts, csv, txt, asc";

fn read_file(path: &Path) -> Result<Vec<u8>> {
    use std::io::ErrorKind;
    std::fs::read(path).map_err(|e| {
        let msg = match e.kind() {
            ErrorKind::NotFound => "file not found".to_string(),
            ErrorKind::PermissionDenied => "cannot read the file: permission denied".to_string(),
            ErrorKind::IsADirectory => "is a directory, not a scan file".to_string(),
            _ => format!("cannot read the file: {e}"),
        };
        Error::bad_input(path, msg)
    })
}

fn extension_format(path: &Path) -> Option<Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "ply" => Some(Format::Ply),
        "obj" => Some(Format::Obj),
        "glb" | "gltf" => Some(Format::Gltf),
        "xyz" | "pts" | "csv" | "txt" | "asc" => Some(Format::Xyz),
        _ => None,
    }
}

/// Formats that announce themselves in their first bytes.
fn magic_format(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Some(Format::Ply);
    }
    if bytes.starts_with(b"glTF") {
        return Some(Format::Gltf);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let first = text.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'{') && contains(text, b"\"asset\"") {
        return Some(Format::Gltf);
    }
    None
}

/// Text formats, recognised by their lines: OBJ by `v ` lines, point lists by numeric columns.
fn text_format(bytes: &[u8]) -> Option<Format> {
    const PREFIX: usize = 64 * 1024;
    let mut head = &bytes[..bytes.len().min(PREFIX)];
    if head.len() < bytes.len() {
        // Only whole lines.
        if let Some(nl) = head.iter().rposition(|&b| b == b'\n') {
            head = &head[..nl];
        }
    }
    let text = String::from_utf8_lossy(head);
    let is_obj_vertex = |l: &str| {
        let l = l.trim_start();
        l.starts_with("v ") || l.starts_with("v\t")
    };
    if text.lines().any(is_obj_vertex) {
        return Some(Format::Obj);
    }
    if xyz::looks_like_points(&text) {
        return Some(Format::Xyz);
    }
    None
}

fn detect(path: &Path, bytes: &[u8]) -> std::result::Result<Format, String> {
    if let Some(f) = magic_format(bytes) {
        return Ok(f);
    }
    let sniffed = text_format(bytes);
    match (extension_format(path), sniffed) {
        (_, Some(f)) => Ok(f),
        (Some(Format::Ply), None) => {
            Err("not a PLY file: it does not start with the 'ply' magic line".to_string())
        }
        (Some(Format::Gltf), None) => Err(
            "not a glTF file: neither the binary 'glTF' magic nor a JSON document with an \"asset\" field"
                .to_string(),
        ),
        (Some(f), None) => Ok(f),
        (None, None) => {
            let ext = match path.extension() {
                Some(e) => format!("the extension '.{}' is not one of", e.to_string_lossy()),
                None => "no file extension among".to_string(),
            };
            Err(format!(
                "unknown format: {ext} {KNOWN_EXTENSIONS}, and the content is neither PLY, glTF, \
                 OBJ nor a list of x y z numbers"
            ))
        }
    }
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

/// Messages are one line: newlines from embedded library errors become spaces.
fn one_line(msg: &str) -> String {
    msg.split(['\n', '\r'])
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A token from the user's file, quoted and shortened for a message.
fn quote(token: &str) -> String {
    const MAX: usize = 32;
    let mut s: String = token.chars().take(MAX).collect();
    if token.chars().nth(MAX).is_some() {
        s.push('…');
    }
    format!("'{}'", s.escape_debug())
}

/// Fan triangulation of a polygon, skipping polygons with fewer than three corners.
fn push_fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    if let Some((&first, rest)) = poly.split_first() {
        for pair in rest.windows(2) {
            out.push([first, pair[0], pair[1]]);
        }
    }
}

// ---------------------------------------------------------------------------------------
// PLY
// ---------------------------------------------------------------------------------------

mod ply {
    use super::{push_fan, quote};
    use crate::geometry::Geometry;
    use glam::Vec3;

    type Res<T> = std::result::Result<T, String>;

    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Scalar {
        I8,
        U8,
        I16,
        U16,
        I32,
        U32,
        F32,
        F64,
    }

    impl Scalar {
        fn from_name(name: &str) -> Option<Scalar> {
            Some(match name {
                "char" | "int8" => Scalar::I8,
                "uchar" | "uint8" => Scalar::U8,
                "short" | "int16" => Scalar::I16,
                "ushort" | "uint16" => Scalar::U16,
                "int" | "int32" => Scalar::I32,
                "uint" | "uint32" => Scalar::U32,
                "float" | "float32" => Scalar::F32,
                "double" | "float64" => Scalar::F64,
                _ => return None,
            })
        }

        fn size(self) -> usize {
            match self {
                Scalar::I8 | Scalar::U8 => 1,
                Scalar::I16 | Scalar::U16 => 2,
                Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
                Scalar::F64 => 8,
            }
        }

        fn is_integer(self) -> bool {
            !matches!(self, Scalar::F32 | Scalar::F64)
        }

        /// Reads the value at `at` (zero when out of range, which callers rule out).
        #[inline(always)]
        fn read_f64(self, b: &[u8], at: usize, big: bool) -> f64 {
            macro_rules! get {
                ($t:ty, $n:literal) => {{
                    let a = bytes::<$n>(b, at);
                    if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }
                }};
            }
            match self {
                Scalar::I8 => get!(i8, 1) as f64,
                Scalar::U8 => get!(u8, 1) as f64,
                Scalar::I16 => get!(i16, 2) as f64,
                Scalar::U16 => get!(u16, 2) as f64,
                Scalar::I32 => get!(i32, 4) as f64,
                Scalar::U32 => get!(u32, 4) as f64,
                Scalar::F32 => get!(f32, 4) as f64,
                Scalar::F64 => get!(f64, 8),
            }
        }

        /// Integer value at `at`; `None` for float types.
        fn read_int(self, b: &[u8], at: usize, big: bool) -> Option<i64> {
            self.is_integer().then(|| self.read_f64(b, at, big) as i64)
        }
    }

    #[inline(always)]
    fn bytes<const N: usize>(b: &[u8], at: usize) -> [u8; N] {
        let mut out = [0u8; N];
        if let Some(s) = at.checked_add(N).and_then(|end| b.get(at..end)) {
            out.copy_from_slice(s);
        }
        out
    }

    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Kind {
        Scalar(Scalar),
        List { count: Scalar, item: Scalar },
    }

    #[derive(Debug)]
    struct Property {
        name: String,
        kind: Kind,
    }

    #[derive(Debug)]
    struct Element {
        name: String,
        count: usize,
        props: Vec<Property>,
    }

    impl Element {
        /// Record size when every property is a scalar.
        fn fixed_size(&self) -> Option<usize> {
            self.props.iter().try_fold(0usize, |acc, p| match p.kind {
                Kind::Scalar(s) => Some(acc + s.size()),
                Kind::List { .. } => None,
            })
        }

        /// Smallest possible record size (lists empty).
        fn min_size(&self) -> usize {
            self.props
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size(),
                    Kind::List { count, .. } => count.size(),
                })
                .sum()
        }

        fn plural(&self) -> String {
            match self.name.as_str() {
                "vertex" => "vertices".to_string(),
                n => format!("{n}s"),
            }
        }
    }

    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Encoding {
        Ascii,
        Binary { big: bool },
    }

    struct Header {
        encoding: Encoding,
        elements: Vec<Element>,
        body_start: usize,
    }

    fn parse_header(bytes: &[u8]) -> Res<Header> {
        let mut pos = 0usize;
        let mut encoding = None;
        let mut elements: Vec<Element> = Vec::new();
        let mut first = true;
        loop {
            let rest = bytes.get(pos..).unwrap_or_default();
            let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
                return Err(
                    "PLY header has no 'end_header' line (truncated, or not a PLY file)"
                        .to_string(),
                );
            };
            let (line, _) = rest.split_at(nl);
            pos += nl + 1;
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            let line = String::from_utf8_lossy(line);
            let mut tok = line.split_ascii_whitespace();
            let Some(keyword) = tok.next() else {
                continue;
            };
            if first {
                if keyword != "ply" {
                    return Err("not a PLY file: the first line is not 'ply'".to_string());
                }
                first = false;
                continue;
            }
            match keyword {
                "format" => {
                    encoding = Some(match tok.next() {
                        Some("ascii") => Encoding::Ascii,
                        Some("binary_little_endian") => Encoding::Binary { big: false },
                        Some("binary_big_endian") => Encoding::Binary { big: true },
                        other => {
                            return Err(format!(
                                "unknown PLY format {}",
                                quote(other.unwrap_or(""))
                            ))
                        }
                    })
                }
                "comment" | "obj_info" => {}
                "element" => {
                    let (Some(name), Some(count)) = (tok.next(), tok.next()) else {
                        return Err(format!("malformed PLY header line {}", quote(&line)));
                    };
                    let count = count.parse::<usize>().map_err(|_| {
                        format!(
                            "PLY element '{name}' has a malformed count {}",
                            quote(count)
                        )
                    })?;
                    elements.push(Element {
                        name: name.to_string(),
                        count,
                        props: Vec::new(),
                    });
                }
                "property" => {
                    let Some(element) = elements.last_mut() else {
                        return Err("PLY header has a property before any element".to_string());
                    };
                    let ty = |name: Option<&str>| -> Res<Scalar> {
                        let name = name.unwrap_or("");
                        Scalar::from_name(name)
                            .ok_or_else(|| format!("unknown PLY property type {}", quote(name)))
                    };
                    let first = tok.next();
                    let kind = if first == Some("list") {
                        let count = ty(tok.next())?;
                        let item = ty(tok.next())?;
                        if !count.is_integer() {
                            return Err(format!(
                                "PLY list property in element '{}' has a non-integer count type",
                                element.name
                            ));
                        }
                        Kind::List { count, item }
                    } else {
                        Kind::Scalar(ty(first)?)
                    };
                    let Some(name) = tok.next() else {
                        return Err(format!("malformed PLY header line {}", quote(&line)));
                    };
                    element.props.push(Property {
                        name: name.to_string(),
                        kind,
                    });
                }
                "end_header" => break,
                _ => return Err(format!("unexpected PLY header line {}", quote(&line))),
            }
        }
        let encoding = encoding.ok_or("PLY header has no 'format' line")?;
        Ok(Header {
            encoding,
            elements,
            body_start: pos,
        })
    }

    /// What the reader needs to know about the vertex and face elements.
    struct Plan {
        vertex: usize,
        /// Property index of x, y, z in the vertex element.
        xyz: [usize; 3],
        /// Element index and property index of the face index list.
        face: Option<(usize, usize)>,
    }

    fn plan(elements: &[Element]) -> Res<Plan> {
        let vertex = elements
            .iter()
            .position(|e| e.name == "vertex")
            .ok_or("PLY header has no 'vertex' element: no points")?;
        let el = &elements[vertex];
        let mut xyz = [0usize; 3];
        for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
            let i = el
                .props
                .iter()
                .position(|p| p.name == axis)
                .ok_or_else(|| format!("PLY vertex element has no '{axis}' property"))?;
            if !matches!(el.props[i].kind, Kind::Scalar(_)) {
                return Err(format!(
                    "PLY vertex property '{axis}' is a list, not a number"
                ));
            }
            *slot = i;
        }
        let face = elements.iter().enumerate().find_map(|(ei, e)| {
            if e.name != "face" {
                return None;
            }
            e.props
                .iter()
                .position(|p| {
                    matches!(p.kind, Kind::List { .. })
                        && (p.name == "vertex_indices" || p.name == "vertex_index")
                })
                .map(|pi| (ei, pi))
        });
        if let Some((ei, pi)) = face {
            if let Kind::List { item, .. } = elements[ei].props[pi].kind {
                if !item.is_integer() {
                    return Err("PLY face indices are not of an integer type".to_string());
                }
            }
        }
        Ok(Plan { vertex, xyz, face })
    }

    pub fn parse(bytes: &[u8]) -> Res<Geometry> {
        let header = parse_header(bytes)?;
        let plan = plan(&header.elements)?;
        let nverts = header.elements[plan.vertex].count;
        if nverts == 0 {
            return Err("PLY header declares 0 vertices: no points (header only)".to_string());
        }
        if plan.face.is_some() && nverts > u32::MAX as usize + 1 {
            return Err(format!(
                "{nverts} vertices are too many for 32-bit face indices"
            ));
        }
        let body = bytes.get(header.body_start..).unwrap_or_default();
        let body_empty = match header.encoding {
            Encoding::Ascii => body.iter().all(u8::is_ascii_whitespace),
            Encoding::Binary { .. } => body.is_empty(),
        };
        if body_empty {
            return Err(format!(
                "header only: the header declares {nverts} vertices but no data follows it"
            ));
        }
        match header.encoding {
            Encoding::Ascii => {
                let text = std::str::from_utf8(body)
                    .map_err(|_| "ascii PLY data contains bytes that are not text".to_string())?;
                read_ascii(&header.elements, &plan, text)
            }
            Encoding::Binary { big } => read_binary(&header.elements, &plan, body, big),
        }
    }

    /// Checks and converts one face index.
    fn face_index(raw: i64, face: usize, nverts: usize) -> Res<u32> {
        if raw < 0 {
            return Err(format!("face {face} has a negative vertex index {raw}"));
        }
        if raw as u64 >= nverts as u64 {
            return Err(format!(
                "face {face} uses vertex index {raw}, past the {nverts} vertices"
            ));
        }
        Ok(raw as u32)
    }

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
            "truncated binary data: the file ends inside {} {record} of {}",
            el.name, el.count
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

    /// Reads every element of a PLY body: the vertices' x, y, z and the faces.
    fn walk(elements: &[Element], plan: &Plan, src: &mut impl Records) -> Res<Geometry> {
        let mut positions: Vec<Vec3> = Vec::new();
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
            if face_prop.is_none() {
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
                for (pi, p) in el.props.iter().enumerate() {
                    match p.kind {
                        Kind::Scalar(s) => {
                            // Only x, y and z are read; other values are passed over.
                            match plan.xyz.iter().position(|&x| x == pi && is_vertex) {
                                Some(axis) => xyz[axis] = src.scalar(s, el, r, p)?,
                                None => src.skip_scalar(s, el, r)?,
                            }
                        }
                        Kind::List { count, item } => {
                            let n = src.list_len(count, el, r, p)?;
                            if n < 0 {
                                return Err(format!(
                                    "{} {r} has a negative list length {n}",
                                    el.name
                                ));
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
                }
            }
        }
        Ok(Geometry {
            positions,
            triangles,
        })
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

    fn read_binary(elements: &[Element], plan: &Plan, body: &[u8], big: bool) -> Res<Geometry> {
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
            self.tokens
                .next()
                .ok_or_else(|| format!("the file ends inside {} {r} of {}", el.name, el.count))
        }
        fn integer(&mut self, el: &Element, r: usize, p: &Property) -> Res<i64> {
            let tok = self.next(el, r)?;
            match tok.parse::<i64>() {
                Ok(v) => Ok(v),
                Err(_) => match tok.parse::<f64>() {
                    Ok(v) if v.fract() == 0.0 && v.abs() < 9.0e15 => Ok(v as i64),
                    _ => Err(format!(
                        "malformed integer {} in {} {r}, property '{}'",
                        quote(tok),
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
                    "malformed number {} in {} {r}, property '{}'",
                    quote(tok),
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

    fn read_ascii(elements: &[Element], plan: &Plan, text: &str) -> Res<Geometry> {
        let mut src = AsciiRecords {
            tokens: text.split_ascii_whitespace().peekable(),
            len: text.len(),
        };
        walk(elements, plan, &mut src)
    }
}

// ---------------------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------------------

/// Wavefront OBJ: `v` and `f` lines. Read by hand rather than with `tobj`, because tobj
/// orders a model's vertices by first use in its faces, while the rig needs them in file
/// order and count.
mod obj {
    use super::{push_fan, quote};
    use crate::geometry::Geometry;
    use glam::Vec3;

    type Res<T> = std::result::Result<T, String>;

    pub fn parse(text: &str) -> Res<Geometry> {
        let mut positions: Vec<Vec3> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        let mut poly: Vec<u32> = Vec::new();
        // Faces that refer to vertices defined later: (line, largest index) to check at the end.
        let mut forward: Vec<(usize, u64)> = Vec::new();
        let mut joined = String::new();
        let mut continued_from: Option<usize> = None;
        for (i, raw) in text.lines().enumerate() {
            // A trailing backslash continues the line.
            if let Some(part) = raw.strip_suffix('\\') {
                continued_from.get_or_insert(i);
                joined.push_str(part);
                joined.push(' ');
                continue;
            }
            let (lineno, line) = match continued_from.take() {
                Some(start) => {
                    joined.push_str(raw);
                    (start + 1, std::mem::take(&mut joined))
                }
                None => (i + 1, String::new()),
            };
            let line: &str = if line.is_empty() { raw } else { &line };
            let line = line.split('#').next().unwrap_or_default();
            let mut tok = line.split_ascii_whitespace();
            match tok.next() {
                Some("v") => {
                    let mut xyz = [0f32; 3];
                    for (k, slot) in xyz.iter_mut().enumerate() {
                        let t = tok.next().ok_or_else(|| {
                            format!("line {lineno}: a vertex needs 3 coordinates, found {k}")
                        })?;
                        *slot = t.parse::<f32>().map_err(|_| {
                            format!("line {lineno}: malformed number {} in a vertex", quote(t))
                        })?;
                    }
                    positions.push(Vec3::from_array(xyz));
                }
                Some("f") => {
                    poly.clear();
                    let defined = positions.len() as i64;
                    for t in tok {
                        let head = t.split('/').next().unwrap_or_default();
                        let idx = head.parse::<i64>().map_err(|_| {
                            format!("line {lineno}: malformed face index {}", quote(t))
                        })?;
                        let resolved = match idx {
                            0 => {
                                return Err(format!(
                                "line {lineno}: face index 0 is invalid (OBJ indices start at 1)"
                            ))
                            }
                            i if i > 0 => i - 1,
                            i => defined + i,
                        };
                        if resolved < 0 {
                            return Err(format!(
                                "line {lineno}: relative face index {idx} reaches before the first vertex"
                            ));
                        }
                        let resolved = u32::try_from(resolved).map_err(|_| {
                            format!("line {lineno}: face index {idx} is past the vertices")
                        })?;
                        if i64::from(resolved) >= defined {
                            forward.push((lineno, u64::from(resolved)));
                        }
                        poly.push(resolved);
                    }
                    push_fan(&poly, &mut triangles);
                }
                _ => {}
            }
        }
        let n = positions.len() as u64;
        if let Some(&(lineno, idx)) = forward.iter().find(|&&(_, idx)| idx >= n) {
            return Err(format!(
                "line {lineno}: face index {} is past the {n} vertices",
                idx + 1
            ));
        }
        if positions.is_empty() {
            return Err("no vertices: the OBJ file has no 'v' lines".to_string());
        }
        Ok(Geometry {
            positions,
            triangles,
        })
    }
}

// ---------------------------------------------------------------------------------------
// Point lists: xyz, pts, csv, txt
// ---------------------------------------------------------------------------------------

mod xyz {
    use super::quote;
    use crate::geometry::Geometry;
    use glam::Vec3;

    type Res<T> = std::result::Result<T, String>;

    fn is_comment(line: &str) -> bool {
        line.starts_with('#') || line.starts_with("//")
    }

    /// Fields of a line. With semicolons as separators a comma may be a decimal comma, so it
    /// only separates fields when there is no semicolon on the line.
    fn fields(line: &str) -> impl Iterator<Item = &str> {
        let semicolons = line.contains(';');
        line.split(move |c: char| c == ';' || c.is_whitespace() || (!semicolons && c == ','))
            .filter(|s| !s.is_empty())
    }

    fn number(tok: &str) -> Option<f32> {
        tok.parse::<f32>()
            .ok()
            .or_else(|| tok.replace(',', ".").parse::<f32>().ok())
    }

    /// How many of the first three fields are numbers, and how many fields there are.
    fn shape(line: &str) -> (usize, usize) {
        let mut numeric = 0;
        let mut count = 0;
        for (k, f) in fields(line).enumerate() {
            count += 1;
            if k < 3 && number(f).is_some() {
                numeric += 1;
            }
        }
        (numeric, count)
    }

    /// A single integer: the point count that leads a PTS file (or block).
    fn is_count_line(line: &str) -> bool {
        let mut f = fields(line);
        matches!((f.next(), f.next()), (Some(t), None) if t.parse::<u64>().is_ok())
    }

    /// True when the text reads as rows of at least three numbers (a header or count line
    /// first is allowed).
    pub fn looks_like_points(text: &str) -> bool {
        let mut data_rows = 0;
        for (k, line) in text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !is_comment(l))
            .take(20)
            .enumerate()
        {
            let (numeric, _) = shape(line);
            if numeric == 3 {
                data_rows += 1;
            } else if !(k == 0 || is_count_line(line)) {
                return false;
            }
        }
        data_rows > 0
    }

    pub fn parse(text: &str) -> Res<Geometry> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut positions = Vec::with_capacity(text.len() / 24);
        let mut first = true;
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || is_comment(line) || is_count_line(line) {
                first = false;
                continue;
            }
            let mut xyz = [0f32; 3];
            let mut found = 0;
            let mut bad = None;
            for (slot, tok) in xyz.iter_mut().zip(fields(line)) {
                match number(tok) {
                    Some(v) => *slot = v,
                    None => {
                        bad = Some(tok);
                        break;
                    }
                }
                found += 1;
            }
            if first && found < 3 {
                // A header line such as "x,y,z".
                first = false;
                continue;
            }
            first = false;
            if let Some(tok) = bad {
                return Err(format!("line {}: malformed number {}", i + 1, quote(tok)));
            }
            if found < 3 {
                return Err(format!(
                    "line {}: expected x y z, found {found} value{}",
                    i + 1,
                    if found == 1 { "" } else { "s" }
                ));
            }
            positions.push(Vec3::from_array(xyz));
        }
        if positions.is_empty() {
            return Err("no points: no line holds x y z numbers".to_string());
        }
        Ok(Geometry {
            positions,
            triangles: Vec::new(),
        })
    }
}

// ---------------------------------------------------------------------------------------
// glTF / GLB
// ---------------------------------------------------------------------------------------

/// glTF 2.0 through the `gltf` crate's document model. The GLB container and the buffer
/// data are read here, with every offset checked, so a damaged file is an error, not a panic.
mod gltf_scan {
    use std::borrow::Cow;
    use std::path::Path;

    use glam::{Mat4, Vec3};
    use gltf::accessor::{DataType, Dimensions};
    use gltf::mesh::Mode;
    use gltf::Semantic;

    use super::quote;
    use crate::geometry::Geometry;

    type Res<T> = std::result::Result<T, String>;

    /// Splits a GLB container into its JSON and optional BIN chunk.
    fn split_glb(bytes: &[u8]) -> Res<(&[u8], Option<&[u8]>)> {
        let word = |at: usize| -> Option<u32> {
            let b = bytes.get(at..at.checked_add(4)?)?;
            Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        let truncated = || "truncated binary data: the GLB file is cut short".to_string();
        let version = word(4).ok_or_else(truncated)?;
        if version != 2 {
            return Err(format!("GLB version {version} is not supported (only 2)"));
        }
        let total = word(8).ok_or_else(truncated)? as usize;
        if total > bytes.len() {
            return Err(format!(
                "truncated binary data: the GLB header declares {total} bytes but the file has {}",
                bytes.len()
            ));
        }
        let mut pos = 12usize;
        let mut json = None;
        let mut bin = None;
        while pos + 8 <= total {
            let len = word(pos).ok_or_else(truncated)? as usize;
            let kind = word(pos + 4).ok_or_else(truncated)?;
            let start = pos + 8;
            let data = start
                .checked_add(len)
                .filter(|&end| end <= total)
                .and_then(|end| bytes.get(start..end))
                .ok_or_else(|| {
                    format!("truncated binary data: a GLB chunk of {len} bytes runs past the end")
                })?;
            match kind {
                0x4E4F_534A if json.is_none() => json = Some(data),
                0x004E_4942 if bin.is_none() => bin = Some(data),
                _ => {}
            }
            pos = start + len.next_multiple_of(4);
        }
        let json = json.ok_or("the GLB file has no JSON chunk")?;
        Ok((json, bin))
    }

    fn base64_decode(s: &str) -> Res<Vec<u8>> {
        let mut out = Vec::with_capacity(s.len() / 4 * 3);
        let mut acc = 0u32;
        let mut bits = 0u32;
        for c in s.bytes() {
            let v = match c {
                b'A'..=b'Z' => c - b'A',
                b'a'..=b'z' => c - b'a' + 26,
                b'0'..=b'9' => c - b'0' + 52,
                b'+' | b'-' => 62,
                b'/' | b'_' => 63,
                b'=' => break,
                c if c.is_ascii_whitespace() => continue,
                _ => return Err("a buffer's data URI is not valid base64".to_string()),
            };
            acc = (acc << 6) | u32::from(v);
            bits += 6;
            if bits >= 8 {
                bits -= 8;
                out.push((acc >> bits) as u8);
                acc &= (1 << bits) - 1;
            }
        }
        Ok(out)
    }

    fn percent_decode(s: &str) -> String {
        let b = s.as_bytes();
        let mut out = Vec::with_capacity(b.len());
        let mut i = 0;
        while i < b.len() {
            let hex = |k: usize| b.get(k).and_then(|&c| (c as char).to_digit(16));
            match (b[i], hex(i + 1), hex(i + 2)) {
                (b'%', Some(h), Some(l)) => {
                    out.push((h * 16 + l) as u8);
                    i += 3;
                }
                (c, _, _) => {
                    out.push(c);
                    i += 1;
                }
            }
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    fn load_buffers<'a>(
        doc: &gltf::Document,
        blob: Option<&'a [u8]>,
        dir: Option<&Path>,
    ) -> Res<Vec<Cow<'a, [u8]>>> {
        let mut out = Vec::new();
        for b in doc.buffers() {
            let i = b.index();
            let data: Cow<[u8]> = match b.source() {
                gltf::buffer::Source::Bin => Cow::Borrowed(blob.ok_or_else(|| {
                    format!("buffer {i} refers to the GLB binary chunk, but the file has none")
                })?),
                gltf::buffer::Source::Uri(uri) => {
                    if let Some(rest) = uri.strip_prefix("data:") {
                        let (_, payload) = rest.split_once(";base64,").ok_or_else(|| {
                            format!("buffer {i}: only base64 data URIs are supported")
                        })?;
                        Cow::Owned(base64_decode(payload)?)
                    } else if uri.contains("://") {
                        return Err(format!(
                            "buffer {i}: remote URI {} is not supported",
                            quote(uri)
                        ));
                    } else {
                        let file = dir.unwrap_or(Path::new("")).join(percent_decode(uri));
                        Cow::Owned(std::fs::read(&file).map_err(|e| {
                            format!("buffer {i}: cannot read '{}': {e}", file.display())
                        })?)
                    }
                }
            };
            if data.len() < b.length() {
                return Err(format!(
                    "truncated binary data: buffer {i} declares {} bytes but holds {}",
                    b.length(),
                    data.len()
                ));
            }
            out.push(data);
        }
        Ok(out)
    }

    /// Where an accessor's elements are, with every one checked to lie inside its data.
    struct Layout<'b> {
        data: &'b [u8],
        offset: usize,
        stride: usize,
        count: usize,
    }

    impl Layout<'_> {
        fn element(&self, i: usize) -> &[u8] {
            let start = self.offset + i * self.stride;
            self.data.get(start..).unwrap_or_default()
        }
    }

    fn layout<'b>(acc: &gltf::Accessor, buffers: &'b [Cow<[u8]>], what: &str) -> Res<Layout<'b>> {
        if acc.sparse().is_some() {
            return Err(format!("{what}: sparse accessors are not supported"));
        }
        let view = acc
            .view()
            .ok_or_else(|| format!("{what}: the accessor has no buffer view"))?;
        let buffer = buffers
            .get(view.buffer().index())
            .ok_or_else(|| format!("{what}: missing buffer"))?;
        let data = view
            .offset()
            .checked_add(view.length())
            .and_then(|end| buffer.get(view.offset()..end))
            .ok_or_else(|| {
                format!(
                    "truncated binary data: {what}: buffer view {} lies past the end of its buffer",
                    view.index()
                )
            })?;
        let elem = acc.size();
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(format!(
                "{what}: byte stride {stride} is smaller than an element ({elem} bytes)"
            ));
        }
        let count = acc.count();
        if count > 0 {
            let end = (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(acc.offset()))
                .and_then(|x| x.checked_add(elem));
            if end.is_none_or(|end| end > data.len()) {
                return Err(format!(
                    "truncated binary data: {what}: {count} elements do not fit in their buffer view"
                ));
            }
        }
        Ok(Layout {
            data,
            offset: acc.offset(),
            stride,
            count,
        })
    }

    fn component(dt: DataType, b: &[u8], k: usize, normalized: bool) -> f32 {
        let at = k * dt.size();
        let mut raw = [0u8; 4];
        if let Some(s) = b.get(at..at + dt.size()) {
            raw[..s.len()].copy_from_slice(s);
        }
        let (v, scale) = match dt {
            DataType::F32 => return f32::from_le_bytes(raw),
            DataType::I8 => (raw[0] as i8 as f32, 127.0),
            DataType::U8 => (raw[0] as f32, 255.0),
            DataType::I16 => (i16::from_le_bytes([raw[0], raw[1]]) as f32, 32767.0),
            DataType::U16 => (u16::from_le_bytes([raw[0], raw[1]]) as f32, 65535.0),
            DataType::U32 => (u32::from_le_bytes(raw) as f32, 1.0),
        };
        if normalized {
            (v / scale).max(-1.0)
        } else {
            v
        }
    }

    fn read_positions(acc: &gltf::Accessor, buffers: &[Cow<[u8]>], what: &str) -> Res<Vec<Vec3>> {
        if acc.dimensions() != Dimensions::Vec3 {
            return Err(format!("{what}: POSITION must be a VEC3 accessor"));
        }
        let l = layout(acc, buffers, what)?;
        let (dt, norm) = (acc.data_type(), acc.normalized());
        Ok((0..l.count)
            .map(|i| {
                let e = l.element(i);
                Vec3::new(
                    component(dt, e, 0, norm),
                    component(dt, e, 1, norm),
                    component(dt, e, 2, norm),
                )
            })
            .collect())
    }

    fn read_indices(acc: &gltf::Accessor, buffers: &[Cow<[u8]>], what: &str) -> Res<Vec<u32>> {
        let dt = acc.data_type();
        if acc.dimensions() != Dimensions::Scalar
            || !matches!(dt, DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(format!("{what}: indices must be unsigned integer scalars"));
        }
        let l = layout(acc, buffers, what)?;
        Ok((0..l.count)
            .map(|i| {
                let e = l.element(i);
                match (dt, e) {
                    (DataType::U8, [a, ..]) => u32::from(*a),
                    (DataType::U16, [a, b, ..]) => u32::from(u16::from_le_bytes([*a, *b])),
                    (DataType::U32, [a, b, c, d, ..]) => u32::from_le_bytes([*a, *b, *c, *d]),
                    _ => u32::MAX,
                }
            })
            .collect())
    }

    /// Meshes to draw with their world matrices, from the default (or first) scene, or from
    /// every root node when there is no scene, or every mesh as-is when there are no nodes.
    fn instances(doc: &gltf::Document) -> Res<Vec<(gltf::Mesh<'_>, Mat4)>> {
        let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut is_child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        if let Some(flag) = is_child.get_mut(c.index()) {
                            *flag = true;
                        }
                    }
                }
                doc.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        if doc.nodes().len() == 0 {
            return Ok(doc.meshes().map(|m| (m, Mat4::IDENTITY)).collect());
        }
        let limit = doc.nodes().len();
        let mut out = Vec::new();
        let mut visits = 0usize;
        let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots
            .into_iter()
            .rev()
            .map(|n| (n, Mat4::IDENTITY, 0))
            .collect();
        while let Some((node, parent, depth)) = stack.pop() {
            visits += 1;
            if depth > limit || visits > 1_000_000 {
                return Err("the glTF node hierarchy has a cycle".to_string());
            }
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            if let Some(mesh) = node.mesh() {
                out.push((mesh, world));
            }
            let children: Vec<_> = node.children().collect();
            for c in children.into_iter().rev() {
                stack.push((c, world, depth + 1));
            }
        }
        Ok(out)
    }

    /// Parses and validates the JSON. Validation is the `gltf` crate's, except that a
    /// POSITION accessor without `min`/`max` (required by the spec, omitted by some
    /// exporters) is accepted: we never use them.
    fn document(json: &[u8]) -> Res<gltf::Document> {
        use gltf::json::validation::{Error as VError, Validate};
        let root = gltf::json::Root::from_slice(json).map_err(|e| format!("invalid glTF: {e}"))?;
        // The crate's own validation indexes POSITION accessors unchecked: check them first.
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (k, prim) in mesh.primitives.iter().enumerate() {
                if let Some(bad) = prim
                    .attributes
                    .values()
                    .find(|a| a.value() >= root.accessors.len())
                {
                    return Err(format!(
                        "invalid glTF: mesh {m} primitive {k} refers to accessor {}, but there are {}",
                        bad.value(),
                        root.accessors.len()
                    ));
                }
            }
        }
        let mut problems = Vec::new();
        root.validate(&root, gltf::json::Path::new, &mut |path, error| {
            let path = path();
            let p = path.as_str();
            let optional =
                matches!(error, VError::Missing) && (p.ends_with(".min") || p.ends_with(".max"));
            if !optional && problems.len() < 5 {
                problems.push(format!("{p}: {error}"));
            }
        });
        if !problems.is_empty() {
            return Err(format!("invalid glTF: {}", problems.join("; ")));
        }
        Ok(gltf::Document::from_json_without_validation(root))
    }

    pub fn parse(bytes: &[u8], dir: Option<&Path>) -> Res<Geometry> {
        let (json, blob) = if bytes.starts_with(b"glTF") {
            split_glb(bytes)?
        } else {
            (bytes, None)
        };
        let doc = document(json)?;
        let buffers = load_buffers(&doc, blob, dir)?;
        let mut positions: Vec<Vec3> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for (mesh, world) in instances(&doc)? {
            let flip = world.determinant() < 0.0;
            for prim in mesh.primitives() {
                let what = format!("mesh {} primitive {}", mesh.index(), prim.index());
                let mode = prim.mode();
                if !matches!(
                    mode,
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan | Mode::Points
                ) {
                    continue;
                }
                let Some(pos_acc) = prim.get(&Semantic::Positions) else {
                    continue;
                };
                let local = read_positions(&pos_acc, &buffers, &what)?;
                let base = positions.len();
                let n = local.len();
                if (base + n) as u64 > u64::from(u32::MAX) {
                    return Err("too many vertices for 32-bit indices".to_string());
                }
                positions.extend(local.into_iter().map(|p| world.transform_point3(p)));
                if mode == Mode::Points {
                    continue;
                }
                let idx = match prim.indices() {
                    Some(ia) => read_indices(&ia, &buffers, &what)?,
                    None => (0..n as u32).collect(),
                };
                if let Some(&bad) = idx.iter().find(|&&i| i as usize >= n) {
                    return Err(format!("{what}: face index {bad} is past its {n} vertices"));
                }
                let b = base as u32;
                let mut push = |t: [u32; 3]| {
                    let t = if flip { [t[0], t[2], t[1]] } else { t };
                    triangles.push([t[0] + b, t[1] + b, t[2] + b]);
                };
                match mode {
                    Mode::Triangles => idx.chunks_exact(3).for_each(|t| push([t[0], t[1], t[2]])),
                    Mode::TriangleStrip => {
                        for (k, t) in idx.windows(3).enumerate() {
                            if k % 2 == 0 {
                                push([t[0], t[1], t[2]]);
                            } else {
                                push([t[1], t[0], t[2]]);
                            }
                        }
                    }
                    _ => {
                        if let Some((&first, rest)) = idx.split_first() {
                            rest.windows(2).for_each(|p| push([first, p[0], p[1]]));
                        }
                    }
                }
            }
        }
        if positions.is_empty() {
            return Err(
                "no vertices: the glTF file has no triangle or point primitives".to_string(),
            );
        }
        Ok(Geometry {
            positions,
            triangles,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write as _;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    // ----- helpers -----

    /// A file in its own temporary directory, removed on drop.
    struct Tmp {
        dir: PathBuf,
        path: PathBuf,
    }

    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }

    fn tmp_dir() -> PathBuf {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "slicerig-io-test-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn tmp(name: &str, bytes: impl AsRef<[u8]>) -> Tmp {
        let dir = tmp_dir();
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        Tmp { dir, path }
    }

    fn load_ok(name: &str, bytes: impl AsRef<[u8]>) -> Geometry {
        let f = tmp(name, bytes);
        match load(&f.path) {
            Ok(g) => g,
            Err(e) => panic!("{name}: unexpected error: {e}"),
        }
    }

    fn load_err(name: &str, bytes: impl AsRef<[u8]>) -> String {
        let f = tmp(name, bytes);
        match load(&f.path) {
            Ok(g) => panic!(
                "{name}: expected an error, got {} points",
                g.positions.len()
            ),
            Err(e) => {
                let msg = e.to_string();
                assert!(!msg.contains('\n'), "message is not one line: {msg}");
                assert_eq!(e.exit_code(), 2, "{msg}");
                msg
            }
        }
    }

    fn assert_err(msg: &str, want: &str) {
        assert!(
            msg.contains(want),
            "error {msg:?} does not mention {want:?}"
        );
    }

    /// An n×n grid of vertices with a bump, as quads (row-major).
    fn grid(n: usize) -> (Vec<Vec3>, Vec<[u32; 4]>) {
        let mut pos = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
                pos.push(Vec3::new(x, y, (x * 3.0).sin() * 0.05 + y * 0.01));
            }
        }
        let mut quads = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let a = (j * n + i) as u32;
                quads.push([a, a + 1, a + 1 + n as u32, a + n as u32]);
            }
        }
        (pos, quads)
    }

    fn quads_as_tris(quads: &[[u32; 4]]) -> Vec<[u32; 3]> {
        quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect()
    }

    /// A deterministic cloud of `n` points on a helix.
    fn cloud(n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let t = i as f32 * 0.37;
                Vec3::new(t.cos(), t * 0.05, t.sin() * 0.5)
            })
            .collect()
    }

    /// Binary writer in either byte order.
    struct Bin {
        big: bool,
        out: Vec<u8>,
    }

    impl Bin {
        fn new(big: bool, header: &str) -> Bin {
            Bin {
                big,
                out: header.as_bytes().to_vec(),
            }
        }
        fn put<const N: usize>(&mut self, le: [u8; N], be: [u8; N]) -> &mut Self {
            self.out.extend_from_slice(if self.big { &be } else { &le });
            self
        }
        fn f32(&mut self, v: f32) -> &mut Self {
            self.put(v.to_le_bytes(), v.to_be_bytes())
        }
        fn f64(&mut self, v: f64) -> &mut Self {
            self.put(v.to_le_bytes(), v.to_be_bytes())
        }
        fn u8(&mut self, v: u8) -> &mut Self {
            self.out.push(v);
            self
        }
        fn i16(&mut self, v: i16) -> &mut Self {
            self.put(v.to_le_bytes(), v.to_be_bytes())
        }
        fn i32(&mut self, v: i32) -> &mut Self {
            self.put(v.to_le_bytes(), v.to_be_bytes())
        }
        fn u32(&mut self, v: u32) -> &mut Self {
            self.put(v.to_le_bytes(), v.to_be_bytes())
        }
    }

    /// Binary PLY: x y z float plus normals, optional faces as `list uchar int`.
    fn ply_binary_le(pos: &[Vec3], faces: &[Vec<u32>]) -> Vec<u8> {
        let mut h = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n",
            pos.len()
        );
        if !faces.is_empty() {
            let _ = write!(
                h,
                "element face {}\nproperty list uchar int vertex_indices\n",
                faces.len()
            );
        }
        h.push_str("end_header\n");
        let mut b = Bin::new(false, &h);
        for p in pos {
            b.f32(p.x).f32(p.y).f32(p.z).f32(0.0).f32(0.0).f32(1.0);
        }
        for f in faces {
            b.u8(f.len() as u8);
            for &i in f {
                b.i32(i as i32);
            }
        }
        b.out
    }

    fn ascii_ply_points(pos: &[Vec3]) -> String {
        let mut s = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
             property float z\nend_header\n",
            pos.len()
        );
        for p in pos {
            let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
        }
        s
    }

    // ----- PLY -----

    #[test]
    fn ply_ascii_extra_and_list_properties_quads_triangulated() {
        let (pos, quads) = grid(11);
        let mut s = format!(
            "ply\r\nformat ascii 1.0\r\ncomment made by a test\r\nobj_info nothing\r\n\
             element vertex {}\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
             property float nx\r\nproperty uchar red\r\nproperty list uchar float uv\r\n\
             element face {}\r\nproperty list uchar int vertex_indices\r\nproperty uchar flags\r\n\
             end_header\r\n",
            pos.len(),
            quads.len()
        );
        for (i, p) in pos.iter().enumerate() {
            let _ = write!(s, "{} {} {} 0.5 200 ", p.x, p.y, p.z);
            if i % 2 == 0 {
                s.push_str("2 0.25 0.75\r\n");
            } else {
                s.push_str("0\r\n");
            }
        }
        for q in &quads {
            let _ = write!(s, "4 {} {} {} {} 7\r\n", q[0], q[1], q[2], q[3]);
        }
        let g = load_ok("grid.ply", s);
        assert_eq!(g.positions, pos);
        assert_eq!(g.triangles, quads_as_tris(&quads));
    }

    #[test]
    fn ply_binary_le_fast_path_with_normals_and_faces() {
        let (pos, quads) = grid(12);
        let faces: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        let g = load_ok("grid_le.ply", ply_binary_le(&pos, &faces));
        assert_eq!(g.positions, pos);
        assert_eq!(g.triangles, quads_as_tris(&quads));
        // Point cloud, no faces.
        let pts = cloud(500);
        let g = load_ok("cloud_le.ply", ply_binary_le(&pts, &[]));
        assert_eq!(g.positions, pts);
        assert!(!g.is_mesh());
    }

    #[test]
    fn ply_binary_big_endian_doubles_lists_and_other_elements() {
        let (pos, quads) = grid(11);
        // A pentagon at the end, fanned into three triangles.
        let mut faces: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        faces.push(vec![0, 1, 2, 13, 12]);
        let header = format!(
            "ply\nformat binary_big_endian 1.0\n\
             element edge 2\nproperty int vertex1\nproperty int vertex2\n\
             element vertex {}\nproperty double x\nproperty list uchar float texcoord\n\
             property double y\nproperty double z\nproperty int flags\n\
             element face {}\nproperty int tag\nproperty list int uint vertex_index\n\
             element material 2\nproperty list ushort uchar name\nproperty float shine\n\
             end_header\n",
            pos.len(),
            faces.len()
        );
        let mut b = Bin::new(true, &header);
        b.i32(0).i32(1).i32(1).i32(2);
        for (i, p) in pos.iter().enumerate() {
            b.f64(p.x as f64);
            let n = (i % 3) as u8;
            b.u8(n);
            for k in 0..n {
                b.f32(k as f32);
            }
            b.f64(p.y as f64).f64(p.z as f64).i32(-5);
        }
        for f in &faces {
            b.i32(42).i32(f.len() as i32);
            for &i in f {
                b.u32(i);
            }
        }
        for _ in 0..2 {
            b.put([3, 0], [0, 3]).u8(b'a').u8(b'b').u8(b'c').f32(1.5);
        }
        let g = load_ok("be_double.ply", &b.out);
        assert_eq!(g.positions, pos);
        let mut want = quads_as_tris(&quads);
        want.extend([[0, 1, 2], [0, 2, 13], [0, 13, 12]]);
        assert_eq!(g.triangles, want);
    }

    #[test]
    fn ply_fixed_layout_non_float_types_both_orders() {
        let pts: Vec<Vec3> = (0..150)
            .map(|i| Vec3::new(i as f32, -(i as f32), (i % 7) as f32))
            .collect();
        for big in [false, true] {
            let order = if big { "big" } else { "little" };
            // int16 x, double y, uchar padding, int z.
            let header = format!(
                "ply\nformat binary_{order}_endian 1.0\nelement vertex 150\n\
                 property int16 x\nproperty uchar pad\nproperty float64 y\nproperty int z\n\
                 end_header\n"
            );
            let mut b = Bin::new(big, &header);
            for p in &pts {
                b.i16(p.x as i16).u8(9).f64(p.y as f64).i32(p.z as i32);
            }
            let g = load_ok("types.ply", &b.out);
            assert_eq!(g.positions, pts, "{order} endian");
        }
    }

    #[test]
    fn ply_errors() {
        let pts = cloud(200);
        let head = |n: usize, fmt: &str| {
            format!(
                "ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n\
                 property float z\nend_header\n"
            )
        };
        // Header only.
        let m = load_err("h.ply", head(200, "binary_little_endian"));
        assert_err(&m, "header only");
        let m = load_err("h.ply", head(200, "ascii") + "\n  \n");
        assert_err(&m, "header only");
        let m = load_err("zero.ply", head(0, "ascii"));
        assert_err(&m, "0 vertices");
        let m = load_err(
            "nov.ply",
            "ply\nformat ascii 1.0\nelement point 3\nproperty float x\nend_header\n1\n2\n3\n",
        );
        assert_err(&m, "no 'vertex' element");
        let m = load_err(
            "noz.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
        );
        assert_err(&m, "no 'z' property");
        // Header claims more vertices than the file holds.
        let mut b = Bin::new(false, &head(200, "binary_little_endian"));
        for p in &pts[..150] {
            b.f32(p.x).f32(p.y).f32(p.z);
        }
        let m = load_err("short.ply", &b.out);
        assert_err(&m, "header claims 200 vertices but the file holds only 150");
        // Truncated inside a vertex record.
        b.f32(1.0);
        let m = load_err("short.ply", &b.out);
        assert_err(&m, "truncated binary data");
        assert_err(&m, "vertex 150 of 200");
        // Truncated inside the faces.
        let (gpos, quads) = grid(11);
        let faces: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        let full = ply_binary_le(&gpos, &faces);
        let m = load_err("cut.ply", &full[..full.len() - 3]);
        assert_err(&m, "truncated binary data");
        assert_err(&m, "face 99 of 100");
        let m = load_err("cut.ply", &full[..full.len() - 17 * 5]);
        assert_err(&m, "header claims 100 faces but the file holds only 95");
        // Ascii: fewer vertices than claimed, and a malformed number.
        let text = ascii_ply_points(&pts).replacen("element vertex 200", "element vertex 300", 1);
        let m = load_err("few.ply", text);
        assert_err(&m, "header claims 300 vertices but the file holds only 200");
        let mut text = head(200, "ascii");
        for (i, p) in pts.iter().enumerate() {
            if i == 17 {
                text.push_str("1.0 2,5 3.0\n");
            } else {
                let _ = writeln!(text, "{} {} {}", p.x, p.y, p.z);
            }
        }
        let m = load_err("bad.ply", text);
        assert_err(&m, "malformed number '2,5' in vertex 17, property 'y'");
        // Face index past the vertex count, ascii and binary; negative index.
        let mut text = ascii_ply_points(&pts).replacen(
            "end_header",
            "element face 2\nproperty list uchar int vertex_indices\nend_header",
            1,
        );
        text.push_str("3 0 1 2\n3 0 1 200\n");
        let m = load_err("idx.ply", &text);
        assert_err(&m, "face 1 uses vertex index 200, past the 200 vertices");
        let m = load_err("neg.ply", text.replace("3 0 1 200", "3 0 -1 2"));
        assert_err(&m, "face 1 has a negative vertex index -1");
        let mut bad_faces = faces.clone();
        bad_faces[3][2] = 5000;
        let m = load_err("idx_bin.ply", ply_binary_le(&gpos, &bad_faces));
        assert_err(&m, "face 3 uses vertex index 5000, past the 121 vertices");
        // Header problems.
        let m = load_err("noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
        assert_err(&m, "no 'end_header'");
        let m = load_err(
            "type.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n1\n",
        );
        assert_err(&m, "unknown PLY property type 'float128'");
        let m = load_err(
            "fmt.ply",
            "ply\nformat binary_middle_endian 1.0\nend_header\n",
        );
        assert_err(&m, "unknown PLY format");
    }

    // ----- OBJ -----

    #[test]
    fn obj_file_order_quads_slashes_negative_indices_groups() {
        let (pos, quads) = grid(11);
        let mut s = String::from("# test\nmtllib none.mtl\no first\n");
        for p in &pos {
            let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
        }
        s.push_str("vt 0 0\nvn 0 0 1\ng part\nusemtl skin\ns 1\n");
        // Faces in reverse order, so first use differs from file order.
        let rev: Vec<[u32; 4]> = quads.iter().rev().copied().collect();
        for (k, q) in rev.iter().enumerate() {
            let [a, b, c, d] = q.map(|i| i + 1);
            match k % 3 {
                0 => {
                    let _ = writeln!(s, "f {a} {b} {c} {d}");
                }
                1 => {
                    let _ = writeln!(s, "f {a}/1 {b}/1 {c}/1 {d}/1 # comment");
                }
                _ => {
                    let _ = writeln!(s, "f {a}/1/1 {b}//1 {c}/1/1 \\\n  {d}//1");
                }
            }
        }
        // A second object: one more vertex (kept though unused), a face with negative indices.
        s.push_str("o second\nv 9 9 9\nv 8 8 8 1.0\nv 7 7 7 0.5 0.5 0.5\nf -3 -2 -1\nl 1 2\np 3\n");
        let g = load_ok("mesh.obj", s);
        let mut want_pos = pos.clone();
        want_pos.extend([Vec3::splat(9.0), Vec3::splat(8.0), Vec3::splat(7.0)]);
        assert_eq!(g.positions, want_pos);
        let mut want = quads_as_tris(&rev);
        let n = pos.len() as u32;
        want.push([n, n + 1, n + 2]);
        assert_eq!(g.triangles, want);
    }

    #[test]
    fn obj_errors() {
        let mut s = String::new();
        for p in cloud(150) {
            let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
        }
        let m = load_err("past.obj", format!("{s}f 1 2 151\n"));
        assert_err(&m, "line 151: face index 151 is past the 150 vertices");
        let m = load_err("fwd.obj", format!("f 1 2 300\n{s}"));
        assert_err(&m, "line 1: face index 300 is past the 150 vertices");
        let m = load_err("zero.obj", format!("{s}f 0 1 2\n"));
        assert_err(&m, "face index 0 is invalid");
        let m = load_err("rel.obj", format!("{s}f -1 -2 -151\n"));
        assert_err(&m, "reaches before the first vertex");
        let m = load_err("num.obj", format!("{s}v 1 2 abc\n"));
        assert_err(&m, "line 151: malformed number 'abc'");
        let m = load_err("two.obj", format!("{s}v 1 2\n"));
        assert_err(&m, "needs 3 coordinates, found 2");
        let m = load_err("fidx.obj", format!("{s}f 1 x 3\n"));
        assert_err(&m, "malformed face index 'x'");
        let m = load_err("none.obj", "o nothing\nvt 0 0\nvn 0 0 1\n");
        assert_err(&m, "no vertices");
    }

    // ----- glTF -----

    fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
        let mut j = json.as_bytes().to_vec();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut b = bin.to_vec();
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + 8 + b.len();
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((j.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(j);
        out.extend((b.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(b);
        out
    }

    fn base64(data: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for chunk in data.chunks(3) {
            let v = chunk
                .iter()
                .enumerate()
                .fold(0u32, |acc, (k, &b)| acc | (b as u32) << (16 - 8 * k));
            for k in 0..4 {
                if k <= chunk.len() {
                    s.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    }

    /// A scene: parent node (translate 10,0,0; scale 2) with a child (translate 0,1,0)
    /// holding a mesh with an indexed triangle primitive and a point primitive.
    fn gltf_scene(buffer: &str) -> (String, Vec<u8>, Vec<Vec3>, Vec<[u32; 3]>) {
        let (pos, quads) = grid(11);
        let tris = quads_as_tris(&quads);
        let points = cloud(5);
        let mut bin = Vec::new();
        for p in &pos {
            bin.extend(p.to_array().iter().flat_map(|c| c.to_le_bytes()));
        }
        let idx_off = bin.len();
        for t in &tris {
            bin.extend(t.iter().flat_map(|&i| (i as u16).to_le_bytes()));
        }
        let pts_off = bin.len();
        for p in &points {
            bin.extend(p.to_array().iter().flat_map(|c| c.to_le_bytes()));
        }
        let minmax = |v: &[Vec3]| {
            let lo = v.iter().fold(Vec3::splat(f32::MAX), |a, &b| a.min(b));
            let hi = v.iter().fold(Vec3::splat(f32::MIN), |a, &b| a.max(b));
            format!(
                "\"min\":[{},{},{}],\"max\":[{},{},{}]",
                lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
            )
        };
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"translation":[10,0,0],"scale":[2,2,2],"children":[1]}},
                     {{"translation":[0,1,0],"mesh":0}}],
            "meshes":[{{"primitives":[
                {{"attributes":{{"POSITION":0}},"indices":1,"mode":4}},
                {{"attributes":{{"POSITION":2}},"mode":0}}]}}],
            "buffers":[{{{buffer}"byteLength":{len}}}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{l0}}},
                           {{"buffer":0,"byteOffset":{idx_off},"byteLength":{l1}}},
                           {{"buffer":0,"byteOffset":{pts_off},"byteLength":{l2}}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":{n0},"type":"VEC3",{mm0}}},
                         {{"bufferView":1,"componentType":5123,"count":{n1},"type":"SCALAR"}},
                         {{"bufferView":2,"componentType":5126,"count":5,"type":"VEC3",{mm2}}}]}}"#,
            len = bin.len(),
            l0 = idx_off,
            l1 = pts_off - idx_off,
            l2 = bin.len() - pts_off,
            n0 = pos.len(),
            n1 = tris.len() * 3,
            mm0 = minmax(&pos),
            mm2 = minmax(&points),
        );
        let world = |p: Vec3| Vec3::new(10.0, 0.0, 0.0) + 2.0 * (p + Vec3::Y);
        let mut want: Vec<Vec3> = pos.iter().map(|&p| world(p)).collect();
        want.extend(points.iter().map(|&p| world(p)));
        (json, bin, want, tris)
    }

    fn assert_close(a: &[Vec3], b: &[Vec3]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((*x - *y).abs().max_element() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn gltf_glb_with_node_transforms_triangles_and_points() {
        let (json, bin, want, tris) = gltf_scene("");
        let g = load_ok("scene.GLB", glb(&json, &bin));
        assert_close(&g.positions, &want);
        assert_eq!(g.triangles, tris);
    }

    #[test]
    fn gltf_json_with_data_uri_and_external_buffer() {
        let (_, bin, want, tris) = gltf_scene("");
        let uri = format!(
            "\"uri\":\"data:application/octet-stream;base64,{}\",",
            base64(&bin)
        );
        let (json_uri, ..) = gltf_scene(&uri);
        let g = load_ok("scene.gltf", &json_uri);
        assert_close(&g.positions, &want);
        assert_eq!(g.triangles, tris);
        // External .bin beside the .gltf (name with a space, percent-encoded).
        let (json_ext, ..) = gltf_scene("\"uri\":\"scene%20data.bin\",");
        let f = tmp("scene.gltf", &json_ext);
        std::fs::write(f.dir.join("scene data.bin"), &bin).unwrap();
        let g = load(&f.path).unwrap();
        assert_close(&g.positions, &want);
    }

    #[test]
    fn gltf_without_position_min_max_is_accepted() {
        let (json, bin, want, _) = gltf_scene("");
        let mut stripped = json.clone();
        while let Some(start) = stripped.find(",\"min\"") {
            let end = start + stripped[start..].find("]}").unwrap() + 1;
            stripped.replace_range(start..end, "");
        }
        assert!(!stripped.contains("min"));
        assert_close(
            &load_ok("nominmax.glb", glb(&stripped, &bin)).positions,
            &want,
        );
    }

    /// Cut and corrupted files must give errors, never panics (debug builds also trap
    /// arithmetic overflow).
    #[test]
    fn damaged_files_never_panic() {
        let (pos, quads) = grid(11);
        let faces: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        let (json, bin, ..) = gltf_scene("");
        let mut obj = String::new();
        for p in &pos {
            let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
        }
        for q in &quads {
            let _ = writeln!(obj, "f {} {}/1 {}//2 -{}", q[0] + 1, q[1] + 1, q[2] + 1, 5);
        }
        let mut be = Bin::new(
            true,
            "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n\
             property list uint short junk\nproperty double y\nproperty double z\n\
             element face 1\nproperty list int int vertex_indices\nend_header\n",
        );
        for i in 0..3 {
            b_vertex(&mut be, i);
        }
        be.i32(3).i32(0).i32(1).i32(2);
        let samples: Vec<(&str, Vec<u8>)> = vec![
            ("a.ply", ply_binary_le(&pos, &faces)),
            ("b.ply", be.out.clone()),
            ("c.ply", ascii_ply_points(&cloud(120)).into_bytes()),
            ("d.glb", glb(&json, &bin)),
            ("e.obj", obj.into_bytes()),
        ];
        fn b_vertex(b: &mut Bin, i: u32) {
            b.f64(i as f64).u32(2).i16(1).i16(2).f64(1.0).f64(2.0);
        }
        let mut rng = SplitMix64(99);
        let dir = tmp_dir();
        for (name, good) in &samples {
            let path = dir.join(name);
            let mut tries: Vec<Vec<u8>> = Vec::new();
            let step = (good.len() / 150).max(1);
            for cut in (0..good.len()).step_by(step) {
                tries.push(good[..cut].to_vec());
            }
            // Digits are counts, offsets and indices in the text formats and the GLB JSON.
            let digits: Vec<usize> = (0..good.len())
                .filter(|&i| good[i].is_ascii_digit())
                .collect();
            for _ in 0..300 {
                let mut bad = good.clone();
                for _ in 0..1 + rng.next_u64() % 4 {
                    let at = (rng.next_u64() % bad.len() as u64) as usize;
                    bad[at] = rng.next_u64() as u8;
                    if let Some(&d) =
                        digits.get((rng.next_u64() % digits.len().max(1) as u64) as usize)
                    {
                        bad[d] = b'0' + (rng.next_u64() % 10) as u8;
                    }
                }
                tries.push(bad);
            }
            for bytes in tries {
                std::fs::write(&path, &bytes).unwrap();
                if let Err(e) = load(&path) {
                    assert!(!e.to_string().contains('\n'));
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn gltf_errors() {
        let (json, bin, ..) = gltf_scene("");
        let file = glb(&json, &bin);
        let m = load_err("cut.glb", &file[..file.len() - 100]);
        assert_err(&m, "truncated binary data");
        // Buffer declares more than the BIN chunk holds.
        let m = load_err("short.glb", glb(&json, &bin[..bin.len() - 60]));
        assert_err(&m, "truncated binary data");
        // An index past the primitive's vertices.
        let mut bad = bin.clone();
        let at = 121 * 12 + 2 * 7;
        bad[at..at + 2].copy_from_slice(&500u16.to_le_bytes());
        let m = load_err("idx.glb", glb(&json, &bad));
        assert_err(&m, "face index 500 is past its 121 vertices");
        let m = load_err(
            "json.gltf",
            "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": 5}",
        );
        assert_err(&m, "invalid glTF");
        let m = load_err("none.glb", glb("{\"asset\":{\"version\":\"2.0\"}}", &[]));
        assert_err(&m, "no vertices");
        let m = load_err("magic.glb", "this is not gltf at all");
        assert_err(&m, "not a glTF file");
    }

    // ----- point lists -----

    #[test]
    fn xyz_separators_comments_headers_counts_extra_columns() {
        let pts = cloud(120);
        let mut ws = String::from("# scanner output\n// more comment\n\n");
        for p in &pts {
            let _ = writeln!(ws, "{}\t{}  {} 0.5 0.5 0.5", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.xyz", &ws).positions, pts);
        let mut csv = String::from("x,y,z,intensity\n");
        for p in &pts {
            let _ = writeln!(csv, "{},{}, {},7", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.CSV", &csv).positions, pts);
        let mut semi = String::from("X;Y;Z\r\n");
        for p in &pts {
            let f = |v: f32| v.to_string().replace('.', ",");
            let _ = write!(semi, "{};{};{};1\r\n", f(p.x), f(p.y), f(p.z));
        }
        assert_eq!(load_ok("a.txt", &semi).positions, pts);
        let mut pts_file = format!("{}\n", pts.len());
        for p in &pts {
            let _ = writeln!(pts_file, "{} {} {} -1024 10 20 30", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.pts", &pts_file).positions, pts);
    }

    #[test]
    fn xyz_errors() {
        let mut s = String::new();
        for p in cloud(150) {
            let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
        }
        let m = load_err("bad.xyz", format!("{s}1.0 2.0 abc\n"));
        assert_err(&m, "line 151: malformed number 'abc'");
        let m = load_err("few.xyz", format!("{s}1.0 2.0\n"));
        assert_err(&m, "line 151: expected x y z, found 2 values");
        let m = load_err("none.csv", "x,y,z\n");
        assert_err(&m, "no points");
    }

    // ----- detection -----

    #[test]
    fn format_sniffed_when_extension_unknown_or_wrong() {
        let pts = cloud(150);
        let ply = ply_binary_le(&pts, &[]);
        assert_eq!(load_ok("scan.dat", &ply).positions, pts);
        assert_eq!(load_ok("scan.obj", &ply).positions, pts);
        assert_eq!(load_ok("SCAN.PLY", &ply).positions, pts);
        assert_eq!(load_ok("scan", ascii_ply_points(&pts)).positions, pts);
        let mut obj = String::from("o x\n");
        for p in &pts {
            let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("scan.txt", &obj).positions, pts);
        assert_eq!(load_ok("scan.ply", &obj).positions, pts);
        let mut xyz = String::new();
        for p in &pts {
            let _ = writeln!(xyz, "{} {} {}", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("scan_no_ext", &xyz).positions, pts);
        assert_eq!(load_ok("scan.obj", &xyz).positions, pts);
        let (json, bin, want, _) = gltf_scene("");
        assert_close(&load_ok("scan.bin", glb(&json, &bin)).positions, &want);
        let m = load_err("scan.bin", [0u8, 159, 146, 150, 1, 2, 3, 255, 254, 7]);
        assert_err(&m, "unknown format: the extension '.bin' is not one of");
        let m = load_err("noext", "hello world\nthis is prose\n");
        assert_err(&m, "unknown format: no file extension");
        let m = load_err("scan.ply", "hello world\n");
        assert_err(&m, "not a PLY file");
    }

    // ----- generic errors and validation -----

    #[test]
    fn unreadable_empty_and_invalid_inputs() {
        let missing = std::env::temp_dir().join("slicerig-io-test-does-not-exist.ply");
        let m = load(&missing).unwrap_err().to_string();
        assert_err(&m, "file not found");
        assert_err(&m, "slicerig-io-test-does-not-exist.ply");
        let dir = tmp_dir();
        let m = load(&dir).unwrap_err().to_string();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(m.contains("directory") || m.contains("cannot read"), "{m}");
        assert_err(&load_err("e.ply", ""), "empty file");
        assert_err(&load_err("e.xyz", " \n\t\n"), "empty file");
        // NaN and Inf.
        let mut pts = cloud(150);
        pts[17].y = f32::NAN;
        let m = load_err("nan.ply", ascii_ply_points(&pts));
        assert_err(&m, "vertex 17 has a NaN coordinate");
        let mut s = String::new();
        for (i, p) in cloud(150).iter().enumerate() {
            if i == 42 {
                s.push_str("1 inf 2\n");
            } else {
                let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
            }
        }
        assert_err(
            &load_err("inf.xyz", s),
            "vertex 42 has an infinite coordinate",
        );
        // Doubles too large for f32 become infinite.
        let mut b = Bin::new(
            false,
            "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty double x\n\
             property double y\nproperty double z\nend_header\n",
        );
        for i in 0..100 {
            b.f64(if i == 3 { 1e300 } else { 1.0 }).f64(0.0).f64(0.0);
        }
        assert_err(
            &load_err("big.ply", &b.out),
            "vertex 3 has an infinite coordinate",
        );
        // Too few points.
        let m = load_err("ten.ply", ascii_ply_points(&cloud(10)));
        assert_err(&m, "only 10 points; a human scan needs at least 100");
        let ok = load_ok("hundred.ply", ascii_ply_points(&cloud(100)));
        assert_eq!(ok.positions.len(), 100);
    }

    #[test]
    fn validate_checks_triangles_and_counts() {
        let p = Path::new("x.ply");
        let mut g = Geometry {
            positions: cloud(100),
            triangles: vec![[0, 1, 2]],
        };
        assert!(validate(p, &g).is_ok());
        g.triangles.push([0, 1, 100]);
        let m = validate(p, &g).unwrap_err().to_string();
        assert_eq!(
            m,
            "x.ply: triangle 1 uses vertex 100, past the 100 vertices"
        );
        let m = validate(p, &Geometry::default()).unwrap_err().to_string();
        assert_eq!(m, "x.ply: no points; a human scan needs at least 100");
        let one = Geometry {
            positions: vec![Vec3::ZERO],
            triangles: vec![],
        };
        assert_err(&validate(p, &one).unwrap_err().to_string(), "only 1 point;");
    }

    // ----- sampling -----

    #[test]
    fn sample_surface_is_deterministic_uniform_and_skips_degenerates() {
        // Two triangles with areas 1 and 3 (in the z = 0 plane), and degenerate ones far away.
        let g = Geometry {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(13.0, 0.0, 0.0),
                Vec3::new(10.0, 2.0, 0.0),
                Vec3::new(100.0, 100.0, 100.0),
                Vec3::new(101.0, 101.0, 101.0),
                Vec3::new(102.0, 102.0, 102.0),
            ],
            triangles: vec![
                [6, 7, 8], // collinear
                [0, 1, 2],
                [6, 6, 6], // a point
                [3, 4, 5],
                [0, 1, 99], // out of range
            ],
        };
        let a = sample_surface(&g, 20_000, 7);
        assert_eq!(a.len(), 20_000);
        assert_eq!(a, sample_surface(&g, 20_000, 7));
        assert_ne!(a, sample_surface(&g, 20_000, 8));
        assert_eq!(sample_surface(&g, 5, 0).len(), 5);
        let mut small = 0usize;
        for p in &a {
            assert_eq!(p.z, 0.0, "degenerate triangle sampled: {p}");
            if p.x < 5.0 {
                assert!(
                    p.x >= 0.0 && p.y >= 0.0 && p.x + p.y / 2.0 <= 1.0 + 1e-5,
                    "{p}"
                );
                small += 1;
            } else {
                let q = *p - Vec3::new(10.0, 0.0, 0.0);
                assert!(
                    q.x >= 0.0 && q.y >= 0.0 && q.x / 3.0 + q.y / 2.0 <= 1.0 + 1e-5,
                    "{p}"
                );
            }
        }
        let frac = small as f64 / a.len() as f64;
        assert!((frac - 0.25).abs() < 0.015, "area weighting off: {frac}");
        // Uniform within a triangle: the mean is the centroid.
        let big: Vec<Vec3> = a.iter().filter(|p| p.x >= 5.0).copied().collect();
        let mean = big.iter().fold(Vec3::ZERO, |s, &p| s + p) / big.len() as f32;
        let centroid = Vec3::new(10.0 + 13.0 + 10.0, 2.0, 0.0) / 3.0;
        assert!((mean - centroid).length() < 0.03, "{mean} vs {centroid}");
        // Nothing to sample.
        assert!(sample_surface(&g, 0, 1).is_empty());
        let cloud_only = Geometry {
            positions: cloud(200),
            triangles: vec![],
        };
        assert!(sample_surface(&cloud_only, 100, 1).is_empty());
    }

    // ----- shared data -----

    const HUMANS: &str = "/work/shared/data/humans";

    fn shared(name: &str) -> Option<PathBuf> {
        let p = Path::new(HUMANS).join(name);
        p.exists().then_some(p)
    }

    #[test]
    fn shared_obj_keeps_file_order_and_round_trips() {
        let Some(path) = shared("male_apose.obj") else {
            return;
        };
        let g = load(&path).unwrap();
        assert_eq!(g.positions.len(), 13_380);
        assert_eq!(g.triangles.len(), 26_756);
        // Positions as the `v` lines list them.
        let text = std::fs::read_to_string(&path).unwrap();
        let v: Vec<Vec3> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f32> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                Vec3::new(c[0], c[1], c[2])
            })
            .collect();
        assert_eq!(g.positions, v);
        // Round trip through binary PLY with faces.
        let faces: Vec<Vec<u32>> = g.triangles.iter().map(|t| t.to_vec()).collect();
        let back = load_ok("male.ply", ply_binary_le(&g.positions, &faces));
        assert_eq!(back.positions, g.positions);
        assert_eq!(back.triangles, g.triangles);
    }

    #[test]
    fn shared_ply_files_load_and_round_trip() {
        let Some(path) = shared("male_apose.ply") else {
            return;
        };
        let g = load(&path).unwrap();
        assert_eq!(g.positions.len(), 30_000);
        assert!(!g.is_mesh());
        // Through ascii PLY, big-endian double PLY, and CSV.
        assert_eq!(
            load_ok("a.ply", ascii_ply_points(&g.positions)).positions,
            g.positions
        );
        let mut b = Bin::new(
            true,
            &format!(
                "ply\nformat binary_big_endian 1.0\nelement vertex {}\nproperty double x\n\
                 property double y\nproperty double z\nend_header\n",
                g.positions.len()
            ),
        );
        for p in &g.positions {
            b.f64(p.x as f64).f64(p.y as f64).f64(p.z as f64);
        }
        assert_eq!(load_ok("be.ply", &b.out).positions, g.positions);
        let mut csv = String::from("x,y,z\n");
        for p in &g.positions {
            let _ = writeln!(csv, "{},{},{}", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.csv", &csv).positions, g.positions);
        let scan = load(&shared("male_apose_scan.ply").unwrap()).unwrap();
        assert_eq!(scan.positions.len(), 115_138);
    }

    #[test]
    fn shared_every_ply_and_obj_loads() {
        let Ok(dir) = std::fs::read_dir(HUMANS) else {
            return;
        };
        let mut n = 0;
        for entry in dir.flatten() {
            let p = entry.path();
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ext == "ply" || ext == "obj" {
                let g = load(&p).unwrap_or_else(|e| panic!("{e}"));
                assert!(g.positions.len() >= MIN_POINTS);
                n += 1;
            }
        }
        assert!(n > 0);
    }

    // ----- timings (cargo test --release -- --ignored --nocapture) -----

    fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> f64 {
        let mut ms: Vec<f64> = (0..runs)
            .map(|_| {
                let t = std::time::Instant::now();
                std::hint::black_box(f());
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        ms[ms.len() / 2]
    }

    #[test]
    #[ignore]
    fn bench_read_timings() {
        let million = cloud(1_000_000);
        let f = tmp("million.ply", ply_binary_le(&million, &[]));
        let bytes = std::fs::read(&f.path).unwrap();
        let load_ms = time(7, || load(&f.path).unwrap());
        let parse_ms = time(7, || ply::parse(&bytes).unwrap());
        println!("1M-point binary LE PLY (xyz+normals, {} MB): load {load_ms:.1} ms, parse from memory {parse_ms:.1} ms", bytes.len() / 1_000_000);
        // The same points through the generic (non-f32/LE) paths, for comparison.
        let mut b = Bin::new(
            true,
            "ply\nformat binary_big_endian 1.0\nelement vertex 1000000\nproperty double x\n\
             property double y\nproperty double z\nend_header\n",
        );
        for p in &million {
            b.f64(p.x as f64).f64(p.y as f64).f64(p.z as f64);
        }
        println!(
            "1M-point binary BE double PLY: parse {:.1} ms",
            time(5, || ply::parse(&b.out).unwrap())
        );
        let mut b = Bin::new(
            false,
            "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\n\
             property float y\nproperty float z\nproperty list uchar float uv\nend_header\n",
        );
        for p in &million {
            b.f32(p.x).f32(p.y).f32(p.z).u8(0);
        }
        println!(
            "1M-point binary LE PLY with a list property (per-record path): parse {:.1} ms",
            time(5, || ply::parse(&b.out).unwrap())
        );
        let ascii = ascii_ply_points(&million);
        println!(
            "1M-point ascii PLY: parse {:.1} ms",
            time(3, || ply::parse(ascii.as_bytes()).unwrap())
        );
        for name in ["male_apose.ply", "male_apose_scan.ply", "male_apose.obj"] {
            if let Some(p) = shared(name) {
                let ms = time(21, || load(&p).unwrap());
                println!("{name}: load {ms:.2} ms");
            }
        }
    }
}
