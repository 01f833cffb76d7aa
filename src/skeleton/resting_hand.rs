//! An arm reached from its resting hand — beyond §4.3, whose connection rule joins each
//! limb where the slices first reach it.
//!
//! A hand resting on a thigh or a hip joins the arm to the body at the hand. When the
//! upper arm is parted from the torso's side as well (the grooves, a finer grid), the
//! geodesic layers reach the arm only through the hand: its chain leaves the lower torso,
//! crosses to the hand, and climbs the forearm and the upper arm to end at the shoulder.
//! Read the other way round, that chain is the arm: from the shoulder, where it ends next
//! to the upper torso, down to its lowest point, the wrist. [`arms_from_the_shoulder`]
//! turns such chains round, the fingertips a hand's length on along the forearm (a hand
//! flat on a thigh continues it). The self-check then judges the rig as any other; the
//! pipeline takes it only when no reading passes as it is, since a hand on a hip turns
//! round the hip instead, and a reading that parts it places that hand better.

use crate::rig::humanoid::proportion::HAND;
use crate::rig::polyline::Polyline;
use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// An arm chain turned round: its new nodes (a torso node first) and its fingertips.
#[derive(Clone, Debug, PartialEq)]
pub struct TurnedArm {
    /// 0 or 1, as in [`CurveSkeleton::arms`].
    pub arm: usize,
    pub nodes: Vec<usize>,
    /// The surface tip: a hand's length past the last node, along the forearm.
    pub tip: Vec3,
}

/// Where along the torso (0 pelvis, 1 neck) an arm chain must leave it to count as
/// joined low (the self-check's `arms_hang_from_a_low_start` uses the same half).
const LOW_START: f32 = 0.6;
/// The chain's end must lie this far above its start, in height (that check's limit).
const RISE: f32 = 0.05;
/// The end must lie beside the upper torso: at least this far up it ...
const SHOULDER_AT: f32 = 0.4;
/// ... and within this distance of it, in height (half a shoulder width is about 0.13).
const SHOULDER_NEAR: f32 = 0.2;
/// The wrist must lie this far below the shoulder end, in height (an arm hanging from
/// the shoulder: about 0.28; a hand brought up to its own shoulder has its lowest node,
/// the elbow, about 0.15 below).
const DROP: f32 = 0.1;
/// The arm read from the shoulder to the wrist must be at least this long, in height
/// (shoulder to wrist is about 0.28).
const ARM_MIN: f32 = 0.2;
/// The forearm's direction is read over this much of the chain above the wrist, in
/// height.
const FOREARM_SPAN: f32 = 0.08;

/// The arms of `sk` that are reached from their hands, turned round: for each arm chain
/// that leaves the lower torso and ends above its start beside the upper torso, the
/// chain from its end (the shoulder) down to its lowest node (the hand), joined to the
/// torso node nearest the shoulder. `up` is the body's up, `height` its standing height
/// (both in the skeleton's frame).
pub fn arms_from_the_shoulder(sk: &CurveSkeleton, up: Vec3, height: f32) -> Vec<TurnedArm> {
    let h = height.max(f32::MIN_POSITIVE);
    let torso: Vec<(usize, Vec3)> = sk
        .torso
        .nodes
        .iter()
        .map(|&i| (i, sk.nodes[i].position))
        .collect();
    if torso.len() < 2 {
        return Vec::new();
    }
    let line = Polyline::new(torso.iter().map(|t| t.1).collect());
    let total = line.length().max(f32::MIN_POSITIVE);
    let arcs: Vec<f32> = line.arcs().iter().map(|s| s / total).collect();
    // The torso node nearest p, and how far along the torso it lies.
    let nearest = |p: Vec3| {
        torso
            .iter()
            .zip(&arcs)
            .min_by(|a, b| {
                (a.0 .1 - p)
                    .length_squared()
                    .total_cmp(&(b.0 .1 - p).length_squared())
            })
            .map(|(&(i, q), &s)| (i, (q - p).length(), s))
    };
    let mut turned = Vec::new();
    for (arm, chain) in sk.arms.iter().enumerate() {
        let (Some(&first), Some(&last)) = (chain.nodes.first(), chain.nodes.last()) else {
            continue;
        };
        let (start, end) = (sk.nodes[first].position, sk.nodes[last].position);
        let Some((_, _, start_at)) = nearest(start) else {
            continue;
        };
        let Some((attach, end_off, end_at)) = nearest(end) else {
            continue;
        };
        let Some(hand) = lowest(sk, chain, up) else {
            continue;
        };
        let drop = (end - sk.nodes[chain.nodes[hand]].position).dot(up);
        if start_at >= LOW_START
            || (end - start).dot(up) < RISE * h
            || end_at < SHOULDER_AT
            || end_off > SHOULDER_NEAR * h
            || drop < DROP * h
        {
            continue;
        }
        let nodes: Vec<usize> = std::iter::once(attach)
            .chain(chain.nodes[hand..].iter().rev().copied())
            .collect();
        let length: f32 = nodes
            .windows(2)
            .map(|w| (sk.nodes[w[1]].position - sk.nodes[w[0]].position).length())
            .sum();
        if length < ARM_MIN * h {
            continue;
        }
        // The layers enter the arm where the hand leaves the part it rests on: at the
        // wrist, the hand itself fused into that part beyond it.
        let wrist = sk.nodes[chain.nodes[hand]].position;
        let above = nodes
            .iter()
            .rev()
            .map(|&i| sk.nodes[i].position)
            .find(|p| (*p - wrist).length() >= FOREARM_SPAN * h);
        let Some(above) = above else {
            continue;
        };
        let tip = wrist + (wrist - above).normalize_or_zero() * HAND * h;
        turned.push(TurnedArm { arm, nodes, tip });
    }
    turned
}

/// `sk` with the arms of `turned` replaced (their points beyond dropped: they lay past
/// the shoulder) and its edges rebuilt.
pub fn with_turned_arms(sk: &CurveSkeleton, turned: &[TurnedArm]) -> CurveSkeleton {
    let mut out = sk.clone();
    for t in turned {
        out.arms[t.arm] = Chain {
            part: sk.arms[t.arm].part,
            nodes: t.nodes.clone(),
            beyond: Vec::new(),
        };
        out.tips[1 + t.arm] = t.tip;
    }
    out.rebuild_edges();
    out
}

/// The index in `chain.nodes` of its lowest node along `up`.
fn lowest(sk: &CurveSkeleton, chain: &Chain, up: Vec3) -> Option<usize> {
    chain
        .nodes
        .iter()
        .enumerate()
        .min_by(|a, b| {
            sk.nodes[*a.1]
                .position
                .dot(up)
                .total_cmp(&sk.nodes[*b.1].position.dot(up))
        })
        .map(|(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::stick::{stick_skeleton, FREE_ARM};

    const UP: Vec3 = Vec3::Y;
    const HEIGHT: f32 = 1.8;

    /// A left arm the slices reached from its hand, resting on the front of the thigh:
    /// the chain leaves the lower torso, crosses to the wrist and climbs the forearm
    /// and the upper arm to end beside the upper chest.
    fn from_the_hand() -> [Vec3; 5] {
        [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.1, 0.95, 0.05),
            Vec3::new(0.2, 0.9, 0.1),
            Vec3::new(0.24, 1.15, 0.05),
            Vec3::new(0.19, 1.4, 0.0),
        ]
    }

    #[test]
    fn an_arm_reached_from_its_hand_starts_at_the_shoulder() {
        let sk = stick_skeleton(&from_the_hand());
        let turned = arms_from_the_shoulder(&sk, UP, HEIGHT);
        assert_eq!(turned.len(), 1, "only the left arm: {turned:?}");
        let t = &turned[0];
        assert_eq!(t.arm, 0);
        let at = |i: usize| sk.nodes[i].position;
        // Joined to the torso beside its old end, then down to the wrist.
        assert!(sk.torso.nodes.contains(&t.nodes[0]));
        assert!((at(t.nodes[0]).y - 1.4).abs() < 0.03, "{}", at(t.nodes[0]));
        assert_eq!(t.nodes[1], *sk.arms[0].nodes.last().unwrap());
        let wrist = at(*t.nodes.last().unwrap());
        assert!(
            (wrist - Vec3::new(0.2, 0.9, 0.1)).length() < 1e-4,
            "{wrist}"
        );
        // The fingertips a hand's length on along the forearm, below the wrist.
        assert!(((t.tip - wrist).length() - HAND * HEIGHT).abs() < 1e-4);
        assert!(t.tip.y < wrist.y - 0.15, "{}", t.tip);
        let out = with_turned_arms(&sk, &turned);
        assert!(out.is_tree());
        assert_eq!(out.tips[1], t.tip);
        assert!(out.arms[0].beyond.is_empty());
        // The junk across the thigh is no longer on the arm.
        assert!(out.arms[0].nodes.iter().all(|&i| at(i).y >= 0.9 - 1e-4));
    }

    #[test]
    fn arms_joined_at_the_shoulder_stay_as_they_are() {
        // Hanging free; and a hand brought up to its own shoulder, the elbow below.
        let to_the_shoulder = [
            Vec3::new(0.0, 1.5, 0.0),
            Vec3::new(0.18, 1.42, 0.0),
            Vec3::new(0.22, 1.15, 0.03),
            Vec3::new(0.16, 1.4, 0.08),
        ];
        for arm in [&FREE_ARM[..], &to_the_shoulder[..]] {
            let sk = stick_skeleton(arm);
            assert!(arms_from_the_shoulder(&sk, UP, HEIGHT).is_empty());
        }
    }

    #[test]
    fn an_arm_hanging_against_the_side_from_a_low_start_stays() {
        // Joined low along the side and running down to the hand: its end is its
        // lowest node, so there is no arm above a wrist to turn round.
        let against_the_side = [
            Vec3::new(0.0, 1.2, 0.0),
            Vec3::new(0.2, 1.15, 0.0),
            Vec3::new(0.24, 0.9, 0.02),
        ];
        let sk = stick_skeleton(&against_the_side);
        assert!(arms_from_the_shoulder(&sk, UP, HEIGHT).is_empty());
    }
}
