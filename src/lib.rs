//! slicerig: a scan of a human in, a rigged glTF character out.
//!
//! The method's stages, one folder each, plain data in and out:
//! [`io`] (a scan file in, points or a mesh out) → [`skeleton`] (the paper's stages in
//! their order: normalize §4.1, voxel, slice §4.2, regions §4.2, graph labels §4.3,
//! refine §4.3–4.4; readings, seams and contact read a scan again when its rig fails)
//! → [`rig`] (humanoid joints, the self-check, skin weights) → [`export`] (glTF, BVH).
//! [`pipeline`] wires them for one scan, [`batch`] for many; [`debug`] draws each stage.

pub mod batch;
pub mod debug;
pub mod error;
pub mod export;
pub mod geometry;
pub mod io;
pub mod motion;
pub mod pipeline;
pub mod rig;
pub mod skeleton;
pub mod surface;
mod timing;
