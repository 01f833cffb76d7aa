//! Plain geometry shared by every stage.

use glam::Vec3;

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
