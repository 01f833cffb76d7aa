//! Motion capture onto the rig. In: a [`Clip`] (a source skeleton with its rest pose and, per
//! frame, each joint's local rotation and the root's position — read from BVH by
//! [`crate::io::read_bvh`], or from a skinned glTF rig's animation by
//! [`crate::io::read_gltf_clip`]) and a [`Target`] (the rig's bones at rest, in the output frame);
//! out: an [`Animation`] (per frame, each bone's local rotation and the hips' translation)
//! that the glTF writer turns into animation channels.
//!
//! Stages, one module each: [`map`] finds the source's limbs by the skeleton's shape (its five
//! ends: the head, two hands, two feet; the long bones of each limb), not by one table of
//! names (bones in two pieces joined by a twist joint read as one); [`retarget`] re-expresses each source bone's motion for the rig's own rest pose
//! (the source bone's rest direction aligned with the rig bone's, the source's twist kept),
//! scales the root's travel by leg length and keeps the feet on the floor where the source's
//! are.

pub mod map;
pub mod retarget;

pub use map::{map_skeleton, BoneMap, Segment};
pub use retarget::{retarget, Animation, Target, TargetBone};

use std::path::Path;

use glam::{Quat, Vec3};

use crate::error::{Error, Result};

/// A clip read and mapped onto the humanoid bones, ready to retarget onto any rig.
#[derive(Clone, Debug)]
pub struct Motion {
    pub clip: Clip,
    pub map: BoneMap,
}

impl Motion {
    /// Reads a clip — a BVH file, or animation `name` (the first when `None`) of a skinned
    /// glTF rig — and maps its skeleton; every error names the file.
    pub fn read(path: &Path, name: Option<&str>) -> Result<Motion> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let clip = match ext.as_str() {
            "glb" | "gltf" => crate::io::read_gltf_clip(path, name)?,
            _ if name.is_some() => {
                return Err(Error::bad_input(
                    path,
                    "--clip names an animation of a .glb or .gltf source; a BVH holds one clip",
                ))
            }
            _ => crate::io::read_bvh(path)?,
        };
        let map = map_skeleton(&clip).map_err(|why| {
            Error::bad_input(
                path,
                format!("cannot retarget this clip onto a human: {why}"),
            )
        })?;
        Ok(Motion { clip, map })
    }
}

/// One joint of a clip's skeleton. An end site is a joint without channels.
#[derive(Clone, Debug)]
pub struct ClipJoint {
    pub name: String,
    /// Index of the parent, always earlier in the list; `None` for the root only.
    pub parent: Option<usize>,
    /// Rest position relative to the parent, in the parent's rest frame.
    pub offset: Vec3,
    /// Rest rotation relative to the parent (the identity for BVH, whose rest pose is the
    /// pose with every channel at zero).
    pub rest: Quat,
}

/// One frame: the root's position (in the clip's world) and every joint's local rotation.
#[derive(Clone, Debug)]
pub struct Pose {
    pub root: Vec3,
    pub local: Vec<Quat>,
}

/// A motion clip: a skeleton and its frames, evenly spaced in time.
#[derive(Clone, Debug)]
pub struct Clip {
    pub name: String,
    pub joints: Vec<ClipJoint>,
    /// Seconds between frames.
    pub frame_time: f32,
    pub frames: Vec<Pose>,
}

impl Clip {
    /// The rest pose in the clip's world: each joint's rotation and position.
    pub fn rest_world(&self) -> (Vec<Quat>, Vec<Vec3>) {
        let local: Vec<Quat> = self.joints.iter().map(|j| j.rest).collect();
        let root = self.joints.first().map(|j| j.offset).unwrap_or(Vec3::ZERO);
        let mut rot = Vec::new();
        let mut pos = Vec::new();
        self.world(&Pose { root, local }, &mut rot, &mut pos);
        (rot, pos)
    }

    /// Forward kinematics of one pose into `rot` and `pos` (cleared and refilled, so a caller
    /// reuses them across frames).
    pub fn world(&self, pose: &Pose, rot: &mut Vec<Quat>, pos: &mut Vec<Vec3>) {
        rot.clear();
        pos.clear();
        for (i, joint) in self.joints.iter().enumerate() {
            let local = pose.local.get(i).copied().unwrap_or(joint.rest);
            match joint.parent {
                Some(p) if p < i => {
                    pos.push(pos[p] + rot[p] * joint.offset);
                    rot.push((rot[p] * local).normalize());
                }
                _ => {
                    pos.push(pose.root);
                    rot.push(local.normalize());
                }
            }
        }
    }

    /// The clip's length in seconds (from the first frame to the last).
    pub fn duration(&self) -> f32 {
        self.frame_time * self.frames.len().saturating_sub(1) as f32
    }
}

#[cfg(test)]
mod tests;
