//! The mapping and the retargeting on hand-built skeletons: a Mixamo-like T-pose with
//! fingers, the same under an extra root with twist bones on the side, and the same with
//! names that say nothing.

use glam::{Quat, Vec3};

use super::*;
use crate::rig::Bone;

/// (name, parent, world position at rest) — a 1.75 m T-pose, y up, facing +z, left = +x.
fn humanoid() -> Vec<(&'static str, Option<&'static str>, Vec3)> {
    let v = Vec3::new;
    let mut j = vec![
        ("Hips", None, v(0.0, 1.0, 0.0)),
        ("Spine", Some("Hips"), v(0.0, 1.1, 0.0)),
        ("Spine1", Some("Spine"), v(0.0, 1.25, 0.0)),
        ("Neck", Some("Spine1"), v(0.0, 1.5, 0.0)),
        ("Head", Some("Neck"), v(0.0, 1.6, 0.02)),
        ("HeadTop_End", Some("Head"), v(0.0, 1.75, 0.02)),
    ];
    for (side, s) in [("Left", 1.0f32), ("Right", -1.0)] {
        let name = |n: &str| -> &'static str { Box::leak(format!("{side}{n}").into_boxed_str()) };
        let p = |n: &str| -> Option<&'static str> { Some(name(n)) };
        j.extend([
            (name("Shoulder"), Some("Spine1"), v(0.05 * s, 1.45, 0.0)),
            (name("Arm"), p("Shoulder"), v(0.18 * s, 1.45, 0.0)),
            (name("ForeArm"), p("Arm"), v(0.46 * s, 1.45, 0.0)),
            (name("Hand"), p("ForeArm"), v(0.72 * s, 1.45, 0.0)),
            (name("HandMiddle1"), p("Hand"), v(0.81 * s, 1.45, 0.0)),
            (
                name("HandMiddle_End"),
                p("HandMiddle1"),
                v(0.88 * s, 1.45, 0.0),
            ),
            (name("HandThumb1"), p("Hand"), v(0.76 * s, 1.44, 0.04)),
            (
                name("HandThumb_End"),
                p("HandThumb1"),
                v(0.80 * s, 1.43, 0.07),
            ),
            (name("UpLeg"), Some("Hips"), v(0.09 * s, 0.95, 0.0)),
            (name("Leg"), p("UpLeg"), v(0.09 * s, 0.52, 0.0)),
            (name("Foot"), p("Leg"), v(0.09 * s, 0.08, -0.02)),
            (name("ToeBase"), p("Foot"), v(0.09 * s, 0.02, 0.12)),
            (name("Toe_End"), p("ToeBase"), v(0.09 * s, 0.02, 0.2)),
        ]);
    }
    j
}

/// A clip of `frames` rest frames over the given joints.
fn clip_of(joints: &[(&str, Option<&str>, Vec3)], frames: usize) -> Clip {
    let index = |n: &str| joints.iter().position(|j| j.0 == n);
    let joints: Vec<ClipJoint> = joints
        .iter()
        .map(|(name, parent, pos)| {
            let p = parent.and_then(index);
            ClipJoint {
                name: name.to_string(),
                parent: p,
                offset: *pos - p.map(|p| joints[p].2).unwrap_or(Vec3::ZERO),
                rest: Quat::IDENTITY,
            }
        })
        .collect();
    let pose = Pose {
        root: joints[0].offset,
        local: vec![Quat::IDENTITY; joints.len()],
    };
    Clip {
        name: "test".into(),
        joints,
        frame_time: 1.0 / 30.0,
        frames: vec![pose; frames],
    }
}

fn mapped(map: &BoneMap, clip: &Clip, bone: Bone) -> Option<(String, String)> {
    map.get(bone).map(|s| {
        (
            clip.joints[s.joint].name.clone(),
            clip.joints[s.end].name.clone(),
        )
    })
}

fn pair(a: &str, b: &str) -> Option<(String, String)> {
    Some((a.to_string(), b.to_string()))
}

#[test]
fn a_mixamo_like_skeleton_maps_bone_for_bone() {
    let clip = clip_of(&humanoid(), 1);
    let map = map_skeleton(&clip).unwrap();
    assert_eq!(clip.joints[map.pelvis].name, "Hips");
    assert_eq!(
        mapped(&map, &clip, Bone::LeftUpperArm),
        pair("LeftArm", "LeftForeArm")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::RightLowerArm),
        pair("RightForeArm", "RightHand")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::LeftHand),
        pair("LeftHand", "LeftHandMiddle1")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::LeftShoulder),
        pair("LeftShoulder", "LeftArm")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::RightUpperLeg),
        pair("RightUpLeg", "RightLeg")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::LeftFoot),
        pair("LeftFoot", "LeftToeBase")
    );
    assert_eq!(
        mapped(&map, &clip, Bone::LeftToes),
        pair("LeftToeBase", "LeftToe_End")
    );
    assert_eq!(mapped(&map, &clip, Bone::Neck), pair("Neck", "Head"));
    assert_eq!(mapped(&map, &clip, Bone::Head), pair("Head", "HeadTop_End"));
    assert!(!map.torso.is_empty());
}

#[test]
fn an_extra_root_twist_bones_and_meaningless_names_do_not_change_the_map() {
    let mut joints = humanoid();
    joints.insert(0, ("root", None, Vec3::ZERO));
    joints[1].1 = Some("root");
    joints.push((
        "LeftForeArmTwist",
        Some("LeftForeArm"),
        Vec3::new(0.6, 1.45, 0.0),
    ));
    joints.push((
        "RightUpLegTwist",
        Some("RightUpLeg"),
        Vec3::new(-0.09, 0.75, 0.0),
    ));
    let named = clip_of(&joints, 1);
    let map = map_skeleton(&named).unwrap();
    assert_eq!(named.joints[map.pelvis].name, "Hips");
    assert_eq!(
        mapped(&map, &named, Bone::LeftLowerArm),
        pair("LeftForeArm", "LeftHand")
    );
    assert_eq!(
        mapped(&map, &named, Bone::RightUpperLeg),
        pair("RightUpLeg", "RightLeg")
    );

    // Names that say nothing: left and right from the feet, which point to the front.
    let mut anonymous = named.clone();
    for (i, j) in anonymous.joints.iter_mut().enumerate() {
        j.name = format!("j{i}");
    }
    let blind = map_skeleton(&anonymous).unwrap();
    for b in Bone::ALL {
        assert_eq!(map.get(b), blind.get(b), "{b:?}");
    }
}

#[test]
fn a_skeleton_that_is_not_a_human_is_refused_with_the_reason() {
    let v = Vec3::new;
    let chain = clip_of(
        &[
            ("a", None, v(0.0, 0.0, 0.0)),
            ("b", Some("a"), v(0.0, 1.0, 0.0)),
        ],
        1,
    );
    assert!(map_skeleton(&chain).unwrap_err().contains("joints"));
    let mut three_legs = humanoid();
    three_legs.retain(|j| !j.0.starts_with("Right"));
    let err = map_skeleton(&clip_of(&three_legs, 1)).unwrap_err();
    assert!(err.contains("limb ends"), "{err}");
}

/// A target from the same joints: the rig's bones with local +Y along each bone.
fn target_of(clip: &Clip) -> Target {
    let (_, rest) = clip.rest_world();
    let find = |n: &str| clip.joints.iter().position(|j| j.name == n).unwrap();
    let bones = [
        (Bone::Hips, "Hips", "Spine"),
        (Bone::Spine, "Spine", "Spine1"),
        (Bone::Chest, "Spine1", "Neck"),
        (Bone::Neck, "Neck", "Head"),
        (Bone::Head, "Head", "HeadTop_End"),
        (Bone::LeftUpperArm, "LeftArm", "LeftForeArm"),
        (Bone::LeftLowerArm, "LeftForeArm", "LeftHand"),
        (Bone::LeftHand, "LeftHand", "LeftHandMiddle_End"),
        (Bone::LeftUpperLeg, "LeftUpLeg", "LeftLeg"),
        (Bone::LeftLowerLeg, "LeftLeg", "LeftFoot"),
        (Bone::LeftFoot, "LeftFoot", "LeftToeBase"),
        (Bone::RightUpperLeg, "RightUpLeg", "RightLeg"),
        (Bone::RightLowerLeg, "RightLeg", "RightFoot"),
        (Bone::RightFoot, "RightFoot", "RightToeBase"),
    ];
    let parent = |b: Bone| -> Option<usize> {
        let p = match b {
            Bone::LeftUpperArm => Bone::Chest,
            other => other.parent()?,
        };
        bones.iter().position(|x| x.0 == p)
    };
    let joints: Vec<crate::export::ExportJoint> = bones
        .iter()
        .map(|&(b, h, t)| crate::export::ExportJoint {
            name: b.vrm().into(),
            parent: parent(b),
            head: rest[find(h)],
            tail: rest[find(t)],
            roll_hint: Vec3::Z,
        })
        .collect();
    let bones: Vec<Bone> = bones.iter().map(|b| b.0).collect();
    crate::pipeline::motion_target(&joints, &bones, Vec3::Y)
}

#[test]
fn the_rest_pose_retargets_to_the_rest_pose_and_a_bent_elbow_to_a_bent_elbow() {
    let mut clip = clip_of(&humanoid(), 2);
    let elbow = clip
        .joints
        .iter()
        .position(|j| j.name == "LeftForeArm")
        .unwrap();
    // Frame 1: the left forearm turned 90° about y, from +x to −z (backwards).
    clip.frames[1].local[elbow] = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let map = map_skeleton(&clip).unwrap();
    let target = target_of(&clip);
    let anim = retarget(&clip, &map, &target).unwrap();
    assert_eq!(anim.times.len(), 2);
    // Frame 0 is the rest: every local rotation is the rest's.
    let rest_local = |i: usize| {
        let b = &target.bones[i];
        let parent = b
            .parent
            .map(|p| target.bones[p].rest)
            .unwrap_or(Quat::IDENTITY);
        parent.inverse() * b.rest
    };
    for i in 0..target.bones.len() {
        let q = anim.rotations[i][0];
        assert!(
            q.dot(rest_local(i)).abs() > 0.9999,
            "{:?}",
            target.bones[i].bone
        );
    }
    // Frame 1: the rig's forearm points where the clip's does.
    let fore = target
        .bones
        .iter()
        .position(|b| b.bone == Bone::LeftLowerArm)
        .unwrap();
    let mut world = Quat::IDENTITY;
    let mut chain = vec![fore];
    while let Some(p) = target.bones[*chain.last().unwrap()].parent {
        chain.push(p);
    }
    for &i in chain.iter().rev() {
        world *= anim.rotations[i][1];
    }
    let dir = world
        * (target.bones[fore].rest.inverse() * (target.bones[fore].tail - target.bones[fore].head));
    assert!(dir.normalize().dot(Vec3::NEG_Z) > 0.999, "{dir:?}");
    // The feet stay where they were: the hips do not move.
    assert!((anim.hips_translation[1] - target.bones[0].head).length() < 1e-4);
}

#[test]
fn bones_in_two_pieces_are_one_bone_when_the_clip_bends_the_limb_elsewhere() {
    // MakeHuman-style: each thigh in two pieces with a twist joint between them.
    let mut joints = humanoid();
    for (side, s) in [("Left", 1.0f32), ("Right", -1.0)] {
        let twist: &'static str = Box::leak(format!("{side}UpLegTwist").into_boxed_str());
        let up_leg: &'static str = Box::leak(format!("{side}UpLeg").into_boxed_str());
        let at = joints
            .iter()
            .position(|j| j.0 == format!("{side}Leg"))
            .unwrap();
        joints[at].1 = Some(twist);
        joints.push((twist, Some(up_leg), Vec3::new(0.09 * s, 0.735, 0.0)));
    }
    // Parents before children: the twist joints move up before the knees.
    let names = joints_names(&joints);
    joints.sort_by_key(|j| {
        let mut depth = 0;
        let mut p = j.1;
        while let Some(name) = p {
            depth += 1;
            p = humanoid_parent(&names, name);
        }
        depth
    });
    let mut clip = clip_of(&joints, 1);
    let still = map_skeleton(&clip);
    assert!(
        still.is_err(),
        "a clip that holds the legs still cannot tell the pieces"
    );
    // The left knee bends 60°; the right leg stays straight.
    let knee = clip
        .joints
        .iter()
        .position(|j| j.name == "LeftLeg")
        .unwrap();
    clip.frames[0].local[knee] = Quat::from_rotation_x(1.0);
    let map = map_skeleton(&clip).unwrap();
    for side in ["Left", "Right"] {
        let bone = if side == "Left" {
            Bone::LeftUpperLeg
        } else {
            Bone::RightUpperLeg
        };
        let s = map.get(bone).unwrap();
        assert_eq!(clip.joints[s.from].name, format!("{side}UpLeg"));
        assert_eq!(clip.joints[s.joint].name, format!("{side}UpLegTwist"));
        assert_eq!(clip.joints[s.end].name, format!("{side}Leg"));
    }
    assert_eq!(
        mapped(&map, &clip, Bone::RightLowerLeg),
        pair("RightLeg", "RightFoot")
    );
}

fn joints_names(
    joints: &[(&'static str, Option<&'static str>, Vec3)],
) -> Vec<(&'static str, Option<&'static str>)> {
    joints.iter().map(|j| (j.0, j.1)).collect()
}

fn humanoid_parent(
    names: &[(&'static str, Option<&'static str>)],
    name: &str,
) -> Option<&'static str> {
    names.iter().find(|j| j.0 == name).and_then(|j| j.1)
}
