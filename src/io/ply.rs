//! PLY, ascii and binary in either byte order. The header is read here into elements and
//! their properties, and a plan says where x, y, z and the face indices are; `body` then
//! reads the records that follow.
//!
//! In: the file's bytes. Out: the vertices in file order and the faces fanned into
//! triangles, or a message.

mod body;

use super::{ordinal, quote};
use crate::geometry::{Appearance, Geometry};
use body::{read_ascii, read_binary};

type Res<T> = std::result::Result<T, String>;

/// A point cloud as a binary little-endian PLY (x, y, z as floats), the form this reader
/// takes fastest; for making big test inputs.
pub fn points_bytes(points: &[glam::Vec3]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nend_header\n",
        points.len()
    )
    .into_bytes();
    out.reserve(points.len() * 12);
    for p in points {
        for v in p.to_array() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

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
                "PLY header has no 'end_header' line (truncated, or not a PLY file)".to_string(),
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
                        return Err(format!("unknown PLY format {}", quote(other.unwrap_or(""))))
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
    /// Vertex colour: (property index, the value that means full intensity) for red, green,
    /// blue and optionally alpha; empty when the vertices have no colour.
    color: Vec<(usize, f64)>,
}

/// The vertex colour properties, under the common names: `red green blue [alpha]`,
/// `r g b [a]` or `diffuse_red …`. Integers are scaled by their type's largest value
/// (255 for uchar), floats are taken as 0–1.
fn color_plan(el: &Element) -> Vec<(usize, f64)> {
    let scalar = |name: &str| {
        el.props
            .iter()
            .position(|p| p.name == name)
            .and_then(|i| match el.props[i].kind {
                Kind::Scalar(s) => Some((i, full_scale(s))),
                Kind::List { .. } => None,
            })
    };
    for prefix in ["", "diffuse_"] {
        for names in [["red", "green", "blue", "alpha"], ["r", "g", "b", "a"]] {
            let found: Vec<_> = names[..3]
                .iter()
                .filter_map(|n| scalar(&format!("{prefix}{n}")))
                .collect();
            if found.len() == 3 {
                let alpha = scalar(&format!("{prefix}{}", names[3]));
                return found.into_iter().chain(alpha).collect();
            }
        }
    }
    Vec::new()
}

fn full_scale(s: Scalar) -> f64 {
    match s {
        Scalar::F32 | Scalar::F64 => 1.0,
        Scalar::I16 | Scalar::U16 => 65_535.0,
        _ => 255.0,
    }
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
    let color = color_plan(el);
    Ok(Plan {
        vertex,
        xyz,
        face,
        color,
    })
}

pub fn parse(bytes: &[u8]) -> Res<(Geometry, Appearance)> {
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
    let (geometry, colors) = match header.encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(body)
                .map_err(|_| "ascii PLY data contains bytes that are not text".to_string())?;
            read_ascii(&header.elements, &plan, text)
        }
        Encoding::Binary { big } => read_binary(&header.elements, &plan, body, big),
    }?;
    let appearance = Appearance {
        colors,
        ..Default::default()
    };
    Ok((geometry, appearance))
}

/// Checks and converts one face index.
fn face_index(raw: i64, face: usize, nverts: usize) -> Res<u32> {
    if raw < 0 {
        return Err(format!(
            "the {} face has a negative vertex index {raw}",
            ordinal(face + 1)
        ));
    }
    if raw as u64 >= nverts as u64 {
        return Err(format!(
            "the {} face uses vertex index {raw}, past the {nverts} vertices",
            ordinal(face + 1)
        ));
    }
    Ok(raw as u32)
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;

    use glam::Vec3;

    use crate::io::tests::{
        ascii_ply_points, assert_err, cloud, grid, load_err, load_ok, ply_binary_le, quads_as_tris,
        Bin,
    };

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
        assert_err(&m, "the 151st vertex of 200");
        // Truncated inside the faces.
        let (gpos, quads) = grid(11);
        let faces: Vec<Vec<u32>> = quads.iter().map(|q| q.to_vec()).collect();
        let full = ply_binary_le(&gpos, &faces);
        let m = load_err("cut.ply", &full[..full.len() - 3]);
        assert_err(&m, "truncated binary data");
        assert_err(&m, "the 100th face of 100");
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
        assert_err(
            &m,
            "malformed number '2,5' in the 18th vertex, property 'y'",
        );
        // Face index past the vertex count, ascii and binary; negative index.
        let mut text = ascii_ply_points(&pts).replacen(
            "end_header",
            "element face 2\nproperty list uchar int vertex_indices\nend_header",
            1,
        );
        text.push_str("3 0 1 2\n3 0 1 200\n");
        let m = load_err("idx.ply", &text);
        assert_err(
            &m,
            "the 2nd face uses vertex index 200, past the 200 vertices",
        );
        let m = load_err("neg.ply", text.replace("3 0 1 200", "3 0 -1 2"));
        assert_err(&m, "the 2nd face has a negative vertex index -1");
        let mut bad_faces = faces.clone();
        bad_faces[3][2] = 5000;
        let m = load_err("idx_bin.ply", ply_binary_le(&gpos, &bad_faces));
        assert_err(
            &m,
            "the 4th face uses vertex index 5000, past the 121 vertices",
        );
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

    #[test]
    fn ply_vertex_colours_under_their_common_names() {
        let ascii = |props: &str, rows: &str| {
            let header = format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\n{props}element face 1\nproperty list uchar int vertex_indices\n\
                 end_header\n{rows}3 0 1 2\n"
            );
            let (_, look) = super::parse(header.as_bytes()).expect("parses");
            look.colors
        };
        let rows = "0 0 0 255 0 51 128\n1 0 0 0 255 0 255\n0 1 0 0 0 255 0\n";
        let props =
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
        let c = ascii(props, rows).expect("colours");
        assert_eq!(c[0][0], 1.0);
        assert!((c[0][2] - 0.0331048).abs() < 1e-5);
        assert!((c[0][3] - 128.0 / 255.0).abs() < 1e-6);
        assert_eq!(c[1], [0.0, 1.0, 0.0, 1.0]);
        let floats = "0 0 0 1 0 0\n1 0 0 0 0.5 0\n0 1 0 0 0 1\n";
        let props = "property float diffuse_red\nproperty float diffuse_green\nproperty float diffuse_blue\n";
        let c = ascii(props, floats).expect("colours");
        assert!((c[1][1] - 0.2140411).abs() < 1e-5 && c[1][3] == 1.0);
        let props = "property float r\nproperty float g\nproperty float b\n";
        assert!(ascii(props, floats).is_some());
        let props = "property float nx\nproperty float ny\nproperty float nz\n";
        assert!(ascii(props, floats).is_none());
    }
}
