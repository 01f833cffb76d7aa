//! The rig stage: a named curve skeleton in, a humanoid rig out — checked, then skinned.
//!
//! - [`humanoid`]: joints at anatomical places on the skeleton's chains, a hierarchy
//!   rooted at the hips, the person's left told from their right ([`build_rig`]).
//! - [`flexed_thigh`]: the hip and knee joints of a thigh flexed against the trunk,
//!   from the body's depth.
//! - [`body_fit`]: joints fitted to the body itself once the rig stands (ankles above the
//!   heels, elbows and knees brought back inside).
//! - [`check`]: the self-check every rig passes before anything is written, or the
//!   reason it is refused.
//! - [`skin`]: weights by bone heat over the surface, for the skinned mesh.
//! - [`tpose`]: the rig and its surface reposed into VRM's T-pose by those weights.
//! - [`stature`]: the standing height the proportions are read with.
//! - [`joints`] and [`polyline`]: the bones and their names per preset; chains as
//!   arc-length polylines.

pub mod body_fit;
pub mod check;
pub(crate) mod flexed_thigh;
pub mod humanoid;
pub mod joints;
pub(crate) mod polyline;
pub mod skin;
pub mod stature;
#[cfg(test)]
pub(crate) mod stick;
pub mod tpose;

pub use body_fit::{ankles_above_the_heels, knees_mid_depth, settle_middle_joints};
pub use humanoid::{build_rig, build_rig_in, rig_up};
pub use joints::{link_parents, Bone, Joint, Naming, Rig};
pub(crate) use polyline::Polyline;
pub use stature::{head_top_height, stature};
