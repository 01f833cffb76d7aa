//! The humanoid rig: named joints at anatomical places on the curve skeleton, a
//! hierarchy rooted at the hips, the person's left told from their right.
//!
//! Joints sit on the skeleton's chains. Where a limb bends, the elbow or knee is at
//! the bend; where it is straight, at the place that human proportions give (joint
//! distances as fractions of standing height, measured along the limb from its
//! extremity, so they hold in any pose).

use super::flexed_thigh::thigh_joints;
use super::joints::{link_parents, Bone, Joint, Rig};
use super::polyline::{chain_polyline, closest_on, Polyline};
use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// Proportions of an adult body as fractions of standing height, measured from the
/// surface tips (head top, fingertips, toe tips): medians over the dev bodies (four
/// MakeHuman shapes), in line with anthropometric tables. The elbow and knee move to
/// the limb's bend where it has one, the ankle to the shin–foot corner.
pub(crate) mod proportion {
    /// Head top to skull base (the head joint), from the skeleton's head top: the
    /// surface median (0.092) left the skull base 0.5 % of the height too low on the
    /// dev bodies and 0.3 % on the artists' characters (data/rigged), along the neck.
    pub const HEAD: f32 = 0.088;
    /// Head top to the base of the neck.
    pub const NECK: f32 = 0.154;
    /// Fingertip to wrist, and wrist to elbow. The surface medians (0.111, 0.143) put
    /// the wrist past the true one, towards the fingers, by 0.6 % of the height on the
    /// dev bodies and 0.8 % on the artists' characters (measured along the forearm):
    /// the wrist moves up the arm, and the elbow, 0.254 from the fingertip, stays.
    pub const HAND: f32 = 0.117;
    pub const FOREARM: f32 = 0.137;
    /// Elbow to shoulder.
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
    pub const SHOULDER_OUT: f32 = 0.107;
    pub const SHOULDER_DOWN: f32 = 0.050;
    /// How far the skull base (the head joint) lies in front of the cervical line
    /// the neck follows.
    pub const SKULL_BASE_FORWARD: f32 = 0.004;
    /// How far the ankle joint lies medial of the shin's line.
    pub const ANKLE_IN: f32 = 0.003;
}

/// The body's up from a rig: from the ankles to the base of the neck, which stays
/// vertical in standing, walking and crouching poses alike.
pub fn rig_up(rig: &Rig) -> Option<Vec3> {
    let p = |b: Bone| rig.get(b).map(|j| j.position);
    let ankles = (p(Bone::LeftFoot)? + p(Bone::RightFoot)?) * 0.5;
    (p(Bone::Neck)? - ankles).try_normalize()
}

/// The body's frame for placing joints: unit up and front, the person's left, and the
/// standing height `h` (all in the skeleton's frame).
#[derive(Clone, Copy)]
struct Frame {
    up: Vec3,
    front: Vec3,
    left: Vec3,
    h: f32,
}

/// The proportions a limb is read with, from its tip inwards: the end segment (hand,
/// foot), the lower and upper segment, and whether the end joint is the corner where
/// the shin turns into the foot.
struct LimbSpec {
    tip_len: f32,
    lower: f32,
    upper: f32,
    corner: bool,
}

const ARM: LimbSpec = LimbSpec {
    tip_len: proportion::HAND,
    lower: proportion::FOREARM,
    upper: proportion::UPPER_ARM,
    corner: false,
};
const LEG: LimbSpec = LimbSpec {
    tip_len: proportion::FOOT,
    lower: proportion::SHIN,
    upper: proportion::THIGH,
    corner: true,
};

/// One limb's joints as read from its chain: root (shoulder, hip), middle (elbow,
/// knee) with its confidence, end (wrist, ankle) and the surface tip.
struct Limb {
    root: Vec3,
    mid: Vec3,
    end: Vec3,
    tip: Vec3,
    mid_conf: f32,
    /// The middle joint's arc length along the chain from the tip.
    s_mid: f32,
}

/// Builds the rig from a curve skeleton. `up` and `front` are unit vectors in the
/// skeleton's frame; `height` the standing height (see [`super::stature`]).
pub fn build_rig(sk: &CurveSkeleton, up: Vec3, front: Vec3, height: f32) -> Rig {
    build_rig_in(sk, up, front, height, None, false)
}

/// [`build_rig`] with the body's depth at a point (input units, 0 outside), which
/// places the hip and knee joints of flexed thighs and the knees of folded legs
/// ([`super::flexed_thigh`]). `legs_traced` says the leg chains were traced through
/// something that hides the legs (a skirt): their bends are not the legs', and no knee
/// is taken as folded.
pub fn build_rig_in(
    sk: &CurveSkeleton,
    up: Vec3,
    front: Vec3,
    height: f32,
    body: Option<&dyn Fn(Vec3) -> f32>,
    legs_traced: bool,
) -> Rig {
    use proportion as p;
    let f = Frame {
        up,
        front,
        left: up.cross(front).normalize_or(Vec3::X),
        h: height,
    };
    let torso = chain_polyline(sk, &sk.torso);
    let ([la, ra], [ll, rl]) = left_and_right(sk, &torso, f.left);
    let head_down = head_line(sk);
    let head_top = head_down.at(0.0);
    // By straight distance from the top, not arc length: the line through the neck
    // wiggles where the shoulders join.
    let head = skull_base(
        head_down.at_distance_from_start(p::HEAD * f.h),
        head_top,
        &f,
    );
    let neck = head_down.at_distance_from_start(p::NECK * f.h);

    let arm = |i: usize| read_limb(&from_tip(sk, &sk.arms[i], sk.tips[1 + i]), &ARM, f.h);
    let leg_line = |i: usize| from_tip(sk, &sk.legs[i], sk.tips[3 + i]);
    let (pll, plr) = (leg_line(ll), leg_line(rl));
    let (al, ar, mut lgl, mut lgr) = (
        arm(la),
        arm(ra),
        read_limb(&pll, &LEG, f.h),
        read_limb(&plr, &LEG, f.h),
    );
    let trunk_up = (neck - torso.at(0.0)).normalize_or(f.up);
    let joints = body.map_or([(None, None); 2], |depth_at| {
        [(&pll, lgl.s_mid), (&plr, lgr.s_mid)]
            .map(|(pl, s)| thigh_joints(pl, s, trunk_up, -f.front, f.h, depth_at, !legs_traced))
    });
    for (leg, (thigh, folded)) in [&mut lgl, &mut lgr].into_iter().zip(joints) {
        if let Some(knee) = thigh.map(|t| t.knee).or(folded) {
            leg.mid = knee;
        }
    }
    let thighs = joints.map(|j| j.0);
    let flexed = thighs.map(|t| t.map(|t| t.hip));
    // The spine runs behind the torso's centre line, and the hip joints with it: the
    // centre line moved back by SPINE_BACK of the height. The neck and the skull base
    // are not moved: the skeleton's neck line already runs at the cervical spine
    // (`refine::settle_neck`).
    let back = -f.front * p::SPINE_BACK * f.h;
    place_hips(&mut lgl, &mut lgr, &torso, f, back, neck, flexed);
    // The ankle joint lies medial of the shin's soft centre line.
    lgl.end -= f.left * p::ANKLE_IN * f.h;
    lgr.end += f.left * p::ANKLE_IN * f.h;

    let mut joints: Vec<Joint> = Vec::new();
    let chest = put_spine(&mut joints, &torso, (lgl.root + lgr.root) * 0.5, neck, back);
    joints.push(joint(Bone::Neck, neck, head, 0.6));
    joints.push(joint(Bone::Head, head, head_top, 0.7));
    for (l, side) in [(&al, 0usize), (&ar, 1)] {
        put_arm(&mut joints, l, side, [chest, neck], &torso, f);
    }
    for (l, side) in [(&lgl, 0usize), (&lgr, 1)] {
        put_leg(&mut joints, l, side);
    }
    in_hierarchy_order(joints, up, front, height)
}

fn joint(bone: Bone, position: Vec3, tail: Vec3, confidence: f32) -> Joint {
    Joint {
        bone,
        parent: None,
        position,
        tail,
        confidence,
    }
}

/// Which arm chain and which leg chain is the person's left (index 0 or 1 of
/// `sk.arms`, `sk.legs`), the right second: the chain whose points lie further along
/// `left` from the torso's middle.
fn left_and_right(sk: &CurveSkeleton, torso: &Polyline, left: Vec3) -> ([usize; 2], [usize; 2]) {
    let torso_mid = torso.at(torso.length() * 0.5);
    let side = |c: &Chain| {
        let pts = sk.chain_points(c);
        let mean = pts.iter().copied().sum::<Vec3>() / pts.len().max(1) as f32;
        (mean - torso_mid).dot(left)
    };
    let pick = |c: &[Chain; 2]| {
        if side(&c[0]) >= side(&c[1]) {
            [0, 1]
        } else {
            [1, 0]
        }
    };
    (pick(&sk.arms), pick(&sk.legs))
}

/// A limb's chain as a polyline from its branch's surface tip inwards: s = 0 at the tip.
fn from_tip(sk: &CurveSkeleton, c: &Chain, tip: Vec3) -> Polyline {
    let mut pts = sk.course_to_tip(c, tip);
    pts.reverse();
    Polyline::new(pts)
}

/// The skull base from its point on the neck line: moved forward, square to the line
/// from it to the head top (a bowed or raised head carries its own front). The
/// atlanto-occipital joint sits in front of the cervical spine's line, which the neck
/// follows behind the throat; both truth sets put it there (the MakeHuman skeleton
/// 0.3 % and three other artists 0.4 % of the height in front of the line).
fn skull_base(on_line: Vec3, head_top: Vec3, f: &Frame) -> Vec3 {
    let axis = (head_top - on_line).normalize_or_zero();
    let front = (f.front - axis * f.front.dot(axis)).normalize_or_zero();
    on_line + front * proportion::SKULL_BASE_FORWARD * f.h
}

/// The head chain from the head top continued down the torso, so the neck can lie
/// below the junction.
fn head_line(sk: &CurveSkeleton) -> Polyline {
    let mut pts = sk.chain_points(&sk.head);
    pts.push(sk.tips[0]);
    pts.reverse();
    let mut t = sk.chain_points(&sk.torso);
    t.reverse();
    pts.extend(t.into_iter().skip(1));
    Polyline::new(pts)
}

/// How far from the toe tip an ankle's corner may lie, at least, in nominal feet.
const ANKLE_FROM_TIP: f32 = 0.8;

/// A limb from its tip: the end joint (wrist, ankle) at `tip_len`, the middle joint at
/// the bend or by proportion, the root joint by proportion.
fn read_limb(pl: &Polyline, spec: &LimbSpec, h: f32) -> Limb {
    let (tip_len, lower, upper) = (spec.tip_len, spec.lower, spec.upper);
    let mut s_end = (tip_len * h).min(pl.length() * 0.3);
    if spec.corner {
        // The ankle is the corner where the shin turns into the foot, at least 0.8 of a
        // nominal foot from the toe tip: a bend nearer is in the toes (a kneeling body's
        // foot, pointed along the floor, bends only there: 0.55–0.71 of a foot from the
        // tip; the ankles' corners of the dev and artists' meshes lie at 0.88–1.1).
        let (s, depth) = pl.bend(0.0, (2.2 * tip_len * h).min(pl.length() * 0.5));
        if depth > 0.15 * tip_len * h && s >= ANKLE_FROM_TIP * tip_len * h {
            s_end = s;
        }
    }
    let s_mid_nominal = if spec.corner {
        knee_nominal(pl, s_end, lower * h)
    } else {
        s_end + lower * h
    };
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
    // A moderately bent arm: the elbow where the forearm's and upper arm's axes meet.
    let corner = (!spec.corner).then(|| elbow_corner(pl, s_end, h)).flatten();
    let (s_mid, conf) = corner.map_or((s_mid, conf), |(s, _)| (s, 0.9));
    // The root joint (shoulder, hip) on the upper segment's axis, extended from the
    // middle joint by its length: the chain itself bends into the torso there.
    let mid = corner.map_or_else(|| pl.at(s_mid), |(_, p)| p);
    let axis = (pl.at(s_mid + 0.6 * upper * h) - mid).normalize_or(Vec3::ZERO);
    let root = if axis == Vec3::ZERO {
        pl.at(s_mid + upper * h)
    } else {
        mid + axis * upper * h
    };
    let end = if spec.corner {
        on_lower_axis(pl, s_end, h)
    } else {
        pl.at(s_end)
    };
    Limb {
        root,
        mid,
        end,
        tip: pl.at(0.0),
        mid_conf: conf,
        s_mid,
    }
}

/// Where the knee is looked for, as arc length along a leg's chain from the toe: at a
/// deep bend half to one and a half nominal shins up from the ankle at `s_end`, if
/// there is one (a knee bent hard: a shorter shin than the nominal `shin` leaves the
/// straight distance unreached, tree pose); else the shin's length in a straight line
/// from the ankle, since a chain that wavers along a shin lying on the floor is
/// longer than the shin (a kneeling scan: 0.52 of arc for a 0.42 shin, the knee put
/// 17 % of the height short of its bend by arc length).
fn knee_nominal(pl: &Polyline, s_end: f32, shin: f32) -> f32 {
    let (lo, hi) = (s_end + 0.5 * shin, (s_end + 1.5 * shin).min(pl.length()));
    if hi > lo {
        let (s, depth) = pl.bend(lo, hi);
        if depth > 0.12 * shin {
            return s;
        }
    }
    pl.arc_at_distance(s_end, shin)
}

/// The elbow where the forearm's axis and the upper arm's meet, for an arm bent by
/// 20–52°: the point of strongest bend on a rounded centre line lies wherever the
/// search window puts it, while the two straight segments either side of the joint
/// fix it. Each axis is the line fitted to the chain 3–10 % (forearm) and 18–25 %
/// (upper arm) of the height up from the wrist at `s_end`, clear of the joint's own
/// rounding, with a nominal forearm of 14 %. Taken only where the axes nearly meet
/// (within 1 % of the height), the meeting point lies within 1.5 % of the chain and at
/// least 80 % of a nominal forearm up from the wrist; returns the arc length of the
/// chain point nearest it and the point. A straighter arm leaves the axes' meeting
/// ill-defined, a more bent one is found by its bend, and an upper window that runs
/// into the shoulder (a raised or forward arm) gives a sharper angle and is left out.
fn elbow_corner(pl: &Polyline, s_end: f32, h: f32) -> Option<(f32, Vec3)> {
    let axis = |lo: f32, hi: f32| {
        if s_end + hi * h > pl.length() {
            return None;
        }
        pl.line_through((0..=8).map(|k| s_end + (lo + (hi - lo) * k as f32 / 8.0) * h))
    };
    let (c1, u1) = axis(0.03, 0.10)?;
    let (c2, u2) = axis(0.18, 0.25)?;
    let angle = u1.dot(u2).abs().min(1.0).acos().to_degrees();
    if !(20.0..=52.0).contains(&angle) {
        return None;
    }
    // The closest points of the two lines, and the gap between them.
    let w = c1 - c2;
    let (b, d, e) = (u1.dot(u2), u1.dot(w), u2.dot(w));
    let den = 1.0 - b * b;
    let (t1, t2) = ((b * e - d) / den, (e - b * d) / den);
    let (p1, p2) = (c1 + u1 * t1, c2 + u2 * t2);
    if (p1 - p2).length() > 0.01 * h {
        return None;
    }
    let corner = (p1 + p2) * 0.5;
    let s = pl.arc_at_nearest_point(corner)?;
    let on_chain = pl.at(s);
    ((on_chain - corner).length() <= 0.015 * h && s - s_end >= 0.8 * proportion::FOREARM * h)
        .then_some((s, corner))
}

/// The hip joints: front-to-back at the spine's depth (the torso line nearest, moved
/// `back`), left-right and height from the thighs, then symmetric and level; a flexed
/// thigh's hip (`flexed`, [`flexed_thigh`]) is placed from the body instead, and a
/// standing leg beside it takes its depth (a knee raised: the torso line's junction lay
/// 2–5 % of the height in front of the standing leg's hip joint).
fn place_hips(
    l: &mut Limb,
    r: &mut Limb,
    torso: &Polyline,
    f: Frame,
    back: Vec3,
    neck: Vec3,
    flexed: [Option<Vec3>; 2],
) {
    for (leg, flexed) in [&mut *l, &mut *r].into_iter().zip(flexed) {
        if let Some(p) = flexed {
            leg.root = p;
        } else if let Some(c) = closest_on(torso, leg.root) {
            leg.root += f.front * (c - leg.root).dot(f.front) + back;
        }
    }
    // One pelvis: a standing leg beside a flexed one takes its depth, not the torso
    // line's, which the raised thigh's root pulls forward.
    match flexed {
        [Some(p), None] => r.root += f.front * (p - r.root).dot(f.front),
        [None, Some(p)] => l.root += f.front * (p - l.root).dot(f.front),
        _ => {}
    }
    symmetric_hips(&mut l.root, &mut r.root, f.left, neck, f.h);
}

/// Hips, spine, chest and upper chest on the torso line between the hips and the neck, at
/// the spine's depth (three torso bones, as Mixamo's Spine, Spine1 and Spine2 and VRM's
/// spine, chest and upperChest); returns the chest joint.
fn put_spine(
    joints: &mut Vec<Joint>,
    torso: &Polyline,
    hips: Vec3,
    neck: Vec3,
    back: Vec3,
) -> Vec3 {
    let spine = hips.lerp(neck, 0.3);
    let chest = hips.lerp(neck, 0.62);
    // Below the collarbones' inner ends (at 0.9 of the way), which hang from it.
    let upper = hips.lerp(neck, 0.81);
    let on_line = |p: Vec3| closest_on(torso, p).map(|c| c + back).unwrap_or(p);
    let (spine, chest, upper) = (on_line(spine), on_line(chest), on_line(upper));
    joints.push(joint(Bone::Hips, hips, spine, 0.7));
    joints.push(joint(Bone::Spine, spine, chest, 0.6));
    joints.push(joint(Bone::Chest, chest, upper, 0.6));
    joints.push(joint(Bone::UpperChest, upper, neck, 0.6));
    chest
}

/// One arm's shoulder (clavicle), upper arm, forearm and hand joints; `side` 0 is the
/// person's left.
fn put_arm(
    joints: &mut Vec<Joint>,
    l: &Limb,
    side: usize,
    [chest, neck]: [Vec3; 2],
    torso: &Polyline,
    f: Frame,
) {
    use proportion as p;
    use Bone::*;
    let [sh, ua, la, hd] = [
        [LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand],
        [RightShoulder, RightUpperArm, RightLowerArm, RightHand],
    ][side];
    let h = f.h;
    // The shoulder (clavicle) starts beside the neck, a little below it.
    let clav = chest.lerp(neck, 0.75);
    // The shoulder joint: 30 % from the arm (its upper segment's axis), 70 % from
    // the torso (beside and below the neck by proportion) — an arm held forward
    // or up blurs the first much more than a broad or narrow torso the second.
    let sign = if side == 0 { 1.0 } else { -1.0 };
    // Beside and below the neck in the upper torso's own frame: a torso bowed forward
    // carries its shoulders with it, below the neck along the spine, not the world.
    let up = upper_torso_up(chest, neck, f);
    let by_torso = neck + f.left * sign * p::SHOULDER_OUT * h - up * p::SHOULDER_DOWN * h;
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
    if let Some(c) = closest_on(torso, shoulder) {
        shoulder += f.front * (c - shoulder).dot(f.front);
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
            let out = f.left * sign;
            (
                two_bone_middle(shoulder, l.end, upper, lower, out * 0.25 - f.front),
                0.3,
            )
        };
    joints.push(joint(sh, clav, shoulder, 0.5));
    joints.push(joint(ua, shoulder, elbow, 0.6));
    joints.push(joint(la, elbow, l.end, elbow_conf));
    joints.push(joint(hd, l.end, l.tip, 0.6));
}

/// How far forward or back the upper torso leans, from the chest joint to the neck,
/// before the shoulders follow it: an upright body leans a little either way, and the
/// proportions below the neck were measured on upright bodies.
const UPRIGHT_LEAN: f32 = 0.26; // 15°

/// The upper torso's up: the body's up turned forward or back by how much more than
/// [`UPRIGHT_LEAN`] the chest-to-neck line leans (a bow carries the shoulders with it,
/// below the neck along the spine), in the plane of up and front, so that a neck a
/// little off to one side does not move both shoulders. Square to the body's left.
fn upper_torso_up(chest: Vec3, neck: Vec3, f: Frame) -> Vec3 {
    let d = neck - chest;
    let lean = d.dot(f.front).atan2(d.dot(f.up));
    let beyond = lean.signum() * (lean.abs() - UPRIGHT_LEAN).max(0.0);
    f.up * beyond.cos() + f.front * beyond.sin()
}

/// One leg's thigh, shin, foot and toes joints; `side` 0 is the person's left.
fn put_leg(joints: &mut Vec<Joint>, l: &Limb, side: usize) {
    use Bone::*;
    let [ul, ll, ft, toe] = [
        [LeftUpperLeg, LeftLowerLeg, LeftFoot, LeftToes],
        [RightUpperLeg, RightLowerLeg, RightFoot, RightToes],
    ][side];
    let toes = l.end.lerp(l.tip, 0.65);
    joints.push(joint(ul, l.root, l.mid, 0.6));
    joints.push(joint(ll, l.mid, l.end, l.mid_conf));
    joints.push(joint(ft, l.end, toes, 0.6));
    joints.push(joint(toe, toes, l.tip, 0.4));
}

/// The rig with its joints in hierarchy order (parents first, [`Bone::ALL`]) and
/// linked to their parents.
fn in_hierarchy_order(joints: Vec<Joint>, up: Vec3, front: Vec3, height: f32) -> Rig {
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
    let shin = (0..=8).map(|k| s_end + (0.04 + 0.0125 * k as f32) * h);
    match pl.line_through(shin) {
        Some((c, u)) => c + u * (at - c).dot(u),
        None => at,
    }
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
    // The thigh's axis traced up lands medial of the femoral head (the femur runs obliquely
    // inside the thigh, its head set out on the femoral neck).
    const FEMORAL_NECK: f32 = 0.006;
    let half = (0.5 * (*l - *r).dot(left) + FEMORAL_NECK * h).clamp(0.045 * h, 0.07 * h);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::stick::{stick_skeleton, FREE_ARM};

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
    fn a_kneeling_foots_toe_bend_is_not_its_ankle() {
        let v = Vec3::new;
        let h = 1.7;
        // From the toe tip: the toes bent down to the floor 3 cm from the tip, then the
        // pointed foot and the shin in one straight line along it, the knee 55 cm on.
        let pl = Polyline::new(vec![
            v(0.0, 0.0, -0.62),
            v(0.0, 0.06, -0.60),
            v(0.0, 0.07, -0.05),
            v(0.0, 0.5, 0.0),
        ]);
        let leg = read_limb(&pl, &LEG, h);
        let along = pl.arc_at_nearest_point(leg.end).unwrap_or(0.0);
        assert!(
            along > 0.8 * proportion::FOOT * h,
            "ankle {} at {along}",
            leg.end
        );
        // A shin turning into a foot at the ankle keeps its corner.
        let standing = Polyline::new(vec![v(0.0, 0.02, 0.2), v(0.0, 0.07, 0.0), v(0.0, 0.5, 0.0)]);
        let leg = read_limb(&standing, &LEG, h);
        assert!((leg.end - v(0.0, 0.07, 0.0)).length() < 0.02, "{}", leg.end);
    }

    #[test]
    fn a_standing_leg_beside_a_flexed_one_takes_its_depth() {
        let v = Vec3::new;
        let f = Frame {
            up: Vec3::Y,
            front: Vec3::Z,
            left: Vec3::X,
            h: 1.7,
        };
        let limb = |root: Vec3| Limb {
            root,
            mid: root - Vec3::Y * 0.4,
            end: root - Vec3::Y * 0.8,
            tip: root - Vec3::Y * 0.8 + Vec3::Z * 0.2,
            mid_conf: 0.5,
            s_mid: 0.6,
        };
        // The torso line's junction lies 6 cm in front, where the raised thigh joins.
        let torso = Polyline::new(vec![v(0.0, 0.95, 0.06), v(0.0, 1.45, 0.0)]);
        let (mut l, mut r) = (limb(v(0.09, 0.95, 0.05)), limb(v(-0.09, 0.95, 0.05)));
        let flexed = [Some(v(0.09, 0.95, -0.01)), None];
        place_hips(
            &mut l,
            &mut r,
            &torso,
            f,
            Vec3::ZERO,
            v(0.0, 1.45, 0.0),
            flexed,
        );
        assert!((l.root.z - (-0.01)).abs() < 1e-4, "{}", l.root);
        assert!((r.root.z - l.root.z).abs() < 1e-4, "{} {}", l.root, r.root);
    }

    #[test]
    fn a_raised_thigh_does_not_tilt_the_pelvis() {
        let (h, neck) = (1.7, Vec3::new(0.0, 1.45, 0.02));
        // The raised leg's thigh, traced back from its knee, lands 9 cm high.
        let (mut l, mut r) = (Vec3::new(0.09, 1.0, 0.02), Vec3::new(-0.09, 0.91, 0.02));
        symmetric_hips(&mut l, &mut r, Vec3::X, neck, h);
        assert!((l.y - r.y).abs() <= 0.02 * h + 1e-3, "{l} {r}");
        assert!(((l.y + r.y) * 0.5 - 0.955).abs() < 1e-5, "{l} {r}");
        // Set out by the femoral neck on either side.
        let half = 0.09 + 0.006 * h;
        assert!(
            (l.x - half).abs() < 1e-5 && (r.x + half).abs() < 1e-5,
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
    fn an_arm_held_against_the_torso_still_gets_its_shoulder() {
        let v = Vec3::new;
        let joint =
            |rig: &Rig, b: Bone| rig.joints.iter().find(|j| j.bone == b).map(|j| j.position);
        // Free: out from the neck, down to the hand. Against the torso: its chain
        // begins at the elbow and joins the torso at the waist.
        let free = FREE_ARM;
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
    fn a_bowed_upper_torso_carries_the_shoulders_an_upright_one_does_not() {
        let f = Frame {
            up: Vec3::Y,
            front: Vec3::Z,
            left: Vec3::X,
            h: 1.7,
        };
        let chest = Vec3::new(0.0, 1.2, 0.0);
        let leaning = |deg: f32, aside: f32| {
            let a = deg.to_radians();
            let neck = chest + Vec3::new(aside, a.cos(), a.sin()) * 0.3;
            upper_torso_up(chest, neck, f)
        };
        // Upright, a little forward and off to one side: the body's own up.
        let up = leaning(10.0, 0.05);
        assert!(up.abs_diff_eq(Vec3::Y, 1e-6), "{up}");
        // Bowed 60° forward: turned by the 45° beyond the upright lean.
        let up = leaning(60.0, 0.0);
        let turned = up.dot(Vec3::Y).acos().to_degrees();
        assert!((turned - 45.0).abs() < 0.5 && up.z > 0.0, "{turned} {up}");
        // Leaning back as far: turned back.
        assert!(leaning(-60.0, 0.0).z < -0.6);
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
