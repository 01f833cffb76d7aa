//! What the scan has is kept (issue #14, item 1): vertex colours from PLY and OBJ become
//! COLOR_0; an OBJ's UVs and MTL texture become TEXCOORD_0 and an embedded image, with the
//! map from output to input vertices; a missing texture is one warning, and the rig is
//! still written. Every glb is read back with the `gltf` crate.

mod common;
use common::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slicerig-look-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `slicerig rig INPUT -o OUT --frame input`; returns stderr, panicking on failure.
fn rig(input: &Path, out: &Path) -> String {
    rig_with(input, out, &[])
}

fn rig_with(input: &Path, out: &Path, extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_slicerig"))
        .arg("rig")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(["--frame", "input", "--force"])
        .args(extra)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "rig {} failed: {err}", input.display());
    err
}

/// The sample mesh's vertices and faces (1-based, as written).
fn sample_mesh() -> (Vec<[f32; 3]>, Vec<Vec<u32>>) {
    let text = std::fs::read_to_string(samples().join("mesh.obj")).expect("sample");
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut t = line.split_ascii_whitespace();
        match t.next() {
            Some("v") => {
                let c: Vec<f32> = t.map(|x| x.parse().expect("number")).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => f.push(
                t.map(|x| x.split('/').next().unwrap_or("0").parse().expect("index"))
                    .collect(),
            ),
            _ => {}
        }
    }
    (v, f)
}

/// A colour per vertex that varies over the body: 8-bit sRGB.
fn colour_of(i: usize) -> [u8; 3] {
    [
        (i * 7 % 256) as u8,
        (i * 13 % 256) as u8,
        (255 - i % 256) as u8,
    ]
}

fn srgb(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

struct Read {
    doc: gltf::Document,
    /// The glb's one buffer: its binary chunk.
    buffers: Vec<Vec<u8>>,
}

impl Read {
    fn open(path: &Path) -> Read {
        let bytes = std::fs::read(path).expect("read the glb");
        let g = gltf::Gltf::from_slice(&bytes).expect("the glb reads back");
        let blob = g.blob.clone().expect("a binary chunk");
        Read {
            doc: g.document,
            buffers: vec![blob],
        }
    }
    fn primitive(&self) -> gltf::Primitive<'_> {
        self.doc
            .meshes()
            .next()
            .expect("mesh")
            .primitives()
            .next()
            .expect("primitive")
    }
    fn colours(&self) -> Vec<[f32; 4]> {
        let p = self.primitive();
        let r = p.reader(|b| Some(&self.buffers[b.index()]));
        r.read_colors(0).expect("COLOR_0").into_rgba_f32().collect()
    }
    fn count(&self) -> usize {
        self.positions().len()
    }
    fn positions(&self) -> Vec<[f32; 3]> {
        let p = self.primitive();
        let r = p.reader(|b| Some(&self.buffers[b.index()]));
        r.read_positions().expect("positions").collect()
    }
}

fn assert_colours(read: &Read, n: usize) {
    let got = read.colours();
    assert_eq!(got.len(), n);
    for (i, c) in got.iter().enumerate() {
        let want = colour_of(i).map(|b| srgb(f32::from(b) / 255.0));
        for k in 0..3 {
            assert!(
                (c[k] - want[k]).abs() < 1e-5,
                "vertex {i}: {c:?} vs {want:?}"
            );
        }
        assert_eq!(c[3], 1.0);
    }
    let m = read.primitive().material();
    assert_eq!(m.pbr_metallic_roughness().base_color_factor(), [1.0; 4]);
}

#[test]
fn a_coloured_ply_gives_color_0() {
    let (v, f) = sample_mesh();
    let d = tmpdir("ply");
    let mut head = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        v.len(),
        f.len()
    )
    .into_bytes();
    for (i, p) in v.iter().enumerate() {
        p.iter().for_each(|c| head.extend(c.to_le_bytes()));
        head.extend(colour_of(i));
    }
    for face in &f {
        head.push(face.len() as u8);
        face.iter()
            .for_each(|&k| head.extend((k as i32 - 1).to_le_bytes()));
    }
    let input = d.join("coloured.ply");
    std::fs::write(&input, head).expect("write");
    let out = d.join("coloured.glb");
    rig(&input, &out);
    assert_colours(&Read::open(&out), v.len());
    // The glb read back as input keeps its (already linear) COLOR_0.
    let again = d.join("again.glb");
    rig(&out, &again);
    assert_colours(&Read::open(&again), v.len());

    // The sample scan as a coloured point cloud, kept as points: a POINTS primitive
    // with the colours.
    let input = coloured_sample_cloud(&d, colour_of);
    let out = d.join("cloud.glb");
    rig_with(&input, &out, &["--surface", "points"]);
    let read = Read::open(&out);
    assert_eq!(read.primitive().mode(), gltf::mesh::Mode::Points);
    assert_colours(&read, read.count());
    assert_eq!(read.count(), 115_138);
    let _ = std::fs::remove_dir_all(&d);
}

/// The sample scan's points: its binary PLY body, 12 bytes (x, y, z as f32) each.
fn sample_scan_points() -> Vec<[u8; 12]> {
    let scan = std::fs::read(samples().join("scan.ply")).expect("sample scan");
    let end = b"end_header\n";
    let body = scan
        .windows(end.len())
        .position(|w| w == end)
        .expect("header")
        + end.len();
    scan[body..]
        .chunks_exact(12)
        .map(|c| c.try_into().expect("12 bytes"))
        .collect()
}

/// The sample scan written as a PLY cloud with `colour(i)` for point i, in `d`.
fn coloured_sample_cloud(d: &Path, colour: impl Fn(usize) -> [u8; 3]) -> std::path::PathBuf {
    let points = sample_scan_points();
    let mut cloud = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar r\nproperty uchar g\n\
         property uchar b\nend_header\n",
        points.len()
    )
    .into_bytes();
    for (i, p) in points.iter().enumerate() {
        cloud.extend_from_slice(p);
        cloud.extend(colour(i));
    }
    let input = d.join("cloud.ply");
    std::fs::write(&input, cloud).expect("write");
    input
}

/// #16: a coloured cloud's surface carries the colours over: each vertex takes its
/// nearest points' colour. The cloud is coloured by height (red from 0 at the feet to
/// 255 at the head), so every vertex's red must match its own height.
#[test]
fn a_coloured_cloud_gives_a_coloured_surface() {
    let d = tmpdir("surface");
    let heights: Vec<f32> = sample_scan_points()
        .iter()
        .map(|p| f32::from_le_bytes([p[4], p[5], p[6], p[7]]))
        .collect();
    let (lo, hi) = heights
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    let level = |y: f32| ((y - lo) / (hi - lo)).clamp(0.0, 1.0);
    let input = coloured_sample_cloud(&d, |i| [(level(heights[i]) * 255.0) as u8, 128, 0]);
    let out = d.join("surface.glb");
    rig(&input, &out);
    let read = Read::open(&out);
    assert_eq!(read.primitive().mode(), gltf::mesh::Mode::Triangles);
    let (pos, col) = (read.positions(), read.colours());
    assert_eq!(col.len(), pos.len());
    let off = pos
        .iter()
        .zip(&col)
        .filter(|(p, c)| (c[0] - srgb(level(p[1]))).abs() > 0.08)
        .count();
    assert!(
        off * 100 <= pos.len(),
        "{off} of {} vertices off their height's colour",
        pos.len()
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_coloured_obj_gives_color_0_in_bytes_or_fractions() {
    let (v, f) = sample_mesh();
    let d = tmpdir("obj");
    for bytes in [true, false] {
        let mut s = String::new();
        for (i, p) in v.iter().enumerate() {
            let c = colour_of(i);
            if bytes {
                let _ = writeln!(s, "v {} {} {} {} {} {}", p[0], p[1], p[2], c[0], c[1], c[2]);
            } else {
                let [r, g, b] = c.map(|x| f32::from(x) / 255.0);
                let _ = writeln!(s, "v {} {} {} {r} {g} {b}", p[0], p[1], p[2]);
            }
        }
        for face in &f {
            let idx: Vec<String> = face.iter().map(u32::to_string).collect();
            let _ = writeln!(s, "f {}", idx.join(" "));
        }
        let input = d.join(format!("coloured_{bytes}.obj"));
        std::fs::write(&input, s).expect("write");
        let out = d.join(format!("coloured_{bytes}.glb"));
        rig(&input, &out);
        assert_colours(&Read::open(&out), v.len());
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The textured sample's `v` count and its face corners as (vertex, glTF uv), 0-based.
fn textured_corners() -> (usize, Vec<(usize, [f32; 2])>) {
    let text = std::fs::read_to_string(samples().join("textured.obj")).expect("sample");
    let (mut nv, mut vt, mut corners) = (0, Vec::new(), Vec::new());
    for line in text.lines() {
        let mut t = line.split_ascii_whitespace();
        match t.next() {
            Some("v") => nv += 1,
            Some("vt") => {
                let c: Vec<f32> = t.map(|x| x.parse().expect("number")).collect();
                vt.push([c[0], 1.0 - c[1]]);
            }
            Some("f") => {
                for c in t {
                    let mut k = c.split('/').map(|x| x.parse::<usize>().expect("index"));
                    let (a, b) = (k.next().expect("v"), k.next().expect("vt"));
                    corners.push((a - 1, vt[b - 1]));
                }
            }
            _ => {}
        }
    }
    (nv, corners)
}

#[test]
fn an_obj_with_uvs_and_a_texture_keeps_both_and_maps_back() {
    let d = tmpdir("tex");
    let out = d.join("textured.glb");
    let err = rig(&samples().join("textured.obj"), &out);
    assert!(!err.contains("slicerig: warning"), "{err}");
    let read = Read::open(&out);
    let prim = read.primitive();
    let r = prim.reader(|b| Some(&read.buffers[b.index()]));
    let uvs: Vec<[f32; 2]> = r
        .read_tex_coords(0)
        .expect("TEXCOORD_0")
        .into_f32()
        .collect();
    let joints: Vec<[u16; 4]> = r.read_joints(0).expect("joints").into_u16().collect();
    let weights: Vec<[f32; 4]> = r.read_weights(0).expect("weights").into_f32().collect();
    let n_out = read.count();
    assert_eq!(uvs.len(), n_out);

    // The map back to the input's vertices: identity first, then the seam copies.
    let mesh = read.doc.meshes().next().expect("mesh");
    let extras: serde_json::Value =
        serde_json::from_str(mesh.extras().as_ref().expect("mesh extras").get()).expect("json");
    let map: Vec<usize> = serde_json::from_value(extras["input_vertex"].clone()).expect("map");
    let (nv, corners) = textured_corners();
    assert_eq!(map.len(), n_out);
    assert!(n_out > nv, "the sample's UV seams split vertices");
    assert!(map[..nv].iter().enumerate().all(|(i, &v)| i == v));
    assert!(map.iter().all(|&v| v < nv));
    for (k, &v) in map.iter().enumerate() {
        assert_eq!(joints[k], joints[v], "copy {k} of {v} keeps its joints");
        assert_eq!(weights[k], weights[v], "copy {k} of {v} keeps its weights");
    }
    // Every face corner of the file finds an output vertex of its vertex with its UV.
    let mut by_input: Vec<Vec<usize>> = vec![Vec::new(); nv];
    for (k, &v) in map.iter().enumerate() {
        by_input[v].push(k);
    }
    for (v, uv) in corners {
        let close =
            |k: &usize| (uvs[*k][0] - uv[0]).abs() < 1e-6 && (uvs[*k][1] - uv[1]).abs() < 1e-6;
        assert!(
            by_input[v].iter().any(close),
            "vertex {v} has no copy with uv {uv:?}"
        );
    }

    // The material's image is the PNG, embedded byte for byte.
    let info = prim
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .expect("texture");
    assert_eq!(info.tex_coord(), 0);
    let gltf::image::Source::View { view, mime_type } = info.texture().source().source() else {
        panic!("the image is not in the binary chunk");
    };
    assert_eq!(mime_type, "image/png");
    let bin = &read.buffers[view.buffer().index()];
    let png = std::fs::read(samples().join("textured.png")).expect("png");
    assert_eq!(&bin[view.offset()..view.offset() + view.length()], &png[..]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_missing_texture_warns_once_and_the_rig_is_still_written() {
    let d = tmpdir("missing");
    for f in ["textured.obj", "textured.mtl"] {
        std::fs::copy(samples().join(f), d.join(f)).expect("copy");
    }
    let out = d.join("grey.glb");
    let err = rig(&d.join("textured.obj"), &out);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("slicerig: warning"))
        .collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("textured.png"), "{err}");
    let read = Read::open(&out);
    let m = read.primitive().material();
    assert!(m.pbr_metallic_roughness().base_color_texture().is_none());
    assert_eq!(
        m.pbr_metallic_roughness().base_color_factor(),
        [0.8, 0.8, 0.8, 1.0]
    );
    assert_eq!(read.doc.images().count(), 0);

    // batch: the warning goes into the report line.
    let out_dir = d.join("batch");
    let o = Command::new(env!("CARGO_BIN_EXE_slicerig"))
        .args(["batch"])
        .arg(d.join("textured.obj"))
        .arg("-o")
        .arg(&out_dir)
        .output()
        .expect("run batch");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out_dir.join("report.jsonl")).expect("report");
    let line: serde_json::Value =
        serde_json::from_str(report.lines().next().expect("a line")).expect("json");
    assert_eq!(line["status"], "ok");
    let warnings = line["warnings"].as_array().expect("warnings");
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0]
        .as_str()
        .is_some_and(|w| w.contains("textured.png")));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_textured_glb_input_keeps_its_uvs_and_image() {
    let d = tmpdir("glb");
    let first = d.join("first.glb");
    rig(&samples().join("textured.obj"), &first);
    let second = d.join("second.glb");
    rig(&first, &second);
    let (a, b) = (Read::open(&first), Read::open(&second));
    assert_eq!(a.count(), b.count());
    let uv = |r: &Read| -> Vec<[f32; 2]> {
        let p = r.primitive();
        let rd = p.reader(|x| Some(&r.buffers[x.index()]));
        rd.read_tex_coords(0).expect("uvs").into_f32().collect()
    };
    assert_eq!(uv(&a), uv(&b));
    assert_eq!(b.doc.images().count(), 1);
    assert!(b
        .primitive()
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .is_some());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn inspect_tells_what_of_the_look_is_kept() {
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_slicerig"))
            .args(args)
            .output()
            .expect("run");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let textured = samples().join("textured.obj");
    let textured = textured.to_string_lossy();
    let text = run(&["inspect", &textured]);
    let look = text.lines().find(|l| l.starts_with("look")).unwrap_or("");
    assert!(look.contains("UVs, 1 material (image/png)"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&run(&["inspect", &textured, "--json"])).expect("json");
    assert_eq!(json["look"]["uvs"], true);
    assert_eq!(json["look"]["vertex_colours"], false);
    assert_eq!(json["look"]["materials"][0]["texture"], "image/png");
    // A plain scan has nothing to keep, and says so.
    let plain = samples().join("scan.ply");
    let text = run(&["inspect", &plain.to_string_lossy()]);
    assert!(text.contains("look        none"), "{text}");
}
