//! Clearance (beyond the paper, after §4.4's refinement): a chain's straight edge that
//! leaves the body by less than a cell — an arm's joining line through the armpit's
//! hollow, a leg's across a crouch's crotch — bends back inside. The voxel solid cannot
//! see these: its fill closes hollows a few cells wide, so the edge's cells are all
//! "inside". The points can, to a fraction of a cell, by ray parity: a ray from a point
//! inside crosses the surface an odd number of times before it reaches the air, a ray
//! from a hollow an even number (out by its mouth, or through a limb and out). A
//! crossing is a run of the ray within a few millimetres of the points, and rays march
//! by the distance to the nearest point, so they cannot step over the skin.
//!
//! A node outside moves to the nearest place inside; an edge with a sample outside
//! bends through a node put across it, the nearest place inside by half a cell.
//!
//! In: the skeleton, the points bucketed by the grid's cells ([`PointCells`]) and the
//! solid. Out: the skeleton with nodes moved or added where it left the surface.

use crate::skeleton::graph::{Chain, CurveSkeleton, SkeletonNode};
use crate::skeleton::voxel::{neighbours26, Grid};
use glam::{IVec3, Vec3};

/// The points in the grid's cells (compressed rows: the points of cell `c` are
/// `ids[start[c]..start[c + 1]]`), for nearest-point distances without a tree.
pub struct PointCells<'a> {
    grid: &'a Grid,
    points: &'a [Vec3],
    start: Vec<u32>,
    ids: Vec<u32>,
    /// Per cell, its Chebyshev distance (in cells, at most [`RING_MAX`]) to a cell with
    /// points.
    ring: Vec<u8>,
}

/// Rings are counted up to this many cells (farther cells hold this value).
const RING_MAX: u8 = 3;

/// Every cell's Chebyshev distance to the nearest cell holding points (`start` as in
/// [`PointCells`]), up to [`RING_MAX`]: the cells within k are those within k - 1,
/// grown by one cell along each axis in turn (a cube's growth is separable).
fn rings(grid: &Grid, start: &[u32]) -> Vec<u8> {
    let n = grid.len();
    let mut ring: Vec<u8> = (0..n)
        .map(|i| if start[i + 1] > start[i] { 0 } else { RING_MAX })
        .collect();
    let d = [
        grid.dims.x as usize,
        grid.dims.y as usize,
        grid.dims.z as usize,
    ];
    let strides = [1, d[0], d[0] * d[1]];
    let mut within: Vec<bool> = ring.iter().map(|&r| r == 0).collect();
    let mut next = within.clone();
    for k in 1..RING_MAX {
        for axis in 0..3 {
            let stride = strides[axis];
            next.copy_from_slice(&within);
            let mut i = 0;
            for z in 0..d[2] {
                for y in 0..d[1] {
                    for x in 0..d[0] {
                        let pos = [x, y, z][axis];
                        if (pos > 0 && within[i - stride])
                            || (pos + 1 < d[axis] && within[i + stride])
                        {
                            next[i] = true;
                        }
                        i += 1;
                    }
                }
            }
            std::mem::swap(&mut within, &mut next);
        }
        for (r, &w) in ring.iter_mut().zip(&within) {
            if w && *r == RING_MAX {
                *r = k;
            }
        }
    }
    ring
}

impl<'a> PointCells<'a> {
    /// Buckets `points` (in the grid's frame) by cell; points off the grid are left out.
    pub fn new(grid: &'a Grid, points: &'a [Vec3]) -> PointCells<'a> {
        let cell: Vec<u32> = points
            .iter()
            .map(|p| grid.cell_of(*p).map_or(u32::MAX, |c| grid.index(c) as u32))
            .collect();
        let mut start = vec![0u32; grid.len() + 1];
        for &c in cell.iter().filter(|&&c| c != u32::MAX) {
            start[c as usize + 1] += 1;
        }
        for i in 0..grid.len() {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let mut ids = vec![0u32; start[grid.len()] as usize];
        for (i, &c) in cell.iter().enumerate() {
            if c != u32::MAX {
                ids[next[c as usize] as usize] = i as u32;
                next[c as usize] += 1;
            }
        }
        let ring = rings(grid, &start);
        PointCells {
            grid,
            points,
            start,
            ids,
            ring,
        }
    }

    /// A lower bound of the distance from `q` to the nearest point, from its cell's
    /// ring: the points lie at least `ring - 1` whole cells away.
    fn bound(&self, q: Vec3) -> f32 {
        self.grid.cell_of(q).map_or(0.0, |c| {
            (self.ring[self.grid.index(c)] as f32 - 1.0).max(0.0) * self.grid.size
        })
    }

    /// Distance from `q` to the nearest point, or `reach` when none is nearer. Cells are
    /// visited in rings around `q`'s cell, nearest first, until no farther ring can
    /// hold a nearer point.
    pub fn clearance(&self, q: Vec3, reach: f32) -> f32 {
        self.clearance_or_near(q, reach, 0.0)
    }

    /// [`Self::clearance`], except that once a point nearer than `near` is found, that
    /// point's distance is returned (then only "nearer than `near`" is exact). A ray on
    /// the skin needs no more, and stops at the first point its own cell holds.
    pub fn clearance_or_near(&self, q: Vec3, reach: f32, near: f32) -> f32 {
        let grid = self.grid;
        let enough = near * near;
        if self.bound(q) >= reach {
            return reach;
        }
        let r = (reach / grid.size).ceil() as i32;
        let c0 = ((q - grid.origin) / grid.size).floor().as_ivec3();
        let mut best = reach * reach;
        for k in 0..=r {
            // Ring k's cells lie at least (k - 1) cells from q.
            let ring = (k - 1).max(0) as f32 * grid.size;
            if ring * ring >= best {
                break;
            }
            for dz in -k..=k {
                for dy in -k..=k {
                    for dx in -k..=k {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != k {
                            continue;
                        }
                        let c = c0 + IVec3::new(dx, dy, dz);
                        if !grid.contains(c) {
                            continue;
                        }
                        let i = grid.index(c);
                        for &p in &self.ids[self.start[i] as usize..self.start[i + 1] as usize] {
                            best = best.min(self.points[p as usize].distance_squared(q));
                        }
                        if best < enough {
                            return best.sqrt();
                        }
                    }
                }
            }
        }
        best.sqrt()
    }
}

/// What the clearance step reads: the points and the voxel solid.
pub struct Surface<'a> {
    pub cells: &'a PointCells<'a>,
    pub solid: &'a [bool],
}

impl Surface<'_> {
    /// How many of 26 rays from `p` cross the surface an odd number of times before
    /// they leave the solid: all from inside a closed surface (a scan's hole or two
    /// touching sheets spoil a few), few from a hollow the solid's fill closed, whose
    /// rays leave by its mouth (no crossing) or through a limb (two). A crossing is a
    /// run of the ray within `eps` of the points; rays march by the clearance (sphere
    /// tracing on the points), so they cannot step over the skin.
    pub fn odd_rays(&self, p: Vec3, eps: f32) -> u32 {
        self.odd_rays_until(p, eps, u32::MAX, u32::MAX)
    }

    /// [`Self::odd_rays`], stopped once `odd_enough` rays crossed oddly or
    /// `even_enough` evenly (the count so far is returned: the verdict is known).
    fn odd_rays_until(&self, p: Vec3, eps: f32, odd_enough: u32, even_enough: u32) -> u32 {
        let grid = self.cells.grid;
        let reach = REACH * grid.size;
        let (mut odd, mut even) = (0, 0);
        for (d, len) in neighbours26() {
            if odd >= odd_enough || even >= even_enough {
                break;
            }
            let dir = d.as_vec3() / len;
            let (mut t, mut crossings, mut on_skin) = (0.0, 0u32, false);
            for _ in 0..MAX_STEPS {
                let x = p + dir * t;
                if self.in_air(x) {
                    odd += crossings % 2;
                    even += 1 - crossings % 2;
                    break;
                }
                let far = self.cells.bound(x);
                if far > reach {
                    on_skin = false;
                    t += far - eps;
                    continue;
                }
                // Within eps the step is fixed: how near the skin is needs no more.
                let c = self.cells.clearance_or_near(x, reach, eps);
                if c < eps && !on_skin {
                    crossings += 1;
                }
                on_skin = c < eps;
                t += if on_skin {
                    0.5 * eps
                } else {
                    (c - eps).max(0.25 * eps)
                };
            }
        }
        odd
    }

    /// Whether `x` is off the grid, or out of the solid and a cell clear of the points
    /// (cells cut from the solid along a contact's seam lie among points).
    fn in_air(&self, x: Vec3) -> bool {
        let grid = self.cells.grid;
        grid.cell_of(x).is_none_or(|c| {
            let i = grid.index(c);
            !self.solid[i] && self.cells.ring[i] >= 2
        })
    }

    /// Whether `q` lies inside, at least `margin` from the surface: nearly all its rays
    /// cross the surface oddly.
    pub fn inside(&self, q: Vec3, margin: f32) -> bool {
        let reach = REACH * self.cells.grid.size;
        self.cells.clearance_or_near(q, reach, margin) >= margin
            && self.odd_rays_until(q, margin, INSIDE, 27 - INSIDE) >= INSIDE
    }

    /// Whether `q`, within [`NEAR`] cells of the surface, lies outside it: most of its
    /// rays cross the surface evenly. `false` for a point so near the surface that no
    /// ray can be told from grazing it, or farther than `NEAR`.
    pub fn outside(&self, q: Vec3) -> bool {
        self.outside_by(q).is_some()
    }

    /// [`Self::outside`], with `q`'s distance to the nearest point when it is outside.
    fn outside_by(&self, q: Vec3) -> Option<f32> {
        let size = self.cells.grid.size;
        let c = self.cells.clearance_or_near(q, REACH * size, GRAZE * size);
        if c >= NEAR * size || c < GRAZE * size {
            return None;
        }
        let eps = (0.8 * c).min(MARGIN * size);
        (self.odd_rays_until(q, eps, OUTSIDE + 1, u32::MAX) <= OUTSIDE).then_some(c)
    }
}

/// How far (in cells) the surface is looked for around a point.
const REACH: f32 = 1.5;
/// Rays a march takes at most (a ray that neither meets the skin nor leaves the solid
/// by then counts as closed).
const MAX_STEPS: usize = 200;
/// Of 26 rays, a point inside by a margin crosses the surface oddly on this many at least.
const INSIDE: u32 = 17;
/// Of 26 rays, a point outside crosses oddly on this many at most.
const OUTSIDE: u32 = 12;
/// Points farther from the surface than this (cells, at most [`REACH`]) are not
/// judged: the solid holds them.
const NEAR: f32 = 1.5;
/// Points nearer the surface than this (cells) are not judged.
const GRAZE: f32 = 0.2;
/// How deep inside (cells) a moved or added node must lie.
const MARGIN: f32 = 0.5;
/// How far (cells) a node may move, or lie across its edge from the sample.
const ACROSS: f32 = 4.0;
/// Nested splits of one edge at most.
const LEVELS: u32 = 3;

/// Keeps the skeleton inside the surface: a node outside moves to the nearest place
/// inside by [`MARGIN`]; an edge with a sample outside bends through a node put across
/// it from that sample, the nearest place inside.
pub fn keep_clear(sk: &mut CurveSkeleton, surface: &Surface) {
    let size = surface.cells.grid.size;
    // The offsets a node outside may move by, built once (most skeletons need none).
    let mut moves: Option<Vec<Vec3>> = None;
    for node in &mut sk.nodes {
        if surface.outside(node.position) {
            let offsets =
                moves.get_or_insert_with(|| nearest_first(ball(ACROSS * size, 0.5 * size, None)));
            if let Some(q) = first_inside(surface, node.position, offsets) {
                node.position = q;
            }
        }
    }
    let mut nodes = std::mem::take(&mut sk.nodes);
    let [a0, a1] = &mut sk.arms;
    let [l0, l1] = &mut sk.legs;
    for chain in [&mut sk.torso, &mut sk.head, a0, a1, l0, l1] {
        clear_chain(chain, &mut nodes, surface);
    }
    sk.nodes = nodes;
    sk.rebuild_edges();
}

fn clear_chain(chain: &mut Chain, nodes: &mut Vec<SkeletonNode>, surface: &Surface) {
    let mut out = Vec::with_capacity(chain.nodes.len());
    for w in chain.nodes.windows(2) {
        out.push(w[0]);
        split_edge((w[0], w[1]), 0, nodes, surface, &mut out);
    }
    if let Some(&last) = chain.nodes.last() {
        out.push(last);
    }
    chain.nodes = out;
}

/// Pushes onto `out` the nodes added between `a` and `b` (not `a` or `b` themselves).
fn split_edge(
    (a, b): (usize, usize),
    level: u32,
    nodes: &mut Vec<SkeletonNode>,
    surface: &Surface,
    out: &mut Vec<usize>,
) {
    if level >= LEVELS || a == b {
        return;
    }
    let (pa, pb) = (nodes[a].position, nodes[b].position);
    let Some((t, position)) = inside_place(pa, pb, surface) else {
        return;
    };
    let m = nodes.len();
    nodes.push(SkeletonNode {
        position,
        part: nodes[a].part,
        radius: nodes[a].radius + (nodes[b].radius - nodes[a].radius) * t,
    });
    split_edge((a, m), level + 1, nodes, surface, out);
    out.push(m);
    split_edge((m, b), level + 1, nodes, surface, out);
}

/// Where to put a node between `pa` and `pb` (its fraction along the edge and its
/// place): across the edge from its sample farthest out, the nearest place inside by
/// [`MARGIN`] cells. `None` when no sample is outside.
fn inside_place(pa: Vec3, pb: Vec3, surface: &Surface) -> Option<(f32, Vec3)> {
    let size = surface.cells.grid.size;
    let along = pb - pa;
    let len = along.length();
    // Samples strictly between the ends: the ends are nodes, judged on their own.
    let n = (len / (0.4 * size)).ceil() as usize;
    if n < 2 {
        return None;
    }
    // The samples outside, each with its distance to the nearest point.
    let out: Vec<(f32, f32)> = (1..n)
        .map(|k| k as f32 / n as f32)
        .filter_map(|t| surface.outside_by(pa + along * t).map(|c| (t, c)))
        .collect();
    let (first, last) = (out.first()?.0, out.last()?.0);
    let farthest = out.iter().max_by(|x, y| x.1.total_cmp(&y.1))?.0;
    // Across the sample farthest out, else (a wide hollow) across the first or last
    // outside, nearest the flesh at the edge's ends.
    let offsets = nearest_first(ball(ACROSS * size, 0.5 * size, Some(along / len)));
    [farthest, first, last]
        .into_iter()
        .find_map(|t| first_inside(surface, pa + along * t, &offsets).map(|p| (t, p)))
}

/// Offsets on a lattice of `step` within `radius`: in the plane across `axis` when
/// given, else in space.
fn ball(radius: f32, step: f32, axis: Option<Vec3>) -> Vec<Vec3> {
    let k = (radius / step).ceil() as i32;
    let (u, v, w, kz) = match axis {
        Some(a) => {
            let u = a.any_orthonormal_vector();
            (u, a.cross(u), Vec3::ZERO, 0)
        }
        None => (Vec3::X, Vec3::Y, Vec3::Z, k),
    };
    let mut out = Vec::new();
    for i in -k..=k {
        for j in -k..=k {
            for l in -kz..=kz {
                let o = (u * i as f32 + v * j as f32 + w * l as f32) * step;
                if o.length() <= radius {
                    out.push(o);
                }
            }
        }
    }
    out
}

fn nearest_first(mut offsets: Vec<Vec3>) -> Vec<Vec3> {
    offsets.sort_by(|x, y| x.length_squared().total_cmp(&y.length_squared()));
    offsets
}

/// The first of `q + offsets` inside the surface by [`MARGIN`].
fn first_inside(surface: &Surface, q: Vec3, offsets: &[Vec3]) -> Option<Vec3> {
    let margin = MARGIN * surface.cells.grid.size;
    offsets
        .iter()
        .map(|o| q + *o)
        .find(|&p| surface.inside(p, margin))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a sphere of `r` around `c`, about `step` apart (a spiral: no rng).
    fn sphere(c: Vec3, r: f32, step: f32) -> Vec<Vec3> {
        let n = (4.0 * std::f32::consts::PI * r * r / (step * step)) as usize;
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
                let a = i as f32 * 2.399_963;
                let s = (1.0 - z * z).sqrt();
                c + Vec3::new(s * a.cos(), s * a.sin(), z) * r
            })
            .collect()
    }

    #[test]
    fn rays_tell_inside_from_a_closed_hollow() {
        let grid = Grid::covering(Vec3::splat(-1.2), Vec3::splat(1.2), 0.1);
        let points = sphere(Vec3::ZERO, 1.0, 0.04);
        let cells = PointCells::new(&grid, &points);
        let solid: Vec<bool> = (0..grid.len())
            .map(|i| grid.centre(grid.cell(i)).length() < 1.05)
            .collect();
        let surface = Surface {
            cells: &cells,
            solid: &solid,
        };
        assert_eq!(surface.odd_rays(Vec3::ZERO, 0.05), 26);
        assert!(surface.inside(Vec3::new(0.0, 0.9, 0.0), 0.05));
    }

    /// Two balls side by side, fused at a waist: the union's surface points, and a
    /// solid that fills the saddle between them (as the voxel fill does).
    fn two_balls() -> (Grid, Vec<Vec3>, Vec<bool>, impl Fn(Vec3) -> bool) {
        let (a, b, r) = (Vec3::new(-0.45, 0.0, 0.0), Vec3::new(0.45, 0.0, 0.0), 0.5);
        let inside = move |p: Vec3| p.distance(a) < r || p.distance(b) < r;
        let mut points = sphere(a, r, 0.02);
        points.retain(|p| p.distance(b) >= r);
        let mut other = sphere(b, r, 0.02);
        other.retain(|p| p.distance(a) >= r);
        points.extend(other);
        let grid = Grid::covering(Vec3::new(-1.0, -0.6, -0.6), Vec3::new(1.0, 0.6, 0.6), 0.05);
        let solid = (0..grid.len())
            .map(|i| {
                let p = grid.centre(grid.cell(i));
                inside(p) || (p.x.abs() < 0.3 && p.y.abs() < 0.45 && p.z.abs() < 0.45)
            })
            .collect();
        (grid, points, solid, inside)
    }

    #[test]
    fn a_point_in_the_filled_saddle_is_outside() {
        let (grid, points, solid, _) = two_balls();
        let cells = PointCells::new(&grid, &points);
        let surface = Surface {
            cells: &cells,
            solid: &solid,
        };
        // Over the waist (radius 0.22 there), in the saddle the solid filled.
        assert!(surface.outside(Vec3::new(0.0, 0.25, 0.0)));
        assert!(!surface.inside(Vec3::new(0.0, 0.3, 0.0), 0.025));
        // In the waist and in a ball.
        assert!(surface.inside(Vec3::new(0.0, 0.1, 0.0), 0.025));
        assert!(surface.inside(Vec3::new(0.45, 0.3, 0.0), 0.025));
        assert!(!surface.outside(Vec3::new(0.45, 0.3, 0.0)));
    }

    #[test]
    fn an_edge_over_the_saddle_bends_into_the_waist() {
        use crate::skeleton::graph::Part;
        let (grid, points, solid, inside) = two_balls();
        let cells = PointCells::new(&grid, &points);
        let surface = Surface {
            cells: &cells,
            solid: &solid,
        };
        let node = |x: f32| SkeletonNode {
            position: Vec3::new(x, 0.27, 0.0),
            part: Part::Torso,
            radius: 0.2,
        };
        let chain = |nodes: Vec<usize>| Chain {
            part: Part::Torso,
            nodes,
            beyond: vec![],
        };
        let mut sk = CurveSkeleton {
            nodes: vec![node(-0.45), node(0.45)],
            edges: vec![],
            torso: chain(vec![0, 1]),
            head: chain(vec![]),
            arms: [chain(vec![]), chain(vec![])],
            legs: [chain(vec![]), chain(vec![])],
            tips: [Vec3::ZERO; 5],
            skull: None,
        };
        let samples = |sk: &CurveSkeleton| -> Vec<Vec3> {
            let pts = sk.chain_points(&sk.torso);
            pts.windows(2)
                .flat_map(|w| (0..=20).map(move |k| w[0].lerp(w[1], k as f32 / 20.0)))
                .collect()
        };
        assert!(
            samples(&sk).iter().any(|&p| !inside(p)),
            "the edge starts outside"
        );
        keep_clear(&mut sk, &surface);
        assert!(sk.torso.nodes.len() > 2, "a node was added");
        let out: Vec<Vec3> = samples(&sk).into_iter().filter(|&p| !inside(p)).collect();
        assert!(out.is_empty(), "samples still outside: {out:?}");
        assert_eq!(sk.edges.len(), sk.torso.nodes.len() - 1);
    }
}
