//! The rig as a VRM 1.0 avatar: the glb's scene (same mesh, names, extras), each joint named
//! to its humanoid bone by [`crate::rig::Bone::vrm`], written by [`export::write_vrm`].

use std::path::Path;

use super::{with_scene, OutFrame, Posed, RigOptions, RigOutput};
use crate::error::{Error, Result};
use crate::export;

/// Why a `.vrm` is not written in the scan's own frame.
pub const VRM_FRAME_INPUT_REFUSED: &str =
    "a .vrm is always in VRM's frame (+Y up, facing +Z, metres, feet on y = 0): drop --frame input";

/// Writes the rig as a `.vrm` (VRM 1.0), atomically; an existing file is replaced only with
/// `force`. Only in the glTF frame, which is VRM's.
pub fn write_rig_vrm(
    out: &RigOutput,
    source: &Path,
    dest: &Path,
    opts: &RigOptions,
    force: bool,
) -> Result<()> {
    if opts.frame != OutFrame::Gltf {
        return Err(Error::bad_input(dest, VRM_FRAME_INPUT_REFUSED));
    }
    // Every joint of the rig is a humanoid bone: the map follows the rig's own list.
    let humanoid: Vec<&str> = out.rig.joints.iter().map(|j| j.bone.vrm()).collect();
    let posed = Posed {
        geometry: &out.geometry,
        rig: &out.rig,
        motion: None,
    };
    with_scene(out, posed, source, opts, |scene| {
        export::write_vrm(dest, scene, &humanoid, force)
    })
}
