//! What the command line says (#13's list): the summary line of a successful run,
//! outputs whose name contradicts the format, `--up`/`--front` against each other and
//! against the scan, `--debug-dir` on a file and on a scan refused before slicing,
//! `rig DIR`, and `--frame input` on a scan not in metres. Part of the `cli` tests,
//! with their helpers.

use super::*;

/// Runs slicerig with `args`; returns (exit code, stdout, stderr).
fn slicerig(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(bin()).args(args).output().expect("run");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// #13, 1: a successful `rig` or `skeleton` ends with one summary line on stderr (also
/// when stderr is not a terminal, as here); `-q` prints nothing.
#[test]
fn a_successful_run_prints_one_summary_line_unless_quiet() {
    let d = tmpdir("summary");
    let scan = samples().join("scan.ply");
    let glb = d.join("out.glb");
    let (code, out, err) = slicerig(&["rig", s(&scan), "-o", s(&glb)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty(), "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    let line = err.trim();
    assert!(line.starts_with("slicerig: wrote "), "{line}");
    assert!(line.contains("out.glb — "), "{line}");
    for needle in [
        " joints, ",
        "vertices (a closed surface over 115,138 points)",
        "0 warnings",
        " s",
    ] {
        assert!(line.contains(needle), "{needle}: {line}");
    }
    // The BVH has no vertices; the skeleton JSON is named too.
    let bvh = d.join("out.bvh");
    let json = d.join("out.json");
    let (code, _, err) = slicerig(&["rig", s(&scan), "-o", s(&bvh), "--skeleton-json", s(&json)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("out.bvh and ") && err.contains("out.json — "),
        "{err}"
    );
    assert!(!err.contains("vertices"), "{err}");
    let (code, _, err) = slicerig(&["skeleton", s(&scan), "-o", s(&d.join("sk.json"))]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("slicerig: wrote ") && err.contains("nodes"),
        "{err}"
    );
    let (code, out, err) = slicerig(&["-q", "rig", s(&scan), "-o", s(&d.join("q.glb"))]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty() && err.is_empty(), "-q printed: {out}{err}");
    let (code, out, err) = slicerig(&["skeleton", "-q", s(&scan), "-o", s(&d.join("q.json"))]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty() && err.is_empty(), "-q printed: {out}{err}");
}

/// #13, 2: the README says where the binary is and how to put it on PATH, and which
/// rustup components the test command needs; tools/test.sh shows pytest test by test.
#[test]
fn the_readme_says_how_to_run_the_binary_and_the_tests() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let quick = readme
        .split("## Quick start")
        .nth(1)
        .and_then(|r| r.split("\n## ").next())
        .expect("a quick start section");
    for needle in [
        "target/release/slicerig",
        "cargo install --path .",
        "rustup component add rustfmt clippy",
    ] {
        assert!(quick.contains(needle), "the quick start lacks `{needle}`");
    }
    let script = std::fs::read_to_string(root().join("tools/test.sh")).expect("tools/test.sh");
    let pytest: Vec<&str> = script
        .lines()
        .filter(|l| l.contains("-m pytest") && !l.trim_start().starts_with('#'))
        .collect();
    assert_eq!(pytest.len(), 1, "{pytest:?}");
    assert!(
        pytest[0].contains(" -v ") && !pytest[0].contains(" -q "),
        "pytest should print one line per test: {}",
        pytest[0]
    );
}

/// #13, 3: the output's extension and `--format` must agree; without `--format` the
/// extension decides (.glb, .vrm or .bvh, anything else refused); a .vrm is only in VRM's
/// frame. Exit 2, nothing written.
#[test]
fn an_output_name_that_contradicts_the_format_is_refused() {
    let d = tmpdir("format");
    let scan = samples().join("scan.ply");
    for (file, extra, flag) in [
        ("x.glb", &["--format", "bvh"][..], "--format bvh"),
        ("x.bvh", &["--format", "glb"][..], "--format glb"),
        ("out.txt", &["--format", "glb"][..], "--format glb"),
        ("out.txt", &[][..], "-o"),
        ("noext", &[][..], "-o"),
        ("x.vrm", &["--format", "glb"][..], "--format glb"),
        ("x.glb", &["--format", "vrm"][..], "--format vrm"),
        ("x.vrm", &["--frame", "input"][..], "--frame input"),
    ] {
        let out = d.join(file);
        let (code, err) = rig(&scan, &out, extra);
        assert_eq!(code, 2, "{file} {extra:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(file) && err.contains(flag), "{file}: {err}");
        assert!(!out.exists(), "{file}: written");
    }
    assert_eq!(
        std::fs::read_dir(&d).expect("dir").count(),
        0,
        "something written"
    );
    // The extension alone picks the format.
    let bvh = d.join("rest.BVH");
    let (code, err) = rig(&scan, &bvh, &["-q"]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&bvh).unwrap_or_default();
    assert!(text.starts_with("HIERARCHY"), "not a BVH");
}

/// Rigs `input` in its own frame and returns the skeleton JSON's joints by name.
fn joints_in_input_frame(
    input: &Path,
    d: &Path,
    name: &str,
    extra: &[&str],
) -> (i32, String, std::collections::HashMap<String, glam::Vec3>) {
    let json = d.join(format!("{name}.json"));
    let mut args = vec!["--frame", "input", "--skeleton-json", s(&json)];
    args.extend_from_slice(extra);
    let (code, err) = rig(input, &d.join(format!("{name}.glb")), &args);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap_or_default())
            .unwrap_or_default();
    let joints = v["joints"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|j| {
                    let h = j["head"].as_array()?;
                    let c = |k: usize| h.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0) as f32;
                    Some((
                        j["name"].as_str()?.to_string(),
                        glam::Vec3::new(c(0), c(1), c(2)),
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    (code, err, joints)
}

/// How far the left hand lies on the `left` side of the right one.
fn hands_apart(joints: &std::collections::HashMap<String, glam::Vec3>, left: glam::Vec3) -> f32 {
    match (joints.get("leftHand"), joints.get("rightHand")) {
        (Some(l), Some(r)) => (*l - *r).dot(left),
        _ => panic!("no hands in {joints:?}"),
    }
}

/// #13, 4: `--front` against a front detected for sure is obeyed with a one-line
/// warning, and left and right follow it; a front along the up is refused.
#[test]
fn a_front_against_the_detected_one_warns_and_one_along_the_up_is_refused() {
    let d = tmpdir("front");
    let scan = samples().join("scan.ply");
    // The sample faces +z, up +y: the person's left is +x (up × front).
    let (code, err, ok) = joints_in_input_frame(&scan, &d, "auto", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning:"), "{err}");
    assert!(hands_apart(&ok, glam::Vec3::X) > 0.2, "{ok:?}");
    let (code, err, back) = joints_in_input_frame(&scan, &d, "back", &["--front", "-z"]);
    assert_eq!(code, 0, "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    for needle in [
        "--front -z",
        "+z",
        "confidence 1.00",
        "left and right follow",
    ] {
        assert!(warnings[0].contains(needle), "{needle}: {}", warnings[0]);
    }
    assert!(err.contains("1 warning,"), "{err}");
    assert!(
        hands_apart(&back, -glam::Vec3::X) > 0.2,
        "left is -x now: {back:?}"
    );
    // Parallel, antiparallel or nearly so (|cos| > 0.5): refused before anything is read.
    for (up, front) in [
        ("y", "y"),
        ("y", "-y"),
        ("+z", "0,0.6,1"),
        ("0,1,0", "0,1,1.5"),
    ] {
        let out = d.join("along.glb");
        let (code, err) = rig(&scan, &out, &["--up", up, "--front", front]);
        assert_eq!(code, 2, "--up {up} --front {front}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains(&format!("--front {front}")) && err.contains("--up"),
            "{err}"
        );
        assert!(!out.exists());
    }
    // Only --front, along the detected up: refused too, nothing written.
    let out = d.join("along_detected.glb");
    let (code, err) = rig(&scan, &out, &["--front", "-y"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--front -y") && err.contains("detected up"),
        "{err}"
    );
    assert!(!out.exists());
    // 66° apart is still a front.
    let (code, err) = rig(
        &scan,
        &d.join("slanted.glb"),
        &["--up", "y", "--front", "0,0.45,1"],
    );
    assert_eq!(code, 0, "{err}");
}

/// #13, 4: a given up names left and right as a given front does (left = up × front in
/// the input frame), on a scan lying along +x and one upside down.
#[test]
fn the_given_up_names_left_and_right() {
    let d = tmpdir("up-names");
    let scan = read_xyz(&samples().join("scan.ply"));
    // Lying along +x: (x, y, z) → (y, -x, z); the body's up is +x, its front still +z.
    let lying: Vec<[f32; 3]> = scan.iter().map(|p| [p[1], -p[0], p[2]]).collect();
    write_ply_xyz(&d.join("lying.ply"), &lying);
    // Upside down, turned half about z: up -y, front +z, the person's left at -x.
    let flipped: Vec<[f32; 3]> = scan.iter().map(|p| [-p[0], -p[1], p[2]]).collect();
    write_ply_xyz(&d.join("flipped.ply"), &flipped);
    for (file, up, up_v) in [
        ("lying.ply", "x", glam::Vec3::X),
        ("flipped.ply", "-y", -glam::Vec3::Y),
    ] {
        let input = d.join(file);
        let (code, err, j) = joints_in_input_frame(&input, &d, file, &["--up", up, "--front", "z"]);
        assert_eq!(code, 0, "{file}: {err}");
        let left = up_v.cross(glam::Vec3::Z);
        assert!(
            hands_apart(&j, left) > 0.2,
            "{file}: left should be {left}: {j:?}"
        );
        // The other front: the labels swap.
        let (code, err, j) = joints_in_input_frame(
            &input,
            &d,
            &format!("{file}-back"),
            &["--up", up, "--front", "-z"],
        );
        assert_eq!(code, 0, "{file}: {err}");
        assert!(
            hands_apart(&j, -left) > 0.2,
            "{file}: left should be {}: {j:?}",
            -left
        );
    }
}

/// #13, 5: `--debug-dir` naming a file is refused by the flag before any work.
#[test]
fn a_debug_dir_that_is_a_file_is_refused_by_its_flag() {
    let d = tmpdir("debug-file");
    let scan = samples().join("scan.ply");
    let file = d.join("pictures");
    std::fs::write(&file, b"keep").expect("write");
    let out = d.join("out.glb");
    for cmd in ["rig", "skeleton"] {
        let out = if cmd == "rig" {
            out.clone()
        } else {
            d.join("out.json")
        };
        let (code, _, err) = slicerig(&[cmd, s(&scan), "-o", s(&out), "--debug-dir", s(&file)]);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert_eq!(
            err.trim(),
            format!(
                "slicerig: --debug-dir {}: exists and is not a directory",
                file.display()
            )
        );
        assert!(!out.exists(), "{cmd}: written");
    }
    let (code, _, err) = slicerig(&[
        "batch",
        s(&scan),
        "-o",
        s(&d.join("b")),
        "--debug-dir",
        s(&file),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--debug-dir") && err.contains("not a directory"),
        "{err}"
    );
    assert!(!d.join("b").exists());
    assert_eq!(std::fs::read(&file).expect("read"), b"keep");
}

/// #13, 5: a scan refused before its decomposition (two bodies, a surface too sparse
/// to close) gets a picture of its points, and the error says so.
#[test]
fn a_scan_refused_before_slicing_draws_its_points() {
    let d = tmpdir("points-only");
    let scan = read_xyz(&samples().join("scan.ply"));
    let mut two = scan.clone();
    two.extend(scan.iter().map(|p| [p[0] + 1.5, p[1], p[2]]));
    write_ply_xyz(&d.join("two.ply"), &two);
    let sparse: Vec<[f32; 3]> = scan.iter().step_by(scan.len() / 800).copied().collect();
    write_ply_xyz(&d.join("sparse.ply"), &sparse);
    for file in ["two.ply", "sparse.ply"] {
        let pics = d.join(format!("{file}-pictures"));
        let out = d.join(format!("{file}.glb"));
        let (code, err) = rig(&d.join(file), &out, &["--debug-dir", s(&pics)]);
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!out.exists());
        let png = std::fs::read(pics.join("00_points.png")).unwrap_or_default();
        assert!(
            png.starts_with(b"\x89PNG"),
            "{file}: no 00_points.png: {err}"
        );
        assert!(
            err.contains("--debug-dir") && err.contains("00_points.png"),
            "{err}"
        );
    }
}

/// #13, 6: `rig DIR` points to `batch`.
#[test]
fn a_folder_given_to_rig_suggests_batch() {
    let d = tmpdir("rig-dir");
    let out = d.join("out.glb");
    let (code, err) = rig(&samples(), &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("is a directory: use slicerig batch"), "{err}");
    assert!(err.contains("-o OUTDIR"), "{err}");
    assert!(!out.exists());
}

/// #13, 7: `--frame input` on a millimetre scan warns that glTF readers take metres;
/// the default frame (metres) does not.
#[test]
fn frame_input_on_a_millimetre_scan_warns_about_metres() {
    let d = tmpdir("mm");
    let mm: Vec<[f32; 3]> = read_xyz(&samples().join("scan.ply"))
        .iter()
        .map(|p| [p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0])
        .collect();
    let input = d.join("mm.ply");
    write_ply_xyz(&input, &mm);
    let (code, err) = rig(&input, &d.join("input.glb"), &["--frame", "input"]);
    assert_eq!(code, 0, "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    for needle in ["units tall", "millimetres", "metres", "--frame gltf"] {
        assert!(warnings[0].contains(needle), "{needle}: {}", warnings[0]);
    }
    let (code, err) = rig(&input, &d.join("gltf.glb"), &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning:"), "{err}");
    // A scan in metres keeps its frame quietly.
    let (code, err) = rig(
        &samples().join("scan.ply"),
        &d.join("m.glb"),
        &["--frame", "input"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning:"), "{err}");
}
