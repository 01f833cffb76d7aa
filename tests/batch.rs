//! `slicerig batch` and `slicerig inspect` as a user meets them: good scans rigged,
//! broken ones reported one by one without stopping the rest, a report line per
//! input, exit codes, globs, no overwriting; `inspect` describes and writes nothing.

mod common;
use common::samples;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_slicerig")
}

fn fresh_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slicerig-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn slicerig(args: &[&str], cwd: &Path) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run slicerig")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).to_string()
}

/// Where the binary PLY body of `bytes` starts.
fn body_start(bytes: &[u8]) -> usize {
    let tag = b"end_header\n";
    bytes
        .windows(tag.len())
        .position(|w| w == tag)
        .expect("a PLY header")
        + tag.len()
}

/// `in/` with two good scans (`*_scan.ply`), three broken ones, and two files that are
/// not scans by their extension.
fn scan_folder(root: &Path) -> PathBuf {
    let dir = root.join("in");
    std::fs::create_dir_all(&dir).expect("in/");
    let scan = std::fs::read(samples().join("scan.ply")).expect("samples/scan.ply");
    std::fs::write(dir.join("alice_scan.ply"), &scan).expect("write");
    std::fs::write(dir.join("bob_scan.ply"), &scan).expect("write");
    std::fs::write(dir.join("empty.ply"), b"").expect("write");
    std::fs::write(dir.join("truncated.ply"), &scan[..scan.len() * 2 / 3]).expect("write");
    // The sample is binary little-endian float x y z: vertex 1000's y becomes NaN.
    let mut nan = scan.clone();
    let at = body_start(&scan) + 1000 * 12 + 4;
    nan[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(dir.join("nan.ply"), &nan).expect("write");
    // Not scans by their extension: never read, listed as skipped.
    std::fs::write(dir.join("notes.md"), b"# not a scan\n").expect("write");
    std::fs::write(dir.join("body.stl"), b"solid body\nendsolid body\n").expect("write");
    dir
}

fn report(path: &Path) -> Vec<serde_json::Value> {
    let s = std::fs::read_to_string(path).expect("report.jsonl");
    s.lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

fn line_for<'a>(lines: &'a [serde_json::Value], file: &str) -> &'a serde_json::Value {
    lines
        .iter()
        .find(|l| l["input"].as_str().is_some_and(|i| i.ends_with(file)))
        .unwrap_or_else(|| panic!("no report line for {file}"))
}

fn no_temporaries(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn a_folder_rigs_the_good_scans_and_reports_the_broken_ones() {
    let root = fresh_dir("folder");
    scan_folder(&root);
    let o = slicerig(&["batch", "in", "-o", "out", "-j", "2"], &root);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(2), "stdout {out}\nstderr {err}");
    assert!(!err.contains("panicked"), "{err}");

    let lines = report(&root.join("out/report.jsonl"));
    assert_eq!(lines.len(), 7, "{lines:?}");
    for good in ["alice_scan.ply", "bob_scan.ply"] {
        let l = line_for(&lines, good);
        assert_eq!(l["status"], "ok", "{l}");
        assert_eq!(l["exit_class"], 0, "{l}");
        assert!(l["error"].is_null(), "{l}");
        let glb = Path::new("out").join(good.replace(".ply", ".glb"));
        assert_eq!(l["output"].as_str().map(PathBuf::from), Some(glb.clone()));
        assert_eq!(&std::fs::read(root.join(&glb)).expect("glb")[..4], b"glTF");
        let fc = l["front_confidence"].as_f64().expect("front_confidence");
        assert!((0.0..=1.0).contains(&fc), "{l}");
        let joints = l["joint_confidence"]
            .as_object()
            .expect("joint confidences");
        assert!(joints.contains_key("hips") && joints.len() >= 15, "{l}");
        let stages: Vec<&str> = l["timings"]
            .as_array()
            .expect("timings")
            .iter()
            .filter_map(|t| t["stage"].as_str())
            .collect();
        assert!(stages.contains(&"solid fill"), "{stages:?}");
        assert!(stages.contains(&"write glb"), "{stages:?}");
        assert!(l["seconds"].as_f64().expect("seconds") > 0.0);
    }
    for (bad, needle) in [
        ("empty.ply", "empty"),
        ("truncated.ply", "end"),
        ("nan.ply", "NaN"),
    ] {
        let l = line_for(&lines, bad);
        assert_eq!(l["status"], "error", "{l}");
        assert_eq!(l["exit_class"], 2, "{l}");
        assert!(l["output"].is_null(), "{l}");
        let msg = l["error"].as_str().expect("an error message");
        assert!(msg.contains(bad) && msg.contains(needle), "{bad}: {msg}");
        assert!(
            !root.join("out").join(bad.replace(".ply", ".glb")).exists(),
            "{bad}: an output was written"
        );
        // One line on stderr names the file.
        assert_eq!(
            err.lines().filter(|e| e.contains(bad)).count(),
            1,
            "{bad}: {err}"
        );
        assert!(out.lines().any(|r| r.contains(bad) && r.contains("error")));
    }
    // #13, 6: files of other types are listed, in the table and the report, not dropped.
    for (skipped, ext) in [("notes.md", ".md"), ("body.stl", ".stl")] {
        let l = line_for(&lines, skipped);
        assert_eq!(l["status"], "skipped", "{l}");
        assert_eq!(l["exit_class"], 0, "{l}");
        assert!(l["output"].is_null() && l["error"].is_null(), "{l}");
        let why = l["reason"].as_str().expect("a reason");
        assert!(
            why.contains("not a scan file") && why.contains(ext),
            "{why}"
        );
        assert!(
            out.lines()
                .any(|r| r.contains(skipped) && r.contains("skipped") && r.contains(ext)),
            "{out}"
        );
        assert!(!err.contains(skipped), "{err}");
    }
    assert!(out.contains("input") && out.contains("status") && out.contains("seconds"));
    assert!(
        out.contains("2 rigged, 3 bad inputs, 0 other errors, 2 skipped"),
        "{out}"
    );
    let written: Vec<String> = std::fs::read_dir(root.join("out"))
        .expect("out/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(written.len(), 3, "{written:?}");
    no_temporaries(&root.join("out"));
}

#[test]
fn a_quoted_glob_picks_only_its_files_and_outputs_are_kept_without_force() {
    let root = fresh_dir("glob");
    scan_folder(&root);
    let o = slicerig(&["batch", "in/*_scan.ply", "-o", "out"], &root);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let lines = report(&root.join("out/report.jsonl"));
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(lines.iter().all(|l| l["status"] == "ok"));
    let glb = root.join("out/alice_scan.glb");
    let before = std::fs::read(&glb).expect("glb");

    // `?` too, and a report elsewhere; the glbs exist, so nothing is replaced: exit 1.
    let o = slicerig(
        &[
            "batch",
            "in/?lice_scan.ply",
            "in/bob_*",
            "-o",
            "out",
            "--report",
            "again.jsonl",
        ],
        &root,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let lines = report(&root.join("again.jsonl"));
    assert_eq!(lines.len(), 2);
    for l in &lines {
        assert_eq!(l["exit_class"], 1, "{l}");
        assert!(l["error"].as_str().is_some_and(|e| e.contains("--force")));
    }
    assert_eq!(std::fs::read(&glb).expect("glb"), before);

    // The report is an output too.
    let o = slicerig(&["batch", "in/*_scan.ply", "-o", "out"], &root);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("report.jsonl"));

    let o = slicerig(
        &["-q", "batch", "in/*_scan.ply", "-o", "out", "--force"],
        &root,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        o.stdout.is_empty() && o.stderr.is_empty(),
        "-q printed something"
    );
    assert_eq!(report(&root.join("out/report.jsonl")).len(), 2);

    // A glob that matches nothing is a bad input.
    let o = slicerig(&["batch", "in/*.nothing", "-o", "none"], &root);
    assert_eq!(o.status.code(), Some(2));
    assert!(!root.join("none/report.jsonl").exists());
}

#[test]
fn inspect_describes_the_scan_and_writes_nothing() {
    let cwd = fresh_dir("inspect");
    let scan = samples().join("scan.ply");
    let scan_s = scan.to_string_lossy().to_string();
    let listing = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .expect("dir")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    };
    let samples_before = listing(&samples());

    let o = slicerig(&["inspect", &scan_s], &cwd);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(out.contains("115138 points"), "{out}");
    let unit = out
        .lines()
        .find(|l| l.starts_with("unit"))
        .expect("a unit line");
    assert!(unit.split_whitespace().nth(1) == Some("m"), "{unit}");
    let up = out
        .lines()
        .find(|l| l.starts_with("up"))
        .expect("an up line");
    assert!(up.contains("+y") && up.contains("confidence"), "{up}");
    assert!(out
        .lines()
        .any(|l| l.starts_with("front") && l.contains("confidence")));
    assert!(out
        .lines()
        .any(|l| l.starts_with("parts") && l.contains("torso")));
    assert!(out.lines().any(|l| l.starts_with("heights")));

    let o = slicerig(&["inspect", &scan_s, "--json"], &cwd);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["unit"], "m");
    assert_eq!(v["points"], 115138);
    assert!(v["up"][1].as_f64().expect("up") > 0.98, "{v}");
    assert!(v["front_confidence"].as_f64().is_some());
    assert!(v["up_confidence"].as_f64().is_some());
    assert!(v["parts"]["legs"][0].as_u64().expect("leg nodes") > 3);
    let stature = v["heights"]["stature_m"].as_f64().expect("stature");
    assert!((1.4..2.1).contains(&stature), "{stature}");

    assert!(
        listing(&cwd).is_empty(),
        "inspect wrote into the working folder"
    );
    assert_eq!(listing(&samples()), samples_before);

    // A bad file: exit 2, one line naming it.
    std::fs::write(cwd.join("empty.ply"), b"").expect("write");
    let o = slicerig(&["inspect", "empty.ply"], &cwd);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("empty.ply") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn help_documents_the_exit_codes() {
    let o = slicerig(&["--help"], Path::new("."));
    let help = text(&o.stdout);
    for needle in ["0  done", "2  bad input", "1  internal"] {
        assert!(help.contains(needle), "{help}");
    }
    let o = slicerig(&["batch", "--help"], Path::new("."));
    assert!(text(&o.stdout).contains("2  bad input"));
}
