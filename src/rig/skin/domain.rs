//! The graph the heat is solved on. A mesh of up to [`super::DIRECT_LIMIT`] vertices is
//! solved on its own vertices (welded, with a cotangent Laplacian and lumped areas); larger
//! meshes and clouds on a proxy of voxel clusters linked by the mesh's edges or k nearest
//! neighbours, with a graph Laplacian. In: the geometry, the [`Bones`] and the visibility [`Solid`];
//! out: a [`Domain`] (the level to solve and each vertex's node).

use super::bones::{Bones, Part};
use super::heat::heat_of;
use super::visibility::{cell_territories, nearest_visible, Near, Solid, DENSE_CLOUD};
use super::{bounds, positive, PROXY_TARGET};
use crate::geometry::Geometry;
use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// Neighbours per proxy node of a cloud.
const KNN: usize = 8;

/// One level of the heat problem: nodes, their nearest visible bones, the stiffness as
/// symmetric edges (i < j, weight ≥ 0) and the heat term (mass × H) per node.
pub(super) struct Level {
    pub(super) pos: Vec<Vec3>,
    pub(super) near: Vec<Near>,
    pub(super) edges: Vec<(u32, u32, f32)>,
    pub(super) heat: Vec<f32>,
}

/// The level the weights are read from, and how the input's vertices map to it.
pub(super) struct Domain {
    pub(super) level: Level,
    /// Input vertex → node.
    pub(super) owner: Vec<u32>,
    /// Whether vertices blend their node with its neighbours (a proxy).
    pub(super) blend: bool,
    /// Smoothing length for the blend.
    pub(super) cell: f32,
}

/// The mesh's own vertices (duplicates welded) with a cotangent Laplacian.
pub(super) fn mesh_domain(g: &Geometry, bones: &Bones, solid: &Solid, height: f32) -> Domain {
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
pub(super) struct Clusters {
    /// Point → cluster.
    pub(super) owner: Vec<u32>,
    pub(super) pos: Vec<Vec3>,
    pub(super) near: Vec<Near>,
    pub(super) cell: f32,
}

/// Groups points into one cluster per occupied cell and nearest bone, with a cell size
/// that gives about `target` clusters (a first guess `cell`, corrected once).
pub(super) fn cluster(
    points: &[Vec3],
    near: &[Near],
    bones: &Bones,
    target: usize,
    cell: f32,
) -> Clusters {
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
                // Clamped at zero, truncation is floor.
                let c = (*p - lo) / cell;
                let c = if c.is_finite() { c } else { Vec3::ZERO };
                let c = c.clamp(Vec3::ZERO, Vec3::splat(((1u32 << 19) - 1) as f32));
                let (x, y, z) = (c.x as u64, c.y as u64, c.z as u64);
                (x << 45) | (y << 26) | (z << 7) | (nv.bone as u64 & 0x7f)
            })
            .collect()
    };
    let (mut ids, mut uniq) = first_seen_ids(&keys_for(cell));
    let ratio = (uniq.len() as f32 / target.max(1) as f32).sqrt();
    if !(0.85..=1.2).contains(&ratio) && ratio > 0.0 {
        cell = (cell * ratio).max(extent / 500_000.0);
        (ids, uniq) = first_seen_ids(&keys_for(cell));
    }
    // Clusters numbered in key order, each point's added in index order.
    let mut by_key: Vec<u32> = (0..uniq.len() as u32).collect();
    by_key.sort_unstable_by_key(|&u| uniq[u as usize]);
    let mut rank = vec![0u32; uniq.len()];
    for (r, &u) in by_key.iter().enumerate() {
        rank[u as usize] = r as u32;
    }
    let mut owner = vec![0u32; n];
    let mut pos = vec![Vec3::ZERO; uniq.len()];
    let mut counts = vec![(0u32, 0u32); uniq.len()]; // (points, visible points)
    let mut bone_of = vec![0u16; uniq.len()];
    for (i, &id) in ids.iter().enumerate() {
        let c = rank[id as usize] as usize;
        if counts[c].0 == 0 {
            bone_of[c] = near[i].bone;
        }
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

/// Per key a dense id, numbered in first-seen order, and the distinct keys in that order:
/// an open-addressing table, which groups a million points' keys several times faster
/// than sorting them.
fn first_seen_ids(keys: &[u64]) -> (Vec<u32>, Vec<u64>) {
    const EMPTY: u32 = u32::MAX;
    let slot = |k: u64, bits: u32| (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize;
    let mut bits = 10u32;
    let mut table = vec![EMPTY; 1 << bits];
    let mut uniq: Vec<u64> = Vec::new();
    let mut ids = Vec::with_capacity(keys.len());
    for &k in keys {
        // At most half full, so probes stay short.
        if 2 * (uniq.len() + 1) > table.len() {
            bits += 1;
            table = vec![EMPTY; 1 << bits];
            for (id, &u) in uniq.iter().enumerate() {
                let mut h = slot(u, bits);
                while table[h] != EMPTY {
                    h = (h + 1) & (table.len() - 1);
                }
                table[h] = id as u32;
            }
        }
        let mut h = slot(k, bits);
        loop {
            match table[h] {
                EMPTY => {
                    table[h] = uniq.len() as u32;
                    ids.push(uniq.len() as u32);
                    uniq.push(k);
                    break;
                }
                e if uniq[e as usize] == k => {
                    ids.push(e);
                    break;
                }
                _ => h = (h + 1) & (table.len() - 1),
            }
        }
    }
    (ids, uniq)
}

/// Graph Laplacian weights for the links (i < j or not, repeats allowed) between nodes,
/// without the links between unrelated bones: w_ij = (2/k_i + 2/k_j) / |x_i − x_j|²,
/// k the degrees, so that the sum over neighbours approximates the Laplace–Beltrami
/// operator on a surface.
pub(super) fn graph_edges(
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
pub(super) fn proxy_domain(g: &Geometry, bones: &Bones, solid: &Solid, height: f32) -> Domain {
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
    let near: Vec<Near> = if !g.is_mesh() && n > DENSE_CLOUD {
        cell_territories(&g.positions, bones, solid)
    } else {
        g.positions
            .par_iter()
            .zip(&normals)
            .map(|(p, nv)| nearest_visible(*p, *nv, bones, solid))
            .collect()
    };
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
pub(super) fn adjacency(n: usize, edges: &[(u32, u32, f32)]) -> (Vec<usize>, Vec<u32>) {
    let (start, nbr, _) = weighted_adjacency(n, edges);
    (start, nbr)
}

/// Neighbour lists of a graph with each edge's weight beside its neighbour: (start
/// offsets, neighbours, weights). Each edge (i, j) appears in i's list, then in j's.
pub(super) fn weighted_adjacency(
    n: usize,
    edges: &[(u32, u32, f32)],
) -> (Vec<usize>, Vec<u32>, Vec<f32>) {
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
    let mut weight = vec![0.0f32; start[n]];
    for &(i, j, w) in edges {
        for (a, b) in [(i, j), (j, i)] {
            let slot = fill[a as usize];
            nbr[slot] = b;
            weight[slot] = w;
            fill[a as usize] += 1;
        }
    }
    (start, nbr, weight)
}

/// Gives stray patches back to the part around them. A patch is a connected set of
/// nodes of one part (over `edges`) that is not the largest of its part yet touches
/// other parts (a few fingers of one hand taken by the other hand's bones, where two
/// hands meet); each of its nodes moves to the part of the nearest node outside such
/// patches, along the edges, on that part's nearest bone. Separate islands (no edge to
/// another part) are left alone.
fn clean_parts(pos: &[Vec3], near: &mut [Near], edges: &[(u32, u32)], bones: &Bones) {
    let n = near.len();
    let part_of = |nv: &Near| bones.part[nv.bone as usize] as usize;
    let mut sets = crate::geometry::DisjointSets::new(n);
    for &(i, j) in edges {
        if part_of(&near[i as usize]) == part_of(&near[j as usize]) {
            sets.union(i as usize, j as usize);
        }
    }
    let comp: Vec<u32> = (0..n).map(|i| sets.find(i) as u32).collect();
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
    // Stray: in a component that is not its part's largest and touches another part.
    let mut touches = vec![false; n];
    for &(i, j) in edges {
        if part_of(&near[i as usize]) != part_of(&near[j as usize]) {
            touches[comp[i as usize] as usize] = true;
            touches[comp[j as usize] as usize] = true;
        }
    }
    let stray: Vec<bool> = (0..n)
        .map(|i| {
            let c = comp[i];
            touches[c as usize] && largest[part_of(&near[i])].1 != c
        })
        .collect();
    // Each stray node takes the part of the nearest settled node along the edges (a
    // breadth-first flood from all of them at once), so that a patch between two parts
    // is shared out between them, not given whole to the one it borders most.
    let (start, nbr) = links_of(n, edges);
    let mut target: Vec<Option<usize>> = (0..n)
        .map(|i| (!stray[i]).then(|| part_of(&near[i])))
        .collect();
    let mut queue: std::collections::VecDeque<u32> = (0..n as u32)
        .filter(|&i| target[i as usize].is_some())
        .collect();
    while let Some(i) = queue.pop_front() {
        let t = target[i as usize];
        for &j in &nbr[start[i as usize]..start[i as usize + 1]] {
            if target[j as usize].is_none() {
                target[j as usize] = t;
                queue.push_back(j);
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
    for i in (0..n).filter(|&i| stray[i]) {
        let Some(t) = target[i] else { continue };
        if t == part_of(&near[i]) {
            continue;
        }
        let nearest = (0..bones.len())
            .filter(|&j| bones.part[j] == parts[t])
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

/// The neighbours of each of `n` nodes over `edges`, as offsets into one list (the
/// weighted lists' layout; once per mesh, so the unused weights cost nothing to speak of).
fn links_of(n: usize, edges: &[(u32, u32)]) -> (Vec<usize>, Vec<u32>) {
    let weighted: Vec<(u32, u32, f32)> = edges.iter().map(|&(i, j)| (i, j, 0.0)).collect();
    let (start, nbr, _) = weighted_adjacency(n, &weighted);
    (start, nbr)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_seen_ids_number_distinct_keys_in_order() {
        let keys: Vec<u64> = (0..5000u64)
            .map(|i| (i * 7919) % 1237 * 0x1_0000_0001)
            .collect();
        let (ids, uniq) = first_seen_ids(&keys);
        assert_eq!(uniq.len(), 1237);
        for (k, &id) in keys.iter().zip(&ids) {
            assert_eq!(uniq[id as usize], *k);
        }
        // First seen first.
        let mut seen = std::collections::HashSet::new();
        let order: Vec<u64> = keys.iter().copied().filter(|k| seen.insert(*k)).collect();
        assert_eq!(order, uniq);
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
}
