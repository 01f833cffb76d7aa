//! The body as voxels in the body frame: surface occupancy from the points, a solid
//! fill, depth (distance to the outside) and geodesic distance inside the solid.
//!
//! This is the "grid" of the paper's grid growth (§4.2, Fig. 5), lifted to 3-D so that
//! one grid serves the horizontal slices and the adaptive ones alike.

use crate::geometry::MinDist;
use glam::{IVec3, Vec3};
use std::collections::BinaryHeap;

/// The 26 neighbour offsets with their lengths in voxels.
pub fn neighbours26() -> [(IVec3, f32); 26] {
    let mut out = [(IVec3::ZERO, 0.0f32); 26];
    let mut k = 0;
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                if dx == 0 && dy == 0 && dz == 0 {
                    continue;
                }
                let d = IVec3::new(dx, dy, dz);
                out[k] = (d, (d.length_squared() as f32).sqrt());
                k += 1;
            }
        }
    }
    out
}

/// A regular grid over the oriented bounding box; cell (x, y, z) covers
/// `origin + [x, x+1) * size` and so on.
#[derive(Clone, Debug)]
pub struct Grid {
    pub origin: Vec3,
    pub size: f32,
    pub dims: IVec3,
}

impl Grid {
    /// A grid covering `lo..hi` with cubic cells of `size`, one empty cell of margin.
    pub fn covering(lo: Vec3, hi: Vec3, size: f32) -> Grid {
        let origin = lo - Vec3::splat(size * 1.5);
        // Clamped before the conversion: a degenerate size must not overflow the dims.
        let cells = ((hi - origin) / size).ceil();
        let dims = cells.clamp(Vec3::ZERO, Vec3::splat(1e6)).as_ivec3() + IVec3::splat(2);
        Grid {
            origin,
            size,
            dims: dims.max(IVec3::ONE),
        }
    }
    pub fn len(&self) -> usize {
        (self.dims.x as usize) * (self.dims.y as usize) * (self.dims.z as usize)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn cell_of(&self, p: Vec3) -> Option<IVec3> {
        let c = (p - self.origin) / self.size;
        // Below zero is outside (NaN fails too), so truncation does what floor would, at
        // a fraction of its cost; the saturating cast puts infinities outside as well.
        if !(c.x >= 0.0 && c.y >= 0.0 && c.z >= 0.0) {
            return None;
        }
        let c = c.as_ivec3();
        self.contains(c).then_some(c)
    }
    pub fn contains(&self, c: IVec3) -> bool {
        c.x >= 0
            && c.y >= 0
            && c.z >= 0
            && c.x < self.dims.x
            && c.y < self.dims.y
            && c.z < self.dims.z
    }
    pub fn index(&self, c: IVec3) -> usize {
        (c.x as usize)
            + (self.dims.x as usize) * ((c.y as usize) + (self.dims.y as usize) * (c.z as usize))
    }
    pub fn cell(&self, i: usize) -> IVec3 {
        let nx = self.dims.x as usize;
        let ny = self.dims.y as usize;
        IVec3::new(
            (i % nx) as i32,
            ((i / nx) % ny) as i32,
            (i / (nx * ny)) as i32,
        )
    }
    pub fn centre(&self, c: IVec3) -> Vec3 {
        self.origin + (c.as_vec3() + Vec3::splat(0.5)) * self.size
    }
}

/// Marks the cells that hold at least one point.
pub fn occupancy(grid: &Grid, points: &[Vec3]) -> Vec<bool> {
    let mut occ = vec![false; grid.len()];
    for p in points {
        if let Some(c) = grid.cell_of(*p) {
            occ[grid.index(c)] = true;
        }
    }
    occ
}

/// Labels the 26-connected components of the set cells; returns (label per cell,
/// `u32::MAX` for unset cells, and the size of each component).
pub fn components(grid: &Grid, set: &[bool]) -> (Vec<u32>, Vec<usize>) {
    let nb = neighbours26();
    let mut label = vec![u32::MAX; set.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..set.len() {
        if !set[start] || label[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut n = 0usize;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            n += 1;
            let c = grid.cell(i);
            for (d, _) in nb.iter() {
                let m = c + *d;
                if grid.contains(m) {
                    let j = grid.index(m);
                    if set[j] && label[j] == u32::MAX {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(n);
    }
    (label, sizes)
}

/// Keeps the largest component, and any other at least `keep_fraction` of its size.
pub fn keep_large_components(grid: &Grid, set: &[bool], keep_fraction: f32) -> Vec<bool> {
    let (label, sizes) = components(grid, set);
    keep_large_labels(&label, &sizes, keep_fraction)
}

/// [`keep_large_components`] on components already labelled (see [`components`]).
pub fn keep_large_labels(label: &[u32], sizes: &[usize], keep_fraction: f32) -> Vec<bool> {
    let Some(&largest) = sizes.iter().max() else {
        return vec![false; label.len()];
    };
    let keep: Vec<bool> = sizes
        .iter()
        .map(|&s| s == largest || s as f32 >= keep_fraction * largest as f32)
        .collect();
    label
        .iter()
        .map(|&l| l != u32::MAX && keep[l as usize])
        .collect()
}

/// Fills the inside of a surface shell. A cell is inside when a surface cell lies
/// beyond it in at least `min_dirs` of the six axis directions: a scan's holes
/// (soles, armpits) open one or two directions, not five.
pub fn solid_fill(grid: &Grid, surface: &[bool], min_dirs: u8) -> Vec<bool> {
    use rayon::prelude::*;
    let (nx, ny, nz) = (
        grid.dims.x as usize,
        grid.dims.y as usize,
        grid.dims.z as usize,
    );
    if surface.len() != nx * ny * nz {
        return surface.to_vec();
    }
    // A surface cell lies beyond cell t of a line in the forward direction when t is at
    // or past the line's first surface cell, and backward when at or before its last:
    // the first and last of every line along each axis, found in one pass, say it all.
    let none = (u32::MAX, 0u32);
    let mut along_x = vec![none; ny * nz];
    let mut along_y = vec![none; nx * nz];
    let mut along_z = vec![none; nx * ny];
    let mark = |span: &mut (u32, u32), t: usize| {
        let t = t as u32 + 1; // 1-based: 0 is "no last".
        span.0 = span.0.min(t);
        span.1 = span.1.max(t);
    };
    for z in 0..nz {
        for y in 0..ny {
            let row = &surface[(z * ny + y) * nx..(z * ny + y + 1) * nx];
            for (x, _) in row.iter().enumerate().filter(|(_, &s)| s) {
                mark(&mut along_x[z * ny + y], x);
                mark(&mut along_y[z * nx + x], y);
                mark(&mut along_z[y * nx + x], z);
            }
        }
    }
    let dirs = |span: (u32, u32), t: usize| -> u8 {
        let t = t as u32 + 1;
        (t >= span.0) as u8 + (t <= span.1) as u8
    };
    let mut out = vec![false; surface.len()];
    out.par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(z, slab)| {
            for (y, row) in slab.chunks_mut(nx).enumerate() {
                let sx = along_x[z * ny + y];
                let base = (z * ny + y) * nx;
                for (x, o) in row.iter_mut().enumerate() {
                    let count =
                        dirs(sx, x) + dirs(along_y[z * nx + x], y) + dirs(along_z[y * nx + x], z);
                    *o = surface[base + x] || count >= min_dirs;
                }
            }
        });
    out
}

/// Joins pieces torn off the body by holes in a scan (a foot cut off at a torn ankle):
/// every component of at least `min_fraction` of the largest's size is bridged to the
/// largest through the shortest run of empty cells, if that run is at most `max_gap`
/// cells long. Returns the joined set; pieces farther away stay apart.
pub fn bridge_gaps(grid: &Grid, set: &[bool], max_gap: usize, min_fraction: f32) -> Vec<bool> {
    bridge_gaps_labelled(grid, set, max_gap, min_fraction).0
}

/// [`bridge_gaps`], also returning the components of the result (as [`components`]):
/// when nothing was bridged they are the input's, so they are not labelled twice.
pub fn bridge_gaps_labelled(
    grid: &Grid,
    set: &[bool],
    max_gap: usize,
    min_fraction: f32,
) -> (Vec<bool>, Vec<u32>, Vec<usize>) {
    let (label, sizes) = components(grid, set);
    let Some((main, &largest)) = sizes.iter().enumerate().max_by_key(|(_, s)| **s) else {
        return (set.to_vec(), label, sizes);
    };
    let nb = neighbours26();
    let mut out = set.to_vec();
    // The cells of each component, gathered in one pass.
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); sizes.len()];
    for (i, &l) in label.iter().enumerate() {
        // A piece a quarter of the body's size or more is another body, not a part.
        if l != u32::MAX
            && l as usize != main
            && sizes[l as usize] as f32 >= min_fraction * largest as f32
            && (sizes[l as usize] as f32) < 0.25 * largest as f32
        {
            cells[l as usize].push(i);
        }
    }
    if cells.iter().all(|c| c.is_empty()) {
        return (out, label, sizes);
    }
    // One breadth-first search out of the body through empty cells, up to `max_gap`
    // steps: each empty cell's step count and the cell it was reached from.
    let mut steps = vec![u32::MAX; set.len()];
    let mut from = vec![u32::MAX; set.len()];
    let mut frontier: Vec<usize> = (0..set.len())
        .filter(|&i| label[i] == main as u32)
        .collect();
    for step in 1..=max_gap as u32 {
        let mut next = Vec::new();
        for &i in &frontier {
            let c = grid.cell(i);
            for (d, _) in nb.iter() {
                let m = c + *d;
                if !grid.contains(m) {
                    continue;
                }
                let j = grid.index(m);
                if !set[j] && steps[j] == u32::MAX {
                    steps[j] = step;
                    from[j] = i as u32;
                    next.push(j);
                }
            }
        }
        frontier = next;
    }
    // Each piece is joined by the shortest of those runs that it touches.
    for piece in cells.iter().filter(|c| !c.is_empty()) {
        let mut best: Option<(u32, usize)> = None;
        for &i in piece {
            let c = grid.cell(i);
            for (d, _) in nb.iter() {
                let m = c + *d;
                if grid.contains(m) {
                    let j = grid.index(m);
                    if steps[j] != u32::MAX && best.is_none_or(|(s, _)| steps[j] < s) {
                        best = Some((steps[j], j));
                    }
                }
            }
        }
        let Some((_, mut k)) = best else { continue };
        // Walk back to the body, filling the bridge.
        while !set[k] {
            out[k] = true;
            k = from[k] as usize;
        }
    }
    if out == set {
        (out, label, sizes)
    } else {
        let (label, sizes) = components(grid, &out);
        (out, label, sizes)
    }
}

/// Shortest paths through the set cells (26-neighbourhood, Euclidean steps) from
/// the sources. Returns the distance in cell units (`f32::INFINITY` where
/// unreachable) and each cell's predecessor on its shortest path (`u32::MAX` for a
/// source or an unreached cell).
pub fn dijkstra(grid: &Grid, set: &[bool], sources: &[usize]) -> (Vec<f32>, Vec<u32>) {
    let nb = neighbours26();
    let mut dist = vec![f32::INFINITY; set.len()];
    let mut pred = vec![u32::MAX; set.len()];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        dist[s] = 0.0;
        heap.push(MinDist(0.0, s as u32));
    }
    while let Some(MinDist(d, i)) = heap.pop() {
        let i = i as usize;
        if d > dist[i] {
            continue;
        }
        let c = grid.cell(i);
        for (o, w) in nb.iter() {
            let m = c + *o;
            if !grid.contains(m) {
                continue;
            }
            let j = grid.index(m);
            if !set[j] {
                continue;
            }
            let nd = d + w;
            if nd < dist[j] {
                dist[j] = nd;
                pred[j] = i as u32;
                heap.push(MinDist(nd, j as u32));
            }
        }
    }
    (dist, pred)
}

/// How many of the 26 directions from cell `c` see out of the body: a ray stepping cell
/// by cell leaves the grid without meeting a `surface` cell. A cell deep in a closed
/// body sees out of none (a scan's holes open a few); a cell in the gap between an arm
/// and the torso, which the solid fill may close, sees out of many. A surface cell
/// sees out of none: it is on the body.
pub fn open_directions(grid: &Grid, surface: &[bool], c: IVec3) -> u32 {
    if surface.len() != grid.len() || !grid.contains(c) || surface[grid.index(c)] {
        return 0;
    }
    let blocked = |m: IVec3| grid.contains(m) && surface[grid.index(m)];
    neighbours26()
        .iter()
        .filter(|(d, _)| {
            // A diagonal step passes the corner between cells: it is blocked when any of
            // the cells it cuts across is surface, or a one-cell-thick shell would leak.
            let parts = [
                IVec3::new(d.x, 0, 0),
                IVec3::new(0, d.y, 0),
                IVec3::new(0, 0, d.z),
                IVec3::new(d.x, d.y, 0),
                IVec3::new(d.x, 0, d.z),
                IVec3::new(0, d.y, d.z),
            ];
            let mut m = c;
            while grid.contains(m + *d) {
                if blocked(m + *d) || parts.iter().any(|&p| p != IVec3::ZERO && blocked(m + p)) {
                    return false;
                }
                m += *d;
            }
            true
        })
        .count() as u32
}

/// Depth of every solid cell: its distance (in cells) to the nearest cell outside,
/// by a two-pass chamfer transform over the 26-neighbourhood (linear time).
pub fn depth(grid: &Grid, solid: &[bool]) -> Vec<f32> {
    let nb = neighbours26();
    let index_of = |d: IVec3| d.z * 9 + d.y * 3 + d.x; // raster order of an offset
    let (before, after): (Vec<_>, Vec<_>) = nb.iter().partition(|(d, _)| index_of(*d) < 0);
    let mut dist: Vec<f32> = solid
        .iter()
        .map(|&s| if s { f32::INFINITY } else { 0.0 })
        .collect();
    let pass =
        |dist: &mut Vec<f32>, offsets: &[&(IVec3, f32)], order: &mut dyn Iterator<Item = usize>| {
            for i in order {
                if dist[i] == 0.0 {
                    continue;
                }
                let c = grid.cell(i);
                let mut best = dist[i];
                for (d, w) in offsets {
                    let m = c + *d;
                    // Cells beyond the grid count as outside.
                    let v = if grid.contains(m) {
                        dist[grid.index(m)]
                    } else {
                        0.0
                    };
                    best = best.min(v + w);
                }
                dist[i] = best;
            }
        };
    pass(&mut dist, &before, &mut (0..solid.len()));
    pass(&mut dist, &after, &mut (0..solid.len()).rev());
    dist
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere_shell(r: f32, n: usize) -> Vec<Vec3> {
        // Fibonacci sphere
        (0..n)
            .map(|i| {
                let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
                let rr = (1.0 - y * y).sqrt();
                let phi = i as f32 * 2.399_963;
                Vec3::new(rr * phi.cos(), y, rr * phi.sin()) * r
            })
            .collect()
    }

    #[test]
    fn open_directions_inside_a_shell_and_beside_it() {
        let grid = Grid::covering(Vec3::splat(-1.0), Vec3::splat(1.0), 0.05);
        let surface = occupancy(&grid, &sphere_shell(0.6, 40_000));
        let centre = grid.cell_of(Vec3::ZERO).unwrap();
        assert_eq!(open_directions(&grid, &surface, centre), 0);
        // Beside the sphere, only the directions towards it are blocked.
        let beside = grid.cell_of(Vec3::new(0.85, 0.0, 0.0)).unwrap();
        let open = open_directions(&grid, &surface, beside);
        assert!((17..26).contains(&open), "{open}");
        let on = grid.cell_of(Vec3::new(0.6, 0.0, 0.0)).unwrap();
        assert!(surface[grid.index(on)]);
        assert_eq!(open_directions(&grid, &surface, on), 0);
    }

    #[test]
    fn fill_and_depth_of_a_sphere() {
        let pts = sphere_shell(1.0, 20000);
        let grid = Grid::covering(Vec3::splat(-1.0), Vec3::splat(1.0), 0.05);
        let surf = occupancy(&grid, &pts);
        let solid = solid_fill(&grid, &surf, 5);
        let n = solid.iter().filter(|&&s| s).count() as f32;
        let expected = 4.0 / 3.0 * std::f32::consts::PI / 0.05f32.powi(3);
        assert!((n / expected - 1.0).abs() < 0.12, "{n} vs {expected}");
        let dep = depth(&grid, &solid);
        let centre = grid.index(grid.cell_of(Vec3::ZERO).unwrap());
        assert!((dep[centre] * 0.05 - 1.0).abs() < 0.12, "{}", dep[centre]);
    }

    /// The fill by its definition: cell by cell, walk each of the six directions.
    fn solid_fill_by_walking(grid: &Grid, surface: &[bool], min_dirs: u8) -> Vec<bool> {
        let steps = [
            IVec3::X,
            IVec3::NEG_X,
            IVec3::Y,
            IVec3::NEG_Y,
            IVec3::Z,
            IVec3::NEG_Z,
        ];
        (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                let beyond = |d: IVec3| {
                    let mut p = c;
                    while grid.contains(p) {
                        if surface[grid.index(p)] {
                            return true;
                        }
                        p += d;
                    }
                    false
                };
                surface[i] || steps.iter().filter(|&&d| beyond(d)).count() >= min_dirs as usize
            })
            .collect()
    }

    #[test]
    fn solid_fill_matches_its_definition() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::new(13, 9, 7),
        };
        // A pseudo-random sparse shell: cells set by a fixed hash.
        for density in [3u32, 11, 40] {
            let surface: Vec<bool> = (0..grid.len() as u32)
                .map(|i| i.wrapping_mul(2_654_435_761).rotate_left(7) % 100 < density)
                .collect();
            for min_dirs in [1u8, 3, 5, 6] {
                assert_eq!(
                    solid_fill(&grid, &surface, min_dirs),
                    solid_fill_by_walking(&grid, &surface, min_dirs),
                    "density {density} min_dirs {min_dirs}"
                );
            }
        }
    }

    #[test]
    fn a_torn_off_piece_is_bridged_back_and_a_far_one_is_not() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::new(50, 3, 1),
        };
        let mut set = vec![false; grid.len()];
        for x in 0..20 {
            set[grid.index(IVec3::new(x, 1, 0))] = true; // the body
        }
        for x in 23..26 {
            set[grid.index(IVec3::new(x, 1, 0))] = true; // a piece 3 cells away
        }
        for x in 36..39 {
            set[grid.index(IVec3::new(x, 1, 0))] = true; // a piece 10 cells away
        }
        let joined = bridge_gaps(&grid, &set, 4, 0.1);
        let (_, sizes) = components(&grid, &joined);
        assert_eq!(sizes.len(), 2, "{sizes:?}");
        assert!(sizes.contains(&(20 + 3 + 3)), "{sizes:?}");
        // A piece half the body's size 3 cells away is another body: not joined.
        let mut two = vec![false; grid.len()];
        for x in (0..20).chain(23..33) {
            two[grid.index(IVec3::new(x, 1, 0))] = true;
        }
        let (_, sizes) = components(&grid, &bridge_gaps(&grid, &two, 4, 0.1));
        assert_eq!(sizes.len(), 2, "{sizes:?}");
    }

    #[test]
    fn geodesic_around_an_obstacle() {
        // A U-shaped set: distance from one arm tip to the other goes around.
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::new(10, 10, 1),
        };
        let mut set = vec![false; grid.len()];
        for y in 0..10 {
            set[grid.index(IVec3::new(0, y, 0))] = true;
            set[grid.index(IVec3::new(9, y, 0))] = true;
        }
        for x in 0..10 {
            set[grid.index(IVec3::new(x, 0, 0))] = true;
        }
        let (d, _) = dijkstra(&grid, &set, &[grid.index(IVec3::new(0, 9, 0))]);
        let far = d[grid.index(IVec3::new(9, 9, 0))];
        // 8 down, a diagonal step round each corner, 7 across, 8 up.
        let expected = 23.0 + 2.0 * 2f32.sqrt();
        assert!((far - expected).abs() < 1e-4, "{far}");
        let (lab, sizes) = components(&grid, &set);
        assert_eq!(sizes.len(), 1);
        assert_eq!(lab[grid.index(IVec3::new(5, 5, 0))], u32::MAX);
    }
}
