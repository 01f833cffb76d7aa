//! Horizontal slicing and the projected regions (§4.2, eq. 2, Fig. 5 and 7): the
//! normalised points cut into m_layerTotal slices of thickness h along y, each slice
//! projected onto its middle plane, split into regions by grid growth on a grid of
//! size μ, each region's centre its L1 median and its area the strip sum S.

use crate::skeleton::regions::l1_median;
use glam::{Vec2, Vec3, Vec3Swizzles};
use std::collections::HashMap;

/// One region of one slice's projection.
#[derive(Clone, Debug)]
pub struct ProjectedRegion {
    /// The slice (layer) index, counted from the bottom.
    pub layer: usize,
    /// Indices of the region's points.
    pub points: Vec<u32>,
    /// The L1 median of the projected points: the skeleton point of the region.
    pub centre: Vec3,
    /// Area S by the strips of width μ (the paper's formula).
    pub area: f32,
    /// The outline C of the region's projection: oriented edges (x, z), counter-clockwise
    /// around what the region encloses (its cells and the holes inside them).
    pub outline: Vec<[Vec2; 2]>,
}

impl ProjectedRegion {
    /// Radius of a disc of the region's area.
    pub fn radius(&self) -> f32 {
        (self.area.max(0.0) / std::f32::consts::PI).sqrt()
    }
}

/// Eq. 2: h = (y_max − y_min) / m_layerTotal.
pub fn thickness(y_min: f32, y_max: f32, layer_total: usize) -> f32 {
    (y_max - y_min) / layer_total.max(1) as f32
}

/// The slice of each point: ⌊(y − y_min) / h⌋, the top point in the last slice.
pub fn slice_of_points(local: &[Vec3], y_min: f32, h: f32, layer_total: usize) -> Vec<u32> {
    let last = layer_total.max(1) - 1;
    local
        .iter()
        .map(|p| {
            let k = ((p.y - y_min) / h.max(f32::MIN_POSITIVE)).floor();
            (k.max(0.0) as usize).min(last) as u32
        })
        .collect()
}

/// The regions of every slice, bottom-up; within a slice in the order of their
/// lowest grid cell. `mu` is the grid size μ; `y_min` and `h` place each slice's middle
/// plane.
pub fn projected_regions(
    local: &[Vec3],
    slice_of: &[u32],
    layer_total: usize,
    y_min: f32,
    h: f32,
    mu: f32,
) -> Vec<ProjectedRegion> {
    let mut by_slice: Vec<Vec<u32>> = vec![Vec::new(); layer_total.max(1)];
    for (i, &s) in slice_of.iter().enumerate() {
        by_slice[s as usize].push(i as u32);
    }
    let (lo, _) = bounds_xz(local);
    let mut regions = Vec::new();
    for (layer, members) in by_slice.iter().enumerate() {
        let middle = y_min + (layer as f32 + 0.5) * h;
        for (cells, points) in grid_growth(local, members, lo, mu) {
            let projected: Vec<Vec3> = points
                .iter()
                .map(|&i| {
                    let p = local[i as usize];
                    Vec3::new(p.x, middle, p.z)
                })
                .collect();
            regions.push(ProjectedRegion {
                layer,
                centre: l1_median(&projected),
                area: strip_area(&projected, mu),
                outline: outline(&cells, lo, mu),
                points,
            });
        }
    }
    regions
}

fn bounds_xz(local: &[Vec3]) -> (Vec2, Vec2) {
    local.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p.xz()), hi.max(p.xz())),
    )
}

/// One region of grid growth: its cells and its points.
type Component = (Vec<(i32, i32)>, Vec<u32>);

/// Grid growth: the points' cells (side `mu` from `lo`, in x and z) grouped into
/// 8-connected components. Returns each component's cells and points, in the order of
/// their smallest cell.
fn grid_growth(local: &[Vec3], members: &[u32], lo: Vec2, mu: f32) -> Vec<Component> {
    let mut cells: HashMap<(i32, i32), Vec<u32>> = HashMap::new();
    for &i in members {
        let q = (local[i as usize].xz() - lo) / mu;
        cells
            .entry((q.x.floor() as i32, q.y.floor() as i32))
            .or_default()
            .push(i);
    }
    let mut keys: Vec<(i32, i32)> = cells.keys().copied().collect();
    keys.sort_unstable();
    let mut seen: HashMap<(i32, i32), bool> = HashMap::new();
    let mut out = Vec::new();
    for &start in &keys {
        if seen.contains_key(&start) {
            continue;
        }
        seen.insert(start, true);
        let (mut stack, mut comp) = (vec![start], Vec::new());
        while let Some(c) = stack.pop() {
            comp.push(c);
            for dx in -1..=1 {
                for dz in -1..=1 {
                    let n = (c.0 + dx, c.1 + dz);
                    if cells.contains_key(&n) && !seen.contains_key(&n) {
                        seen.insert(n, true);
                        stack.push(n);
                    }
                }
            }
        }
        comp.sort_unstable();
        let mut pts: Vec<u32> = comp.iter().flat_map(|c| cells[c].iter().copied()).collect();
        pts.sort_unstable();
        out.push((comp, pts));
    }
    out
}

/// The paper's area of a projection: strips of width μ across X, each adding
/// μ × (mean z of its points in the rectangle's upper half − mean z of those in the
/// lower half); a strip with an empty half adds nothing.
pub fn strip_area(points: &[Vec3], mu: f32) -> f32 {
    if points.is_empty() || mu <= 0.0 {
        return 0.0;
    }
    let x_min = points.iter().map(|p| p.x).fold(f32::INFINITY, f32::min);
    let x_max = points.iter().map(|p| p.x).fold(f32::NEG_INFINITY, f32::max);
    let k = (((x_max - x_min) / mu).ceil() as usize).max(1);
    let mut strips: Vec<Vec<f32>> = vec![Vec::new(); k];
    for p in points {
        let s = (((p.x - x_min) / mu) as usize).min(k - 1);
        strips[s].push(p.z);
    }
    strips
        .iter()
        .map(|zs| {
            let (lo, hi) = zs
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &z| {
                    (a.min(z), b.max(z))
                });
            let mid = 0.5 * (lo + hi);
            let (mut up, mut n1, mut down, mut n2) = (0.0f32, 0usize, 0.0f32, 0usize);
            for &z in zs {
                if z > mid {
                    up += z;
                    n1 += 1;
                } else {
                    down += z;
                    n2 += 1;
                }
            }
            if n1 == 0 || n2 == 0 {
                0.0
            } else {
                mu * (up / n1 as f32 - down / n2 as f32)
            }
        })
        .sum()
}

/// The outline of a set of grid cells: the edges between the cells (with the holes
/// they enclose) and the outside, oriented counter-clockwise in (x, z).
fn outline(cells: &[(i32, i32)], lo: Vec2, mu: f32) -> Vec<[Vec2; 2]> {
    let (x0, z0) = cells
        .iter()
        .fold((i32::MAX, i32::MAX), |(a, b), c| (a.min(c.0), b.min(c.1)));
    let (x1, z1) = cells
        .iter()
        .fold((i32::MIN, i32::MIN), |(a, b), c| (a.max(c.0), b.max(c.1)));
    // A bitmap with a one-cell margin; the outside is what a 4-connected fill from
    // its border reaches.
    let (w, d) = ((x1 - x0 + 3) as usize, (z1 - z0 + 3) as usize);
    let at = |x: i32, z: i32| (x - x0 + 1) as usize + (z - z0 + 1) as usize * w;
    let mut filled = vec![false; w * d];
    for &(x, z) in cells {
        filled[at(x, z)] = true;
    }
    let mut outside = vec![false; w * d];
    let mut stack = vec![0usize];
    outside[0] = true;
    while let Some(i) = stack.pop() {
        let (x, z) = ((i % w) as i64, (i / w) as i64);
        for (dx, dz) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (nx, nz) = (x + dx, z + dz);
            if nx < 0 || nz < 0 || nx >= w as i64 || nz >= d as i64 {
                continue;
            }
            let j = nx as usize + nz as usize * w;
            if !filled[j] && !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        }
    }
    let corner = |x: i32, z: i32| lo + Vec2::new(x as f32, z as f32) * mu;
    let mut edges = Vec::new();
    for z in z0..=z1 {
        for x in x0..=x1 {
            if outside[at(x, z)] {
                continue;
            }
            if outside[at(x, z - 1)] {
                edges.push([corner(x, z), corner(x + 1, z)]);
            }
            if outside[at(x + 1, z)] {
                edges.push([corner(x + 1, z), corner(x + 1, z + 1)]);
            }
            if outside[at(x, z + 1)] {
                edges.push([corner(x + 1, z + 1), corner(x, z + 1)]);
            }
            if outside[at(x - 1, z)] {
                edges.push([corner(x, z + 1), corner(x, z)]);
            }
        }
    }
    edges
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a ring of radius `r` about (cx, cz) at height y.
    fn ring(cx: f32, cz: f32, r: f32, y: f32, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * std::f32::consts::TAU;
                Vec3::new(cx + r * a.cos(), y, cz + r * a.sin())
            })
            .collect()
    }

    #[test]
    fn three_rings_in_a_slice_are_three_regions_with_their_centres_and_areas() {
        let mut pts = ring(0.0, 0.0, 0.15, 0.5, 400);
        pts.extend(ring(0.4, 0.0, 0.04, 0.5, 120));
        pts.extend(ring(-0.4, 0.0, 0.04, 0.5, 120));
        let layer = vec![0u32; pts.len()];
        let regions = projected_regions(&pts, &layer, 1, 0.45, 0.1, 0.01);
        assert_eq!(regions.len(), 3);
        let torso = regions
            .iter()
            .max_by(|a, b| a.area.total_cmp(&b.area))
            .unwrap();
        assert!(torso.centre.xz().length() < 0.01, "{}", torso.centre);
        // The strips measure a ring's projection as its disc (within a strip's width).
        let disc = std::f32::consts::PI * 0.15 * 0.15;
        assert!(
            (torso.area - disc).abs() < 0.1 * disc,
            "{} vs {disc}",
            torso.area
        );
        assert!((torso.centre.y - 0.5).abs() < 1e-6, "on the middle plane");
    }

    #[test]
    fn eq_2_and_the_slice_of_each_point() {
        let h = thickness(0.0, 1.8, 30);
        assert!((h - 0.06).abs() < 1e-6);
        let pts = [0.0, 0.059, 0.061, 1.8].map(|y| Vec3::new(0.0, y, 0.0));
        assert_eq!(slice_of_points(&pts, 0.0, h, 30), vec![0, 0, 1, 29]);
    }
}
