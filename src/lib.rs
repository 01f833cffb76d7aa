//! slicerig: a scan of a human in, a rigged glTF character out.
//!
//! Stages, one module each, plain data in and out:
//! [`io`] → [`skeleton`] (the paper's stages in their own folder: normalize §4.1, voxel,
//! slice §4.2, regions §4.2, graph labels §4.3, refine §4.3–4.4; readings, seams and
//! contact read a scan again when its rig fails) → [`humanoid`] → [`check`] (the
//! self-check) → [`skin`] → [`export`]. [`pipeline`] wires them; [`debug`] draws each
//! stage.

pub mod batch;
pub mod bvh;
pub mod check;
pub mod debug;
pub mod draw;
pub mod error;
pub mod export;
pub mod geometry;
pub mod humanoid;
pub mod io;
pub mod pipeline;
pub mod skeleton;
pub mod skin;
