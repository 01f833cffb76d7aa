//! Skin weights by bone heat (Baran & Popović 2007): for every bone j, the equilibrium
//! of heat diffusing over the surface while each point is warmed by its nearest visible
//! bone, `(−Δ + H) w_j = H p_j` with `H_ii = c / d_i²` (d_i the distance to that bone)
//! and `p_ij = 1` where j is that bone.
//!
//! - Domain. Meshes up to [`DIRECT_LIMIT`] vertices are solved on their own vertices:
//!   duplicate positions welded, a cotangent Laplacian (negative cotangents clamped to
//!   zero, degenerate triangles skipped, non-manifold edges summed) with lumped areas.
//!   Larger meshes and every cloud are solved on a proxy: one node per occupied voxel
//!   and nearest visible bone (about [`PROXY_TARGET`] nodes), linked by the mesh's edges
//!   or, for a cloud, by its k nearest neighbours (kiddo), with a graph Laplacian. Each
//!   vertex then takes the inverse-distance blend of its own node and that node's
//!   neighbours.
//! - Bones as territories. A bone's territory is its segment, except that the head's
//!   starts down the neck, the neck's a little below its joint and the foot's up the
//!   shin ([`boundary_shift`]), the pelvis reaches out to the hip joints, and tilted
//!   planes through the shoulder, hip and head joints split a bone from its parent (the
//!   deltoid goes with the arm, the armpit with the torso; the flank over the hip with
//!   the thigh, the groin with the pelvis; the jaw with the head, the nape with the
//!   neck). This puts each bone's heat where the artists' body segments are.
//! - Visibility: a bone point is visible from a point when samples along the segment
//!   between them (one per voxel, the ends excluded) all lie in the body's voxel solid:
//!   the cells holding surface, plus the cells with surface beyond them in five of the
//!   six axis directions (so holes do not empty it). Fingers, toes and ears are thinner
//!   than a voxel: an extremity bone that is nearest wins over a visible bone of its own
//!   chain. A mesh vertex must also face away from its bone (its normal within about 30°
//!   of the direction from the bone), which keeps a chest that an arm lies against with
//!   the chest. A point that sees no bone is warmed by its nearest one at a tenth of
//!   the heat, so holes and loose islands are still weighted.
//! - Body parts: every bone belongs to a chain (torso with neck and head, each arm with
//!   its shoulder, each leg). A point takes weight only from its nearest visible bone's
//!   chain, plus chest and spine at an arm's root, hips and spine at a leg's root, and,
//!   for a torso point, the shoulders, upper arms and upper legs. Graph edges between
//!   points of unrelated bones (on two different limbs, or more than two steps apart in
//!   the hierarchy) are cut, so heat does not jump between touching parts. A patch of
//!   one part inside another (fingers of one hand taken by the other hand's bones where
//!   the hands meet) goes to the part around it.
//! - Solver: the systems share one matrix and are solved together by conjugate
//!   gradients with a Jacobi preconditioner, started from the solution on a coarser
//!   level (voxel clusters of a quarter as many nodes, recursively, down to a few
//!   thousand), which removes the slow smooth part of the error.
//! - Each vertex keeps its four strongest allowed bones; weights under [`MIN_WEIGHT`]
//!   are dropped and the rest normalised to 1.

use crate::geometry::Geometry;
use crate::humanoid::{Bone, Rig};
use crate::skeleton::voxel::{self, Grid};
use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// Per vertex: up to four (joint index, weight), weights summing to 1.
pub type Weights = Vec<[(u16, f32); 4]>;

pub use crate::geometry::{closest_on_segment, segment_distance};

/// Meshes with at most this many (welded) vertices are solved on their vertices.
pub const DIRECT_LIMIT: usize = 20_000;
/// Nodes aimed at when solving on a proxy.
pub const PROXY_TARGET: usize = 12_000;
/// Neighbours per proxy node of a cloud.
const KNN: usize = 8;
/// The heat constant c of H = c / d² (the diffusion length is about d / √c: the
/// transition at a joint spans about a limb's radius).
const HEAT: f32 = 3.0;
/// Heat factor for points that see no bone.
const HIDDEN_HEAT: f32 = 0.1;
/// Weights below this are dropped.
pub const MIN_WEIGHT: f32 = 0.02;
/// Joints beyond this many are ignored (a humanoid rig has 21).
const MAX_JOINTS: usize = 64;
/// Nearest bones tried for visibility before falling back to the nearest one.
const VISIBILITY_TRIES: usize = 6;
/// Stop when the preconditioned residual is this fraction of the right-hand side's.
const TOLERANCE: f64 = 1e-2;
const MAX_ITERATIONS: usize = 500;

/// The chain a bone belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    Torso,
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
}

fn part(b: Bone) -> Part {
    use Bone::*;
    match b {
        Hips | Spine | Chest | Neck | Head => Part::Torso,
        LeftShoulder | LeftUpperArm | LeftLowerArm | LeftHand => Part::LeftArm,
        RightShoulder | RightUpperArm | RightLowerArm | RightHand => Part::RightArm,
        LeftUpperLeg | LeftLowerLeg | LeftFoot | LeftToes => Part::LeftLeg,
        RightUpperLeg | RightLowerLeg | RightFoot | RightToes => Part::RightLeg,
    }
}

/// Whether a point whose nearest visible bone is `near` may take weight from `other`.
fn may_take(near: Bone, other: Bone) -> bool {
    use Bone::*;
    let (pn, po) = (part(near), part(other));
    if pn == po {
        return true;
    }
    match pn {
        Part::Torso => matches!(
            other,
            LeftShoulder
                | RightShoulder
                | LeftUpperArm
                | RightUpperArm
                | LeftUpperLeg
                | RightUpperLeg
        ),
        Part::LeftArm | Part::RightArm => matches!(other, Chest | Spine),
        Part::LeftLeg | Part::RightLeg => matches!(other, Hips | Spine),
    }
}

/// Steps between two bones in the hierarchy.
fn hierarchy_distance(a: Bone, b: Bone) -> usize {
    let mut up_a = Vec::with_capacity(8);
    let mut x = Some(a);
    while let Some(bone) = x {
        up_a.push(bone);
        x = bone.parent();
    }
    let mut y = Some(b);
    let mut steps_b = 0;
    while let Some(bone) = y {
        if let Some(steps_a) = up_a.iter().position(|&u| u == bone) {
            return steps_a + steps_b;
        }
        steps_b += 1;
        y = bone.parent();
    }
    usize::MAX
}

/// Whether heat may flow between neighbours whose nearest bones are `a` and `b`.
fn linked(a: Bone, b: Bone) -> bool {
    let (pa, pb) = (part(a), part(b));
    if pa != Part::Torso && pb != Part::Torso && pa != pb {
        return false;
    }
    hierarchy_distance(a, b) <= 2
}

/// How far back along the parent bone (fraction of the standing height) a bone's
/// territory starts. The artists' segments give the head the whole jaw, which hangs
/// below the skull-base joint, start the neck a little below its joint, and give the
/// foot the ankle.
fn boundary_shift(b: Bone) -> f32 {
    use Bone::*;
    match b {
        Head => 0.04,
        Neck => 0.015,
        LeftFoot | RightFoot => 0.02,
        _ => 0.0,
    }
}

/// Tilt (tangent of the angle) of the plane between the torso and an upper arm: from
/// across the arm's axis towards the body's up, so the deltoid over the shoulder goes
/// with the arm and the armpit below stays with the torso.
const SHOULDER_TILT: f32 = 1.0;
/// Tilt of the plane between the pelvis and a thigh, towards the outside: the flank
/// over the hip joint goes with the thigh, the groin only below it.
const HIP_TILT: f32 = 0.6;
/// Tilt of the plane between the neck and the head, towards the front: the jaw and chin
/// go with the head, the nape stays with the neck.
const HEAD_TILT: f32 = 0.5;
/// A bone is only taken by a mesh vertex that faces away from it: the angle between the
/// vertex normal and the direction from the bone has a cosine of at least this. Where an
/// arm lies against the chest, the chest's vertices face away from the chest bones,
/// not from the arm.
const FACING: f32 = 0.85;

/// A plane between two bones' territories: points on the normal's side go to `distal`.
#[derive(Clone, Copy, Debug)]
struct Cut {
    proximal: u16,
    distal: u16,
    point: Vec3,
    normal: Vec3,
}

/// Segments of one bone's territory (a polyline, plus branches into children).
#[derive(Clone, Copy, Debug)]
struct Shape {
    segs: [(Vec3, Vec3); 6],
    len: usize,
}

impl Shape {
    fn push(&mut self, a: Vec3, b: Vec3) {
        if self.len < self.segs.len() {
            self.segs[self.len] = (a, b);
            self.len += 1;
        }
    }
    /// Distance from `p` and the nearest point.
    fn closest(&self, p: Vec3) -> (f32, Vec3) {
        let mut best = (f32::INFINITY, p);
        for &(a, b) in &self.segs[..self.len] {
            let q = closest_on_segment(p, a, b);
            let d = (q - p).length();
            if d < best.0 {
                best = (d, q);
            }
        }
        best
    }
}

/// The rig's bones as territories, with the part rules as tables indexed by joint.
struct Bones {
    shapes: Vec<Shape>,
    part: Vec<Part>,
    /// Extremities: hands, feet, toes, head.
    thin: Vec<bool>,
    /// Tilted planes that decide between a limb's root bone and its parent.
    cuts: Vec<Cut>,
    /// `allowed[near * m + other]`.
    allowed: Vec<bool>,
    /// `linked[a * m + b]`.
    linked: Vec<bool>,
}

impl Bones {
    fn new(rig: &Rig, height: f32) -> Bones {
        let joints = &rig.joints[..rig.joints.len().min(MAX_JOINTS)];
        let m = joints.len();
        let mut allowed = vec![false; m * m];
        let mut link = vec![false; m * m];
        for (a, ja) in joints.iter().enumerate() {
            for (b, jb) in joints.iter().enumerate() {
                allowed[a * m + b] = may_take(ja.bone, jb.bone);
                link[a * m + b] = linked(ja.bone, jb.bone);
            }
        }
        let parent = |j: usize| joints[j].parent.filter(|&p| p < m && p != j);
        // A child continues its parent's line when it starts at the parent's tail.
        let close = |a: Vec3, b: Vec3| (a - b).length() <= 1e-4 * height.max(1e-12);
        let continues =
            |j: usize| parent(j).is_some_and(|p| close(joints[p].tail, joints[j].position));
        // Where each bone's territory starts: its head, or back along its parent.
        let start: Vec<Vec3> = (0..m)
            .map(|j| {
                let head = joints[j].position;
                match parent(j) {
                    Some(p) if continues(j) => {
                        let back = joints[p].position - head;
                        let l = back.length();
                        if l > 0.0 {
                            head + back * (boundary_shift(joints[j].bone) * height / l).min(0.9)
                        } else {
                            head
                        }
                    }
                    _ => head,
                }
            })
            .collect();
        let mut shapes = vec![
            Shape {
                segs: [(Vec3::ZERO, Vec3::ZERO); 6],
                len: 0
            };
            m
        ];
        for (j, shape) in shapes.iter_mut().enumerate() {
            let (head, tail) = (joints[j].position, joints[j].tail);
            if !close(start[j], head) {
                shape.push(start[j], head);
            }
            // Up to where the main child's territory starts.
            let main = (0..m).find(|&c| parent(c) == Some(j) && continues(c));
            shape.push(head, main.map_or(tail, |c| start[c]));
            // Children starting off the bone's line (the legs at the hips): the bone
            // reaches out to them, the way the pelvis reaches the hip joints.
            for c in (0..m).filter(|&c| parent(c) == Some(j) && !continues(c)) {
                let h = joints[c].position;
                shape.push(closest_on_segment(h, head, tail), h);
            }
        }
        // Planes through the shoulder and hip joints, tilted from across the limb's
        // axis, decide between the limb's root bone and its parent.
        let mut cuts = Vec::new();
        for (d, jd) in joints.iter().enumerate() {
            let arm = matches!(jd.bone, Bone::LeftUpperArm | Bone::RightUpperArm);
            let leg = matches!(jd.bone, Bone::LeftUpperLeg | Bone::RightUpperLeg);
            let Some(p) = parent(d) else { continue };
            let axis = (jd.tail - jd.position).normalize_or_zero();
            let (toward, t) = if arm {
                (rig.up, SHOULDER_TILT)
            } else if leg {
                (jd.position - joints[p].position, HIP_TILT)
            } else if jd.bone == Bone::Head {
                (rig.front, HEAD_TILT)
            } else {
                continue;
            };
            let side = (toward - axis * toward.dot(axis)).normalize_or_zero();
            let normal = (axis + side * t).normalize_or_zero();
            if normal == Vec3::ZERO {
                continue;
            }
            cuts.push(Cut {
                proximal: p as u16,
                distal: d as u16,
                point: start[d],
                normal,
            });
        }
        Bones {
            cuts,
            shapes,
            part: joints.iter().map(|j| part(j.bone)).collect(),
            thin: joints
                .iter()
                .map(|j| {
                    use Bone::*;
                    matches!(
                        j.bone,
                        LeftHand | RightHand | LeftFoot | RightFoot | LeftToes | RightToes | Head
                    )
                })
                .collect(),
            allowed,
            linked: link,
        }
    }
    fn len(&self) -> usize {
        self.shapes.len()
    }
    fn allows(&self, near: u16, other: usize) -> bool {
        self.allowed[near as usize * self.len() + other]
    }
    fn links(&self, a: u16, b: u16) -> bool {
        self.linked[a as usize * self.len() + b as usize]
    }
}

/// The body as a voxel solid, for visibility.
struct Solid {
    grid: Grid,
    inside: Vec<bool>,
}

/// Largest visibility grid, in cells.
const MAX_CELLS: usize = 8_000_000;

impl Solid {
    fn new(g: &Geometry, height: f32) -> Solid {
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

/// Gives stray patches back to the part around them. A patch is a connected set of
/// nodes of one part (over `edges`) that is not the largest of its part yet touches
/// other parts (a few fingers of one hand taken by the other hand's bones, where two
/// hands meet); its nodes move to the part they share the most edges with, on that
/// part's nearest bone. Separate islands (no edge to another part) are left alone.
fn clean_parts(pos: &[Vec3], near: &mut [Near], edges: &[(u32, u32)], bones: &Bones) {
    let n = near.len();
    let part_of = |nv: &Near| bones.part[nv.bone as usize] as usize;
    let mut root: Vec<u32> = (0..n as u32).collect();
    fn find(root: &mut [u32], mut x: u32) -> u32 {
        while root[x as usize] != x {
            root[x as usize] = root[root[x as usize] as usize];
            x = root[x as usize];
        }
        x
    }
    for &(i, j) in edges {
        if part_of(&near[i as usize]) == part_of(&near[j as usize]) {
            let (a, b) = (find(&mut root, i), find(&mut root, j));
            if a != b {
                root[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let comp: Vec<u32> = (0..n as u32).map(|i| find(&mut root, i)).collect();
    let mut size = vec![0u32; n];
    for &c in &comp {
        size[c as usize] += 1;
    }
    // The largest component of each part.
    let mut largest = [(0u32, u32::MAX); 5];
    for i in 0..n {
        let (c, p) = (comp[i], part_of(&near[i]));
        if c as usize == i && size[i] > largest[p].0 {
            largest[p] = (size[i], c);
        }
    }
    // Edges from each stray component to each other part.
    let mut votes: std::collections::HashMap<u32, [u32; 5]> = Default::default();
    for &(i, j) in edges {
        for (a, b) in [(i as usize, j as usize), (j as usize, i as usize)] {
            let (pa, pb) = (part_of(&near[a]), part_of(&near[b]));
            if pa != pb && largest[pa].1 != comp[a] {
                votes.entry(comp[a]).or_insert([0; 5])[pb] += 1;
            }
        }
    }
    let parts = [
        Part::Torso,
        Part::LeftArm,
        Part::RightArm,
        Part::LeftLeg,
        Part::RightLeg,
    ];
    for i in 0..n {
        let Some(v) = votes.get(&comp[i]) else {
            continue;
        };
        let Some((best, _)) = v.iter().enumerate().max_by_key(|&(_, c)| *c) else {
            continue;
        };
        let target = parts[best];
        let nearest = (0..bones.len())
            .filter(|&j| bones.part[j] == target)
            .map(|j| (bones.shapes[j].closest(pos[i]).0, j))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((d, j)) = nearest {
            near[i] = Near {
                bone: j as u16,
                dist: d,
                visible: near[i].visible,
            };
        }
    }
}

/// Area-weighted vertex normals (zero where a vertex has no triangle).
fn vertex_normals(pos: &[Vec3], tris: impl Iterator<Item = [u32; 3]>) -> Vec<Vec3> {
    let mut nrm = vec![Vec3::ZERO; pos.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let f = (b - a).cross(c - a);
        if f.is_finite() {
            for i in t {
                nrm[i as usize] += f;
            }
        }
    }
    nrm.iter().map(|v| v.normalize_or_zero()).collect()
}

/// Greater than zero (false for NaN).
fn positive(x: f32) -> bool {
    x > 0.0
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in points.iter().filter(|p| p.is_finite()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if lo.x > hi.x {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (lo, hi)
    }
}

/// A point's nearest visible bone.
#[derive(Clone, Copy, Debug)]
struct Near {
    bone: u16,
    dist: f32,
    visible: bool,
}

/// The bone whose territory a point at `p` (with outward `normal`, or zero when
/// unknown) belongs to: the nearest one that it sees and faces away from (or failing
/// that, sees), then the tilted planes between limb roots and their parents.
fn nearest_visible(p: Vec3, normal: Vec3, bones: &Bones, solid: &Solid) -> Near {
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
    let m = bones.len();
    let mut order = [(f32::INFINITY, 0u16, Vec3::ZERO); MAX_JOINTS];
    for (j, shape) in bones.shapes.iter().enumerate() {
        let (d, q) = shape.closest(p);
        order[j] = (if d.is_nan() { f32::INFINITY } else { d }, j as u16, q);
    }
    let order = &mut order[..m];
    order.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let faces = |q: Vec3| normal == Vec3::ZERO || (p - q).dot(normal) >= FACING * (p - q).length();
    let first = order
        .iter()
        .take(VISIBILITY_TRIES)
        .find(|&&(_, _, q)| faces(q) && solid.sees(p, q))
        .or_else(|| {
            order
                .iter()
                .take(VISIBILITY_TRIES)
                .find(|&&(_, _, q)| solid.sees(p, q))
        });
    if let Some(&(d, j, _)) = first {
        // Fingers, toes and ears are thinner than the voxels: an extremity's bone that
        // is nearest still wins over a visible bone of its own chain.
        let (d0, j0, _) = order[0];
        let (d, j) = if bones.thin[j0 as usize] && bones.part[j0 as usize] == bones.part[j as usize]
        {
            (d0, j0)
        } else {
            (d, j)
        };
        return Near {
            bone: j,
            dist: d,
            visible: true,
        };
    }
    Near {
        bone: order[0].1,
        dist: order[0].0,
        visible: false,
    }
}

/// One level of the heat problem: nodes, their nearest visible bones, the stiffness as
/// symmetric edges (i < j, weight ≥ 0) and the heat term (mass × H) per node.
struct Level {
    pos: Vec<Vec3>,
    near: Vec<Near>,
    edges: Vec<(u32, u32, f32)>,
    heat: Vec<f32>,
}

/// The heat term of each node: its mass times H = c / d², d the distance to its nearest
/// visible bone (a tenth of that where no bone is visible).
fn heat_of(near: &[Near], mass: &[f32], height: f32) -> Vec<f32> {
    // A bone passing through a point would make H unbounded.
    let floor = height / 200.0;
    let d: Vec<f32> = near
        .iter()
        .map(|nv| {
            if nv.dist.is_finite() {
                nv.dist.max(floor)
            } else {
                height
            }
        })
        .collect();
    near.iter()
        .zip(mass)
        .zip(&d)
        .map(|((nv, &mass), &dist)| {
            let hidden = if nv.visible { 1.0 } else { HIDDEN_HEAT };
            mass * HEAT / (dist * dist) * hidden
        })
        .collect()
}

/// The level the weights are read from, and how the input's vertices map to it.
struct Domain {
    level: Level,
    /// Input vertex → node.
    owner: Vec<u32>,
    /// Whether vertices blend their node with its neighbours (a proxy).
    blend: bool,
    /// Smoothing length for the blend.
    cell: f32,
}

/// Skin weights for a mesh (triangles non-empty: diffusion over the surface) or a point
/// cloud (diffusion over a k-nearest-neighbour graph). Every vertex gets between one and
/// four joints (indices into `rig.joints`) with weights summing to 1. A rig without
/// joints gives all-zero weights.
pub fn skin_weights(geometry: &Geometry, rig: &Rig) -> Weights {
    let n = geometry.positions.len();
    let (lo, hi) = bounds(&geometry.positions);
    let height = if rig.height.is_finite() && rig.height > 0.0 {
        rig.height
    } else {
        (hi - lo).max_element().max(f32::MIN_POSITIVE)
    };
    let bones = Bones::new(rig, height);
    let m = bones.len();
    if m == 0 || n == 0 {
        return vec![[(0, 0.0); 4]; n];
    }
    let solid = Solid::new(geometry, height);
    let domain = if geometry.is_mesh() && n <= DIRECT_LIMIT {
        mesh_domain(geometry, &bones, &solid, height)
    } else {
        proxy_domain(geometry, &bones, &solid, height)
    };
    let node_weights = solve(&domain.level, &bones, height, 0);
    transfer(geometry, &domain, &bones, &node_weights)
}

/// p: one per node on its nearest visible bone.
fn indicator(near: &[Near], m: usize) -> Vec<f32> {
    let mut x = vec![0.0f32; near.len() * m];
    for (i, nv) in near.iter().enumerate() {
        x[i * m + nv.bone as usize] = 1.0;
    }
    x
}

/// The mesh's own vertices (duplicates welded) with a cotangent Laplacian.
fn mesh_domain(g: &Geometry, bones: &Bones, solid: &Solid, height: f32) -> Domain {
    let n = g.positions.len();
    // Weld exact duplicates (−0 and +0 alike).
    let mut keyed: Vec<([u32; 3], u32)> = g
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| ((*p + Vec3::ZERO).to_array().map(f32::to_bits), i as u32))
        .collect();
    keyed.sort_unstable();
    let mut owner = vec![0u32; n];
    let mut pos = Vec::with_capacity(n);
    for (k, &(key, i)) in keyed.iter().enumerate() {
        if k == 0 || keyed[k - 1].0 != key {
            pos.push(g.positions[i as usize]);
        }
        owner[i as usize] = (pos.len() - 1) as u32;
    }
    let normals = vertex_normals(
        &pos,
        g.triangles
            .iter()
            .filter(|t| t.iter().all(|&i| (i as usize) < n))
            .map(|t| t.map(|i| owner[i as usize])),
    );
    let near: Vec<Near> = pos
        .par_iter()
        .zip(&normals)
        .map(|(p, n)| nearest_visible(*p, *n, bones, solid))
        .collect();
    let mut mass = vec![0.0f32; pos.len()];
    let mut edges: Vec<(u32, u32, f32)> = Vec::with_capacity(g.triangles.len() * 3);
    for t in &g.triangles {
        if t.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let v = t.map(|i| owner[i as usize]);
        if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
            continue;
        }
        let p = v.map(|i| pos[i as usize]);
        let double_area = (p[1] - p[0]).cross(p[2] - p[0]).length();
        if !(double_area.is_finite() && double_area > 0.0) {
            continue;
        }
        for k in 0..3 {
            mass[v[k] as usize] += double_area / 6.0;
            // The corner at k weighs the opposite edge; clamped so the matrix stays an
            // M-matrix (obtuse corners would give negative weights).
            let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            let cot = (a.dot(b) / double_area).clamp(0.0, 20.0);
            let (i, j) = (v[(k + 1) % 3], v[(k + 2) % 3]);
            edges.push((i.min(j), i.max(j), 0.5 * cot + 1e-3));
        }
    }
    let edges = merge_edges(edges);
    let mut near = near;
    let links: Vec<(u32, u32)> = edges.iter().map(|&(i, j, _)| (i, j)).collect();
    clean_parts(&pos, &mut near, &links, bones);
    let edges: Vec<_> = edges
        .into_iter()
        .filter(|&(i, j, _)| bones.links(near[i as usize].bone, near[j as usize].bone))
        .collect();
    // Vertices without area (loose, or only on degenerate triangles) take the mean.
    let (sum, count) = mass
        .iter()
        .filter(|&&a| a > 0.0)
        .fold((0.0f32, 0usize), |(s, c), &a| (s + a, c + 1));
    let mean = if count > 0 { sum / count as f32 } else { 1.0 };
    for a in &mut mass {
        if !positive(*a) {
            *a = mean;
        }
    }
    let heat = heat_of(&near, &mass, height);
    Domain {
        level: Level {
            pos,
            near,
            edges,
            heat,
        },
        owner,
        blend: false,
        cell: 0.0,
    }
}

/// Sums the weights of repeated edges.
fn merge_edges(mut edges: Vec<(u32, u32, f32)>) -> Vec<(u32, u32, f32)> {
    edges.par_sort_unstable_by_key(|e| (e.0, e.1));
    let mut out: Vec<(u32, u32, f32)> = Vec::with_capacity(edges.len() / 2);
    for e in edges {
        match out.last_mut() {
            Some(last) if last.0 == e.0 && last.1 == e.1 => last.2 += e.2,
            _ => out.push(e),
        }
    }
    out
}

/// Points grouped by voxel and nearest bone.
struct Clusters {
    /// Point → cluster.
    owner: Vec<u32>,
    pos: Vec<Vec3>,
    near: Vec<Near>,
    cell: f32,
}

/// Groups points into one cluster per occupied cell and nearest bone, with a cell size
/// that gives about `target` clusters (a first guess `cell`, corrected once).
fn cluster(points: &[Vec3], near: &[Near], bones: &Bones, target: usize, cell: f32) -> Clusters {
    let n = points.len();
    let (lo, hi) = bounds(points);
    let extent = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    // Cell coordinates have 19 bits.
    let mut cell = cell.max(extent / 500_000.0);
    if !(cell.is_finite() && cell > 0.0) {
        cell = extent / 60.0;
    }
    let keys_for = |cell: f32| -> Vec<u64> {
        points
            .par_iter()
            .zip(near)
            .map(|(p, nv)| {
                let c = ((*p - lo) / cell).floor();
                let c = if c.is_finite() { c } else { Vec3::ZERO };
                let c = c.clamp(Vec3::ZERO, Vec3::splat(((1u32 << 19) - 1) as f32));
                let (x, y, z) = (c.x as u64, c.y as u64, c.z as u64);
                (x << 45) | (y << 26) | (z << 7) | (nv.bone as u64 & 0x7f)
            })
            .collect()
    };
    let mut keys = keys_for(cell);
    let distinct = {
        let mut k = keys.clone();
        k.par_sort_unstable();
        k.dedup();
        k.len()
    };
    let ratio = (distinct as f32 / target.max(1) as f32).sqrt();
    if !(0.85..=1.2).contains(&ratio) && ratio > 0.0 {
        cell = (cell * ratio).max(extent / 500_000.0);
        keys = keys_for(cell);
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.par_sort_unstable_by_key(|&i| (keys[i as usize], i));
    let mut owner = vec![0u32; n];
    let mut pos: Vec<Vec3> = Vec::new();
    let mut counts: Vec<(u32, u32)> = Vec::new(); // (points, visible points)
    let mut bone_of: Vec<u16> = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        let i = i as usize;
        if k == 0 || keys[order[k - 1] as usize] != keys[i] {
            pos.push(Vec3::ZERO);
            counts.push((0, 0));
            bone_of.push(near[i].bone);
        }
        let c = pos.len() - 1;
        owner[i] = c as u32;
        pos[c] += points[i];
        counts[c].0 += 1;
        counts[c].1 += near[i].visible as u32;
    }
    for (p, &(c, _)) in pos.iter_mut().zip(&counts) {
        *p /= c.max(1) as f32;
    }
    let near = (0..pos.len())
        .map(|k| Near {
            bone: bone_of[k],
            dist: bones.shapes[bone_of[k] as usize].closest(pos[k]).0,
            visible: 2 * counts[k].1 >= counts[k].0,
        })
        .collect();
    Clusters {
        owner,
        pos,
        near,
        cell,
    }
}

/// Graph Laplacian weights for the links (i < j or not, repeats allowed) between nodes,
/// without the links between unrelated bones: w_ij = (2/k_i + 2/k_j) / |x_i − x_j|²,
/// k the degrees, so that the sum over neighbours approximates the Laplace–Beltrami
/// operator on a surface.
fn graph_edges(
    pos: &[Vec3],
    near: &[Near],
    raw: Vec<(u32, u32)>,
    bones: &Bones,
    cell: f32,
) -> Vec<(u32, u32, f32)> {
    let mut raw: Vec<(u32, u32)> = raw
        .into_iter()
        .filter(|&(i, j)| i != j && bones.links(near[i as usize].bone, near[j as usize].bone))
        .map(|(i, j)| (i.min(j), i.max(j)))
        .collect();
    raw.par_sort_unstable();
    raw.dedup();
    let mut degree = vec![0u32; pos.len()];
    for &(i, j) in &raw {
        degree[i as usize] += 1;
        degree[j as usize] += 1;
    }
    let floor = (0.1 * cell).powi(2).max(f32::MIN_POSITIVE);
    raw.into_iter()
        .map(|(i, j)| {
            let d2 = (pos[i as usize] - pos[j as usize])
                .length_squared()
                .max(floor);
            let ki = degree[i as usize].max(1) as f32;
            let kj = degree[j as usize].max(1) as f32;
            (i, j, (2.0 / ki + 2.0 / kj) / d2)
        })
        .collect()
}

/// Voxel clusters linked by the mesh's edges or by k nearest neighbours, with a graph
/// Laplacian.
fn proxy_domain(g: &Geometry, bones: &Bones, solid: &Solid, height: f32) -> Domain {
    let n = g.positions.len();
    let normals = if g.is_mesh() {
        vertex_normals(
            &g.positions,
            g.triangles
                .iter()
                .filter(|t| t.iter().all(|&i| (i as usize) < n))
                .copied(),
        )
    } else {
        vec![Vec3::ZERO; n]
    };
    let near: Vec<Near> = g
        .positions
        .par_iter()
        .zip(&normals)
        .map(|(p, nv)| nearest_visible(*p, *nv, bones, solid))
        .collect();
    let c = cluster(&g.positions, &near, bones, PROXY_TARGET, height / 60.0);
    let raw: Vec<(u32, u32)> = if g.is_mesh() {
        g.triangles
            .par_iter()
            .filter(|t| t.iter().all(|&i| (i as usize) < n))
            .flat_map_iter(|t| {
                let v = t.map(|i| c.owner[i as usize]);
                [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])]
            })
            .collect()
    } else {
        knn_edges(&c.pos, 3.0 * c.cell)
    };
    let mut c = c;
    clean_parts(&c.pos, &mut c.near, &raw, bones);
    let edges = graph_edges(&c.pos, &c.near, raw, bones, c.cell);
    let heat = heat_of(&c.near, &vec![1.0; c.pos.len()], height);
    Domain {
        level: Level {
            pos: c.pos,
            near: c.near,
            edges,
            heat,
        },
        owner: c.owner,
        blend: true,
        cell: c.cell,
    }
}

/// Symmetric k-nearest-neighbour links no longer than `max_len`.
fn knn_edges(pos: &[Vec3], max_len: f32) -> Vec<(u32, u32)> {
    if pos.len() < 2 {
        return Vec::new();
    }
    let pts: Vec<[f32; 3]> = pos.iter().map(|p| p.to_array()).collect();
    let tree: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(&pts);
    let max2 = max_len * max_len;
    let k = std::num::NonZeroUsize::MIN.saturating_add(KNN);
    pts.par_iter()
        .enumerate()
        .flat_map_iter(|(i, q)| {
            tree.nearest_n::<SquaredEuclidean>(q, k)
                .into_iter()
                .filter(move |nb| nb.item as usize != i && nb.distance <= max2)
                .map(move |nb| (i as u32, nb.item as u32))
        })
        .collect()
}

/// Neighbour lists of a graph: (start offsets, neighbours).
fn adjacency(n: usize, edges: &[(u32, u32, f32)]) -> (Vec<usize>, Vec<u32>) {
    let mut start = vec![0usize; n + 1];
    for &(i, j, _) in edges {
        start[i as usize + 1] += 1;
        start[j as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut nbr = vec![0u32; start[n]];
    for &(i, j, _) in edges {
        nbr[fill[i as usize]] = j;
        fill[i as usize] += 1;
        nbr[fill[j as usize]] = i;
        fill[j as usize] += 1;
    }
    (start, nbr)
}

/// Inverse-distance blend, at `p`, of node `o`'s weights and its neighbours', into `acc`.
#[allow(clippy::too_many_arguments)]
fn blend_at(
    p: Vec3,
    o: usize,
    pos: &[Vec3],
    start: &[usize],
    nbr: &[u32],
    w: &[f32],
    m: usize,
    soft: f32,
    acc: &mut [f32],
) {
    acc.iter_mut().for_each(|a| *a = 0.0);
    let mut total = 0.0;
    let mut add = |k: usize| {
        let s = 1.0 / ((p - pos[k]).length_squared() + soft);
        total += s;
        for (a, &v) in acc.iter_mut().zip(&w[k * m..(k + 1) * m]) {
            *a += s * v;
        }
    };
    add(o);
    for &k in &nbr[start[o]..start[o + 1]] {
        add(k as usize);
    }
    if total > 0.0 {
        acc.iter_mut().for_each(|a| *a /= total);
    }
}

/// Nodes on a level under which the system is solved directly (no coarser level).
const COARSEST: usize = 2500;

/// The next coarser level: clusters of about a quarter as many nodes.
fn coarsen(level: &Level, bones: &Bones, height: f32) -> (Level, Vec<u32>, f32) {
    let n = level.pos.len();
    let mean_edge = if level.edges.is_empty() {
        0.0
    } else {
        level
            .edges
            .iter()
            .map(|&(i, j, _)| (level.pos[i as usize] - level.pos[j as usize]).length())
            .sum::<f32>()
            / level.edges.len() as f32
    };
    let (lo, hi) = bounds(&level.pos);
    let guess = if mean_edge > 0.0 {
        2.0 * mean_edge
    } else {
        (hi - lo).max_element() / 60.0
    };
    let c = cluster(&level.pos, &level.near, bones, n / 4, guess);
    let raw: Vec<(u32, u32)> = level
        .edges
        .iter()
        .map(|&(i, j, _)| (c.owner[i as usize], c.owner[j as usize]))
        .collect();
    let edges = graph_edges(&c.pos, &c.near, raw, bones, c.cell);
    let heat = heat_of(&c.near, &vec![1.0; c.pos.len()], height);
    (
        Level {
            pos: c.pos,
            near: c.near,
            edges,
            heat,
        },
        c.owner,
        c.cell,
    )
}

/// Solves the heat equilibrium for every bone on a level, starting from the solution on
/// a coarser level where there is one; returns node × bone weights.
fn solve(level: &Level, bones: &Bones, height: f32, depth: usize) -> Vec<f32> {
    let n = level.pos.len();
    let m = bones.len();
    let mut x0 = None;
    if n > COARSEST && depth < 8 {
        let (coarse, owner, cell) = coarsen(level, bones, height);
        if coarse.pos.len() * 4 < n * 3 {
            let xc = solve(&coarse, bones, height, depth + 1);
            let (start, nbr) = adjacency(coarse.pos.len(), &coarse.edges);
            let soft = (0.5 * cell).powi(2).max(f32::MIN_POSITIVE);
            let mut x = vec![0.0f32; n * m];
            x.par_chunks_mut(m)
                .with_min_len(256)
                .enumerate()
                .for_each(|(i, xi)| {
                    let o = owner[i] as usize;
                    blend_at(level.pos[i], o, &coarse.pos, &start, &nbr, &xc, m, soft, xi)
                });
            x0 = Some(x);
        }
    }
    let x0 = x0.unwrap_or_else(|| indicator(&level.near, m));
    let tol = if depth == 0 {
        TOLERANCE
    } else {
        0.1 * TOLERANCE
    };
    conjugate_gradients(level, m, tol, x0)
}

/// A symmetric matrix in compressed rows: off-diagonal entries and the diagonal.
struct Csr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f32>,
    diag: Vec<f32>,
}

impl Csr {
    fn from_edges(n: usize, edges: &[(u32, u32, f32)], diag: Vec<f32>) -> Csr {
        let mut count = vec![0usize; n + 1];
        for &(i, j, _) in edges {
            count[i as usize + 1] += 1;
            count[j as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let start = count.clone();
        let mut fill = count;
        let mut col = vec![0u32; start[n]];
        let mut val = vec![0.0f32; start[n]];
        let mut diag = diag;
        for &(i, j, w) in edges {
            for (a, b) in [(i, j), (j, i)] {
                let slot = fill[a as usize];
                col[slot] = b;
                val[slot] = -w;
                fill[a as usize] += 1;
            }
            diag[i as usize] += w;
            diag[j as usize] += w;
        }
        Csr {
            start,
            col,
            val,
            diag,
        }
    }

    /// y = A x for `m` right-hand sides stored row by row.
    fn apply(&self, x: &[f32], y: &mut [f32], m: usize) {
        y.par_chunks_mut(m)
            .with_min_len(256)
            .enumerate()
            .for_each(|(i, yi)| {
                let d = self.diag[i];
                for (c, v) in yi.iter_mut().enumerate() {
                    *v = d * x[i * m + c];
                }
                for k in self.start[i]..self.start[i + 1] {
                    let j = self.col[k] as usize;
                    let a = self.val[k];
                    let xj = &x[j * m..j * m + m];
                    for (v, &xv) in yi.iter_mut().zip(xj) {
                        *v += a * xv;
                    }
                }
            });
    }
}

/// Rows per parallel chunk of the vector operations.
const CHUNK: usize = 512;

/// Per column sums over rows of f(row index, column, a, b) products.
fn column_dots(a: &[f32], b: &[f32], m: usize) -> Vec<f64> {
    a.par_chunks(m * CHUNK)
        .zip(b.par_chunks(m * CHUNK))
        .map(|(ca, cb)| {
            let mut s = vec![0.0f32; m];
            for (ra, rb) in ca.chunks(m).zip(cb.chunks(m)) {
                for c in 0..m {
                    s[c] += ra[c] * rb[c];
                }
            }
            s.into_iter().map(f64::from).collect::<Vec<f64>>()
        })
        .reduce(
            || vec![0.0; m],
            |mut x, y| {
                for (u, v) in x.iter_mut().zip(y) {
                    *u += v;
                }
                x
            },
        )
}

/// Conjugate gradients with a Jacobi preconditioner for `(K + M H) x = M H p`, all bones
/// at once, from `x`.
fn conjugate_gradients(d: &Level, m: usize, tolerance: f64, mut x: Vec<f32>) -> Vec<f32> {
    let n = d.pos.len();
    let heat = &d.heat;
    let a = Csr::from_edges(n, &d.edges, heat.clone());
    let mut b = vec![0.0f32; n * m];
    for (i, nv) in d.near.iter().enumerate() {
        b[i * m + nv.bone as usize] = heat[i];
    }
    let dinv: Vec<f32> = a.diag.iter().map(|&v| 1.0 / v.max(1e-30)).collect();
    let mut r = vec![0.0f32; n * m];
    a.apply(&x, &mut r, m);
    r.par_iter_mut().zip(&b).for_each(|(r, &b)| *r = b - *r);
    let precondition = |r: &[f32], z: &mut [f32]| {
        z.par_chunks_mut(m)
            .with_min_len(256)
            .zip(r.par_chunks(m))
            .enumerate()
            .for_each(|(i, (zi, ri))| {
                for (z, &r) in zi.iter_mut().zip(ri) {
                    *z = r * dinv[i];
                }
            });
    };
    let mut z = vec![0.0f32; n * m];
    precondition(&r, &mut z);
    let mut db = vec![0.0f32; n * m];
    precondition(&b, &mut db);
    let goal: Vec<f64> = column_dots(&b, &db, m)
        .into_iter()
        .map(|v| v * tolerance * tolerance)
        .collect();
    let mut p = z.clone();
    let mut rz = column_dots(&r, &z, m);
    let mut q = vec![0.0f32; n * m];
    for _ in 0..MAX_ITERATIONS {
        let active: Vec<bool> = rz.iter().zip(&goal).map(|(v, g)| *v > *g).collect();
        if !active.iter().any(|&x| x) {
            break;
        }
        a.apply(&p, &mut q, m);
        let pq = column_dots(&p, &q, m);
        let alpha = step_ratios(&rz, &pq, &active);
        x.par_chunks_mut(m * CHUNK)
            .zip(r.par_chunks_mut(m * CHUNK))
            .zip(p.par_chunks(m * CHUNK).zip(q.par_chunks(m * CHUNK)))
            .for_each(|((xs, rs), (ps, qs))| {
                for (((x, r), p), q) in xs
                    .chunks_mut(m)
                    .zip(rs.chunks_mut(m))
                    .zip(ps.chunks(m))
                    .zip(qs.chunks(m))
                {
                    for c in 0..m {
                        x[c] += alpha[c] * p[c];
                        r[c] -= alpha[c] * q[c];
                    }
                }
            });
        precondition(&r, &mut z);
        let rz_new = column_dots(&r, &z, m);
        let beta = step_ratios(&rz_new, &rz, &active);
        p.par_chunks_mut(m * CHUNK)
            .zip(z.par_chunks(m * CHUNK))
            .for_each(|(ps, zs)| {
                for (p, z) in ps.chunks_mut(m).zip(zs.chunks(m)) {
                    for c in 0..m {
                        p[c] = z[c] + beta[c] * p[c];
                    }
                }
            });
        rz = rz_new;
    }
    x
}

/// Per column, `num / den` where the column is still active and `den` is positive, else
/// 0 (the conjugate gradients' step sizes alpha and beta).
fn step_ratios(num: &[f64], den: &[f64], active: &[bool]) -> Vec<f32> {
    num.iter()
        .zip(den)
        .zip(active)
        .map(|((&n, &d), &a)| if a && d > 0.0 { (n / d) as f32 } else { 0.0 })
        .collect()
}

/// The four strongest allowed weights of `w` (one value per joint), normalised, small
/// ones dropped; `near` alone when nothing is left.
fn pick(w: &[f32], bones: &Bones, near: u16) -> [(u16, f32); 4] {
    let mut top = [(0u16, 0.0f32); 4];
    for (j, &v) in w.iter().enumerate() {
        if !positive(v) || !bones.allows(near, j) {
            continue;
        }
        if v > top[3].1 {
            top[3] = (j as u16, v);
            let mut k = 3;
            while k > 0 && top[k].1 > top[k - 1].1 {
                top.swap(k, k - 1);
                k -= 1;
            }
        }
    }
    let total: f32 = top.iter().map(|t| t.1).sum();
    if !positive(total) {
        return [(near, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)];
    }
    for t in &mut top {
        t.1 /= total;
        if t.1 < MIN_WEIGHT {
            *t = (0, 0.0);
        }
    }
    let kept: f32 = top.iter().map(|t| t.1).sum();
    if !positive(kept) {
        return [(near, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)];
    }
    for t in &mut top {
        t.1 /= kept;
    }
    top
}

/// Node weights to the input's vertices.
fn transfer(g: &Geometry, d: &Domain, bones: &Bones, w: &[f32]) -> Weights {
    let m = bones.len();
    let level = &d.level;
    if !d.blend {
        let per_node: Vec<[(u16, f32); 4]> = (0..level.pos.len())
            .into_par_iter()
            .map(|k| pick(&w[k * m..(k + 1) * m], bones, level.near[k].bone))
            .collect();
        return d.owner.iter().map(|&k| per_node[k as usize]).collect();
    }
    let (start, nbr) = adjacency(level.pos.len(), &level.edges);
    let soft = (0.5 * d.cell).powi(2).max(f32::MIN_POSITIVE);
    g.positions
        .par_iter()
        .zip(&d.owner)
        .map_init(
            || vec![0.0f32; m],
            |acc, (p, &o)| {
                let o = o as usize;
                blend_at(*p, o, &level.pos, &start, &nbr, w, m, soft, acc);
                pick(acc, bones, level.near[o].bone)
            },
        )
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humanoid::Joint;
    use glam::{Mat3, Quat};

    #[test]
    fn segment_distance_clamps_to_the_ends() {
        let (a, b) = (Vec3::ZERO, Vec3::X);
        assert!((segment_distance(Vec3::new(0.5, 1.0, 0.0), a, b) - 1.0).abs() < 1e-6);
        assert!((segment_distance(Vec3::new(2.0, 0.0, 0.0), a, b) - 1.0).abs() < 1e-6);
        assert!((segment_distance(Vec3::Y, a, a) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn part_rules() {
        use Bone::*;
        assert!(!may_take(LeftHand, RightHand));
        assert!(!may_take(LeftLowerArm, LeftUpperLeg));
        assert!(!may_take(Chest, LeftLowerArm));
        assert!(may_take(LeftUpperArm, Chest));
        assert!(may_take(Chest, LeftUpperArm));
        assert!(may_take(LeftUpperLeg, Hips));
        assert!(!linked(LeftUpperLeg, RightUpperLeg));
        assert!(!linked(LeftHand, LeftUpperLeg));
        assert!(!linked(LeftLowerArm, Spine));
        assert!(linked(LeftUpperArm, Chest));
        assert!(linked(LeftLowerArm, LeftUpperArm));
        assert_eq!(hierarchy_distance(LeftHand, RightHand), 8);
        assert_eq!(hierarchy_distance(Head, Head), 0);
    }

    /// A closed tube from `a` to `b` (rings × segments vertices plus two cap centres).
    fn tube(g: &mut Geometry, a: Vec3, b: Vec3, radius: f32, rings: usize, segs: usize) {
        let axis = (b - a).normalize();
        let u = axis.any_orthonormal_vector();
        let v = axis.cross(u);
        let base = g.positions.len() as u32;
        for r in 0..rings {
            let c = a.lerp(b, r as f32 / (rings - 1) as f32);
            for s in 0..segs {
                let t = s as f32 / segs as f32 * std::f32::consts::TAU;
                g.positions.push(c + (u * t.cos() + v * t.sin()) * radius);
            }
        }
        let at = |r: usize, s: usize| base + (r * segs + s % segs) as u32;
        for r in 0..rings - 1 {
            for s in 0..segs {
                g.triangles.push([at(r, s), at(r, s + 1), at(r + 1, s + 1)]);
                g.triangles.push([at(r, s), at(r + 1, s + 1), at(r + 1, s)]);
            }
        }
        let (ca, cb) = (g.positions.len() as u32, g.positions.len() as u32 + 1);
        g.positions.push(a);
        g.positions.push(b);
        for s in 0..segs {
            g.triangles.push([ca, at(0, s + 1), at(0, s)]);
            g.triangles
                .push([cb, at(rings - 1, s), at(rings - 1, s + 1)]);
        }
    }

    #[test]
    fn knn_links_points_that_share_coordinates() {
        // The faces of a cube on a 0.01 lattice: thousands of points share each
        // coordinate value (kiddo 4's k-d tree panicked on such clouds).
        let mut pos = Vec::new();
        for a in 0..=40 {
            for b in 0..=40 {
                let (u, w) = (a as f32 * 0.025, b as f32 * 0.025);
                for p in [
                    Vec3::new(0.0, u, w),
                    Vec3::new(1.0, u, w),
                    Vec3::new(u, 0.0, w),
                    Vec3::new(u, 1.0, w),
                    Vec3::new(u, w, 0.0),
                    Vec3::new(u, w, 1.0),
                ] {
                    pos.push(p);
                }
            }
        }
        let edges = knn_edges(&pos, 0.05);
        // Every point has neighbours, all within the limit.
        let mut linked = vec![false; pos.len()];
        for &(i, j) in &edges {
            assert!((pos[i as usize] - pos[j as usize]).length() <= 0.05 + 1e-6);
            linked[i as usize] = true;
        }
        assert!(linked.iter().all(|&l| l));
    }

    /// A T-posed stick person of tubes, 1.8 tall, left along +x, facing +z, and its rig.
    fn stick_person() -> (Geometry, Rig) {
        let v = Vec3::new;
        let mut g = Geometry::default();
        tube(&mut g, v(0.0, 0.85, 0.0), v(0.0, 1.47, 0.0), 0.15, 40, 32); // torso
        tube(&mut g, v(0.0, 1.45, 0.0), v(0.0, 1.8, 0.0), 0.09, 24, 24); // neck, head
        for s in [1.0f32, -1.0] {
            tube(
                &mut g,
                v(0.1 * s, 1.4, 0.0),
                v(0.85 * s, 1.4, 0.0),
                0.045,
                60,
                16,
            );
            tube(
                &mut g,
                v(0.1 * s, 0.92, 0.0),
                v(0.1 * s, 0.06, 0.0),
                0.07,
                60,
                16,
            );
            tube(
                &mut g,
                v(0.1 * s, 0.04, -0.04),
                v(0.1 * s, 0.04, 0.2),
                0.04,
                16,
                12,
            );
        }
        let mut joints = Vec::new();
        let mut put = |bone: Bone, a: Vec3, b: Vec3| {
            joints.push(Joint {
                bone,
                parent: None,
                position: a,
                tail: b,
                confidence: 1.0,
            })
        };
        use Bone::*;
        put(Hips, v(0.0, 0.9, 0.0), v(0.0, 1.05, 0.0));
        put(Spine, v(0.0, 1.05, 0.0), v(0.0, 1.25, 0.0));
        put(Chest, v(0.0, 1.25, 0.0), v(0.0, 1.5, 0.0));
        put(Neck, v(0.0, 1.5, 0.0), v(0.0, 1.6, 0.0));
        put(Head, v(0.0, 1.6, 0.0), v(0.0, 1.8, 0.0));
        for (s, sh, ua, la, hd) in [
            (1.0f32, LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand),
            (-1.0, RightShoulder, RightUpperArm, RightLowerArm, RightHand),
        ] {
            put(sh, v(0.0, 1.44, 0.0), v(0.17 * s, 1.4, 0.0));
            put(ua, v(0.17 * s, 1.4, 0.0), v(0.45 * s, 1.4, 0.0));
            put(la, v(0.45 * s, 1.4, 0.0), v(0.68 * s, 1.4, 0.0));
            put(hd, v(0.68 * s, 1.4, 0.0), v(0.85 * s, 1.4, 0.0));
        }
        for (s, ul, ll, ft, to) in [
            (1.0f32, LeftUpperLeg, LeftLowerLeg, LeftFoot, LeftToes),
            (-1.0, RightUpperLeg, RightLowerLeg, RightFoot, RightToes),
        ] {
            put(ul, v(0.1 * s, 0.9, 0.0), v(0.1 * s, 0.5, 0.0));
            put(ll, v(0.1 * s, 0.5, 0.0), v(0.1 * s, 0.08, 0.0));
            put(ft, v(0.1 * s, 0.08, 0.0), v(0.1 * s, 0.04, 0.13));
            put(to, v(0.1 * s, 0.04, 0.13), v(0.1 * s, 0.04, 0.2));
        }
        crate::humanoid::link_parents(&mut joints);
        let rig = Rig {
            joints,
            up: Vec3::Y,
            front: Vec3::Z,
            height: 1.8,
        };
        (g, rig)
    }

    fn check_valid(w: &Weights, n: usize, joints: usize) {
        assert_eq!(w.len(), n);
        for vw in w {
            let sum: f32 = vw.iter().map(|t| t.1).sum();
            assert!((sum - 1.0).abs() < 1e-4, "{vw:?}");
            assert!(vw.iter().all(|t| (t.0 as usize) < joints && t.1 >= 0.0));
            assert!(vw[0].1 > 0.0);
        }
    }

    /// Rotates the left forearm (and so the hand) by 90° about the elbow and skins by
    /// linear blending; returns the deformed positions and the forearm's rigid map.
    fn bend_left_elbow(g: &Geometry, rig: &Rig, w: &Weights) -> (Vec<Vec3>, impl Fn(Vec3) -> Vec3) {
        let la = rig.index(Bone::LeftLowerArm).unwrap();
        let elbow = rig.joints[la].position;
        let dir = (rig.joints[la].tail - elbow).normalize();
        let axis = dir.cross(rig.front).normalize();
        let rot = Mat3::from_quat(Quat::from_axis_angle(axis, std::f32::consts::FRAC_PI_2));
        let moved: Vec<bool> = rig
            .joints
            .iter()
            .map(|j| matches!(j.bone, Bone::LeftLowerArm | Bone::LeftHand))
            .collect();
        let rigid = move |p: Vec3| elbow + rot * (p - elbow);
        let out = g
            .positions
            .iter()
            .zip(w)
            .map(|(p, vw)| {
                vw.iter()
                    .map(|&(j, s)| s * if moved[j as usize] { rigid(*p) } else { *p })
                    .sum()
            })
            .collect();
        (out, rigid)
    }

    #[test]
    fn stick_person_mesh_weights_follow_the_parts_and_bend_cleanly() {
        let (g, rig) = stick_person();
        let w = skin_weights(&g, &rig);
        check_valid(&w, g.positions.len(), rig.joints.len());
        let idx = |b: Bone| rig.index(b).unwrap() as u16;
        let strongest = |i: usize| w[i][0].0;
        for (i, p) in g.positions.iter().enumerate() {
            let takes = |b: Bone| w[i].iter().any(|t| t.0 == idx(b) && t.1 > 0.0);
            if p.x > 0.72 && (p.y - 1.4).abs() < 0.06 {
                assert_eq!(strongest(i), idx(Bone::LeftHand), "{p}");
            }
            // Past the tilted shoulder plane (the armpit stays with the torso).
            if p.x > 0.26 && p.x < 0.42 && (p.y - 1.4).abs() < 0.06 {
                assert_eq!(strongest(i), idx(Bone::LeftUpperArm), "{p}");
            }
            if p.x > 0.48 && p.x < 0.65 && (p.y - 1.4).abs() < 0.06 {
                assert_eq!(strongest(i), idx(Bone::LeftLowerArm), "{p}");
            }
            if p.x > 0.16 && (p.y - 1.4).abs() < 0.06 {
                for b in [
                    Bone::RightHand,
                    Bone::RightLowerArm,
                    Bone::LeftUpperLeg,
                    Bone::Head,
                ] {
                    assert!(!takes(b), "{p} takes {b:?}");
                }
            }
            if p.y < 0.85 && p.x > 0.0 {
                assert!(!takes(Bone::RightUpperLeg) && !takes(Bone::LeftHand), "{p}");
            }
        }
        // Smooth falloff at the elbow: both bones share the vertices next to it.
        let shared = g
            .positions
            .iter()
            .zip(&w)
            .filter(|(p, _)| (p.x - 0.45).abs() < 0.01 && (p.y - 1.4).abs() < 0.06)
            .all(|(_, vw)| vw[1].1 > 0.2);
        assert!(shared);
        let (bent, rigid) = bend_left_elbow(&g, &rig, &w);
        let tol = 0.005 * rig.height;
        for (i, p) in g.positions.iter().enumerate() {
            let moved = (bent[i] - *p).length();
            if p.x > 0.7 && (p.y - 1.4).abs() < 0.06 {
                assert!((bent[i] - rigid(*p)).length() < tol, "left hand {p}");
            }
            if p.x < -0.68 || (p.x.abs() < 0.14 && p.y > 0.9 && p.y < 1.46) {
                assert!(moved < tol, "{p} moved {moved}");
            }
        }
    }

    #[test]
    fn stick_person_cloud_weights_follow_the_parts() {
        let (g, rig) = stick_person();
        let cloud = Geometry {
            positions: g.positions.clone(),
            triangles: Vec::new(),
        };
        let w = skin_weights(&cloud, &rig);
        check_valid(&w, cloud.positions.len(), rig.joints.len());
        let hand = rig.index(Bone::LeftHand).unwrap() as u16;
        let right = rig.index(Bone::RightHand).unwrap() as u16;
        let (bent, rigid) = bend_left_elbow(&cloud, &rig, &w);
        for (i, p) in cloud.positions.iter().enumerate() {
            if p.x > 0.72 {
                assert_eq!(w[i][0].0, hand);
                assert!((bent[i] - rigid(*p)).length() < 0.009);
            }
            if p.x < -0.72 {
                assert_eq!(w[i][0].0, right);
            }
        }
    }

    #[test]
    fn broken_meshes_are_weighted_everywhere() {
        let (mut g, rig) = stick_person();
        // A hole in the torso, a seam of duplicated vertices, a non-manifold fin, a
        // degenerate triangle, a triangle with an index past the end, a loose island
        // far from every bone, and a vertex no triangle uses.
        g.triangles.drain(100..160);
        let n = g.positions.len() as u32;
        let seam: Vec<Vec3> = g.positions[..40].to_vec();
        g.positions.extend(seam);
        g.triangles.push([n, n + 1, n + 2]);
        let [a, b, _] = g.triangles[500];
        let k = g.positions.len() as u32;
        g.positions
            .push(g.positions[a as usize] + Vec3::new(0.0, 0.0, 0.05));
        g.triangles.push([a, b, k]);
        g.triangles.push([a, a, b]);
        g.triangles.push([a, b, 9_999_999]);
        tube(
            &mut g,
            Vec3::new(2.0, 2.0, 2.0),
            Vec3::new(2.1, 2.0, 2.0),
            0.02,
            5,
            6,
        );
        g.positions.push(Vec3::new(-1.0, 0.5, 0.3));
        let w = skin_weights(&g, &rig);
        check_valid(&w, g.positions.len(), rig.joints.len());
        // The duplicated vertices weigh like the ones they copy.
        for i in 0..40 {
            let (x, y) = (w[i], w[n as usize + i]);
            assert_eq!(x[0].0, y[0].0);
        }
    }

    #[test]
    fn large_mesh_goes_through_the_proxy_and_stays_valid() {
        let (mut g, rig) = stick_person();
        // Many rings: past the direct limit, with duplicated vertices and a loose triangle.
        tube(
            &mut g,
            Vec3::new(0.0, 0.9, 0.0),
            Vec3::new(0.0, 1.4, 0.0),
            0.14,
            700,
            32,
        );
        let dup = g.positions[5];
        g.positions.push(dup);
        let k = g.positions.len() as u32;
        g.positions.push(Vec3::new(3.0, 3.0, 3.0));
        g.positions.push(Vec3::new(3.1, 3.0, 3.0));
        g.triangles.push([k - 1, k, k + 1]);
        assert!(g.positions.len() > DIRECT_LIMIT);
        let w = skin_weights(&g, &rig);
        check_valid(&w, g.positions.len(), rig.joints.len());
    }

    #[test]
    fn empty_rig_and_tiny_inputs() {
        let (g, mut rig) = stick_person();
        rig.joints.clear();
        let w = skin_weights(&g, &rig);
        assert!(w.iter().all(|vw| vw.iter().all(|t| t.1 == 0.0)));
        let (_, rig) = stick_person();
        let one = Geometry {
            positions: vec![Vec3::new(0.0, 1.0, 0.0)],
            triangles: Vec::new(),
        };
        check_valid(&skin_weights(&one, &rig), 1, rig.joints.len());
    }
}
