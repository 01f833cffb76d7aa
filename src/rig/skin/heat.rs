//! The heat solve: the heat term H of each node, and every bone's equilibrium at once by
//! conjugate gradients, started from the solution on a coarser level of voxel clusters.
//! In: a [`Level`]; out: node × bone weights.

use super::bones::Bones;
use super::bounds;
use super::cg::conjugate_gradients;
use super::domain::{adjacency, cluster, graph_edges, Level};
use super::transfer::{blend_at, Padded, LANES};
use super::visibility::Near;
use rayon::prelude::*;

/// The heat constant c of H = c / d² (the diffusion length is about d / √c: the
/// transition at a joint spans about a limb's radius).
const HEAT: f32 = 3.0;
/// Heat factor for points that see no bone.
const HIDDEN_HEAT: f32 = 0.1;
/// Stop when the preconditioned residual is this fraction of the right-hand side's.
const TOLERANCE: f64 = 1e-2;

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
            let padded = Padded::new(&xc, m);
            x.par_chunks_mut(m)
                .with_min_len(256)
                .enumerate()
                .for_each_init(
                    || vec![[0.0f32; LANES]; padded.lanes],
                    |acc, (i, xi)| {
                        let o = owner[i] as usize;
                        blend_at(
                            level.pos[i],
                            o,
                            &coarse.pos,
                            &start,
                            &nbr,
                            &padded,
                            soft,
                            acc,
                        );
                        xi.copy_from_slice(&acc.as_flattened()[..m]);
                    },
                );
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
