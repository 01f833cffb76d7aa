//! A clip's motion re-expressed for the rig's own rest pose.
//!
//! The two bodies' frames are matched first: up from the pelvis to the neck, taken as the
//! world axis it is near (clips and rigs are authored Y-up or Z-up: a spine that leans in
//! the rest pose does not tilt the whole motion), left from the right hip to the left.
//!
//! Each rig bone takes the motion of the source bone that plays it (see [`super::map`]): the
//! source bone's change of orientation from its rest (its world "delta"), brought into the
//! rig's frame, applied after the rotation that turns the rig bone's rest direction onto the
//! source bone's rest direction. So at every frame the rig bone points where the source bone
//! points, and turns about itself as the source bone does. Bones the source lacks follow
//! their parent rigidly. The hips travel as the source's pelvis does, scaled by leg length,
//! and rise and fall so that the foot point nearest the floor in the source (ankle, ball or
//! toes) is as high above its rest height on the rig (so a planted foot stays planted), and
//! no foot point sinks below the rig's feet at rest.

use glam::{Mat3, Mat4, Quat, Vec3};

use super::map::BoneMap;
use super::Clip;
use crate::rig::Bone;

/// A rig bone at rest, in the output frame.
#[derive(Clone, Debug)]
pub struct TargetBone {
    pub bone: Bone,
    /// Index of the parent bone (earlier in the list); `None` for the hips only.
    pub parent: Option<usize>,
    pub head: Vec3,
    pub tail: Vec3,
    /// The bone's rest rotation in the output frame (its node's world rotation).
    pub rest: Quat,
}

/// The rig to animate.
#[derive(Clone, Debug)]
pub struct Target {
    pub bones: Vec<TargetBone>,
    /// World transform of the node that holds the hips (the identity for slicerig's glb).
    pub root_parent: Mat4,
    /// The body's up in the output frame when the rig knows it (else read from the bones).
    pub up: Option<Vec3>,
}

/// The retargeted motion: per bone and frame, the node's local rotation; per frame, the hips
/// node's local translation.
#[derive(Clone, Debug)]
pub struct Animation {
    pub name: String,
    pub times: Vec<f32>,
    /// `rotations[bone][frame]`, bones in the target's order.
    pub rotations: Vec<Vec<Quat>>,
    pub hips_translation: Vec<Vec3>,
}

/// Beyond this angle between a rig bone's rest direction and its source bone's, the source
/// bone points elsewhere (a jaw for a head, a thumb for a hand) and is not aligned.
const MAX_ALIGN_DEG: f32 = 100.0;

/// How each rig bone follows the source: the source joint whose world delta it takes and
/// the fixed alignment applied before it; `None` follows the parent rigidly.
struct Follow {
    joint: usize,
    align: Quat,
}

/// Retargets `clip` onto `target`. Errors name what is missing in plain words.
pub fn retarget(clip: &Clip, map: &BoneMap, target: &Target) -> Result<Animation, String> {
    let bones = &target.bones;
    let index = |b: Bone| bones.iter().position(|t| t.bone == b);
    let hips = index(Bone::Hips).ok_or("the rig has no hips bone")?;
    let (rest_rot, rest_pos) = clip.rest_world();
    let frames = Frames::new(clip, map, target, &rest_pos)?;

    let follow: Vec<Option<Follow>> = bones
        .iter()
        .map(|tb| follow_of(tb, map, target, &rest_pos, &frames.c))
        .collect();
    let c = frames.c;
    let c_inv = c.inverse();
    let parent_rot = Quat::from_mat4(&target.root_parent).normalize();

    let n = clip.frames.len();
    let mut rotations = vec![Vec::with_capacity(n); bones.len()];
    let mut hips_translation = Vec::with_capacity(n);
    let (mut rot, mut pos) = (Vec::new(), Vec::new());
    let mut world = vec![Quat::IDENTITY; bones.len()];
    for pose in &clip.frames {
        clip.world(pose, &mut rot, &mut pos);
        for (i, tb) in bones.iter().enumerate() {
            world[i] = match (&follow[i], tb.parent) {
                (Some(fl), _) => {
                    let delta = rot[fl.joint] * rest_rot[fl.joint].inverse();
                    (c * delta * c_inv * fl.align * tb.rest).normalize()
                }
                (None, Some(p)) => (world[p] * bones[p].rest.inverse() * tb.rest).normalize(),
                (None, None) => tb.rest,
            };
        }
        for (i, tb) in bones.iter().enumerate() {
            let parent = tb.parent.map(|p| world[p]).unwrap_or(parent_rot);
            let mut q = (parent.inverse() * world[i]).normalize();
            if let Some(prev) = rotations[i].last() {
                if q.dot(*prev) < 0.0 {
                    q = -q;
                }
            }
            rotations[i].push(q);
        }
        let h = frames.hips_at(&pos, bones, &world, hips);
        hips_translation.push(target.root_parent.inverse().transform_point3(h));
    }
    Ok(Animation {
        name: clip.name.clone(),
        times: (0..n).map(|f| f as f32 * clip.frame_time).collect(),
        rotations,
        hips_translation,
    })
}

/// What follows which source joint, with its alignment.
fn follow_of(
    tb: &TargetBone,
    map: &BoneMap,
    target: &Target,
    rest_pos: &[Vec3],
    c: &Quat,
) -> Option<Follow> {
    if tb.bone == Bone::Hips {
        return Some(Follow {
            joint: map.pelvis,
            align: Quat::IDENTITY,
        });
    }
    let seg = match tb.bone {
        Bone::Spine | Bone::Chest | Bone::UpperChest => {
            map.torso_at(torso_fraction(tb, target)?)?
        }
        b => map.get(b)?,
    };
    let source = (*c * (rest_pos[seg.end] - rest_pos[seg.from])).try_normalize()?;
    let own = (tb.tail - tb.head).try_normalize();
    let long = matches!(
        tb.bone,
        Bone::LeftUpperArm
            | Bone::LeftLowerArm
            | Bone::RightUpperArm
            | Bone::RightLowerArm
            | Bone::LeftUpperLeg
            | Bone::LeftLowerLeg
            | Bone::RightUpperLeg
            | Bone::RightLowerLeg
    );
    // The head's source bone may point at an eye or the jaw: the body frames, already
    // aligned, hold the head as it is.
    let align = match own {
        _ if tb.bone == Bone::Head => Quat::IDENTITY,
        Some(own) if long || own.dot(source) >= MAX_ALIGN_DEG.to_radians().cos() => {
            Quat::from_rotation_arc(own, source)
        }
        _ => Quat::IDENTITY,
    };
    Some(Follow {
        joint: seg.joint,
        align,
    })
}

/// Where the middle of a torso bone lies between the rig's hips (0) and neck (1), by length.
fn torso_fraction(tb: &TargetBone, target: &Target) -> Option<f32> {
    let get = |b: Bone| target.bones.iter().find(|t| t.bone == b);
    let hips = get(Bone::Hips)?;
    let neck = get(Bone::Neck).or_else(|| get(Bone::Head))?;
    let chain = [Bone::Hips, Bone::Spine, Bone::Chest, Bone::UpperChest];
    let mut total = 0.0;
    let mut mid = None;
    let mut last = hips.head;
    for b in chain.iter().skip(1).filter_map(|&b| get(b)) {
        total += b.head.distance(last);
        last = b.head;
        if b.bone == tb.bone {
            mid = Some(total + 0.5 * b.head.distance(b.tail));
        }
    }
    total += neck.head.distance(last);
    Some(mid? / total.max(f32::EPSILON))
}

/// A point of a foot, on the source and on the rig: the ankle, the ball, the toes' tip.
struct FootPoint {
    /// The source joint, and its height when it stands on the floor (a low percentile of
    /// its height over the clip: the ends of motion capture skeletons are noisy).
    source: usize,
    source_contact: f32,
    /// The rig bone whose tail it is, and the tail's height at rest.
    bone: usize,
    rest_height: f32,
}

/// The share of frames a foot point is taken to be at or below its contact height.
const CONTACT_PERCENTILE: f32 = 0.05;

/// The frame change and the root's travel.
struct Frames {
    /// Rotation from the clip's world to the output frame (body axes onto body axes).
    c: Quat,
    /// Rig leg length over source leg length.
    scale: f32,
    up: Vec3,
    source_up: Vec3,
    hips_rest: Vec3,
    pelvis_start: Vec3,
    pelvis: usize,
    feet: Vec<FootPoint>,
    /// The lowest of the rig's foot points at rest: nothing goes below it.
    floor: f32,
}

impl Frames {
    fn new(clip: &Clip, map: &BoneMap, target: &Target, rest: &[Vec3]) -> Result<Self, String> {
        let bones = &target.bones;
        let get = |b: Bone| bones.iter().position(|t| t.bone == b);
        let head_of = |b: Bone| get(b).map(|i| bones[i].head);
        let (Some(hips), Some(lh), Some(rh)) = (
            get(Bone::Hips),
            head_of(Bone::LeftUpperLeg),
            head_of(Bone::RightUpperLeg),
        ) else {
            return Err("the rig lacks its hips or a leg".into());
        };
        let neck = head_of(Bone::Neck)
            .or_else(|| head_of(Bone::Head))
            .ok_or("the rig has no neck or head")?;
        let t_up = target
            .up
            .unwrap_or_else(|| snap_to_axis(neck - bones[hips].head));
        let t_axes =
            body_axes(t_up, lh - rh).ok_or("the rig's hips, neck and legs are in a line")?;
        let seg = |b: Bone| map.get(b).ok_or(format!("the clip has no {}", b.vrm()));
        let (sl, sr) = (seg(Bone::LeftUpperLeg)?, seg(Bone::RightUpperLeg)?);
        let s_neck = map
            .get(Bone::Neck)
            .or(map.get(Bone::Head))
            .ok_or("the clip has no neck or head")?;
        let s_axes = body_axes(
            snap_to_axis(rest[s_neck.joint] - rest[map.pelvis]),
            rest[sl.joint] - rest[sr.joint],
        )
        .ok_or("the clip's pelvis, neck and legs are in a line")?;
        let c = Quat::from_mat3(&(t_axes * s_axes.transpose())).normalize();
        let scale = leg_ratio(map, target, rest)?;
        let (up, source_up) = (t_axes.col(1), s_axes.col(1));
        let (feet, floor) = foot_points(clip, map, target, up, source_up);
        let mut rot = Vec::new();
        let mut pos = Vec::new();
        let pelvis_start = match clip.frames.first() {
            Some(p) => {
                clip.world(p, &mut rot, &mut pos);
                pos[map.pelvis]
            }
            None => rest[map.pelvis],
        };
        Ok(Frames {
            c,
            scale,
            up,
            source_up,
            hips_rest: bones[hips].head,
            pelvis_start,
            pelvis: map.pelvis,
            feet,
            floor,
        })
    }

    /// The hips' world position at a frame: the pelvis's travel across the floor, scaled;
    /// and the height that puts the foot point nearest its contact as high above its own
    /// rest height as the source's is above its contact — never a foot point below the floor.
    fn hips_at(&self, pos: &[Vec3], bones: &[TargetBone], world: &[Quat], hips: usize) -> Vec3 {
        let travel = self.c * (pos[self.pelvis] - self.pelvis_start) * self.scale;
        let across = travel - self.up * self.up.dot(travel);
        let base = self.hips_rest + across;
        if self.feet.is_empty() {
            return base;
        }
        // The rig's joints relative to the hips, by forward kinematics.
        let mut heads = vec![Vec3::ZERO; bones.len()];
        for (i, tb) in bones.iter().enumerate() {
            if let Some(p) = tb.parent {
                heads[i] =
                    heads[p] + world[p] * (bones[p].rest.inverse() * (tb.head - bones[p].head));
            }
        }
        let hips_height = self.up.dot(bones[hips].head);
        let height_now = |f: &FootPoint| {
            let tb = &bones[f.bone];
            let tail = heads[f.bone] + world[f.bone] * (tb.rest.inverse() * (tb.tail - tb.head));
            hips_height + tail.dot(self.up)
        };
        let above =
            |f: &FootPoint| self.scale * (pos[f.source].dot(self.source_up) - f.source_contact);
        let planted = self
            .feet
            .iter()
            .min_by(|a, b| above(a).total_cmp(&above(b)));
        let mut lift = planted
            .map(|f| f.rest_height + above(f) - height_now(f))
            .unwrap_or(0.0);
        for f in &self.feet {
            lift = lift.max(self.floor - height_now(f));
        }
        base + self.up * lift
    }
}

/// The rig's leg length over the source's (thighs and shins of both legs).
fn leg_ratio(map: &BoneMap, target: &Target, rest: &[Vec3]) -> Result<f32, String> {
    const LEG: [Bone; 4] = [
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
    ];
    let source: f32 = LEG
        .iter()
        .filter_map(|&b| map.get(b))
        .map(|s| rest[s.end].distance(rest[s.from]))
        .sum();
    let rig: f32 = LEG
        .iter()
        .filter_map(|&b| target.bones.iter().find(|t| t.bone == b))
        .map(|t| t.head.distance(t.tail))
        .sum();
    if source <= 0.0 || rig <= 0.0 {
        return Err("a leg has no length".into());
    }
    Ok(rig / source)
}

/// The foot points both skeletons have (ankle, ball, toes' tip: the tails of the shin, the
/// foot and the toes), and the lowest of the rig's at rest.
fn foot_points(
    clip: &Clip,
    map: &BoneMap,
    target: &Target,
    up: Vec3,
    source_up: Vec3,
) -> (Vec<FootPoint>, f32) {
    let mut feet = Vec::new();
    for b in [
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::LeftToes,
        Bone::RightLowerLeg,
        Bone::RightFoot,
        Bone::RightToes,
    ] {
        let (Some(s), Some(i)) = (map.get(b), target.bones.iter().position(|t| t.bone == b)) else {
            continue;
        };
        feet.push(FootPoint {
            source: s.end,
            source_contact: 0.0,
            bone: i,
            rest_height: target.bones[i].tail.dot(up),
        });
    }
    let (mut rot, mut pos) = (Vec::new(), Vec::new());
    let mut heights: Vec<Vec<f32>> = vec![Vec::with_capacity(clip.frames.len()); feet.len()];
    for pose in &clip.frames {
        clip.world(pose, &mut rot, &mut pos);
        for (h, f) in heights.iter_mut().zip(&feet) {
            h.push(pos[f.source].dot(source_up));
        }
    }
    for (f, mut h) in feet.iter_mut().zip(heights) {
        h.sort_unstable_by(f32::total_cmp);
        let k = ((h.len() as f32 * CONTACT_PERCENTILE) as usize).min(h.len().saturating_sub(1));
        f.source_contact = h.get(k).copied().unwrap_or(0.0);
    }
    let floor = feet.iter().map(|f| f.rest_height).fold(f32::MAX, f32::min);
    (feet, floor)
}

/// Within this angle of a world axis, a body's up is taken as that axis.
const SNAP_DEG: f32 = 35.0;

/// `v`'s nearest world axis when it is within [`SNAP_DEG`] of it, else `v`.
fn snap_to_axis(v: Vec3) -> Vec3 {
    let Some(u) = v.try_normalize() else {
        return v;
    };
    let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
    let best = axes
        .into_iter()
        .max_by(|a, b| a.dot(u).total_cmp(&b.dot(u)))
        .unwrap_or(u);
    if best.dot(u) >= SNAP_DEG.to_radians().cos() {
        best
    } else {
        u
    }
}

/// Columns (left, up, front) of a body's frame from its up and left directions.
fn body_axes(up: Vec3, left: Vec3) -> Option<Mat3> {
    let up = up.try_normalize()?;
    let left = (left - up * up.dot(left)).try_normalize()?;
    let front = left.cross(up);
    Some(Mat3::from_cols(left, up, front))
}
