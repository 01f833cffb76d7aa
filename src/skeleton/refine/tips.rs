//! The ends of the branches. A limb's last candidates, in fingers and toes too thin to
//! hold a skeleton point, go beyond its chain; each chain's tip is the farthest point
//! of the body ahead of its end, on the surface. In: a centred line, a chain; out: the
//! points beyond, the tip.

use super::regularise::pull_inside;
use super::{Body, RefineParams};
use crate::skeleton::graph::{Chain, Part, SkeletonNode};
use crate::skeleton::voxel::Grid;
use glam::Vec3;

/// The far end of the body from `end` along `dir`: grown from the end's cell through
/// body cells (depth > 0) ahead of it (never more than a cell behind) and within
/// `reach`; the mean of the cells within a cell of the farthest, so a round end
/// (the crown of the head) gives its middle, not a corner.
pub fn farthest_ahead(grid: &Grid, depth: &[f32], end: Vec3, dir: Vec3, reach: f32) -> Vec3 {
    let Some(c0) = grid.cell_of(end) else {
        return end;
    };
    if dir == Vec3::ZERO {
        return end;
    }
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![c0];
    seen.insert(grid.index(c0));
    let mut reached: Vec<(f32, Vec3)> = Vec::new();
    while let Some(c) = stack.pop() {
        let p = grid.centre(c);
        reached.push(((p - end).dot(dir), p));
        for (o, _) in crate::skeleton::voxel::neighbours26() {
            let m = c + o;
            if !grid.contains(m) {
                continue;
            }
            let i = grid.index(m);
            let q = grid.centre(m);
            if depth[i] > 0.0
                && (q - end).dot(dir) >= -grid.size
                && (q - end).length() <= reach
                && seen.insert(i)
            {
                stack.push(m);
            }
        }
    }
    let far = reached.iter().map(|r| r.0).fold(0.0f32, f32::max);
    let cap: Vec<Vec3> = reached
        .iter()
        .filter(|r| r.0 >= far - grid.size)
        .map(|r| r.1)
        .collect();
    if far <= 0.0 || cap.is_empty() {
        return end;
    }
    cap.iter().copied().sum::<Vec3>() / cap.len() as f32
}

/// A limb's last points lie in fingers and toes, thinner than two cells: where no cell
/// deep enough is near, they sit on the surface or between the fingers. The chain ends
/// before them: they are taken off `line` and returned (pulled inside, in order); the
/// tip still reaches the end.
pub(super) fn split_thin_end(
    body: &Body,
    params: &RefineParams,
    line: &mut Vec<Vec3>,
) -> Vec<Vec3> {
    let (grid, depth) = (body.grid, body.depth);
    let mut beyond = Vec::new();
    let pulled = |q: Vec3| pull_inside(grid, depth, q, (params.band * 1.5).max(grid.size * 4.0));
    let deep = |q: Vec3| grid.cell_of(q).is_some_and(|c| depth[grid.index(c)] >= 1.5);
    while line.len() > 3 && line.last().is_some_and(|&q| !deep(pulled(q))) {
        if let Some(q) = line.pop() {
            beyond.push(pulled(q));
        }
    }
    beyond.reverse();
    beyond
}

/// The tip of a chain: from the chain's end, the farthest cell of the whole body
/// (peeled cells included) reachable ahead of it, moved half a cell out to the surface.
pub(super) fn tip_of(
    body: &Body,
    params: &RefineParams,
    nodes: &[SkeletonNode],
    chain: &Chain,
) -> Vec3 {
    chain_tip(body.grid, body.depth, params.tip_reach, nodes, chain)
}

/// [`tip_of`] on any cell depths: `depth > 0` are the cells the tip may grow through.
pub fn chain_tip(
    grid: &Grid,
    depth: &[f32],
    tip_reach: f32,
    nodes: &[SkeletonNode],
    chain: &Chain,
) -> Vec3 {
    let pts: Vec<Vec3> = chain
        .nodes
        .iter()
        .map(|&i| nodes[i].position)
        .chain(chain.beyond.iter().copied())
        .collect();
    let Some((end, dir)) = end_and_direction(&pts, chain.part) else {
        return Vec3::ZERO;
    };
    let far = farthest_ahead(grid, depth, end, dir, tip_reach);
    far + (far - end).normalize_or_zero() * grid.size * 0.5
}

/// A chain's course `pts` (nodes, then points beyond): its last point and the unit
/// direction it ends in, the way its tip grows. The head's direction is its whole axis
/// (neck to crown): its last layers curve over the skull. A limb's is its last few
/// points. None for an empty course.
pub fn end_and_direction(pts: &[Vec3], part: Part) -> Option<(Vec3, Vec3)> {
    let &end = pts.last()?;
    let back = if part == Part::Head { pts.len() } else { 4 };
    let before = pts
        .get(pts.len().saturating_sub(back))
        .copied()
        .unwrap_or(end);
    Some((end, (end - before).normalize_or_zero()))
}
