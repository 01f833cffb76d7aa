//! Simplification to a target size: the shortest edges collapsed first, each to its
//! midpoint, only where the collapse keeps the mesh a closed manifold (the link
//! condition: the edge's two ends share exactly the two neighbours across its two
//! triangles) and turns no triangle over (each around it keeps its facing within 60°).

use glam::Vec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// An edge waiting in the queue: its length then its ends; the length is checked
/// again when it comes out (a collapse since may have changed it).
#[derive(PartialEq)]
struct Queued(f32, u32, u32);

impl Eq for Queued {}
impl Ord for Queued {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0
            .total_cmp(&o.0)
            .then(self.1.cmp(&o.1))
            .then(self.2.cmp(&o.2))
    }
}
impl PartialOrd for Queued {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

/// The mesh with at most `target` triangles (or as few as collapses allow), its
/// vertices renumbered: positions and triangles.
pub fn simplify(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    target: usize,
) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut p = positions.to_vec();
    let mut tris = triangles.to_vec();
    let mut alive = vec![true; tris.len()];
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); p.len()];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f as u32);
        }
    }
    let mut gone = vec![false; p.len()];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Reverse<Queued>>, p: &[Vec3], a: u32, b: u32| {
        let len = (p[a as usize] - p[b as usize]).length();
        heap.push(Reverse(Queued(len, a.min(b), a.max(b))));
    };
    for t in &tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a < b {
                push(&mut heap, &p, a, b);
            }
        }
    }
    let mut count = tris.len();
    while count > target {
        let Some(Reverse(Queued(len, a, b))) = heap.pop() else {
            break;
        };
        let (ai, bi) = (a as usize, b as usize);
        if gone[ai] || gone[bi] || (p[ai] - p[bi]).length() != len {
            continue;
        }
        let Some(mid) = collapsible(&p, &tris, &alive, &faces_of, a, b) else {
            continue;
        };
        // b goes into a: its triangles take a, the two across the edge vanish.
        for &f in &std::mem::take(&mut faces_of[bi]) {
            let f = f as usize;
            if !alive[f] {
                continue;
            }
            if tris[f].contains(&a) {
                alive[f] = false;
                count -= 1;
                continue;
            }
            for v in tris[f].iter_mut() {
                if *v == b {
                    *v = a;
                }
            }
            faces_of[ai].push(f as u32);
        }
        gone[bi] = true;
        faces_of[ai].retain(|&f| alive[f as usize]);
        p[ai] = mid;
        for n in neighbours(&tris, &faces_of[ai], a) {
            push(&mut heap, &p, a, n);
        }
    }
    renumber(&p, &tris, &alive)
}

/// The other vertices of the triangles `faces` around `v`.
fn neighbours(tris: &[[u32; 3]], faces: &[u32], v: u32) -> Vec<u32> {
    let mut n: Vec<u32> = faces
        .iter()
        .flat_map(|&f| tris[f as usize])
        .filter(|&u| u != v)
        .collect();
    n.sort_unstable();
    n.dedup();
    n
}

/// Where `a` and `b` would meet (their midpoint), when collapsing the edge keeps the
/// mesh a closed manifold and turns no triangle over.
fn collapsible(
    p: &[Vec3],
    tris: &[[u32; 3]],
    alive: &[bool],
    faces_of: &[Vec<u32>],
    a: u32,
    b: u32,
) -> Option<Vec3> {
    let fa: Vec<u32> = faces_of[a as usize]
        .iter()
        .copied()
        .filter(|&f| alive[f as usize])
        .collect();
    let fb: Vec<u32> = faces_of[b as usize]
        .iter()
        .copied()
        .filter(|&f| alive[f as usize])
        .collect();
    let shared = fa.iter().filter(|f| fb.contains(f)).count();
    let (na, nb) = (neighbours(tris, &fa, a), neighbours(tris, &fb, b));
    let common = na.iter().filter(|v| nb.contains(v)).count();
    // Two triangles across the edge, and only their far corners in common.
    if shared != 2 || common != 2 || fa.len() < 4 || fb.len() < 4 {
        return None;
    }
    let mid = (p[a as usize] + p[b as usize]) * 0.5;
    let normal =
        |t: [u32; 3], at: &dyn Fn(u32) -> Vec3| (at(t[1]) - at(t[0])).cross(at(t[2]) - at(t[0]));
    for &f in fa.iter().chain(&fb) {
        let t = tris[f as usize];
        if t.contains(&a) && t.contains(&b) {
            continue;
        }
        let before = normal(t, &|v| p[v as usize]);
        let after = normal(t, &|v| if v == a || v == b { mid } else { p[v as usize] });
        if before.normalize_or_zero().dot(after.normalize_or_zero()) < 0.5 {
            return None;
        }
    }
    Some(mid)
}

/// The live triangles over the vertices they use, numbered in order.
fn renumber(p: &[Vec3], tris: &[[u32; 3]], alive: &[bool]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut index = vec![u32::MAX; p.len()];
    let mut positions = Vec::new();
    let mut out = Vec::new();
    for (t, _) in tris.iter().zip(alive).filter(|(_, &a)| a) {
        out.push(t.map(|v| {
            if index[v as usize] == u32::MAX {
                index[v as usize] = positions.len() as u32;
                positions.push(p[v as usize]);
            }
            index[v as usize]
        }));
    }
    (positions, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::tets;
    use std::collections::HashMap;

    #[test]
    fn a_ball_simplified_to_a_quarter_stays_closed_oriented_and_round() {
        let (grid, _, iso) = tets::lattice_ball(24, 9.0);
        let c = Vec3::splat(12.0);
        let p: Vec<Vec3> = iso
            .crossings
            .iter()
            .map(|x| {
                let q = grid
                    .centre(grid.cell(x.inside))
                    .lerp(grid.centre(grid.cell(x.outside)), 0.5);
                c + (q - c).normalize() * 9.0
            })
            .collect();
        let target = iso.triangles.len() / 4;
        let (q, t) = simplify(&p, &iso.triangles, target);
        assert!(t.len() <= target, "{} > {target}", t.len());
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for f in &t {
            assert!(f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
            for k in 0..3 {
                *edges.entry((f[k], f[(k + 1) % 3])).or_default() += 1;
            }
        }
        assert!(edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1)));
        // Euler characteristic 2, still a sphere; vertices near its radius.
        let (v, f) = (q.len() as i64, t.len() as i64);
        assert_eq!(v - f * 3 / 2 + f, 2);
        assert!(q.iter().all(|x| ((*x - c).length() - 9.0).abs() < 0.6));
        let vol: f32 = t
            .iter()
            .map(|f| {
                (q[f[0] as usize] - c).dot((q[f[1] as usize] - c).cross(q[f[2] as usize] - c)) / 6.0
            })
            .sum();
        assert!(
            vol > 0.9 * 4.0 / 3.0 * std::f32::consts::PI * 729.0 * 0.9,
            "{vol}"
        );
    }
}
