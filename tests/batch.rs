//! `slicerig batch` and `slicerig inspect` as a user meets them: good scans rigged,
//! broken ones reported one by one without stopping the rest, a report line per
//! input, exit codes, globs, no overwriting; shards that together rig one run's inputs,
//! a killed run resumed, shard reports merged; `inspect` describes and writes nothing.

mod common;
use common::{samples, shared_cases};
use std::collections::BTreeMap;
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
        assert!(stages.contains(&"skin weights: heat solve"), "{stages:?}");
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

/// `lib/`, a small scan library: the sample scan under four names, the sample mesh, two
/// of the shared dev scans when they are there, a broken scan, and a file and a folder
/// that are not scans.
fn library(root: &Path) {
    let dir = root.join("lib");
    std::fs::create_dir_all(dir.join("more")).expect("lib/more/");
    let scan = std::fs::read(samples().join("scan.ply")).expect("samples/scan.ply");
    for name in ["ann", "ben", "cat", "dan"] {
        std::fs::write(dir.join(format!("{name}_scan.ply")), &scan).expect("write");
    }
    std::fs::copy(samples().join("mesh.obj"), dir.join("mesh.obj")).expect("copy");
    if let Some(shared) = shared_cases() {
        for name in ["neutral_tpose_scan.ply", "female_walk_scan.ply"] {
            if shared.join(name).is_file() {
                std::fs::copy(shared.join(name), dir.join(name)).expect("copy");
            }
        }
    }
    std::fs::write(dir.join("empty.ply"), b"").expect("write");
    std::fs::write(dir.join("notes.md"), b"# not a scan\n").expect("write");
}

/// Status by input.
fn statuses(lines: &[serde_json::Value]) -> BTreeMap<String, String> {
    lines
        .iter()
        .map(|l| {
            let s = |k: &str| l[k].as_str().unwrap_or_default().to_string();
            (s("input"), s("status"))
        })
        .collect()
}

/// The `.glb` files of `dir` with their modification times.
fn glbs(dir: &Path) -> BTreeMap<String, std::time::SystemTime> {
    std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".glb"))
        .map(|e| {
            let t = e.metadata().and_then(|m| m.modified()).expect("mtime");
            (e.file_name().to_string_lossy().to_string(), t)
        })
        .collect()
}

#[test]
fn two_shards_rig_the_inputs_of_one_run_once_and_their_reports_merge_into_it() {
    let root = fresh_dir("shards");
    library(&root);
    let o = slicerig(&["batch", "lib", "-o", "all", "-j", "2"], &root);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let all = statuses(&report(&root.join("all/report.jsonl")));

    // Both shards into one folder, each with its own report.
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    let mut first = Vec::new();
    for k in 1..=2 {
        let shard = format!("{k}/2");
        let o = slicerig(
            &["batch", "lib", "-o", "out", "-j", "2", "--shard", &shard],
            &root,
        );
        let out = text(&o.stdout);
        assert!(
            matches!(o.status.code(), Some(0 | 2)),
            "{}",
            text(&o.stderr)
        );
        assert!(out.contains(&format!("shard {shard}: ")), "{out}");
        let lines = report(&root.join(format!("out/report-{k}-of-2.jsonl")));
        assert!(
            lines.iter().any(|l| l["status"] == "ok"),
            "shard {shard} rigged nothing: {lines:?}"
        );
        for l in &lines {
            assert_eq!(l["shard"], shard.as_str(), "{l}");
        }
        for (input, status) in statuses(&lines) {
            if k == 1 && status != "skipped" {
                first.push(input.clone());
            }
            assert!(
                seen.insert(input.clone(), status).is_none(),
                "{input} twice"
            );
        }
    }
    assert_eq!(seen, all, "the shards together are not the unsharded run");
    let names = |d: &str| glbs(&root.join(d)).into_keys().collect::<Vec<_>>();
    assert_eq!(names("out"), names("all"));
    assert!(!root.join("out/report.jsonl").exists());

    // The same files named one by one, spelt otherwise and in reverse: the same shard.
    let mut files: Vec<String> = all
        .iter()
        .filter(|(_, s)| *s != "skipped")
        .map(|(i, _)| format!("./{i}"))
        .collect();
    files.reverse();
    let mut args: Vec<&str> = vec!["-q", "batch", "-o", "again", "--shard", "1/2"];
    args.extend(files.iter().map(String::as_str));
    let o = slicerig(&args, &root);
    assert!(
        matches!(o.status.code(), Some(0 | 2)),
        "{}",
        text(&o.stderr)
    );
    let mut again: Vec<String> = statuses(&report(&root.join("again/report-1-of-2.jsonl")))
        .into_keys()
        .map(|i| i.trim_start_matches("./").to_string())
        .collect();
    again.sort();
    first.sort();
    assert_eq!(again, first);

    // Merged, in any order, the reports are the unsharded run's.
    let (r1, r2) = ("out/report-1-of-2.jsonl", "out/report-2-of-2.jsonl");
    let o = slicerig(&["report", "merge", r2, r1, "-o", "merged.jsonl"], &root);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains(&format!("{} inputs from 2 reports: ", all.len())),
        "{out}"
    );
    assert!(out.contains("1 error, 2 skipped"), "{out}");
    assert_eq!(statuses(&report(&root.join("merged.jsonl"))), all);

    // An input twice with different results is refused, in one line, and nothing written.
    let one = std::fs::read_to_string(root.join(r1)).expect("report");
    let ok_line = one
        .lines()
        .find(|l| l.contains(r#""status":"ok""#))
        .expect("an ok line");
    let other = ok_line.replace(r#""status":"ok""#, r#""status":"error""#);
    std::fs::write(root.join("other.jsonl"), format!("{other}\n")).expect("write");
    let o = slicerig(
        &["report", "merge", r1, "other.jsonl", "-o", "m.jsonl"],
        &root,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("other.jsonl: line 1: ") && err.contains("another result"),
        "{err}"
    );
    assert!(!root.join("m.jsonl").exists());
}

#[test]
fn resume_redoes_only_what_a_killed_run_left_undone() {
    let root = fresh_dir("resume");
    library(&root);
    let run = |extra: &[&str]| {
        let mut args = vec!["batch", "lib", "-o", "out", "-j", "2"];
        args.extend(extra);
        slicerig(&args, &root)
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let path = root.join("out/report.jsonl");
    let before = report(&path);
    let ok: Vec<&serde_json::Value> = before.iter().filter(|l| l["status"] == "ok").collect();
    assert!(ok.len() >= 5, "{before:?}");
    let glb_of = |l: &serde_json::Value| root.join(l["output"].as_str().expect("output"));
    let times = glbs(&root.join("out"));

    // A killed run: two outputs never written, one line missing and one cut short.
    let (a, b) = (ok[0], ok[1]);
    std::fs::remove_file(glb_of(a)).expect("rm");
    std::fs::remove_file(glb_of(b)).expect("rm");
    let text_of = |l: &serde_json::Value| l.to_string();
    let mut cut: String = before
        .iter()
        .filter(|l| *l != a && *l != b)
        .map(|l| text_of(l) + "\n")
        .collect();
    let b_line = text_of(b);
    cut.push_str(&b_line[..b_line.len() / 2]);
    std::fs::write(&path, cut).expect("write");

    let o = run(&["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    // Rigged again: the two, and the broken scan (errors are retried).
    let line = format!(
        "resume: {} kept from out/report.jsonl, 3 rigged again",
        ok.len() - 2
    );
    assert!(out.contains(&line), "{out}");
    assert!(
        out.contains("1 unreadable line of the report ignored"),
        "{out}"
    );
    let after = report(&path);
    assert_eq!(statuses(&after), statuses(&before));
    for l in &after {
        let redone = [a, b].iter().any(|x| x["input"] == l["input"]) || l["status"] != "ok";
        assert_eq!(l["resumed"] == true, !redone, "{l}");
    }
    let now = glbs(&root.join("out"));
    assert_eq!(now.len(), times.len());
    let changed: Vec<&String> = now
        .keys()
        .filter(|k| times.get(*k) != now.get(*k))
        .collect();
    let mut expect: Vec<String> = [a, b]
        .iter()
        .map(|l| {
            glb_of(l)
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
        })
        .map(Option::unwrap_or_default)
        .collect();
    expect.sort();
    assert_eq!(changed, expect.iter().collect::<Vec<_>>());

    // Nothing left to do but the broken scan.
    let o = run(&["--resume"]);
    let line = format!(
        "resume: {} kept from out/report.jsonl, 1 rigged again",
        ok.len()
    );
    assert!(text(&o.stdout).contains(&line), "{}", text(&o.stdout));

    // An output older than its scan is rigged again, but replaced only with --force.
    let c = ok[2];
    let input = root.join(c["input"].as_str().expect("input"));
    let old = std::fs::metadata(&input)
        .and_then(|m| m.modified())
        .expect("mtime")
        - std::time::Duration::from_secs(3600);
    std::fs::File::options()
        .write(true)
        .open(glb_of(c))
        .and_then(|f| f.set_modified(old))
        .expect("set mtime");
    let o = run(&["--resume"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("1 output older than the scan"));
    let lines = report(&path);
    let l = line_for(&lines, c["input"].as_str().unwrap_or_default());
    assert!(
        l["error"].as_str().is_some_and(|e| e.contains("--force")),
        "{l}"
    );
    assert_eq!(
        glbs(&root.join("out")).get(&name_of(&glb_of(c))),
        Some(&old)
    );
    let o = run(&["--resume", "--force"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let lines = report(&path);
    assert_eq!(statuses(&lines), statuses(&before));
    let kept = lines.iter().filter(|l| l["resumed"] == true).count();
    assert_eq!(kept, ok.len() - 1);
    no_temporaries(&root.join("out"));

    // A report with no line for the inputs named (another folder, other arguments) is
    // not emptied by a resume.
    let saved = std::fs::read(&path).expect("report");
    std::fs::create_dir_all(root.join("lib2")).expect("lib2/");
    std::fs::copy(
        root.join("lib/ann_scan.ply"),
        root.join("lib2/zed_scan.ply"),
    )
    .expect("copy");
    let o = slicerig(&["batch", "lib2", "-o", "out", "--resume"], &root);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("has no line for these inputs"));
    assert_eq!(std::fs::read(&path).expect("report"), saved);
    assert!(!root.join("out/zed_scan.glb").exists());
}

fn name_of(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default()
}

#[test]
fn bad_shards_are_refused_in_one_line_and_an_empty_shard_is_no_error() {
    let root = fresh_dir("bad-shard");
    let scan = samples().join("scan.ply");
    let scan = scan.to_string_lossy();
    for bad in ["0/2", "3/2", "a/b", "1/0"] {
        let o = slicerig(&["batch", &scan, "-o", "out", "--shard", bad], &root);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = text(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("slicerig: --shard {bad}: ")),
            "{err}"
        );
        assert!(!root.join("out").exists(), "{bad}: something was written");
    }
    // The shard scan.ply is not in: nothing to rig, an empty report, exit 0.
    let k = 3 - slicerig::batch::shard::shard_of(Path::new("scan.ply"), 2);
    let o = slicerig(
        &["batch", &scan, "-o", "out", "--shard", &format!("{k}/2")],
        &root,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains(&format!("shard {k}/2: 0 of 1 scans")));
    assert!(report(&root.join(format!("out/report-{k}-of-2.jsonl"))).is_empty());
}
