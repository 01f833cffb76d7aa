//! Whether the bones reach the whole body: a limb the skeleton lost — a knee whose
//! loop a chain cut across where the calf presses on the thigh, an arm fused into the
//! torso and found nowhere — leaves a part of the solid far from every bone, though
//! each joint placed lies inside the body and every bone has a plausible length.

use super::{at_most, Body, Check};
use crate::geometry::closest_on_segment;
use crate::rig::{Bone, Rig};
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
    let bones = local_bones(rig, body);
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

/// The head's radius over the standing height, a little under a small adult's (a head is
/// about 0.09 of the height wide): the column above the head's tail that is searched.
const HEAD_COLUMN: f32 = 0.04;

/// Cells of one solid part that may lie beyond the head's tail before it counts: a
/// tuft of hair or a scanner's stray patch on the crown.
const TUFT_CELLS: usize = 3;

/// How far the solid runs on beyond the head bone's tail, over the standing height:
/// along the head's axis (from the neck to the tail), within [`HEAD_COLUMN`] of it, in
/// cells nearer the head's bone than to any other (a hand laid on the crown is nearer
/// its own). A head chain that stopped short puts the crown, the standing height and so
/// the neck and the skull base low, and every other check still passes.
pub(super) fn head_reaches_the_crown(rig: &Rig, body: &Body) -> Option<Check> {
    let h = rig.height.max(f32::MIN_POSITIVE);
    let head = rig.index(Bone::Head)?;
    let neck = rig.get(Bone::Neck)?.position;
    let local = |p: Vec3| body.frame.to_local(p);
    let (tail, axis) = (local(rig.joints[head].tail), local(neck));
    let up = (tail - axis).normalize_or_zero();
    if up == Vec3::ZERO {
        return None;
    }
    let bones = local_bones(rig, body);
    let column = HEAD_COLUMN * h;
    let mut beyond: Vec<f32> = (0..body.grid.len())
        .into_par_iter()
        .filter(|&i| body.depth[i] > 0.0)
        .filter_map(|i| {
            let c = body.grid.centre(body.grid.cell(i));
            let along = (c - tail).dot(up);
            let aside = ((c - tail) - along * up).length();
            (along > 0.0 && aside <= column).then_some((c, along))
        })
        .filter(|&(c, _)| nearest_bone(&bones, c) == Some(head))
        .map(|(_, along)| along)
        .collect();
    beyond.sort_by(|a, b| b.total_cmp(a));
    let value = beyond.get(TUFT_CELLS).copied().unwrap_or(0.0) / h;
    Some(at_most(
        "head_reaches_the_crown",
        value,
        0.03,
        0.015,
        format!(
            "the body runs on {:.1} % of the height beyond the head's end",
            100.0 * value
        ),
    ))
}

/// Each joint's bone, head to tail, in the solid's frame (in the rig's joint order).
fn local_bones(rig: &Rig, body: &Body) -> Vec<[Vec3; 2]> {
    (rig.joints.iter())
        .map(|j| [body.frame.to_local(j.position), body.frame.to_local(j.tail)])
        .collect()
}

/// The index of the bone segment nearest `c`.
fn nearest_bone(bones: &[[Vec3; 2]], c: Vec3) -> Option<usize> {
    (bones.iter().enumerate())
        .map(|(k, [a, b])| (k, (closest_on_segment(c, *a, *b) - c).length_squared()))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(k, _)| k)
}
