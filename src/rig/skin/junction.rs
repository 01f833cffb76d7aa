//! Where two limbs that hang from the same part of the trunk meet on the surface with
//! nothing of the trunk between them: the two thighs at a closed scan's crotch (the
//! scanner never saw the gap between the legs, and the thighs' territories reach down
//! to it), or the two upper arms across the top of the chest when the arms reach forward.
//! A triangle there has its corners on two limbs and stretches as soon as they part.
//! Each vertex of an edge from one such limb to the other gives its limbs' root weight
//! to the trunk bone they hang from — the artists weight a crotch to the pelvis and the
//! middle of the chest to the chest — so the trunk runs between them.
//! In: the weights, the triangles, the [`Bones`]; out: the weights, changed on the seams.

use super::bones::Bones;
use super::Weights;
use crate::rig::Bone;

/// The limbs' root bones on each side and the trunk bones they hang from (the first
/// of these the rig has takes the seam).
const JUNCTIONS: [(&[Bone], &[Bone], &[Bone]); 2] = [
    (&[Bone::LeftUpperLeg], &[Bone::RightUpperLeg], &[Bone::Hips]),
    (
        &[Bone::LeftShoulder, Bone::LeftUpperArm],
        &[Bone::RightShoulder, Bone::RightUpperArm],
        &[Bone::UpperChest, Bone::Chest],
    ),
];

/// The weights of every seam vertex of every junction moved to its trunk bone.
pub(super) fn seams_to_trunk(weights: &mut Weights, triangles: &[[u32; 3]], bones: &Bones) {
    for (left, right, trunk) in JUNCTIONS {
        let Some(to) = trunk
            .iter()
            .find_map(|t| bones.bone.iter().position(|b| b == t))
        else {
            continue;
        };
        // −1 on the left root bones, +1 on the right, 0 elsewhere: by each vertex's
        // strongest bone.
        let side = |v: u32| -> i8 {
            let Some(w) = weights.get(v as usize) else {
                return 0;
            };
            let top = w.iter().fold(w[0], |a, &b| if b.1 > a.1 { b } else { a });
            match bones.bone.get(top.0 as usize) {
                Some(b) if left.contains(b) => -1,
                Some(b) if right.contains(b) => 1,
                _ => 0,
            }
        };
        let mut seam = vec![false; weights.len()];
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if side(a) * side(b) < 0 {
                    seam[a as usize] = true;
                    seam[b as usize] = true;
                }
            }
        }
        let moves = |j: u16| {
            let b = bones.bone.get(j as usize);
            j as usize == to || b.is_some_and(|b| left.contains(b) || right.contains(b))
        };
        for (w, _) in weights.iter_mut().zip(&seam).filter(|(_, &s)| s) {
            *w = moved(*w, to as u16, moves);
        }
    }
}

/// `w` with the weights of the bones `moves` picks summed on `to`, first, the others
/// after it by weight.
fn moved(w: [(u16, f32); 4], to: u16, moves: impl Fn(u16) -> bool) -> [(u16, f32); 4] {
    let mut out = [(0u16, 0.0f32); 4];
    let mut rest: Vec<(u16, f32)> = Vec::with_capacity(4);
    for (j, v) in w {
        if v <= 0.0 {
            continue;
        }
        if moves(j) {
            out[0].1 += v;
        } else {
            rest.push((j, v));
        }
    }
    out[0].0 = to;
    rest.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (slot, r) in out[1..].iter_mut().zip(rest) {
        *slot = r;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{Joint, Rig};
    use glam::Vec3;

    #[test]
    fn an_edge_from_thigh_to_thigh_goes_to_the_hips_and_no_other() {
        let joint = |bone, parent, x: f32, y0: f32, y1: f32| Joint {
            bone,
            parent,
            position: Vec3::new(x, y0, 0.0),
            tail: Vec3::new(x, y1, 0.0),
            confidence: 1.0,
        };
        let rig = Rig {
            joints: vec![
                joint(Bone::Hips, None, 0.0, 1.0, 1.2),
                joint(Bone::LeftUpperLeg, Some(0), 0.1, 1.0, 0.5),
                joint(Bone::RightUpperLeg, Some(0), -0.1, 1.0, 0.5),
            ],
            up: Vec3::Y,
            front: Vec3::Z,
            height: 1.8,
        };
        let bones = Bones::new(&rig, 1.8);
        let none = (0u16, 0.0f32);
        let mut w: Weights = vec![
            [(1, 0.7), (0, 0.3), none, none],
            [(2, 0.9), (0, 0.1), none, none],
            [(0, 1.0), none, none, none],
            [(1, 1.0), none, none, none],
        ];
        seams_to_trunk(&mut w, &[[0, 1, 2], [0, 2, 3]], &bones);
        assert_eq!(w[0][0], (0, 1.0));
        assert_eq!(w[1][0], (0, 1.0));
        assert_eq!(w[2][0], (0, 1.0));
        assert_eq!(w[3][0], (1, 1.0));
    }

    #[test]
    fn the_moved_weight_goes_first_to_the_trunk_bone_and_sums_to_one() {
        // Joints 0 hips, 1 left thigh, 2 right thigh, 3 left shin.
        let w = [(1, 0.6), (0, 0.1), (3, 0.2), (2, 0.1)];
        let m = moved(w, 0, |j| j <= 2);
        assert_eq!(m[0].0, 0);
        assert!((m[0].1 - 0.8).abs() < 1e-6);
        assert_eq!(m[1], (3, 0.2));
        assert_eq!(m[2], (0, 0.0));
        let total: f32 = m.iter().map(|e| e.1).sum();
        assert!((total - 1.0).abs() < 1e-6);
    }
}
