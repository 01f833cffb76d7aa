//! The humanoid rig: named joints at anatomical places on the curve skeleton, a
//! hierarchy rooted at the hips, the person's left told from their right.
//!
//! Joints sit on the skeleton's chains. Where a limb bends, the elbow or knee is at
//! the bend; where it is straight, at the place that human proportions give (joint
//! distances as fractions of standing height, measured along the limb from its
//! extremity, so they hold in any pose).

use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::{Quat, Vec3};

/// The bones of the rig, in hierarchy order (parents first).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Bone {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    LeftToes,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
    RightToes,
}

impl Bone {
    pub const ALL: [Bone; 21] = [
        Bone::Hips,
        Bone::Spine,
        Bone::Chest,
        Bone::Neck,
        Bone::Head,
        Bone::LeftShoulder,
        Bone::LeftUpperArm,
        Bone::LeftLowerArm,
        Bone::LeftHand,
        Bone::RightShoulder,
        Bone::RightUpperArm,
        Bone::RightLowerArm,
        Bone::RightHand,
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::LeftToes,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
        Bone::RightFoot,
        Bone::RightToes,
    ];

    pub fn parent(self) -> Option<Bone> {
        use Bone::*;
        Some(match self {
            Hips => return None,
            Spine | LeftUpperLeg | RightUpperLeg => Hips,
            Chest => Spine,
            Neck | LeftShoulder | RightShoulder => Chest,
            Head => Neck,
            LeftUpperArm => LeftShoulder,
            LeftLowerArm => LeftUpperArm,
            LeftHand => LeftLowerArm,
            RightUpperArm => RightShoulder,
            RightLowerArm => RightUpperArm,
            RightHand => RightLowerArm,
            LeftLowerLeg => LeftUpperLeg,
            LeftFoot => LeftLowerLeg,
            LeftToes => LeftFoot,
            RightLowerLeg => RightUpperLeg,
            RightFoot => RightLowerLeg,
            RightToes => RightFoot,
        })
    }

    /// The VRM 1.0 humanoid bone name.
    pub fn vrm(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "hips",
            Spine => "spine",
            Chest => "chest",
            Neck => "neck",
            Head => "head",
            LeftShoulder => "leftShoulder",
            LeftUpperArm => "leftUpperArm",
            LeftLowerArm => "leftLowerArm",
            LeftHand => "leftHand",
            RightShoulder => "rightShoulder",
            RightUpperArm => "rightUpperArm",
            RightLowerArm => "rightLowerArm",
            RightHand => "rightHand",
            LeftUpperLeg => "leftUpperLeg",
            LeftLowerLeg => "leftLowerLeg",
            LeftFoot => "leftFoot",
            LeftToes => "leftToes",
            RightUpperLeg => "rightUpperLeg",
            RightLowerLeg => "rightLowerLeg",
            RightFoot => "rightFoot",
            RightToes => "rightToes",
        }
    }

    /// The Mixamo name (without the `mixamorig:` prefix).
    pub fn mixamo(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "Hips",
            Spine => "Spine",
            Chest => "Spine1",
            Neck => "Neck",
            Head => "Head",
            LeftShoulder => "LeftShoulder",
            LeftUpperArm => "LeftArm",
            LeftLowerArm => "LeftForeArm",
            LeftHand => "LeftHand",
            RightShoulder => "RightShoulder",
            RightUpperArm => "RightArm",
            RightLowerArm => "RightForeArm",
            RightHand => "RightHand",
            LeftUpperLeg => "LeftUpLeg",
            LeftLowerLeg => "LeftLeg",
            LeftFoot => "LeftFoot",
            LeftToes => "LeftToeBase",
            RightUpperLeg => "RightUpLeg",
            RightLowerLeg => "RightLeg",
            RightFoot => "RightFoot",
            RightToes => "RightToeBase",
        }
    }

    /// Blender / Rigify style, sides as `.L` / `.R`.
    pub fn blender(self) -> &'static str {
        use Bone::*;
        match self {
            Hips => "hips",
            Spine => "spine",
            Chest => "chest",
            Neck => "neck",
            Head => "head",
            LeftShoulder => "shoulder.L",
            LeftUpperArm => "upper_arm.L",
            LeftLowerArm => "forearm.L",
            LeftHand => "hand.L",
            RightShoulder => "shoulder.R",
            RightUpperArm => "upper_arm.R",
            RightLowerArm => "forearm.R",
            RightHand => "hand.R",
            LeftUpperLeg => "thigh.L",
            LeftLowerLeg => "shin.L",
            LeftFoot => "foot.L",
            LeftToes => "toe.L",
            RightUpperLeg => "thigh.R",
            RightLowerLeg => "shin.R",
            RightFoot => "foot.R",
            RightToes => "toe.R",
        }
    }
}

/// A naming preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Naming {
    Vrm,
    Mixamo { prefix: bool },
    Blender,
}

impl Naming {
    pub fn name(self, b: Bone) -> String {
        match self {
            Naming::Vrm => b.vrm().to_string(),
            Naming::Mixamo { prefix: true } => format!("mixamorig:{}", b.mixamo()),
            Naming::Mixamo { prefix: false } => b.mixamo().to_string(),
            Naming::Blender => b.blender().to_string(),
        }
    }
}

/// One joint of the rig.
#[derive(Clone, Debug)]
pub struct Joint {
    pub bone: Bone,
    pub parent: Option<usize>,
    pub position: Vec3,
    /// Where the bone points: its main child's joint, or an end point for leaves.
    pub tail: Vec3,
    /// 0 (a guess from proportions) to 1 (placed on a clear feature).
    pub confidence: f32,
}

/// The humanoid rig, in the frame of the skeleton it was built from.
#[derive(Clone, Debug)]
pub struct Rig {
    pub joints: Vec<Joint>,
    pub up: Vec3,
    pub front: Vec3,
    /// Standing height estimated from the skeleton (model units).
    pub height: f32,
}

impl Rig {
    pub fn get(&self, b: Bone) -> Option<&Joint> {
        self.joints.iter().find(|j| j.bone == b)
    }
    pub fn index(&self, b: Bone) -> Option<usize> {
        self.joints.iter().position(|j| j.bone == b)
    }
}

/// Sets each joint's `parent` to the index of its bone's parent bone in `joints`.
pub fn link_parents(joints: &mut [Joint]) {
    let bones: Vec<Bone> = joints.iter().map(|j| j.bone).collect();
    for j in joints.iter_mut() {
        j.parent = j
            .bone
            .parent()
            .and_then(|pb| bones.iter().position(|&b| b == pb));
    }
}

/// A polyline with arc-length lookups.
pub(crate) struct Polyline {
    pts: Vec<Vec3>,
    cum: Vec<f32>,
}

impl Polyline {
    pub(crate) fn new(pts: Vec<Vec3>) -> Self {
        let mut cum = vec![0.0];
        for w in pts.windows(2) {
            let last = *cum.last().unwrap_or(&0.0);
            cum.push(last + (w[1] - w[0]).length());
        }
        Polyline { pts, cum }
    }
    pub(crate) fn length(&self) -> f32 {
        *self.cum.last().unwrap_or(&0.0)
    }
    /// The arc length at each vertex, from 0 at the first.
    pub(crate) fn arcs(&self) -> &[f32] {
        &self.cum
    }
    /// The arc length at the vertex nearest `p` (none for an empty polyline).
    pub(crate) fn arc_at_nearest_vertex(&self, p: Vec3) -> Option<f32> {
        self.pts
            .iter()
            .zip(&self.cum)
            .min_by(|a, b| {
                (*a.0 - p)
                    .length_squared()
                    .total_cmp(&(*b.0 - p).length_squared())
            })
            .map(|(_, &s)| s)
    }
    /// The point at arc length `s` (clamped; extrapolated linearly past the ends).
    fn at(&self, s: f32) -> Vec3 {
        let n = self.pts.len();
        if n == 0 {
            return Vec3::ZERO;
        }
        if n == 1 {
            return self.pts[0];
        }
        let s = s.clamp(0.0, self.length());
        let k = self.cum.partition_point(|&c| c < s).clamp(1, n - 1);
        let (a, b) = (self.pts[k - 1], self.pts[k]);
        let seg = self.cum[k] - self.cum[k - 1];
        let t = if seg > 0.0 {
            (s - self.cum[k - 1]) / seg
        } else {
            0.0
        };
        a.lerp(b, t)
    }
    /// The first point whose straight-line distance from the start reaches `d`
    /// (interpolated along the segment that crosses it; the end if none does).
    fn at_distance_from_start(&self, d: f32) -> Vec3 {
        let Some(&start) = self.pts.first() else {
            return Vec3::ZERO;
        };
        for w in self.pts.windows(2) {
            let (da, db) = ((w[0] - start).length(), (w[1] - start).length());
            if da < d && db >= d {
                let t = if db > da { (d - da) / (db - da) } else { 0.0 };
                return w[0].lerp(w[1], t);
            }
        }
        *self.pts.last().unwrap_or(&start)
    }

    /// The point of strongest bend between arc lengths `lo` and `hi`, with the bend's
    /// depth (distance from the chord) — for elbows and knees.
    fn bend(&self, lo: f32, hi: f32) -> (f32, f32) {
        let a = self.at(lo);
        let b = self.at(hi);
        let chord = (b - a).normalize_or_zero();
        let mut best = ((lo + hi) * 0.5, 0.0f32);
        let steps = 40;
        for i in 1..steps {
            let s = lo + (hi - lo) * i as f32 / steps as f32;
            let p = self.at(s) - a;
            let d = (p - chord * p.dot(chord)).length();
            if d > best.1 {
                best = (s, d);
            }
        }
        best
    }
}

fn chain_polyline(sk: &CurveSkeleton, c: &Chain) -> Polyline {
    Polyline::new(sk.chain_points(c))
}

/// Proportions of an adult body as fractions of standing height, measured from the
/// surface tips (head top, fingertips, toe tips): medians over the dev bodies (four
/// MakeHuman shapes), in line with anthropometric tables. The elbow and knee move to
/// the limb's bend where it has one, the ankle to the shin–foot corner.
mod proportion {
    /// Head top to skull base (the head joint).
    pub const HEAD: f32 = 0.092;
    /// Head top to the base of the neck.
    pub const NECK: f32 = 0.154;
    /// Fingertip to wrist.
    pub const HAND: f32 = 0.111;
    /// Wrist to elbow, elbow to shoulder.
    pub const FOREARM: f32 = 0.143;
    pub const UPPER_ARM: f32 = 0.145;
    /// Toe tip to ankle.
    pub const FOOT: f32 = 0.115;
    /// Ankle to knee, knee to hip.
    pub const SHIN: f32 = 0.244;
    pub const THIGH: f32 = 0.246;
    /// How far the spine (and the hip joints, neck and skull base on it) lies behind
    /// the torso's geometric centre line.
    pub const SPINE_BACK: f32 = 0.011;
    /// The shoulder joint beside and below the base of the neck.
    pub const SHOULDER_OUT: f32 = 0.102;
    pub const SHOULDER_DOWN: f32 = 0.056;
}

/// Leg chain length (pelvis junction to toe tip, along the skeleton) over standing
/// height, and head + torso + leg chain length over standing height: both hold in any
/// pose, unlike the extent along up (a crouch is shorter, a raised arm taller).
const LEG_CHAIN: f32 = 0.645;
const BODY_CHAIN: f32 = 1.14;

/// Standing height from three estimates, robust to pose: the top of the head over the
/// floor (`head_top_height`, exact when standing), and the leg and body chain lengths
/// by proportion. The median of the three.
pub fn stature(sk: &CurveSkeleton, head_top_height: f32) -> f32 {
    let len = |c: &Chain| chain_polyline(sk, c).length();
    let leg = 0.5 * (len(&sk.legs[0]) + len(&sk.legs[1]));
    let body = len(&sk.head) + len(&sk.torso) + leg;
    let mut e = [head_top_height, leg / LEG_CHAIN, body / BODY_CHAIN];
    e.sort_by(f32::total_cmp);
    e[1]
}

/// The body's up from a rig: from the ankles to the base of the neck, which stays
/// vertical in standing, walking and crouching poses alike.
pub fn rig_up(rig: &Rig) -> Option<Vec3> {
    let p = |b: Bone| rig.get(b).map(|j| j.position);
    let ankles = (p(Bone::LeftFoot)? + p(Bone::RightFoot)?) * 0.5;
    (p(Bone::Neck)? - ankles).try_normalize()
}

/// Builds the rig from a curve skeleton. `up` and `front` are unit vectors in the
/// skeleton's frame; `height` the standing height (see [`stature`]).
pub fn build_rig(sk: &CurveSkeleton, up: Vec3, front: Vec3, height: f32) -> Rig {
    use proportion as p;
    let h = height;
    let left_dir = up.cross(front).normalize_or(Vec3::X);
    let torso = chain_polyline(sk, &sk.torso);
    let torso_mid = torso.at(torso.length() * 0.5);
    let side = |c: &Chain| {
        let pts = sk.chain_points(c);
        let mean = pts.iter().copied().sum::<Vec3>() / pts.len().max(1) as f32;
        (mean - torso_mid).dot(left_dir)
    };
    let (la, ra) = if side(&sk.arms[0]) >= side(&sk.arms[1]) {
        (0, 1)
    } else {
        (1, 0)
    };
    let (ll, rl) = if side(&sk.legs[0]) >= side(&sk.legs[1]) {
        (0, 1)
    } else {
        (1, 0)
    };

    // Polylines from the extremity inwards: s = 0 at the tip.
    // From the branch's surface tip inwards.
    let reversed = |c: &Chain, tip: Vec3| {
        let mut pts = sk.chain_points(c);
        pts.push(tip);
        pts.reverse();
        Polyline::new(pts)
    };
    // Head chain continued down the torso, so the neck can lie below the junction.
    let head_down = {
        let mut pts = sk.chain_points(&sk.head);
        pts.push(sk.tips[0]);
        pts.reverse();
        let mut t = sk.chain_points(&sk.torso);
        t.reverse();
        pts.extend(t.into_iter().skip(1));
        Polyline::new(pts)
    };
    let head_top = head_down.at(0.0);
    // By straight distance from the top, not arc length: the line through the neck
    // wiggles where the shoulders join.
    let head = head_down.at_distance_from_start(p::HEAD * h);
    let neck = head_down.at_distance_from_start(p::NECK * h);

    let mut joints: Vec<Joint> = Vec::new();
    let mut put = |bone: Bone, position: Vec3, tail: Vec3, confidence: f32| {
        joints.push(Joint {
            bone,
            parent: None,
            position,
            tail,
            confidence,
        });
    };

    struct Limb {
        root: Vec3,
        mid: Vec3,
        end: Vec3,
        tip: Vec3,
        mid_conf: f32,
    }
    // A limb from its tip: end joint (wrist/ankle) at `tip_len`, the middle joint at
    // the bend or by proportion, the root joint by proportion.
    let limb = |c: &Chain, tip: Vec3, tip_len: f32, lower: f32, upper: f32, corner: bool| -> Limb {
        let pl = reversed(c, tip);
        let mut s_end = (tip_len * h).min(pl.length() * 0.3);
        if corner {
            // The ankle is the corner where the shin turns into the foot.
            let (s, depth) = pl.bend(0.0, (2.2 * tip_len * h).min(pl.length() * 0.5));
            if depth > 0.15 * tip_len * h {
                s_end = s;
            }
        }
        let s_mid_nominal = s_end + lower * h;
        // The bend is looked for around the nominal middle joint only: the limb's
        // far end curves into the body at the junction, which is no elbow or knee.
        let window = 0.35 * lower * h;
        let (s_bend, depth) = pl.bend(
            s_mid_nominal - window,
            (s_mid_nominal + window).min(pl.length()),
        );
        let span = 2.0 * window;
        let (s_mid, conf) = if depth > 0.12 * span {
            (s_bend, 0.9)
        } else {
            (s_mid_nominal, 0.5)
        };
        // The root joint (shoulder, hip) on the upper segment's axis, extended from the
        // middle joint by its length: the chain itself bends into the torso there.
        let mid = pl.at(s_mid);
        let axis = (pl.at(s_mid + 0.6 * upper * h) - mid).normalize_or(Vec3::ZERO);
        let root = if axis == Vec3::ZERO {
            pl.at(s_mid + upper * h)
        } else {
            mid + axis * upper * h
        };
        let end = if corner {
            on_lower_axis(&pl, s_end, h)
        } else {
            pl.at(s_end)
        };
        Limb {
            root,
            mid,
            end,
            tip: pl.at(0.0),
            mid_conf: conf,
        }
    };
    let arm = |i: usize| {
        limb(
            &sk.arms[i],
            sk.tips[1 + i],
            p::HAND,
            p::FOREARM,
            p::UPPER_ARM,
            false,
        )
    };
    let leg = |i: usize| {
        limb(
            &sk.legs[i],
            sk.tips[3 + i],
            p::FOOT,
            p::SHIN,
            p::THIGH,
            true,
        )
    };
    let (al, ar, mut lgl, mut lgr) = (arm(la), arm(ra), leg(ll), leg(rl));
    // The spine runs behind the torso's centre line, and the hip joints with it: the
    // centre line moved back by SPINE_BACK of the height. The neck and the skull base
    // are not moved: the skeleton's neck line already runs at the cervical spine
    // (`refine::settle_neck`).
    let back = -front * p::SPINE_BACK * h;
    // The hip joints: front-to-back at the spine's depth, left-right and height from
    // the thighs.
    for l in [&mut lgl, &mut lgr] {
        if let Some(c) = closest_on(&torso, l.root) {
            l.root += front * (c - l.root).dot(front) + back;
        }
    }
    symmetric_hips(&mut lgl.root, &mut lgr.root, left_dir, neck, h);

    let hips = (lgl.root + lgr.root) * 0.5;
    // Spine and chest on the torso line between the hips and the neck.
    let spine = hips.lerp(neck, 0.3);
    let chest = hips.lerp(neck, 0.62);
    let spine = closest_on(&torso, spine).map(|c| c + back).unwrap_or(spine);
    let chest = closest_on(&torso, chest).map(|c| c + back).unwrap_or(chest);
    put(Bone::Hips, hips, spine, 0.7);
    put(Bone::Spine, spine, chest, 0.6);
    put(Bone::Chest, chest, neck, 0.6);
    put(Bone::Neck, neck, head, 0.6);
    put(Bone::Head, head, head_top, 0.7);
    use Bone::*;
    let arm_bones = [
        [LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand],
        [RightShoulder, RightUpperArm, RightLowerArm, RightHand],
    ];
    let leg_bones = [
        [LeftUpperLeg, LeftLowerLeg, LeftFoot, LeftToes],
        [RightUpperLeg, RightLowerLeg, RightFoot, RightToes],
    ];
    for (l, side) in [(&al, 0usize), (&ar, 1)] {
        let [sh, ua, la_, hd] = arm_bones[side];
        // The shoulder (clavicle) starts beside the neck, a little below it.
        let clav = chest.lerp(neck, 0.75);
        // The shoulder joint: 30 % from the arm (its upper segment's axis), 70 % from
        // the torso (beside and below the neck by proportion) — an arm held forward
        // or up blurs the first much more than a broad or narrow torso the second.
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let by_torso = neck + left_dir * sign * p::SHOULDER_OUT * h - up * p::SHOULDER_DOWN * h;
        // An arm held against the torso has no upper arm in its chain (the branch
        // begins at the elbow, where it leaves the torso): its axis points anywhere.
        let mut shoulder = if (l.root - by_torso).length() > 0.5 * p::UPPER_ARM * h {
            by_torso
        } else {
            l.root.lerp(by_torso, 0.7)
        };
        // Front to back, the shoulder joints lie at the torso's mid-depth beside them,
        // in front of the cervical spine the neck line follows: the torso's centre line
        // nearest the shoulder gives the depth.
        if let Some(c) = closest_on(&torso, shoulder) {
            shoulder += front * (c - shoulder).dot(front);
        }
        // An elbow too far from where the upper arm and the forearm can reach came
        // from a chain that wanders (an arm fused with the torso): it is placed by the
        // two bones' lengths instead, bent back (elbows point behind the body) and a
        // little out, as an IK solver would.
        let (upper, lower) = (p::UPPER_ARM * h, p::FOREARM * h);
        let fits = |d: f32, nominal: f32| (0.6 * nominal..=1.5 * nominal).contains(&d);
        let (elbow, elbow_conf) =
            if fits((l.mid - shoulder).length(), upper) && fits((l.end - l.mid).length(), lower) {
                (l.mid, l.mid_conf)
            } else {
                let out = left_dir * sign;
                (
                    two_bone_middle(shoulder, l.end, upper, lower, out * 0.25 - front),
                    0.3,
                )
            };
        put(sh, clav, shoulder, 0.5);
        put(ua, shoulder, elbow, 0.6);
        put(la_, elbow, l.end, elbow_conf);
        put(hd, l.end, l.tip, 0.6);
    }
    for (l, side) in [(&lgl, 0usize), (&lgr, 1)] {
        let [ul, ll_, ft, toe] = leg_bones[side];
        let toes = l.end.lerp(l.tip, 0.65);
        put(ul, l.root, l.mid, 0.6);
        put(ll_, l.mid, l.end, l.mid_conf);
        put(ft, l.end, toes, 0.6);
        put(toe, toes, l.tip, 0.4);
    }
    // Hierarchy order: parents first (Bone::ALL order).
    let mut sorted: Vec<Joint> = Vec::new();
    for b in Bone::ALL {
        if let Some(j) = joints.iter().find(|j| j.bone == b) {
            sorted.push(j.clone());
        }
    }
    link_parents(&mut sorted);
    Rig {
        joints: sorted,
        up,
        front,
        height,
    }
}

/// The ankle on the shin's axis: the skeleton turns the corner into the foot through
/// the foot's middle, in front of and below the joint, while the ankle (between the
/// malleoli) lies on the line of the lower shin. The point at arc `s_end` (from the toe
/// tip) projected onto the straight line fitted to the shin between 4 and 14 % of the
/// height above it. Alone (before [`ankles_above_the_heels`]) it took the ankles of the
/// dev meshes and the five artists' characters from 1.07 and 0.95 % of the height off
/// to 0.91 and 0.64 %, the front-to-back offset from +0.6 % to about 0.
fn on_lower_axis(pl: &Polyline, s_end: f32, h: f32) -> Vec3 {
    let at = pl.at(s_end);
    if s_end + 0.14 * h > pl.length() {
        return at;
    }
    let shin: Vec<Vec3> = (0..=8)
        .map(|k| pl.at(s_end + (0.04 + 0.0125 * k as f32) * h))
        .collect();
    let axis = crate::skeleton::normalize::pca(&shin);
    let (c, u) = (axis.mean, axis.axes[0]);
    if !u.is_finite() || axis.eigenvalues[0] <= 0.0 {
        return at;
    }
    c + u * (at - c).dot(u)
}

/// The hip joints lie on either side of the midline between them, at the half-width
/// the thighs give within what pelvises measure (hip joints 0.09–0.14 of the height
/// apart on every artist's skeleton here), and level with each other across the
/// pelvis — along the line from between them to the neck — within `HIP_TILT` of the
/// height: the pelvis is one bone, and a raised knee or a leg bent up in a tree pose,
/// whose thigh traced back from the knee lands high, must not tilt it (such thighs put
/// the hip joints 5–15 % of the height apart in height; a walking pelvis drops some 5°,
/// 1 % of the height across the hip joints, and the bound allows twice that). Each
/// keeps its own depth. Thighs fused by a skirt or pressed together, or a raised knee
/// whose axis runs across the pelvis, collapse or cross the width the thighs give; the
/// bounds hold it.
fn symmetric_hips(l: &mut Vec3, r: &mut Vec3, left: Vec3, neck: Vec3, h: f32) {
    const HIP_TILT: f32 = 0.02;
    let mid = (*l + *r).dot(left) * 0.5;
    let half = (0.5 * (*l - *r).dot(left)).clamp(0.045 * h, 0.07 * h);
    *l += left * (mid + half - l.dot(left));
    *r += left * (mid - half - r.dot(left));
    let to_neck = neck - (*l + *r) * 0.5;
    let pelvis_up = (to_neck - left * to_neck.dot(left)).normalize_or_zero();
    let (hl, hr) = (l.dot(pelvis_up), r.dot(pelvis_up));
    let (level, apart) = (
        (hl + hr) * 0.5,
        (0.5 * (hl - hr)).clamp(-0.5 * HIP_TILT * h, 0.5 * HIP_TILT * h),
    );
    *l += pelvis_up * (level + apart - hl);
    *r += pelvis_up * (level - apart - hr);
}

/// The ankle above the heel: between the malleoli, 4.2 % of the height above where the
/// shin's line leaves the heel (anthropometric tables give 3.9 % above the floor; the
/// dev bodies and four of five artists' characters 4.0–4.4 %, a mannequin 6.4 %). The
/// skeleton's corner into the foot sits lower, where the foot's core turns forward.
/// The heel is the surface point (of `points`, the scan's own) farthest down the
/// shin's line within 2 % of the height of it and 12 % below the ankle; with fewer than
/// three such points, or a heel that would move the ankle more than 2 % of the height,
/// the ankle is left where it is. A knee placed by the shin's length from the ankle (no
/// bend to go by, confidence 0.5) moves with it.
pub fn ankles_above_the_heels(rig: &mut Rig, points: &[Vec3]) {
    const ABOVE_HEEL: f32 = 0.042;
    let h = rig.height.max(f32::MIN_POSITIVE);
    for [knee, foot] in [
        [Bone::LeftLowerLeg, Bone::LeftFoot],
        [Bone::RightLowerLeg, Bone::RightFoot],
    ] {
        let (Some(ik), Some(ia)) = (rig.index(knee), rig.index(foot)) else {
            continue;
        };
        let a = rig.joints[ia].position;
        let dir = (a - rig.joints[ik].position).normalize_or_zero();
        if dir == Vec3::ZERO {
            continue;
        }
        let (reach, r2) = (0.12 * h, (0.02 * h) * (0.02 * h));
        let (mut heel, mut n) = (f32::NEG_INFINITY, 0usize);
        for p in points {
            let d = *p - a;
            let t = d.dot(dir);
            if t > 0.0 && t < reach && (d - dir * t).length_squared() < r2 {
                heel = heel.max(t);
                n += 1;
            }
        }
        // A shift of more than 2 % of the height is another part in the way (a raised
        // foot pressed against the other knee), not this heel.
        let along = heel - ABOVE_HEEL * h;
        if n < 3 || along.abs() > 0.02 * h {
            continue;
        }
        let shift = dir * along;
        let moved = a + shift;
        rig.joints[ia].position = moved;
        rig.joints[ik].tail = moved;
        if rig.joints[ik].confidence <= 0.5 {
            rig.joints[ik].position += shift;
            if let Some(p) = rig.joints[ik].parent {
                rig.joints[p].tail += shift;
            }
        }
    }
}

/// Elbows and knees outside the body (an IK fallback bent the wrong way or too far, a
/// chain that wandered out) are moved to the nearest point within `tol` of the body
/// among those turned about the line from the limb's root to its end joint and
/// straightened towards it (the pole and bend an IK solver would take, chosen by the
/// body itself), or else to the nearest node of the limb's own chain, which lies inside.
/// `outside(p)` is how far `p` lies outside the body.
pub fn settle_middle_joints(
    rig: &mut Rig,
    sk: &CurveSkeleton,
    outside: impl Fn(Vec3) -> f32,
    tol: f32,
) {
    use Bone::*;
    for [root, mid, end] in [
        [LeftUpperArm, LeftLowerArm, LeftHand],
        [RightUpperArm, RightLowerArm, RightHand],
        [LeftUpperLeg, LeftLowerLeg, LeftFoot],
        [RightUpperLeg, RightLowerLeg, RightFoot],
    ] {
        let (Some(ir), Some(im), Some(ie)) = (rig.index(root), rig.index(mid), rig.index(end))
        else {
            continue;
        };
        let (a, m, e) = (
            rig.joints[ir].position,
            rig.joints[im].position,
            rig.joints[ie].position,
        );
        let here = outside(m);
        if here <= tol {
            continue;
        }
        let nearest_inside = |cands: &mut dyn Iterator<Item = Vec3>| {
            cands
                .filter(|&p| outside(p) <= tol)
                .min_by(|p, q| (*p - m).length().total_cmp(&(*q - m).length()))
        };
        let axis = (e - a).normalize_or_zero();
        let centre = a + axis * (m - a).dot(axis);
        let radial = m - centre;
        // Turned in 10° steps, straightened in tenths.
        let mut turned = (-18..18).flat_map(|k| {
            let turn = Quat::from_axis_angle(axis, (k as f32 * 10.0).to_radians());
            (0..10).map(move |f| centre + turn * radial * (1.0 - f as f32 / 10.0))
        });
        let mut best = if axis == Vec3::ZERO {
            None
        } else {
            nearest_inside(&mut turned)
        };
        if best.is_none() {
            // The limb's chain: the arm or leg whose far end lies nearest the end joint.
            let c = sk.limb_ending_nearest(matches!(mid, LeftLowerArm | RightLowerArm), e);
            best = nearest_inside(&mut sk.chain_points(c).into_iter());
        }
        if let Some(p) = best {
            rig.joints[im].position = p;
            rig.joints[ir].tail = p;
        }
    }
}

/// The middle joint of a two-bone limb from its ends and bone lengths, bent towards
/// `pole` (the joint lies on the line when the limb is stretched out).
fn two_bone_middle(root: Vec3, end: Vec3, upper: f32, lower: f32, pole: Vec3) -> Vec3 {
    let d = (end - root).length();
    let axis = (end - root).normalize_or_zero();
    if d >= upper + lower || d <= (upper - lower).abs() || axis == Vec3::ZERO {
        return root + axis * d * upper / (upper + lower);
    }
    let along = (upper * upper - lower * lower + d * d) / (2.0 * d);
    let across = (upper * upper - along * along).max(0.0).sqrt();
    let bend = (pole - axis * pole.dot(axis)).normalize_or(axis.any_orthonormal_vector());
    root + axis * along + bend * across
}

fn closest_on(pl: &Polyline, q: Vec3) -> Option<Vec3> {
    pl.pts
        .windows(2)
        .map(|w| crate::geometry::closest_on_segment(q, w[0], w[1]))
        .min_by(|a, b| {
            (*a - q)
                .length_squared()
                .total_cmp(&(*b - q).length_squared())
        })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn the_corner_into_the_foot_moves_onto_the_shin_line() {
        let v = Vec3::new;
        // From the toe tip inwards: the foot forward along z, the corner cut through the
        // foot's middle (2 cm in front of the shin's line), the shin straight up x = z = 0.
        let pl = Polyline::new(vec![
            v(0.0, 0.03, 0.2),
            v(0.0, 0.06, 0.02),
            v(0.0, 0.12, 0.0),
            v(0.0, 0.6, 0.0),
        ]);
        let s = pl.arc_at_nearest_vertex(v(0.0, 0.06, 0.02)).unwrap_or(0.0);
        let ankle = on_lower_axis(&pl, s, 1.8);
        assert!(ankle.z.abs() < 1e-3 && ankle.x.abs() < 1e-3, "{ankle}");
        assert!((ankle.y - 0.06).abs() < 1e-3, "{ankle}");
    }

    #[test]
    fn the_ankle_sits_above_the_heel_on_the_shin_line() {
        let sk = stick_skeleton(&[
            Vec3::new(0.0, 1.5, 0.0),
            Vec3::new(0.18, 1.42, 0.0),
            Vec3::new(0.24, 1.12, 0.0),
            Vec3::new(0.27, 0.85, 0.02),
        ]);
        let mut rig = build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
        let at = |r: &Rig, b: Bone| r.get(b).map_or(Vec3::NAN, |j| j.position);
        let before = at(&rig, Bone::LeftFoot);
        // A heel: surface points on a disc at the floor, y = 0, around the shin's line.
        let knee0 = at(&rig, Bone::LeftLowerLeg);
        let dir = (before - knee0).normalize();
        let on_floor = knee0 + dir * (knee0.y / -dir.y);
        let heel: Vec<Vec3> = (0..12)
            .map(|k| {
                let t = k as f32 * 0.5;
                on_floor + Vec3::new(0.01 * t.cos(), 0.0, 0.01 * t.sin())
            })
            .collect();
        ankles_above_the_heels(&mut rig, &heel);
        let (knee, ankle) = (at(&rig, Bone::LeftLowerLeg), at(&rig, Bone::LeftFoot));
        // 4.2 % of 1.8 m above where the shin's line meets the floor, on that line.
        assert!(
            (ankle - (on_floor - dir * 0.042 * 1.8)).length() < 5e-3,
            "{ankle}"
        );
        let i = rig.index(Bone::LeftLowerLeg).unwrap_or(0);
        assert_eq!(rig.joints[i].tail, ankle);
        // A knee placed by proportion keeps the shin's length.
        if rig.joints[i].confidence <= 0.5 {
            assert!(((knee - ankle).length() - (knee0 - before).length()).abs() < 1e-4);
        }
        // Without heel points the ankle is left where it is.
        let mut rig2 = build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
        ankles_above_the_heels(&mut rig2, &heel[..2]);
        assert_eq!(at(&rig2, Bone::LeftFoot), before);
    }

    #[test]
    fn a_raised_thigh_does_not_tilt_the_pelvis() {
        let (h, neck) = (1.7, Vec3::new(0.0, 1.45, 0.02));
        // The raised leg's thigh, traced back from its knee, lands 9 cm high.
        let (mut l, mut r) = (Vec3::new(0.09, 1.0, 0.02), Vec3::new(-0.09, 0.91, 0.02));
        symmetric_hips(&mut l, &mut r, Vec3::X, neck, h);
        assert!((l.y - r.y).abs() <= 0.02 * h + 1e-3, "{l} {r}");
        assert!(((l.y + r.y) * 0.5 - 0.955).abs() < 1e-5, "{l} {r}");
        assert!(
            (l.x - 0.09).abs() < 1e-5 && (r.x + 0.09).abs() < 1e-5,
            "{l} {r}"
        );
        assert!(
            (l.z - 0.02).abs() < 1e-3 && (r.z - 0.02).abs() < 1e-3,
            "depths: {l} {r}"
        );
        // A mild tilt (a walking pelvis) is kept as it is.
        let (mut l, mut r) = (Vec3::new(0.09, 0.96, 0.0), Vec3::new(-0.09, 0.95, 0.0));
        symmetric_hips(&mut l, &mut r, Vec3::X, neck, h);
        assert!(
            (l.y - 0.96).abs() < 1e-5 && (r.y - 0.95).abs() < 1e-5,
            "{l} {r}"
        );
    }

    #[test]
    fn hierarchy_is_rooted_at_the_hips_and_parents_come_first() {
        for (i, b) in Bone::ALL.iter().enumerate() {
            match b.parent() {
                None => assert_eq!(*b, Bone::Hips),
                Some(p) => assert!(Bone::ALL.iter().position(|x| *x == p).unwrap() < i),
            }
        }
    }

    #[test]
    fn presets_name_every_bone_uniquely() {
        for n in [
            Naming::Vrm,
            Naming::Mixamo { prefix: true },
            Naming::Mixamo { prefix: false },
            Naming::Blender,
        ] {
            let names: std::collections::HashSet<String> =
                Bone::ALL.iter().map(|b| n.name(*b)).collect();
            assert_eq!(names.len(), Bone::ALL.len());
        }
        assert_eq!(
            Naming::Mixamo { prefix: true }.name(Bone::LeftUpperArm),
            "mixamorig:LeftArm"
        );
        assert_eq!(Naming::Blender.name(Bone::RightLowerLeg), "shin.R");
        assert_eq!(Naming::Vrm.name(Bone::LeftToes), "leftToes");
    }

    #[test]
    fn polyline_arc_length_and_bend() {
        let pl = Polyline::new(vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ]);
        assert!((pl.length() - 2.0).abs() < 1e-6);
        assert!((pl.at(1.5) - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-6);
        let (s, d) = pl.bend(0.0, 2.0);
        assert!((s - 1.0).abs() < 0.06 && d > 0.6, "{s} {d}");
    }

    /// A standing stick skeleton 1.8 tall (y up, z front, +x left). `left_arm` is the
    /// left arm's line from the torso out; the right arm hangs free.
    pub(crate) fn stick_skeleton(left_arm: &[Vec3]) -> CurveSkeleton {
        use crate::skeleton::graph::{Part, SkeletonNode};
        let mut nodes: Vec<SkeletonNode> = Vec::new();
        // Points every 3 cm along a polyline, as new nodes after `start` (a node).
        let mut line = |start: Option<usize>, pts: &[Vec3], part: Part| -> Vec<usize> {
            let mut ids: Vec<usize> = start.into_iter().collect();
            for w in pts.windows(2) {
                let n = ((w[1] - w[0]).length() / 0.03).ceil().max(1.0) as usize;
                for k in 1..=n {
                    nodes.push(SkeletonNode {
                        position: w[0].lerp(w[1], k as f32 / n as f32),
                        part,
                        radius: 0.04,
                    });
                    ids.push(nodes.len() - 1);
                }
            }
            ids
        };
        let v = Vec3::new;
        let mut torso = line(
            None,
            &[v(0.0, 0.92, 0.0), v(0.0, 0.95, 0.0), v(0.0, 1.5, 0.0)],
            Part::Torso,
        );
        torso.remove(0);
        let pelvis = torso[0];
        let neck = *torso.last().unwrap_or(&pelvis);
        let at_height = |y: f32| {
            torso.iter().copied().min_by(|a, b| {
                (y - 0.95 - 0.03 * (*a - pelvis) as f32)
                    .abs()
                    .total_cmp(&(y - 0.95 - 0.03 * (*b - pelvis) as f32).abs())
            })
        };
        let left_start = at_height(left_arm[0].y).unwrap_or(neck);
        let head = line(
            Some(neck),
            &[v(0.0, 1.5, 0.0), v(0.0, 1.72, 0.02)],
            Part::Head,
        );
        let right = line(
            Some(neck),
            &[
                v(0.0, 1.5, 0.0),
                v(-0.18, 1.42, 0.0),
                v(-0.24, 1.12, 0.0),
                v(-0.27, 0.85, 0.02),
            ],
            Part::Arm,
        );
        let left = line(Some(left_start), left_arm, Part::Arm);
        let leg_line = |x: f32| {
            [
                v(0.0, 0.95, 0.0),
                v(x, 0.88, 0.0),
                v(x, 0.5, 0.0),
                v(x, 0.08, 0.0),
                v(x, 0.03, 0.14),
            ]
        };
        let l_leg = line(Some(pelvis), &leg_line(0.1), Part::Leg);
        let r_leg = line(Some(pelvis), &leg_line(-0.1), Part::Leg);
        let chain = |part, nodes: Vec<usize>| Chain {
            part,
            nodes,
            beyond: vec![],
        };
        let end = |c: &[usize], d: Vec3| nodes[*c.last().unwrap_or(&0)].position + d;
        let tips = [
            end(&head, v(0.0, 0.08, 0.0)),
            end(&left, v(0.0, -0.08, 0.0)),
            end(&right, v(0.0, -0.08, 0.0)),
            end(&l_leg, v(0.0, 0.0, 0.06)),
            end(&r_leg, v(0.0, 0.0, 0.06)),
        ];
        let mut sk = CurveSkeleton {
            nodes,
            edges: vec![],
            torso: chain(Part::Torso, torso),
            head: chain(Part::Head, head),
            arms: [chain(Part::Arm, left), chain(Part::Arm, right)],
            legs: [chain(Part::Leg, l_leg), chain(Part::Leg, r_leg)],
            tips,
            skull: None,
        };
        sk.rebuild_edges();
        sk
    }

    #[test]
    fn an_arm_held_against_the_torso_still_gets_its_shoulder() {
        let v = Vec3::new;
        let joint =
            |rig: &Rig, b: Bone| rig.joints.iter().find(|j| j.bone == b).map(|j| j.position);
        // Free: out from the neck, down to the hand. Against the torso: its chain
        // begins at the elbow and joins the torso at the waist.
        let free = [
            v(0.0, 1.5, 0.0),
            v(0.18, 1.42, 0.0),
            v(0.24, 1.12, 0.0),
            v(0.27, 0.85, 0.02),
        ];
        let pressed = [v(0.0, 1.08, 0.0), v(0.24, 1.12, 0.0), v(0.27, 0.85, 0.02)];
        let rig = |arm: &[Vec3]| build_rig(&stick_skeleton(arm), Vec3::Y, Vec3::Z, 1.8);
        let (a, b) = (rig(&free), rig(&pressed));
        let (sa, sb) = (joint(&a, Bone::LeftUpperArm), joint(&b, Bone::LeftUpperArm));
        let (Some(sa), Some(sb)) = (sa, sb) else {
            panic!("no left shoulder")
        };
        assert!(sa.y > 1.3, "free arm's shoulder at {sa}");
        assert!((sa - sb).length() < 0.05 * 1.8, "shoulders {sa} and {sb}");
    }

    #[test]
    fn two_bone_middle_keeps_both_lengths_and_bends_to_the_pole() {
        let (root, end) = (Vec3::ZERO, Vec3::new(0.0, -0.4, 0.0));
        let m = two_bone_middle(root, end, 0.26, 0.25, -Vec3::Z);
        assert!(((m - root).length() - 0.26).abs() < 1e-4, "{m}");
        assert!(((end - m).length() - 0.25).abs() < 1e-4, "{m}");
        assert!(m.z < -0.1 && m.x.abs() < 1e-5, "bent back: {m}");
        // Stretched beyond reach: on the line, split by the lengths.
        let far = Vec3::new(0.0, -0.6, 0.0);
        let s = two_bone_middle(root, far, 0.3, 0.3, -Vec3::Z);
        assert!((s - Vec3::new(0.0, -0.3, 0.0)).length() < 1e-5, "{s}");
    }
}
