//! A closed surface for a point cloud — so that a scanned cloud comes out as a skinned
//! mesh every engine loads (issue #16).
//!
//! The skeleton's solid already says which cells of the grid are the body; opened where
//! two limbs touch and where it fills a fold the scanner could not see into
//! ([`parts`]), its boundary, by marching tetrahedra ([`tets`]), is a closed,
//! consistently wound mesh.
//! Each vertex starts on its lattice edge where the distances to the nearest points
//! either side cross, is smoothed (Taubin's λ|μ passes, which keep the volume), pulled
//! to the mean of the points around it and smoothed again. Where the skeleton's reading
//! cut touching limbs apart, its solid is cut, and so is the surface.

pub mod parts;
pub mod simplify;
pub mod tets;

use crate::geometry::{Geometry, VertexRings};
use crate::rig::Rig;
use crate::skeleton::voxel::Grid;
use crate::skeleton::Stages;
use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// The reconstructed body: a closed mesh in the input's frame, and its vertex colours
/// when the points had colours.
#[derive(Clone, Debug, Default)]
pub struct Surface {
    pub geometry: Geometry,
    pub colors: Option<Vec<[f32; 4]>>,
    /// Seconds spent in each step, in order.
    pub timings: Vec<(&'static str, f64)>,
}

/// The lattice the surface is drawn on, in the skeleton grid's cells: about 46,000
/// triangles for a standing adult at the default grid. One cell gives twice that and
/// no closer fit once the vertices are pulled to the points; two cells close thin
/// parts (fingers) so that vertices from either side are pulled onto the same points,
/// and 14 of the 24 dev scans were no longer manifold.
const LATTICE: f32 = 1.5;

/// A vertex is pulled to the mean of the points within this many of the skeleton
/// grid's cells of it.
const PULL_RADIUS: f32 = 1.5;

/// Points whose colours a vertex takes.
const NEAREST: std::num::NonZeroUsize = match std::num::NonZeroUsize::new(8) {
    Some(n) => n,
    None => unreachable!(),
};

/// The closed surface of the body whose skeleton stages are `stages`, fitted to
/// `points` (input frame) and coloured, if `colored` is given, from those points and
/// their colours (one each; input frame), simplified to at most `faces` triangles if
/// given. `None` when the solid has no boundary.
pub fn reconstruct(
    points: &[Vec3],
    colored: Option<(&[Vec3], &[[f32; 4]])>,
    stages: &Stages,
    rig: &Rig,
    faces: Option<usize>,
) -> Option<Surface> {
    let mut laps = crate::timing::Laps::start();
    // The body as the skeleton saw it: its depth is of the whole body (before a peel)
    // and follows any contact cut.
    let solid: Vec<bool> = stages.depth.iter().map(|&d| d > 0.0).collect();
    let cell = stages.grid.size;
    let (lattice, mut inside) = coarser(&stages.grid, &solid, LATTICE);
    let grid = &lattice;
    if points.is_empty() {
        return None;
    }
    let local = stages.frame.points_to_local(points);
    let tree = kd_tree(&local);
    laps.lap("k-d tree");
    let limbs = parts::Limbs::of_rig(rig, |p| stages.frame.to_local(p));
    let skin = |p: Vec3| {
        tree.nearest_one::<SquaredEuclidean>(&p.to_array())
            .distance
            .sqrt()
    };
    let cut = parts::separate(grid, &mut inside, &limbs, &skin);
    laps.lap("lattice and limbs");
    let iso = tets::iso_surface(grid, &inside);
    laps.lap("marching tetrahedra");
    if iso.triangles.is_empty() {
        return None;
    }
    let nearest = |p: Vec3| {
        tree.nearest_one::<SquaredEuclidean>(&p.to_array())
            .distance
            .sqrt()
    };
    // Each vertex where the distances to the points from its edge's two ends cross.
    let mut distance = vec![f32::NAN; grid.len()];
    let mut at = |i: usize| {
        if distance[i].is_nan() {
            distance[i] = nearest(grid.centre(grid.cell(i)));
        }
        distance[i]
    };
    let mut positions: Vec<Vec3> = iso
        .crossings
        .iter()
        .map(|c| {
            let (a, b) = (
                grid.centre(grid.cell(c.inside)),
                grid.centre(grid.cell(c.outside)),
            );
            let (da, db) = (at(c.inside), at(c.outside));
            let t = (da / (da + db).max(f32::MIN_POSITIVE)).clamp(0.05, 0.95);
            a.lerp(b, t)
        })
        .collect();
    let rings = VertexRings::of_mesh(positions.len(), &iso.triangles);
    taubin(&mut positions, &rings, 3);
    // Pulled to the mean of the points around it (a vertex over a hole, with fewer
    // than three, keeps its place).
    let r2 = (PULL_RADIUS * cell).powi(2);
    // A vertex of a cut between limbs keeps its place: the points there are the other
    // limb's, or none (the contact itself was never seen).
    let on_cut: Vec<bool> = iso.crossings.iter().map(|c| cut[c.outside]).collect();
    let pulled: Vec<bool> = positions
        .par_iter_mut()
        .zip(&on_cut)
        .map(|(p, &on_cut)| {
            if on_cut {
                return false;
            }
            let near = tree.within_unsorted::<SquaredEuclidean>(&p.to_array(), r2);
            let enough = near.len() >= 3;
            if enough {
                *p = near.iter().map(|n| local[n.item as usize]).sum::<Vec3>() / near.len() as f32;
            }
            enough
        })
        .collect();
    span_holes(&mut positions, &rings, &pulled, &on_cut);
    taubin(&mut positions, &rings, 2);
    laps.lap("fit to the points");
    let (positions, triangles) = match faces {
        Some(n) if n < iso.triangles.len() => simplify::simplify(&positions, &iso.triangles, n),
        _ => (positions, iso.triangles),
    };
    laps.lap("simplify");
    // Coloured from the same points' tree when they are the ones fitted (a cloud within
    // --max-points), else from a tree of their own.
    let colors = colored.map(|(pts, c)| {
        if pts == points {
            vertex_colors(&positions, &tree, c)
        } else {
            vertex_colors(&positions, &kd_tree(&stages.frame.points_to_local(pts)), c)
        }
    });
    let positions = positions
        .iter()
        .map(|&p| stages.frame.to_input(p))
        .collect();
    laps.lap("colours");
    Some(Surface {
        geometry: Geometry {
            positions,
            triangles,
        },
        colors,
        timings: laps.into_vec(),
    })
}

/// A k-d tree over `points` (item k is point k).
fn kd_tree(points: &[Vec3]) -> ImmutableKdTree<f32, 3> {
    let coords: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
    ImmutableKdTree::new_from_slice(&coords)
}

/// A lattice `factor` times coarser than `grid` over the same box, each node inside
/// when the cell of `solid` it falls in is.
fn coarser(grid: &Grid, solid: &[bool], factor: f32) -> (Grid, Vec<bool>) {
    let size = grid.size * factor;
    let dims = (grid.dims.as_vec3() / factor).ceil().as_ivec3() + glam::IVec3::ONE;
    let lattice = Grid {
        origin: grid.origin,
        size,
        dims,
    };
    let inside = (0..lattice.len())
        .map(|i| {
            grid.cell_of(lattice.centre(lattice.cell(i)))
                .is_some_and(|c| solid[grid.index(c)])
        })
        .collect();
    (lattice, inside)
}

/// Each vertex's colour: the mean of its nearest points' colours, weighted by
/// inverse distance.
fn vertex_colors(
    positions: &[Vec3],
    tree: &ImmutableKdTree<f32, 3>,
    colors: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    positions
        .par_iter()
        .map(|p| {
            let mut sum = [0.0f32; 4];
            let mut total = 0.0f32;
            for n in tree.nearest_n::<SquaredEuclidean>(&p.to_array(), NEAREST) {
                let Some(c) = colors.get(n.item as usize) else {
                    continue;
                };
                let w = 1.0 / (n.distance.sqrt() + 1e-6);
                for k in 0..4 {
                    sum[k] += w * c[k];
                }
                total += w;
            }
            if total > 0.0 {
                sum.map(|s| s / total)
            } else {
                [1.0; 4]
            }
        })
        .collect()
}

/// Rounds of [`span_holes`]: enough to settle a hole a few lattice steps across.
const HOLE_ROUNDS: usize = 25;

/// The vertices over a hole of the scan (none pulled to points) settle to the mean of
/// their neighbours, the pulled ones held: a membrane across the hole instead of the
/// lattice's steps standing out of the pulled surface around it.
fn span_holes(positions: &mut [Vec3], rings: &VertexRings, pulled: &[bool], held: &[bool]) {
    let free: Vec<usize> = (0..positions.len())
        .filter(|&i| !pulled[i] && !held[i])
        .collect();
    for _ in 0..HOLE_ROUNDS {
        for &i in &free {
            let ring = rings.of(i);
            if !ring.is_empty() {
                let mean =
                    ring.iter().map(|&j| positions[j as usize]).sum::<Vec3>() / ring.len() as f32;
                // Half way each round: neighbours that share a ring do not fall together.
                positions[i] = positions[i].lerp(mean, 0.5);
            }
        }
    }
}

/// `rounds` of Taubin smoothing: a shrinking step towards the neighbours' mean (λ) and
/// an inflating one away from it (μ), so the surface loses its lattice steps but not
/// its volume.
fn taubin(positions: &mut [Vec3], rings: &VertexRings, rounds: usize) {
    const LAMBDA: f32 = 0.5;
    const MU: f32 = -0.53;
    let mut next = positions.to_vec();
    for _ in 0..rounds {
        for step in [LAMBDA, MU] {
            for i in 0..rings.len() {
                let ring = rings.of(i);
                if ring.is_empty() {
                    continue;
                }
                let mean =
                    ring.iter().map(|&j| positions[j as usize]).sum::<Vec3>() / ring.len() as f32;
                next[i] = positions[i] + step * (mean - positions[i]);
            }
            positions.copy_from_slice(&next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::IVec3;

    #[test]
    fn taubin_smooths_a_lattice_ball_without_shrinking_it() {
        let (grid, _, iso) = tets::lattice_ball(24, 8.0);
        let c = Vec3::splat(12.0);
        let mut p: Vec<Vec3> = iso
            .crossings
            .iter()
            .map(|x| {
                grid.centre(grid.cell(x.inside))
                    .lerp(grid.centre(grid.cell(x.outside)), 0.5)
            })
            .collect();
        let spread = |p: &[Vec3]| {
            let r: Vec<f32> = p.iter().map(|q| (*q - c).length()).collect();
            let mean = r.iter().sum::<f32>() / r.len() as f32;
            let var = r.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / r.len() as f32;
            (mean, var.sqrt())
        };
        let (r0, s0) = spread(&p);
        let rings = VertexRings::of_mesh(p.len(), &iso.triangles);
        taubin(&mut p, &rings, 3);
        let (r1, s1) = spread(&p);
        assert!(s1 < 0.9 * s0, "lattice steps smoothed: {s0} -> {s1}");
        assert!((r1 - r0).abs() < 0.03 * r0, "radius kept: {r0} -> {r1}");
    }

    #[test]
    fn a_coarser_lattice_keeps_the_solid_where_it_is() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::splat(30),
        };
        let solid: Vec<bool> = (0..grid.len()).map(|i| grid.cell(i).x < 15).collect();
        let (lattice, inside) = coarser(&grid, &solid, 1.5);
        assert_eq!(lattice.size, 1.5);
        for (i, &v) in inside.iter().enumerate() {
            let at = lattice.centre(lattice.cell(i));
            match grid.cell_of(at) {
                Some(_) => assert_eq!(v, at.x < 15.0, "node at {at}"),
                None => assert!(!v, "node at {at}, off the grid"),
            }
        }
    }
}
