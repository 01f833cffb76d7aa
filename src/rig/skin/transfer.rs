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
    for (j, (&v, &allowed)) in w.iter().zip(bones.allowed_from(near)).enumerate() {
        if !allowed || !positive(v) {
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

/// Columns per lane of [`Padded`] weights.
pub(super) const LANES: usize = 8;
pub(super) type Lane = [f32; LANES];

/// Node × bone weights with each node's row padded with zeros to whole lanes, so that
/// blending runs on fixed-size arrays the compiler vectorises.
pub(super) struct Padded {
    pub(super) rows: Vec<Lane>,
    pub(super) lanes: usize,
}

impl Padded {
    pub(super) fn new(w: &[f32], m: usize) -> Padded {
        let lanes = m.div_ceil(LANES).max(1);
        let n = w.len().checked_div(m).unwrap_or(0);
        let mut rows = vec![[0.0f32; LANES]; n * lanes];
        for (row, wi) in rows.chunks_mut(lanes).zip(w.chunks(m.max(1))) {
            row.as_flattened_mut()[..wi.len()].copy_from_slice(wi);
        }
        Padded { rows, lanes }
    }
    fn row(&self, k: usize) -> &[Lane] {
        &self.rows[k * self.lanes..(k + 1) * self.lanes]
    }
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
    let padded = Padded::new(w, m);
    g.positions
        .par_iter()
        .zip(&d.owner)
        .map_init(
            || vec![[0.0f32; LANES]; padded.lanes],
            |acc, (p, &o)| {
                let o = o as usize;
                blend_at(*p, o, &level.pos, &start, &nbr, &padded, soft, acc);
                pick(&acc.as_flattened()[..m], bones, level.near[o].bone)
            },
        )
        .collect()
}

/// Inverse-distance blend, at `p`, of node `o`'s weights and its neighbours', into `acc`
/// (one row of lanes).
#[allow(clippy::too_many_arguments)]
pub(super) fn blend_at(
    p: Vec3,
    o: usize,
    pos: &[Vec3],
    start: &[usize],
    nbr: &[u32],
    w: &Padded,
    soft: f32,
    acc: &mut [Lane],
) {
    acc.iter_mut().for_each(|a| *a = [0.0; LANES]);
    let mut total = 0.0;
    let mut add = |k: usize| {
        let s = 1.0 / ((p - pos[k]).length_squared() + soft);
        total += s;
        for (a, v) in acc.iter_mut().zip(w.row(k)) {
            // On a copy, which the compiler keeps in a vector register.
            let mut sum = *a;
            for c in 0..LANES {
                sum[c] += s * v[c];
            }
            *a = sum;
        }
    };
    add(o);
    for &k in &nbr[start[o]..start[o + 1]] {
        add(k as usize);
    }
    if total > 0.0 {
        for a in acc.iter_mut() {
            for v in a.iter_mut() {
                *v /= total;
            }
        }
    }
}
