//! Skeleton centralisation (§4.4, Table 2): points moved to the centre of the body's
//! cross-section through them. In: a point and a direction, or a line; out: the
//! section's cells, its centre, the centred line. The torso line is made of such
//! interpolation points, and so is each branch's joining line to it.

use super::candidates::Candidates;
use super::{Body, RefineParams};
use crate::skeleton::graph::RegionChain;
use crate::skeleton::regions::l1_median;
use crate::skeleton::voxel::Grid;
use glam::{IVec3, Vec3};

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

/// `passes` rounds of Laplacian smoothing; the ends stay.
pub(super) fn smooth(points: &mut [Vec3], passes: usize) {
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

/// The torso line (the main part "M") from the pelvis to the neck: interpolation points
/// from a layer above the pelvis, each but the last (the neck) centred in the torso's
/// cross-section (Table 2), then smoothed; and the torso's radius (its regions' median).
pub(super) fn torso_line(
    body: &Body,
    params: &RefineParams,
    torso: &RegionChain,
    pelvis: Vec3,
    neck: Vec3,
) -> (Vec<Vec3>, f32) {
    let (grid, solid) = (body.grid, body.solid);
    let axis = neck - pelvis;
    let dir = axis.normalize_or(Vec3::Y);
    let mut torso_radii: Vec<f32> = torso
        .regions
        .iter()
        .map(|&r| body.regions[r].radius())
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
    (torso_p, torso_radius)
}

/// The joining line from the torso's connection point `start` to the branch's own (its
/// first candidate): interpolation points, each moved to its cross-section's centre
/// (Table 2) unless `straight`; and the radius of their nodes. `None` when the branch
/// has no candidates. `arm`: the line leaves along the branch's own axis.
pub(super) fn joining_line(
    body: &Body,
    params: &RefineParams,
    start: Vec3,
    branch: &Candidates,
    arm: bool,
    straight: bool,
) -> Option<(Vec<Vec3>, f32)> {
    let (p, r) = (&branch.points, &branch.radii);
    let &q = p.first()?;
    let m = params.interpolation_points;
    let rad = r.first().copied().unwrap_or(params.band) * 2.0;
    // An arm's joining line leaves the arm along the arm's own axis (a curve,
    // not a chord): an arm held forward is joined through its shoulder, not
    // across the hollow in front of the armpit.
    let control = match p.get(3).or(p.last()) {
        Some(&far) if arm && far != q => {
            q + (q - far).normalize_or_zero() * 0.5 * (q - start).length()
        }
        _ => start.lerp(q, 0.5),
    };
    let line = (1..=m)
        .map(|i| {
            let t = i as f32 / (m + 1) as f32;
            let u = 1.0 - t;
            let qi = start * (u * u) + control * (2.0 * u * t) + q * (t * t);
            let dir = (control - start) * u + (q - control) * t;
            if straight {
                qi
            } else {
                section_centre(
                    body.grid,
                    body.solid,
                    qi,
                    dir,
                    params.band,
                    rad.max(params.band),
                )
                .unwrap_or(qi)
            }
        })
        .collect();
    Some((line, rad * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
