//! Node weights to the input's vertices: each vertex keeps its four strongest allowed
//! bones, drops weights under [`MIN_WEIGHT`] and normalises the rest; on a proxy a vertex
//! first blends its node's weights with the node's neighbours'. In: the solved node
//! weights and the [`Domain`]; out: [`Weights`].

use super::bones::Bones;
use super::domain::{adjacency, Domain};
use super::{positive, Weights, MIN_WEIGHT};
use crate::geometry::Geometry;
use glam::Vec3;
use rayon::prelude::*;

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
pub(super) fn transfer(g: &Geometry, d: &Domain, bones: &Bones, w: &[f32]) -> Weights {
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

/// Inverse-distance blend, at `p`, of node `o`'s weights and its neighbours', into `acc`.
#[allow(clippy::too_many_arguments)]
pub(super) fn blend_at(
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
