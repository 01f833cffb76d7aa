//! Tests of `load` and `validate` that span formats (detection, damaged files, the shared
//! scans), and the helpers every reader's tests use: temporary files, small meshes and
//! clouds, and writers for binary PLY and GLB.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;

use super::sample::SplitMix64;
use super::*;

// ----- helpers -----

/// A file in its own temporary directory, removed on drop.
pub(super) struct Tmp {
    pub(super) dir: PathBuf,
    pub(super) path: PathBuf,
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

pub(super) fn tmp(name: &str, bytes: impl AsRef<[u8]>) -> Tmp {
    let dir = tmp_dir();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    Tmp { dir, path }
}

pub(super) fn load_ok(name: &str, bytes: impl AsRef<[u8]>) -> Geometry {
    let f = tmp(name, bytes);
    match load(&f.path) {
        Ok(g) => g,
        Err(e) => panic!("{name}: unexpected error: {e}"),
    }
}

pub(super) fn load_err(name: &str, bytes: impl AsRef<[u8]>) -> String {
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

pub(super) fn assert_err(msg: &str, want: &str) {
    assert!(
        msg.contains(want),
        "error {msg:?} does not mention {want:?}"
    );
}

/// An n×n grid of vertices with a bump, as quads (row-major).
pub(super) fn grid(n: usize) -> (Vec<Vec3>, Vec<[u32; 4]>) {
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

pub(super) fn quads_as_tris(quads: &[[u32; 4]]) -> Vec<[u32; 3]> {
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// A deterministic cloud of `n` points on a helix.
pub(super) fn cloud(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = i as f32 * 0.37;
            Vec3::new(t.cos(), t * 0.05, t.sin() * 0.5)
        })
        .collect()
}

/// Binary writer in either byte order.
pub(super) struct Bin {
    big: bool,
    pub(super) out: Vec<u8>,
}

impl Bin {
    pub(super) fn new(big: bool, header: &str) -> Bin {
        Bin {
            big,
            out: header.as_bytes().to_vec(),
        }
    }
    pub(super) fn put<const N: usize>(&mut self, le: [u8; N], be: [u8; N]) -> &mut Self {
        self.out.extend_from_slice(if self.big { &be } else { &le });
        self
    }
    pub(super) fn f32(&mut self, v: f32) -> &mut Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    pub(super) fn f64(&mut self, v: f64) -> &mut Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    pub(super) fn u8(&mut self, v: u8) -> &mut Self {
        self.out.push(v);
        self
    }
    pub(super) fn i16(&mut self, v: i16) -> &mut Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    pub(super) fn i32(&mut self, v: i32) -> &mut Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    pub(super) fn u32(&mut self, v: u32) -> &mut Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
}

/// Binary PLY: x y z float plus normals, optional faces as `list uchar int`.
pub(super) fn ply_binary_le(pos: &[Vec3], faces: &[Vec<u32>]) -> Vec<u8> {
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

pub(super) fn ascii_ply_points(pos: &[Vec3]) -> String {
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

// ----- glTF -----

pub(super) fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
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

/// A scene: parent node (translate 10,0,0; scale 2) with a child (translate 0,1,0)
/// holding a mesh with an indexed triangle primitive and a point primitive.
pub(super) fn gltf_scene(buffer: &str) -> (String, Vec<u8>, Vec<Vec3>, Vec<[u32; 3]>) {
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

pub(super) fn assert_close(a: &[Vec3], b: &[Vec3]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((*x - *y).abs().max_element() < 1e-5, "{x} vs {y}");
    }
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
                if let Some(&d) = digits.get((rng.next_u64() % digits.len().max(1) as u64) as usize)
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
    // Ordinals name places in the file the same for 0- and 1-based formats.
    let named: Vec<String> = [1, 2, 3, 4, 11, 12, 13, 21, 22, 101, 111, 112, 123]
        .iter()
        .map(|&n| super::ordinal(n))
        .collect();
    assert_eq!(
        named.join(" "),
        "1st 2nd 3rd 4th 11th 12th 13th 21st 22nd 101st 111th 112th 123rd"
    );
    // NaN and Inf.
    let mut pts = cloud(150);
    pts[17].y = f32::NAN;
    let m = load_err("nan.ply", ascii_ply_points(&pts));
    assert_err(&m, "the 18th vertex has a NaN coordinate");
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
        "the 43rd vertex has an infinite coordinate",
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
        "the 4th vertex has an infinite coordinate",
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
        "x.ply: the 2nd triangle uses vertex index 100 (counted from 0), past the 100 vertices"
    );
    let m = validate(p, &Geometry::default()).unwrap_err().to_string();
    assert_eq!(m, "x.ply: no points; a human scan needs at least 100");
    let one = Geometry {
        positions: vec![Vec3::ZERO],
        triangles: vec![],
    };
    assert_err(&validate(p, &one).unwrap_err().to_string(), "only 1 point;");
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
