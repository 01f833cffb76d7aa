//! The checks on the limbs: their lengths and widths by the skeleton's own chains, arms
//! that hang from a low start, and how the elbows and knees bend.

use super::{at_least, at_most, height_and_pos, root_radius, Check};
use crate::rig::{Bone, Polyline, Rig};
use crate::skeleton::graph::CurveSkeleton;
use glam::Vec3;

/// Limbs by the skeleton's own lengths and widths, not the joints placed from them;
/// `height` is the standing height the rig was built with.
pub(super) fn limb_checks(sk: &CurveSkeleton, height: f32) -> Vec<Check> {
    let leg_len = |i: usize| sk.chain_length(&sk.legs[i], sk.tips[3 + i]);
    let [a0, a1] = sk.arm_lengths();
    let (l0, l1) = (leg_len(0), leg_len(1));
    let longer_leg = l0.max(l1).max(f32::MIN_POSITIVE);
    let legs_alike = l0.min(l1) / longer_leg;
    let shorter_leg = l0.min(l1) / height.max(f32::MIN_POSITIVE);
    let arms_to_legs = a0.max(a1) / longer_leg;
    let shorter_arm = a0.min(a1) / longer_leg;
    // The torso, crotch to neck, is shorter than a leg (0.41–0.90 of the longer leg on
    // every right rig here); a quadruped's body is longer than its legs.
    let neck_end = sk
        .chain_points(&sk.head)
        .first()
        .copied()
        .unwrap_or(sk.tips[0]);
    let torso_to_legs = sk.chain_length(&sk.torso, neck_end) / longer_leg;
    let thick = (root_radius(sk, &sk.legs[0]) + root_radius(sk, &sk.legs[1]))
        / (root_radius(sk, &sk.arms[0]) + root_radius(sk, &sk.arms[1])).max(f32::MIN_POSITIVE);
    vec![
        // Legs are alike within a few per cent; their chains, read through bent knees
        // and over feet, 0.74–1.00 on the 348 right rigs of every set here. A chain
        // that lost its thigh to the torso or its shin to the other leg measures
        // 0.26–0.63.
        at_least(
            "legs_alike",
            legs_alike,
            0.65,
            0.9,
            format!("the shorter leg {:.0} % of the longer", 100.0 * legs_alike),
        ),
        // A leg runs from the pelvis to the toe tip: 0.49–0.74 of the standing height
        // on the 348 right rigs here, the low end a walking 15,000-point scan whose
        // height comes from the chains, or a knee raised or a foot set on the other
        // knee (the chain cuts the bend). A chain that crosses a folded
        // knee where the calf presses on the thigh has lost the knee's loop: below
        // 0.46, its knee 17–26 % of the height off (a foot on the other knee, a short
        // heavy body).
        at_least(
            "legs_long_enough",
            shorter_leg,
            0.48,
            0.58,
            format!(
                "the shorter leg {:.0} % of the standing height",
                100.0 * shorter_leg
            ),
        ),
        at_most(
            "arms_shorter_than_legs",
            arms_to_legs,
            1.4,
            0.95,
            format!(
                "the longer arm {:.0} % of the longer leg",
                100.0 * arms_to_legs
            ),
        ),
        // An arm runs from the torso to the fingertips: 0.54–0.95 of the longer leg
        // on the 348 right rigs here; a chain that stops at the elbow or the wrist (its
        // hand fused to a hip or a thigh and cut away) measures 0.25–0.49.
        at_least(
            "arms_reach_the_hands",
            shorter_arm,
            0.5,
            0.7,
            format!(
                "the shorter arm {:.0} % of the longer leg",
                100.0 * shorter_arm
            ),
        ),
        at_most(
            "torso_shorter_than_legs",
            torso_to_legs,
            1.0,
            0.7,
            format!("the torso {:.0} % of the longer leg", 100.0 * torso_to_legs),
        ),
        at_least(
            "thighs_thicker_than_arms",
            thick,
            1.0,
            1.4,
            format!("thighs {:.2}× as thick as the upper arms", thick),
        ),
    ]
}

/// An arm whose chain leaves the torso low — below the chest's middle — hangs down from
/// there: an arm resting against the side joins the torso low and runs down to the
/// hand. A hand resting on a hip or a thigh joins the arm to the body at the hand, and
/// the slices then reach the arm from the hand: its chain leaves the waist and climbs to
/// the elbow, where the hand gets placed. Measured: how far the higher such arm's end
/// rises above where its chain leaves the torso, in height.
pub(super) fn arms_hang_check(sk: &CurveSkeleton, rig: &Rig) -> Check {
    let h = rig.height.max(f32::MIN_POSITIVE);
    let torso = Polyline::new(sk.chain_points(&sk.torso));
    let total = torso.length().max(f32::MIN_POSITIVE);
    let mut rise = f32::NEG_INFINITY;
    for (i, arm) in sk.arms.iter().enumerate() {
        let Some(&first) = arm.nodes.first() else {
            continue;
        };
        let start = sk.nodes[first].position;
        // Where along the torso (0 pelvis, 1 neck) the chain leaves it.
        let at = torso
            .arc_at_nearest_vertex(start)
            .map_or(1.0, |s| s / total);
        if at < 0.5 {
            rise = rise.max((sk.tips[1 + i] - start).dot(rig.up) / h);
        }
    }
    let low = rise.is_finite();
    // Both arms leave the chest: nothing to measure, scored as a hanging arm.
    let rise = if low { rise } else { -0.1 };
    // The limit leaves room for an arm held forward whose chain joins the torso low (a
    // walking arm: up to 6 % above on the dev scans); a climb to the elbow is 17–28 %.
    at_most(
        "arms_hang_from_a_low_start",
        rise,
        0.1,
        -0.1,
        if low {
            format!(
                "an arm leaving the lower torso ends {:.0} % of height {} where it leaves it",
                100.0 * rise.abs(),
                if rise > 0.0 { "above" } else { "below" }
            )
        } else {
            "both arms leave the upper torso".to_string()
        },
    )
}

/// The interior angle (degrees) at a limb's middle joint `b` between `a` and `c`, and
/// its upper bone's length over its lower bone's.
fn limb_shape(a: Vec3, b: Vec3, c: Vec3) -> (f32, f32) {
    let (upper, lower) = (a - b, c - b);
    let cos = upper.normalize_or_zero().dot(lower.normalize_or_zero());
    let angle = cos.clamp(-1.0, 1.0).acos().to_degrees();
    (
        angle,
        upper.length() / lower.length().max(f32::MIN_POSITIVE),
    )
}

/// How the limbs bend at the elbows and knees.
///
/// A hanging upper arm whose forearm folds back up, closer than 60° to it, is what a
/// hand resting on a hip looks like when the slices reach the arm from the hand: the
/// "hand" placed at the elbow (29–59° on such rigs here). Right rigs measure 89° or
/// more on every set here, hands on the head included (their upper arms do not
/// hang); a person holding a phone to the ear would be refused with this check's
/// name. An upper arm is about as long as its forearm (0.57–1.43× on right rigs here); an
/// elbow slid down the forearm or up into the shoulder makes one twice the other. The
/// two together reach at least 15.5 % of the height (29 % by the proportions; 17.7 %
/// or more on 136 right rigs, hands on the head included): hands on the head or arms
/// pressed to the sides whose chains end early give 11–14 %, the hand 11–16 % off. A
/// thigh is about as long as the shin (0.67–1.37 on 348 right rigs, the high end a
/// kneeling three-view scan); a knee placed down the shin makes it 1.45–2.1, and one
/// put at the hip 0.10–0.25 (the shorter thigh 0.62–1.09× its shin on those rigs).
pub(super) fn bend_checks(rig: &Rig) -> Vec<Check> {
    let (h, pos) = height_and_pos(rig);
    let shape = |[a, b, c]: [Bone; 3]| limb_shape(pos(a), pos(b), pos(c));
    let mut fold = 180.0f32;
    for arm in Bone::ARMS {
        let upper = pos(arm[1]) - pos(arm[0]);
        // Hanging: the elbow below the shoulder by more than half the bone.
        if upper.dot(rig.up) < -0.5 * upper.length() && upper.length() > 0.02 * h {
            fold = fold.min(shape(arm).0);
        }
    }
    let thighs = Bone::LEGS.map(|leg| shape(leg).1);
    let thigh = thighs.into_iter().fold(0.0f32, f32::max);
    let short_thigh = thighs.into_iter().fold(f32::INFINITY, f32::min);
    // The upper arm over the forearm, the one furthest from 1 (as a factor either way).
    let arm_ratio = Bone::ARMS
        .map(|arm| shape(arm).1)
        .into_iter()
        .max_by(|a, b| a.ln().abs().total_cmp(&b.ln().abs()))
        .unwrap_or(1.0);
    let arm_factor = arm_ratio.ln().abs().exp();
    // Each arm's upper arm and forearm together, over the height.
    let arm_bones = Bone::ARMS
        .map(|[a, b, c]| ((pos(a) - pos(b)).length() + (pos(c) - pos(b)).length()) / h)
        .into_iter()
        .fold(f32::INFINITY, f32::min);
    vec![
        at_least(
            "arm_bones_long_enough",
            arm_bones,
            0.155,
            0.2,
            format!(
                "an arm's upper arm and forearm {:.0} % of the height",
                100.0 * arm_bones
            ),
        ),
        at_most(
            "upper_arms_as_long_as_forearms",
            arm_factor,
            2.0,
            1.65,
            format!("an upper arm {arm_ratio:.2}× its forearm"),
        ),
        at_least(
            "forearms_not_folded_on_hanging_arms",
            fold,
            60.0,
            90.0,
            format!("a hanging arm's elbow bent to {fold:.0}°"),
        ),
        at_most(
            "thighs_as_long_as_shins",
            thigh,
            1.4,
            1.1,
            format!("a thigh {thigh:.2}× its shin"),
        ),
        // A knee put at the hip: the leg's chain that crosses a folded knee (a foot
        // set on the other knee) from the foot straight back to the pelvis reaches the
        // shin's length only there (the thigh 0.0–0.1× its shin).
        at_least(
            "thighs_not_shorter_than_half_the_shins",
            short_thigh,
            0.5,
            0.7,
            format!("a thigh {short_thigh:.2}× its shin"),
        ),
    ]
}
