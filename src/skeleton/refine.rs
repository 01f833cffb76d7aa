//! Skeleton connection and optimisation (§4.3 connection, §4.4 refinement).
//!
//! From the named region chains: skeleton candidates outside the body are removed;
//! each branch is joined to the torso at the connection point chosen by the angle
//! rule (eqs. 3–7) with the growing search range d + kξ; nearby bifurcation points
//! are merged (Fig. 16); the joining lines are centralised with interpolation points
//! (Table 2); chains are smoothed.

use crate::skeleton::graph::{Chain, CurveSkeleton, Part, RegionChain, SkeletonNode, Topology};
use crate::skeleton::regions::{l1_median, Region};
use crate::skeleton::voxel::Grid;
use glam::{IVec3, Vec3};

/// Parameters of the connection and refinement steps, in model units.
#[derive(Clone, Copy, Debug)]
pub struct RefineParams {
    /// Initial search distance d of the connection rule.
    pub search_distance: f32,
    /// Search step ξ.
    pub search_step: f32,
    /// Bifurcation points closer than this are merged.
    pub merge_distance: f32,
    /// Interpolation points m per joining line (Table 2).
    pub interpolation_points: usize,
    /// Thickness of the band used to centre an interpolation point.
    pub band: f32,
    /// Laplacian smoothing passes over each chain.
    pub smoothing: usize,
    /// How far beyond a chain's end its surface tip may lie.
    pub tip_reach: f32,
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

/// The connection point on the main part for a branch (eqs. 3–7). `q` is the branch's
/// connection point, `q2` the next point of the same branch (q' in the paper). The
/// search point p = q + (d + kξ)·(q − q')/|q − q'| lies on the branch's extension into
/// the body; among the main-part points within the range d + kξ of q, the one whose
/// direction from q makes the smallest angle with q→p is chosen. The range grows by ξ
/// until a candidate is found.
pub fn connection_point(q: Vec3, q2: Vec3, main: &[Vec3], d: f32, xi: f32) -> Option<usize> {
    let dir = (q - q2).normalize_or_zero();
    if main.is_empty() {
        return None;
    }
    for k in 0..10_000 {
        let range = d + k as f32 * xi;
        let p = q + dir * range;
        let qp = p - q;
        let mut best: Option<(f32, usize)> = None;
        for (i, m) in main.iter().enumerate() {
            let qm = *m - q;
            let len = qm.length();
            if len > range {
                continue;
            }
            // angle between q→p_i and q→p (eqs. 3, 4)
            let cos = if len < 1e-9 {
                1.0
            } else {
                qm.dot(qp) / (len * qp.length().max(1e-12))
            };
            let angle = cos.clamp(-1.0, 1.0).acos();
            if best.is_none_or(|(a, _)| angle < a) {
                best = Some((angle, i));
            }
        }
        if let Some((_, i)) = best {
            return Some(i);
        }
        if xi <= 0.0 {
            break;
        }
    }
    None
}

/// The centre of the body's cross-section through `q` perpendicular to `dir`: the L1
/// median of the connected band of solid cells around q (Table 2, lines 9–11).
pub fn section_centre(
    grid: &Grid,
    solid: &[bool],
    q: Vec3,
    dir: Vec3,
    band: f32,
    max_radius: f32,
) -> Option<Vec3> {
    let pts = section_cells(grid, solid, q, dir, band, max_radius);
    (!pts.is_empty()).then(|| l1_median(&pts))
}

/// The cell centres of the body's cross-section through `q` perpendicular to `dir`:
/// the band of solid cells within `max_radius`, grown from the cell nearest q.
pub fn section_cells(
    grid: &Grid,
    solid: &[bool],
    q: Vec3,
    dir: Vec3,
    band: f32,
    max_radius: f32,
) -> Vec<Vec3> {
    let dir = dir.normalize_or_zero();
    if dir == Vec3::ZERO {
        return Vec::new();
    }
    let r_cells = (max_radius / grid.size).ceil() as i32 + 1;
    let c0 = ((q - grid.origin) / grid.size).floor().as_ivec3();
    let w = 2 * r_cells + 1;
    let mut in_band = vec![false; (w * w * w) as usize];
    let local = |d: IVec3| ((d.x + r_cells) + w * ((d.y + r_cells) + w * (d.z + r_cells))) as usize;
    let mut seed: Option<(f32, IVec3)> = None;
    for dz in -r_cells..=r_cells {
        for dy in -r_cells..=r_cells {
            for dx in -r_cells..=r_cells {
                let d = IVec3::new(dx, dy, dz);
                let c = c0 + d;
                if !grid.contains(c) || !solid[grid.index(c)] {
                    continue;
                }
                let v = grid.centre(c) - q;
                if v.dot(dir).abs() > band * 0.5 || v.length() > max_radius {
                    continue;
                }
                in_band[local(d)] = true;
                let dist = v.length();
                if seed.is_none_or(|(s, _)| dist < s) {
                    seed = Some((dist, d));
                }
            }
        }
    }
    let Some((_, s)) = seed else {
        return Vec::new();
    };
    // grid growth from the seed within the band
    let mut seen = vec![false; in_band.len()];
    let mut stack = vec![s];
    seen[local(s)] = true;
    let mut pts = Vec::new();
    while let Some(d) = stack.pop() {
        pts.push(grid.centre(c0 + d));
        for (o, _) in crate::skeleton::voxel::neighbours26() {
            let e = d + o;
            if e.abs().max_element() > r_cells {
                continue;
            }
            let li = local(e);
            if in_band[li] && !seen[li] {
                seen[li] = true;
                stack.push(e);
            }
        }
    }
    pts
}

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

/// Moves each point of a line to the centre of the body's cross-section across the
/// line there (the centralisation of Table 2 applied to every skeleton candidate: a
/// geodesic layer meets a limb obliquely near a junction, a cross-section does not).
pub fn centre_across(
    grid: &Grid,
    solid: &[bool],
    line: &[Vec3],
    radii: &[f32],
    band: f32,
) -> Vec<Vec3> {
    let n = line.len();
    (0..n)
        .map(|i| {
            if n < 2 {
                return line[i];
            }
            let a = line[i.saturating_sub(1)];
            let b = line[(i + 1).min(n - 1)];
            let r = radii.get(i).copied().unwrap_or(band) * 1.6;
            section_centre(grid, solid, line[i], b - a, band, r.max(band)).unwrap_or(line[i])
        })
        .collect()
}

fn smooth(points: &mut [Vec3], passes: usize) {
    for _ in 0..passes {
        if points.len() < 3 {
            return;
        }
        let prev = points.to_vec();
        for i in 1..points.len() - 1 {
            points[i] = prev[i] * 0.5 + (prev[i - 1] + prev[i + 1]) * 0.25;
        }
    }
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

/// Builds the optimised curve skeleton from the named region chains.
pub fn build_skeleton(
    regions: &[Region],
    topo: &Topology,
    grid: &Grid,
    solid: &[bool],
    depth: &[f32],
    params: &RefineParams,
) -> CurveSkeleton {
    let pts = |rs: &[usize]| rs.iter().map(|&r| regions[r].centre).collect::<Vec<Vec3>>();
    let radii = |rs: &[usize]| {
        rs.iter()
            .map(|&r| regions[r].radius())
            .collect::<Vec<f32>>()
    };

    // Branch skeleton candidates, outside points removed. The first regions after a
    // junction are wide caps spanning the junction (shoulders, crotch): they are
    // dropped until the region is no wider than the limb itself, and the gap is
    // bridged by interpolation points below.
    let branches: [&RegionChain; 5] = [
        &topo.head,
        &topo.arms[0],
        &topo.arms[1],
        &topo.legs[0],
        &topo.legs[1],
    ];
    let mut branch_pts: Vec<(Vec<Vec3>, Vec<f32>)> = Vec::new();
    // The head branch's regions from the neck on.
    let mut head_regions: &[usize] = &topo.head.regions;
    for b in branches {
        let rs: Vec<usize> = remove_outside(regions, b, grid, solid)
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
        branch_pts.push((pts(rs), radii(rs)));
    }

    // The torso line (the main part "M"): interpolation points from the pelvis (the
    // region where the legs part, moved up a layer) to the neck (the head branch's
    // first clean point), each centred in the torso's cross-section (Table 2).
    let pelvis = regions[topo.torso.regions[0]].centre;
    // The skull's centre: the centroid of the head's thick core (cells at least 60 %
    // as deep as its deepest), which holds the cranium and the jaw but not the neck.
    // (The deepest cell alone is one of many near-ties, as often in the jaw as in the
    // cranium.) Only the regions from the neck on: the branch's first regions can
    // span the shoulders (arms held out), deeper than any head.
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
    let skull = (n > 0).then(|| (sum / n as f32, deepest * grid.size));
    let first = branch_pts[0].0.first().copied().unwrap_or(pelvis + Vec3::Y);
    let neck = match skull {
        Some((centre, radius)) => {
            find_neck(grid, solid, pelvis, first, centre, radius, params.band)
        }
        None => first,
    };
    if let Some(p) = branch_pts[0].0.first_mut() {
        *p = neck;
    }
    let axis = neck - pelvis;
    let dir = axis.normalize_or(Vec3::Y);
    let mut torso_radii: Vec<f32> = topo
        .torso
        .regions
        .iter()
        .map(|&r| regions[r].radius())
        .collect();
    torso_radii.sort_by(f32::total_cmp);
    let torso_radius = torso_radii
        .get(torso_radii.len() / 2)
        .copied()
        .unwrap_or(params.band);
    let start = pelvis + dir * params.band;
    let m = ((neck - start).length() / params.band).round().max(6.0) as usize;
    let mut torso_p: Vec<Vec3> = (0..=m)
        .map(|i| {
            let q = start.lerp(neck, i as f32 / m as f32);
            if i == m {
                return q;
            }
            section_centre(grid, solid, q, dir, params.band, torso_radius * 1.3).unwrap_or(q)
        })
        .collect();
    smooth(&mut torso_p, params.smoothing);
    // A limb's chain runs from its tip towards the torso; where it then moves away
    // from the torso line again it has crossed into the other side of the body (a
    // junction region spanning both shoulders): it is cut there.
    let torso_poly = torso_p.clone();
    let dist_to_torso = |p: Vec3| {
        torso_poly
            .windows(2)
            .map(|w| crate::skin::segment_distance(p, w[0], w[1]))
            .fold(f32::INFINITY, f32::min)
    };
    for (p, r) in branch_pts.iter_mut().skip(1) {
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
    let mut nodes: Vec<SkeletonNode> = torso_p
        .iter()
        .map(|p| SkeletonNode {
            position: *p,
            part: Part::Torso,
            radius: torso_radius,
        })
        .collect();
    let torso_nodes: Vec<usize> = (0..nodes.len()).collect();
    // The head starts where the torso line ends. The head is rigid: from the neck the
    // line runs straight to the skull's centre (found above), not
    // through the centres of the cross-sections below it, which the jaw and a filled
    // mouth pull forward.
    let mut straight_head = false;
    if let Some((hp, hr)) = branch_pts.first_mut() {
        if !hp.is_empty() {
            hp.remove(0);
            hr.remove(0);
        }
        if let Some((skull, _)) = skull {
            let nearest = hp
                .iter()
                .enumerate()
                .min_by(|a, b| (*a.1 - skull).length().total_cmp(&(*b.1 - skull).length()))
                .map(|(i, _)| i);
            if let Some(j) = nearest {
                // Keep the points beyond the skull's centre, with it as the first.
                let r0 = hr[j];
                hp.drain(..=j);
                hr.drain(..=j);
                hp.insert(0, skull);
                hr.insert(0, r0);
                straight_head = true;
            }
        }
    }

    // Connection points on the torso by the angle rule (eqs. 3–7).
    let mut conn: Vec<usize> = Vec::new();
    for (k, (p, _)) in branch_pts.iter().enumerate() {
        if k == 0 {
            conn.push(torso_p.len() - 1);
            continue;
        }
        let q = p.first().copied().unwrap_or(torso_p[0]);
        let q2 = p.get(2).or(p.get(1)).copied().unwrap_or(q + Vec3::Y);
        conn.push(
            connection_point(q, q2, &torso_p, params.search_distance, params.search_step)
                .unwrap_or(0),
        );
    }

    // Bifurcation merging (Fig. 16): the arms' connection points, when close, become
    // one (the higher: the base of the neck); the legs' one (the pelvis). The head
    // continues the torso line, so its end is not merged with the arms'.
    for (a, b, upper) in [(1usize, 2usize, true), (3, 4, false)] {
        let target = if upper {
            conn[a].max(conn[b])
        } else {
            conn[a].min(conn[b])
        };
        if (torso_p[conn[a]] - torso_p[conn[b]]).length() <= params.merge_distance {
            conn[a] = target;
            conn[b] = target;
        }
    }
    // The head always leaves from the top of the torso and the legs from its bottom:
    // the torso line is trimmed to run between them.
    let neck_end = conn[0];
    let pelvis_end = conn[3].min(conn[4]);

    let mut chains: Vec<Chain> = Vec::new();
    let mut skull_node = None;
    for (k, (p, r)) in branch_pts.iter().enumerate() {
        let start = if k == 0 {
            neck_end
        } else if k >= 3 {
            pelvis_end
        } else {
            conn[k].max(pelvis_end)
        };
        let start_p = torso_p[start];
        let mut chain = vec![torso_nodes[start]];
        // Interpolation points between the main connection point and the branch's
        // connection point, each moved to its cross-section's centre (Table 2).
        if let Some(&q) = p.first() {
            let m = params.interpolation_points;
            let rad = r.first().copied().unwrap_or(params.band) * 2.0;
            // An arm's joining line leaves the arm along the arm's own axis (a curve,
            // not a chord): an arm held forward is joined through its shoulder, not
            // across the hollow in front of the armpit.
            let control = match p.get(3).or(p.last()) {
                Some(&far) if (1..=2).contains(&k) && far != q => {
                    q + (q - far).normalize_or_zero() * 0.5 * (q - start_p).length()
                }
                _ => start_p.lerp(q, 0.5),
            };
            for i in 1..=m {
                let t = i as f32 / (m + 1) as f32;
                let u = 1.0 - t;
                let qi = start_p * (u * u) + control * (2.0 * u * t) + q * (t * t);
                let dir = (control - start_p) * u + (q - control) * t;
                let c = if k == 0 && straight_head {
                    qi
                } else {
                    section_centre(grid, solid, qi, dir, params.band, rad.max(params.band))
                        .unwrap_or(qi)
                };
                chain.push(nodes.len());
                nodes.push(SkeletonNode {
                    position: c,
                    part: branches[k].part,
                    radius: rad * 0.5,
                });
            }
        }
        if k == 0 && straight_head && !p.is_empty() {
            skull_node = Some(nodes.len());
        }
        let mut line = centre_across(grid, solid, p, r, params.band);
        smooth(&mut line, params.smoothing);
        // A limb's last points lie in fingers and toes, thinner than two cells: where
        // no cell deep enough is near, they sit on the surface or between the fingers.
        // The chain ends before them; the tip (below) still reaches the end.
        let mut beyond = Vec::new();
        if k > 0 {
            let pulled =
                |q: Vec3| pull_inside(grid, depth, q, (params.band * 1.5).max(grid.size * 4.0));
            let deep = |q: Vec3| grid.cell_of(q).is_some_and(|c| depth[grid.index(c)] >= 1.5);
            while line.len() > 3 && line.last().is_some_and(|&q| !deep(pulled(q))) {
                if let Some(q) = line.pop() {
                    beyond.push(pulled(q));
                }
            }
            beyond.reverse();
        }
        for (pp, rr) in line.iter().zip(r) {
            chain.push(nodes.len());
            nodes.push(SkeletonNode {
                position: *pp,
                part: branches[k].part,
                radius: *rr,
            });
        }
        chains.push(Chain {
            part: branches[k].part,
            nodes: chain,
            beyond,
        });
    }
    let lo = pelvis_end.min(neck_end);
    let hi = pelvis_end.max(neck_end);
    let mut torso_chain: Vec<usize> = torso_nodes[lo..=hi].to_vec();
    if pelvis_end > neck_end {
        torso_chain.reverse();
    }
    let mut it = chains.into_iter();
    let mut next = || {
        it.next().unwrap_or(Chain {
            part: Part::Torso,
            nodes: vec![],
            beyond: vec![],
        })
    };
    let head = next();
    let arm0 = next();
    let arm1 = next();
    let leg0 = next();
    let leg1 = next();
    // The tips: from the chain's end, the farthest cell of the whole body (peeled
    // cells included) reachable ahead of it, moved half a cell out to the surface.
    let tip = |_: &RegionChain, chain: &Chain| -> Vec3 {
        let pts: Vec<Vec3> = chain
            .nodes
            .iter()
            .map(|&i| nodes[i].position)
            .chain(chain.beyond.iter().copied())
            .collect();
        let Some(&end) = pts.last() else {
            return Vec3::ZERO;
        };
        // The head's direction is its whole axis (neck to crown): its last layers
        // curve over the skull. A limb's is its last few points.
        let back = if chain.part == Part::Head {
            pts.len()
        } else {
            4
        };
        let before = pts
            .get(pts.len().saturating_sub(back))
            .copied()
            .unwrap_or(end);
        let dir = (end - before).normalize_or_zero();
        let far = farthest_ahead(grid, depth, end, dir, params.tip_reach);
        far + (far - end).normalize_or_zero() * grid.size * 0.5
    };
    let tips = [
        tip(branches[0], &head),
        tip(branches[1], &arm0),
        tip(branches[2], &arm1),
        tip(branches[3], &leg0),
        tip(branches[4], &leg1),
    ];
    let mut sk = CurveSkeleton {
        tips,
        skull: skull_node,
        nodes,
        edges: Vec::new(),
        torso: Chain {
            part: Part::Torso,
            nodes: torso_chain,
            beyond: vec![],
        },
        head,
        arms: [arm0, arm1],
        legs: [leg0, leg1],
    };
    // Skeleton point regularisation (§4.3): a point outside the body — between the
    // thighs at the crotch, across a shoulder, at a fingertip — moves to the nearest
    // place safely inside instead of being dropped, so the chains stay whole.
    // A branch's node is pulled into its own branch's regions (or cells of none), not
    // into another's: a raised arm pressed against the head is not pulled into it.
    let mut owner = vec![0u8; grid.len()];
    for (k, b) in branches.iter().enumerate() {
        for &r in &b.regions {
            for &c in &regions[r].cells {
                owner[c as usize] = k as u8 + 1;
            }
        }
    }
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
        n.position = pull_inside_where(
            grid,
            depth,
            n.position,
            (n.radius * 3.0).max(grid.size * 4.0),
            |c| b == 0 || owner[c] == 0 || owner[c] == b,
        );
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
    sk.rebuild_edges();
    sk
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

    #[test]
    fn connection_rule_prefers_the_branch_direction() {
        // A vertical torso line; a branch coming in from the right, rising toward x=0,y=1.
        let main: Vec<Vec3> = (0..11)
            .map(|i| Vec3::new(0.0, i as f32 * 0.1, 0.0))
            .collect();
        let q = Vec3::new(0.3, 0.7, 0.0);
        let q2 = Vec3::new(0.6, 0.4, 0.0);
        // Within the first range only y=0.7 is reachable: the nearest wins.
        assert_eq!(connection_point(q, q2, &main, 0.05, 0.05), Some(7));
        // With y = 0.6, 0.7, 0.8 in range, the one along the branch's extension wins.
        assert_eq!(connection_point(q, q2, &main, 0.35, 0.05), Some(8));
    }

    #[test]
    fn section_centre_of_a_cylinder() {
        let grid = Grid::covering(Vec3::splat(-1.0), Vec3::splat(1.0), 0.05);
        let solid: Vec<bool> = (0..grid.len())
            .map(|i| {
                let p = grid.centre(grid.cell(i));
                (p.x - 0.2).powi(2) + p.z.powi(2) < 0.3f32.powi(2)
            })
            .collect();
        let c = section_centre(&grid, &solid, Vec3::new(0.0, 0.1, 0.1), Vec3::Y, 0.1, 0.6).unwrap();
        assert!((c.x - 0.2).abs() < 0.03 && c.z.abs() < 0.03, "{c}");
    }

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
