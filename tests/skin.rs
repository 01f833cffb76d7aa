//! Skin weights as an animator meets them: bend the left elbow and look at the mesh.

mod common;
use common::*;
use glam::{Mat4, Quat, Vec3};
use slicerig::pipeline::{rig_file, OutFrame, RigOptions, SurfaceMode};
use slicerig::rig::Bone;

fn options() -> RigOptions {
    RigOptions {
        params: Default::default(),
        naming: slicerig::rig::Naming::Vrm,
        frame: OutFrame::Input,
        up: None,
        front: None,
        allow_doubtful: false,
        surface: SurfaceMode::Points,
        faces: None,
    }
}

/// Is `j` the joint `root` or below it?
fn below(rig: &slicerig::rig::Rig, mut j: usize, root: usize) -> bool {
    loop {
        if j == root {
            return true;
        }
        match rig.joints[j].parent {
            Some(p) => j = p,
            None => return false,
        }
    }
}

#[test]
fn bending_the_left_elbow_moves_the_left_hand_and_nothing_else() {
    let out = rig_file(&samples().join("mesh.obj"), &options()).expect("rig");
    let rig = &out.rig;
    let elbow = rig.index(Bone::LeftLowerArm).expect("elbow");
    let e = rig.joints[elbow].position;
    let forearm = (rig.joints[elbow].tail - e).normalize();
    let axis = forearm.cross(rig.up).normalize_or(rig.front);
    let pose = Mat4::from_translation(e)
        * Mat4::from_quat(Quat::from_axis_angle(axis, std::f32::consts::FRAC_PI_2))
        * Mat4::from_translation(-e);
    let h = out.skeleton.height;
    let dominant = |w: &[(u16, f32); 4]| {
        w.iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|x| x.0 as usize)
            .unwrap_or(0)
    };
    let (mut hand, mut hand_ok, mut still, mut still_ok) = (0, 0, 0, 0);
    for (v, w) in out.geometry.positions.iter().zip(&out.weights) {
        let moved: Vec3 = w
            .iter()
            .map(|&(j, wt)| {
                wt * if below(rig, j as usize, elbow) {
                    pose.transform_point3(*v)
                } else {
                    *v
                }
            })
            .sum();
        let d = (moved - *v).length();
        // Never farther than a rigid turn of the forearm would take it.
        assert!(
            d <= (*v - e).length() * 2f32.sqrt() + 1e-4,
            "a vertex moved {d}"
        );
        let bone = rig.joints[dominant(w)].bone;
        if bone == Bone::LeftHand {
            hand += 1;
            if (moved - pose.transform_point3(*v)).length() < 0.005 * h {
                hand_ok += 1;
            }
        }
        if matches!(
            bone,
            Bone::RightHand | Bone::Hips | Bone::Spine | Bone::Head | Bone::RightLowerArm
        ) {
            still += 1;
            if d < 0.005 * h {
                still_ok += 1;
            }
        }
    }
    assert!(hand > 500, "only {hand} left-hand vertices");
    assert!(
        hand_ok as f32 >= 0.98 * hand as f32,
        "{hand_ok} of {hand} left-hand vertices follow the forearm"
    );
    assert_eq!(still_ok, still, "right hand and torso vertices moved");
}

#[test]
fn every_vertex_and_point_is_weighted_with_at_most_four_bones_summing_to_one() {
    for name in ["mesh.obj", "scan.ply"] {
        let out = rig_file(&samples().join(name), &options()).expect("rig");
        assert_eq!(out.weights.len(), out.geometry.positions.len());
        for w in &out.weights {
            let sum: f32 = w.iter().map(|x| x.1).sum();
            assert!((sum - 1.0).abs() < 1e-4, "{name}: weights sum to {sum}");
            assert!(w
                .iter()
                .all(|x| x.1 >= 0.0 && (x.0 as usize) < out.rig.joints.len()));
        }
    }
}

/// The segment a joint's weights stand for, as the scorer counts them.
fn segment(b: Bone) -> &'static str {
    use Bone::*;
    match b {
        Hips | Spine | Chest | UpperChest | LeftShoulder | RightShoulder => "spine",
        Neck => "neck",
        Head => "head",
        LeftUpperArm => "leftUpperArm",
        LeftLowerArm => "leftLowerArm",
        LeftHand => "leftHand",
        RightUpperArm => "rightUpperArm",
        RightLowerArm => "rightLowerArm",
        RightHand => "rightHand",
        LeftUpperLeg => "leftUpperLeg",
        LeftLowerLeg => "leftLowerLeg",
        LeftFoot | LeftToes => "leftFoot",
        RightUpperLeg => "rightUpperLeg",
        RightLowerLeg => "rightLowerLeg",
        RightFoot | RightToes => "rightFoot",
    }
}

/// The share of the points of the rig of `cloud` (a cloud of the shared case `case`)
/// whose strongest joint is the artists' segment of the nearest mesh vertex.
fn segment_share(dir: &std::path::Path, case: &str, cloud: &std::path::Path) -> f32 {
    let mesh = load(&dir.join(format!("{case}.obj")));
    let labels: Vec<String> = std::fs::read_to_string(dir.join(format!("{case}.segments.txt")))
        .expect("segments")
        .split_whitespace()
        .map(|s| {
            if s.ends_with("Shoulder") {
                "spine".to_string()
            } else {
                s.to_string()
            }
        })
        .collect();
    let mut tree: kiddo::KdTree<f32, 3> = kiddo::KdTree::new();
    for (i, p) in mesh.positions.iter().enumerate() {
        tree.add(&p.to_array(), i as u64);
    }
    let out = rig_file(cloud, &options()).expect("rig");
    let mut right = 0usize;
    for (p, w) in out.geometry.positions.iter().zip(&out.weights) {
        let nearest = tree
            .nearest_one::<kiddo::SquaredEuclidean>(&p.to_array())
            .item as usize;
        let j = w
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|x| x.0 as usize)
            .unwrap_or(0);
        if segment(out.rig.joints[j].bone) == labels[nearest] {
            right += 1;
        }
    }
    right as f32 / out.weights.len() as f32
}

#[test]
fn dense_clouds_are_weighted_by_body_segment() {
    let Some(dir) = shared_cases() else {
        eprintln!("../shared is absent: skipped");
        return;
    };
    let mut shares = Vec::new();
    for case in ["male_apose", "female_walk", "heavy_crouch", "neutral_tpose"] {
        let share = segment_share(&dir, case, &dir.join(format!("{case}.ply")));
        eprintln!(
            "{case}: {:.1} % of cloud points on the right segment",
            share * 100.0
        );
        shares.push(share);
    }
    shares.sort_by(f32::total_cmp);
    let median = 0.5 * (shares[1] + shares[2]);
    assert!(median >= 0.85, "median {:.1} %", median * 100.0);
}

/// Over `--max-points` and the dense-cloud limit (300,000 each): the skeleton is read
/// from a subsample and the territories cell by cell, and every point is still weighted
/// by its body segment.
#[test]
fn a_huge_cloud_is_subsampled_for_the_skeleton_and_weighted_everywhere() {
    let Some(dir) = shared_cases() else {
        eprintln!("../shared is absent: skipped");
        return;
    };
    let mesh = load(&dir.join("neutral_apose.obj"));
    let pts = slicerig::io::sample_surface(&mesh, 400_000, 3);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("huge_cloud.ply");
    std::fs::write(&path, slicerig::io::ply_points_bytes(&pts)).expect("write the cloud");
    let share = segment_share(&dir, "neutral_apose", &path);
    let _ = std::fs::remove_file(&path);
    eprintln!(
        "{:.1} % of 400,000 points on the right segment",
        share * 100.0
    );
    assert!(share >= 0.9, "{:.1} %", share * 100.0);
}
