//! Conjugate gradients for every bone at once: one symmetric matrix, one column of the
//! unknowns per bone. A node's row of columns is padded with zero columns to `W` lanes of
//! eight, `W` a constant of each compiled copy, so that every step runs on fixed-size
//! arrays the compiler keeps in vector registers; each column's arithmetic is the same,
//! in the same order, as one column solved alone. The passes are fused: the matrix
//! product also sums p·q, the update of x and r also preconditions r and sums r·z.
//! In: a [`Level`]; out: node × bone weights.

use super::bones::MAX_JOINTS;
use super::domain::{weighted_adjacency, Level};
use super::transfer::{Lane, LANES};
use rayon::prelude::*;

/// A node's columns, `W` lanes.
type Row<const W: usize> = [Lane; W];
/// Rows per parallel chunk (also the rows of each partial dot product).
const CHUNK: usize = 512;
const MAX_ITERATIONS: usize = 500;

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

    /// Row i of A x.
    #[inline(always)]
    fn row<const W: usize>(&self, i: usize, x: &[Row<W>]) -> Row<W> {
        let mut y = scaled(self.diag[i], &x[i]);
        for k in self.start[i]..self.start[i + 1] {
            let a = self.val[k];
            let xj = &x[self.col[k] as usize];
            for l in 0..W {
                for c in 0..LANES {
                    y[l][c] += a * xj[l][c];
                }
            }
        }
        y
    }

    /// y = A x, and per column the sum of x·y.
    fn apply_dot<const W: usize>(&self, x: &[Row<W>], y: &mut [Row<W>]) -> Vec<f64> {
        let partial: Vec<Row<W>> = y
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(ci, ys)| {
                let mut s = [[0.0f32; LANES]; W];
                for (r, yi) in ys.iter_mut().enumerate() {
                    let i = ci * CHUNK + r;
                    *yi = self.row(i, x);
                    accumulate(&mut s, &x[i], yi);
                }
                s
            })
            .collect();
        total(&partial)
    }
}

#[inline(always)]
fn scaled<const W: usize>(d: f32, x: &Row<W>) -> Row<W> {
    let mut y = [[0.0f32; LANES]; W];
    for l in 0..W {
        for c in 0..LANES {
            y[l][c] = d * x[l][c];
        }
    }
    y
}

/// s += a·b per column.
#[inline(always)]
fn accumulate<const W: usize>(s: &mut Row<W>, a: &Row<W>, b: &Row<W>) {
    for l in 0..W {
        for c in 0..LANES {
            s[l][c] += a[l][c] * b[l][c];
        }
    }
}

/// The chunks' partial sums added in chunk order, per column.
fn total<const W: usize>(partial: &[Row<W>]) -> Vec<f64> {
    let mut out = vec![0.0f64; W * LANES];
    for s in partial {
        for (o, &v) in out.iter_mut().zip(s.as_flattened()) {
            *o += f64::from(v);
        }
    }
    out
}

/// Per column sums of a·b.
fn column_dots<const W: usize>(a: &[Row<W>], b: &[Row<W>]) -> Vec<f64> {
    let partial: Vec<Row<W>> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(ca, cb)| {
            let mut s = [[0.0f32; LANES]; W];
            for (ra, rb) in ca.iter().zip(cb) {
                accumulate(&mut s, ra, rb);
            }
            s
        })
        .collect();
    total(&partial)
}

/// Per column, `num / den` where the column is still active and `den` is positive, else
/// 0 (the conjugate gradients' step sizes alpha and beta).
fn step_ratios<const W: usize>(num: &[f64], den: &[f64], active: &[bool]) -> Row<W> {
    let mut out = [[0.0f32; LANES]; W];
    for (c, o) in out.as_flattened_mut().iter_mut().enumerate() {
        if active[c] && den[c] > 0.0 {
            *o = (num[c] / den[c]) as f32;
        }
    }
    out
}

/// Conjugate gradients with a Jacobi preconditioner for `(K + M H) x = M H p`, all `m`
/// bones at once, from `x0` (node × bone); stops per column when the preconditioned
/// residual is `tolerance` of the right-hand side's.
pub(super) fn conjugate_gradients(d: &Level, m: usize, tolerance: f64, x0: Vec<f32>) -> Vec<f32> {
    match m.min(MAX_JOINTS).div_ceil(LANES) {
        0 | 1 => solve_in::<1>(d, m, tolerance, x0),
        2 => solve_in::<2>(d, m, tolerance, x0),
        3 => solve_in::<3>(d, m, tolerance, x0),
        4 => solve_in::<4>(d, m, tolerance, x0),
        5 => solve_in::<5>(d, m, tolerance, x0),
        6 => solve_in::<6>(d, m, tolerance, x0),
        7 => solve_in::<7>(d, m, tolerance, x0),
        _ => solve_in::<8>(d, m, tolerance, x0),
    }
}

/// [`conjugate_gradients`] with rows of `W` lanes.
fn solve_in<const W: usize>(d: &Level, m: usize, tolerance: f64, x0: Vec<f32>) -> Vec<f32> {
    let n = d.pos.len();
    let heat = &d.heat;
    let a = Csr::from_edges(n, &d.edges, heat.clone());
    let zero = [[0.0f32; LANES]; W];
    let mut b = vec![zero; n];
    for ((bi, nv), &h) in b.iter_mut().zip(&d.near).zip(heat) {
        let c = nv.bone as usize;
        bi.as_flattened_mut()[c] = h;
    }
    let dinv: Vec<f32> = a.diag.iter().map(|&v| 1.0 / v.max(1e-30)).collect();
    let mut x = vec![zero; n];
    for (xi, v) in x.iter_mut().zip(x0.chunks(m)) {
        xi.as_flattened_mut()[..m].copy_from_slice(v);
    }
    drop(x0);
    let mut r = vec![zero; n];
    r.par_iter_mut().enumerate().for_each(|(i, ri)| {
        let ax = a.row(i, &x);
        for l in 0..W {
            for c in 0..LANES {
                ri[l][c] = b[i][l][c] - ax[l][c];
            }
        }
    });
    let precondition = |r: &[Row<W>], z: &mut [Row<W>]| {
        z.par_iter_mut()
            .zip(r)
            .zip(&dinv)
            .for_each(|((zi, ri), &s)| *zi = scaled_right(ri, s));
    };
    let mut z = vec![zero; n];
    precondition(&b, &mut z);
    let goal: Vec<f64> = column_dots(&b, &z)
        .into_iter()
        .map(|v| v * tolerance * tolerance)
        .collect();
    drop(b);
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = column_dots(&r, &z);
    let mut q = vec![zero; n];
    for _ in 0..MAX_ITERATIONS {
        let active: Vec<bool> = rz.iter().zip(&goal).map(|(v, g)| *v > *g).collect();
        if !active.iter().any(|&x| x) {
            break;
        }
        let pq = a.apply_dot(&p, &mut q);
        let alpha: Row<W> = step_ratios(&rz, &pq, &active);
        let rz_new = step(&mut x, &mut r, &mut z, &p, &q, &alpha, &dinv);
        let beta: Row<W> = step_ratios(&rz_new, &rz, &active);
        p.par_iter_mut().zip(&z).for_each(|(pi, zi)| {
            let mut pv = *pi;
            for l in 0..W {
                for c in 0..LANES {
                    pv[l][c] = zi[l][c] + beta[l][c] * pv[l][c];
                }
            }
            *pi = pv;
        });
        rz = rz_new;
    }
    x.iter()
        .flat_map(|row| row.as_flattened()[..m].iter().copied())
        .collect()
}

/// r · s, per column (the preconditioner's z = r / diag).
#[inline(always)]
fn scaled_right<const W: usize>(r: &Row<W>, s: f32) -> Row<W> {
    let mut z = [[0.0f32; LANES]; W];
    for l in 0..W {
        for c in 0..LANES {
            z[l][c] = r[l][c] * s;
        }
    }
    z
}

/// x += alpha p, r −= alpha q, z = r / diag; returns per column the sum of r·z.
fn step<const W: usize>(
    x: &mut [Row<W>],
    r: &mut [Row<W>],
    z: &mut [Row<W>],
    p: &[Row<W>],
    q: &[Row<W>],
    alpha: &Row<W>,
    dinv: &[f32],
) -> Vec<f64> {
    let partial: Vec<Row<W>> = x
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(z.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK).zip(q.par_chunks(CHUNK)))
        .zip(dinv.par_chunks(CHUNK))
        .map(|((((xs, rs), zs), (ps, qs)), ds)| {
            let mut sum = [[0.0f32; LANES]; W];
            let rows = xs.iter_mut().zip(rs.iter_mut()).zip(zs.iter_mut());
            for ((((xi, ri), zi), (pi, qi)), &d) in rows.zip(ps.iter().zip(qs)).zip(ds) {
                // On copies, which the compiler keeps in registers.
                let (mut xv, mut rv) = (*xi, *ri);
                for l in 0..W {
                    for c in 0..LANES {
                        xv[l][c] += alpha[l][c] * pi[l][c];
                        rv[l][c] -= alpha[l][c] * qi[l][c];
                    }
                }
                let zv = scaled_right(&rv, d);
                accumulate(&mut sum, &rv, &zv);
                (*xi, *ri, *zi) = (xv, rv, zv);
            }
            sum
        })
        .collect();
    total(&partial)
}
