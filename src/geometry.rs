//! Plain geometry shared by every stage.

use glam::Vec3;
use std::cmp::Ordering;

/// A scan as read from disk: points, and triangles when the input is a mesh.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// Vertex or point positions, in the input's frame and unit, in file order.
    pub positions: Vec<Vec3>,
    /// Triangles (indices into `positions`); empty for a point cloud.
    pub triangles: Vec<[u32; 3]>,
}

impl Geometry {
    pub fn is_mesh(&self) -> bool {
        !self.triangles.is_empty()
    }
}

/// The point of the segment a–b nearest to `p` (a itself for a zero-length segment).
pub fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

/// Distance from `p` to the segment a–b.
pub fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    (closest_on_segment(p, a, b) - p).length()
}

/// A min-heap entry for Dijkstra's search: (distance, node). `BinaryHeap` pops the
/// smallest distance first (ties by the smaller node).
#[derive(Copy, Clone, PartialEq)]
pub(crate) struct MinDist(pub f32, pub u32);

impl Eq for MinDist {}

impl PartialOrd for MinDist {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for MinDist {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
