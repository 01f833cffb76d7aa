//! slicerig: a scan of a human in, a rigged glTF character out.
//!
//! Stages, one module each, plain data in and out:
//! [`io`] → [`normalize`] (§4.1) → [`voxel`] → [`slice`] (§4.2) → [`regions`] (§4.2)
//! → [`graph`] (labels, §4.3) → [`refine`] (§4.3–4.4) → [`humanoid`] → [`check`] (the
//! self-check) → [`skin`] → [`export`]. [`skeleton`] and [`pipeline`] wire them;
//! [`readings`] reads a scan again when its rig fails (cut along [`seams`], finer grids,
//! peeling, [`contact`] cuts); [`debug`] draws each stage.

pub mod batch;
pub mod contact;
pub mod debug;
pub mod error;
pub mod export;
pub mod geometry;
pub mod graph;
pub mod io;
pub mod normalize;
pub mod pipeline;
pub mod readings;
pub mod refine;
pub mod regions;
pub mod rig;
pub mod seams;
pub mod skeleton;
pub mod skin;
pub mod slice;
pub mod voxel;

// Old paths kept until the other stages move into their folders (issue #13).
pub use rig as humanoid;
pub use rig::check;
