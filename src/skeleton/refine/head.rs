//! The head branch: the skull's centre, the neck at the narrowest cross-section below
//! it (where the torso line ends), the head line straight from the neck to the skull
//! and, once the front is known, the neck line moved back to the spine. In: the head
//! branch's regions and candidates; out: the skull, the neck, the straightened
//! candidates.

use super::candidates::Candidates;
use super::centralise::section_cells;
use super::{Body, RefineParams};
use crate::skeleton::graph::CurveSkeleton;
use crate::skeleton::regions::l1_median;
use crate::skeleton::voxel::Grid;
use glam::Vec3;

/// The skull's centre and radius: the centroid of the head's thick core (cells at least
/// 60 % as deep as its deepest), which holds the cranium and the jaw but not the neck.
/// (The deepest cell alone is one of many near-ties, as often in the jaw as in the
/// cranium.) `head_regions` are the regions from the neck on: the branch's first
/// regions can span the shoulders (arms held out), deeper than any head.
pub(super) fn skull_centre(body: &Body, head_regions: &[usize]) -> Option<(Vec3, f32)> {
    let (regions, grid, depth) = (body.regions, body.grid, body.depth);
    let head_cells = || {
        head_regions
            .iter()
            .flat_map(|&r| regions[r].cells.iter().map(|&c| c as usize))
    };
    let deepest = head_cells().map(|c| depth[c]).fold(0.0f32, f32::max);
    let (sum, n) = head_cells()
        .filter(|&c| depth[c] >= 0.6 * deepest)
        .fold((Vec3::ZERO, 0usize), |(s, n), c| {
            (s + grid.centre(grid.cell(c)), n + 1)
        });
    (n > 0).then(|| (sum / n as f32, deepest * grid.size))
}

/// The neck, found below the skull, becomes the head branch's first candidate (where
/// the torso line ends); without a skull it is the first candidate as it was.
pub(super) fn place_neck(
    body: &Body,
    params: &RefineParams,
    pelvis: Vec3,
    skull: Option<(Vec3, f32)>,
    head: &mut Candidates,
) -> Vec3 {
    let (grid, solid) = (body.grid, body.solid);
    let first = head.points.first().copied().unwrap_or(pelvis + Vec3::Y);
    let neck = match skull {
        Some((centre, radius)) => {
            find_neck(grid, solid, pelvis, first, centre, radius, params.band)
        }
        None => first,
    };
    if let Some(p) = head.points.first_mut() {
        *p = neck;
    }
    neck
}

/// The neck: the narrowest cross-section, across the line from the pelvis to the
/// skull's centre, between the shoulders and the skull. `first` is where the head
/// branch was first clean (the narrowest geodesic layer, which cuts the neck
/// obliquely and often lies at the mouth); the search runs from well below it.
fn find_neck(
    grid: &Grid,
    solid: &[bool],
    pelvis: Vec3,
    first: Vec3,
    skull: Vec3,
    head_radius: f32,
    band: f32,
) -> Vec3 {
    let axis = (skull - pelvis).normalize_or(Vec3::Y);
    let s_first = (first - pelvis).dot(axis);
    let s_skull = (skull - pelvis).dot(axis);
    let span = (s_skull - s_first).max(band);
    let (lo, hi) = (s_first - span, s_skull - 0.5 * head_radius);
    let step = (grid.size).max(band * 0.5);
    let mut best: Option<(usize, Vec3)> = None;
    let mut s = lo;
    while s <= hi {
        let q = pelvis + axis * s;
        let cells = section_cells(grid, solid, q, axis, grid.size * 1.5, head_radius * 1.5);
        if !cells.is_empty() && best.as_ref().is_none_or(|b| cells.len() < b.0) {
            best = Some((cells.len(), l1_median(&cells)));
        }
        s += step;
    }
    best.map(|b| b.1).unwrap_or(first)
}

/// The head starts where the torso line ends: its first candidate (the neck, the
/// torso's end) is dropped. The head is rigid: from the neck the line runs straight to
/// the skull's centre, not through the centres of the cross-sections below it, which
/// the jaw and a filled mouth pull forward. Whether the line was made straight.
pub(super) fn straighten_head(head: &mut Candidates, skull: Option<(Vec3, f32)>) -> bool {
    let (hp, hr) = (&mut head.points, &mut head.radii);
    if !hp.is_empty() {
        hp.remove(0);
        hr.remove(0);
    }
    let Some((skull, _)) = skull else {
        return false;
    };
    let nearest = hp
        .iter()
        .enumerate()
        .min_by(|a, b| (*a.1 - skull).length().total_cmp(&(*b.1 - skull).length()))
        .map(|(i, _)| i);
    let Some(j) = nearest else {
        return false;
    };
    // Keep the points beyond the skull's centre, with it as the first.
    let r0 = hr[j];
    hp.drain(..=j);
    hr.drain(..=j);
    hp.insert(0, skull);
    hr.insert(0, r0);
    true
}

/// How deep, in cells, the head line past the skull stays: a cloud's solid stands
/// proud of the skin, and at 1.5 a bowed head's line left the mesh at the crown.
const CROWN_DEPTH: f32 = 2.5;

/// The head is rigid past the skull's centre too: the cross-sections over the crown
/// are small rings whose centres curl back and aside over the dome (on the dev meshes
/// the last nodes ended 3–5 cm behind the top). So the line goes on straight from the
/// skull's centre (`line[0]`) along the neck-to-skull axis while the cells stay
/// [`CROWN_DEPTH`] deep, at the candidates' own spacing; the tip then lies ahead of
/// it, where the axis leaves the head. `radii` are the candidates' radii, the last
/// kept for the new points.
pub(super) fn straight_to_crown(
    body: &Body,
    neck: Vec3,
    line: &mut Vec<Vec3>,
    radii: &mut Vec<f32>,
) {
    let (grid, depth) = (body.grid, body.depth);
    let Some(&skull) = line.first() else {
        return;
    };
    let axis = (skull - neck).normalize_or_zero();
    if axis == Vec3::ZERO || line.len() < 2 {
        return;
    }
    let spacing: f32 =
        line.windows(2).map(|w| (w[1] - w[0]).length()).sum::<f32>() / (line.len() - 1) as f32;
    let step = spacing.max(grid.size);
    let deep = |q: Vec3| {
        grid.cell_of(q)
            .is_some_and(|c| depth[grid.index(c)] >= CROWN_DEPTH)
    };
    let r_last = radii.last().copied().unwrap_or(0.0);
    let mut straight = vec![skull];
    let mut r = vec![radii.first().copied().unwrap_or(r_last)];
    for k in 1..=256 {
        let q = skull + axis * step * k as f32;
        if !deep(q) {
            break;
        }
        straight.push(q);
        r.push(radii.get(k).copied().unwrap_or(r_last));
    }
    *line = straight;
    *radii = r;
}

/// Where the cervical spine lies between the nape (0) and the throat (1). The spine
/// runs behind the airway, not through the neck's centre: on the 24 MakeHuman dev
/// bodies the neck joint sits at 0.23–0.41 of the neck's front–back depth (median
/// 0.33), the middle of the neck at 0.14–0.32.
pub const NECK_SPINE_DEPTH: f32 = 0.35;

/// Moves the neck line back to the cervical spine once the front is known. The neck
/// point goes to [`NECK_SPINE_DEPTH`] of its cross-section's front–back depth; the
/// straight head line follows it, less and less up to the skull's centre, and so does
/// the torso line's top over the same length. Without this the line runs through the
/// middle of the throat, where a mesh's mouth and pharynx are hollow; a scan's solid,
/// which fills them, cannot tell.
pub fn settle_neck(
    sk: &mut CurveSkeleton,
    front: Vec3,
    grid: &Grid,
    solid: &[bool],
    depth: &[f32],
) {
    let (Some(k_skull), Some(&neck)) = (sk.skull_in_head(), sk.head.nodes.first()) else {
        return;
    };
    let skull = sk.head.nodes[k_skull];
    let (n, s) = (sk.nodes[neck].position, sk.nodes[skull].position);
    let length = (s - n).length();
    let axis = (s - n).normalize_or_zero();
    let f = (front - axis * front.dot(axis)).normalize_or_zero();
    if axis == Vec3::ZERO || f == Vec3::ZERO {
        return;
    }
    let lateral = axis.cross(f);
    let head_radius = grid
        .cell_of(s)
        .map(|c| depth[grid.index(c)] * grid.size)
        .unwrap_or(0.0)
        .max(grid.size * 3.0);
    // The section's front–back extent near the mid-line (the sides may reach the
    // trapezius).
    let cells = section_cells(grid, solid, n, axis, grid.size * 1.5, head_radius * 1.5);
    let (lo, hi) = cells
        .iter()
        .filter(|c| (**c - n).dot(lateral).abs() <= 0.5 * head_radius)
        .map(|c| (*c - n).dot(f))
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return;
    }
    let (lo, hi) = (lo - 0.5 * grid.size, hi + 0.5 * grid.size);
    let target = lo + NECK_SPINE_DEPTH * (hi - lo);
    if target >= 0.0 {
        return;
    }
    let shift = f * target;
    // Each node moves by the shift times its weight: 1 at the neck, 0 a neck-to-skull
    // length away along either line. Up the head line 1 − t² (t = 0 at the neck, 1 at
    // the skull): the pharynx reaches up to the skull base.
    let mut weight: Vec<(usize, f32)> = Vec::new();
    for &i in &sk.head.nodes[..k_skull] {
        let t = (sk.nodes[i].position - n).dot(axis) / length;
        weight.push((i, (1.0 - t * t).clamp(0.0, 1.0)));
    }
    let mut below = 0.0;
    for w in sk.torso.nodes.windows(2).rev() {
        below += (sk.nodes[w[1]].position - sk.nodes[w[0]].position).length();
        if below >= length {
            break;
        }
        weight.push((w[0], 1.0 - below / length));
    }
    for (i, w) in weight {
        sk.nodes[i].position += shift * w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::graph::{Chain, Part, SkeletonNode};

    /// A neck (a vertical cylinder) under a skull (a ball), with a straight line of
    /// nodes up the cylinder's axis to the ball's centre and a torso line below it.
    fn neck_and_skull() -> (CurveSkeleton, Grid, Vec<bool>, Vec<f32>) {
        let grid = Grid::covering(Vec3::new(-0.5, -0.2, -0.5), Vec3::new(0.5, 1.3, 0.5), 0.02);
        let solid: Vec<bool> = (0..grid.len())
            .map(|i| {
                let p = grid.centre(grid.cell(i));
                let neck = p.x * p.x + p.z * p.z < 0.1f32.powi(2) && p.y < 0.9;
                neck || (p - Vec3::new(0.0, 0.9, 0.0)).length() < 0.2
            })
            .collect();
        let depth = crate::skeleton::voxel::depth(&grid, &solid);
        let node = |y: f32, part| SkeletonNode {
            position: Vec3::new(0.0, y, 0.0),
            part,
            radius: 0.1,
        };
        // Torso 0.0..=0.5 (nodes 0..=5), head 0.5..=0.9 (5..=9), the skull node 9.
        let mut nodes: Vec<SkeletonNode> =
            (0..=5).map(|i| node(i as f32 * 0.1, Part::Torso)).collect();
        nodes.extend((6..=9).map(|i| node(i as f32 * 0.1, Part::Head)));
        let chain = |part, nodes: Vec<usize>| Chain {
            part,
            nodes,
            beyond: vec![],
        };
        let empty = || chain(Part::Arm, vec![]);
        let mut sk = CurveSkeleton {
            nodes,
            edges: vec![],
            torso: chain(Part::Torso, (0..=5).collect()),
            head: chain(Part::Head, (5..=9).collect()),
            arms: [empty(), empty()],
            legs: [empty(), empty()],
            tips: [Vec3::ZERO; 5],
            skull: Some(9),
        };
        sk.rebuild_edges();
        (sk, grid, solid, depth)
    }

    #[test]
    fn the_neck_line_moves_back_to_the_spine() {
        let (mut sk, grid, solid, depth) = neck_and_skull();
        settle_neck(&mut sk, Vec3::Z, &grid, &solid, &depth);
        let z = |i: usize| sk.nodes[i].position.z;
        // The neck (radius 0.1, depth 0.2): 35 % of the depth from the nape is 0.03
        // behind the axis. Half-way to the skull, 1 − 0.5² of that; the skull stays.
        let expected = -0.1 + NECK_SPINE_DEPTH * 0.2;
        assert!((z(5) - expected).abs() < 0.012, "neck at z {}", z(5));
        assert!((z(7) - 0.75 * z(5)).abs() < 0.005, "mid-neck at z {}", z(7));
        assert!(z(9).abs() < 1e-6);
        // The torso's top bends with it; a neck-to-skull length below it does not.
        assert!(z(4) < 0.0 && z(4) > z(5), "torso top at z {}", z(4));
        assert!(z(1).abs() < 1e-6);
        // Facing the other way moves it the other way (back is behind the front).
        let (mut sk, ..) = neck_and_skull();
        settle_neck(&mut sk, -Vec3::Z, &grid, &solid, &depth);
        assert!((sk.nodes[5].position.z + expected).abs() < 0.012);
    }

    #[test]
    fn a_neck_line_already_behind_the_spine_stays() {
        let (mut sk, grid, solid, depth) = neck_and_skull();
        for n in &mut sk.nodes {
            n.position.z = -0.06;
        }
        let before: Vec<Vec3> = sk.nodes.iter().map(|n| n.position).collect();
        settle_neck(&mut sk, Vec3::Z, &grid, &solid, &depth);
        let after: Vec<Vec3> = sk.nodes.iter().map(|n| n.position).collect();
        assert_eq!(before, after);
    }

    #[test]
    fn the_head_line_goes_on_straight_past_the_skull() {
        let (_, grid, solid, depth) = neck_and_skull();
        let body = Body::bare(&grid, &solid, &depth, &[]);
        // From the skull's centre the candidates curl back over the dome.
        let mut line = vec![
            Vec3::new(0.0, 0.9, 0.0),
            Vec3::new(0.0, 0.96, -0.03),
            Vec3::new(0.0, 1.0, -0.09),
        ];
        let mut radii = vec![0.2, 0.15, 0.05];
        straight_to_crown(&body, Vec3::new(0.0, 0.5, 0.0), &mut line, &mut radii);
        assert_eq!(line.len(), radii.len());
        assert!(line.len() >= 3, "{line:?}");
        for p in &line {
            assert!(p.x.abs() < 1e-6 && p.z.abs() < 1e-6, "off the axis: {p}");
            let c = grid.cell_of(*p).map(|c| grid.index(c));
            assert!(c.is_some_and(|i| depth[i] >= CROWN_DEPTH), "not deep: {p}");
        }
        // It ends near the deep cells' end (the ball's top at 1.1, less the crown's
        // depth in cells), not where the curl ended.
        let top = line.last().map_or(0.0, |p| p.y);
        assert!(top > 1.1 - 0.03 - 0.04, "ends at {top}");
    }
}
