//! Sheets of the surface pressed together — beyond §4.2, whose slices assume the limbs
//! apart.
//!
//! A hand resting on a thigh, an arm against the side, thighs that touch: in the voxel
//! solid the two parts fuse, and the slices see one region where a human has two. On
//! the surface they are still apart: the palm and the thigh under it are a centimetre
//! apart in space and half a body apart along the surface. A *seam* is such a pair of
//! surface points, facing each other, near in space and far along the surface; the
//! solid is cut along every seam before it is sliced, so what touches is parted.
//!
//! Distances along the surface are bounded from below by landmarks (the triangle
//! inequality: |d(l, u) − d(l, v)| ≤ d(u, v) for any landmark l), the landmarks spread
//! over the surface by farthest-point sampling, so they fall on the extremities first.

use crate::geometry::{MinDist, VertexRings};
use std::collections::BinaryHeap;

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::skeleton::voxel::Grid;

/// A surface as a graph: points with outward normals and their neighbour lists.
#[derive(Clone, Debug, Default)]
pub struct SurfaceGraph {
    pub positions: Vec<Vec3>,
    /// Unit outward normals (zero where unknown).
    pub normals: Vec<Vec3>,
    rings: VertexRings,
}

impl SurfaceGraph {
    /// The mesh's own edges; normals from its faces, weighted by area (outward for
    /// faces wound counter-clockwise seen from outside, as glTF and OBJ wind them).
    pub fn from_mesh(positions: &[Vec3], triangles: &[[u32; 3]]) -> SurfaceGraph {
        let n = positions.len();
        let mut normals = vec![Vec3::ZERO; n];
        for t in triangles {
            let [a, b, c] = t.map(|i| i as usize);
            if a >= n || b >= n || c >= n {
                continue;
            }
            let face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
            for &i in &[a, b, c] {
                normals[i] += face;
            }
        }
        for nrm in &mut normals {
            *nrm = nrm.normalize_or_zero();
        }
        SurfaceGraph {
            positions: positions.to_vec(),
            normals,
            rings: VertexRings::of_mesh(n, triangles),
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    fn neighbours(&self, i: usize) -> &[u32] {
        self.rings.of(i)
    }

    /// Distances along the surface from `source` (infinite where unreachable).
    pub fn distances_from(&self, source: usize) -> Vec<f32> {
        let mut dist = vec![f32::INFINITY; self.len()];
        let mut heap = BinaryHeap::new();
        dist[source] = 0.0;
        heap.push(MinDist(0.0, source as u32));
        while let Some(MinDist(d, i)) = heap.pop() {
            let i = i as usize;
            if d > dist[i] {
                continue;
            }
            for &j in self.neighbours(i) {
                let j = j as usize;
                let nd = d + (self.positions[j] - self.positions[i]).length();
                if nd < dist[j] {
                    dist[j] = nd;
                    heap.push(MinDist(nd, j as u32));
                }
            }
        }
        dist
    }

    /// Points of the largest connected piece (a mesh's eyes, teeth or a loose garment
    /// are pieces of their own, and are left out).
    fn largest_piece(&self) -> Vec<bool> {
        let n = self.len();
        let mut label = vec![u32::MAX; n];
        let mut best = (0usize, 0u32);
        let mut stack = Vec::new();
        let mut next_label = 0u32;
        for s in 0..n {
            if label[s] != u32::MAX {
                continue;
            }
            let mut size = 0;
            label[s] = next_label;
            stack.push(s);
            while let Some(i) = stack.pop() {
                size += 1;
                for &j in self.neighbours(i) {
                    if label[j as usize] == u32::MAX {
                        label[j as usize] = next_label;
                        stack.push(j as usize);
                    }
                }
            }
            if size > best.0 {
                best = (size, next_label);
            }
            next_label += 1;
        }
        label.iter().map(|&l| l == best.1 && n > 0).collect()
    }
}

/// Two surface points facing each other across a contact: `a` on one sheet, `b` on
/// the other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seam {
    pub a: Vec3,
    pub b: Vec3,
    /// How far apart the two lie along the surface, at least (the landmarks' bound).
    pub along: f32,
}

/// Landmarks for the lower bounds on surface distance.
const LANDMARKS: usize = 12;

/// Points above which the seams are looked for on a thinned sample.
const DENSE: usize = 50_000;

/// Seams kept per point: to its nearest partners across the contact, so that a
/// contact between a fine and a coarse part of the mesh is covered from both sides.
const PARTNERS: usize = 3;

/// How opposed two sheets' normals must be to face each other (cosine).
const OPPOSED: f32 = -0.3;

/// Seams of the surface: pairs within `reach` in space, at least `min_apart` apart
/// along the surface (by the landmarks' bound), with opposed normals. One seam per
/// point of the largest piece to each of its `PARTNERS` nearest such partners.
pub fn seams(graph: &SurfaceGraph, reach: f32, min_apart: f32) -> Vec<Seam> {
    if graph.len() < 4 || reach.is_nan() || reach <= 0.0 {
        return Vec::new();
    }
    let main = graph.largest_piece();
    let Some(first) = main.iter().position(|&m| m) else {
        return Vec::new();
    };
    // Farthest-point sampling: the first landmark is the point farthest from an
    // arbitrary one, each next the farthest from all so far.
    let mut nearest = vec![f32::INFINITY; graph.len()];
    let mut landmarks: Vec<Vec<f32>> = Vec::with_capacity(LANDMARKS);
    let mut source = farthest(&graph.distances_from(first), &main);
    for _ in 0..LANDMARKS {
        let d = graph.distances_from(source);
        for (m, &x) in nearest.iter_mut().zip(&d) {
            *m = m.min(x);
        }
        landmarks.push(d);
        source = farthest(&nearest, &main);
    }
    let apart = |u: usize, v: usize| {
        landmarks
            .iter()
            .map(|d| (d[u] - d[v]).abs())
            .fold(0.0f32, f32::max)
    };
    // A dense mesh (a scan's million vertices) would hold hundreds of partners per
    // point: above `DENSE` points, one per cube a third of `reach` wide, as no seam needs
    // finer sampling than the grid it cuts. Below, every point (a hand's few vertices
    // are what covers its contact).
    let mut idx: Vec<usize> = (0..graph.len()).filter(|&i| main[i]).collect();
    if idx.len() > DENSE {
        let cube = reach / 3.0;
        let mut seen = std::collections::HashSet::new();
        idx.retain(|&i| seen.insert((graph.positions[i] / cube).floor().as_ivec3().to_array()));
    }
    let pts: Vec<[f32; 3]> = idx.iter().map(|&i| graph.positions[i].to_array()).collect();
    let tree: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(&pts);
    idx.par_iter()
        .flat_map_iter(|&u| {
            let nu = graph.normals[u];
            let mut partners: Vec<(usize, f32, f32)> = if nu == Vec3::ZERO {
                Vec::new()
            } else {
                tree.within_unsorted::<SquaredEuclidean>(
                    &graph.positions[u].to_array(),
                    reach * reach,
                )
                .into_iter()
                .map(|nb| (idx[nb.item as usize], nb.distance))
                .filter(|&(v, _)| graph.normals[v].dot(nu) < OPPOSED)
                .map(|(v, d)| (v, d, apart(u, v)))
                .filter(|&(_, _, along)| along >= min_apart)
                .collect()
            };
            partners.sort_by(|a, b| a.1.total_cmp(&b.1));
            partners.truncate(PARTNERS);
            partners.into_iter().map(move |(v, _, along)| Seam {
                a: graph.positions[u],
                b: graph.positions[v],
                along,
            })
        })
        .collect()
}

/// The cells a cut along `seams` (in the grid's frame) removes: every cell the segment
/// between a seam's two points passes near (the 2 × 2 × 2 cells around each step), so
/// the cut is thick enough that no diagonal step of the 26-neighbourhood crosses it.
pub fn seam_cells(grid: &Grid, seams: &[Seam]) -> Vec<usize> {
    let mut cells = Vec::new();
    let half = Vec3::splat(0.5 * grid.size);
    for s in seams {
        let steps = ((s.b - s.a).length() / (0.5 * grid.size)).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let p = s.a.lerp(s.b, k as f32 / steps as f32);
            for corner in 0..8 {
                let o = Vec3::new(
                    if corner & 1 == 0 { -1.0 } else { 1.0 },
                    if corner & 2 == 0 { -1.0 } else { 1.0 },
                    if corner & 4 == 0 { -1.0 } else { 1.0 },
                );
                if let Some(c) = grid.cell_of(p + o * half) {
                    cells.push(grid.index(c));
                }
            }
        }
    }
    cells.sort_unstable();
    cells.dedup();
    cells
}

fn farthest(d: &[f32], main: &[bool]) -> usize {
    (0..d.len())
        .filter(|&i| main[i] && d[i].is_finite())
        .max_by(|&a, &b| d[a].total_cmp(&d[b]))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box surface `size` wide at `at`, as a mesh (two triangles a face,
    /// `n` × `n` quads a face), wound outward.
    fn box_mesh(at: Vec3, size: Vec3, n: usize, pos: &mut Vec<Vec3>, tris: &mut Vec<[u32; 3]>) {
        // Six faces, each a grid in the plane of two axes, offset along the third.
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = pos.len() as u32;
                for i in 0..=n {
                    for j in 0..=n {
                        let mut p = Vec3::ZERO;
                        p[axis] = side * 0.5;
                        p[u] = i as f32 / n as f32 - 0.5;
                        p[v] = j as f32 / n as f32 - 0.5;
                        pos.push(at + p * size);
                    }
                }
                let id = |i: usize, j: usize| base + (i * (n + 1) + j) as u32;
                for i in 0..n {
                    for j in 0..n {
                        let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                        if side > 0.0 {
                            tris.push([a, b, c]);
                            tris.push([a, c, d]);
                        } else {
                            tris.push([a, c, b]);
                            tris.push([a, d, c]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn box_normals_point_outward() {
        let (mut pos, mut tris) = (Vec::new(), Vec::new());
        box_mesh(Vec3::ZERO, Vec3::ONE, 4, &mut pos, &mut tris);
        let g = SurfaceGraph::from_mesh(&pos, &tris);
        for (p, n) in g.positions.iter().zip(&g.normals) {
            assert!(p.dot(*n) > 0.0, "normal {n} at {p} points inward");
        }
    }

    /// Two slabs joined at one end by a bridge (a U): the arms of the U lie against
    /// each other, far apart along the surface except near the bridge.
    #[test]
    fn sheets_touching_far_from_their_junction_are_seams_and_near_it_are_not() {
        let (mut pos, mut tris) = (Vec::new(), Vec::new());
        // Two long slabs, 0.02 apart, along +x from 0 to 1.
        box_mesh(
            Vec3::new(0.5, 0.06, 0.0),
            Vec3::new(1.0, 0.1, 0.1),
            20,
            &mut pos,
            &mut tris,
        );
        box_mesh(
            Vec3::new(0.5, -0.06, 0.0),
            Vec3::new(1.0, 0.1, 0.1),
            20,
            &mut pos,
            &mut tris,
        );
        // Join them into one piece by welding the ends at x = 0: a vertex of each slab's
        // end face linked by an extra triangle strip.
        let n0 = pos.len() as u32;
        pos.push(Vec3::new(-0.01, 0.0, 0.0));
        let end_a = (0..n0).filter(|&i| pos[i as usize].x < 1e-4 && pos[i as usize].y > 0.0);
        let end_b: Vec<u32> = (0..n0)
            .filter(|&i| pos[i as usize].x < 1e-4 && pos[i as usize].y < 0.0)
            .collect();
        for (a, &b) in end_a.zip(end_b.iter()) {
            tris.push([a, b, n0]);
        }
        let g = SurfaceGraph::from_mesh(&pos, &tris);
        let found = seams(&g, 0.03, 0.3);
        assert!(!found.is_empty(), "the facing sides are a contact");
        for s in &found {
            assert!(
                (s.a.y > 0.0) != (s.b.y > 0.0),
                "a seam joins the two slabs: {s:?}"
            );
            assert!(s.a.x.min(s.b.x) > 0.05, "no seam near the junction: {s:?}");
        }
        // Facing sides only: the inner faces at y = ±0.01.
        assert!(found
            .iter()
            .all(|s| s.a.y.abs() < 0.02 && s.b.y.abs() < 0.02));
    }

    #[test]
    fn a_single_convex_surface_has_no_seams() {
        let (mut pos, mut tris) = (Vec::new(), Vec::new());
        box_mesh(
            Vec3::ZERO,
            Vec3::new(1.0, 0.05, 0.3),
            30,
            &mut pos,
            &mut tris,
        );
        let g = SurfaceGraph::from_mesh(&pos, &tris);
        assert!(seams(&g, 0.08, 0.3).is_empty());
    }
}
