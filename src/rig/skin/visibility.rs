//! Which bone each point belongs to: the nearest bone it sees through the body's voxel
//! solid (and faces away from), then the tilted planes between a limb's root and its
//! parent. In: the geometry and the [`Bones`]; out: a [`Near`] per point.

use super::bones::{Bones, MAX_JOINTS};
use super::{bounds, positive};
use crate::geometry::Geometry;
use crate::skeleton::voxel::{self, Grid};
use glam::Vec3;

/// Nearest bones tried for visibility before falling back to the nearest one.
const VISIBILITY_TRIES: usize = 6;
/// A bone is only taken by a mesh vertex that faces away from it: the angle between the
/// vertex normal and the direction from the bone has a cosine of at least this. Where an
/// arm lies against the chest, the chest's vertices face away from the chest bones,
/// not from the arm.
const FACING: f32 = 0.85;

/// The body as a voxel solid, for visibility.
pub(super) struct Solid {
    grid: Grid,
    inside: Vec<bool>,
}

/// Largest visibility grid, in cells.
const MAX_CELLS: usize = 8_000_000;

impl Solid {
    pub(super) fn new(g: &Geometry, height: f32) -> Solid {
        let (lo, hi) = bounds(&g.positions);
        let extent = (hi - lo).max_element();
        let mut cell = height / 150.0;
        if !(cell.is_finite() && cell > 0.0) || cell < extent / 600.0 {
            cell = extent / 150.0;
        }
        if !(cell.is_finite() && cell > 0.0) {
            cell = 1.0;
        }
        let make_grid = |cell: &mut f32| loop {
            let grid = Grid::covering(lo, hi, *cell);
            if grid.len() <= MAX_CELLS {
                return grid;
            }
            *cell *= 1.25;
        };
        let mut grid = make_grid(&mut cell);
        let mut surface = voxel::occupancy(&grid, &g.positions);
        if g.is_mesh() {
            rasterize(&grid, g, &mut surface);
        } else {
            // A cloud fills its surface cells only if it is dense enough for them: a few
            // points a cell. Coarser cells otherwise.
            for _ in 0..4 {
                let occupied = surface.iter().filter(|&&s| s).count().max(1);
                if g.positions.len() as f32 / occupied as f32 >= 3.0 {
                    break;
                }
                cell *= 1.4;
                grid = make_grid(&mut cell);
                surface = voxel::occupancy(&grid, &g.positions);
            }
        }
        let inside = voxel::solid_fill(&grid, &surface, 5);
        Solid { grid, inside }
    }

    fn contains(&self, p: Vec3) -> bool {
        self.grid
            .cell_of(p)
            .is_some_and(|c| self.inside[self.grid.index(c)])
    }

    /// Whether the segment a–b stays in the body (its ends are not tested).
    fn sees(&self, a: Vec3, b: Vec3) -> bool {
        let len = (b - a).length();
        let n = ((len / self.grid.size).ceil() as usize).clamp(2, 64);
        (1..n).all(|k| self.contains(a.lerp(b, k as f32 / n as f32)))
    }
}

/// Marks the cells that a mesh's large triangles pass through (small ones are covered by
/// their vertices).
fn rasterize(grid: &Grid, g: &Geometry, surface: &mut [bool]) {
    let n = g.positions.len();
    for t in &g.triangles {
        if t.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let [a, b, c] = t.map(|i| g.positions[i as usize]);
        let longest = (b - a).length().max((c - b).length()).max((a - c).length());
        if !positive(longest - 0.7 * grid.size) {
            continue;
        }
        let steps = ((longest / (0.5 * grid.size)).ceil() as usize).clamp(1, 256);
        for i in 0..=steps {
            for j in 0..=steps - i {
                let (u, v) = (i as f32 / steps as f32, j as f32 / steps as f32);
                if let Some(cell) = grid.cell_of(a + (b - a) * u + (c - a) * v) {
                    surface[grid.index(cell)] = true;
                }
            }
        }
    }
}

/// A point's nearest visible bone.
#[derive(Clone, Copy, Debug)]
pub(super) struct Near {
    pub(super) bone: u16,
    pub(super) dist: f32,
    pub(super) visible: bool,
}

/// Clouds with more points than this take their bone territories cell by cell.
pub(super) const DENSE_CLOUD: usize = 300_000;

/// The territory of every point of a dense cloud (no normals), taken once per cell of the
/// visibility grid at the mean of the cell's points: the visibility test already works
/// at that resolution, and a cell holds dozens of points of a million-point cloud.
/// Points outside the grid are taken one by one.
pub(super) fn cell_territories(points: &[Vec3], bones: &Bones, solid: &Solid) -> Vec<Near> {
    use rayon::prelude::*;
    let grid = &solid.grid;
    let cell: Vec<u32> = points
        .par_iter()
        .map(|p| grid.cell_of(*p).map_or(u32::MAX, |c| grid.index(c) as u32))
        .collect();
    // Each occupied cell's slot, and the sum and count of its points.
    let mut slot = vec![u32::MAX; grid.len()];
    let mut sums: Vec<(Vec3, u32)> = Vec::new();
    for (&c, p) in cell.iter().zip(points) {
        if c == u32::MAX {
            continue;
        }
        let s = &mut slot[c as usize];
        if *s == u32::MAX {
            *s = sums.len() as u32;
            sums.push((Vec3::ZERO, 0));
        }
        let entry = &mut sums[*s as usize];
        entry.0 += *p;
        entry.1 += 1;
    }
    let per_cell: Vec<Near> = sums
        .par_iter()
        .map(|&(sum, count)| nearest_visible(sum / count as f32, Vec3::ZERO, bones, solid))
        .collect();
    points
        .par_iter()
        .zip(&cell)
        .map(|(p, &c)| match c {
            u32::MAX => nearest_visible(*p, Vec3::ZERO, bones, solid),
            c => per_cell[slot[c as usize] as usize],
        })
        .collect()
}

/// The bone whose territory a point at `p` (with outward `normal`, or zero when
/// unknown) belongs to: the nearest one that it sees and faces away from (or failing
/// that, sees), then the tilted planes between limb roots and their parents.
pub(super) fn nearest_visible(p: Vec3, normal: Vec3, bones: &Bones, solid: &Solid) -> Near {
    let mut near = nearest_visible_bone(p, normal, bones, solid);
    for cut in &bones.cuts {
        if near.bone == cut.proximal || near.bone == cut.distal {
            let bone = if (p - cut.point).dot(cut.normal) > 0.0 {
                cut.distal
            } else {
                cut.proximal
            };
            if bone != near.bone {
                near.bone = bone;
                near.dist = bones.shapes[bone as usize].closest(p).0;
            }
        }
    }
    near
}

fn nearest_visible_bone(p: Vec3, normal: Vec3, bones: &Bones, solid: &Solid) -> Near {
    let mut near = Nearest::new(p, bones);
    let tries = bones.len().min(VISIBILITY_TRIES);
    let faces = |q: Vec3| normal == Vec3::ZERO || (p - q).dot(normal) >= FACING * (p - q).length();
    // Whether the k-th nearest bone is seen, kept for the second pass.
    let mut seen = [None; VISIBILITY_TRIES];
    let mut first = None;
    for (k, seen) in seen.iter_mut().enumerate().take(tries) {
        let j = near.nth(k);
        let q = near.dist[j].1;
        if faces(q) {
            let sees = solid.sees(p, q);
            *seen = Some(sees);
            if sees {
                first = Some(j);
                break;
            }
        }
    }
    if first.is_none() {
        first = (0..tries).find_map(|k| {
            let j = near.nth(k);
            let sees = seen[k].unwrap_or_else(|| solid.sees(p, near.dist[j].1));
            sees.then_some(j)
        });
    }
    let j0 = near.nth(0);
    let d0 = near.dist[j0].0;
    if let Some(j) = first {
        // Fingers, toes and ears are thinner than the voxels: an extremity's bone that
        // is nearest still wins over a visible bone of its own chain.
        let j = if bones.thin[j0] && bones.part[j0] == bones.part[j] {
            j0
        } else {
            j
        };
        return Near {
            bone: j as u16,
            dist: near.dist[j].0,
            visible: true,
        };
    }
    Near {
        bone: j0 as u16,
        dist: d0,
        visible: false,
    }
}

/// The bones by distance from a point, nearest first (ties by index), picked one at a
/// time: most points see their nearest bone, so sorting all of them would be wasted.
struct Nearest {
    /// Per bone: distance (NaN as infinite) and nearest point.
    dist: [(f32, Vec3); MAX_JOINTS],
    m: usize,
    order: [usize; VISIBILITY_TRIES],
    picked: usize,
    taken: u64,
}

impl Nearest {
    fn new(p: Vec3, bones: &Bones) -> Nearest {
        let mut dist = [(f32::INFINITY, Vec3::ZERO); MAX_JOINTS];
        for (d, shape) in dist.iter_mut().zip(&bones.shapes) {
            let (l, q) = shape.closest(p);
            *d = (if l.is_nan() { f32::INFINITY } else { l }, q);
        }
        Nearest {
            dist,
            m: bones.len().min(MAX_JOINTS),
            order: [0; VISIBILITY_TRIES],
            picked: 0,
            taken: 0,
        }
    }

    /// The k-th nearest bone (k < [`VISIBILITY_TRIES`] and k < the number of bones).
    fn nth(&mut self, k: usize) -> usize {
        while self.picked <= k {
            let mut best = usize::MAX;
            for j in (0..self.m).filter(|&j| self.taken & (1 << j) == 0) {
                if best == usize::MAX || self.dist[j].0.total_cmp(&self.dist[best].0).is_lt() {
                    best = j;
                }
            }
            self.taken |= 1 << best;
            self.order[self.picked] = best;
            self.picked += 1;
        }
        self.order[k]
    }
}
