//! Standing height — the scale every proportion of the rig is read with.
//!
//! A person standing upright gives it exactly: the top of the head over the floor. A
//! bowing, kneeling, seated or crouching one does not, and then it is estimated from
//! the skeleton's chain lengths, which bend with the body but keep (most of) their
//! length (the mean of the two largest of the three, since they fall short on a bent
//! body). The median of the three estimates served both until hard poses showed its
//! flaw: in a standing pose with a raised knee or hands on the hips, both chain
//! estimates come out short (a bent leg's chain cuts its corners, a foot's chain may
//! stop at the ankle) and outvote the exact head top (hard-pose meshes: 3–15 % short).
//! So the head top is taken whenever the body stands upright; its crown is looked for
//! over the head itself, not among a raised hand's points (one-arm-up dev scans: the
//! old top was 11–13 % high).

use super::polyline::{chain_polyline, Polyline};
use crate::geometry::segment_distance;
use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// Leg chain length (pelvis junction to the chain's end, along the skeleton) over standing
/// height, and head (to its top) + torso + leg chain length over standing height: both
/// hold in any pose, unlike the extent along up (a crouch is shorter, a raised arm
/// taller). The body's share measures 1.136 (median; 1.11–1.19 from the 10th to the
/// 90th percentile) on the 24 dev meshes and clouds.
const LEG_CHAIN: f32 = 0.645;
const BODY_CHAIN: f32 = 1.14;

/// The straight standing leg: its chain from mid-thigh down to just above the foot
/// strays from the straight line between them by at most this share of its length (a
/// knee bent by 27° in the middle: tan 13.5° / 2), and that line is within `LEG_TILT`
/// of straight down. The greatest distance, not the chain's length over the line's,
/// so that a chain wavering across touching thighs still counts as straight.
const LEG_STRAIGHT: f32 = 0.12;
/// cos 20°: a leg in a walking stride leans some 15°.
const LEG_TILT: f32 = 0.94;
/// The crown's reach across `up`, as a share of the head's median radius: a head
/// tilted some 15° still has its top within it, and an arm beside the head, a radius
/// or more off its axis, stays out.
const CROWN: f32 = 0.6;
/// The widest gap, as a share of the head's median radius, in the points going up to
/// the crown: a hand held over the head leaves a wider one (scans sample the skin
/// every few millimetres, a 5,000-point cloud of a body every 2–3 cm).
const GAP: f32 = 0.35;
/// cos 25°: the torso from the pelvis to the neck within 25° of up (a bow or a
/// slouch over a desk leans it further).
const TORSO_TILT: f32 = 0.906;
/// The leg's part from mid-thigh to above the foot, as shares of the chain from the
/// pelvis junction to the toe tip: the junction lies inside the pelvis, beside and
/// above the hip joint; the foot (11.5 % of the height) is about 15 % of the chain.
const THIGH_TO_SHIN: [f32; 2] = [0.25, 0.8];

/// Standing height: the top of the head over the floor (`head_top_height`) when the
/// body stands upright on a straight leg ([`stands_upright`]); otherwise the mean of
/// the two largest of that and the leg and body chain lengths by proportion.
pub fn stature(sk: &CurveSkeleton, head_top_height: f32, up: Vec3) -> f32 {
    if stands_upright(sk, up) {
        return head_top_height;
    }
    let len = |c: &Chain| chain_polyline(sk, c).length();
    let leg = 0.5 * (len(&sk.legs[0]) + len(&sk.legs[1]));
    // The head to its top: its chain stops inside the skull.
    let head = Polyline::new(sk.course_to_tip(&sk.head, sk.tips[0])).length();
    let body = head + len(&sk.torso) + leg;
    // Bent, the estimates fall short of the standing height: the head top is lower
    // than standing, a chain cuts the corners of the body's bends. So the two largest
    // are nearest; their mean, not the largest alone, since a chain that wavers reads
    // a few per cent long (over 74 bowing, kneeling, seated and crouching inputs of the
    // hard, held-out and dev sets: off by 3.7 % median, 14.4 % at the 90th percentile,
    // at most 5.7 % over; the median of the three was off by 5.4 and 16.7 %, the
    // largest by 2.5 and 12.2 % but up to 10.1 % over, and a heavy walking cloud's
    // 8.8 % over crowded its leg check's limit).
    let mut e = [head_top_height, leg / LEG_CHAIN, body / BODY_CHAIN];
    e.sort_by(f32::total_cmp);
    0.5 * (e[1] + e[2])
}

/// Whether the body stands upright: the torso within 25° of up and at least one leg
/// straight and within 20° of straight down above the foot. Then the head top over
/// the floor is the standing height (a raised knee, a foot on the other knee, hands
/// on the hips or the head leave it so).
pub fn stands_upright(sk: &CurveSkeleton, up: Vec3) -> bool {
    let torso = chain_polyline(sk, &sk.torso);
    let rise = torso.at(torso.length()) - torso.at(0.0);
    if rise.dot(up) < TORSO_TILT * rise.length() {
        return false;
    }
    (0..2).any(|i| {
        let (bend, chord) = leg_bend(sk, i);
        bend <= LEG_STRAIGHT && -chord.dot(up) >= LEG_TILT
    })
}

/// How bent leg `i` is: the greatest distance of its chain from mid-thigh to above
/// the foot from the straight line between them, over that line's length (0 for a
/// straight leg, about 0.2 for a crouch's knee; infinite for a chain with no length),
/// and that line's unit direction, downwards.
fn leg_bend(sk: &CurveSkeleton, i: usize) -> (f32, Vec3) {
    let leg = leg_to_tip(sk, i);
    let [a, b] = THIGH_TO_SHIN.map(|f| f * leg.length());
    let (pa, pb) = (leg.at(a), leg.at(b));
    let d = (pb - pa).length();
    if d <= 0.0 {
        return (f32::INFINITY, Vec3::ZERO);
    }
    let sagitta = leg
        .points_between(a, b)
        .map(|p| segment_distance(p, pa, pb))
        .fold(0.0f32, f32::max);
    (sagitta / d, (pb - pa) / d)
}

/// Leg `i` from the pelvis junction to its toe tip.
fn leg_to_tip(sk: &CurveSkeleton, i: usize) -> Polyline {
    Polyline::new(sk.course_to_tip(&sk.legs[i], sk.tips[3 + i]))
}

/// The top of the head over the floor along `up`: the crown, found going up from the
/// lowest point above the head chain's end through the points straight above the base
/// of the head (within
/// `CROWN` of the head's median radius of the vertical line through the head chain's
/// first node) that lie nearer the head's line than either arm's, for as long as no
/// gap wider than `GAP` of that radius opens. A hand raised over the head lies past
/// such a gap, one beside it or resting on it nearer its own arm. The floor is the
/// lowest point.
pub fn head_top_height(points: &[Vec3], sk: &CurveSkeleton, up: Vec3) -> f32 {
    let node = |i: usize| sk.nodes[i].position;
    let (Some(&base), Some(&end)) = (sk.head.nodes.first(), sk.head.nodes.last()) else {
        return 0.0;
    };
    let (base, end) = (node(base), node(end));
    let mut radii: Vec<f32> = sk.head.nodes.iter().map(|&i| sk.nodes[i].radius).collect();
    radii.sort_by(f32::total_cmp);
    let radius = radii.get(radii.len() / 2).copied().unwrap_or(0.0);
    let floor = points
        .iter()
        .map(|p| p.dot(up))
        .fold(f32::INFINITY, f32::min);
    // The head's own nodes only: its surface tip is a hand's top when one rests on it.
    let head = sk.chain_points(&sk.head);
    let arms = [1, 2].map(|k| sk.course_to_tip(&sk.arms[k - 1], sk.tips[k]));
    let mut above: Vec<f32> = points
        .iter()
        .filter(|p| {
            let d = **p - base;
            let along = d.dot(up);
            if p.dot(up) <= end.dot(up) || (d - up * along).length() >= CROWN * radius {
                return false;
            }
            let to_head = distance_to_line(**p, &head);
            arms.iter().all(|a| distance_to_line(**p, a) > to_head)
        })
        .map(|p| p.dot(up))
        .collect();
    above.sort_by(f32::total_cmp);
    // From the lowest skin over the head's end (the node may lie deep in the skull)
    // up to the first gap.
    let mut top = above.first().copied().unwrap_or(end.dot(up));
    for h in above {
        if h - top > GAP * radius {
            break;
        }
        top = h;
    }
    top - floor
}

/// Distance from `p` to the polyline through `pts` (infinite for no points).
fn distance_to_line(p: Vec3, pts: &[Vec3]) -> f32 {
    match pts {
        [] => f32::INFINITY,
        [q] => (p - *q).length(),
        _ => pts
            .windows(2)
            .map(|w| segment_distance(p, w[0], w[1]))
            .fold(f32::INFINITY, f32::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::stick::{stick_skeleton, FREE_ARM};
    use crate::skeleton::graph::Part;

    #[test]
    fn a_standing_figure_stands_upright_and_a_crouching_or_lying_one_does_not() {
        let sk = stick_skeleton(&FREE_ARM);
        assert!(stands_upright(&sk, Vec3::Y));
        assert!(!stands_upright(&sk, Vec3::Z), "lying on its back");
        // Both knees bent forward by 0.25 at mid-leg: a crouch.
        let mut crouch = sk.clone();
        for n in crouch.nodes.iter_mut().filter(|n| n.part == Part::Leg) {
            let y = n.position.y;
            if (0.08..0.88).contains(&y) {
                n.position.z += 0.25 * (1.0 - (y - 0.48).abs() / 0.4).max(0.0);
            }
        }
        assert!(!stands_upright(&crouch, Vec3::Y));
        // Crouched, the head top (here 1.2) says less than the chains: the stature is
        // the mean of the two largest estimates, above the head top.
        let len = |c: &Chain| chain_polyline(&crouch, c).length();
        let leg = 0.5 * (len(&crouch.legs[0]) + len(&crouch.legs[1])) / LEG_CHAIN;
        let h = stature(&crouch, 1.2, Vec3::Y);
        assert!(h > 1.2 && leg > 1.2, "stature {h}, leg estimate {leg}");
        // A head top far above both chains counts half.
        let high = stature(&crouch, 9.0, Vec3::Y);
        assert!(high > 4.5 && high < 9.0, "stature {high}");
    }

    #[test]
    fn the_head_top_is_the_crown_not_a_hand_held_over_it() {
        let sk = stick_skeleton(&FREE_ARM);
        // The floor, the crown's skin up to 1.80, and a hand held 15 cm over the head.
        let mut pts = vec![Vec3::new(0.1, 0.0, 0.0)];
        pts.extend((0..=8).map(|k| Vec3::new(0.005, 1.72 + 0.01 * k as f32, 0.02)));
        pts.extend((0..5).map(|k| Vec3::new(0.01, 1.95 + 0.01 * k as f32, 0.02)));
        let top = head_top_height(&pts, &sk, Vec3::Y);
        assert!((top - 1.80).abs() < 1e-4, "top {top}");
        // The stature of the standing figure is that top.
        assert!((stature(&sk, top, Vec3::Y) - 1.80).abs() < 1e-4);
    }
}
