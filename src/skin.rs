//! Skin weights. For now: each vertex follows the bone segment nearest to it
//! (weight 1), a placeholder until the diffusion weights land; the glb's extras say so.

use crate::humanoid::Rig;
use glam::Vec3;
use rayon::prelude::*;

/// Per vertex: up to four (joint index, weight), weights summing to 1.
pub type Weights = Vec<[(u16, f32); 4]>;

/// Distance from `p` to the segment a–b.
pub fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

/// Nearest-bone weights: every vertex gets weight 1 on the joint whose bone segment
/// (joint → tail) is nearest.
pub fn nearest_bone_weights(points: &[Vec3], rig: &Rig) -> Weights {
    points
        .par_iter()
        .map(|p| {
            let mut best = (f32::INFINITY, 0u16);
            for (j, joint) in rig.joints.iter().enumerate() {
                let d = segment_distance(*p, joint.position, joint.tail);
                if d < best.0 {
                    best = (d, j as u16);
                }
            }
            [(best.1, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)]
        })
        .collect()
}
