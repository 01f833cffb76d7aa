//! The curve skeleton as a user gets it: on the samples, on every shared dev case,
//! and in any frame.

mod common;
use common::*;
use glam::{Quat, Vec3};
use slicerig::pipeline::slicing_points;
use slicerig::skeleton::{extract, SkeletonParams};

fn skeleton_of(path: &std::path::Path) -> slicerig::skeleton::SkeletonResult {
    let g = load(path);
    extract(&slicing_points(&g), &[], &SkeletonParams::default())
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.0))
}

#[test]
fn samples_give_a_tree_with_five_ends_inside_the_body() {
    let mesh = load(&samples().join("mesh.obj"));
    for name in ["scan.ply", "mesh.obj"] {
        let r = skeleton_of(&samples().join(name));
        let sk = &r.skeleton;
        assert!(sk.is_tree(), "{name}: not a tree");
        assert_eq!(sk.end_count(), 5, "{name}: ends");
        let share = inside_share(sk, &mesh);
        assert!(
            share >= MIN_INSIDE,
            "{name}: only {:.1} % of nodes inside",
            share * 100.0
        );
        assert!(r.up.dot(Vec3::Y) > 0.98, "{name}: up {}", r.up);
        assert!(r.front.dot(Vec3::Z) > 0.9, "{name}: front {}", r.front);
        assert_eq!(r.unit, "m");
    }
}

/// Distance from `p` to the nearest edge of the skeleton.
fn distance_to(sk: &slicerig::skeleton::graph::CurveSkeleton, p: Vec3) -> f32 {
    sk.edges
        .iter()
        .map(|e| {
            slicerig::rig::skin::segment_distance(
                p,
                sk.nodes[e[0]].position,
                sk.nodes[e[1]].position,
            )
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn rotated_translated_millimetre_copy_gives_the_same_skeleton() {
    let g = load(&samples().join("scan.ply"));
    let pts = slicing_points(&g);
    let a = extract(&pts, &[], &SkeletonParams::default()).expect("sample");
    let rot = Quat::from_euler(glam::EulerRot::XYZ, 0.7, -1.9, 2.4);
    let shift = Vec3::new(1234.0, -567.0, 89.0);
    let moved: Vec<Vec3> = pts.iter().map(|p| rot * (*p * 1000.0) + shift).collect();
    let b = extract(&moved, &[], &SkeletonParams::default()).expect("moved copy");
    assert_eq!(b.unit, "mm");
    let mut back = b.skeleton.clone();
    for n in &mut back.nodes {
        n.position = rot.inverse() * (n.position - shift) / 1000.0;
    }
    let height = a.height;
    let deg = a.skeleton.degree();
    let mut worst = 0.0f32;
    for (n, d) in a.skeleton.nodes.iter().zip(&deg) {
        if *d > 0 {
            worst = worst.max(distance_to(&back, n.position));
        }
    }
    let deg_b = back.degree();
    for (n, d) in back.nodes.iter().zip(&deg_b) {
        if *d > 0 {
            worst = worst.max(distance_to(&a.skeleton, n.position));
        }
    }
    assert!(
        worst <= 0.01 * height,
        "a node moved {:.2} % of height",
        100.0 * worst / height
    );
    assert!((rot.inverse() * b.up).dot(a.up) > 0.999);
}

/// The share of nodes inside the mesh every case must reach (issue #2's 98 %; the
/// lowest of the 72 inputs is 98.4 %, and the test prints each share).
const MIN_INSIDE: f32 = 0.98;

/// The distance (over the skull's radius) from the nearest limb node to the head line
/// from the skull up, when it is under half the radius: a limb then runs through the
/// head (a raised arm resting against it, pulled into it). On the dev inputs the
/// nearest is 71 %.
fn limb_in_head(sk: &slicerig::skeleton::graph::CurveSkeleton) -> Option<f32> {
    let k = sk.skull_in_head()?;
    let radius = sk.nodes[sk.head.nodes[k]].radius;
    let nearest = sk
        .arms
        .iter()
        .chain(&sk.legs)
        .flat_map(|c| c.nodes.iter().skip(1))
        .flat_map(|&i| {
            sk.head.nodes[k..]
                .iter()
                .map(move |&j| (sk.nodes[i].position - sk.nodes[j].position).length())
        })
        .fold(f32::INFINITY, f32::min)
        / radius;
    (nearest < 0.5).then_some(nearest)
}

#[test]
fn every_shared_case_and_input_gives_a_human_skeleton() {
    let Some(dir) = shared_cases() else {
        eprintln!("../shared is absent: skipped");
        return;
    };
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    let mut shares = Vec::new();
    let names = std::fs::read_to_string(dir.join("cases.txt")).expect("cases.txt");
    for case in names.split_whitespace() {
        let mesh = load(&dir.join(format!("{case}.obj")));
        for input in [
            format!("{case}_scan.ply"),
            format!("{case}.ply"),
            format!("{case}.obj"),
        ] {
            let path = dir.join(&input);
            let g = load(&path);
            let verdict = match extract(&slicing_points(&g), &[], &SkeletonParams::default()) {
                Err(e) => format!("error: {}", e.0),
                Ok(r) => {
                    let sk = &r.skeleton;
                    let share = inside_share(sk, &mesh);
                    if !sk.is_tree() {
                        "not a tree".to_string()
                    } else if sk.end_count() != 5 {
                        format!("{} ends", sk.end_count())
                    } else if share < MIN_INSIDE {
                        format!("{:.1} % inside", share * 100.0)
                    } else if let Some(d) = limb_in_head(&r.local) {
                        format!(
                            "a limb node {:.0} % of the skull's radius from the head line",
                            d * 100.0
                        )
                    } else {
                        shares.push(share);
                        String::new()
                    }
                }
            };
            lines.push(format!(
                "{input:32} {}",
                if verdict.is_empty() { "ok" } else { &verdict }
            ));
            if !verdict.is_empty() {
                failures.push(format!("{input}: {verdict}"));
            }
        }
    }
    eprintln!("{}", lines.join("\n"));
    shares.sort_by(f32::total_cmp);
    if let Some(m) = shares.get(shares.len() / 2) {
        let at98 = shares.iter().filter(|&&s| s >= 0.98).count();
        eprintln!(
            "nodes inside the mesh: median {:.1} %, {at98} of {} inputs at 98 % or more",
            m * 100.0,
            shares.len()
        );
    }
    assert!(
        failures.is_empty(),
        "{} failing inputs:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The seams of a real mesh lie where it touches itself: on `neutral_arms_forward` the
/// hands meet in front of the chest, and every seam between parts far apart along the
/// surface (a quarter of the height or more) lies at the hands; on the A-pose, whose
/// limbs touch nothing, there is none.
#[test]
fn a_meshs_seams_lie_where_it_touches_itself() {
    let Some(dir) = shared_cases() else {
        eprintln!("../shared is absent: skipped");
        return;
    };
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("neutral_arms_forward.joints.json")).expect("joints"),
    )
    .expect("joints json");
    let height = truth["height"].as_f64().expect("height") as f32;
    let joint = |name: &str| {
        let v: Vec<f32> = truth["joints"][name]
            .as_array()
            .expect("joint")
            .iter()
            .map(|x| x.as_f64().unwrap_or(f64::NAN) as f32)
            .collect();
        Vec3::new(v[0], v[1], v[2])
    };
    let hands = [joint("leftHand"), joint("rightHand")];
    let far = |g: &slicerig::geometry::Geometry| -> Vec<slicerig::skeleton::seams::Seam> {
        slicerig::pipeline::surface_seams(g, &slicing_points(g))
            .into_iter()
            .filter(|s| s.along >= 0.25 * height)
            .collect()
    };
    let seams = far(&load(&dir.join("neutral_arms_forward.obj")));
    assert!(
        seams.len() >= 20,
        "only {} seams where the hands meet",
        seams.len()
    );
    for s in &seams {
        let to_hand = hands
            .iter()
            .map(|h| (s.a - *h).length())
            .fold(f32::INFINITY, f32::min);
        assert!(
            to_hand <= 0.15 * height,
            "a seam {:.0} % of the height from both hands: {s:?}",
            100.0 * to_hand / height
        );
    }
    assert!(far(&load(&dir.join("neutral_apose.obj"))).is_empty());
}

/// Issue #18: arms held forward with the hands overlapping. The seams between the two
/// hands are cut from the solid, and each hand's tip used to stop where the overlap
/// starts, 5.5 % of the height short of the fingertips; it now grows across them.
#[test]
fn overlapping_hands_reach_their_fingertips() {
    let Some(cases) = shared_cases() else {
        eprintln!("skipped: no ../shared/data/humans");
        return;
    };
    let path = cases.join("male_arms_forward.obj");
    let g = load(&path);
    let (_, r) = slicerig::pipeline::skeleton_of(&path, &g, &SkeletonParams::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let truth: serde_json::Value = serde_json::from_slice(
        &std::fs::read(cases.join("male_arms_forward.joints.json")).expect("joints"),
    )
    .expect("parse");
    let h = truth["height"].as_f64().unwrap_or(1.0) as f32;
    let labels =
        std::fs::read_to_string(cases.join("male_arms_forward.segments.txt")).expect("segments");
    let labels: Vec<&str> = labels.split_whitespace().collect();
    let sk = &r.skeleton;
    for (hand, wrist) in [("leftHand", "leftHand"), ("rightHand", "rightHand")] {
        let w = &truth["joints"][wrist];
        let w = Vec3::new(
            w[0].as_f64().unwrap_or(0.0) as f32,
            w[1].as_f64().unwrap_or(0.0) as f32,
            w[2].as_f64().unwrap_or(0.0) as f32,
        );
        // The hand's fingertip: its vertex farthest from the wrist.
        let tip = g
            .positions
            .iter()
            .zip(&labels)
            .filter(|(_, l)| **l == hand)
            .map(|(p, _)| *p)
            .max_by(|a, b| a.distance(w).total_cmp(&b.distance(w)))
            .expect("hand vertices");
        let near = sk.tips[1..3]
            .iter()
            .copied()
            .chain(sk.nodes.iter().map(|n| n.position))
            .map(|q| q.distance(tip))
            .fold(f32::INFINITY, f32::min);
        assert!(
            near < 0.03 * h,
            "{hand}: {:.1} % of the height from the skeleton",
            100.0 * near / h
        );
    }
}
