//! Test support: a stick-figure curve skeleton for the rig's unit tests.

use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// A left arm hanging free: out from the base of the neck, down past the shoulder to the
/// hand (the line [`stick_skeleton`] gives its right arm, mirrored).
pub(crate) const FREE_ARM: [Vec3; 4] = [
    Vec3::new(0.0, 1.5, 0.0),
    Vec3::new(0.18, 1.42, 0.0),
    Vec3::new(0.24, 1.12, 0.0),
    Vec3::new(0.27, 0.85, 0.02),
];

/// A standing stick skeleton 1.8 tall (y up, z front, +x left). `left_arm` is the
/// left arm's line from the torso out; the right arm hangs free.
pub(crate) fn stick_skeleton(left_arm: &[Vec3]) -> CurveSkeleton {
    use crate::skeleton::graph::{Part, SkeletonNode};
    let mut nodes: Vec<SkeletonNode> = Vec::new();
    // Points every 3 cm along a polyline, as new nodes after `start` (a node).
    let mut line = |start: Option<usize>, pts: &[Vec3], part: Part| -> Vec<usize> {
        let mut ids: Vec<usize> = start.into_iter().collect();
        for w in pts.windows(2) {
            let n = ((w[1] - w[0]).length() / 0.03).ceil().max(1.0) as usize;
            for k in 1..=n {
                nodes.push(SkeletonNode {
                    position: w[0].lerp(w[1], k as f32 / n as f32),
                    part,
                    radius: 0.04,
                });
                ids.push(nodes.len() - 1);
            }
        }
        ids
    };
    let v = Vec3::new;
    let mut torso = line(
        None,
        &[v(0.0, 0.92, 0.0), v(0.0, 0.95, 0.0), v(0.0, 1.5, 0.0)],
        Part::Torso,
    );
    torso.remove(0);
    let pelvis = torso[0];
    let neck = *torso.last().unwrap_or(&pelvis);
    let at_height = |y: f32| {
        torso.iter().copied().min_by(|a, b| {
            (y - 0.95 - 0.03 * (*a - pelvis) as f32)
                .abs()
                .total_cmp(&(y - 0.95 - 0.03 * (*b - pelvis) as f32).abs())
        })
    };
    let left_start = at_height(left_arm[0].y).unwrap_or(neck);
    let head = line(
        Some(neck),
        &[v(0.0, 1.5, 0.0), v(0.0, 1.72, 0.02)],
        Part::Head,
    );
    let right = line(
        Some(neck),
        &[
            v(0.0, 1.5, 0.0),
            v(-0.18, 1.42, 0.0),
            v(-0.24, 1.12, 0.0),
            v(-0.27, 0.85, 0.02),
        ],
        Part::Arm,
    );
    let left = line(Some(left_start), left_arm, Part::Arm);
    let leg_line = |x: f32| {
        [
            v(0.0, 0.95, 0.0),
            v(x, 0.88, 0.0),
            v(x, 0.5, 0.0),
            v(x, 0.08, 0.0),
            v(x, 0.03, 0.14),
        ]
    };
    let l_leg = line(Some(pelvis), &leg_line(0.1), Part::Leg);
    let r_leg = line(Some(pelvis), &leg_line(-0.1), Part::Leg);
    let chain = |part, nodes: Vec<usize>| Chain {
        part,
        nodes,
        beyond: vec![],
    };
    let end = |c: &[usize], d: Vec3| nodes[*c.last().unwrap_or(&0)].position + d;
    let tips = [
        end(&head, v(0.0, 0.08, 0.0)),
        end(&left, v(0.0, -0.08, 0.0)),
        end(&right, v(0.0, -0.08, 0.0)),
        end(&l_leg, v(0.0, 0.0, 0.06)),
        end(&r_leg, v(0.0, 0.0, 0.06)),
    ];
    let mut sk = CurveSkeleton {
        nodes,
        edges: vec![],
        torso: chain(Part::Torso, torso),
        head: chain(Part::Head, head),
        arms: [chain(Part::Arm, left), chain(Part::Arm, right)],
        legs: [chain(Part::Leg, l_leg), chain(Part::Leg, r_leg)],
        tips,
        skull: None,
    };
    sk.rebuild_edges();
    sk
}
