//! Each branch's skeleton candidates (§4.2 "skeleton point generation", §4.3): the
//! centres of its chain's regions, those outside the body removed (the
//! winding-number rule), the wide caps at its junction dropped. A limb's candidates
//! are cut where they cross to the other side of the torso line. In: the named region
//! chains; out: [`Candidates`] for the head, the arms and the legs.

use super::Body;
use crate::skeleton::graph::{Part, RegionChain};
use crate::skeleton::regions::Region;
use crate::skeleton::voxel::Grid;
use glam::Vec3;

/// A branch's skeleton candidates, from its junction outwards: centres and radii.
pub(super) struct Candidates {
    pub(super) part: Part,
    pub(super) points: Vec<Vec3>,
    pub(super) radii: Vec<f32>,
}

/// Is `p` inside the solid body? The 3-D form of the winding-number test of §4.3:
/// on a voxelised layer, a centre is inside its region's contour exactly when its
/// cell is a cell of the body.
pub fn inside(grid: &Grid, solid: &[bool], p: Vec3) -> bool {
    grid.cell_of(p).is_some_and(|c| solid[grid.index(c)])
}

/// Keeps the skeleton candidates whose centre lies inside the body; the chain's
/// first region (its junction) is always kept so the chains stay joined.
pub fn remove_outside(
    regions: &[Region],
    chain: &RegionChain,
    grid: &Grid,
    solid: &[bool],
) -> Vec<usize> {
    chain
        .regions
        .iter()
        .enumerate()
        .filter(|(k, &r)| {
            *k == 0 || *k + 1 == chain.regions.len() || inside(grid, solid, regions[r].centre)
        })
        .map(|(_, &r)| r)
        .collect()
}

/// The skeleton candidates of the five branches (head, arms, legs), outside points
/// removed, and the head branch's regions from the neck on. The first regions after a
/// junction are wide caps spanning the junction (shoulders, crotch): they are dropped
/// until the region is no wider than the limb itself, and the gap is bridged by
/// interpolation points (the joining line).
pub(super) fn branch_candidates<'a>(
    body: &Body,
    chains: &[&'a RegionChain; 5],
) -> (Vec<Candidates>, &'a [usize]) {
    let regions = body.regions;
    let pts = |rs: &[usize]| rs.iter().map(|&r| regions[r].centre).collect::<Vec<Vec3>>();
    let radii = |rs: &[usize]| {
        rs.iter()
            .map(|&r| regions[r].radius())
            .collect::<Vec<f32>>()
    };
    let mut branches: Vec<Candidates> = Vec::new();
    // The head branch's regions from the neck on.
    let mut head_regions: &[usize] = &chains[0].regions;
    for &b in chains {
        let rs: Vec<usize> = remove_outside(regions, b, body.grid, body.solid)
            .into_iter()
            .skip(1)
            .collect();
        let mut areas: Vec<f32> = rs.iter().map(|&r| regions[r].area).collect();
        areas.sort_by(f32::total_cmp);
        let median = areas.get(areas.len() / 2).copied().unwrap_or(0.0);
        let limit = rs.len() * 2 / 5;
        let skip = if b.part == Part::Head {
            // The head branch starts at the neck: its narrowest place in the lower half.
            rs.iter()
                .take((rs.len() / 2).max(1))
                .enumerate()
                .min_by(|a, b| regions[*a.1].area.total_cmp(&regions[*b.1].area))
                .map(|(i, _)| i)
                .unwrap_or(0)
        } else {
            rs.iter()
                .take(limit)
                .take_while(|&&r| regions[r].area > 1.6 * median)
                .count()
        };
        let rs = &rs[skip..];
        if b.part == Part::Head {
            if let Some(k) = rs
                .first()
                .and_then(|r| b.regions.iter().position(|x| x == r))
            {
                head_regions = &b.regions[k..];
            }
        }
        branches.push(Candidates {
            part: b.part,
            points: pts(rs),
            radii: radii(rs),
        });
    }
    (branches, head_regions)
}

/// A limb's chain runs from its tip towards the torso; where it then moves away
/// from the torso line again it has crossed into the other side of the body (a
/// junction region spanning both shoulders): it is cut there.
pub(super) fn cut_crossings(limbs: &mut [Candidates], torso: &[Vec3], torso_radius: f32) {
    let dist_to_torso = |p: Vec3| {
        torso
            .windows(2)
            .map(|w| crate::rig::skin::segment_distance(p, w[0], w[1]))
            .fold(f32::INFINITY, f32::min)
    };
    for Candidates {
        points: p,
        radii: r,
        ..
    } in limbs.iter_mut()
    {
        let mut best = f32::INFINITY;
        let mut cut = 0;
        for i in (0..p.len()).rev() {
            let d = dist_to_torso(p[i]);
            if d < best {
                best = d;
            } else if d > best + 0.5 * torso_radius {
                cut = i + 1;
                break;
            }
        }
        let keep = p.len() - cut;
        if cut > 0 && keep >= 3 {
            p.drain(..cut);
            r.drain(..cut);
        }
    }
}
