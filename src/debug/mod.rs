//! `--debug-dir`: a picture of every stage, front and side (like the paper's Fig. 20).
//!
//! In: the stages of a run — the scan's points, the decomposition ([`Stages`]: reference
//! layers, solid, regions and their centres, the region tree), the optimised skeleton, the
//! rig. Out: one PNG per stage, 01_slices … 06_profiles.
//!
//! [`stages`] decides what each stage's picture shows as a [`Scene`] (3D points, lines,
//! markers, labels); [`views`] projects a scene into a front and a side panel, its labels
//! kept apart by [`labels`]; [`raster`] draws pixels, lines, discs and [`font`] text;
//! [`palette`] picks the colours (the person's left and right the same in every
//! picture); [`profiles`] draws 06's radius charts straight onto a [`Canvas`]. Every
//! picture is [`PICTURE_SIZE`], whatever the scan.
//!
//! [`Stages`]: crate::skeleton::Stages

pub mod font;
pub mod labels;
pub mod palette;
pub mod paper;
pub mod profiles;
pub mod raster;
pub mod scene;
pub mod stages;
pub mod views;

pub use font::text_size;
pub use palette::{bone_colour, palette, part_colour, Side, LEFT, RIGHT};
pub use profiles::write_profiles;
pub use raster::{Canvas, Rgb, WHITE};
pub use scene::{Scene, LINE_WIDTH, POINT_ALPHA};
pub use stages::{
    write_failed_stages, write_rig, write_skeleton_stages, write_stages, write_surface,
};
pub use views::{render_canvas, render_views, Layout, View, PICTURE_SIZE};
