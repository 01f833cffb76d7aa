//! The heat solve: the heat term H of each node, and every bone's equilibrium at once by
//! conjugate gradients, started from the solution on a coarser level of voxel clusters.
//! In: a [`Level`]; out: node × bone weights.

use super::bones::Bones;
use super::bounds;
use super::domain::{adjacency, cluster, graph_edges, weighted_adjacency, Level};
use super::transfer::blend_at;
use super::visibility::Near;
use rayon::prelude::*;

/// The heat constant c of H = c / d² (the diffusion length is about d / √c: the
/// transition at a joint spans about a limb's radius).
const HEAT: f32 = 3.0;
/// Heat factor for points that see no bone.
const HIDDEN_HEAT: f32 = 0.1;
/// Stop when the preconditioned residual is this fraction of the right-hand side's.
const TOLERANCE: f64 = 1e-2;
const MAX_ITERATIONS: usize = 500;

/// The heat term of each node: its mass times H = c / d², d the distance to its nearest
/// visible bone (a tenth of that where no bone is visible).
pub(super) fn heat_of(near: &[Near], mass: &[f32], height: f32) -> Vec<f32> {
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

/// p: one per node on its nearest visible bone.
fn indicator(near: &[Near], m: usize) -> Vec<f32> {
    let mut x = vec![0.0f32; near.len() * m];
    for (i, nv) in near.iter().enumerate() {
        x[i * m + nv.bone as usize] = 1.0;
    }
    x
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
pub(super) fn solve(level: &Level, bones: &Bones, height: f32, depth: usize) -> Vec<f32> {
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
        let (start, col, mut val) = weighted_adjacency(n, edges);
        val.iter_mut().for_each(|v| *v = -*v);
        let mut diag = diag;
        for &(i, j, w) in edges {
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
