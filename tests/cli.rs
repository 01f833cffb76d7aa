//! The command line as a user meets it: bad input gets one clear line and exit 2,
//! outputs are never partial, inputs and existing files are never overwritten.

mod cli_messages;
mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_slicerig")
}

fn tmpdir(name: &str) -> PathBuf {
    // The process id keeps two checkouts testing at once out of each other's way.
    let d = std::env::temp_dir().join(format!("slicerig-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `slicerig rig INPUT -o OUT`; returns (exit code, stderr).
fn rig(input: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let o = Command::new(bin())
        .arg("rig")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .expect("run");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn write_ply_xyz(path: &Path, pts: &[[f32; 3]]) {
    let mut data = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        pts.len()
    )
    .into_bytes();
    for p in pts {
        for c in p {
            data.extend_from_slice(&c.to_le_bytes());
        }
    }
    std::fs::write(path, data).expect("write");
}

fn lcg(seed: &mut u64) -> f32 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 40) as f32) / ((1u64 << 24) as f32)
}

#[test]
fn bad_inputs_get_one_line_exit_2_and_no_output() {
    let d = tmpdir("bad");
    let mut s = 7u64;
    let sphere: Vec<[f32; 3]> = (0..5000)
        .map(|_| {
            let v = glam::Vec3::new(lcg(&mut s) - 0.5, lcg(&mut s) - 0.5, lcg(&mut s) - 0.5)
                .normalize_or(glam::Vec3::X);
            v.to_array()
        })
        .collect();
    let boxed: Vec<[f32; 3]> = (0..5000)
        .map(|i| {
            let mut p = [lcg(&mut s) * 0.4, lcg(&mut s) * 0.6, lcg(&mut s) * 0.3];
            p[i % 3] = if lcg(&mut s) < 0.5 {
                0.0
            } else {
                [0.4, 0.6, 0.3][i % 3]
            };
            p
        })
        .collect();
    let plane: Vec<[f32; 3]> = (0..2000).map(|_| [lcg(&mut s), lcg(&mut s), 0.0]).collect();
    let line: Vec<[f32; 3]> = (0..2000).map(|_| [lcg(&mut s); 3]).collect();
    let ten: Vec<[f32; 3]> = (0..10).map(|i| [i as f32, 0.5, 1.0]).collect();
    let mut nan = sphere.clone();
    nan[17][1] = f32::NAN;
    let mut inf = sphere.clone();
    inf[3][0] = f32::INFINITY;
    write_ply_xyz(&d.join("sphere.ply"), &sphere);
    write_ply_xyz(&d.join("box.ply"), &boxed);
    write_ply_xyz(&d.join("plane.ply"), &plane);
    write_ply_xyz(&d.join("line.ply"), &line);
    write_ply_xyz(&d.join("ten.ply"), &ten);
    write_ply_xyz(&d.join("nan.ply"), &nan);
    write_ply_xyz(&d.join("inf.ply"), &inf);
    std::fs::write(d.join("empty.ply"), b"").expect("write");
    std::fs::write(
        d.join("header_only.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
    )
    .expect("write");
    let full = std::fs::read(samples().join("scan.ply")).expect("sample");
    std::fs::write(d.join("truncated.ply"), &full[..full.len() / 2]).expect("write");
    std::fs::write(d.join("notes.txt"), b"hello, this is not a scan\n").expect("write");
    std::fs::write(
        d.join("faces_past.obj"),
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    )
    .expect("write");
    // Found by fuzzing: an element with no properties and a huge count (it hung).
    let mut hang = String::from("ply\nformat ascii 1.0\nelement vertex 200\nproperty float x\nproperty float y\nproperty float z\nelement junk 9999999999999999\nend_header\n");
    for i in 0..200 {
        hang.push_str(&format!("{} {} 0\n", i % 10, i / 10));
    }
    std::fs::write(d.join("hang.ply"), hang).expect("write");
    // Found by fuzzing: finite coordinates whose extent overflows f32.
    let huge: Vec<[f32; 3]> = sphere
        .iter()
        .map(|p| [p[0] * 3e38, p[1] * 3e38, p[2] * 3e38])
        .collect();
    write_ply_xyz(&d.join("huge.ply"), &huge);
    // A cube filled with random points, and a cube's faces: thousands of points share
    // each face's coordinate (that made the k-d tree of kiddo 4 panic in the weights).
    let cube: Vec<[f32; 3]> = (0..20_000)
        .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
        .collect();
    let faces: Vec<[f32; 3]> = (0..20_000)
        .map(|i| {
            let mut p = [lcg(&mut s), lcg(&mut s), lcg(&mut s)];
            p[i % 3] = if lcg(&mut s) < 0.5 { 0.0 } else { 1.0 };
            p
        })
        .collect();
    write_ply_xyz(&d.join("cube.ply"), &cube);
    write_ply_xyz(&d.join("cube_faces.ply"), &faces);
    let cases = [
        ("missing.ply", "not found"),
        ("empty.ply", "empty"),
        ("header_only.ply", ""),
        ("truncated.ply", ""),
        ("notes.txt", ""),
        ("faces_past.obj", ""),
        ("nan.ply", "NaN"),
        ("inf.ply", "infinite"),
        ("ten.ply", "10 points"),
        ("plane.ply", "plane"),
        ("line.ply", "line"),
        ("sphere.ply", ""),
        ("box.ply", ""),
        ("hang.ply", "plane"),
        ("huge.ply", "too large"),
        ("cube.ply", "human"),
        ("cube_faces.ply", ""),
    ];
    for (file, needle) in cases {
        let input = d.join(file);
        let out = d.join(format!("{file}.glb"));
        let (code, err) = rig(&input, &out, &[]);
        assert_eq!(code, 2, "{file}: exit {code}, stderr {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{file}: not one line: {err}");
        assert!(
            err.contains(file),
            "{file}: the message does not name the file: {err}"
        );
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{file}: {err}"
        );
        assert!(!out.exists(), "{file}: an output was written");
        let leftovers: Vec<_> = std::fs::read_dir(&d)
            .expect("dir")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "{file}: temporary files left");
    }
}

fn read_xyz(path: &Path) -> Vec<[f32; 3]> {
    slicerig::io::load(path)
        .expect("sample")
        .positions
        .iter()
        .map(|p| p.to_array())
        .collect()
}

#[test]
fn unusual_but_valid_inputs_are_rigged_and_two_people_are_refused() {
    let d = tmpdir("valid");
    let scan = read_xyz(&samples().join("scan.ply"));
    // Upside down (a half turn about z): still a person, head down.
    let flipped: Vec<[f32; 3]> = scan.iter().map(|p| [-p[0], -p[1], p[2]]).collect();
    write_ply_xyz(&d.join("upside_down.ply"), &flipped);
    // Millimetres, 1e7 mm from the origin.
    let far: Vec<[f32; 3]> = scan
        .iter()
        .map(|p| [p[0] * 1000.0 + 1e7, p[1] * 1000.0, p[2] * 1000.0 - 1e7])
        .collect();
    write_ply_xyz(&d.join("offset.ply"), &far);
    // A PLY named .obj: the content decides.
    std::fs::copy(samples().join("scan.ply"), d.join("really_a_ply.obj")).expect("copy");
    for (file, up) in [
        ("upside_down.ply", -1.0f32),
        ("offset.ply", 1.0),
        ("really_a_ply.obj", 1.0),
    ] {
        let out = d.join(format!("{file}.json"));
        let o = Command::new(bin())
            .arg("skeleton")
            .arg(d.join(file))
            .arg("-o")
            .arg(&out)
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&out).expect("json")).expect("parse");
        let dy = v["up"][1].as_f64().unwrap_or(0.0) as f32;
        assert!(dy * up > 0.95, "{file}: up {}", v["up"]);
        if file == "offset.ply" {
            assert_eq!(v["unit"], "mm");
        }
    }
    // Two people side by side.
    let mut two = scan.clone();
    two.extend(scan.iter().map(|p| [p[0] + 1.5, p[1], p[2]]));
    write_ply_xyz(&d.join("two_people.ply"), &two);
    let out = d.join("two.glb");
    let (code, err) = rig(&d.join("two_people.ply"), &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("one person per scan"), "{err}");
    assert!(!out.exists());
}

#[test]
fn outputs_are_not_overwritten_without_force_and_the_input_never() {
    let d = tmpdir("force");
    let input = d.join("scan.ply");
    std::fs::copy(samples().join("scan.ply"), &input).expect("copy");
    let before = std::fs::read(&input).expect("read");
    let out = d.join("out.glb");
    std::fs::write(&out, b"precious").expect("write");
    let (code, err) = rig(&input, &out, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(&out).expect("read"), b"precious");
    let (code, err) = rig(&input, &out, &["--force"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(&std::fs::read(&out).expect("read")[..4], b"glTF");
    let (code, err) = rig(&input, &input, &["--force"]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(
        std::fs::read(&input).expect("read"),
        before,
        "the input changed"
    );
}

#[test]
fn same_input_same_bytes() {
    let d = tmpdir("det");
    let a = d.join("a.glb");
    let b = d.join("b.glb");
    assert_eq!(rig(&samples().join("mesh.obj"), &a, &[]).0, 0);
    assert_eq!(rig(&samples().join("mesh.obj"), &b, &[]).0, 0);
    assert_eq!(std::fs::read(a).expect("a"), std::fs::read(b).expect("b"));
}

#[test]
fn skeleton_command_writes_json_and_debug_pictures() {
    let d = tmpdir("skel");
    let out = d.join("skeleton.json");
    let dbg = d.join("debug");
    let o = Command::new(bin())
        .args(["skeleton"])
        .arg(samples().join("scan.ply"))
        .arg("-o")
        .arg(&out)
        .arg("--debug-dir")
        .arg(&dbg)
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&out).expect("json")).expect("parse");
    let nodes = v["nodes"].as_array().expect("nodes");
    let ends = nodes.iter().filter(|n| n["degree"] == 1).count();
    assert_eq!(ends, 5);
    assert_eq!(v["unit"], "m");
    assert!(v["up"][1].as_f64().unwrap_or(0.0) > 0.98);
    for png in [
        "01_slices.png",
        "01b_solid.png",
        "02_centres.png",
        "03_initial.png",
        "04_skeleton.png",
    ] {
        let bytes = std::fs::read(dbg.join(png)).expect(png);
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

/// A refused scan with `--debug-dir` still gets the pictures of its decomposition, and
/// still no output and the same one-line error.
#[test]
fn a_refused_scan_still_draws_its_decomposition() {
    let d = tmpdir("refused-debug");
    let mut s = 11u64;
    let cube: Vec<[f32; 3]> = (0..20_000)
        .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
        .collect();
    let input = d.join("cube.ply");
    write_ply_xyz(&input, &cube);
    let out = d.join("cube.glb");
    let pics = d.join("pictures");
    let (code, err) = rig(
        &input,
        &out,
        &["--debug-dir", pics.to_str().expect("utf-8")],
    );
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
    for f in [
        "01_slices.png",
        "01b_solid.png",
        "02_centres.png",
        "03_initial.png",
    ] {
        let png = std::fs::read(pics.join(f)).unwrap_or_default();
        assert!(png.starts_with(b"\x89PNG"), "{f} missing or not a PNG");
    }
}

/// Points on the surface of capsules (segment ends and radius), `per` per capsule.
fn capsules(parts: &[([f32; 3], [f32; 3], f32)], per: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut s = seed;
    let mut pts = Vec::new();
    for &(a, b, r) in parts {
        for _ in 0..per {
            let t = lcg(&mut s);
            // A direction uniform on the sphere, pushed out from the axis point.
            let (z, phi) = (2.0 * lcg(&mut s) - 1.0, std::f32::consts::TAU * lcg(&mut s));
            let q = (1.0 - z * z).sqrt();
            let d = [q * phi.cos(), q * phi.sin(), z];
            pts.push(std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t + r * d[k]));
        }
    }
    pts
}

/// A four-legged animal has five extremities but no human's shape: the self-check
/// refuses its rig, naming the check; `--allow-doubtful` writes it with the failed
/// checks in the skeleton JSON and the glb's extras.
#[test]
fn a_quadruped_is_refused_by_the_self_check_unless_allowed() {
    let d = tmpdir("quadruped");
    let mut parts = vec![
        ([-0.5, 0.75, 0.0], [0.5, 0.75, 0.0], 0.17),
        ([0.5, 0.75, 0.0], [0.72, 1.05, 0.0], 0.08),
        ([0.72, 1.05, 0.0], [0.95, 1.02, 0.0], 0.1),
    ];
    for x in [-0.42f32, 0.42] {
        for z in [-0.11f32, 0.11] {
            parts.push(([x, 0.7, z], [x, 0.03, z], 0.055));
        }
    }
    let input = d.join("dog.ply");
    write_ply_xyz(&input, &capsules(&parts, 8000, 5));
    let out = d.join("dog.glb");
    let (code, err) = rig(&input, &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("dog.ply"), "{err}");
    assert!(!out.exists());
    if !err.contains("self-check") {
        // Refused before a rig was built (no human limb structure): also right, but
        // then there is nothing for --allow-doubtful to write.
        assert!(err.contains("human"), "{err}");
        return;
    }
    let json = d.join("dog.json");
    let (code, err) = rig(
        &input,
        &out,
        &[
            "--allow-doubtful",
            "--skeleton-json",
            json.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap_or_default())
            .expect("skeleton json");
    let failed: Vec<&str> = v["self_check"]["checks"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter(|c| c["passed"] == false)
                .filter_map(|c| c["name"].as_str())
                .collect()
        })
        .unwrap_or_default();
    assert!(!failed.is_empty(), "{v}");
    assert!(err.contains(failed[0]), "{err} does not name {failed:?}");
    let glb = std::fs::read(&out).unwrap_or_default();
    let text = String::from_utf8_lossy(&glb);
    assert!(text.contains("self_check") && text.contains(failed[0]));
}

/// The sample scan passes every check with a high confidence.
#[test]
fn the_sample_passes_its_self_check() {
    let d = tmpdir("sample-check");
    let out = d.join("scan.glb");
    let json = d.join("scan.json");
    let (code, err) = rig(
        &samples().join("scan.ply"),
        &out,
        &["--skeleton-json", json.to_str().expect("utf-8")],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap_or_default())
            .expect("skeleton json");
    let checks = v["self_check"]["checks"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    assert!(checks.len() >= 8, "{v}");
    assert!(checks.iter().all(|c| c["passed"] == true), "{v}");
    assert!(
        v["self_check"]["confidence"].as_f64().unwrap_or(0.0) > 0.5,
        "{v}"
    );
    // Standing upright: its standing height is the crown over the floor, within 1 % of
    // the MakeHuman body's 1.748 m that the sample scan was made from.
    let h = v["standing_height"].as_f64().unwrap_or(0.0);
    assert!((h - 1.748).abs() < 0.0175, "standing height {h}");
    // Rigged from the body as it is: the first reading, nothing cut or peeled.
    let reading = &v["reading"];
    assert_eq!(reading["grid_factor"].as_f64(), Some(1.0), "{v}");
    assert_eq!(reading["peel"].as_f64(), Some(0.0), "{v}");
    assert_eq!(reading["parted_at_seams"], false, "{v}");
    assert_eq!(reading["contacts_cut"], false, "{v}");
}

/// A given up names the extremities: upside down for the scan, the rig is refused with
/// the check that says so; the right up rigs it.
#[test]
fn a_wrong_up_is_refused_and_the_right_one_rigs() {
    let d = tmpdir("up");
    let out = d.join("scan.glb");
    let scan = samples().join("scan.ply");
    let (code, err) = rig(&scan, &out, &["--up", "-y"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("head_up_as_given"), "{err}");
    assert!(!out.exists());
    let (code, err) = rig(&scan, &out, &["--up", "y"]);
    assert_eq!(code, 0, "{err}");
}

/// A cloud too sparse to show a body is refused with the point count first and the
/// count it needs (#13: "the extremities' widths do not fit" said nothing of it).
#[test]
fn a_sparse_cloud_is_told_its_point_count() {
    let d = tmpdir("sparse");
    let pts = read_xyz(&samples().join("scan.ply"));
    let mut refused = 0;
    for (target, needle) in [
        (1000, "points: too sparse, slicerig needs at least 3000"),
        (1500, "points: too sparse, slicerig needs at least 3000"),
        (3500, "(likely too sparse: "),
    ] {
        let step = pts.len() / target;
        let few: Vec<[f32; 3]> = pts.iter().step_by(step.max(1)).copied().collect();
        let input = d.join(format!("few{target}.ply"));
        write_ply_xyz(&input, &few);
        let (code, err) = rig(&input, &d.join(format!("few{target}.glb")), &["-q"]);
        if code == 0 {
            continue; // rigged after all: nothing to say about the count
        }
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{target}: {err}");
        assert!(err.contains(&format!("{} points", few.len())), "{err}");
        assert!(err.contains("10000 or more rig reliably"), "{err}");
        refused += 1;
    }
    // 1,000 points of the sample do not close into a surface: that one is always refused.
    assert!(refused > 0, "every sparse cloud rigged: nothing was tested");
}

/// `rig --debug-dir` draws the rig and, per limb, the radius along its chain with the
/// rig's joints marked (06_profiles: four panels, the left limbs blue and the right red).
#[test]
fn rig_debug_dir_draws_the_rig_and_the_limb_profiles() {
    let d = tmpdir("rigdbg");
    let dbg = d.join("debug");
    let o = Command::new(bin())
        .args(["rig", "-q"])
        .arg(samples().join("scan.ply"))
        .arg("-o")
        .arg(d.join("out.glb"))
        .arg("--debug-dir")
        .arg(&dbg)
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for png in ["05_rig.png", "06_profiles.png"] {
        let file = std::fs::File::open(dbg.join(png)).expect(png);
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .expect("a png");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("a frame");
        let px = &buf[..info.buffer_size()];
        let coloured = |rgb: [u8; 3]| px.chunks(3).filter(|c| *c == rgb).count();
        assert!(info.width >= 500 && info.height >= 300, "{png}");
        // The person's left and right in their colours, in both pictures (06: a left
        // and a right curve each for the arms and the legs).
        let (left, right) = (slicerig::debug::LEFT, slicerig::debug::RIGHT);
        assert!(coloured(left) > 400, "{png}: left");
        assert!(coloured(right) > 400, "{png}: right");
    }
}

/// The width and height of the PNG at `path`.
fn png_size(path: &Path) -> (u32, u32) {
    let file = std::fs::File::open(path).expect("a picture");
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a png");
    let info = reader.info();
    (info.width, info.height)
}

/// Every `--debug-dir` picture, of every stage and of two different bodies (a scan
/// and a mesh of other proportions), has one and the same size.
#[test]
fn every_debug_picture_of_every_scan_has_one_size() {
    let d = tmpdir("picture-size");
    let mut sizes = Vec::new();
    for (k, input) in ["scan.ply", "mesh.obj"].iter().enumerate() {
        let dbg = d.join(format!("debug{k}"));
        let out = d.join(format!("out{k}.glb"));
        let extra = ["-q", "--debug-dir", dbg.to_str().expect("utf-8")];
        let (code, err) = rig(&samples().join(input), &out, &extra);
        assert_eq!(code, 0, "{input}: {err}");
        let mut names: Vec<_> = std::fs::read_dir(&dbg)
            .expect("pictures")
            .map(|e| e.expect("entry").file_name())
            .collect();
        names.sort();
        // A cloud's output also has the surface built over it (07_surface.png).
        let want = if input.ends_with(".ply") { 8 } else { 7 };
        assert_eq!(names.len(), want, "{input}: {names:?}");
        for n in names {
            sizes.push((input, n.clone(), png_size(&dbg.join(n))));
        }
    }
    let first = sizes[0].2;
    assert!(first.0 >= 800 && first.1 >= 600, "{first:?}");
    for (input, name, size) in &sizes {
        assert_eq!(*size, first, "{input} {name:?}");
    }
}
