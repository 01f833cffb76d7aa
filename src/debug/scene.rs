//! [`Scene`]: what one stage wants to show, in 3D.

use super::raster::Rgb;
use glam::Vec3;

/// Opacity of one scene point; overlapping points darken, so a dense cloud
/// reads as shading.
pub const POINT_ALPHA: f32 = 0.3;
/// Thickness of scene lines, in pixels.
pub const LINE_WIDTH: f32 = 2.0;

/// A scene in 3D: what to draw.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Drawn first, as opaque squares [`Scene::cell_size`] wide and in order, so that
    /// later cells cover earlier ones where they fall on the same pixels.
    pub cells: Vec<(Vec3, Rgb)>,
    /// Side of a cell, in scene units.
    pub cell_size: f32,
    /// Drawn as 1-px dots, blended with [`POINT_ALPHA`].
    pub points: Vec<(Vec3, Rgb)>,
    /// Drawn [`LINE_WIDTH`] pixels thick.
    pub lines: Vec<(Vec3, Vec3, Rgb)>,
    /// Filled discs; the radius is in pixels.
    pub markers: Vec<(Vec3, Rgb, f32)>,
    /// Short text drawn next to a 3D point with the built-in font: to its right where
    /// there is room, else at the nearest free spot, with a leader line (see
    /// [`super::labels`]).
    pub labels: Vec<(Vec3, String, Rgb)>,
    /// Drawn at the top-left of the picture.
    pub title: String,
    /// What the colours mean, drawn as swatches at the top-right of the picture.
    pub legend: Vec<(String, Rgb)>,
}

/// Every position the scene draws at, for fitting it into a panel.
pub(super) fn positions(scene: &Scene) -> impl Iterator<Item = Vec3> + '_ {
    scene
        .cells
        .iter()
        .map(|c| c.0)
        .chain(scene.points.iter().map(|p| p.0))
        .chain(scene.lines.iter().flat_map(|l| [l.0, l.1]))
        .chain(scene.markers.iter().map(|m| m.0))
        .chain(scene.labels.iter().map(|l| l.0))
}
