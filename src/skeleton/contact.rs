//! Limbs in contact — going beyond §4.2, where the paper assumes limbs apart.
//!
//! A raised arm pressed against the head fuses with it in the solid: the geodesic
//! layers run up the neck, through head and arm side by side, and on up the arm. The
//! head's end is hidden and only four extremities remain. Such a branch shows itself
//! in its area profile: a thin tail (forearm, hand) beyond a run of regions far wider
//! than the tail (head and arm together). Each wide region is split into the arm's
//! part, tracked inwards from the tail, and the rest; the cells where the two parts
//! touch are the contact, and cutting them from the solid lets the body be sliced again
//! into a tree with the head apart.

use crate::skeleton::graph::path_to_root;
use crate::skeleton::regions::{neighbour_regions, Region};
use crate::skeleton::voxel::{neighbours26, Grid};
use glam::Vec3;

/// A branch whose outer part is a thin limb and whose inner part is that limb fused
/// with something wider. Region indices, from the leaf inwards.
#[derive(Clone, Debug)]
pub struct FusedBranch {
    /// The thin outer part, leaf first.
    pub tail: Vec<usize>,
    /// The wide fused regions just inside the tail, outermost first.
    pub fused: Vec<usize>,
    /// Median area of the tail: the thin limb's cross-section.
    pub tail_area: f32,
}

/// How much wider than the tail a region must be to count as fused.
const WIDER: f32 = 2.5;

/// Branches of the region tree (one per leaf) with a thin tail at least `min_tail`
/// long beyond at least three regions `WIDER` times as wide.
pub fn fused_branches(regions: &[Region], leaves: &[usize], min_tail: f32) -> Vec<FusedBranch> {
    let paths: Vec<Vec<usize>> = leaves.iter().map(|&l| path_to_root(regions, l)).collect();
    let mut found = Vec::new();
    for (k, path) in paths.iter().enumerate() {
        // The junction: the first region, going inwards, on another leaf's path.
        let shared = |r: usize| {
            paths
                .iter()
                .enumerate()
                .any(|(j, p)| j != k && p.contains(&r))
        };
        let branch: Vec<usize> = path.iter().copied().take_while(|&r| !shared(r)).collect();
        let mut tail: Vec<usize> = Vec::new();
        let mut areas: Vec<f32> = Vec::new();
        let mut i = 0;
        while i < branch.len() {
            let a = regions[branch[i]].area;
            if areas.len() >= 4 && a > WIDER * median(&areas) {
                break;
            }
            tail.push(branch[i]);
            areas.push(a);
            i += 1;
        }
        if i == branch.len() {
            continue; // thin all the way to the body: an ordinary limb
        }
        let tail_area = median(&areas);
        // The fused run ends at the narrows inside it (the neck below a head), or where
        // the regions are no longer much wider than the tail.
        let mut fused: Vec<usize> = Vec::new();
        let mut widest = 0.0f32;
        for &r in &branch[i..] {
            let a = regions[r].area;
            if a <= 2.0 * tail_area || a < 0.8 * widest {
                break;
            }
            widest = widest.max(a);
            fused.push(r);
        }
        let (Some(&leaf), Some(&inner)) = (tail.first(), tail.last()) else {
            continue;
        };
        let tail_len = (regions[leaf].centre - regions[inner].centre).length();
        // Toes against a heel are a short tail; an arm beyond a head is a long one.
        if fused.len() >= 3 && tail.len() >= 6 && tail_len >= min_tail {
            found.push(FusedBranch {
                tail,
                fused,
                tail_area,
            });
        }
    }
    found
}

/// The contact cells of a fused branch: in each fused region, the cells of the limb's
/// part that touch the rest, and the cells of the rest that touch the limb.
///
/// The limb's part is tracked from the tail inwards: a two-centre clustering of each
/// region's cells, with distances scaled by each part's expected radius so that the
/// wide part does not swallow the thin one.
pub fn contact_cells(grid: &Grid, regions: &[Region], branch: &FusedBranch) -> Vec<usize> {
    let centre = |i: u32| grid.centre(grid.cell(i as usize));
    // The upper arm is thicker than the forearm and hand of the tail.
    let limb_r2 = 1.5 * branch.tail_area / std::f32::consts::PI;
    let Some(&inner) = branch.tail.last() else {
        return Vec::new();
    };
    let mut limb_at = regions[inner].centre;
    // 1 = limb, 2 = the rest; keyed by cell.
    let mut label: std::collections::HashMap<u32, u8> = std::collections::HashMap::new();
    for &r in &branch.fused {
        let cells = &regions[r].cells;
        let rest_r2 = (regions[r].area / std::f32::consts::PI - limb_r2).max(limb_r2);
        let mut limb = limb_at;
        let mut rest = cells
            .iter()
            .map(|&i| centre(i))
            .max_by(|a, b| {
                (*a - limb)
                    .length_squared()
                    .total_cmp(&(*b - limb).length_squared())
            })
            .unwrap_or(limb);
        let mut is_limb = vec![false; cells.len()];
        for _ in 0..8 {
            let (mut sl, mut nl, mut sr, mut nr) = (Vec3::ZERO, 0usize, Vec3::ZERO, 0usize);
            for (k, &i) in cells.iter().enumerate() {
                let p = centre(i);
                is_limb[k] =
                    (p - limb).length_squared() / limb_r2 < (p - rest).length_squared() / rest_r2;
                if is_limb[k] {
                    sl += p;
                    nl += 1;
                } else {
                    sr += p;
                    nr += 1;
                }
            }
            if nl == 0 || nr == 0 {
                break;
            }
            limb = sl / nl as f32;
            rest = sr / nr as f32;
        }
        if is_limb.iter().all(|&l| l) || is_limb.iter().all(|&l| !l) {
            continue;
        }
        for (k, &i) in cells.iter().enumerate() {
            label.insert(i, if is_limb[k] { 1 } else { 2 });
        }
        limb_at = limb;
    }
    let nb = neighbours26();
    let mut cut = Vec::new();
    for (&i, &l) in &label {
        let c = grid.cell(i as usize);
        let touches = nb.iter().any(|(d, _)| {
            let m = c + *d;
            grid.contains(m) && label.get(&(grid.index(m) as u32)).is_some_and(|&o| o != l)
        });
        if touches {
            cut.push(i as usize);
        }
    }
    cut.sort_unstable();
    cut
}

/// The middle value of `v` (the upper one of an even count); 0 for none.
pub(crate) fn median(v: &[f32]) -> f32 {
    let mut s = v.to_vec();
    s.sort_by(f32::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(0.0)
}

/// The common ancestor of regions `a` and `b` when both lie at least `min_apart`
/// (geodesic) above it: two branches that part far below them.
pub(crate) fn parted_below(
    regions: &[Region],
    a: usize,
    b: usize,
    min_apart: f32,
) -> Option<usize> {
    let (pa, pb) = (path_to_root(regions, a), path_to_root(regions, b));
    let &lca = pa.iter().find(|r| pb.contains(r))?;
    let h = regions[lca].min_height;
    (regions[a].min_height - h >= min_apart && regions[b].min_height - h >= min_apart)
        .then_some(lca)
}

/// Cells where two branches of the region tree touch far from where they part: in a
/// body sliced into a tree, a region touches only its parent and its children, so a
/// touch between regions whose common ancestor lies at least `min_apart` (geodesic)
/// below both is a contact — a hand on the head, a forearm over it. Returns the cells
/// on both sides of every such touch.
pub fn branch_contacts(
    grid: &Grid,
    regions: &[Region],
    region_of: &[u32],
    min_apart: f32,
) -> Vec<usize> {
    let mut cut = Vec::new();
    let mut verdict: std::collections::HashMap<(u32, u32), bool> = Default::default();
    for (ri, reg) in regions.iter().enumerate() {
        for &i in &reg.cells {
            let touches = neighbour_regions(grid, region_of, i as usize).any(|(_, rj)| {
                if rj == ri || regions[ri].parent == Some(rj) || regions[rj].parent == Some(ri) {
                    return false;
                }
                let key = (ri.min(rj) as u32, ri.max(rj) as u32);
                *verdict
                    .entry(key)
                    .or_insert_with(|| parted_below(regions, ri, rj, min_apart).is_some())
            });
            if touches {
                cut.push(i as usize);
            }
        }
    }
    cut.sort_unstable();
    cut
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::regions::fixture;

    /// A chain of regions `areas` long from `parent`, 0.03 apart along `dir`.
    fn chain(regions: &mut Vec<Region>, parent: usize, areas: &[f32], dir: Vec3) -> usize {
        let mut p = parent;
        for &a in areas {
            let base = &regions[p];
            let r = Region {
                layer: base.layer + 1,
                cells: Vec::new(),
                centre: base.centre + dir * 0.03,
                area: a,
                min_height: base.min_height + 0.03,
                entry_cell: 0,
                parent: Some(p),
            };
            regions.push(r);
            p = regions.len() - 1;
        }
        p
    }

    fn body() -> (Vec<Region>, Vec<usize>) {
        let mut regions = vec![Region {
            layer: 0,
            cells: Vec::new(),
            centre: Vec3::ZERO,
            area: 0.1,
            min_height: 0.0,
            entry_cell: 0,
            parent: None,
        }];
        // An ordinary arm, thinning to the hand.
        let arm = chain(
            &mut regions,
            0,
            &[0.01, 0.009, 0.008, 0.008, 0.007, 0.006, 0.006, 0.005],
            Vec3::X,
        );
        // A neck, a head fused with a raised arm, then the forearm and hand alone.
        let mut fused = vec![0.02, 0.045, 0.045, 0.044, 0.04];
        fused.extend([0.007; 8]);
        let raised = chain(&mut regions, 0, &fused, Vec3::Y);
        // A foot: a short thin tail of toes beyond a heel.
        let foot = chain(
            &mut regions,
            0,
            &[0.03, 0.02, 0.015, 0.012, 0.011, 0.011, 0.003, 0.002, 0.001],
            -Vec3::Y,
        );
        (regions, vec![arm, raised, foot])
    }

    #[test]
    fn only_the_arm_beyond_a_wider_run_is_fused() {
        let (regions, leaves) = body();
        let found = fused_branches(&regions, &leaves, 0.1);
        assert_eq!(found.len(), 1, "{found:?}");
        let b = &found[0];
        assert_eq!(b.tail.first(), Some(&leaves[1]));
        assert_eq!(b.tail.len(), 8);
        // The run stops at the neck (narrower than the head above it).
        let areas: Vec<f32> = b.fused.iter().map(|&r| regions[r].area).collect();
        assert_eq!(areas, vec![0.04, 0.044, 0.045, 0.045]);
        assert!((b.tail_area - 0.007).abs() < 1e-6);
    }

    #[test]
    fn a_short_tail_is_not_an_arm() {
        let (regions, leaves) = body();
        // Asking for a tail longer than the raised forearm finds nothing.
        assert!(fused_branches(&regions, &leaves, 0.5).is_empty());
    }

    /// Regions of one cell each along `cells`, chained from `parent`.
    fn path_regions(
        grid: &Grid,
        regions: &mut Vec<Region>,
        region_of: &mut [u32],
        parent: usize,
        cells: &[[i32; 3]],
    ) {
        let cells: Vec<(glam::IVec3, f32)> =
            cells.iter().map(|&c| (glam::IVec3::from(c), 1.0)).collect();
        fixture::chain(grid, regions, region_of, parent, &cells);
    }

    #[test]
    fn branches_touching_far_from_where_they_part_are_a_contact() {
        let grid = Grid::covering(Vec3::ZERO, Vec3::new(12.0, 6.0, 0.0), 1.0);
        let mut region_of = vec![u32::MAX; grid.len()];
        let root = glam::IVec3::new(3, 3, 2);
        let mut regions = fixture::root(&grid, &mut region_of, root, 1.0);
        // One branch runs along y = 3; the other climbs to y = 5 and comes back down
        // to touch the first at its far end. Where they part, their first cells touch
        // diagonally too: that is the junction, not a contact.
        let a: Vec<[i32; 3]> = (4..12).map(|x| [x, 3, 2]).collect();
        let mut b: Vec<[i32; 3]> = vec![[3, 4, 2], [3, 5, 2]];
        b.extend((4..10).map(|x| [x, 5, 2]));
        b.push([10, 4, 2]);
        path_regions(&grid, &mut regions, &mut region_of, 0, &a);
        path_regions(&grid, &mut regions, &mut region_of, 0, &b);
        let cut = branch_contacts(&grid, &regions, &region_of, 3.0);
        let mut cells: Vec<[i32; 3]> = cut.iter().map(|&i| grid.cell(i).to_array()).collect();
        cells.sort();
        // The touching cell of the second branch and the three of the first around it.
        assert_eq!(cells, vec![[9, 3, 2], [10, 3, 2], [10, 4, 2], [11, 3, 2]]);
    }
}
