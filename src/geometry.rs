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

/// What a scan says about its look, beside its shape: kept for the output glb, never used
/// by the rig. A separate struct (not fields of [`Geometry`]) so every stage that only
/// needs the shape is untouched.
#[derive(Clone, Debug, Default)]
pub struct Appearance {
    /// Linear RGBA per vertex (same order and count as the positions).
    pub colors: Option<Vec<[f32; 4]>>,
    /// Texture coordinates in glTF's convention (v grows downwards from the image's top).
    pub uvs: Vec<[f32; 2]>,
    /// Per triangle, the index into `uvs` of each corner; empty when the scan has no UVs,
    /// otherwise as long as the triangles.
    pub uv_triangles: Vec<[u32; 3]>,
    pub materials: Vec<Material>,
    /// Per triangle, its index into `materials`; empty means every triangle uses material 0.
    pub triangle_material: Vec<u32>,
    /// One line each, for stderr: things of the look that could not be kept.
    pub warnings: Vec<String>,
}

impl Appearance {
    pub fn has_uvs(&self) -> bool {
        !self.uv_triangles.is_empty()
    }

    /// Nothing to keep: no colours, UVs or materials.
    pub fn is_plain(&self) -> bool {
        self.colors.is_none() && !self.has_uvs() && self.materials.is_empty()
    }
}

/// A surface material: a base colour (linear RGBA) and, optionally, a colour texture.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub base_color: [f32; 4],
    pub texture: Option<Texture>,
}

/// An image as it was in its file (PNG or JPEG), to embed unchanged.
#[derive(Clone, Debug)]
pub struct Texture {
    pub mime: &'static str,
    pub bytes: Vec<u8>,
}

impl Texture {
    /// The image when its bytes are PNG or JPEG (the two formats glTF allows).
    pub fn from_bytes(bytes: Vec<u8>) -> Option<Texture> {
        let mime = if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            "image/png"
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            "image/jpeg"
        } else {
            return None;
        };
        Some(Texture { mime, bytes })
    }
}

/// An 8-bit-style sRGB-encoded component (0–1) as linear light, as glTF's COLOR_0 wants.
pub fn srgb_to_linear(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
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

/// Disjoint sets over `0..n` (union–find with path halving). Each set's root is its
/// smallest member, so a set's name does not depend on the order of the unions.
#[derive(Clone, Debug)]
pub struct DisjointSets {
    root: Vec<u32>,
}

impl DisjointSets {
    pub fn new(n: usize) -> Self {
        DisjointSets {
            root: (0..n as u32).collect(),
        }
    }
    /// The smallest member of `x`'s set.
    pub fn find(&mut self, x: usize) -> usize {
        let mut x = x as u32;
        while self.root[x as usize] != x {
            self.root[x as usize] = self.root[self.root[x as usize] as usize];
            x = self.root[x as usize];
        }
        x as usize
    }
    /// Joins the sets of `a` and `b`; whether they were apart.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.root[a.max(b)] = a.min(b) as u32;
        }
        a != b
    }
}

/// Each vertex's neighbours along a mesh's triangle edges, sorted, each once (a
/// triangle with an index out of range is left out).
#[derive(Clone, Debug, Default)]
pub struct VertexRings {
    /// Neighbours of vertex i: `next[start[i]..start[i + 1]]`.
    start: Vec<u32>,
    next: Vec<u32>,
}

impl VertexRings {
    pub fn of_mesh(n: usize, triangles: &[[u32; 3]]) -> VertexRings {
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 6);
        for t in triangles
            .iter()
            .filter(|t| t.iter().all(|&i| (i as usize) < n))
        {
            for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                edges.push((i, j));
                edges.push((j, i));
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut start = vec![0u32; n + 1];
        for &(i, _) in &edges {
            start[i as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let next = edges.iter().map(|&(_, j)| j).collect();
        VertexRings { start, next }
    }

    /// How many vertices.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of vertex `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.next[self.start[i] as usize..self.start[i + 1] as usize]
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disjoint_sets_are_named_by_their_smallest_member() {
        let mut d = DisjointSets::new(6);
        assert!(d.union(4, 2));
        assert!(d.union(5, 4));
        assert!(!d.union(2, 5));
        assert!(d.union(1, 0));
        assert_eq!([d.find(5), d.find(4), d.find(2)], [2, 2, 2]);
        assert_eq!((d.find(0), d.find(1), d.find(3)), (0, 0, 3));
    }
}
