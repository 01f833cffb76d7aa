//! The rig's bones as territories (where each bone's heat goes) and the body-part rules:
//! the chain each bone belongs to, the bones a point may take weight from, and the bones
//! between whose points heat may flow. In: the [`Rig`]; out: [`Bones`].

use super::closest_on_segment;
use crate::rig::{Bone, Joint, Rig};
use glam::Vec3;

/// Joints beyond this many are ignored (a humanoid rig has 22).
pub(super) const MAX_JOINTS: usize = 64;

/// The chain a bone belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Part {
    Torso,
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
}

fn part(b: Bone) -> Part {
    use Bone::*;
    match b {
        Hips | Spine | Chest | UpperChest | Neck | Head => Part::Torso,
        LeftShoulder | LeftUpperArm | LeftLowerArm | LeftHand => Part::LeftArm,
        RightShoulder | RightUpperArm | RightLowerArm | RightHand => Part::RightArm,
        LeftUpperLeg | LeftLowerLeg | LeftFoot | LeftToes => Part::LeftLeg,
        RightUpperLeg | RightLowerLeg | RightFoot | RightToes => Part::RightLeg,
    }
}

/// Whether a point whose nearest visible bone is `near` may take weight from `other`.
fn may_take(near: Bone, other: Bone) -> bool {
    use Bone::*;
    let (pn, po) = (part(near), part(other));
    if pn == po {
        return true;
    }
    match pn {
        Part::Torso => matches!(
            other,
            LeftShoulder
                | RightShoulder
                | LeftUpperArm
                | RightUpperArm
                | LeftUpperLeg
                | RightUpperLeg
        ),
        Part::LeftArm | Part::RightArm => matches!(other, UpperChest | Chest | Spine),
        Part::LeftLeg | Part::RightLeg => matches!(other, Hips | Spine),
    }
}

/// Steps between two bones in the hierarchy.
fn hierarchy_distance(a: Bone, b: Bone) -> usize {
    let mut up_a = Vec::with_capacity(8);
    let mut x = Some(a);
    while let Some(bone) = x {
        up_a.push(bone);
        x = bone.parent();
    }
    let mut y = Some(b);
    let mut steps_b = 0;
    while let Some(bone) = y {
        if let Some(steps_a) = up_a.iter().position(|&u| u == bone) {
            return steps_a + steps_b;
        }
        steps_b += 1;
        y = bone.parent();
    }
    usize::MAX
}

/// Whether heat may flow between neighbours whose nearest bones are `a` and `b`.
fn linked(a: Bone, b: Bone) -> bool {
    let (pa, pb) = (part(a), part(b));
    if pa != Part::Torso && pb != Part::Torso && pa != pb {
        return false;
    }
    hierarchy_distance(a, b) <= 2
}

/// How far back along the parent bone (fraction of the standing height) a bone's
/// territory starts. The artists' segments give the head the whole jaw, which hangs
/// below the skull-base joint, start the neck a little below its joint, and give the
/// foot the ankle.
pub(super) fn boundary_shift(b: Bone) -> f32 {
    use Bone::*;
    match b {
        Head => 0.04,
        Neck => 0.015,
        LeftFoot | RightFoot => 0.02,
        _ => 0.0,
    }
}

/// Tilt (tangent of the angle) of the plane between the torso and an upper arm: from
/// across the arm's axis towards the body's up, so the deltoid over the shoulder goes
/// with the arm and the armpit below stays with the torso.
const SHOULDER_TILT: f32 = 1.0;
/// Tilt of the plane between the pelvis and a thigh, towards the outside: the flank
/// over the hip joint goes with the thigh, the groin only below it.
const HIP_TILT: f32 = 0.6;
/// Tilt of the plane between the neck and the head, towards the front: the jaw and chin
/// go with the head, the nape stays with the neck.
const HEAD_TILT: f32 = 0.5;

/// A plane between two bones' territories: points on the normal's side go to `distal`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Cut {
    pub(super) proximal: u16,
    pub(super) distal: u16,
    pub(super) point: Vec3,
    pub(super) normal: Vec3,
}

/// Segments of one bone's territory (a polyline, plus branches into children).
#[derive(Clone, Copy, Debug)]
pub(super) struct Shape {
    segs: [(Vec3, Vec3); 6],
    len: usize,
}

impl Shape {
    fn push(&mut self, a: Vec3, b: Vec3) {
        if self.len < self.segs.len() {
            self.segs[self.len] = (a, b);
            self.len += 1;
        }
    }
    /// Distance from `p` and the nearest point.
    pub(super) fn closest(&self, p: Vec3) -> (f32, Vec3) {
        let mut best = (f32::INFINITY, p);
        for &(a, b) in &self.segs[..self.len] {
            let q = closest_on_segment(p, a, b);
            let d = (q - p).length();
            if d < best.0 {
                best = (d, q);
            }
        }
        best
    }
}

/// The rig's bones as territories, with the part rules as tables indexed by joint.
pub(super) struct Bones {
    pub(super) shapes: Vec<Shape>,
    pub(super) bone: Vec<Bone>,
    pub(super) part: Vec<Part>,
    /// Extremities: hands, feet, toes, head.
    pub(super) thin: Vec<bool>,
    /// Tilted planes that decide between a limb's root bone and its parent.
    pub(super) cuts: Vec<Cut>,
    /// `allowed[near * m + other]`.
    allowed: Vec<bool>,
    /// `linked[a * m + b]`.
    linked: Vec<bool>,
}

impl Bones {
    pub(super) fn new(rig: &Rig, height: f32) -> Bones {
        let joints = &rig.joints[..rig.joints.len().min(MAX_JOINTS)];
        let m = joints.len();
        let mut allowed = vec![false; m * m];
        let mut link = vec![false; m * m];
        for (a, ja) in joints.iter().enumerate() {
            for (b, jb) in joints.iter().enumerate() {
                allowed[a * m + b] = may_take(ja.bone, jb.bone);
                link[a * m + b] = linked(ja.bone, jb.bone);
            }
        }
        let tree = JointTree { joints, height };
        let start = tree.territory_starts();
        Bones {
            cuts: tree.cuts(rig, &start),
            shapes: tree.territory_shapes(&start),
            bone: joints.iter().map(|j| j.bone).collect(),
            part: joints.iter().map(|j| part(j.bone)).collect(),
            thin: joints
                .iter()
                .map(|j| {
                    use Bone::*;
                    matches!(
                        j.bone,
                        LeftHand | RightHand | LeftFoot | RightFoot | LeftToes | RightToes | Head
                    )
                })
                .collect(),
            allowed,
            linked: link,
        }
    }
    pub(super) fn len(&self) -> usize {
        self.shapes.len()
    }
    /// Per bone, whether a point whose nearest visible bone is `near` may take from it.
    pub(super) fn allowed_from(&self, near: u16) -> &[bool] {
        let m = self.len();
        let start = (near as usize * m).min(self.allowed.len());
        &self.allowed[start..(start + m).min(self.allowed.len())]
    }
    pub(super) fn links(&self, a: u16, b: u16) -> bool {
        self.linked[a as usize * self.len() + b as usize]
    }
}

/// The rig's joints (at most [`MAX_JOINTS`]) as a tree, for building the territories.
struct JointTree<'a> {
    joints: &'a [Joint],
    height: f32,
}

impl JointTree<'_> {
    fn parent(&self, j: usize) -> Option<usize> {
        let m = self.joints.len();
        self.joints[j].parent.filter(|&p| p < m && p != j)
    }

    fn close(&self, a: Vec3, b: Vec3) -> bool {
        (a - b).length() <= 1e-4 * self.height.max(1e-12)
    }

    /// A child continues its parent's line when it starts at the parent's tail.
    fn continues(&self, j: usize) -> bool {
        let joints = self.joints;
        self.parent(j)
            .is_some_and(|p| self.close(joints[p].tail, joints[j].position))
    }

    /// Where each bone's territory starts: its head, or back along its parent.
    fn territory_starts(&self) -> Vec<Vec3> {
        let (joints, height) = (self.joints, self.height);
        (0..joints.len())
            .map(|j| {
                let head = joints[j].position;
                match self.parent(j) {
                    Some(p) if self.continues(j) => {
                        let back = joints[p].position - head;
                        let l = back.length();
                        if l > 0.0 {
                            head + back * (boundary_shift(joints[j].bone) * height / l).min(0.9)
                        } else {
                            head
                        }
                    }
                    _ => head,
                }
            })
            .collect()
    }

    /// Each bone's territory: from its start to where its main child's starts, plus
    /// branches out to the children off its line.
    fn territory_shapes(&self, start: &[Vec3]) -> Vec<Shape> {
        let joints = self.joints;
        let m = joints.len();
        let mut shapes = vec![
            Shape {
                segs: [(Vec3::ZERO, Vec3::ZERO); 6],
                len: 0
            };
            m
        ];
        for (j, shape) in shapes.iter_mut().enumerate() {
            let (head, tail) = (joints[j].position, joints[j].tail);
            if !self.close(start[j], head) {
                shape.push(start[j], head);
            }
            // Up to where the main child's territory starts.
            let main = (0..m).find(|&c| self.parent(c) == Some(j) && self.continues(c));
            shape.push(head, main.map_or(tail, |c| start[c]));
            // Children starting off the bone's line (the legs at the hips): the bone
            // reaches out to them, the way the pelvis reaches the hip joints.
            for c in (0..m).filter(|&c| self.parent(c) == Some(j) && !self.continues(c)) {
                let h = joints[c].position;
                shape.push(closest_on_segment(h, head, tail), h);
            }
        }
        shapes
    }

    /// Planes through the shoulder and hip joints, tilted from across the limb's
    /// axis, decide between the limb's root bone and its parent.
    fn cuts(&self, rig: &Rig, start: &[Vec3]) -> Vec<Cut> {
        let joints = self.joints;
        let mut cuts = Vec::new();
        for (d, jd) in joints.iter().enumerate() {
            let arm = matches!(jd.bone, Bone::LeftUpperArm | Bone::RightUpperArm);
            let leg = matches!(jd.bone, Bone::LeftUpperLeg | Bone::RightUpperLeg);
            let Some(p) = self.parent(d) else { continue };
            let axis = (jd.tail - jd.position).normalize_or_zero();
            let (toward, t) = if arm {
                (rig.up, SHOULDER_TILT)
            } else if leg {
                (jd.position - joints[p].position, HIP_TILT)
            } else if jd.bone == Bone::Head {
                (rig.front, HEAD_TILT)
            } else {
                continue;
            };
            let side = (toward - axis * toward.dot(axis)).normalize_or_zero();
            let normal = (axis + side * t).normalize_or_zero();
            if normal == Vec3::ZERO {
                continue;
            }
            cuts.push(Cut {
                proximal: p as u16,
                distal: d as u16,
                point: start[d],
                normal,
            });
        }
        cuts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn part_rules() {
        use Bone::*;
        assert!(!may_take(LeftHand, RightHand));
        assert!(!may_take(LeftLowerArm, LeftUpperLeg));
        assert!(!may_take(Chest, LeftLowerArm));
        assert!(may_take(LeftUpperArm, Chest));
        assert!(may_take(Chest, LeftUpperArm));
        assert!(may_take(LeftUpperLeg, Hips));
        assert!(!linked(LeftUpperLeg, RightUpperLeg));
        assert!(!linked(LeftHand, LeftUpperLeg));
        assert!(!linked(LeftLowerArm, Spine));
        assert!(linked(LeftUpperArm, UpperChest));
        assert!(linked(LeftLowerArm, LeftUpperArm));
        assert_eq!(hierarchy_distance(LeftHand, RightHand), 8);
        assert_eq!(hierarchy_distance(Head, Head), 0);
    }
}
