//! A limb joined to the body at both ends — beyond §4.2, whose region tree assumes each
//! limb joined at one.
//!
//! An arm hanging against the side, parted from the torso by the grooves, may still rest
//! its hand on the thigh or the hip. The geodesic layers then climb the arm from the
//! shoulder and from the hand at once and meet at the elbow: the region tree ends the arm
//! there, in a leaf with no hand. The meeting shows as a region near a leaf touching a
//! region of another branch that parts from it far below (as in
//! [`crate::skeleton::contact::branch_contacts`], but there the touch itself is the
//! contact). From the meeting, each side is a run of thin regions that enters a wider
//! part of the body; the side that enters it far lower (by geodesic height from the root)
//! comes in through the hand. The cells where that run enters are cut, and the limb,
//! joined at its shoulder only, is sliced again with the hand as its end. When the two
//! sides enter at about the same height (hands on the head: the arm at the shoulder, the
//! head at the neck), it is no resting hand, and nothing is cut here.

use crate::skeleton::contact::{contact_cells, median, parted_below, FusedBranch};
use crate::skeleton::graph::path_to_root;
use crate::skeleton::regions::{neighbour_regions, Region};
use crate::skeleton::voxel::Grid;

/// A run's region this much wider than the run's median so far is the body it enters.
const WIDER: f32 = 2.5;
/// A run has at least this many regions before a wider one can end it.
const RUN: usize = 3;
/// How many regions in from a leaf the meeting is looked for.
const NEAR_LEAF: usize = 8;

/// A limb met from both ends: the leaf where the two fronts meet, and the cells where
/// the side that enters the body lower joins it.
#[derive(Clone, Debug, PartialEq)]
pub struct LimbLoop {
    /// The leaf (an index into the regions) that the cut takes away.
    pub leaf: usize,
    /// The cells to cut, sorted.
    pub cells: Vec<usize>,
}

/// The lengths of the rule, in the grid's unit (geodesic heights).
#[derive(Clone, Copy, Debug)]
pub struct LoopScale {
    /// The two sides of a meeting part at least this far below it.
    pub apart: f32,
    /// The two sides' entries differ by at least this in height.
    pub lower_by: f32,
    /// How far from where it enters what it rests on a hand's fingers may reach.
    pub hand: f32,
}

/// The limbs met from both ends near the extremities `leaves`.
pub fn limb_loops(
    grid: &Grid,
    regions: &[Region],
    region_of: &[u32],
    leaves: &[usize],
    s: LoopScale,
) -> Vec<LimbLoop> {
    let mut found = Vec::new();
    let mut children = vec![Vec::new(); regions.len()];
    for (r, reg) in regions.iter().enumerate() {
        if let Some(p) = reg.parent {
            children[p].push(r);
        }
    }
    for &leaf in leaves {
        let path = path_to_root(regions, leaf);
        let Some((other, lca)) = meeting(grid, regions, region_of, &path, s.apart) else {
            continue;
        };
        let other_path = path_to_root(regions, other);
        let upto =
            |p: &[usize]| -> Vec<usize> { p.iter().copied().take_while(|&r| r != lca).collect() };
        let (run_a, run_b) = (upto(&path), upto(&other_path));
        let (Some(ka), Some(kb)) = (
            thin_run_entry(regions, &run_a),
            thin_run_entry(regions, &run_b),
        ) else {
            continue;
        };
        let (ha, hb) = (regions[run_a[ka]].min_height, regions[run_b[kb]].min_height);
        if (ha - hb).abs() < s.lower_by {
            continue;
        }
        // The side entering lower rests on what it enters: its whole length is cut from
        // everything but the limb itself (both sides and what hangs off them).
        // A run holds at least RUN regions before its entry.
        let ((lower_run, entry), upper) = if ha < hb {
            ((&run_a[..ka], run_a[ka]), run_b[kb - 1])
        } else {
            ((&run_b[..kb], run_b[kb]), run_a[ka - 1])
        };
        let lower = lower_run[lower_run.len() - 1];
        let side = subtree(&children, lower);
        let limb: Vec<bool> = subtree(&children, upper)
            .iter()
            .zip(&side)
            .map(|(u, l)| *u || *l)
            .collect();
        let mut cells = contact(grid, regions, region_of, &side, &limb);
        // The fingers lie in what the hand rests on, fused into its regions there: parted
        // as a fused branch's limb is, tracked on from the hand.
        let fused = rested_on(regions, &children, entry, lower, &limb, s.hand);
        let branch = FusedBranch {
            tail: lower_run.to_vec(),
            fused,
            tail_area: median(
                &lower_run
                    .iter()
                    .map(|&r| regions[r].area)
                    .collect::<Vec<_>>(),
            ),
        };
        cells.extend(contact_cells(grid, regions, &branch));
        cells.sort_unstable();
        cells.dedup();
        if !cells.is_empty() {
            found.push(LimbLoop { leaf, cells });
        }
    }
    found
}

/// A region among the first [`NEAR_LEAF`] of `path` touching a region of another branch
/// whose common ancestor with it lies `apart` below both ([`parted_below`]): that other
/// region and the ancestor.
fn meeting(
    grid: &Grid,
    regions: &[Region],
    region_of: &[u32],
    path: &[usize],
    apart: f32,
) -> Option<(usize, usize)> {
    // Many cells of a region touch the same other region: each pair is judged once.
    let mut judged: std::collections::HashMap<(usize, usize), Option<usize>> = Default::default();
    for &ri in path.iter().take(NEAR_LEAF) {
        for &i in &regions[ri].cells {
            for (_, rj) in neighbour_regions(grid, region_of, i as usize) {
                if path.contains(&rj) {
                    continue;
                }
                let lca = *judged
                    .entry((ri, rj))
                    .or_insert_with(|| parted_below(regions, ri, rj, apart));
                if let Some(lca) = lca {
                    return Some((rj, lca));
                }
            }
        }
    }
    None
}

/// Going inwards along `run` (leaf first, the common ancestor left out): the index of the
/// first region [`WIDER`] than the run's median before it (all before it are the thin
/// run). None when the run stays thin all the way: then it is no limb entering the body.
fn thin_run_entry(regions: &[Region], run: &[usize]) -> Option<usize> {
    let mut areas: Vec<f32> = Vec::new();
    for (k, &r) in run.iter().enumerate() {
        let a = regions[r].area;
        if areas.len() >= RUN && a > WIDER * median(&areas) {
            return Some(k);
        }
        areas.push(a);
    }
    None
}

/// The regions a resting hand's fingers may lie in: from `entry`, where the hand's run
/// enters what it rests on, on down that part (each time its widest child outside the
/// limb) while its side lies within `hand` of the run's last region.
fn rested_on(
    regions: &[Region],
    children: &[Vec<usize>],
    entry: usize,
    last: usize,
    limb: &[bool],
    hand: f32,
) -> Vec<usize> {
    // From the region's side, not its middle: a hand rests on a thigh's surface.
    let near =
        |r: usize| regions[r].centre.distance(regions[last].centre) <= hand + regions[r].radius();
    let mut out = Vec::new();
    let mut at = Some(entry);
    while let Some(r) = at.filter(|&r| near(r) && out.len() < regions.len()) {
        out.push(r);
        at = children[r]
            .iter()
            .copied()
            .filter(|&c| !limb[c])
            .max_by(|a, b| regions[*a].area.total_cmp(&regions[*b].area));
    }
    out
}

/// Whether each region lies in the subtree of `top` (`top` included), from the regions'
/// children.
fn subtree(children: &[Vec<usize>], top: usize) -> Vec<bool> {
    let mut inside = vec![false; children.len()];
    inside[top] = true;
    let mut stack = vec![top];
    while let Some(r) = stack.pop() {
        for &c in &children[r] {
            if !inside[c] {
                inside[c] = true;
                stack.push(c);
            }
        }
    }
    inside
}

/// The contact of the regions marked in `side` with every region not marked in `limb`:
/// the cells on both sides of it, sorted.
fn contact(
    grid: &Grid,
    regions: &[Region],
    region_of: &[u32],
    side: &[bool],
    limb: &[bool],
) -> Vec<usize> {
    let mut cells = Vec::new();
    for (r, reg) in regions.iter().enumerate() {
        if !side[r] {
            continue;
        }
        for &i in &reg.cells {
            for (j, o) in neighbour_regions(grid, region_of, i as usize) {
                if !limb[o] {
                    cells.push(i as usize);
                    cells.push(j);
                }
            }
        }
    }
    cells.sort_unstable();
    cells.dedup();
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::regions::fixture;
    use glam::{IVec3, Vec3};

    /// The cell at `c`, the tests' coordinates being offset into the grid.
    fn at(c: [i32; 3]) -> IVec3 {
        IVec3::from(c) + IVec3::splat(10)
    }

    /// Regions along `cells`, chained from `parent`, each of the given area, one cell each.
    fn run(
        grid: &Grid,
        regions: &mut Vec<Region>,
        region_of: &mut [u32],
        parent: usize,
        cells: &[([i32; 3], f32)],
    ) -> usize {
        let cells: Vec<(IVec3, f32)> = cells.iter().map(|&(c, a)| (at(c), a)).collect();
        fixture::chain(grid, regions, region_of, parent, &cells)
    }

    /// A trunk up x = 0 from the root, a wide "thigh" down from it, and an arm in two
    /// halves: one from the trunk's top down along x = 3, one up from the thigh (the hand)
    /// along x = 3, the two meeting halfway.
    fn resting_arm() -> (Grid, Vec<Region>, Vec<u32>, usize, [usize; 2]) {
        let grid = Grid::covering(Vec3::ZERO, Vec3::splat(30.0), 1.0);
        let mut region_of = vec![u32::MAX; grid.len()];
        let mut regions = fixture::root(&grid, &mut region_of, at([0, 0, 0]), 40.0);
        let trunk: Vec<([i32; 3], f32)> = (1..=12).map(|y| ([0, y, 0], 40.0)).collect();
        let top = run(&grid, &mut regions, &mut region_of, 0, &trunk);
        let thigh: Vec<([i32; 3], f32)> = (1..=4).map(|y| ([1, -y, 0], 30.0)).collect();
        let thigh_end = run(&grid, &mut regions, &mut region_of, 0, &thigh);
        // From the shoulder (next to the trunk's top) down to y = 7; from the thigh's
        // end (the hand beside it) up to y = 6, touching the other half there.
        let mut down: Vec<([i32; 3], f32)> = vec![([1, 12, 0], 5.0), ([2, 12, 0], 5.0)];
        down.extend((7..=11).rev().map(|y| ([3, y, 0], 5.0)));
        let shoulder_leaf = run(&grid, &mut regions, &mut region_of, top, &down);
        let mut up: Vec<([i32; 3], f32)> = vec![([2, -4, 0], 4.0)];
        up.extend((-4..=6).map(|y| ([3, y, 0], 4.0)));
        let hand_leaf = run(&grid, &mut regions, &mut region_of, thigh_end, &up);
        (
            grid,
            regions,
            region_of,
            thigh_end,
            [shoulder_leaf, hand_leaf],
        )
    }

    #[test]
    fn a_resting_hand_is_cut_where_it_enters_the_thigh() {
        let (grid, regions, region_of, thigh_end, leaves) = resting_arm();
        let s = LoopScale {
            apart: 3.0,
            lower_by: 3.0,
            hand: 1.0,
        };
        let loops = limb_loops(&grid, &regions, &region_of, &leaves[1..], s);
        assert_eq!(loops.len(), 1, "{loops:?}");
        assert_eq!(loops[0].leaf, leaves[1]);
        // The hand's first cell and the thigh's end next to it; nothing at the elbow.
        let cells: Vec<[i32; 3]> = loops[0]
            .cells
            .iter()
            .map(|&i| (grid.cell(i) - IVec3::splat(10)).to_array())
            .collect();
        assert!(cells.contains(&[2, -4, 0]), "{cells:?}");
        assert!(cells.contains(&[1, -4, 0]), "{cells:?}");
        assert!(cells.iter().all(|c| c[1] <= -3), "{cells:?}");
        assert_eq!(region_of[grid.index(at([1, -4, 0]))] as usize, thigh_end);
        // Found from the shoulder's half as well: the same cut.
        let again = limb_loops(&grid, &regions, &region_of, &leaves[..1], s);
        assert_eq!(again.len(), 1);
        assert_eq!(again[0].cells, loops[0].cells);
    }

    #[test]
    fn sides_entering_at_one_height_are_left_to_the_touch() {
        let (grid, regions, region_of, _, leaves) = resting_arm();
        // Entries 12 and 4 apart in height: asked for more, no resting hand.
        let s = LoopScale {
            apart: 3.0,
            lower_by: 20.0,
            hand: 1.0,
        };
        assert!(limb_loops(&grid, &regions, &region_of, &leaves, s).is_empty());
    }
}
