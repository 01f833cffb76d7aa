//! Wavefront OBJ: `v` and `f` lines. Read by hand rather than with `tobj`, because tobj
//! orders a model's vertices by first use in its faces, while the rig needs them in file
//! order and count.
//!
//! In: the file's text. Out: the vertices in file order and the faces fanned into
//! triangles, with what the file says of its look (vertex colours `v x y z r g b`, `vt`
//! coordinates per face corner, `mtllib` and `usemtl` names), or a message.

use super::{push_fan, quote};
use crate::geometry::{srgb_to_linear, Geometry};
use glam::Vec3;

type Res<T> = std::result::Result<T, String>;

/// An OBJ file as read: the geometry, and what it says about its look (the material
/// libraries are only named here; [`super::mtl`] reads them).
#[derive(Default)]
pub struct ObjScan {
    pub geometry: Geometry,
    /// Linear RGBA per vertex, when some `v` line has a colour (`v x y z r g b`).
    pub colors: Option<Vec<[f32; 4]>>,
    /// `vt` lines, in glTF's convention (v flipped).
    pub uvs: Vec<[f32; 2]>,
    /// Per triangle, the `vt` of each corner; empty when no face names one.
    pub uv_triangles: Vec<[u32; 3]>,
    pub mtllibs: Vec<String>,
    /// Materials in order of first `usemtl`, and each triangle's index into them.
    pub material_names: Vec<String>,
    pub triangle_material: Vec<u32>,
}

/// A corner without a `vt` (while other corners have one).
const NO_UV: u32 = u32::MAX;

#[derive(Default)]
struct Reader {
    scan: ObjScan,
    /// Colour as written, per vertex (None: the line has none), scaled at the end.
    raw_colors: Vec<Option<[f32; 3]>>,
    poly: Vec<u32>,
    poly_uv: Vec<u32>,
    any_uv: bool,
    material: Option<u32>,
    /// Faces that refer to vertices defined later: (line, largest index) to check at the end.
    forward: Vec<(usize, u64)>,
}

pub fn parse(text: &str) -> Res<ObjScan> {
    let mut rd = Reader::default();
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
            Some("v") => rd.vertex(lineno, tok)?,
            Some("vt") => rd.texcoord(tok),
            Some("f") => rd.face(lineno, tok)?,
            Some("usemtl") => rd.use_material(tok.collect::<Vec<_>>().join(" ")),
            Some("mtllib") => rd.scan.mtllibs.extend(tok.map(str::to_string)),
            _ => {}
        }
    }
    rd.finish()
}

impl Reader {
    fn vertex<'a>(&mut self, lineno: usize, mut tok: impl Iterator<Item = &'a str>) -> Res<()> {
        let mut xyz = [0f32; 3];
        for (k, slot) in xyz.iter_mut().enumerate() {
            let t = tok
                .next()
                .ok_or_else(|| format!("line {lineno}: a vertex needs 3 coordinates, found {k}"))?;
            *slot = t
                .parse::<f32>()
                .map_err(|_| format!("line {lineno}: malformed number {} in a vertex", quote(t)))?;
        }
        self.scan.geometry.positions.push(Vec3::from_array(xyz));
        // `v x y z r g b`: a colour; `v x y z w` is a weight, not a colour.
        let rest: Vec<f32> = tok.map_while(|t| t.parse::<f32>().ok()).collect();
        let colour = (rest.len() >= 3 && rest[..3].iter().all(|c| c.is_finite()))
            .then(|| [rest[0], rest[1], rest[2]]);
        self.raw_colors.push(colour);
        Ok(())
    }

    fn texcoord<'a>(&mut self, mut tok: impl Iterator<Item = &'a str>) {
        let mut uv = [0f32; 2];
        for slot in &mut uv {
            *slot = tok
                .next()
                .and_then(|t| t.parse::<f32>().ok())
                .filter(|c| c.is_finite())
                .unwrap_or(0.0);
        }
        self.scan.uvs.push([uv[0], 1.0 - uv[1]]);
    }

    fn use_material(&mut self, name: String) {
        let names = &mut self.scan.material_names;
        let k = names.iter().position(|n| *n == name).unwrap_or_else(|| {
            names.push(name);
            names.len() - 1
        });
        self.material = Some(k as u32);
    }

    fn face<'a>(&mut self, lineno: usize, tok: impl Iterator<Item = &'a str>) -> Res<()> {
        self.poly.clear();
        self.poly_uv.clear();
        let defined = self.scan.geometry.positions.len() as i64;
        for t in tok {
            let mut parts = t.split('/');
            let head = parts.next().unwrap_or_default();
            let idx = head
                .parse::<i64>()
                .map_err(|_| format!("line {lineno}: malformed face index {}", quote(t)))?;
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
            let resolved = u32::try_from(resolved)
                .map_err(|_| format!("line {lineno}: face index {idx} is past the vertices"))?;
            if i64::from(resolved) >= defined {
                self.forward.push((lineno, u64::from(resolved)));
            }
            self.poly.push(resolved);
            let uv = self.uv_index(parts.next());
            self.poly_uv.push(uv);
        }
        let before = self.scan.geometry.triangles.len();
        push_fan(&self.poly, &mut self.scan.geometry.triangles);
        push_fan(&self.poly_uv, &mut self.scan.uv_triangles);
        let added = self.scan.geometry.triangles.len() - before;
        let m = self.material.unwrap_or(0);
        self.scan
            .triangle_material
            .extend(std::iter::repeat_n(m, added));
        Ok(())
    }

    /// The `vt` of a corner (1-based or negative in the file), or [`NO_UV`].
    fn uv_index(&mut self, field: Option<&str>) -> u32 {
        let n = self.scan.uvs.len() as i64;
        let Some(i) = field.and_then(|f| f.parse::<i64>().ok()) else {
            return NO_UV;
        };
        let resolved = if i > 0 { i - 1 } else { n + i };
        match u32::try_from(resolved) {
            Ok(k) if resolved < n => {
                self.any_uv = true;
                k
            }
            _ => NO_UV,
        }
    }

    fn finish(mut self) -> Res<ObjScan> {
        let n = self.scan.geometry.positions.len() as u64;
        if let Some(&(lineno, idx)) = self.forward.iter().find(|&&(_, idx)| idx >= n) {
            return Err(format!(
                "line {lineno}: face index {} is past the {n} vertices",
                idx + 1
            ));
        }
        if n == 0 {
            return Err("no vertices: the OBJ file has no 'v' lines".to_string());
        }
        let scan = &mut self.scan;
        if self.any_uv {
            // Corners without a `vt` share one extra coordinate at the image's corner.
            let spare = scan.uvs.len() as u32;
            let mut used_spare = false;
            for c in scan.uv_triangles.iter_mut().flatten() {
                if *c == NO_UV {
                    *c = spare;
                    used_spare = true;
                }
            }
            if used_spare {
                scan.uvs.push([0.0, 1.0]);
            }
        } else {
            scan.uvs.clear();
            scan.uv_triangles.clear();
        }
        if scan.material_names.is_empty() {
            scan.triangle_material.clear();
        }
        scan.colors = vertex_colours(&self.raw_colors);
        Ok(self.scan)
    }
}

/// The vertex colours, when any vertex has one: 0–1, or 0–255 when any value exceeds 1,
/// read as sRGB and made linear; vertices without a colour are white.
fn vertex_colours(raw: &[Option<[f32; 3]>]) -> Option<Vec<[f32; 4]>> {
    if raw.iter().all(Option::is_none) {
        return None;
    }
    let bytes = raw.iter().flatten().flatten().any(|&c| c > 1.0);
    let scale = if bytes { 255.0 } else { 1.0 };
    Some(
        raw.iter()
            .map(|c| match c {
                Some(rgb) => {
                    let [r, g, b] = rgb.map(|c| srgb_to_linear(c / scale));
                    [r, g, b, 1.0]
                }
                None => [1.0; 4],
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;

    use glam::Vec3;

    use crate::io::tests::{assert_err, cloud, grid, load_err, load_ok, quads_as_tris};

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

    #[test]
    fn obj_colours_uv_corners_and_materials() {
        use super::parse;
        let text = "mtllib a.mtl b.mtl\nv 0 0 0 255 0 0\nv 1 0 0\nv 0 1 0 0 128 255\nv 1 1 0 1\n\
                    vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nusemtl one\nf 1/1 2/2 3/3\n\
                    usemtl two\nf 2/-3/1 4/-1 3/3 1\nusemtl one\nf 1/1 2/2 3/3\n";
        let s = parse(text).expect("parses");
        assert_eq!(s.mtllibs, ["a.mtl", "b.mtl"]);
        assert_eq!(s.material_names, ["one", "two"]);
        assert_eq!(s.triangle_material, [0, 1, 1, 0]);
        // v is flipped to glTF's convention; the corner without a vt takes a spare one.
        assert_eq!(s.uvs[..4], [[0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(s.uvs.len(), 5);
        assert_eq!(s.uv_triangles, [[0, 1, 2], [1, 3, 2], [1, 2, 4], [0, 1, 2]]);
        // 0-255 colours (one exceeds 1), sRGB to linear; uncoloured vertices are white; a
        // single fourth number is a weight, not a colour.
        let c = s.colors.expect("colours");
        assert_eq!(c[0], [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(c[1], [1.0; 4]);
        assert!((c[2][1] - 0.2158605).abs() < 1e-5 && c[2][2] == 1.0);
        assert_eq!(c[3], [1.0; 4]);
        let plain = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("parses");
        assert!(plain.colors.is_none() && plain.uv_triangles.is_empty());
        assert!(plain.uvs.is_empty() && plain.triangle_material.is_empty());
    }
}
