//! Whether the bones reach the whole body: a limb the skeleton lost — a knee whose
//! loop a chain cut across where the calf presses on the thigh, an arm fused into the
//! torso and found nowhere — leaves a part of the solid far from every bone, though
//! each joint placed lies inside the body and every bone has a plausible length.

use super::{at_most, Body, Check};
use crate::geometry::closest_on_segment;
use crate::rig::Rig;
use glam::Vec3;
use rayon::prelude::*;

/// The share of the solid's cells allowed to lie beyond the limit: the quantile
/// measured, so that a few cells of a scanner's stray patch do not decide it.
const STRAY: f32 = 0.001;

/// The solid's outer layer, in cells of depth: the cells farthest from the bones lie
/// on the skin, and the layer is a third of the solid or less.
const SKIN: f32 = 1.5;

/// The distance from the solid's outer cells to their nearest bone that all but `STRAY` of
/// them stay within, over the standing height. Right rigs: 0.11–0.13 (the belly of a
/// heavy body, the buttocks of a bow, the far side of a crouch); a tree pose whose
/// raised knee the chain cut across: 0.20 (the knee 26 % of the height off).
pub(super) fn bones_reach_the_body(rig: &Rig, body: &Body) -> Check {
    let h = rig.height.max(f32::MIN_POSITIVE);
    let bones: Vec<[Vec3; 2]> = rig
        .joints
        .iter()
        .map(|j| [body.frame.to_local(j.position), body.frame.to_local(j.tail)])
        .collect();
    let mut far: Vec<f32> = (0..body.grid.len())
        .into_par_iter()
        .filter(|&i| body.depth[i] > 0.0 && body.depth[i] <= SKIN)
        .map(|i| {
            let c = body.grid.centre(body.grid.cell(i));
            bones
                .iter()
                .map(|[a, b]| (closest_on_segment(c, *a, *b) - c).length_squared())
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    let value = if far.is_empty() {
        0.0
    } else {
        let k = ((1.0 - STRAY) * (far.len() - 1) as f32).round() as usize;
        let (_, d, _) = far.select_nth_unstable_by(k, f32::total_cmp);
        d.sqrt() / h
    };
    at_most(
        "bones_reach_the_body",
        value,
        0.165,
        0.12,
        format!(
            "a part of the body {:.0} % of the height from every bone",
            100.0 * value
        ),
    )
}
