//! Output of the rig. In: an [`ExportScene`] (the scan's geometry, the rig's joints in the
//! output frame, the skin weights, names and extras); out: a binary glTF (`gltf`: the node
//! hierarchy, the skin and its inverse bind matrices, the mesh primitive and its buffers, the
//! scene's extras) or a BVH rest skeleton ([`bvh`]), written atomically ([`write_atomic`]);
//! or that glb as a VRM 1.0 avatar ([`vrm`]: unrotated joints, the `VRMC_vrm` extension).
//!
//! Binary glTF output: the rig as a node hierarchy, a skin over it, and the scan as one skinned
//! mesh (triangles) or point cloud (points).
//!
//! Layout of the scene: a root node named after the mesh holds the joint hierarchy (rooted at the
//! hips); the skinned mesh node sits beside it at the scene root, without a transform, because a
//! skinned mesh ignores both its own transform and its parents' (the Khronos validator warns when
//! it is placed below another node). Every joint node carries its rest pose as translation and
//! rotation relative to its parent, with the joint's local +Y pointing along the bone, so
//! importers that build bones from nodes lay them along the limbs. Each leaf joint has an extra
//! child node `<name>_end` at its tail that is not part of the skin.

mod animation;
mod append;
pub mod bvh;
mod gltf;
mod look;
#[cfg(test)]
mod verify;
pub mod vrm;

pub use append::with_animation;
pub use gltf::{to_glb, to_glb_parts, Glb};
pub use vrm::to_vrm;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Mat3, Quat, Vec3};

use crate::error::{Error, Result};
use crate::geometry::{Appearance, Geometry};

/// One joint of the rig, in world space (the output frame).
#[derive(Clone, Debug)]
pub struct ExportJoint {
    pub name: String,
    /// Index into the joints slice; exactly one root (the hips, index 0), parents before children.
    pub parent: Option<usize>,
    /// Joint position.
    pub head: Vec3,
    /// Where the bone points: its child joint, or an end point for leaves.
    pub tail: Vec3,
    /// A direction the joint's local +Z leans towards (e.g. the body's front); it is made
    /// orthogonal to the bone.
    pub roll_hint: Vec3,
}

/// Everything that goes into one glb.
#[derive(Clone, Debug)]
pub struct ExportScene<'a> {
    /// No triangles: a point cloud (POINTS primitive); otherwise a triangle mesh.
    pub geometry: &'a Geometry,
    pub joints: &'a [ExportJoint],
    /// Per vertex, up to 4 (joint index, weight). Normalised here; a vertex without any positive
    /// weight is bound to the root.
    pub weights: &'a [[(u16, f32); 4]],
    pub mesh_name: String,
    /// Written to `asset.generator`.
    pub generator: String,
    /// Written to the scene's extras (nothing is written for `null`).
    pub extras: serde_json::Value,
    /// The scan's colours, UVs and materials (for the input vertices), when it has any.
    pub appearance: Option<&'a Appearance>,
    /// A retargeted clip, its bones in the order of `joints`.
    pub animation: Option<&'a crate::motion::Animation>,
}

/// Below this length (the sine of the angle to the bone) a direction is too close to the bone
/// to define the roll.
const AXIS_EPS: f32 = 1e-3;

/// The rest rotation of each joint in world space: local +Y from head to tail, local +Z towards
/// `roll_hint` made orthogonal to the bone. When the hint is (nearly) parallel to the bone, the
/// parent's +Z (then +X) is used instead, and failing that any perpendicular. A joint whose head
/// and tail coincide keeps its parent's rotation (the identity for the root).
pub fn joint_world_rotations(joints: &[ExportJoint]) -> Vec<Quat> {
    let mut out: Vec<Quat> = Vec::with_capacity(joints.len());
    for joint in joints {
        let inherited = joint
            .parent
            .and_then(|p| out.get(p).copied())
            .unwrap_or(Quat::IDENTITY);
        out.push(rest_rotation(joint, inherited));
    }
    out
}

fn rest_rotation(joint: &ExportJoint, inherited: Quat) -> Quat {
    let Some(y) = (joint.tail - joint.head).try_normalize() else {
        return inherited;
    };
    let perpendicular = |v: Vec3| -> Option<Vec3> {
        let v = v.try_normalize()?;
        let p = v - y * y.dot(v);
        if p.length() > AXIS_EPS {
            p.try_normalize()
        } else {
            None
        }
    };
    let z = perpendicular(joint.roll_hint)
        .or_else(|| perpendicular(inherited * Vec3::Z))
        .or_else(|| perpendicular(inherited * Vec3::X))
        .unwrap_or_else(|| y.any_orthonormal_vector());
    // A second projection removes what rounding left of the bone direction in a short `p`.
    let z = (z - y * y.dot(z)).normalize();
    let x = y.cross(z);
    Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize()
}

/// Writes the glb atomically: to a temporary file in the same folder, then renamed into place.
/// An existing file is kept (and `Error::Output` returned) unless `force`; on any failure no
/// partial output file is left behind.
pub fn write_glb(path: &Path, scene: &ExportScene, force: bool) -> Result<()> {
    let glb = to_glb_parts(scene)?;
    write_atomic_parts(path, &[&glb.head, &glb.bin], force)
}

/// Writes the `.vrm` atomically, as [`write_glb`]; `humanoid[i]` is joint `i`'s VRM bone.
pub fn write_vrm(path: &Path, scene: &ExportScene, humanoid: &[&str], force: bool) -> Result<()> {
    write_atomic(path, &to_vrm(scene, humanoid)?, force)
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so the file
/// is either complete or absent. Refuses (`Error::output`) to replace an existing file
/// unless `force`; never leaves a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
    write_atomic_parts(path, &[bytes], force)
}

/// [`write_atomic`] of the parts one after the other.
pub fn write_atomic_parts(path: &Path, parts: &[&[u8]], force: bool) -> Result<()> {
    let exists = || fs::symlink_metadata(path).is_ok();
    let refuse = || Error::output(path, "already exists (use --force to replace it)");
    if !force && exists() {
        return Err(refuse());
    }
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::output(path, "is not a file path"))?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    // A missing output folder is made, as `mkdir -p` would.
    if !folder.is_dir() {
        fs::create_dir_all(folder)
            .map_err(|e| Error::output(path, format!("cannot make its folder: {e}")))?;
    }

    static SERIAL: AtomicU64 = AtomicU64::new(0);
    let tmp: PathBuf = folder.join(format!(
        "{}.tmp{}.{}",
        file_name.to_string_lossy(),
        std::process::id(),
        SERIAL.fetch_add(1, Ordering::Relaxed)
    ));
    let discard = |e: Error| {
        let _ = fs::remove_file(&tmp);
        e
    };
    write_new_file(&tmp, parts)
        .map_err(|e| discard(Error::output(path, format!("cannot write: {e}"))))?;

    if force {
        return fs::rename(&tmp, path)
            .map_err(|e| discard(Error::output(path, format!("cannot replace: {e}"))));
    }
    // Without force, a hard link publishes the file only if the name is still free, even if
    // another process created it since the check above.
    match fs::hard_link(&tmp, path) {
        Ok(()) => {
            let _ = fs::remove_file(&tmp);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(discard(refuse())),
        Err(_) if exists() => Err(discard(refuse())),
        // The file system has no hard links: fall back to a plain rename.
        Err(_) => fs::rename(&tmp, path)
            .map_err(|e| discard(Error::output(path, format!("cannot write: {e}")))),
    }
}

fn write_new_file(path: &Path, parts: &[&[u8]]) -> std::io::Result<()> {
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    for bytes in parts {
        file.write_all(bytes)?;
    }
    file.sync_all()
}

#[cfg(test)]
mod tests {
    use super::verify::{chain, close, cylinder, joint, scene, scratch_dir, skin_weights};
    use super::*;

    #[test]
    fn rotations_follow_bones_and_roll_hints() {
        let mut joints = chain();
        // A zero-length leaf keeps its parent's rotation.
        joints.push(joint("stub", Some(2), [0.5, 1.8, 1.0], [0.5, 1.8, 1.0]));
        let rotations = joint_world_rotations(&joints);
        assert_eq!(rotations.len(), joints.len());
        for (i, (j, r)) in joints.iter().zip(&rotations).enumerate() {
            assert!(r.is_finite() && r.is_normalized(), "joint {i}: {r}");
            let (x, y, z) = (*r * Vec3::X, *r * Vec3::Y, *r * Vec3::Z);
            assert!(close(x, y.cross(z), 1e-5), "joint {i}: right-handed");
            if let Some(dir) = (j.tail - j.head).try_normalize() {
                assert!(close(y, dir, 1e-5), "joint {i}: +Y along the bone");
                assert!(z.dot(dir).abs() < 1e-5, "joint {i}: +Z across the bone");
            }
        }
        // The hips point up with +Z exactly on the hint.
        assert!(close(rotations[0] * Vec3::Z, Vec3::Z, 1e-6));
        // The last bone is parallel to its hint: the parent's +Z is not, so it is used.
        assert!(close(rotations[3] * Vec3::Y, rotations[2] * Vec3::Y, 1e-6));
        assert_eq!(rotations[3], rotations[2]);
        let parent_z = rotations[1] * Vec3::Z;
        let dir = (joints[2].tail - joints[2].head).normalize();
        let expected = (parent_z - dir * dir.dot(parent_z)).normalize();
        assert!(close(rotations[2] * Vec3::Z, expected, 1e-5));
        // Nothing usable at all still gives a valid frame.
        let lone = [ExportJoint {
            roll_hint: Vec3::new(f32::NAN, 0.0, 0.0),
            ..joint("hips", None, [0.0; 3], [0.0, 0.0, 2.0])
        }];
        let r = joint_world_rotations(&lone)[0];
        assert!(r.is_finite() && r.is_normalized());
        assert!(close(r * Vec3::Y, Vec3::Z, 1e-6));
    }

    #[test]
    fn write_refuses_an_existing_file_unless_forced() {
        let joints = chain();
        let geometry = cylinder(0.0, 1.8, 0.1, 4, 6);
        let weights = skin_weights(&geometry.positions, &joints);
        let first = scene(&geometry, &joints, &weights);
        let second = ExportScene {
            generator: "second".to_string(),
            ..first.clone()
        };
        let dir = scratch_dir("force");
        let path = dir.join("out.glb");
        write_glb(&path, &first, false).expect("first write");
        let before = fs::read(&path).expect("read");
        let err = write_glb(&path, &second, false).expect_err("refuse to overwrite");
        assert!(matches!(err, Error::Output { .. }), "{err}");
        assert!(err.to_string().contains("out.glb"), "{err}");
        assert_eq!(fs::read(&path).expect("read"), before);
        write_glb(&path, &second, true).expect("forced write");
        let after = fs::read(&path).expect("read");
        assert_eq!(after, to_glb(&second).expect("export"));
        assert_ne!(after, before);
        // No temporary files are left behind, whatever happened.
        let names: Vec<_> = fs::read_dir(&dir)
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.glb")]);
        // A missing folder is made; a folder that cannot be made (under a file) is an
        // output error.
        write_glb(&dir.join("missing").join("x.glb"), &first, false).expect("folder made");
        assert!(dir.join("missing").join("x.glb").is_file());
        let err = write_glb(&path.join("x.glb"), &first, true).expect_err("under a file");
        assert!(matches!(err, Error::Output { .. }), "{err}");
        let _ = fs::remove_dir_all(&dir);
    }
}
