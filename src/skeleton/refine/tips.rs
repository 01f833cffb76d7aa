//! The ends of the branches. A limb's last candidates, in fingers and toes too thin to
//! hold a skeleton point, go beyond its chain; each chain's tip is the farthest point
//! of the body ahead of its end, on the surface. In: a centred line, a chain; out: the
//! points beyond, the tip.

use super::regularise::pull_inside;
use super::{Body, RefineParams};
use crate::skeleton::graph::{Chain, Part, SkeletonNode};
use crate::skeleton::voxel::Grid;
use glam::Vec3;

/// The cells nearer a chain's own course than the competing chains' points: a tip
/// grows only through them. Hands laid on the head join it in the solid, and the head's
/// tip grown through them put the crown on the hands (the head joint 3-6 % of the
/// height high; [`hands_on_head`] gives the arms it competes with).
pub struct Territory {
    own: Vec<Vec3>,
    others: Vec<Vec3>,
}

impl Territory {
    /// The chain's course `own` against the other chains' points `others` that lie
    /// ahead of its `end` along `dir` (a hand laid on the head, not the shoulders the
    /// head rises between), kept only where they can matter: within `reach` (and a
    /// margin) of the end.
    pub fn new(own: &[Vec3], others: &[Vec3], end: Vec3, dir: Vec3, reach: f32) -> Self {
        let near = |p: &&Vec3| p.distance(end) <= 2.0 * reach;
        Territory {
            own: own.iter().filter(near).copied().collect(),
            others: others
                .iter()
                .filter(near)
                .filter(|p| (**p - end).dot(dir) > 0.0)
                .copied()
                .collect(),
        }
    }
    fn holds(&self, q: Vec3) -> bool {
        if self.others.is_empty() || self.own.is_empty() {
            return true;
        }
        let nearest = |pts: &[Vec3]| {
            pts.iter()
                .map(|p| p.distance_squared(q))
                .fold(f32::INFINITY, f32::min)
        };
        nearest(&self.own) <= nearest(&self.others)
    }
}

/// The courses of the arms whose hands lie on the head, for the head's tip to compete
/// with: an arm that ends within `reach` of the head chain's end. Only the head's tip
/// competes. Not with a raised arm beside the head (its hand ends far above), nor with
/// arms whose roots rise beside a head chain that ends low (a scan without the top of
/// the head), nor for a hand's own tip, which must reach on past a hand it touches
/// (arms held forward) or a thigh it rests on: there the other chain ends or runs near
/// the fingers, and a hand's tip stopped half-way put its wrist 4-5 % of the height
/// high.
pub fn hands_on_head(head: &[Vec3], arms: [&[Vec3]; 2], reach: f32) -> Vec<Vec3> {
    let Some(&head_end) = head.last() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for arm in arms {
        let Some((end, dir)) = end_and_direction(arm, Part::Arm) else {
            continue;
        };
        if end.distance(head_end) > reach {
            continue;
        }
        out.extend_from_slice(arm);
        // The hand runs on past the chain's end along the forearm, over the crown.
        out.extend((1..=8).map(|k| end + dir * (HAND_ON * reach * k as f32 / 8.0)));
    }
    out
}

/// How far a hand laid on the head runs on past its chain's end, as a share of the
/// tip's reach.
const HAND_ON: f32 = 0.6;

/// The far end of the body from `end` along `dir`: grown from the end's cell through
/// body cells (depth > 0) of the chain's territory `own` ahead of it (never more than a
/// cell behind) and within `reach`; the mean of the cells within a cell of the farthest,
/// so a round end (the crown of the head) gives its middle, not a corner.
pub fn farthest_ahead(
    grid: &Grid,
    depth: &[f32],
    end: Vec3,
    dir: Vec3,
    reach: f32,
    own: &Territory,
) -> Vec3 {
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
                && own.holds(q)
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
    others: &[Vec3],
) -> Vec3 {
    chain_tip(
        body.grid,
        body.depth,
        params.tip_reach,
        nodes,
        chain,
        others,
    )
}

/// [`tip_of`] on any cell depths: `depth > 0` are the cells the tip may grow through,
/// those nearer the chain than any of the other chains' points `others`.
pub fn chain_tip(
    grid: &Grid,
    depth: &[f32],
    tip_reach: f32,
    nodes: &[SkeletonNode],
    chain: &Chain,
    others: &[Vec3],
) -> Vec3 {
    let pts = chain.course(nodes);
    let Some((end, dir)) = end_and_direction(&pts, chain.part) else {
        return Vec3::ZERO;
    };
    let own = Territory::new(&pts, others, end, dir, tip_reach);
    let far = farthest_ahead(grid, depth, end, dir, tip_reach, &own);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar of body cells along x from 0 to 1, one cell across.
    fn bar() -> (Grid, Vec<f32>) {
        let grid = Grid::covering(Vec3::ZERO, Vec3::new(1.0, 0.05, 0.05), 0.05);
        let depth = vec![1.0; grid.len()];
        (grid, depth)
    }

    #[test]
    fn only_arms_ending_by_the_head_compete_with_it() {
        let head = [Vec3::new(0.0, 0.6, 0.0), Vec3::new(0.0, 0.76, 0.0)];
        // Hands on the head: the arm ends beside the head's end.
        let on = [Vec3::new(0.2, 0.55, 0.0), Vec3::new(0.14, 0.8, 0.0)];
        // A raised arm: its hand far above the head.
        let raised = [Vec3::new(-0.2, 0.55, 0.0), Vec3::new(-0.2, 1.1, 0.0)];
        let others = hands_on_head(&head, [&on, &raised], 0.25);
        assert!(others.starts_with(&on) && others.len() == on.len() + 8);
        // The hand runs on along the forearm, over the crown.
        let last = others[others.len() - 1];
        assert!(last.x < on[1].x && last.y > on[1].y, "{last}");
        assert!(hands_on_head(&[], [&on, &raised], 0.25).is_empty());
    }

    #[test]
    fn a_tip_grows_to_the_far_end_when_nothing_competes() {
        let (grid, depth) = bar();
        let end = Vec3::new(0.1, 0.025, 0.025);
        let own = Territory::new(&[end], &[], end, Vec3::X, 2.0);
        let far = farthest_ahead(&grid, &depth, end, Vec3::X, 2.0, &own);
        assert!(far.x > 0.9, "{far}");
    }

    #[test]
    fn a_tip_stops_where_another_chain_is_nearer() {
        // Another limb's chain ends at x = 0.9 inside the same solid (a hand laid on
        // the head): the tip grown from x = 0.1 stops half-way.
        let (grid, depth) = bar();
        let end = Vec3::new(0.1, 0.025, 0.025);
        let other = [Vec3::new(0.9, 0.025, 0.025), Vec3::new(1.0, 0.025, 0.025)];
        let own = Territory::new(
            &[Vec3::new(0.0, 0.025, 0.025), end],
            &other,
            end,
            Vec3::X,
            2.0,
        );
        let far = farthest_ahead(&grid, &depth, end, Vec3::X, 2.0, &own);
        assert!((far.x - 0.5).abs() < 0.06, "{far}");
    }
}
