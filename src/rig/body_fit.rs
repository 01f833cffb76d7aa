//! Joints fitted to the body after the rig is built: ankles set above the heels the
//! scan shows, knees at their depth between the kneecap and the back of the knee,
//! elbows and knees outside the body brought back in.

use super::joints::{Bone, Rig};
use crate::skeleton::graph::CurveSkeleton;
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
        let (mut heel, mut n) = (f32::NEG_INFINITY, 0usize);
        for t in along_line(points, a, dir, 0.12 * h, 0.02 * h).filter(|&t| t > 0.0) {
            heel = heel.max(t);
            n += 1;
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

/// The knee joint front to back: between the femoral condyles, at 47 % of the knee's
/// depth from the front (the kneecap) to the back — the median over the rest bodies
/// here, MakeHuman's and five artists' alike (40–54 % on each) — while the skeleton's
/// line through the knee runs behind that, pulled back by the calf and the hamstrings
/// (53–60 % on the same bodies). The depth is measured on `points` (the scan's own)
/// along the body's front, square to the leg: the first surface met each way along a
/// line through the knee (the points within 1 % of the height of it, the nearest 2 %
/// layer each way). Left where it is when either side has fewer than three points, the
/// depth is outside 3–16 % of the height, the leg points along the front, or the move
/// would exceed 2.5 % of the height.
pub fn knees_mid_depth(rig: &mut Rig, points: &[Vec3]) {
    const FROM_FRONT: f32 = 0.47;
    let h = rig.height.max(f32::MIN_POSITIVE);
    for [hip, knee, foot] in Bone::LEGS {
        let (Some(ih), Some(ik), Some(ia)) = (rig.index(hip), rig.index(knee), rig.index(foot))
        else {
            continue;
        };
        let k = rig.joints[ik].position;
        let axis = ((k - rig.joints[ih].position).normalize_or_zero()
            + (rig.joints[ia].position - k).normalize_or_zero())
        .normalize_or_zero();
        let across = rig.front - axis * rig.front.dot(axis);
        if axis == Vec3::ZERO || across.length() < 0.5 {
            continue;
        }
        let dir = across.normalize();
        let (mut ahead, mut behind) = (Vec::new(), Vec::new());
        for t in along_line(points, k, dir, 0.12 * h, 0.01 * h) {
            if t > 0.0 {
                ahead.push(t);
            } else if t < 0.0 {
                behind.push(-t);
            }
        }
        let (Some(front), Some(back)) = (first_surface(ahead, h), first_surface(behind, h)) else {
            continue;
        };
        let depth = front + back;
        let shift = front - FROM_FRONT * depth;
        if !(0.03 * h..=0.16 * h).contains(&depth) || shift.abs() > 0.025 * h {
            continue;
        }
        let moved = k + dir * shift;
        rig.joints[ik].position = moved;
        rig.joints[ih].tail = moved;
    }
}

/// The distances along a line through `from` (unit `dir`, both ways, signed) of the
/// points within `radius` of it and less than `reach` from `from` along it.
fn along_line(
    points: &[Vec3],
    from: Vec3,
    dir: Vec3,
    reach: f32,
    radius: f32,
) -> impl Iterator<Item = f32> + '_ {
    let r2 = radius * radius;
    points.iter().filter_map(move |p| {
        let d = *p - from;
        let t = d.dot(dir);
        (t.abs() < reach && (d - dir * t).length_squared() < r2).then_some(t)
    })
}

/// Where the surface first lies among distances along a ray (`along`, all positive):
/// the median of those no more than 2 % of `h` beyond the nearest (none with fewer
/// than three).
fn first_surface(mut along: Vec<f32>, h: f32) -> Option<f32> {
    along.sort_by(f32::total_cmp);
    let first = *along.first()?;
    let layer: Vec<f32> = along
        .into_iter()
        .take_while(|&t| t <= first + 0.02 * h)
        .collect();
    (layer.len() >= 3).then(|| layer[layer.len() / 2])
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
    for [root, mid, end] in Bone::ARMS.into_iter().chain(Bone::LEGS) {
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
    use crate::rig::stick::{stick_skeleton, FREE_ARM};

    #[test]
    fn the_ankle_sits_above_the_heel_on_the_shin_line() {
        let sk = stick_skeleton(&FREE_ARM);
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
    fn the_knee_moves_to_its_depth_between_kneecap_and_back() {
        let sk = stick_skeleton(&FREE_ARM);
        let mut rig = build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
        let i = rig.index(Bone::LeftLowerLeg).unwrap_or(0);
        let knee = rig.joints[i].position;
        // Surface patches 6 cm in front of the knee and 3 cm behind it (the legs here
        // run straight down, so the front is +z), and a hand on the knee 4 cm further on.
        let patch = |z: f32| {
            (0..25)
                .map(move |k| knee + Vec3::new(0.003 * (k % 5) as f32, 0.003 * (k / 5) as f32, z))
        };
        let points: Vec<Vec3> = patch(0.06).chain(patch(-0.03)).chain(patch(0.10)).collect();
        knees_mid_depth(&mut rig, &points);
        let moved = rig.joints[i].position;
        let expect = knee.z + 0.06 - 0.47 * 0.09;
        assert!((moved.z - expect).abs() < 1e-3, "{moved} vs z {expect}");
        // Square to the leg, which runs nearly straight down.
        assert!((moved.x - knee.x).abs() < 2e-3 && (moved.y - knee.y).abs() < 2e-3);
        let thigh = rig.index(Bone::LeftUpperLeg).unwrap_or(0);
        assert_eq!(rig.joints[thigh].tail, moved);
        // With no back of the knee in the points the knee stays.
        let mut rig2 = build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
        knees_mid_depth(&mut rig2, &patch(0.06).collect::<Vec<_>>());
        assert_eq!(rig2.joints[i].position, knee);
    }
}
