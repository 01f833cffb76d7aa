//! glTF 2.0 through the `gltf` crate's document model. The GLB container and the buffer
//! data are read here, with every offset checked, so a damaged file is an error, not a panic.
//!
//! In: the file's bytes and its folder (for external buffers). Out: the vertices of every
//! triangle and point primitive, placed by its node's world transform, and the triangles
//! (strips and fans too), with their look ([`look`]: colours, UVs, materials), or a message.

use std::borrow::Cow;
use std::path::Path;

use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use gltf::Semantic;

mod clip;
mod look;

pub use clip::parse_clip;

use super::quote;
use crate::geometry::{Appearance, Geometry};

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

/// A .glb's or .gltf's document and its buffers' bytes (external ones read from `dir`).
fn open<'a>(bytes: &'a [u8], dir: Option<&Path>) -> Res<(gltf::Document, Vec<Cow<'a, [u8]>>)> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        split_glb(bytes)?
    } else {
        (bytes, None)
    };
    let doc = document(json)?;
    let buffers = load_buffers(&doc, blob, dir)?;
    Ok((doc, buffers))
}

pub fn parse(bytes: &[u8], dir: Option<&Path>) -> Res<(Geometry, Appearance)> {
    let (doc, buffers) = open(bytes, dir)?;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut look = look::Look::default();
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
            look.vertices(&prim, &buffers, n, &what)?;
            if mode == Mode::Points {
                continue;
            }
            let before = triangles.len();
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
            look.triangles(&prim, triangles.len() - before);
        }
    }
    if positions.is_empty() {
        return Err("no vertices: the glTF file has no triangle or point primitives".to_string());
    }
    let appearance = look.finish(&doc, &buffers, dir, &triangles);
    let geometry = Geometry {
        positions,
        triangles,
    };
    Ok((geometry, appearance))
}

#[cfg(test)]
mod tests {
    use crate::io::load;
    use crate::io::tests::{assert_close, assert_err, glb, gltf_scene, load_err, load_ok, tmp};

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
}
