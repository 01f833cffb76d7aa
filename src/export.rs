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

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Mat3, Mat4, Quat, Vec3};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::buffer::Target;
use json::validation::{Checked::Valid, USize64};

use crate::error::{Error, Result};
use crate::geometry::Geometry;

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
}

/// Skin-like base colour of the default material (linear RGBA).
const SKIN_COLOUR: [f32; 4] = [0.8, 0.6, 0.5, 1.0];
/// Below this length (the sine of the angle to the bone) a direction is too close to the bone
/// to define the roll.
const AXIS_EPS: f32 = 1e-3;
const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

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

/// Builds the binary glTF in memory. The same scene always gives the same bytes.
pub fn to_glb(scene: &ExportScene) -> Result<Vec<u8>> {
    check_scene(scene)?;
    let joints = scene.joints;
    let geometry = scene.geometry;
    let rotations = joint_world_rotations(joints);

    let mut root = json::Root {
        asset: json::Asset {
            generator: (!scene.generator.is_empty()).then(|| scene.generator.clone()),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = BinBuilder::default();

    // Vertex data.
    let vertex_count = geometry.positions.len();
    let (min, max) = bounds(&geometry.positions);
    let positions = bin.view(vec3_bytes(&geometry.positions), Some(Target::ArrayBuffer));
    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(
        Valid(json::mesh::Semantic::Positions),
        root.push(accessor(
            positions,
            vertex_count,
            ComponentType::F32,
            Type::Vec3,
            Some((min, max)),
        )),
    );

    let mut indices = None;
    if geometry.is_mesh() {
        let normals = vertex_normals(geometry);
        let view = bin.view(vec3_bytes(&normals), Some(Target::ArrayBuffer));
        attributes.insert(
            Valid(json::mesh::Semantic::Normals),
            root.push(accessor(
                view,
                vertex_count,
                ComponentType::F32,
                Type::Vec3,
                None,
            )),
        );
        let flat = geometry.triangles.iter().flatten();
        let (bytes, component) = if vertex_count < 65_536 {
            let bytes = flat.flat_map(|&i| (i as u16).to_le_bytes()).collect();
            (bytes, ComponentType::U16)
        } else {
            let bytes = flat.flat_map(|&i| i.to_le_bytes()).collect();
            (bytes, ComponentType::U32)
        };
        let view = bin.view(bytes, Some(Target::ElementArrayBuffer));
        indices = Some(root.push(accessor(
            view,
            geometry.triangles.len() * 3,
            component,
            Type::Scalar,
            None,
        )));
    }

    // Skin weights.
    let mut joint_bytes = Vec::new();
    let mut weight_bytes = Vec::with_capacity(vertex_count * 16);
    let narrow = joints.len() < 256;
    for (v, raw) in scene.weights.iter().enumerate() {
        let (ids, ws) = clean_influences(raw, joints.len())
            .map_err(|msg| Error::Internal(format!("skin weights of vertex {v}: {msg}")))?;
        for id in ids {
            if narrow {
                joint_bytes.push(id as u8);
            } else {
                joint_bytes.extend_from_slice(&id.to_le_bytes());
            }
        }
        for w in ws {
            weight_bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    let view = bin.view(joint_bytes, Some(Target::ArrayBuffer));
    let component = if narrow {
        ComponentType::U8
    } else {
        ComponentType::U16
    };
    attributes.insert(
        Valid(json::mesh::Semantic::Joints(0)),
        root.push(accessor(view, vertex_count, component, Type::Vec4, None)),
    );
    let view = bin.view(weight_bytes, Some(Target::ArrayBuffer));
    attributes.insert(
        Valid(json::mesh::Semantic::Weights(0)),
        root.push(accessor(
            view,
            vertex_count,
            ComponentType::F32,
            Type::Vec4,
            None,
        )),
    );

    // Inverse bind matrices: the inverse of each joint's rest world matrix (rotation, then
    // translation to the head), built directly rather than by a general inversion.
    let ibm_bytes = joints
        .iter()
        .zip(&rotations)
        .flat_map(|(joint, &rot)| {
            let inv = rot.inverse();
            Mat4::from_rotation_translation(inv, -(inv * joint.head)).to_cols_array()
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    let view = bin.view(ibm_bytes, None);
    let ibm = root.push(accessor(
        view,
        joints.len(),
        ComponentType::F32,
        Type::Mat4,
        None,
    ));

    let material = root.push(json::Material {
        name: Some("skin".to_string()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(SKIN_COLOUR),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.8),
            ..Default::default()
        },
        ..Default::default()
    });
    let mode = if geometry.is_mesh() {
        json::mesh::Mode::Triangles
    } else {
        json::mesh::Mode::Points
    };
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: None,
        name: Some(scene.mesh_name.clone()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: None,
            indices,
            material: Some(material),
            mode: Valid(mode),
            targets: None,
        }],
        weights: None,
    });

    // Nodes: 0 is the rig root, 1..=n the joints in input order, then the end nodes of the
    // leaves, then the skinned mesh node.
    let node_of_joint = |i: usize| json::Index::<json::Node>::new(i as u32 + 1);
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    for (i, joint) in joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(i);
        }
    }
    root.push(json::Node {
        name: Some(scene.mesh_name.clone()),
        children: Some(vec![node_of_joint(0)]),
        ..Default::default()
    });
    let mut end_nodes = Vec::new();
    let mut next_end = joints.len() as u32 + 1;
    for (i, joint) in joints.iter().enumerate() {
        let (translation, rotation) = match joint.parent {
            Some(p) => {
                let inv = rotations[p].inverse();
                (
                    inv * (joint.head - joints[p].head),
                    (inv * rotations[i]).normalize(),
                )
            }
            None => (joint.head, rotations[i]),
        };
        let mut kids: Vec<_> = children[i].iter().map(|&c| node_of_joint(c)).collect();
        if kids.is_empty() {
            kids.push(json::Index::new(next_end));
            next_end += 1;
            end_nodes.push(json::Node {
                name: Some(format!("{}_end", joint.name)),
                translation: Some((rotations[i].inverse() * (joint.tail - joint.head)).into()),
                ..Default::default()
            });
        }
        root.push(json::Node {
            name: Some(joint.name.clone()),
            children: Some(kids),
            translation: Some(translation.into()),
            rotation: Some(json::scene::UnitQuaternion(rotation.to_array())),
            ..Default::default()
        });
    }
    for node in end_nodes {
        root.push(node);
    }
    let skin = root.push(json::Skin {
        extensions: None,
        extras: None,
        inverse_bind_matrices: Some(ibm),
        joints: (0..joints.len()).map(node_of_joint).collect(),
        name: Some(format!("{}_skin", scene.mesh_name)),
        skeleton: Some(node_of_joint(0)),
    });
    let mesh_node = root.push(json::Node {
        name: Some(format!("{}_mesh", scene.mesh_name)),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });

    let extras = if scene.extras.is_null() {
        None
    } else {
        let text = serde_json::to_string(&scene.extras)
            .map_err(|e| Error::Internal(format!("cannot encode the scene extras: {e}")))?;
        Some(
            json::extras::RawValue::from_string(text)
                .map_err(|e| Error::Internal(format!("cannot encode the scene extras: {e}")))?,
        )
    };
    let gltf_scene = root.push(json::Scene {
        extensions: None,
        extras,
        name: Some(scene.mesh_name.clone()),
        nodes: vec![json::Index::new(0), mesh_node],
    });
    root.scene = Some(gltf_scene);

    let (data, views) = bin.finish();
    root.buffer_views = views;
    root.push(json::Buffer {
        byte_length: USize64::from(data.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });

    let mut text = serde_json::to_vec(&root)
        .map_err(|e| Error::Internal(format!("cannot encode the glTF JSON: {e}")))?;
    pad_to_4(&mut text, b' ');
    glb_container(&text, &data)
}

/// Writes the glb atomically: to a temporary file in the same folder, then renamed into place.
/// An existing file is kept (and `Error::Output` returned) unless `force`; on any failure no
/// partial output file is left behind.
pub fn write_glb(path: &Path, scene: &ExportScene, force: bool) -> Result<()> {
    write_atomic(path, &to_glb(scene)?, force)
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so the file
/// is either complete or absent. Refuses (`Error::output`) to replace an existing file
/// unless `force`; never leaves a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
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
    write_new_file(&tmp, bytes)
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

fn write_new_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// Checks the invariants the exporter relies on; any failure is a bug upstream.
fn check_scene(scene: &ExportScene) -> Result<()> {
    let bad = |msg: String| Err(Error::Internal(format!("cannot export: {msg}")));
    let joints = scene.joints;
    if joints.is_empty() {
        return bad("the rig has no joints".into());
    }
    if joints.len() > usize::from(u16::MAX) + 1 {
        return bad(format!("{} joints, at most 65536 fit", joints.len()));
    }
    for (i, joint) in joints.iter().enumerate() {
        match joint.parent {
            None if i != 0 => return bad(format!("joint {i} ({}) is a second root", joint.name)),
            Some(p) if p >= i => {
                return bad(format!(
                    "joint {i} ({}) comes before its parent {p}",
                    joint.name
                ))
            }
            _ => {}
        }
        if !(joint.head.is_finite() && joint.tail.is_finite() && joint.roll_hint.is_finite()) {
            return bad(format!("joint {i} ({}) is not finite", joint.name));
        }
    }
    let geometry = scene.geometry;
    let n = geometry.positions.len();
    if n == 0 {
        return bad("no vertices".into());
    }
    if u32::try_from(n).is_err() {
        return bad(format!("{n} vertices are too many for glTF"));
    }
    if let Some(v) = geometry.positions.iter().position(|p| !p.is_finite()) {
        return bad(format!("vertex {v} is not finite"));
    }
    if scene.weights.len() != n {
        return bad(format!(
            "{} skin weight sets for {n} vertices",
            scene.weights.len()
        ));
    }
    if let Some(t) = geometry
        .triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= n))
    {
        return bad(format!("triangle {t} refers to a missing vertex"));
    }
    Ok(())
}

/// Up to four influences, cleaned for glTF: positive weights only, one slot per joint, sorted by
/// weight, summing to 1; unused slots are (0, 0). No positive weight at all binds to the root.
fn clean_influences(
    raw: &[(u16, f32); 4],
    joint_count: usize,
) -> std::result::Result<([u16; 4], [f32; 4]), String> {
    let mut merged: Vec<(u16, f32)> = Vec::with_capacity(4);
    for &(joint, w) in raw {
        if !(w.is_finite() && w > 0.0) {
            continue;
        }
        if usize::from(joint) >= joint_count {
            return Err(format!(
                "joint {joint} does not exist ({joint_count} joints)"
            ));
        }
        match merged.iter_mut().find(|(j, _)| *j == joint) {
            Some(slot) => slot.1 += w,
            None => merged.push((joint, w)),
        }
    }
    // Scale by the largest weight first so that huge inputs cannot overflow the sum.
    let largest = merged.iter().map(|&(_, w)| w).fold(0.0f32, f32::max);
    let mut ids = [0u16; 4];
    let mut ws = [0f32; 4];
    if !(largest.is_finite() && largest > 0.0) {
        ws[0] = 1.0;
        return Ok((ids, ws));
    }
    for slot in &mut merged {
        slot.1 /= largest;
    }
    let sum: f32 = merged.iter().map(|&(_, w)| w).sum();
    for slot in &mut merged {
        slot.1 /= sum;
    }
    merged.retain(|&(_, w)| w > 0.0);
    merged.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    for (k, &(j, w)) in merged.iter().enumerate() {
        ids[k] = j;
        ws[k] = w;
    }
    // Give the rounding remainder to the largest weight, so the sum is 1 to within an ulp.
    ws[0] = 1.0 - ws[1..].iter().sum::<f32>();
    Ok((ids, ws))
}

/// Area-weighted vertex normals; vertices in no (non-degenerate) triangle get +Y.
fn vertex_normals(geometry: &Geometry) -> Vec<Vec3> {
    let p = &geometry.positions;
    let mut acc = vec![Vec3::ZERO; p.len()];
    for &[a, b, c] in &geometry.triangles {
        let (a, b, c) = (a as usize, b as usize, c as usize);
        // Twice the area times the unit normal, so larger faces count more.
        let n = (p[b] - p[a]).cross(p[c] - p[a]);
        if n.is_finite() {
            acc[a] += n;
            acc[b] += n;
            acc[c] += n;
        }
    }
    acc.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

fn vec3_bytes(v: &[Vec3]) -> Vec<u8> {
    v.iter()
        .flat_map(|p| p.to_array())
        .flat_map(f32::to_le_bytes)
        .collect()
}

/// A JSON number holding exactly the f32 value (so min/max match the stored data bit for bit).
fn number(x: f32) -> serde_json::Value {
    serde_json::Number::from_f64(f64::from(x))
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

fn accessor(
    view: json::Index<json::buffer::View>,
    count: usize,
    component: ComponentType,
    kind: Type,
    min_max: Option<(Vec3, Vec3)>,
) -> json::Accessor {
    let as_json = |v: Vec3| serde_json::Value::Array(v.to_array().map(number).to_vec());
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: None,
        type_: Valid(kind),
        min: min_max.map(|(lo, _)| as_json(lo)),
        max: min_max.map(|(_, hi)| as_json(hi)),
        name: None,
        normalized: false,
        sparse: None,
    }
}

fn pad_to_4(bytes: &mut Vec<u8>, fill: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(fill);
    }
}

/// The binary chunk under construction (the glb's only buffer): each view starts on a 4-byte
/// boundary.
#[derive(Default)]
struct BinBuilder {
    data: Vec<u8>,
    views: Vec<json::buffer::View>,
}

impl BinBuilder {
    fn view(&mut self, bytes: Vec<u8>, target: Option<Target>) -> json::Index<json::buffer::View> {
        pad_to_4(&mut self.data, 0);
        self.views.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(self.data.len())),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        });
        self.data.extend_from_slice(&bytes);
        json::Index::new(self.views.len() as u32 - 1)
    }

    /// The padded data and its views.
    fn finish(mut self) -> (Vec<u8>, Vec<json::buffer::View>) {
        pad_to_4(&mut self.data, 0);
        (self.data, self.views)
    }
}

/// Header, JSON chunk, BIN chunk; both chunk payloads are already padded to 4 bytes.
fn glb_container(text: &[u8], bin: &[u8]) -> Result<Vec<u8>> {
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let too_big = || Error::Internal(format!("the glb would be {total} bytes, over 4 GiB"));
    let total32 = u32::try_from(total).map_err(|_| too_big())?;
    let text32 = u32::try_from(text.len()).map_err(|_| too_big())?;
    let bin32 = u32::try_from(bin.len()).map_err(|_| too_big())?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&text32.to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(text);
    out.extend_from_slice(&bin32.to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    out.extend_from_slice(bin);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn joint(name: &str, parent: Option<usize>, head: [f32; 3], tail: [f32; 3]) -> ExportJoint {
        ExportJoint {
            name: name.to_string(),
            parent,
            head: Vec3::from(head),
            tail: Vec3::from(tail),
            roll_hint: Vec3::Z,
        }
    }

    /// Three joints along a bent line; the last bone runs along +Z, parallel to its roll hint.
    fn chain() -> Vec<ExportJoint> {
        vec![
            joint("hips", None, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            joint("spine", Some(0), [0.0, 1.0, 0.0], [0.5, 1.8, 0.1]),
            joint("head", Some(1), [0.5, 1.8, 0.1], [0.5, 1.8, 1.0]),
        ]
    }

    fn stick_human() -> Vec<ExportJoint> {
        vec![
            joint("hips", None, [0.0, 1.0, 0.0], [0.0, 1.3, 0.0]),
            joint("spine", Some(0), [0.0, 1.3, 0.0], [0.0, 1.5, 0.02]),
            joint("neck", Some(1), [0.0, 1.5, 0.02], [0.0, 1.6, 0.03]),
            joint("head", Some(2), [0.0, 1.6, 0.03], [0.0, 1.85, 0.03]),
            joint(
                "leftUpperArm",
                Some(1),
                [0.18, 1.45, 0.0],
                [0.45, 1.25, 0.02],
            ),
            joint(
                "leftLowerArm",
                Some(4),
                [0.45, 1.25, 0.02],
                [0.7, 1.05, 0.1],
            ),
            joint(
                "rightUpperArm",
                Some(1),
                [-0.18, 1.45, 0.0],
                [-0.45, 1.25, 0.02],
            ),
            joint(
                "rightLowerArm",
                Some(6),
                [-0.45, 1.25, 0.02],
                [-0.7, 1.05, 0.1],
            ),
            joint(
                "leftUpperLeg",
                Some(0),
                [0.1, 0.95, 0.0],
                [0.12, 0.05, 0.05],
            ),
            joint(
                "rightUpperLeg",
                Some(0),
                [-0.1, 0.95, 0.0],
                [-0.12, 0.05, 0.05],
            ),
        ]
    }

    /// A closed-side cylinder along +Y, plus one vertex that no triangle uses.
    fn cylinder(bottom: f32, top: f32, radius: f32, rings: u32, segments: u32) -> Geometry {
        let mut g = Geometry::default();
        for r in 0..rings {
            let y = bottom + (top - bottom) * r as f32 / (rings - 1) as f32;
            for s in 0..segments {
                let a = std::f32::consts::TAU * s as f32 / segments as f32;
                g.positions
                    .push(Vec3::new(radius * a.cos(), y, radius * a.sin()));
            }
        }
        for r in 0..rings - 1 {
            for s in 0..segments {
                let a = r * segments + s;
                let b = r * segments + (s + 1) % segments;
                let (c, d) = (a + segments, b + segments);
                g.triangles.push([a, d, b]);
                g.triangles.push([a, c, d]);
            }
        }
        g.positions.push(Vec3::new(0.0, top + 0.5, 0.0));
        g
    }

    fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
        p.distance(a + ab * t)
    }

    /// Unnormalised weights on the two nearest bones, plus a few awkward vertices: all-zero
    /// weights, a duplicated joint, a zero-weight slot with a stray index, negative and NaN.
    fn skin_weights(points: &[Vec3], joints: &[ExportJoint]) -> Vec<[(u16, f32); 4]> {
        let mut out: Vec<[(u16, f32); 4]> = points
            .iter()
            .map(|&p| {
                let mut d: Vec<(f32, u16)> = joints
                    .iter()
                    .enumerate()
                    .map(|(i, j)| (segment_distance(p, j.head, j.tail), i as u16))
                    .collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0));
                let w = |x: f32| 1.0 / (x + 1e-3);
                [(d[0].1, w(d[0].0)), (d[1].1, w(d[1].0)), (0, 0.0), (0, 0.0)]
            })
            .collect();
        out[0] = [(1, 0.0), (2, 0.0), (0, 0.0), (0, 0.0)];
        out[1] = [(2, 3.0), (2, 3.0), (1, 4.0), (7, 0.0)];
        out[2] = [(1, -1.0), (0, f32::NAN), (2, 0.5), (0, 0.0)];
        out[3] = [(0, 0.25), (1, 0.25), (2, 0.25), (0, 0.25)];
        out
    }

    fn scene<'a>(
        geometry: &'a Geometry,
        joints: &'a [ExportJoint],
        weights: &'a [[(u16, f32); 4]],
    ) -> ExportScene<'a> {
        ExportScene {
            geometry,
            joints,
            weights,
            mesh_name: "subject".to_string(),
            generator: "slicerig test".to_string(),
            extras: serde_json::json!({"height": 1.85, "source": "synthetic"}),
        }
    }

    fn scratch_dir(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("slicerig-export-{}-{tag}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("create a temporary folder");
        dir
    }

    /// With SLICERIG_EXPORT_KEEP set to a folder, keep a copy of a test's glb there (to run the
    /// Khronos validator on it).
    fn keep(name: &str, bytes: &[u8]) {
        if let Some(dir) = std::env::var_os("SLICERIG_EXPORT_KEEP") {
            let dir = PathBuf::from(dir);
            fs::create_dir_all(&dir).expect("create the keep folder");
            fs::write(dir.join(name), bytes).expect("keep a glb");
        }
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol
    }

    /// World matrix and parent of every node reachable from the default scene.
    fn world_matrices(doc: &gltf::Document) -> (HashMap<usize, Mat4>, HashMap<usize, usize>) {
        fn walk(
            node: gltf::Node,
            up: Mat4,
            world: &mut HashMap<usize, Mat4>,
            parent: &mut HashMap<usize, usize>,
        ) {
            let (t, r, s) = node.transform().decomposed();
            let m = up
                * Mat4::from_scale_rotation_translation(
                    Vec3::from(s),
                    Quat::from_array(r),
                    Vec3::from(t),
                );
            assert!(world.insert(node.index(), m).is_none(), "node used twice");
            for child in node.children() {
                parent.insert(child.index(), node.index());
                walk(child, m, world, parent);
            }
        }
        let (mut world, mut parent) = (HashMap::new(), HashMap::new());
        let scene = doc.default_scene().expect("a default scene");
        for node in scene.nodes() {
            walk(node, Mat4::IDENTITY, &mut world, &mut parent);
        }
        (world, parent)
    }

    /// Reads a glb back with the `gltf` crate and checks it against the scene it came from.
    fn check_export(bytes: &[u8], scene: &ExportScene) {
        let gltf = gltf::Gltf::from_slice(bytes).expect("the gltf crate reads the glb");
        let doc = &gltf.document;
        let blob = gltf.blob.as_deref().expect("a BIN chunk");
        let data = |b: gltf::Buffer| (b.index() == 0).then_some(blob);
        let joints = scene.joints;
        let n = joints.len();
        assert_eq!(
            doc.as_json().asset.generator.as_deref(),
            Some(scene.generator.as_str())
        );

        // Hierarchy: [rig root, skinned mesh node] at the scene root.
        let gltf_scene = doc.default_scene().expect("a default scene");
        let extras = gltf_scene.extras().as_ref().expect("scene extras");
        let extras: serde_json::Value = serde_json::from_str(extras.get()).expect("JSON extras");
        assert_eq!(extras, scene.extras);
        let roots: Vec<_> = gltf_scene.nodes().collect();
        assert_eq!(roots.len(), 2);
        let (rig, mesh_node) = (&roots[0], &roots[1]);
        assert_eq!(rig.name(), Some(scene.mesh_name.as_str()));
        assert_eq!(
            Mat4::from_cols_array_2d(&rig.transform().matrix()),
            Mat4::IDENTITY
        );
        assert_eq!(
            Mat4::from_cols_array_2d(&mesh_node.transform().matrix()),
            Mat4::IDENTITY
        );
        assert_eq!(mesh_node.children().count(), 0);
        let skin = mesh_node.skin().expect("the mesh node is skinned");
        let joint_nodes: Vec<_> = skin.joints().collect();
        assert_eq!(joint_nodes.len(), n);
        let rig_children: Vec<_> = rig.children().map(|c| c.index()).collect();
        assert_eq!(rig_children, vec![joint_nodes[0].index()]);
        assert_eq!(
            skin.skeleton().map(|s| s.index()),
            Some(joint_nodes[0].index())
        );

        // Joints: names, parents, world rest pose, inverse bind matrices, end nodes.
        let (world, parent) = world_matrices(doc);
        let ibms: Vec<[[f32; 4]; 4]> = skin
            .reader(data)
            .read_inverse_bind_matrices()
            .expect("inverse bind matrices")
            .collect();
        assert_eq!(ibms.len(), n);
        let is_joint = |i: usize| joint_nodes.iter().any(|j| j.index() == i);
        for (i, (j, node)) in joints.iter().zip(&joint_nodes).enumerate() {
            assert_eq!(node.name(), Some(j.name.as_str()));
            let expected_parent = j.parent.map_or(rig.index(), |p| joint_nodes[p].index());
            assert_eq!(parent.get(&node.index()), Some(&expected_parent));
            let w = world[&node.index()];
            let (s, _, t) = w.to_scale_rotation_translation();
            assert!(close(s, Vec3::ONE, 1e-5), "joint {i} scale {s}");
            assert!(close(t, j.head, 1e-5), "joint {i} at {t}, head {}", j.head);
            let dir = (j.tail - j.head).normalize();
            let y = w.transform_vector3(Vec3::Y);
            assert!(close(y, dir, 1e-4), "joint {i}: +Y {y}, bone {dir}");
            let z = w.transform_vector3(Vec3::Z);
            assert!(z.dot(dir).abs() < 1e-4, "joint {i}: +Z not across the bone");
            let hint = j.roll_hint - dir * dir.dot(j.roll_hint);
            if hint.length() > 1e-2 {
                assert!(z.dot(hint.normalize()) > 1.0 - 1e-4, "joint {i}: roll");
            }
            let product = Mat4::from_cols_array_2d(&ibms[i]) * w;
            assert!(
                product.abs_diff_eq(Mat4::IDENTITY, 1e-5),
                "joint {i}: IBM x world = {product}"
            );
            let ends: Vec<_> = node.children().filter(|c| !is_joint(c.index())).collect();
            let leaf = !joints.iter().any(|k| k.parent == Some(i));
            if leaf {
                assert_eq!(ends.len(), 1, "joint {i} has one end node");
                assert_eq!(ends[0].name(), Some(format!("{}_end", j.name).as_str()));
                let tail = world[&ends[0].index()].w_axis.truncate();
                assert!(close(tail, j.tail, 1e-5), "joint {i}: end at {tail}");
            } else {
                assert!(ends.is_empty(), "joint {i} is no leaf");
            }
        }

        // Buffer views: 4-byte aligned, targets only on vertex and index data.
        let ibm_view = skin
            .inverse_bind_matrices()
            .and_then(|a| a.view())
            .expect("IBM view");
        for view in doc.views() {
            assert_eq!(view.offset() % 4, 0);
            if view.index() == ibm_view.index() {
                assert_eq!(view.target(), None);
            } else {
                assert!(view.target().is_some());
            }
        }

        // Mesh.
        let mesh = mesh_node.mesh().expect("a mesh");
        let prims: Vec<_> = mesh.primitives().collect();
        assert_eq!(prims.len(), 1);
        let prim = &prims[0];
        assert!(prim.material().double_sided());
        let reader = prim.reader(data);
        let geometry = scene.geometry;
        let vertices = geometry.positions.len();
        let positions: Vec<Vec3> = reader
            .read_positions()
            .expect("POSITION")
            .map(Vec3::from)
            .collect();
        assert_eq!(positions, geometry.positions);
        let pos = prim
            .get(&gltf::Semantic::Positions)
            .expect("POSITION accessor");
        let (lo, hi) = bounds(&geometry.positions);
        let as_vec = |v: serde_json::Value| -> Vec3 {
            let a: [f32; 3] = serde_json::from_value(v).expect("three numbers");
            Vec3::from(a)
        };
        assert_eq!(pos.min().map(as_vec), Some(lo));
        assert_eq!(pos.max().map(as_vec), Some(hi));
        let view_target = |a: gltf::Accessor| a.view().and_then(|v| v.target());
        assert_eq!(view_target(pos), Some(gltf::buffer::Target::ArrayBuffer));
        if geometry.is_mesh() {
            assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
            for normal in reader.read_normals().expect("NORMAL") {
                assert!((Vec3::from(normal).length() - 1.0).abs() < 1e-5);
            }
            let indices: Vec<u32> = reader.read_indices().expect("indices").into_u32().collect();
            let flat: Vec<u32> = geometry.triangles.iter().flatten().copied().collect();
            assert_eq!(indices, flat);
            let acc = prim.indices().expect("indices accessor");
            let wanted = if vertices < 65_536 {
                gltf::accessor::DataType::U16
            } else {
                gltf::accessor::DataType::U32
            };
            assert_eq!(acc.data_type(), wanted);
            assert_eq!(
                view_target(acc),
                Some(gltf::buffer::Target::ElementArrayBuffer)
            );
        } else {
            assert_eq!(prim.mode(), gltf::mesh::Mode::Points);
            assert!(reader.read_normals().is_none());
            assert!(prim.indices().is_none());
        }

        // Skin weights.
        let joints_acc = prim.get(&gltf::Semantic::Joints(0)).expect("JOINTS_0");
        let wanted = if n < 256 {
            gltf::accessor::DataType::U8
        } else {
            gltf::accessor::DataType::U16
        };
        assert_eq!(joints_acc.data_type(), wanted);
        let ids: Vec<[u16; 4]> = reader
            .read_joints(0)
            .expect("JOINTS_0")
            .into_u16()
            .collect();
        let ws: Vec<[f32; 4]> = reader
            .read_weights(0)
            .expect("WEIGHTS_0")
            .into_f32()
            .collect();
        assert_eq!(ids.len(), vertices);
        assert_eq!(ws.len(), vertices);
        for (v, (id, w)) in ids.iter().zip(&ws).enumerate() {
            let sum: f32 = w.iter().sum();
            assert!((sum - 1.0).abs() < 1e-6, "vertex {v}: weights sum to {sum}");
            for k in 0..4 {
                assert!(w[k] >= 0.0);
                assert!(usize::from(id[k]) < n);
                if w[k] == 0.0 {
                    assert_eq!(id[k], 0, "vertex {v}: unused slot {k} has a joint");
                } else {
                    assert!(!id[..k].contains(&id[k]), "vertex {v}: joint twice");
                }
            }
            // The same influences as the input, normalised (or the root alone for none).
            let mut expected: Vec<(u16, f32)> = Vec::new();
            for (j, x) in scene.weights[v] {
                if x.is_finite() && x > 0.0 {
                    match expected.iter_mut().find(|e| e.0 == j) {
                        Some(e) => e.1 += x,
                        None => expected.push((j, x)),
                    }
                }
            }
            let total: f32 = expected.iter().map(|e| e.1).sum();
            if expected.is_empty() {
                expected.push((0, 1.0));
            }
            let stored: Vec<(u16, f32)> = (0..4)
                .filter(|&k| w[k] > 0.0)
                .map(|k| (id[k], w[k]))
                .collect();
            assert_eq!(stored.len(), expected.len(), "vertex {v}");
            for (j, x) in expected {
                let x = if total > 0.0 { x / total } else { x };
                assert!(
                    stored
                        .iter()
                        .any(|&(sj, sx)| sj == j && (sx - x).abs() < 1e-5),
                    "vertex {v}: joint {j} should weigh {x}, stored {stored:?}"
                );
            }
        }
    }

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
    fn weights_are_cleaned_for_gltf() {
        let clean = |raw: [(u16, f32); 4]| clean_influences(&raw, 3).expect("valid");
        assert_eq!(clean([(2, 0.0); 4]), ([0; 4], [1.0, 0.0, 0.0, 0.0]));
        let (ids, ws) = clean([(2, 3.0), (2, 3.0), (1, 4.0), (9, 0.0)]);
        assert_eq!(ids, [2, 1, 0, 0]);
        assert!((ws[0] - 0.6).abs() < 1e-6 && (ws[1] - 0.4).abs() < 1e-6);
        assert_eq!(&ws[2..], &[0.0, 0.0]);
        let (ids, ws) = clean([(1, f32::MAX), (2, f32::MAX), (0, f32::INFINITY), (0, -1.0)]);
        assert_eq!((ids, ws), ([1, 2, 0, 0], [0.5, 0.5, 0.0, 0.0]));
        let (_, ws) = clean([(0, 0.1), (1, 0.2), (2, 0.3), (0, 0.7)]);
        assert!((ws.iter().sum::<f32>() - 1.0).abs() <= 2.0 * f32::EPSILON);
        assert!(clean_influences(&[(3, 0.5), (0, 0.5), (0, 0.0), (0, 0.0)], 3).is_err());
    }

    #[test]
    fn chain_mesh_reads_back() {
        let joints = chain();
        let geometry = cylinder(-0.1, 1.9, 0.15, 6, 8);
        let weights = skin_weights(&geometry.positions, &joints);
        let scene = scene(&geometry, &joints, &weights);
        let dir = scratch_dir("chain");
        let path = dir.join("chain.glb");
        write_glb(&path, &scene, false).expect("write the glb");
        let bytes = fs::read(&path).expect("read the glb");
        check_export(&bytes, &scene);
        keep("chain_mesh.glb", &bytes);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn stick_human_mesh_and_cloud_read_back() {
        let joints = stick_human();
        let mesh = cylinder(0.0, 1.85, 0.2, 12, 10);
        let cloud = Geometry {
            positions: mesh.positions.clone(),
            triangles: Vec::new(),
        };
        let weights = skin_weights(&mesh.positions, &joints);
        let dir = scratch_dir("human");
        for (name, geometry) in [("human_mesh.glb", &mesh), ("human_cloud.glb", &cloud)] {
            let scene = scene(geometry, &joints, &weights);
            let path = dir.join(name);
            write_glb(&path, &scene, false).expect("write the glb");
            let bytes = fs::read(&path).expect("read the glb");
            check_export(&bytes, &scene);
            keep(name, &bytes);
        }
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn export_is_deterministic() {
        let joints = stick_human();
        let geometry = cylinder(0.0, 1.85, 0.2, 9, 7);
        let weights = skin_weights(&geometry.positions, &joints);
        let scene = scene(&geometry, &joints, &weights);
        let a = to_glb(&scene).expect("first export");
        let b = to_glb(&scene).expect("second export");
        assert_eq!(a, b);
        assert_eq!(&a[..4], b"glTF");
        assert_eq!(a.len() % 4, 0);
        let total = u32::from_le_bytes([a[8], a[9], a[10], a[11]]);
        assert_eq!(total as usize, a.len());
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

    #[test]
    fn large_inputs_use_wide_index_types() {
        let joints: Vec<ExportJoint> = (0..300usize)
            .map(|i| {
                let x = |k: usize| if k.is_multiple_of(2) { 0.0 } else { 0.002 };
                joint(
                    &format!("j{i}"),
                    i.checked_sub(1),
                    [x(i), i as f32 * 0.01, 0.0],
                    [x(i + 1), (i + 1) as f32 * 0.01, 0.0],
                )
            })
            .collect();
        let rows = 35_000u32;
        let mut geometry = Geometry::default();
        for k in 0..rows {
            let y = k as f32 * 3.0 / rows as f32;
            geometry.positions.push(Vec3::new(-0.1, y, 0.0));
            geometry.positions.push(Vec3::new(0.1, y, 0.0));
        }
        for k in 0..rows - 1 {
            let a = 2 * k;
            geometry.triangles.push([a, a + 1, a + 3]);
            geometry.triangles.push([a, a + 3, a + 2]);
        }
        let weights: Vec<[(u16, f32); 4]> = (0..geometry.positions.len())
            .map(|v| {
                let j = (v as u64 * 300 / geometry.positions.len() as u64) as u16;
                [(j, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)]
            })
            .collect();
        let scene = scene(&geometry, &joints, &weights);
        let bytes = to_glb(&scene).expect("export");
        check_export(&bytes, &scene);
        keep("wide.glb", &bytes);
    }

    #[test]
    fn inconsistent_scenes_are_internal_errors() {
        let joints = chain();
        let geometry = cylinder(0.0, 1.8, 0.1, 4, 6);
        let weights = skin_weights(&geometry.positions, &joints);
        let fails = |geometry: &Geometry, joints: &[ExportJoint], weights: &[[(u16, f32); 4]]| {
            let result = to_glb(&scene(geometry, joints, weights));
            assert!(matches!(result, Err(Error::Internal(_))));
        };
        fails(&geometry, &joints, &weights[1..]);
        fails(&geometry, &[], &weights);
        let mut two_roots = chain();
        two_roots[2].parent = None;
        fails(&geometry, &two_roots, &weights);
        let mut forward = chain();
        forward[1].parent = Some(2);
        fails(&geometry, &forward, &weights);
        let mut nan_joint = chain();
        nan_joint[1].tail.x = f32::NAN;
        fails(&geometry, &nan_joint, &weights);
        let mut bad_weight = weights.clone();
        bad_weight[5][0] = (3, 1.0);
        fails(&geometry, &joints, &bad_weight);
        let mut bad_triangle = geometry.clone();
        bad_triangle.triangles[0][1] = bad_triangle.positions.len() as u32;
        fails(&bad_triangle, &joints, &weights);
        let mut nan_vertex = geometry.clone();
        nan_vertex.positions[4].y = f32::INFINITY;
        fails(&nan_vertex, &joints, &weights);
        fails(&Geometry::default(), &joints, &[]);
        // A failed export writes nothing.
        let dir = scratch_dir("fail");
        let path = dir.join("bad.glb");
        assert!(write_glb(&path, &scene(&geometry, &joints, &weights[1..]), true).is_err());
        assert_eq!(fs::read_dir(&dir).expect("list").count(), 0);
        let _ = fs::remove_dir_all(&dir);
    }
}
