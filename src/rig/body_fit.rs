//! Joints fitted to the body after the rig is built: ankles set above the heels the
//! scan shows, elbows and knees outside the body brought back in.

use super::joints::{Bone, Rig};
use crate::graph::CurveSkeleton;
use glam::{Quat, Vec3};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::humanoid::build_rig;
    use crate::rig::stick::stick_skeleton;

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
}
