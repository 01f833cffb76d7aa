//! Slicing (§4.2): cut the body into layers of thickness h (eq. 2) along a height
//! function.
//!
//! The paper slices horizontally: the height is the coordinate along the main trend.
//! Horizontal layers cut limbs badly where they lie flat (T-pose arms, arms held
//! forward, thighs of a crouch). The abstract's remedy is an *adaptive slicing
//! direction*; we take it to its limit and slice along the geodesic distance from
//! the torso's deepest point inside the solid body, whose level sets cross every
//! limb at right angles to its own course, whatever the pose.

use crate::skeleton::voxel::{self, Grid};
use glam::Vec3;

/// What the layers are level sets of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slicing {
    /// The paper's horizontal slices: height along the main trend (local +Y).
    Horizontal,
    /// Adaptive slices: geodesic distance from the reference point inside the body.
    Geodesic,
}

/// The height function sampled on the solid cells, and the layer of each cell.
#[derive(Clone, Debug)]
pub struct Layers {
    pub slicing: Slicing,
    /// Height of each grid cell (in model units); infinite outside the solid or where unreachable.
    pub height: Vec<f32>,
    /// Predecessor on the geodesic towards the root (geodesic slicing only).
    pub pred: Vec<u32>,
    /// Layer index per cell (`u32::MAX` outside the solid).
    pub layer: Vec<u32>,
    /// Layer thickness h (eq. 2).
    pub thickness: f32,
    /// The source cell of the geodesic slicing (the torso's deepest cell).
    pub root: usize,
}

/// Eq. 2: h = (y_max − y_min) / m_layerTotal.
pub fn layer_thickness(extent: f32, layer_total: usize) -> f32 {
    extent / layer_total.max(1) as f32
}

/// Cuts the solid cells into layers of thickness `thickness`.
pub fn slice(grid: &Grid, solid: &[bool], root: usize, slicing: Slicing, thickness: f32) -> Layers {
    let (height, pred) = match slicing {
        Slicing::Geodesic => {
            let (d, p) = voxel::dijkstra(grid, solid, &[root]);
            (d.into_iter().map(|v| v * grid.size).collect(), p)
        }
        Slicing::Horizontal => {
            let h: Vec<f32> = (0..solid.len())
                .map(|i| {
                    if solid[i] {
                        grid.centre(grid.cell(i)).y - grid.origin.y
                    } else {
                        f32::INFINITY
                    }
                })
                .collect();
            (h, vec![u32::MAX; solid.len()])
        }
    };
    let layer = height
        .iter()
        .map(|&h| {
            if h.is_finite() {
                (h / thickness) as u32
            } else {
                u32::MAX
            }
        })
        .collect();
    Layers {
        slicing,
        height,
        pred,
        layer,
        thickness,
        root,
    }
}

/// The reference point of the geodesic slicing: the deepest solid cell, which lies in
/// the torso (the thickest part of a human body) in every pose.
pub fn deepest_cell(depth: &[f32]) -> Option<usize> {
    depth
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > 0.0)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
}

/// The centre of a cell in model units (helper for callers that hold only indices).
pub fn cell_centre(grid: &Grid, i: usize) -> Vec3 {
    grid.centre(grid.cell(i))
}
