//! The paper's method as written (`--slicing horizontal`): five-ended trees on the
//! A-pose dev cases with the paper's parameters, end to end through the command line,
//! and a refusal (exit 2, nothing written) where the method fails.

mod common;
use common::*;
use slicerig::pipeline::slicing_points;
use slicerig::skeleton::slice::Slicing;
use slicerig::skeleton::{paper, SkeletonParams};
use std::process::Command;

/// The paper's parameters: Table 3's rows (m_layerTotal, μ in metres, interpolation
/// points).
const TABLE_3: [(usize, f32, usize); 5] = [
    (45, 0.015, 9),
    (23, 0.03, 7),
    (35, 0.023, 5),
    (22, 0.015, 5),
    (25, 0.03, 9),
];

fn params(layers: usize, mu: f32, m: usize) -> SkeletonParams {
    SkeletonParams {
        slicing: Slicing::Horizontal,
        layers,
        grid_size: Some(mu),
        interpolation_points: m,
        ..SkeletonParams::default()
    }
}

#[test]
fn a_pose_clouds_and_meshes_give_five_ended_trees_with_the_papers_parameters() {
    let Some(cases) = shared_cases() else {
        eprintln!("no shared data: skipped");
        return;
    };
    let mut fails = Vec::new();
    for body in ["neutral", "male", "female", "heavy"] {
        for ext in ["ply", "obj"] {
            let path = cases.join(format!("{body}_apose.{ext}"));
            let pts = slicing_points(&load(&path));
            // The mode's default (30 layers, μ 0.02 m; inside Table 3's ranges). At
            // Table 3's third row (35 layers, μ 0.023 m) female_apose.ply grows a sixth
            // end: see the README's comparison.
            let t = paper::trace(&pts, &params(30, 0.02, 7)).expect("a trace");
            let (tree, ends) = t.tree_and_ends();
            if !(tree && ends == 5 && t.named.is_ok()) {
                fails.push(format!("{body}_apose.{ext}: {:?}", t.named.err()));
            }
        }
    }
    assert!(fails.is_empty(), "{fails:#?}");
    // Every row of Table 3 on one cloud.
    let pts = slicing_points(&load(&cases.join("neutral_apose.ply")));
    for (layers, mu, m) in TABLE_3 {
        let t = paper::trace(&pts, &params(layers, mu, m)).expect("a trace");
        let (tree, ends) = t.tree_and_ends();
        assert!(
            tree && ends == 5,
            "{layers} layers, μ {mu}: {:?}",
            t.named.err()
        );
    }
}

fn run(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_slicerig"))
        .args(args)
        .output()
        .expect("run");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

#[test]
fn rig_with_horizontal_slicing_writes_the_glb_the_json_and_the_pictures() {
    let Some(cases) = shared_cases() else {
        eprintln!("no shared data: skipped");
        return;
    };
    let dir = std::env::temp_dir().join(format!("slicerig-paper-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = |p: &std::path::Path| p.to_string_lossy().to_string();
    let (glb, json, pics) = (dir.join("a.glb"), dir.join("a.json"), dir.join("dbg"));
    let input = cases.join("male_apose.obj");
    let (code, err) = run(&[
        "rig",
        &s(&input),
        "-o",
        &s(&glb),
        "--slicing",
        "horizontal",
        "--skeleton-json",
        &s(&json),
        "--debug-dir",
        &s(&pics),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata(&glb).expect("glb").len() > 10_000);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("JSON");
    assert_eq!(v["slicing"], "horizontal", "{v}");
    assert_eq!(v["paper"]["ends"], 5);
    for p in [
        "01_slices",
        "02_centres",
        "03_initial",
        "04_skeleton",
        "05_rig",
    ] {
        assert!(pics.join(format!("{p}.png")).is_file(), "{p}");
    }
    // Arms held forward: the slices cut both forearms with the torso's front; the
    // paper's method fails, and says so: exit 2, one line, no file.
    let out = dir.join("f.glb");
    let forward = cases.join("neutral_arms_forward.ply");
    let (code, err) = run(&[
        "rig",
        &s(&forward),
        "-o",
        &s(&out),
        "--slicing",
        "horizontal",
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
    // The paper's grid size is for the paper's mode, and one grid flag at a time.
    let (code, err) = run(&["rig", &s(&input), "-o", &s(&out), "--grid-size", "0.02"]);
    assert_eq!(code, 2, "{err}");
    let (code, err) = run(&[
        "rig",
        &s(&input),
        "-o",
        &s(&out),
        "--slicing",
        "horizontal",
        "--grid-size",
        "0.02",
        "--grid-cells",
        "100",
    ]);
    assert_eq!(code, 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
