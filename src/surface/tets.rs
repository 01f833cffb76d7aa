//! Marching tetrahedra over a voxel solid: the boundary between inside and outside
//! cells as a closed, consistently oriented triangle mesh.
//!
//! The lattice is the cells' centres; each cube of eight centres is split into six
//! tetrahedra around its main diagonal (the same split in every cube, so neighbouring
//! cubes cut their shared face along the same diagonal and the pieces meet). A
//! tetrahedron with inside and outside corners holds one triangle or a quad of two; the
//! vertex on each crossed edge is shared by every face that meets there, so the mesh is
//! closed wherever the solid stays off the grid's border. No zero values: each corner
//! is inside or outside, never on the surface.

use crate::skeleton::voxel::Grid;
use glam::{IVec3, Vec3};
use std::collections::HashMap;

/// One crossed edge of the lattice: its inside and outside cell (grid indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crossing {
    pub inside: usize,
    pub outside: usize,
}

/// The iso-surface's topology: one vertex per crossed edge, triangles wound
/// counter-clockwise seen from outside.
#[derive(Clone, Debug, Default)]
pub struct IsoSurface {
    pub crossings: Vec<Crossing>,
    pub triangles: Vec<[u32; 3]>,
}

/// The six tetrahedra of a unit cube, as corner offsets: the paths from (0,0,0) to
/// (1,1,1) one axis at a time, in each of the six orders.
fn cube_tets() -> [[IVec3; 4]; 6] {
    let e = [IVec3::X, IVec3::Y, IVec3::Z];
    let orders = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    orders.map(|[a, b, _]| {
        let p1 = e[a];
        let p2 = e[a] + e[b];
        [IVec3::ZERO, p1, p2, IVec3::ONE]
    })
}

/// The boundary of `inside` (cells of `grid`): every lattice edge between an inside
/// and an outside cell centre becomes a vertex, every tetrahedron that straddles the
/// boundary one or two triangles.
pub fn iso_surface(grid: &Grid, inside: &[bool]) -> IsoSurface {
    let tets = cube_tets();
    let mut out = IsoSurface::default();
    let mut vertex_of: HashMap<(usize, usize), u32> = HashMap::new();
    let d = grid.dims;
    for z in 0..d.z - 1 {
        for y in 0..d.y - 1 {
            for x in 0..d.x - 1 {
                let base = IVec3::new(x, y, z);
                let corner = |o: IVec3| grid.index(base + o);
                // Most cubes are all outside or all inside: skip them at once.
                let n_in = (0..8).filter(|&k| inside[corner(offset(k))]).count();
                if n_in == 0 || n_in == 8 {
                    continue;
                }
                for t in &tets {
                    let c = t.map(corner);
                    tet_faces(grid, &c, inside, &mut vertex_of, &mut out);
                }
            }
        }
    }
    out
}

/// Corner `k` (0–7) of the unit cube, bits x, y, z.
fn offset(k: i32) -> IVec3 {
    IVec3::new(k & 1, (k >> 1) & 1, (k >> 2) & 1)
}

/// The faces of one tetrahedron (grid indices of its corners), appended to `out`.
fn tet_faces(
    grid: &Grid,
    c: &[usize; 4],
    inside: &[bool],
    vertex_of: &mut HashMap<(usize, usize), u32>,
    out: &mut IsoSurface,
) {
    let (ins, outs): (Vec<usize>, Vec<usize>) = c.iter().partition(|&&i| inside[i]);
    if ins.is_empty() || outs.is_empty() {
        return;
    }
    let centre = |i: usize| grid.cell(i).as_vec3();
    let mean = |s: &[usize]| s.iter().map(|&i| centre(i)).sum::<Vec3>() / s.len() as f32;
    // Outward: from the inside corners' mean towards the outside corners'.
    let outward = mean(&outs) - mean(&ins);
    let tris: Vec<[(usize, usize); 3]> = match (ins.len(), outs.len()) {
        (1, 3) => vec![[(ins[0], outs[0]), (ins[0], outs[1]), (ins[0], outs[2])]],
        (3, 1) => vec![[(ins[0], outs[0]), (ins[1], outs[0]), (ins[2], outs[0])]],
        _ => {
            // Two and two: the quad through the four crossed edges, in order around it.
            let (a, b, p, q) = (ins[0], ins[1], outs[0], outs[1]);
            vec![[(a, p), (a, q), (b, q)], [(a, p), (b, q), (b, p)]]
        }
    };
    for tri in tris {
        let p = tri.map(|(a, b)| (centre(a) + centre(b)) * 0.5);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let v = tri.map(|(a, b)| {
            *vertex_of.entry((a, b)).or_insert_with(|| {
                out.crossings.push(Crossing {
                    inside: a,
                    outside: b,
                });
                (out.crossings.len() - 1) as u32
            })
        });
        out.triangles.push(if n.dot(outward) >= 0.0 {
            v
        } else {
            [v[0], v[2], v[1]]
        });
    }
}

/// A ball of radius `r` in the middle of an `n`³ grid of unit cells, and its
/// iso-surface: the shared test shape of the surface's modules.
#[cfg(test)]
pub(crate) fn lattice_ball(n: i32, r: f32) -> (Grid, Vec<bool>, IsoSurface) {
    let grid = Grid {
        origin: Vec3::ZERO,
        size: 1.0,
        dims: IVec3::splat(n),
    };
    let c = Vec3::splat(n as f32 * 0.5);
    let inside: Vec<bool> = (0..grid.len())
        .map(|i| (grid.centre(grid.cell(i)) - c).length() <= r)
        .collect();
    let iso = iso_surface(&grid, &inside);
    (grid, inside, iso)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every edge used by exactly two triangles, once in each direction: closed and
    /// consistently wound.
    fn closed_and_oriented(tris: &[[u32; 3]]) -> bool {
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for t in tris {
            for k in 0..3 {
                *count.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        count
            .iter()
            .all(|(&(a, b), &n)| n == 1 && count.get(&(b, a)) == Some(&1))
    }

    #[test]
    fn a_ball_gives_a_closed_outward_surface_of_genus_zero() {
        let (grid, _, s) = lattice_ball(20, 6.0);
        assert!(s.triangles.len() > 100);
        assert!(closed_and_oriented(&s.triangles));
        // Euler characteristic V − E + F = 2 for a sphere.
        let (v, f) = (s.crossings.len() as i64, s.triangles.len() as i64);
        assert_eq!(v - f * 3 / 2 + f, 2);
        // Outward: the signed volume (vertices at the edges' midpoints) is positive.
        let p = |i: u32| {
            let c = s.crossings[i as usize];
            (grid.cell(c.inside).as_vec3() + grid.cell(c.outside).as_vec3()) * 0.5
        };
        let vol: f32 = s
            .triangles
            .iter()
            .map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0)
            .sum();
        assert!(vol > 0.0, "{vol}");
    }

    #[test]
    fn two_cells_touching_at_a_corner_still_close() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::splat(6),
        };
        let mut inside = vec![false; grid.len()];
        inside[grid.index(IVec3::new(2, 2, 2))] = true;
        inside[grid.index(IVec3::new(3, 3, 3))] = true;
        let s = iso_surface(&grid, &inside);
        assert!(closed_and_oriented(&s.triangles));
    }
}
