//! Skin weights. In: the scan's [`Geometry`] and its [`Rig`]; out: [`Weights`], up to four
//! (joint, weight) per vertex. The steps, one file each: `bones` (each bone's territory and
//! the body-part rules) → `visibility` (each point's nearest visible bone) → `domain` (the
//! graph the heat is solved on: the mesh's vertices or a proxy) → `heat` (the solve, its
//! coarser levels) and `cg` (the conjugate gradients, all bones at once) → `transfer`
//! (node weights to the input's vertices, pruned and normalised) → `junction` (the seams
//! between two limbs of one trunk bone given to that bone).
//!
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
//!   neighbours. A cloud of over 300,000 points (`visibility::DENSE_CLOUD`) takes its points'
//!   nearest visible bones once per visibility cell, at the mean of the cell's points.
//! - Bones as territories. A bone's territory is its segment, except that the head's
//!   starts down the neck, the neck's a little below its joint and the foot's up the
//!   shin ([`bones::boundary_shift`]), the pelvis reaches out to the hip joints, and tilted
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
//!   the hands meet) goes to the part around it, each node to the part of the nearest
//!   node outside such patches. Where two limbs hanging from one trunk bone still meet
//!   on the surface (the thighs at a closed scan's crotch), the seam's vertices give
//!   those limbs' root weight to that bone (`junction`).
//! - Solver: the systems share one matrix and are solved together by conjugate
//!   gradients with a Jacobi preconditioner, started from the solution on a coarser
//!   level (voxel clusters of a quarter as many nodes, recursively, down to a few
//!   thousand), which removes the slow smooth part of the error.
//! - Each vertex keeps its four strongest allowed bones; weights under [`MIN_WEIGHT`]
//!   are dropped and the rest normalised to 1.

mod bones;
mod cg;
mod domain;
mod heat;
mod junction;
mod transfer;
mod visibility;

use crate::geometry::Geometry;
use crate::rig::Rig;
use bones::Bones;
use domain::{mesh_domain, proxy_domain};
use glam::Vec3;
use heat::solve;
use transfer::transfer;
use visibility::Solid;

/// Per vertex: up to four (joint index, weight), weights summing to 1.
pub type Weights = Vec<[(u16, f32); 4]>;

pub use crate::geometry::{closest_on_segment, segment_distance};

/// Meshes with at most this many (welded) vertices are solved on their vertices.
pub const DIRECT_LIMIT: usize = 20_000;
/// Nodes aimed at when solving on a proxy.
pub const PROXY_TARGET: usize = 12_000;
/// Weights below this are dropped.
pub const MIN_WEIGHT: f32 = 0.02;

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

/// Skin weights for a mesh (triangles non-empty: diffusion over the surface) or a point
/// cloud (diffusion over a k-nearest-neighbour graph). Every vertex gets between one and
/// four joints (indices into `rig.joints`) with weights summing to 1. A rig without
/// joints gives all-zero weights.
pub fn skin_weights(geometry: &Geometry, rig: &Rig) -> Weights {
    skin_weights_timed(geometry, rig).0
}

/// [`skin_weights`] with the seconds each of its steps took, in running order (the voxel
/// solid, the bone territories and the graph, the heat solve, the transfer to the
/// vertices).
pub fn skin_weights_timed(geometry: &Geometry, rig: &Rig) -> (Weights, Vec<(&'static str, f64)>) {
    let mut laps = crate::timing::Laps::start();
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
        return (vec![[(0, 0.0); 4]; n], Vec::new());
    }
    let solid = Solid::new(geometry, height);
    laps.lap("voxel solid");
    let domain = if geometry.is_mesh() && n <= DIRECT_LIMIT {
        mesh_domain(geometry, &bones, &solid, height)
    } else {
        proxy_domain(geometry, &bones, &solid, height)
    };
    laps.lap("bone territories and graph");
    let node_weights = solve(&domain.level, &bones, height, 0);
    laps.lap("heat solve");
    let mut weights = transfer(geometry, &domain, &bones, &node_weights);
    junction::seams_to_trunk(&mut weights, &geometry.triangles, &bones);
    laps.lap("to the vertices");
    (weights, laps.into_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{Bone, Joint};
    use glam::{Mat3, Quat};

    #[test]
    fn segment_distance_clamps_to_the_ends() {
        let (a, b) = (Vec3::ZERO, Vec3::X);
        assert!((segment_distance(Vec3::new(0.5, 1.0, 0.0), a, b) - 1.0).abs() < 1e-6);
        assert!((segment_distance(Vec3::new(2.0, 0.0, 0.0), a, b) - 1.0).abs() < 1e-6);
        assert!((segment_distance(Vec3::Y, a, a) - 1.0).abs() < 1e-6);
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
        crate::rig::link_parents(&mut joints);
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
