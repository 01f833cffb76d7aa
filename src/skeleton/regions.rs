//! Regions of each layer (§4.2, Fig. 5): grid growth splits a layer into connected
//! regions; each region's centre is its L1 median, a skeleton candidate, and its
//! cross-section area tells the torso "M" from the limbs "N".

use crate::skeleton::slice::Layers;
use crate::skeleton::voxel::{neighbours26, Grid};
use glam::Vec3;

/// One connected region of one layer.
#[derive(Clone, Debug)]
pub struct Region {
    /// Layer index.
    pub layer: u32,
    /// The solid cells of the region.
    pub cells: Vec<u32>,
    /// L1 median of the cell centres: the skeleton candidate point.
    pub centre: Vec3,
    /// Cross-section area: region volume over layer thickness.
    pub area: f32,
    /// Smallest height (geodesic distance) among the region's cells.
    pub min_height: f32,
    /// The cell with the smallest height.
    pub entry_cell: u32,
    /// The adjacent region of the previous layer it grows from (geodesic slicing).
    pub parent: Option<usize>,
}

impl Region {
    /// Radius of a disc with the region's area.
    pub fn radius(&self) -> f32 {
        (self.area / std::f32::consts::PI).sqrt()
    }
}

/// Grid growth: the 26-connected components of cells that share a layer. Returns the
/// regions and the region index of every cell (`u32::MAX` outside).
pub fn grow_regions(grid: &Grid, layers: &Layers) -> (Vec<Region>, Vec<u32>) {
    let nb = neighbours26();
    let mut region_of = vec![u32::MAX; layers.layer.len()];
    let mut regions = Vec::new();
    let mut stack = Vec::new();
    let cell_volume = grid.size * grid.size * grid.size;
    let mut pts: Vec<Vec3> = Vec::new();
    for start in 0..layers.layer.len() {
        let l = layers.layer[start];
        if l == u32::MAX || region_of[start] != u32::MAX {
            continue;
        }
        let id = regions.len() as u32;
        region_of[start] = id;
        stack.push(start);
        let mut cells = Vec::new();
        while let Some(i) = stack.pop() {
            cells.push(i as u32);
            let c = grid.cell(i);
            for (d, _) in nb.iter() {
                let m = c + *d;
                if grid.contains(m) {
                    let j = grid.index(m);
                    if layers.layer[j] == l && region_of[j] == u32::MAX {
                        region_of[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        pts.clear();
        pts.extend(cells.iter().map(|&i| grid.centre(grid.cell(i as usize))));
        let (mut min_height, mut entry_cell) = (f32::INFINITY, cells[0]);
        for &i in &cells {
            if layers.height[i as usize] < min_height {
                min_height = layers.height[i as usize];
                entry_cell = i;
            }
        }
        regions.push(Region {
            layer: l,
            area: cells.len() as f32 * cell_volume / layers.thickness,
            centre: l1_median(&pts),
            cells,
            min_height,
            entry_cell,
            parent: None,
        });
    }
    // Each region grows from the region that holds the predecessor of its entry cell:
    // the geodesic tree of the cells becomes a tree of regions.
    for (r, region) in regions.iter_mut().enumerate() {
        let p = layers.pred[region.entry_cell as usize];
        if p != u32::MAX {
            let pr = region_of[p as usize];
            if pr != u32::MAX && pr as usize != r {
                region.parent = Some(pr as usize);
            }
        }
    }
    (regions, region_of)
}

/// The cells next to cell `i` (26-neighbourhood) that lie in a region, each with its
/// region: where regions touch.
pub fn neighbour_regions<'a>(
    grid: &'a Grid,
    region_of: &'a [u32],
    i: usize,
) -> impl Iterator<Item = (usize, usize)> + 'a {
    let c = grid.cell(i);
    neighbours26().into_iter().filter_map(move |(d, _)| {
        let m = c + d;
        if !grid.contains(m) {
            return None;
        }
        let j = grid.index(m);
        let r = region_of[j];
        (r != u32::MAX).then_some((j, r as usize))
    })
}

/// Hand-built region trees for the tests of the stages that read them.
#[cfg(test)]
pub(crate) mod fixture {
    use super::Region;
    use crate::skeleton::voxel::Grid;
    use glam::{IVec3, Vec3};

    /// A tree of one root region, a single cell at `cell` of the given `area`.
    pub fn root(grid: &Grid, region_of: &mut [u32], cell: IVec3, area: f32) -> Vec<Region> {
        let i = grid.index(cell);
        region_of[i] = 0;
        vec![Region {
            layer: 0,
            cells: vec![i as u32],
            centre: Vec3::ZERO,
            area,
            min_height: 0.0,
            entry_cell: i as u32,
            parent: None,
        }]
    }

    /// Regions of one cell each along `cells` (each with its area), chained from
    /// `parent` a layer and a unit of height apart; returns the last.
    pub fn chain(
        grid: &Grid,
        regions: &mut Vec<Region>,
        region_of: &mut [u32],
        parent: usize,
        cells: &[(IVec3, f32)],
    ) -> usize {
        let mut p = parent;
        for &(c, area) in cells {
            let i = grid.index(c);
            regions.push(Region {
                layer: regions[p].layer + 1,
                cells: vec![i as u32],
                centre: grid.centre(c),
                area,
                min_height: regions[p].min_height + 1.0,
                entry_cell: i as u32,
                parent: Some(p),
            });
            p = regions.len() - 1;
            region_of[i] = p as u32;
        }
        p
    }
}

/// The L1 median (spatial median) by Weiszfeld's iteration, started at the mean: the
/// point minimising the sum of distances, robust to outliers and uneven density.
pub fn l1_median(points: &[Vec3]) -> Vec3 {
    if points.is_empty() {
        return Vec3::ZERO;
    }
    let mut m = points.iter().copied().sum::<Vec3>() / points.len() as f32;
    let spread = points.iter().map(|p| (*p - m).length()).sum::<f32>() / points.len() as f32;
    let eps = (spread * 1e-4).max(1e-12);
    for _ in 0..50 {
        let mut num = Vec3::ZERO;
        let mut den = 0.0f32;
        for p in points {
            let d = (*p - m).length().max(eps);
            num += *p / d;
            den += 1.0 / d;
        }
        let next = num / den;
        let moved = (next - m).length();
        m = next;
        if moved < eps {
            break;
        }
    }
    m
}

/// Non-zero winding number rule (§4.3): the number of times the closed polygon winds
/// around `p`; zero means `p` lies outside.
pub fn winding_number(p: glam::Vec2, polygon: &[glam::Vec2]) -> i32 {
    let n = polygon.len();
    winding_of_edges(p, (0..n).map(|k| [polygon[k], polygon[(k + 1) % n]]))
}

/// The winding number around `p` of the closed curve made of the oriented `edges`, in
/// any order: +1 for each edge crossing the ray from `p` towards +x from right to left
/// (counter-clockwise), −1 for each crossing it the other way.
pub fn winding_of_edges(p: glam::Vec2, edges: impl IntoIterator<Item = [glam::Vec2; 2]>) -> i32 {
    let mut wn = 0;
    for [a, b] in edges {
        let side = (b - a).perp_dot(p - a);
        if a.y <= p.y {
            if b.y > p.y && side > 0.0 {
                wn += 1;
            }
        } else if b.y <= p.y && side < 0.0 {
            wn -= 1;
        }
    }
    wn
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn l1_median_ignores_outliers() {
        let mut pts: Vec<Vec3> = (0..100)
            .map(|i| Vec3::new((i % 10) as f32, (i / 10) as f32, 0.0) * 0.1)
            .collect();
        pts.push(Vec3::new(100.0, 100.0, 0.0));
        let m = l1_median(&pts);
        assert!((m - Vec3::new(0.45, 0.45, 0.0)).length() < 0.05, "{m}");
    }

    #[test]
    fn winding_number_inside_outside() {
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        assert_eq!(winding_number(Vec2::new(0.5, 0.5), &square), 1);
        assert_eq!(winding_number(Vec2::new(1.5, 0.5), &square), 0);
        let cw: Vec<Vec2> = square.iter().rev().copied().collect();
        assert_eq!(winding_number(Vec2::new(0.5, 0.5), &cw), -1);
        // A C shape: its mean lies outside.
        let c = [
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(3.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 2.0),
            Vec2::new(3.0, 2.0),
            Vec2::new(3.0, 3.0),
            Vec2::new(0.0, 3.0),
        ];
        assert_eq!(winding_number(Vec2::new(2.0, 1.5), &c), 0);
        assert_eq!(winding_number(Vec2::new(0.5, 1.5), &c), 1);
    }
}
