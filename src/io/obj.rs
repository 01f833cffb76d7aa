//! Wavefront OBJ: `v` and `f` lines. Read by hand rather than with `tobj`, because tobj
//! orders a model's vertices by first use in its faces, while the rig needs them in file
//! order and count.
//!
//! In: the file's text. Out: the vertices in file order and the faces fanned into
//! triangles, or a message.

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
}
