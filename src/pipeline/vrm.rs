//! The rig as a VRM 1.0 avatar. VRM's rest pose is the T-pose (its tpose.md), and
//! applications pose the humanoid from it (three-vrm's normalized bones take the rest as
//! the T-pose, whatever it is), so the rig and its surface are first reposed into it
//! ([`crate::rig::tpose`]) — unless the skin weights would tear the surface doing so, when
//! the scan's own pose stays the rest pose, with a warning. Then the glb's scene of that
//! (same names, look and extras, plus the rest pose's account), each joint named to its
//! humanoid bone by [`crate::rig::Bone::vrm`], is written by [`export::write_vrm`].

use std::path::Path;

use serde_json::json;

use super::{with_scene, OutFrame, Posed, RigOptions, RigOutput};
use crate::error::{Error, Result};
use crate::export;
use crate::geometry::Geometry;
use crate::rig::tpose::{self, Distortion};
use crate::rig::Rig;

/// Why a `.vrm` is not written in the scan's own frame.
pub const VRM_FRAME_INPUT_REFUSED: &str =
    "a .vrm is always in VRM's frame (+Y up, facing +Z, metres, feet on y = 0): drop --frame input";

/// The rest pose a `.vrm` was written in.
#[derive(Clone, Debug)]
pub struct VrmRest {
    /// The T-pose (else the scan's own pose).
    pub t_pose: bool,
    /// Measured over a mesh's triangles (else over a cloud's neighbour pairs).
    pub mesh: bool,
    /// What reposing into the T-pose did to the surface (measured either way).
    pub distortion: Distortion,
}

impl VrmRest {
    /// The warning when the scan's pose was kept.
    pub fn warning(&self) -> Option<String> {
        let d = &self.distortion;
        let share = 100.0 * (d.stretched + d.flipped) as f32 / d.elements.max(1) as f32;
        let what = if self.mesh {
            "triangles stretched or shrunk over 3× or turned over"
        } else {
            "neighbour pairs stretched or shrunk over 3×"
        };
        (!self.t_pose).then(|| {
            format!(
                "the .vrm keeps the scan's pose as its rest pose, not VRM's T-pose: turning the arms out to the sides by the skin weights would tear the surface (an edge {:.1}× longer or shorter, {share:.2} % of its {what}; the limits are {}× and {:.2} %), so VRM animations will pose the arms off by their angle in the scan",
                d.worst_edge,
                tpose::WORST_EDGE_LIMIT,
                100.0 * tpose::BAD_SHARE_LIMIT,
            )
        })
    }
}

/// The scan's surface and rig in the T-pose (input frame), and the distortion of the
/// surface on the way: over every triangle of a mesh, over near neighbours of a cloud.
pub fn t_posed(out: &RigOutput) -> (Geometry, Rig, Distortion) {
    let motion = tpose::t_pose_motion(&out.rig);
    let rig = tpose::reposed_rig(&out.rig, &motion);
    let mut geometry = out.geometry.clone();
    for (p, w) in geometry.positions.iter_mut().zip(&out.weights) {
        *p = motion.skin(*p, w);
    }
    let (before, after) = (&out.geometry.positions, &geometry.positions);
    let d = if out.geometry.is_mesh() {
        let tris = &out.geometry.triangles;
        tpose::mesh_distortion(before, after, tris, &out.weights, &motion, |_| true)
    } else {
        tpose::cloud_distortion(&out.rig, before, after, &out.weights)
    };
    (geometry, rig, d)
}

/// Writes the rig as a `.vrm` (VRM 1.0), atomically; an existing file is replaced only with
/// `force`. Only in the glTF frame, which is VRM's. Returns the rest pose it was written in.
pub fn write_rig_vrm(
    out: &RigOutput,
    source: &Path,
    dest: &Path,
    opts: &RigOptions,
    force: bool,
) -> Result<VrmRest> {
    if opts.frame != OutFrame::Gltf {
        return Err(Error::bad_input(dest, VRM_FRAME_INPUT_REFUSED));
    }
    let (geometry, rig, distortion) = t_posed(out);
    let rest = VrmRest {
        t_pose: distortion.acceptable(),
        mesh: out.geometry.is_mesh(),
        distortion,
    };
    let (geometry, rig) = if rest.t_pose {
        (&geometry, &rig)
    } else {
        (&out.geometry, &out.rig)
    };
    // Every joint of the rig is a humanoid bone: the map follows the rig's own list.
    let humanoid: Vec<&str> = rig.joints.iter().map(|j| j.bone.vrm()).collect();
    let posed = Posed {
        geometry,
        rig,
        motion: None,
    };
    with_scene(out, posed, source, opts, |scene| {
        let mut scene = scene.clone();
        scene.extras["slicerig"]["rest_pose"] = json!({
            "pose": if rest.t_pose { "t-pose" } else { "scan" },
            "how": "the arms turned at the shoulders, elbows and wrists onto the sides; the surface by linear blend skinning with the rig's weights",
            "t_pose_distortion": rest.distortion,
        });
        export::write_vrm(dest, &scene, &humanoid, force)
    })?;
    Ok(rest)
}
