//! Helpers shared by the integration tests.
#![allow(dead_code)]

use glam::Vec3;
use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn samples() -> PathBuf {
    root().join("samples")
}

/// ../shared/data/humans, or None when this checkout has no shared data.
pub fn shared_cases() -> Option<PathBuf> {
    let d = std::env::var_os("SLICERIG_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("..").join("shared"))
        .join("data")
        .join("humans");
    d.is_dir().then_some(d)
}

/// Generalised winding number of a closed (or nearly closed) triangle mesh around
/// `p`: about 1 inside, about 0 outside; small holes barely change it.
pub fn winding(mesh: &slicerig::geometry::Geometry, p: Vec3) -> f32 {
    let mut total = 0.0f64;
    for t in &mesh.triangles {
        let a = (mesh.positions[t[0] as usize] - p).as_dvec3();
        let b = (mesh.positions[t[1] as usize] - p).as_dvec3();
        let c = (mesh.positions[t[2] as usize] - p).as_dvec3();
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * num.atan2(den);
    }
    (total / (4.0 * std::f64::consts::PI)) as f32
}

/// Share of the skeleton's used nodes inside the mesh.
pub fn inside_share(
    sk: &slicerig::skeleton::graph::CurveSkeleton,
    mesh: &slicerig::geometry::Geometry,
) -> f32 {
    let deg = sk.degree();
    let used: Vec<Vec3> = sk
        .nodes
        .iter()
        .zip(&deg)
        .filter(|(_, d)| **d > 0)
        .map(|(n, _)| n.position)
        .collect();
    let inside = used.iter().filter(|p| winding(mesh, **p) > 0.5).count();
    inside as f32 / used.len().max(1) as f32
}

pub fn load(path: &Path) -> slicerig::geometry::Geometry {
    slicerig::io::load(path).unwrap_or_else(|e| panic!("{e}"))
}
