//! Skeleton point regularisation (§4.3), once the skeleton is assembled: a point
//! outside the body moves to the nearest place safely inside instead of being
//! dropped, so the chains stay whole; the detours and copies that pulling leaves are
//! then dropped. In: the skeleton and the branches' regions; out: the skeleton inside.

use super::Body;
use crate::skeleton::graph::{CurveSkeleton, RegionChain, SkeletonNode};
use crate::skeleton::voxel::Grid;
use glam::{IVec3, Vec3};

/// `p` itself when its cell lies at least 2.5 cells deep inside the body, else the
/// centre of the nearest such cell within `max_radius` (or `p` when there is none).
pub fn pull_inside(grid: &Grid, depth: &[f32], p: Vec3, max_radius: f32) -> Vec3 {
    pull_inside_where(grid, depth, p, max_radius, |_| true)
}

/// [`pull_inside`] to cells (by index) that `accept` allows.
pub fn pull_inside_where(
    grid: &Grid,
    depth: &[f32],
    p: Vec3,
    max_radius: f32,
    accept: impl Fn(usize) -> bool,
) -> Vec3 {
    const SAFE: f32 = 2.5;
    if let Some(c) = grid.cell_of(p) {
        if depth[grid.index(c)] >= SAFE {
            return p;
        }
    }
    let r = (max_radius / grid.size).ceil() as i32;
    let c0 = ((p - grid.origin) / grid.size).floor().as_ivec3();
    let mut best: Option<(f32, Vec3)> = None;
    for dz in -r..=r {
        for dy in -r..=r {
            for dx in -r..=r {
                let c = c0 + IVec3::new(dx, dy, dz);
                if !grid.contains(c) || depth[grid.index(c)] < SAFE || !accept(grid.index(c)) {
                    continue;
                }
                let q = grid.centre(c);
                let d = (q - p).length();
                if d <= max_radius && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, q));
                }
            }
        }
    }
    best.map(|b| b.1).unwrap_or(p)
}

/// Which branch's regions each cell belongs to: 0 none, k + 1 for branch k (head,
/// arms, legs, in the order of the skeleton's branches).
pub(super) struct Owners(Vec<u8>);

impl Owners {
    pub(super) fn new(body: &Body, chains: &[&RegionChain; 5]) -> Owners {
        let mut owner = vec![0u8; body.grid.len()];
        for (k, b) in chains.iter().enumerate() {
            for &r in &b.regions {
                for &c in &body.regions[r].cells {
                    owner[c as usize] = k as u8 + 1;
                }
            }
        }
        Owners(owner)
    }

    /// Where regularisation puts a point of branch `branch` (0: the torso) with node
    /// radius `radius`: into its own branch's regions (or cells of none), not into
    /// another's — a raised arm pressed against the head is not pulled into it.
    pub(super) fn pull(&self, body: &Body, p: Vec3, radius: f32, branch: u8) -> Vec3 {
        let grid = body.grid;
        pull_inside_where(
            grid,
            body.depth,
            p,
            (radius * 3.0).max(grid.size * 4.0),
            |c| branch == 0 || self.0[c] == 0 || self.0[c] == branch,
        )
    }
}

/// Pulls the skeleton's points inside the body, each into its own branch's cells
/// (`owner`, [`Owners::pull`]), then drops the detours and copies this leaves in the
/// limbs' chains.
pub(super) fn regularise(sk: &mut CurveSkeleton, body: &Body, owner: &Owners) {
    let (grid, depth) = (body.grid, body.depth);
    // Skeleton point regularisation (§4.3): a point outside the body — between the
    // thighs at the crotch, across a shoulder, at a fingertip — moves to the nearest
    // place safely inside instead of being dropped, so the chains stay whole.
    let mut branch_of = vec![0u8; sk.nodes.len()];
    for (k, c) in [&sk.head, &sk.arms[0], &sk.arms[1], &sk.legs[0], &sk.legs[1]]
        .into_iter()
        .enumerate()
    {
        for &i in c.nodes.iter().skip(1) {
            branch_of[i] = k as u8 + 1;
        }
    }
    // The straight head line (neck to skull) is rigid: its points stay where they are
    // while inside the body (a solid left with a hollow in the throat would otherwise
    // scatter them).
    let rigid: Vec<usize> = match sk.skull_in_head() {
        Some(k) => sk.head.nodes[1..k].to_vec(),
        None => Vec::new(),
    };
    for (i, (n, &b)) in sk.nodes.iter_mut().zip(&branch_of).enumerate() {
        let inside = grid
            .cell_of(n.position)
            .is_some_and(|c| depth[grid.index(c)] > 0.0);
        if inside && rigid.contains(&i) {
            continue;
        }
        n.position = owner.pull(body, n.position, n.radius, b);
    }
    // A limb's points pulled inside can double back (two of them pulled to the same
    // cell, one between them left out): such detours are dropped from the chain, and
    // so are points pulled onto the one before them (a bone of no length).
    let nodes = &sk.nodes;
    let same = 0.01 * grid.size;
    for c in sk.arms.iter_mut().chain(sk.legs.iter_mut()) {
        drop_detours(nodes, &mut c.nodes);
        drop_coincident(nodes, &mut c.nodes, same);
    }
}

/// Drops the nodes of a chain that lie within `same` of the one before (the first, a
/// junction, stays; of two coincident points the later stays: it may be the end).
fn drop_coincident(nodes: &[SkeletonNode], chain: &mut Vec<usize>, same: f32) {
    let mut kept: Vec<usize> = Vec::with_capacity(chain.len());
    for &i in chain.iter() {
        match kept.last() {
            Some(&j)
                if kept.len() > 1 && (nodes[i].position - nodes[j].position).length() < same =>
            {
                kept.pop();
                kept.push(i);
            }
            _ => kept.push(i),
        }
    }
    *chain = kept;
}

/// Drops the detours of a chain: one or two nodes that leave the line and come back,
/// adding more than three steps (the chain's median step) of path. A bent elbow or
/// knee adds at most a step or two. The first and last nodes stay.
fn drop_detours(nodes: &[SkeletonNode], chain: &mut Vec<usize>) {
    let at = |c: &[usize], i: usize| nodes[c[i]].position;
    let mut steps: Vec<f32> = chain
        .windows(2)
        .map(|w| (nodes[w[1]].position - nodes[w[0]].position).length())
        .filter(|&d| d > 0.0)
        .collect();
    if steps.len() < 4 {
        return;
    }
    steps.sort_by(f32::total_cmp);
    let step = steps[steps.len() / 2];
    let mut i = 1;
    while i + 1 < chain.len() {
        let run = (1..=2).find(|&l| {
            i + l < chain.len() && {
                let path: f32 = (i - 1..i + l)
                    .map(|j| (at(chain, j + 1) - at(chain, j)).length())
                    .sum();
                path > (at(chain, i + l) - at(chain, i - 1)).length() + 3.0 * step
            }
        });
        match run {
            Some(l) => {
                chain.drain(i..i + l);
            }
            None => i += 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::graph::Part;

    #[test]
    fn a_thin_limb_is_not_pulled_into_what_it_touches() {
        // A ball (the head) and a thin rod (an arm) touching it: the rod has no cell
        // deep enough, the ball has many.
        let grid = Grid::covering(Vec3::splat(-0.4), Vec3::new(0.8, 0.4, 0.4), 0.02);
        let solid: Vec<bool> = (0..grid.len())
            .map(|i| {
                let p = grid.centre(grid.cell(i));
                let rod = p.x > 0.0 && p.x < 0.6 && p.y * p.y + p.z * p.z < 0.03f32.powi(2);
                rod || p.length() < 0.2
            })
            .collect();
        let depth = crate::skeleton::voxel::depth(&grid, &solid);
        let p = Vec3::new(0.3, 0.0, 0.0);
        assert!(
            pull_inside(&grid, &depth, p, 0.3).x < 0.2,
            "the plain pull reaches the ball"
        );
        let rod_only = |c: usize| grid.centre(grid.cell(c)).x > 0.2;
        assert_eq!(pull_inside_where(&grid, &depth, p, 0.3, rod_only), p);
    }
    #[test]
    fn a_chain_that_doubles_back_loses_the_detour_but_keeps_its_bend() {
        let node = |x: f32, y: f32| SkeletonNode {
            position: Vec3::new(x, y, 0.0),
            part: Part::Arm,
            radius: 0.03,
        };
        // Down a line in steps of 0.03, a right-angle bend at node 5, and at node 9
        // a point 0.12 off the line between two points pulled to the same place.
        let mut nodes: Vec<SkeletonNode> = (0..=5).map(|i| node(0.0, -0.03 * i as f32)).collect();
        nodes.extend((1..=3).map(|i| node(0.03 * i as f32, -0.15)));
        nodes.push(node(0.15, -0.03));
        nodes.push(node(0.09, -0.15));
        nodes.extend((4..=6).map(|i| node(0.03 * i as f32, -0.15)));
        let mut chain: Vec<usize> = (0..nodes.len()).collect();
        drop_detours(&nodes, &mut chain);
        assert!(!chain.contains(&9), "the detour stays: {chain:?}");
        // The bend and both ends stay; no step is longer than the line's.
        assert!(chain.contains(&5), "the bend went: {chain:?}");
        assert_eq!((chain[0], *chain.last().unwrap()), (0, nodes.len() - 1));
        let longest = chain
            .windows(2)
            .map(|w| (nodes[w[1]].position - nodes[w[0]].position).length())
            .fold(0.0f32, f32::max);
        assert!(longest < 0.031, "a step of {longest}: {chain:?}");
    }
    #[test]
    fn coincident_points_of_a_chain_become_one() {
        let node = |y: f32| SkeletonNode {
            position: Vec3::new(0.0, y, 0.0),
            part: Part::Arm,
            radius: 0.03,
        };
        // A junction with a copy, a run of three copies, and an end on its forerunner.
        let ys = [0.0, 0.0, 0.1, 0.2, 0.2, 0.2, 0.3, 0.3];
        let nodes: Vec<SkeletonNode> = ys.iter().map(|&y| node(y)).collect();
        let mut chain: Vec<usize> = (0..nodes.len()).collect();
        drop_coincident(&nodes, &mut chain, 1e-4);
        assert_eq!(chain, vec![0, 1, 2, 5, 7]);
    }
}
