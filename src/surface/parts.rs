//! Limbs kept apart where they touch: two arms, two legs, or an arm and a leg that the
//! scan saw as one lump (hands that overlap, thighs that meet) are one solid, and its
//! boundary one skin across the contact, which the rig would stretch as soon as the
//! limbs move. Each inside node of the lattice takes the limb of its nearest bone; a
//! node of one limb beside a node of another (any of its 26 neighbours, so every
//! tetrahedron through the contact is covered) leaves the solid, on one side only, so
//! the two limbs get a surface each, a lattice step apart. The trunk meets every limb
//! and is never cut from one.

use crate::geometry::closest_on_segment;
use crate::rig::{Bone, Rig};
use crate::skeleton::voxel::{neighbours26, Grid};
use glam::{IVec3, Vec3};
use rayon::prelude::*;

/// The trunk, and each arm from its shoulder joint and each leg from its hip joint.
pub const TRUNK: u8 = 0;

/// The limb of a bone for the cut. The collar bones count with the trunk: both start at
/// the top of the chest, where the two arms would otherwise meet.
fn limb(b: Bone) -> u8 {
    use Bone::*;
    match b {
        LeftUpperArm | LeftLowerArm | LeftHand => 1,
        RightUpperArm | RightLowerArm | RightHand => 2,
        LeftUpperLeg | LeftLowerLeg | LeftFoot | LeftToes => 3,
        RightUpperLeg | RightLowerLeg | RightFoot | RightToes => 4,
        _ => TRUNK,
    }
}

/// The rig's bones as segments, each with its limb, in the lattice's frame.
pub struct Limbs {
    segments: Vec<(Vec3, Vec3, u8)>,
}

impl Limbs {
    /// Every bone from its joint to its tail, and from its parent's joint to its own
    /// (the pelvis out to the hip joints), mapped by `to_local`.
    pub fn of_rig(rig: &Rig, to_local: impl Fn(Vec3) -> Vec3) -> Limbs {
        let mut segments = Vec::with_capacity(rig.joints.len() * 2);
        for j in &rig.joints {
            segments.push((to_local(j.position), to_local(j.tail), limb(j.bone)));
            if let Some(p) = j.parent.and_then(|p| rig.joints.get(p)) {
                segments.push((to_local(p.position), to_local(j.position), limb(p.bone)));
            }
        }
        Limbs { segments }
    }

    /// The limb of the nearest bone to `p` (the trunk when there are no bones).
    pub fn at(&self, p: Vec3) -> u8 {
        self.nearest(p).1
    }

    /// The nearest point on a bone to `p`, and its limb (`p` itself when there are no
    /// bones).
    pub fn nearest(&self, p: Vec3) -> (Vec3, u8) {
        let mut best = (f32::INFINITY, p, TRUNK);
        for &(a, b, l) in &self.segments {
            let q = closest_on_segment(p, a, b);
            let d = (q - p).length_squared();
            if d < best.0 {
                best = (d, q, l);
            }
        }
        (best.1, best.2)
    }
}

/// Takes out of `inside` (nodes of `grid`) every node of a limb that has a neighbour of
/// another limb with a lower number, and returns which nodes were taken. A piece the cut
/// broke off (fingers of one hand amid the other's) goes too, and a pocket the cut
/// closed in (around such a piece) is filled: each limb one closed skin.
pub fn separate(grid: &Grid, inside: &mut [bool], limbs: &Limbs, skin: &Skin) -> Vec<bool> {
    let before = inside.to_vec();
    // The cut first: the carving goes in from it as from the outside.
    let cut = cut_between_limbs(grid, inside, limbs);
    let carved = carve_folds(grid, inside, limbs, skin);
    // Specks (a clump of outliers) go whether or not anything was cut.
    drop_islands(grid, &before, inside);
    if carved || cut.iter().any(|&c| c) {
        fill_pockets(grid, inside);
    }
    cut
}

/// Where the scan's points lie: the distance from a place to the nearest.
pub type Skin<'a> = dyn Fn(Vec3) -> f32 + Sync + 'a;

/// Takes out of `inside` the nodes beyond the skin that the outside reaches: no point
/// within a lattice step of the node, and the straight way from it to its nearest bone
/// passes through the points (within half a step of one). These fill a fold the scanner could not look into —
/// belly over thighs in a crouch, an arm against the chest — where the solid, closed
/// over the fold's mouth, spans it; inside the body the way to the bone meets no skin.
/// Whether any node was taken.
fn carve_folds(grid: &Grid, inside: &mut [bool], limbs: &Limbs, skin: &Skin) -> bool {
    let step = grid.size;
    let beyond = |i: usize| {
        let p = grid.centre(grid.cell(i));
        let d = skin(p);
        d > step && meets_skin(p, limbs.nearest(p).0, d, 0.5 * step, skin)
    };
    // From the outside in, a layer at a time: only nodes beside the outside or beside a
    // carved node are asked (a carving closed in would be filled again), so the body's
    // inside, behind its seen skin, costs nothing.
    let mut asked = vec![false; grid.len()];
    let mut layer: Vec<usize> = (0..grid.len())
        .filter(|&i| inside[i] && around(grid, i).any(|j| !inside[j]))
        .collect();
    let mut any = false;
    while !layer.is_empty() {
        for &i in &layer {
            asked[i] = true;
        }
        let carved: Vec<usize> = layer.into_par_iter().filter(|&i| beyond(i)).collect();
        for &i in &carved {
            inside[i] = false;
        }
        any |= !carved.is_empty();
        let mut next: Vec<usize> = carved
            .iter()
            .flat_map(|&i| around(grid, i))
            .filter(|&j| inside[j] && !asked[j])
            .collect();
        next.sort_unstable();
        next.dedup();
        layer = next;
    }
    any
}

/// The nodes joined to node `i` by the tetrahedra's edges (14 at most).
fn around(grid: &Grid, i: usize) -> impl Iterator<Item = usize> + '_ {
    let c = grid.cell(i);
    TET_EDGES
        .into_iter()
        .flat_map(move |o| [c + o, c - o])
        .filter(|&n| grid.contains(n))
        .map(|n| grid.index(n))
}

/// Whether the way from `p` (its distance to the skin `d`) to `q` comes within `near`
/// of the skin. Each stride is as long as the distance to the skin allows without
/// passing a point by (the distance less `near`), a quarter of a step at least, so
/// the way through empty space and the body's inside takes a few queries.
fn meets_skin(p: Vec3, q: Vec3, d: f32, near: f32, skin: &Skin) -> bool {
    let length = (q - p).length();
    let mut t = (d - near).max(0.5 * near);
    while t < length {
        let d = skin(p.lerp(q, t / length));
        if d <= near {
            return true;
        }
        t += (d - near).max(0.5 * near);
    }
    false
}

/// The cut of [`separate`], alone.
fn cut_between_limbs(grid: &Grid, inside: &mut [bool], limbs: &Limbs) -> Vec<bool> {
    let label: Vec<u8> = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            if inside[i] {
                limbs.at(grid.centre(grid.cell(i)))
            } else {
                TRUNK
            }
        })
        .collect();
    let cut: Vec<bool> = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            let own = label[i];
            if !inside[i] || own == TRUNK {
                return false;
            }
            let c = grid.cell(i);
            neighbours26().iter().any(|&(d, _)| {
                let n = c + d;
                grid.contains(n) && {
                    let j = grid.index(n);
                    let other = label[j];
                    inside[j] && other != TRUNK && other < own
                }
            })
        })
        .collect();
    for (v, &c) in inside.iter_mut().zip(&cut) {
        if c {
            *v = false;
        }
    }
    cut
}

/// Pieces of fewer nodes than this are specks: a clump of outliers, a crumb the
/// smoothing would fold into itself.
const SPECK: u32 = 27;

/// Of the nodes of each piece of `before`, only the largest piece of `inside` stays, and
/// only if it is more than a speck.
fn drop_islands(grid: &Grid, before: &[bool], inside: &mut [bool]) {
    let whole = components(grid, before);
    let parts = components(grid, inside);
    // Per piece of the cut solid: its size, and the piece of the whole it lies in.
    let mut size = vec![0u32; grid.len()];
    for &p in parts.iter().filter(|&&p| p != NONE) {
        size[p as usize] += 1;
    }
    let mut best = vec![NONE; grid.len()];
    for (i, &p) in parts.iter().enumerate() {
        if p as usize == i {
            let w = whole[i] as usize;
            if best[w] == NONE || size[best[w] as usize] < size[i] {
                best[w] = p;
            }
        }
    }
    for (i, v) in inside.iter_mut().enumerate() {
        if *v && (best[whole[i] as usize] != parts[i] || size[parts[i] as usize] < SPECK) {
            *v = false;
        }
    }
}

/// Outside nodes that do not reach the lattice's border become inside.
fn fill_pockets(grid: &Grid, inside: &mut [bool]) {
    let outside: Vec<bool> = inside.iter().map(|&v| !v).collect();
    let pieces = components(grid, &outside);
    let d = grid.dims;
    let mut open = vec![false; grid.len()];
    for (i, &p) in pieces.iter().enumerate() {
        let c = grid.cell(i);
        let border = c.min_element() == 0 || c.x == d.x - 1 || c.y == d.y - 1 || c.z == d.z - 1;
        if p != NONE && border {
            open[p as usize] = true;
        }
    }
    for (i, v) in inside.iter_mut().enumerate() {
        if !*v && !open[pieces[i] as usize] {
            *v = true;
        }
    }
}

/// Not in the mask.
const NONE: u32 = u32::MAX;

/// The pieces of `mask` joined along the edges of the tetrahedra ([`super::tets`]: the
/// three axes, the face diagonals and the main diagonal of the cube split, 14 neighbours),
/// so that they are the pieces the surface has: each node's piece (the smallest index in
/// it), or [`NONE`] outside the mask.
fn components(grid: &Grid, mask: &[bool]) -> Vec<u32> {
    let mut sets = crate::geometry::DisjointSets::new(grid.len());
    for i in (0..grid.len()).filter(|&i| mask[i]) {
        let c = grid.cell(i);
        // The 7 edges forward from this node; the other 7 link back to it.
        for n in TET_EDGES.map(|o| c + o) {
            if grid.contains(n) && mask[grid.index(n)] {
                sets.union(i, grid.index(n));
            }
        }
    }
    (0..grid.len())
        .map(|i| if mask[i] { sets.find(i) as u32 } else { NONE })
        .collect()
}

/// The tetrahedra's edges out of a node, forward (x, y, z ≥ 0): the three axes, the
/// face diagonals that the split of [`super::tets`] cuts along, the main diagonal.
const TET_EDGES: [IVec3; 7] = [
    IVec3::new(1, 0, 0),
    IVec3::new(0, 1, 0),
    IVec3::new(0, 0, 1),
    IVec3::new(1, 1, 0),
    IVec3::new(1, 0, 1),
    IVec3::new(0, 1, 1),
    IVec3::new(1, 1, 1),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::Joint;
    use crate::surface::tets;

    fn joint(bone: Bone, parent: Option<usize>, position: Vec3, tail: Vec3) -> Joint {
        Joint {
            bone,
            parent,
            position,
            tail,
            confidence: 1.0,
        }
    }

    /// Two legs side by side from a hip bar, as a rig.
    fn legs() -> Rig {
        let v = Vec3::new;
        Rig {
            joints: vec![
                joint(Bone::Hips, None, v(10.0, 20.0, 5.0), v(10.0, 24.0, 5.0)),
                joint(
                    Bone::LeftUpperLeg,
                    Some(0),
                    v(13.0, 20.0, 5.0),
                    v(13.0, 2.0, 5.0),
                ),
                joint(
                    Bone::RightUpperLeg,
                    Some(0),
                    v(7.0, 20.0, 5.0),
                    v(7.0, 2.0, 5.0),
                ),
            ],
            up: Vec3::Y,
            front: Vec3::Z,
            height: 24.0,
        }
    }

    #[test]
    fn two_legs_that_touch_get_a_surface_each_below_the_pelvis() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::new(20, 26, 10),
        };
        // One slab from the hips down: the legs' gap filled in, as a scan leaves it.
        let mut inside: Vec<bool> = (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                (4..=16).contains(&c.x) && (1..=23).contains(&c.y) && (2..=7).contains(&c.z)
            })
            .collect();
        let limbs = Limbs::of_rig(&legs(), |p| p);
        assert_eq!(limbs.at(Vec3::new(14.0, 10.0, 5.0)), 3);
        assert_eq!(limbs.at(Vec3::new(6.0, 10.0, 5.0)), 4);
        assert_eq!(limbs.at(Vec3::new(10.0, 22.0, 5.0)), TRUNK);
        let cut = separate(&grid, &mut inside, &limbs, &|_| 0.0);
        // Only the right leg loses nodes, along the middle, below the pelvis.
        assert!(cut.iter().any(|&c| c));
        for (i, _) in cut.iter().enumerate().filter(|(_, &c)| c) {
            let c = grid.cell(i);
            assert!(c.x == 9 || c.x == 10, "cut at {c}");
            assert!(c.y < 20, "cut at {c}");
        }
        // The surface: one piece still (the pelvis joins the legs), and no triangle
        // has corners in both legs.
        let iso = tets::iso_surface(&grid, &inside);
        assert!(!iso.triangles.is_empty());
        let side = |v: u32| {
            let x = grid.cell(iso.crossings[v as usize].inside).x;
            (x > 10, x < 10)
        };
        for t in &iso.triangles {
            let l = t.iter().any(|&v| side(v).0);
            let r = t.iter().any(|&v| side(v).1);
            let low = t
                .iter()
                .all(|&v| grid.cell(iso.crossings[v as usize].inside).y < 16);
            assert!(!(l && r && low), "triangle across the legs: {t:?}");
        }
    }

    #[test]
    fn the_solid_beyond_the_skin_is_carved_and_the_inside_kept() {
        let grid = Grid {
            origin: Vec3::ZERO,
            size: 1.0,
            dims: IVec3::new(21, 30, 21),
        };
        // A leg along y through (10, _, 10), its skin a tube of radius 5; the solid
        // fills a box of half-width 8 around it, as a scan's fill spans a fold.
        let axis = |p: Vec3| Vec3::new(p.x - 10.0, 0.0, p.z - 10.0).length();
        let mut inside: Vec<bool> = (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                (2..=18).contains(&c.x) && (2..=18).contains(&c.z) && (2..=27).contains(&c.y)
            })
            .collect();
        let rig = Rig {
            joints: vec![joint(
                Bone::LeftUpperLeg,
                None,
                Vec3::new(10.0, 28.0, 10.0),
                Vec3::new(10.0, 1.0, 10.0),
            )],
            up: Vec3::Y,
            front: Vec3::Z,
            height: 30.0,
        };
        let limbs = Limbs::of_rig(&rig, |p| p);
        let skin = |p: Vec3| (axis(p) - 5.0).abs();
        separate(&grid, &mut inside, &limbs, &skin);
        for (i, &v) in inside.iter().enumerate() {
            let c = grid.cell(i);
            if !(4..=25).contains(&c.y) {
                continue;
            }
            let r = axis(grid.centre(c));
            if r < 3.5 {
                assert!(v, "inside the tube, kept: {c}");
            }
            if r > 6.5 && (2..=18).contains(&c.x) && (2..=18).contains(&c.z) {
                assert!(!v, "beyond the skin, carved: {c}");
            }
        }
    }
}
