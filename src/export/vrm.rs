//! The VRM 1.0 avatar (`.vrm`): the binary glTF of [`super::gltf`] with every joint at rest
//! without rotation (translations only: VRM's humanoid bones carry no rest rotation or
//! scale, so an application can pose them in the model's own axes), and the `VRMC_vrm` root
//! extension (specVersion "1.0"): the humanoid bone map, and a meta whose licence fields are
//! at their most restrictive, for the author to set. No lookAt, expressions or firstPerson:
//! the spec makes them optional and a scan has no eyes or morph targets to drive.

use std::collections::HashSet;

use glam::Quat;
use serde::Serialize;
use serde_json::{json, Value};

use super::gltf::{self, node_of_joint};
use super::ExportScene;
use crate::error::{Error, Result};

/// The `VRMC_vrm` version written.
pub const SPEC_VERSION: &str = "1.0";
/// The VRM Public License 1.0: the one licence document VRM 1.0 accepts.
pub const LICENSE_URL: &str = "https://vrm.dev/licenses/1.0/";
/// `meta.authors` needs one non-empty name; this one says it must be replaced.
pub const AUTHOR_PLACEHOLDER: &str = "unknown — set the author";

/// The humanoid bones VRM 1.0 requires (its humanoid.md, "Required").
const REQUIRED_BONES: [&str; 15] = [
    "hips",
    "spine",
    "head",
    "leftUpperArm",
    "leftLowerArm",
    "leftHand",
    "rightUpperArm",
    "rightLowerArm",
    "rightHand",
    "leftUpperLeg",
    "leftLowerLeg",
    "leftFoot",
    "rightUpperLeg",
    "rightLowerLeg",
    "rightFoot",
];

/// Builds the `.vrm` in memory. `humanoid[i]` is joint `i`'s VRM 1.0 humanoid bone name;
/// the joints must already stand in VRM's frame (+Y up, facing +Z, metres, feet on y = 0)
/// and pose (the T-pose). The same scene always gives the same bytes.
pub fn to_vrm(scene: &ExportScene, humanoid: &[&str]) -> Result<Vec<u8>> {
    let extension = vrmc_vrm(scene, humanoid)?;
    let rest = vec![Quat::IDENTITY; scene.joints.len()];
    let (mut root, bin) = gltf::document(scene, &rest)?;
    // The identity is written as no rotation at all.
    for i in 0..scene.joints.len() {
        if let Some(node) = root.nodes.get_mut(node_of_joint(i).value()) {
            node.rotation = None;
        }
    }
    root.extensions_used.push("VRMC_vrm".to_string());
    let glb = gltf::finish_as(root, bin, |root| {
        serde_json::to_vec(&WithExtensions {
            root,
            extensions: json!({ "VRMC_vrm": extension }),
        })
    })?;
    Ok(glb.into_bytes())
}

/// The document with root extensions the `gltf-json` types do not model (its own
/// `extensions` is never set here, so the key is not written twice).
#[derive(Serialize)]
struct WithExtensions<'a> {
    #[serde(flatten)]
    root: &'a gltf_json::Root,
    extensions: Value,
}

/// The `VRMC_vrm` object: specVersion, humanoid, meta. A bone map that is incomplete,
/// ambiguous or not one name per joint is a bug upstream.
fn vrmc_vrm(scene: &ExportScene, humanoid: &[&str]) -> Result<Value> {
    let bad = |msg: String| Err(Error::Internal(format!("cannot write the VRM: {msg}")));
    if humanoid.len() != scene.joints.len() {
        return bad(format!(
            "{} humanoid bone names for {} joints",
            humanoid.len(),
            scene.joints.len()
        ));
    }
    let mut seen = HashSet::new();
    if let Some(twice) = humanoid.iter().find(|b| !seen.insert(**b)) {
        return bad(format!("the humanoid bone {twice} is on two joints"));
    }
    if let Some(missing) = REQUIRED_BONES.iter().find(|b| !seen.contains(*b)) {
        return bad(format!("the rig has no {missing}, a bone VRM requires"));
    }
    let bones: serde_json::Map<String, Value> = humanoid
        .iter()
        .enumerate()
        .map(|(i, b)| (b.to_string(), json!({ "node": node_of_joint(i).value() })))
        .collect();
    Ok(json!({
        "specVersion": SPEC_VERSION,
        "humanoid": { "humanBones": bones },
        "meta": meta(scene),
    }))
}

/// The model's information and licence: its name, a placeholder author, and every
/// permission at its most restrictive value (written out rather than left to the defaults,
/// so that the author sees each one to set).
fn meta(scene: &ExportScene) -> Value {
    let name = if scene.mesh_name.is_empty() {
        "scan"
    } else {
        scene.mesh_name.as_str()
    };
    json!({
        "name": name,
        "version": "1",
        "authors": [AUTHOR_PLACEHOLDER],
        "licenseUrl": LICENSE_URL,
        "avatarPermission": "onlyAuthor",
        "allowExcessivelyViolentUsage": false,
        "allowExcessivelySexualUsage": false,
        "commercialUsage": "personalNonProfit",
        "allowPoliticalOrReligiousUsage": false,
        "allowAntisocialOrHateUsage": false,
        "creditNotation": "required",
        "allowRedistribution": false,
        "modification": "prohibited",
    })
}

#[cfg(test)]
mod tests {
    use super::super::verify::{cylinder, joint, scene, skin_weights};
    use super::super::ExportJoint;
    use super::*;
    use crate::error::Error;
    use crate::rig::Bone;
    use glam::{Mat4, Vec3};

    /// Every bone of the rig, named by VRM, standing in an A-pose (the rig's own list and
    /// hierarchy, so a bone added to it is tested here too).
    fn humanoid_joints() -> (Vec<ExportJoint>, Vec<&'static str>) {
        let bones = Bone::ALL;
        let spot = |b: Bone| -> Vec3 {
            let side = match b.vrm() {
                n if n.starts_with("left") => 1.0,
                n if n.starts_with("right") => -1.0,
                _ => 0.0,
            };
            let i = bones.iter().position(|&x| x == b).unwrap_or(0) as f32;
            // A made-up but distinct spot per bone; only the bookkeeping is tested.
            Vec3::new(side * (0.1 + 0.02 * i), 1.8 - 0.08 * i, 0.01 * i)
        };
        let joints = bones
            .iter()
            .map(|&b| {
                let parent = b.parent().and_then(|p| bones.iter().position(|&x| x == p));
                let head = spot(b);
                let mut j = joint(b.vrm(), parent, head.into(), (head + Vec3::Y * 0.05).into());
                j.roll_hint = Vec3::Z;
                j
            })
            .collect();
        (joints, bones.iter().map(|b| b.vrm()).collect())
    }

    fn parse(bytes: &[u8]) -> Value {
        let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
        serde_json::from_slice(&bytes[20..20 + len]).expect("JSON chunk")
    }

    #[test]
    fn the_extension_maps_every_bone_to_its_unrotated_node() {
        let (joints, names) = humanoid_joints();
        let geometry = cylinder(0.0, 1.8, 0.2, 6, 8);
        let weights = skin_weights(&geometry.positions, &joints);
        let scene = scene(&geometry, &joints, &weights);
        let bytes = to_vrm(&scene, &names).expect("export");
        assert_eq!(
            bytes,
            to_vrm(&scene, &names).expect("again"),
            "deterministic"
        );
        let doc = parse(&bytes);
        assert_eq!(doc["extensionsUsed"], json!(["VRMC_vrm"]));
        let vrm = &doc["extensions"]["VRMC_vrm"];
        assert_eq!(vrm["specVersion"], "1.0");
        let bones = vrm["humanoid"]["humanBones"]
            .as_object()
            .expect("humanBones");
        assert_eq!(bones.len(), Bone::ALL.len());
        let nodes = doc["nodes"].as_array().expect("nodes");
        for b in Bone::ALL {
            let node = bones[b.vrm()]["node"].as_u64().expect("a node index") as usize;
            let n = &nodes[node];
            assert_eq!(n["name"], b.vrm(), "{}", b.vrm());
            assert!(
                n.get("rotation").is_none() && n.get("scale").is_none(),
                "{n}"
            );
            assert!(n.get("matrix").is_none(), "{n}");
        }
        // No node anywhere is rotated or scaled (the end nodes and the rig root neither).
        assert!(nodes.iter().all(|n| n.get("rotation").is_none()));
        let meta = &vrm["meta"];
        assert_eq!(meta["name"], "subject");
        assert_eq!(meta["authors"], json!([AUTHOR_PLACEHOLDER]));
        assert_eq!(meta["licenseUrl"], LICENSE_URL);
        assert_eq!(meta["avatarPermission"], "onlyAuthor");
        assert_eq!(meta["commercialUsage"], "personalNonProfit");
        assert_eq!(meta["modification"], "prohibited");
        assert_eq!(meta["allowRedistribution"], false);
        assert!(vrm.get("lookAt").is_none() && vrm.get("expressions").is_none());
        // The rest of the file is the glb's (same scene extras and mesh name).
        assert_eq!(doc["scenes"][0]["extras"], scene.extras);
    }

    #[test]
    fn joints_rest_at_their_heads_and_the_bind_matrices_undo_them() {
        let (joints, names) = humanoid_joints();
        let geometry = cylinder(0.0, 1.8, 0.2, 6, 8);
        let weights = skin_weights(&geometry.positions, &joints);
        let bytes = to_vrm(&scene(&geometry, &joints, &weights), &names).expect("export");
        let gltf = ::gltf::Gltf::from_slice(&bytes).expect("the gltf crate reads the vrm");
        let blob = gltf.blob.as_deref().expect("a BIN chunk");
        let skin = gltf.document.skins().next().expect("a skin");
        let ibms: Vec<_> = skin
            .reader(|_| Some(blob))
            .read_inverse_bind_matrices()
            .expect("IBMs")
            .collect();
        // World position: the sum of the translations up the chain of parents.
        for (i, (j, node)) in joints.iter().zip(skin.joints()).enumerate() {
            let (t, r, s) = node.transform().decomposed();
            assert_eq!((r, s), ([0.0, 0.0, 0.0, 1.0], [1.0; 3]), "joint {i}");
            let mut world = Vec3::from(t);
            let mut p = j.parent;
            while let Some(k) = p {
                world += joints[k].head - joints[k].parent.map_or(Vec3::ZERO, |q| joints[q].head);
                p = joints[k].parent;
            }
            assert!((world - j.head).length() < 1e-5, "joint {i}: {world}");
            let ibm = Mat4::from_cols_array_2d(&ibms[i]);
            assert!(ibm.abs_diff_eq(Mat4::from_translation(-j.head), 1e-6));
        }
    }

    #[test]
    fn an_incomplete_or_ambiguous_bone_map_is_a_bug() {
        let (joints, mut names) = humanoid_joints();
        let geometry = cylinder(0.0, 1.8, 0.2, 6, 8);
        let weights = skin_weights(&geometry.positions, &joints);
        let s = scene(&geometry, &joints, &weights);
        assert!(matches!(to_vrm(&s, &names[1..]), Err(Error::Internal(_))));
        names[1] = "hips";
        assert!(matches!(to_vrm(&s, &names), Err(Error::Internal(_))));
        names[1] = "leftEye";
        let err = to_vrm(&s, &names).expect_err("no spine");
        assert!(err.to_string().contains("spine"), "{err}");
    }
}
