//! The rig and its surface reposed into VRM's T-pose (its tpose.md): the upper arms raised
//! about the shoulders to horizontal, straight out to each side, the forearms and hands in
//! line with them; legs, spine, head and shoulders as the scan stands. The surface follows
//! by linear blend skinning with the rig's own weights. In: a rig, its surface points and
//! weights (input frame); out: the reposed rig and points, and how much the surface's
//! triangles were distorted ([`Distortion`]), which says whether the weights carried the
//! arms cleanly.

use std::num::NonZeroUsize;

use glam::{Quat, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};

use super::{Bone, Rig};

/// Each joint's rigid motion into the T-pose: world rotation about its rest head, and
/// where that head goes.
#[derive(Clone, Debug)]
pub struct Repose {
    pub rotation: Vec<Quat>,
    pub from: Vec<Vec3>,
    pub to: Vec<Vec3>,
}

impl Repose {
    /// Joint `j`'s motion applied to a point.
    pub fn apply(&self, j: usize, p: Vec3) -> Vec3 {
        self.rotation[j] * (p - self.from[j]) + self.to[j]
    }

    /// A point moved by the blend of its joints' motions (weights normalised here; none
    /// usable leaves it where it is, as the exporter binds such a vertex to the root).
    pub fn skin(&self, p: Vec3, weights: &[(u16, f32); 4]) -> Vec3 {
        let mut sum = Vec3::ZERO;
        let mut total = 0.0f32;
        for &(j, w) in weights {
            let j = usize::from(j);
            if w.is_finite() && w > 0.0 && j < self.rotation.len() {
                sum += self.apply(j, p) * w;
                total += w;
            }
        }
        if total > 0.0 {
            sum / total
        } else {
            p
        }
    }
}

/// The motions that put `rig` in the T-pose: each arm's three bones turned, in turn, onto
/// the person's side direction (`up × front` for the left, its opposite for the right),
/// by the smallest rotation that does it; every other joint moves rigidly with its parent.
pub fn t_pose_motion(rig: &Rig) -> Repose {
    let left = rig.up.cross(rig.front).normalize_or(Vec3::X);
    let n = rig.joints.len();
    let mut rotation = vec![Quat::IDENTITY; n];
    let mut to: Vec<Vec3> = rig.joints.iter().map(|j| j.position).collect();
    let from = to.clone();
    let side = |b: Bone| -> Option<Vec3> {
        let [l, r] = Bone::ARMS;
        if l.contains(&b) {
            Some(left)
        } else if r.contains(&b) {
            Some(-left)
        } else {
            None
        }
    };
    // Parents come before children, so each parent's motion is known.
    for (i, j) in rig.joints.iter().enumerate() {
        let inherited = j.parent.map_or(Quat::IDENTITY, |p| rotation[p]);
        if let Some(p) = j.parent {
            to[i] = to[p] + rotation[p] * (j.position - rig.joints[p].position);
        }
        rotation[i] = match (side(j.bone), (j.tail - j.position).try_normalize()) {
            (Some(target), Some(dir)) => {
                let now = inherited * dir;
                (Quat::from_rotation_arc(now, target) * inherited).normalize()
            }
            _ => inherited,
        };
    }
    Repose { rotation, from, to }
}

/// The rig in the T-pose: each joint at its moved head, its tail carried by its motion.
pub fn reposed_rig(rig: &Rig, motion: &Repose) -> Rig {
    let mut out = rig.clone();
    for (i, j) in out.joints.iter_mut().enumerate() {
        j.tail = motion.apply(i, j.tail);
        j.position = motion.to[i];
    }
    out
}

/// How the T-pose changed the surface: over a mesh's triangles, or over a cloud's pairs of
/// near neighbours on one bone or two linked ones (a cloud has no faces to turn over).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Distortion {
    /// Triangles (mesh) or neighbour pairs (cloud) looked at.
    pub elements: usize,
    /// The largest factor by which an edge grew or shrank (≥ 1; 1 is unchanged).
    pub worst_edge: f32,
    /// Elements with an edge grown or shrunk more than [`STRETCH_LIMIT`] times.
    pub stretched: usize,
    /// Triangles turned over: their normal against the one their joints' rotation gives.
    pub flipped: usize,
}

/// An edge this many times longer or shorter than it was is a visible tear or pinch.
pub const STRETCH_LIMIT: f32 = 3.0;
/// The T-pose is kept when no edge changed more than this many times...
pub const WORST_EDGE_LIMIT: f32 = 5.0;
/// ...and at most this share of the elements is stretched or flipped. On the dev meshes
/// (24 people in six poses, five artists' characters), those whose arms hang free (A-pose,
/// T-pose, crouch, two of the four walks, the characters bar two clothed ones) stay under
/// 4.5× and 0.11 %; those whose arms or hands touch the body or each other tear (6.3× to
/// 3,300×, 0.18 % to 2.1 %). Their 24 scans as clouds: 14 under 4.5×, the arms forward
/// and one arm up from 6.0× (two in between, a crouch and a walk at 5.5× and 5.7×, look
/// sound when forced but keep their pose).
pub const BAD_SHARE_LIMIT: f32 = 0.0015;

impl Distortion {
    /// Whether the reposed surface is clean enough to be the rest pose.
    pub fn acceptable(&self) -> bool {
        let bad = (self.stretched + self.flipped) as f32;
        self.worst_edge <= WORST_EDGE_LIMIT && bad <= BAD_SHARE_LIMIT * self.elements as f32
    }

    fn edge(&mut self, p: [Vec3; 2], q: [Vec3; 2]) -> f32 {
        let (l0, l1) = ((p[1] - p[0]).length(), (q[1] - q[0]).length());
        let f = if l0 > 0.0 && l1 > 0.0 {
            (l1 / l0).max(l0 / l1)
        } else if l0 == l1 {
            1.0
        } else {
            f32::INFINITY
        };
        self.worst_edge = self.worst_edge.max(f);
        f
    }
}

/// The distortion of a mesh's triangles (those `keep` selects) between `before` and
/// `after`; the expected turn of a triangle is the motion of its corners' heaviest joint.
pub fn mesh_distortion(
    before: &[Vec3],
    after: &[Vec3],
    triangles: &[[u32; 3]],
    weights: &[[(u16, f32); 4]],
    motion: &Repose,
    keep: impl Fn(&[u32; 3]) -> bool,
) -> Distortion {
    let mut d = Distortion {
        worst_edge: 1.0,
        ..Default::default()
    };
    for t in triangles.iter().filter(|t| keep(t)) {
        let [a, b, c] = t.map(|i| i as usize);
        let (Some(p), Some(q)) = (corners(before, [a, b, c]), corners(after, [a, b, c])) else {
            continue;
        };
        let n0 = (p[1] - p[0]).cross(p[2] - p[0]);
        if n0.length_squared() <= f32::MIN_POSITIVE {
            continue;
        }
        d.elements += 1;
        let worst = [(0, 1), (1, 2), (2, 0)]
            .map(|(i, k)| d.edge([p[i], p[k]], [q[i], q[k]]))
            .into_iter()
            .fold(1.0f32, f32::max);
        if worst > STRETCH_LIMIT {
            d.stretched += 1;
        }
        let turn = heaviest(weights, &[a, b, c]).map_or(Quat::IDENTITY, |j| motion.rotation[j]);
        let n1 = (q[1] - q[0]).cross(q[2] - q[0]);
        if n1.dot(turn * n0) <= 0.0 {
            d.flipped += 1;
        }
    }
    d
}

/// Neighbours per point whose distance a cloud's distortion follows.
const CLOUD_NEIGHBOURS: usize = 6;

/// The distortion of a cloud: each point's nearest neighbours whose heaviest joint is its
/// own, its parent or its child (points of unrelated bones may be near only because the
/// parts touch, and the T-pose rightly takes them apart). Lengths are floored at the
/// median neighbour distance: a scan has near-duplicate points whose tiny gaps change by
/// large factors under any motion at all.
pub fn cloud_distortion(
    rig: &Rig,
    before: &[Vec3],
    after: &[Vec3],
    weights: &[[(u16, f32); 4]],
) -> Distortion {
    let mut d = Distortion {
        worst_edge: 1.0,
        ..Default::default()
    };
    if before.len() < 2 || before.len() != after.len() {
        return d;
    }
    let top: Vec<Option<usize>> = (0..before.len()).map(|v| heaviest(weights, &[v])).collect();
    let linked = |a: usize, b: usize| {
        let parent = |x: usize| rig.joints.get(x).and_then(|j| j.parent);
        a == b || parent(a) == Some(b) || parent(b) == Some(a)
    };
    let pts: Vec<[f32; 3]> = before.iter().map(|p| p.to_array()).collect();
    let tree: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(&pts);
    let k = NonZeroUsize::MIN.saturating_add(CLOUD_NEIGHBOURS);
    let mut pairs = Vec::new();
    for (i, q) in pts.iter().enumerate() {
        for nb in tree.nearest_n::<SquaredEuclidean>(q, k) {
            let j = nb.item as usize;
            // Each pair once, and only on one bone or two linked ones.
            if j > i && matches!((top[i], top[j]), (Some(a), Some(b)) if linked(a, b)) {
                pairs.push((i, j, nb.distance.sqrt()));
            }
        }
    }
    let mut lengths: Vec<f32> = pairs.iter().map(|p| p.2).collect();
    let floor = match lengths.len() {
        0 => return d,
        n => *lengths.select_nth_unstable_by(n / 2, f32::total_cmp).1,
    };
    for (i, j) in pairs.into_iter().map(|(i, j, _)| (i, j)) {
        d.elements += 1;
        let span = |p: &[Vec3]| (p[j] - p[i]).length().max(floor);
        let (l0, l1) = (span(before), span(after));
        let f = (l1 / l0).max(l0 / l1);
        d.worst_edge = d.worst_edge.max(f);
        if f > STRETCH_LIMIT {
            d.stretched += 1;
        }
    }
    d
}

fn corners<const N: usize>(points: &[Vec3], at: [usize; N]) -> Option<[Vec3; N]> {
    let mut out = [Vec3::ZERO; N];
    for (o, &i) in out.iter_mut().zip(&at) {
        *o = *points.get(i)?;
    }
    Some(out)
}

/// The joint with the most weight over some vertices.
fn heaviest(weights: &[[(u16, f32); 4]], vertices: &[usize]) -> Option<usize> {
    let mut sums: Vec<(usize, f32)> = Vec::new();
    for &v in vertices {
        for &(j, w) in weights.get(v)? {
            if w.is_finite() && w > 0.0 {
                let j = usize::from(j);
                match sums.iter_mut().find(|(k, _)| *k == j) {
                    Some(s) => s.1 += w,
                    None => sums.push((j, w)),
                }
            }
        }
    }
    sums.into_iter()
        .max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)))
        .map(|(j, _)| j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{link_parents, Joint};

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    /// A rig of every bone in an A-pose: arms 45° down and a little forward, elbows bent
    /// forward; up +Z and front -Y, so that nothing depends on +Y being up.
    fn a_pose() -> Rig {
        let (up, front) = (Vec3::Z, -Vec3::Y);
        let left = up.cross(front);
        let at = |x: f32, u: f32, f: f32| left * x + up * u + front * f;
        let place = |b: Bone| -> (Vec3, Vec3) {
            let s = if b.vrm().starts_with("right") {
                -1.0
            } else {
                1.0
            };
            match b {
                Bone::Hips => (at(0.0, 1.0, 0.0), at(0.0, 1.1, 0.0)),
                Bone::Spine => (at(0.0, 1.1, 0.0), at(0.0, 1.3, 0.0)),
                Bone::Chest => (at(0.0, 1.3, 0.0), at(0.0, 1.4, 0.0)),
                Bone::UpperChest => (at(0.0, 1.4, 0.0), at(0.0, 1.45, 0.0)),
                Bone::Neck => (at(0.0, 1.45, 0.0), at(0.0, 1.55, 0.0)),
                Bone::Head => (at(0.0, 1.55, 0.0), at(0.0, 1.75, 0.0)),
                Bone::LeftShoulder | Bone::RightShoulder => {
                    (at(0.0, 1.42, 0.0), at(s * 0.18, 1.4, 0.0))
                }
                Bone::LeftUpperArm | Bone::RightUpperArm => {
                    (at(s * 0.18, 1.4, 0.0), at(s * 0.37, 1.2, 0.03))
                }
                Bone::LeftLowerArm | Bone::RightLowerArm => {
                    (at(s * 0.37, 1.2, 0.03), at(s * 0.5, 1.05, 0.2))
                }
                Bone::LeftHand | Bone::RightHand => {
                    (at(s * 0.5, 1.05, 0.2), at(s * 0.55, 0.97, 0.25))
                }
                Bone::LeftUpperLeg | Bone::RightUpperLeg => {
                    (at(s * 0.1, 0.95, 0.0), at(s * 0.12, 0.5, 0.0))
                }
                Bone::LeftLowerLeg | Bone::RightLowerLeg => {
                    (at(s * 0.12, 0.5, 0.0), at(s * 0.13, 0.08, 0.0))
                }
                Bone::LeftFoot | Bone::RightFoot => {
                    (at(s * 0.13, 0.08, 0.0), at(s * 0.13, 0.02, 0.12))
                }
                Bone::LeftToes | Bone::RightToes => {
                    (at(s * 0.13, 0.02, 0.12), at(s * 0.13, 0.02, 0.2))
                }
            }
        };
        let mut joints: Vec<Joint> = Bone::ALL
            .iter()
            .map(|&bone| {
                let (position, tail) = place(bone);
                Joint {
                    bone,
                    parent: None,
                    position,
                    tail,
                    confidence: 1.0,
                }
            })
            .collect();
        link_parents(&mut joints);
        Rig {
            joints,
            up,
            front,
            height: 1.75,
        }
    }

    #[test]
    fn the_arms_go_straight_out_to_the_sides_and_the_rest_stays() {
        let rig = a_pose();
        let motion = t_pose_motion(&rig);
        let posed = reposed_rig(&rig, &motion);
        let left = rig.up.cross(rig.front);
        for (side, [upper, lower, hand]) in [(left, Bone::ARMS[0]), (-left, Bone::ARMS[1])] {
            let i = rig.index(upper).expect("upper arm");
            let shoulder = posed.joints[i].position;
            assert!(
                close(shoulder, rig.joints[i].position),
                "the shoulder stays"
            );
            let mut along = 0.0;
            for b in [upper, lower, hand] {
                let (before, after) = (rig.get(b).expect("b"), posed.get(b).expect("b"));
                let dir = (after.tail - after.position).normalize();
                assert!(close(dir, side), "{b:?} along {dir}, not {side}");
                // Bones keep their lengths and follow on from each other.
                let len = (before.tail - before.position).length();
                assert!(((after.tail - after.position).length() - len).abs() < 1e-5);
                assert!(close(after.position, shoulder + side * along), "{b:?}");
                along += len;
            }
        }
        for (a, b) in rig.joints.iter().zip(&posed.joints) {
            let arm = Bone::ARMS.iter().flatten().any(|&x| x == a.bone);
            if !arm {
                assert!(
                    close(a.position, b.position) && close(a.tail, b.tail),
                    "{:?}",
                    a.bone
                );
            }
        }
    }

    #[test]
    fn a_point_follows_its_joints_and_a_rigid_triangle_is_not_distorted() {
        let rig = a_pose();
        let motion = t_pose_motion(&rig);
        let hand = rig.index(Bone::LeftHand).expect("hand") as u16;
        let hips = rig.index(Bone::Hips).expect("hips") as u16;
        let on_hand = [(hand, 2.0), (0, 0.0), (0, 0.0), (0, 0.0)];
        let h = rig.get(Bone::LeftHand).expect("hand");
        let p = h.position.lerp(h.tail, 0.5);
        let posed = reposed_rig(&rig, &motion);
        let ph = posed.get(Bone::LeftHand).expect("hand");
        assert!(close(
            motion.skin(p, &on_hand),
            ph.position.lerp(ph.tail, 0.5)
        ));
        // No usable weight: left where it is.
        assert_eq!(
            motion.skin(p, &[(hand, f32::NAN), (99, 1.0), (0, 0.0), (0, -1.0)]),
            p
        );
        // Half on the hips (still), half on the hand: the middle of the two places.
        let half = [(hips, 1.0), (hand, 1.0), (0, 0.0), (0, 0.0)];
        assert!(close(
            motion.skin(p, &half),
            (p + motion.apply(hand as usize, p)) / 2.0
        ));
        // A triangle on the hand moves rigidly: no stretch, not flipped.
        let before = vec![p, p + rig.front * 0.01, p + rig.up * 0.01];
        let weights = vec![on_hand; 3];
        let after: Vec<Vec3> = before.iter().map(|&q| motion.skin(q, &on_hand)).collect();
        let d = mesh_distortion(&before, &after, &[[0, 1, 2]], &weights, &motion, |_| true);
        assert_eq!((d.elements, d.stretched, d.flipped), (1, 0, 0));
        assert!(d.worst_edge < 1.0 + 1e-4, "{d:?}");
        // Turned over by hand: counted.
        let flipped = vec![after[0], after[2], after[1]];
        let d = mesh_distortion(&before, &flipped, &[[0, 1, 2]], &weights, &motion, |_| true);
        assert_eq!(d.flipped, 1);
    }

    #[test]
    fn a_cloud_is_judged_on_neighbours_of_linked_bones() {
        let rig = a_pose();
        let motion = t_pose_motion(&rig);
        let upper = rig.index(Bone::LeftUpperArm).expect("upper arm");
        let lower = rig.index(Bone::LeftLowerArm).expect("lower arm");
        let hips = rig.index(Bone::Hips).expect("hips") as u16;
        // Points along the upper and lower arm, each on its own bone: moved rigidly, but
        // for the pairs across the elbow, which straightens.
        let mut points = Vec::new();
        let mut weights = Vec::new();
        for (j, n) in [(upper, 40), (lower, 40)] {
            let b = &rig.joints[j];
            for k in 0..n {
                points.push(b.position.lerp(b.tail, k as f32 / n as f32));
                weights.push([(j as u16, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)]);
            }
        }
        let moved = |w: &[[(u16, f32); 4]]| -> Vec<Vec3> {
            points
                .iter()
                .zip(w)
                .map(|(&p, w)| motion.skin(p, w))
                .collect()
        };
        let d = cloud_distortion(&rig, &points, &moved(&weights), &weights);
        assert!(d.elements > 0 && d.stretched == 0, "{d:?}");
        assert!(d.worst_edge < 1.1 && d.acceptable(), "{d:?}");
        // Held back by the hips, a point tears away from its neighbours.
        weights[20] = [(upper as u16, 0.6), (hips, 0.4), (0, 0.0), (0, 0.0)];
        let d = cloud_distortion(&rig, &points, &moved(&weights), &weights);
        assert!(d.stretched > 0 && !d.acceptable(), "{d:?}");
    }

    #[test]
    fn the_t_pose_is_kept_within_both_limits() {
        let d = |worst_edge: f32, stretched: usize| Distortion {
            elements: 10_000,
            worst_edge,
            stretched,
            flipped: 0,
        };
        assert!(d(4.9, 15).acceptable());
        assert!(!d(5.1, 0).acceptable());
        assert!(!d(3.5, 16).acceptable());
        assert!(!d(f32::NAN, 0).acceptable());
    }
}
