//! The source skeleton's anatomy, found from its shape: which stretch of the clip's skeleton
//! plays each rig bone. No table of names: a skeleton is a tree whose five long ends are the
//! head, the hands and the feet, whatever its joints are called.
//!
//! 1. Leaves near each other along the tree (fingers, toes, eyes and jaw) end one limb; the
//!    five ends farthest from the body's centre are the limbs.
//! 2. The head is the end nearest the others along the tree; the feet are the pair of ends
//!    that meet farthest from the head; the pelvis is where the head's and feet's paths meet.
//! 3. Along each limb the two long bones are the last two at least half as long as its
//!    longest (upper arm and forearm, thigh and shin); the hand, foot and toes follow them,
//!    the shoulder precedes the upper arm. The head and neck are the spine's last two bones;
//!    the bones between the pelvis and the neck are the torso.
//! 4. Left and right by the joints' names when they say it (left/right, L/R twins), else by
//!    the feet: the toes point to the front.

use glam::Vec3;

use super::Clip;
use crate::rig::Bone;

/// Leaves closer than this share of the skeleton's size along the tree end one limb...
const TWIG_SHARE: f32 = 0.25;
/// ... and so do leaves this near in space at rest (a head's eyes and jaw hang from helper
/// joints far from the head in some skeletons).
const NEAR_SHARE: f32 = 0.05;
/// A limb's long bones are at least this share of its longest bone.
const LONG_BONE_SHARE: f32 = 0.5;

/// A limb's last piece, ending in a leaf, shorter than this share of the long bone before
/// it is a hand or a foot.
const END_PIECE_SHARE: f32 = 0.8;

/// The bones a leg's pieces play, in [`limb`]'s order (no shoulder; foot, toes), the left
/// leg first.
const LEG_ROLES: [[Option<Bone>; 5]; 2] = [
    [
        None,
        Some(Bone::LeftUpperLeg),
        Some(Bone::LeftLowerLeg),
        Some(Bone::LeftFoot),
        Some(Bone::LeftToes),
    ],
    [
        None,
        Some(Bone::RightUpperLeg),
        Some(Bone::RightLowerLeg),
        Some(Bone::RightFoot),
        Some(Bone::RightToes),
    ],
];
/// The bones an arm's pieces play (shoulder, upper arm, forearm, hand; no toes), the left
/// arm first.
const ARM_ROLES: [[Option<Bone>; 5]; 2] = [
    [
        Some(Bone::LeftShoulder),
        Some(Bone::LeftUpperArm),
        Some(Bone::LeftLowerArm),
        Some(Bone::LeftHand),
        None,
    ],
    [
        Some(Bone::RightShoulder),
        Some(Bone::RightUpperArm),
        Some(Bone::RightLowerArm),
        Some(Bone::RightHand),
        None,
    ],
];

/// Before a limb's upper bone, at most this many times its long bones' mean length (a
/// collarbone, a hip bone).
const MAX_BEFORE_UPPER: f32 = 1.2;

/// A source bone: from `joint`, whose rotation moves it, to its child `end`; `from` is where
/// it begins — `joint` itself, or for a bone in two pieces (a twist joint between them) the
/// first piece's start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    pub from: usize,
    pub joint: usize,
    pub end: usize,
}

impl Segment {
    fn new(joint: usize, end: usize) -> Self {
        Segment {
            from: joint,
            joint,
            end,
        }
    }
}

/// A torso bone with where it lies between the pelvis (0) and the neck (1), by length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorsoSegment {
    pub segment: Segment,
    pub from: f32,
    pub to: f32,
}

/// Which stretch of the source plays each rig bone.
#[derive(Clone, Debug)]
pub struct BoneMap {
    /// The joint whose rotation is the pelvis's (the rig's hips).
    pub pelvis: usize,
    /// Limbs, neck and head.
    pub bones: Vec<(Bone, Segment)>,
    /// The torso's bones from the pelvis up to the neck.
    pub torso: Vec<TorsoSegment>,
}

impl BoneMap {
    pub fn get(&self, bone: Bone) -> Option<Segment> {
        self.bones.iter().find(|(b, _)| *b == bone).map(|&(_, s)| s)
    }

    /// One line per rig bone: which source joint moves it (for `--verbose`).
    pub fn describe(&self, clip: &Clip) -> Vec<String> {
        let name = |j: usize| clip.joints.get(j).map(|x| x.name.as_str()).unwrap_or("?");
        let mut out = vec![format!("hips ← {}", name(self.pelvis))];
        for t in &self.torso {
            out.push(format!(
                "torso {:.2}–{:.2} ← {} → {}",
                t.from,
                t.to,
                name(t.segment.joint),
                name(t.segment.end)
            ));
        }
        for (b, s) in &self.bones {
            out.push(format!("{} ← {} → {}", b.vrm(), name(s.joint), name(s.end)));
        }
        out
    }

    /// The torso bone lying at `fraction` of the way from the pelvis to the neck.
    pub fn torso_at(&self, fraction: f32) -> Option<Segment> {
        self.torso
            .iter()
            .find(|t| fraction <= t.to)
            .or(self.torso.last())
            .map(|t| t.segment)
    }
}

/// The clip's skeleton as a tree at rest.
struct Tree {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    rest: Vec<Vec3>,
    /// Length of the bone from the parent to each joint.
    len: Vec<f32>,
    /// Summed bone length from the root.
    depth: Vec<f32>,
    names: Vec<String>,
}

impl Tree {
    fn new(clip: &Clip) -> Self {
        let (_, rest) = clip.rest_world();
        let n = clip.joints.len();
        let parent: Vec<Option<usize>> = clip
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| j.parent.filter(|&p| p < i))
            .collect();
        let mut children = vec![Vec::new(); n];
        let mut len = vec![0.0; n];
        let mut depth = vec![0.0; n];
        for i in 0..n {
            if let Some(p) = parent[i] {
                children[p].push(i);
                len[i] = rest[i].distance(rest[p]);
                depth[i] = depth[p] + len[i];
            }
        }
        let names = clip.joints.iter().map(|j| j.name.clone()).collect();
        Tree {
            parent,
            children,
            rest,
            len,
            depth,
            names,
        }
    }

    /// The path from `from` down to its descendant `to`, both included.
    fn path(&self, from: usize, to: usize) -> Vec<usize> {
        let mut out = vec![to];
        let mut j = to;
        while j != from {
            match self.parent[j] {
                Some(p) => {
                    out.push(p);
                    j = p;
                }
                None => break,
            }
        }
        out.reverse();
        out
    }

    fn ancestors(&self, j: usize) -> Vec<usize> {
        let mut out = vec![j];
        let mut k = j;
        while let Some(p) = self.parent[k] {
            out.push(p);
            k = p;
        }
        out
    }

    fn meet(&self, a: usize, b: usize) -> usize {
        let up_a = self.ancestors(a);
        self.ancestors(b)
            .into_iter()
            .find(|j| up_a.contains(j))
            .unwrap_or(0)
    }

    fn distance(&self, a: usize, b: usize) -> f32 {
        self.depth[a] + self.depth[b] - 2.0 * self.depth[self.meet(a, b)]
    }

    /// The bones along a path that have length, each with the joint that moves it; bones
    /// hanging from `skip` (the pelvis, or where an arm leaves the spine) are left out.
    fn segments(&self, path: &[usize], skip: usize, eps: f32) -> Vec<Segment> {
        path.iter()
            .skip(1)
            .filter_map(|&e| {
                let p = self.parent[e]?;
                (p != skip && self.len[e] > eps).then_some(Segment::new(p, e))
            })
            .collect()
    }

    fn seg_len(&self, s: Segment) -> f32 {
        self.rest[s.end].distance(self.rest[s.from])
    }
}

/// Maps the clip's skeleton onto the rig's bones, or says what it could not find.
pub fn map_skeleton(clip: &Clip) -> Result<BoneMap, String> {
    if clip.joints.len() < 5 {
        return Err(format!(
            "its skeleton has {} joints; a human's has at least the head, two hands and two feet",
            clip.joints.len()
        ));
    }
    let tree = Tree::new(clip);
    let (lo, hi) = tree.rest.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), &p| (l.min(p), h.max(p)),
    );
    let size = (hi - lo).length();
    if size <= 0.0 {
        return Err("its skeleton has no extent at rest (every joint in one place)".into());
    }
    let ends = extremities(&tree, size)?;
    let (head, hands, feet) = name_the_ends(&tree, &ends);
    let pelvis = tree.meet(head, feet[0]);
    let arm_roots = hands.map(|h| tree.meet(h, head));
    let head_joint = head_joint(&tree, &tree.path(pelvis, head), &arm_roots);
    let eps = 1e-4 * size;
    let mut missing = Vec::new();
    let mut bones = Vec::new();

    let spine_path = tree.path(pelvis, head_joint);
    let spine = tree.segments(&spine_path, pelvis, eps);
    if let Some(&next) = tree.path(head_joint, head).get(1) {
        bones.push((Bone::Head, Segment::new(head_joint, next)));
    }
    let branch_at = arm_roots
        .iter()
        .filter_map(|r| spine_path.iter().position(|j| j == r))
        .min()
        .unwrap_or(0);
    let (torso, neck_start) = head_neck_torso(&tree, &spine, &spine_path, branch_at, &mut bones);
    if !bones.iter().any(|(b, _)| *b == Bone::Head) {
        missing.push(Bone::Head);
    }

    let legs = feet.map(|f| tree.segments(&tree.path(pelvis, f), pelvis, eps));
    let legs = merge_twists(&tree, clip, legs);
    let arms = [0, 1].map(|k| tree.segments(&tree.path(arm_roots[k], hands[k]), arm_roots[k], eps));
    let arms = merge_twists(&tree, clip, arms);
    let left_leg = left_of_pair(&tree, &legs, feet, pelvis, head, None)?;
    let left_dir = tree.rest[legs[left_leg][0].joint] - tree.rest[legs[1 - left_leg][0].joint];
    let left_arm = left_of_pair(&tree, &arms, hands, pelvis, head, Some(left_dir))?;
    for (k, leg) in legs.iter().enumerate() {
        let roles = LEG_ROLES[usize::from(k != left_leg)];
        limb(&tree, leg, roles, &mut bones, &mut missing);
    }
    for (k, arm) in arms.iter().enumerate() {
        let roles = ARM_ROLES[usize::from(k != left_arm)];
        limb(&tree, arm, roles, &mut bones, &mut missing);
    }
    if torso.is_empty() {
        return Err(format!(
            "no torso bones between the pelvis '{}' and the neck '{}'",
            tree.names[pelvis], tree.names[neck_start]
        ));
    }
    if !missing.is_empty() {
        let names: Vec<&str> = missing.iter().map(|b| b.vrm()).collect();
        return Err(format!(
            "could not find these bones: {} (each limb needs two long bones; bones split in pieces along a limb, as twist bones, are not read yet)",
            names.join(", ")
        ));
    }
    Ok(BoneMap {
        pelvis,
        bones,
        torso,
    })
}

/// The five limb ends. Leaves closer than [`TWIG_SHARE`] of the skeleton's size along the
/// tree, or [`NEAR_SHARE`] in space, are twigs of one end; of the ends, the five farthest from the body's centre (the
/// joint nearest every leaf) are the limbs (a breast, a prop or a tail is nearer). Each end
/// is its leaf farthest from the centre; the five come farthest first, so the head, the
/// nearest of them, comes last.
fn extremities(tree: &Tree, size: f32) -> Result<Vec<usize>, String> {
    let n = tree.parent.len();
    let leaves: Vec<usize> = (0..n).filter(|&j| tree.children[j].is_empty()).collect();
    let mut group = crate::geometry::DisjointSets::new(leaves.len());
    for i in 0..leaves.len() {
        for j in i + 1..leaves.len() {
            let near = tree.rest[leaves[i]].distance(tree.rest[leaves[j]]) < NEAR_SHARE * size;
            if near || tree.distance(leaves[i], leaves[j]) < TWIG_SHARE * size {
                group.union(i, j);
            }
        }
    }
    let centre = (0..n)
        .min_by(|&a, &b| {
            let far = |j: usize| {
                leaves
                    .iter()
                    .map(|&l| tree.distance(j, l))
                    .fold(0.0, f32::max)
            };
            far(a).total_cmp(&far(b))
        })
        .unwrap_or(0);
    let mut ends: Vec<(f32, usize)> = Vec::new();
    for g in 0..leaves.len() {
        let members: Vec<usize> = (0..leaves.len())
            .filter(|&i| group.find(i) == g)
            .map(|i| leaves[i])
            .collect();
        let Some(&leaf) = members.iter().max_by(|&&a, &&b| {
            tree.distance(centre, a)
                .total_cmp(&tree.distance(centre, b))
        }) else {
            continue;
        };
        ends.push((tree.distance(centre, leaf), leaf));
    }
    if ends.len() < 5 {
        let names: Vec<&str> = ends.iter().map(|&(_, e)| tree.names[e].as_str()).collect();
        return Err(format!(
            "its skeleton has {} limb ends ({}); a human's has 5 (the head, two hands, two feet)",
            ends.len(),
            names.join(", ")
        ));
    }
    ends.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(ends.into_iter().take(5).map(|(_, e)| e).collect())
}

/// The head (the end nearest the body's centre: `ends` come farthest first), the hands and
/// the feet (of the two pairs, the one that meets farther from the head).
fn name_the_ends(tree: &Tree, ends: &[usize]) -> (usize, [usize; 2], [usize; 2]) {
    let head = ends[ends.len() - 1];
    let r: Vec<usize> = ends.iter().copied().filter(|&e| e != head).collect();
    // Of the three ways to pair the other four, the feet meet far from the head and the
    // hands near it.
    let pairings = [
        ([r[0], r[1]], [r[2], r[3]]),
        ([r[0], r[2]], [r[1], r[3]]),
        ([r[0], r[3]], [r[1], r[2]]),
    ];
    let from_head = |p: [usize; 2]| tree.distance(head, tree.meet(p[0], p[1]));
    let mut best = (f32::MIN, [r[0], r[1]], [r[2], r[3]]);
    for (a, b) in pairings {
        for (feet, hands) in [(a, b), (b, a)] {
            let score = from_head(feet) - from_head(hands);
            if score > best.0 {
                best = (score, hands, feet);
            }
        }
    }
    let (_, hands, feet) = best;
    (head, hands, feet)
}

/// The head's joint: the first joint above where the arms leave that branches (into the
/// head top, eyes, jaw), else the head leaf's parent.
fn head_joint(tree: &Tree, to_head: &[usize], arm_roots: &[usize; 2]) -> usize {
    let above = to_head
        .iter()
        .rposition(|j| arm_roots.contains(j))
        .map_or(0, |i| i + 1);
    let leaf = to_head[to_head.len() - 1];
    to_head[above.min(to_head.len() - 1)..]
        .iter()
        .copied()
        .find(|&j| j != leaf && tree.children[j].len() >= 2)
        .unwrap_or_else(|| tree.parent[leaf].unwrap_or(leaf))
}

/// The neck (the spine's last bone, when it starts above where the arms leave) and the
/// torso below it with its fractions. Returns the torso and the joint where it ends.
fn head_neck_torso(
    tree: &Tree,
    spine: &[Segment],
    spine_path: &[usize],
    branch_at: usize,
    bones: &mut Vec<(Bone, Segment)>,
) -> (Vec<TorsoSegment>, usize) {
    let at = |j: usize| spine_path.iter().position(|&k| k == j).unwrap_or(0);
    let mut upper_end = spine.len();
    if let Some(&neck) = spine.last().filter(|s| at(s.joint) >= branch_at) {
        bones.push((Bone::Neck, neck));
        upper_end -= 1;
    }
    let neck_start = spine
        .get(upper_end)
        .map(|s| s.joint)
        .unwrap_or(spine_path[spine_path.len() - 1]);
    let pelvis = spine_path[0];
    let total = tree.depth[neck_start] - tree.depth[pelvis];
    let torso = spine[..upper_end]
        .iter()
        .map(|&s| TorsoSegment {
            segment: s,
            from: (tree.depth[s.joint] - tree.depth[pelvis]) / total.max(f32::EPSILON),
            to: (tree.depth[s.end] - tree.depth[pelvis]) / total.max(f32::EPSILON),
        })
        .collect();
    (torso, neck_start)
}

/// Assigns a limb's bones: `roles` = [shoulder, upper, lower, hand or foot, toes]; the two
/// long bones are the last two at least half as long as the limb's longest.
fn limb(
    tree: &Tree,
    segments: &[Segment],
    roles: [Option<Bone>; 5],
    bones: &mut Vec<(Bone, Segment)>,
    missing: &mut Vec<Bone>,
) {
    let longest = segments
        .iter()
        .map(|&s| tree.seg_len(s))
        .fold(0.0, f32::max);
    let mut long: Vec<usize> = (0..segments.len())
        .filter(|&i| tree.seg_len(segments[i]) >= LONG_BONE_SHARE * longest)
        .collect();
    // A hand or foot without fingers or toes ends the limb in one piece that may be long:
    // a last piece ending in a leaf and clearly shorter than the bone before it is the
    // hand (or foot), not the forearm (or shin).
    if let [.., before, last] = long[..] {
        let end = segments[last].end;
        let short = tree.seg_len(segments[last]) < END_PIECE_SHARE * tree.seg_len(segments[before]);
        if last == segments.len() - 1 && tree.children[end].is_empty() && short {
            long.pop();
        }
    }
    let [Some(upper), Some(lower)] = [roles[1], roles[2]] else {
        return;
    };
    if long.len() < 2 {
        missing.extend([upper, lower]);
        return;
    }
    let (u, l) = (long[long.len() - 2], long[long.len() - 1]);
    // Before the upper bone lie at most a hip's or a collarbone's length; more means the
    // long bones are split in pieces (twist bones along the chain), which this reading
    // would take for the upper and lower bone.
    let before: f32 = segments[..u].iter().map(|&s| tree.seg_len(s)).sum();
    let pair = 0.5 * (tree.seg_len(segments[u]) + tree.seg_len(segments[l]));
    if before > MAX_BEFORE_UPPER * pair {
        missing.extend([upper, lower]);
        return;
    }
    bones.push((upper, segments[u]));
    bones.push((lower, segments[l]));
    if let (Some(b), Some(i)) = (roles[0], u.checked_sub(1)) {
        bones.push((b, segments[i]));
    }
    let is_arm = roles[4].is_none();
    if let (true, Some(hand)) = (is_arm, roles[3]) {
        bones.extend(hand_segment(tree, segments[l]).map(|s| (hand, s)));
        return;
    }
    for (role, i) in [(roles[3], l + 1), (roles[4], l + 2)] {
        if let (Some(b), Some(&s)) = (role, segments.get(i)) {
            bones.push((b, s));
        }
    }
}

/// Consecutive pieces this near in direction at rest may be one bone...
const TWIST_ALIGN_DEG: f32 = 10.0;
/// ... when the joint between them never swings its piece more than this (it only twists)...
const TWIST_SWING_DEG: f32 = 3.0;
/// ... while some joint of the limb swings at least this (the clip moves the limb).
const LIMB_MOVES_DEG: f32 = 10.0;

/// How far a joint's rotation ever swings the bone to its child `end` off its rest
/// direction over the clip (twist about the bone itself does not count).
fn swing(clip: &Clip, joint: usize, end: usize) -> f32 {
    let Some(o) = clip.joints.get(end).and_then(|e| e.offset.try_normalize()) else {
        return 0.0;
    };
    let rest = clip.joints[joint].rest * o;
    clip.frames
        .iter()
        .filter_map(|p| p.local.get(joint))
        .map(|q| (*q * o).angle_between(rest))
        .fold(0.0, f32::max)
}

/// A long bone in two pieces with a twist joint between (as MakeHuman's default skeleton
/// splits the upper and lower arms and legs) made one bone: pieces in line at rest, the
/// joint between them never swinging its piece — in either of the twin limbs, so a knee
/// held straight on one side is told from a twist joint by the other — while the clip
/// bends the limbs elsewhere. A clip that holds both limbs still cannot tell a twist joint
/// from a straight knee: nothing is merged.
fn merge_twists(tree: &Tree, clip: &Clip, limbs: [Vec<Segment>; 2]) -> [Vec<Segment>; 2] {
    let swings = [&limbs[0], &limbs[1]].map(|l| {
        l.iter()
            .map(|s| swing(clip, s.joint, s.end))
            .collect::<Vec<f32>>()
    });
    let moves = swings
        .iter()
        .flatten()
        .any(|&w| w >= LIMB_MOVES_DEG.to_radians());
    if !moves {
        return limbs;
    }
    let twins = limbs[0].len() == limbs[1].len();
    let still = |k: usize, i: usize| {
        let own = swings[k][i] <= TWIST_SWING_DEG.to_radians();
        own && (!twins || swings[1 - k][i] <= TWIST_SWING_DEG.to_radians())
    };
    let dir = |s: &Segment| (tree.rest[s.end] - tree.rest[s.from]).normalize_or_zero();
    let mut k = 0;
    limbs.map(|segments| {
        let mut out: Vec<Segment> = Vec::with_capacity(segments.len());
        for (i, s) in segments.into_iter().enumerate() {
            match out.last_mut() {
                Some(prev)
                    if prev.end == s.joint
                        && dir(prev).dot(dir(&s)) >= TWIST_ALIGN_DEG.to_radians().cos()
                        && still(k, i) =>
                {
                    prev.joint = s.joint;
                    prev.end = s.end;
                }
                _ => out.push(s),
            }
        }
        k += 1;
        out
    })
}

/// The hand: from the wrist (past joints of no length that sit there) to the child that
/// best continues the forearm — the middle of the hand, not the thumb.
fn hand_segment(tree: &Tree, forearm: Segment) -> Option<Segment> {
    let along = (tree.rest[forearm.end] - tree.rest[forearm.joint]).normalize_or_zero();
    let mut at_wrist = vec![forearm.end];
    let mut best: Option<(f32, Segment)> = None;
    while let Some(j) = at_wrist.pop() {
        for &c in &tree.children[j] {
            if tree.len[c] <= 1e-6 * tree.len[forearm.end].max(1e-6) {
                at_wrist.push(c);
                continue;
            }
            let cos = along.dot((tree.rest[c] - tree.rest[j]).normalize_or_zero());
            if best.is_none_or(|(b, _)| cos > b) {
                best = Some((cos, Segment::new(j, c)));
            }
        }
    }
    best.map(|(_, s)| s)
}

/// Which of two limbs is the left one: by the names along them when they say it, else by
/// the body's geometry (`left`, for the arms: the left leg's side; for the legs: the toes
/// point to the front, and left = up × front).
fn left_of_pair(
    tree: &Tree,
    limbs: &[Vec<Segment>; 2],
    ends: [usize; 2],
    pelvis: usize,
    head: usize,
    left: Option<Vec3>,
) -> Result<usize, String> {
    let path = |k: usize| tree.ancestors(ends[k]);
    let (a, b) = (path(0), path(1));
    let votes: i32 = a
        .iter()
        .zip(b.iter())
        .map(|(&x, &y)| side_vote(&tree.names[x], &tree.names[y]))
        .sum();
    if votes != 0 {
        return Ok(if votes > 0 { 0 } else { 1 });
    }
    let left = match left {
        Some(l) => l,
        None => {
            let up = (tree.rest[head] - tree.rest[pelvis]).normalize_or(Vec3::Y);
            let front: Vec3 = limbs
                .iter()
                .filter_map(|l| l.last())
                .map(|s| {
                    let d = tree.rest[s.end] - tree.rest[s.joint];
                    d - up * up.dot(d)
                })
                .sum();
            if front.length() < 1e-6 {
                return Err("cannot tell left from right: the names do not say it and the feet do not point anywhere".into());
            }
            up.cross(front.normalize())
        }
    };
    let start = |k: usize| {
        limbs[k]
            .first()
            .map(|s| tree.rest[s.joint])
            .unwrap_or(tree.rest[ends[k]])
    };
    Ok(if (start(0) - start(1)).dot(left) >= 0.0 {
        0
    } else {
        1
    })
}

/// +1 when `a` names a left part and `b` its right twin, −1 for the reverse, 0 when the
/// names do not tell.
fn side_vote(a: &str, b: &str) -> i32 {
    let (a, b) = (a.to_ascii_lowercase(), b.to_ascii_lowercase());
    if a == b {
        return 0;
    }
    if a.contains("left") && b.contains("right") {
        return 1;
    }
    if a.contains("right") && b.contains("left") {
        return -1;
    }
    let (ab, bb) = (a.as_bytes(), b.as_bytes());
    if ab.len() != bb.len() {
        return 0;
    }
    let diff: Vec<usize> = (0..ab.len()).filter(|&i| ab[i] != bb[i]).collect();
    match diff.as_slice() {
        [i] if ab[*i] == b'l' && bb[*i] == b'r' => 1,
        [i] if ab[*i] == b'r' && bb[*i] == b'l' => -1,
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_votes_read_common_conventions() {
        assert_eq!(side_vote("LeftUpLeg", "RightUpLeg"), 1);
        assert_eq!(side_vote("mixamorig:RightArm", "mixamorig:LeftArm"), -1);
        assert_eq!(side_vote("thigh_l", "thigh_r"), 1);
        assert_eq!(side_vote("UpArm_R", "UpArm_L"), -1);
        assert_eq!(side_vote("LHipJoint", "RHipJoint"), 1);
        assert_eq!(side_vote("upperarm01.L", "upperarm01.R"), 1);
        assert_eq!(side_vote("Spine", "Spine"), 0);
        assert_eq!(side_vote("joint12", "joint13"), 0);
    }
}
