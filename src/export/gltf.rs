//! The binary glTF: the scene's invariants checked, then the document built step by step
//! (vertex data, skin weights, inverse bind matrices, the mesh primitive, the joint node
//! hierarchy, the skin, the scene with its extras) into one JSON chunk and one BIN chunk.

use std::collections::BTreeMap;

use glam::{Mat4, Quat, Vec3};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::buffer::Target;
use json::validation::{Checked, Checked::Valid, USize64};
use rayon::prelude::*;

use super::animation;
use super::look::{self, Layout};
use super::{joint_world_rotations, ExportJoint, ExportScene};
use crate::error::{Error, Result};
use crate::geometry::Geometry;

/// Skin-like base colour of the default material (linear RGBA).
const SKIN_COLOUR: [f32; 4] = [0.8, 0.6, 0.5, 1.0];
const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The mesh primitive's vertex attributes.
type Attributes = BTreeMap<Checked<json::mesh::Semantic>, json::Index<json::Accessor>>;

/// Builds the binary glTF in memory. The same scene always gives the same bytes.
pub fn to_glb(scene: &ExportScene) -> Result<Vec<u8>> {
    Ok(to_glb_parts(scene)?.into_bytes())
}

/// [`to_glb`] as its two parts, to be written one after the other without copying the
/// binary chunk into one buffer.
pub fn to_glb_parts(scene: &ExportScene) -> Result<Glb> {
    let (root, bin) = document(scene, &joint_world_rotations(scene.joints))?;
    finish(root, bin)
}

/// A binary glTF: `head` (the header, the JSON chunk and the binary chunk's header),
/// then `bin` (the binary chunk's padded data).
pub struct Glb {
    pub head: Vec<u8>,
    pub bin: Vec<u8>,
}

impl Glb {
    pub fn into_bytes(self) -> Vec<u8> {
        let mut out = self.head;
        out.extend_from_slice(&self.bin);
        out
    }
}

/// The glTF document and its binary chunk, each joint at rest under `rotations` (its
/// world rotation; [`joint_world_rotations`] for the glb, the identity for a VRM).
pub(super) fn document(
    scene: &ExportScene,
    rotations: &[Quat],
) -> Result<(json::Root, BinBuilder)> {
    check_scene(scene)?;
    if rotations.len() != scene.joints.len() {
        return Err(Error::Internal(format!(
            "cannot export: {} rest rotations for {} joints",
            rotations.len(),
            scene.joints.len()
        )));
    }
    let mut root = json::Root {
        asset: json::Asset {
            generator: (!scene.generator.is_empty()).then(|| scene.generator.clone()),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = BinBuilder::default();

    // The pushes below fix the order of accessors, views and nodes in the file; what the
    // scan's look adds comes after the rig's data, so a scan without one is unchanged.
    let layout = Layout::new(scene);
    let (mut attributes, indices) = vertex_data(&mut root, &mut bin, scene.geometry, &layout);
    skin_attributes(&mut root, &mut bin, scene, &layout, &mut attributes)?;
    let ibm = inverse_bind_matrices(&mut root, &mut bin, scene.joints, rotations);
    look_attributes(&mut root, &mut bin, &layout, &mut attributes);
    let mesh = mesh_primitive(&mut root, &mut bin, scene, &layout, attributes, indices);
    joint_nodes(&mut root, scene, rotations);
    let joints = scene.joints;
    let skin = root.push(json::Skin {
        extensions: None,
        extras: None,
        inverse_bind_matrices: Some(ibm),
        joints: (0..joints.len()).map(node_of_joint).collect(),
        name: Some(format!("{}_skin", scene.mesh_name)),
        skeleton: Some(node_of_joint(0)),
    });
    if let Some(anim) = scene.animation {
        let nodes: Vec<_> = (0..joints.len()).map(node_of_joint).collect();
        animation::add_animation(&mut root, &mut bin, anim, &nodes, 0);
    }
    let mesh_node = root.push(json::Node {
        name: Some(format!("{}_mesh", scene.mesh_name)),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let gltf_scene = root.push(json::Scene {
        extensions: None,
        extras: scene_extras(scene)?,
        name: Some(scene.mesh_name.clone()),
        nodes: vec![json::Index::new(0), mesh_node],
    });
    root.scene = Some(gltf_scene);
    Ok((root, bin))
}

/// Positions (with their bounds) and, for a mesh, normals and triangle indices (16-bit
/// when every vertex fits), one index accessor per primitive. The normals are the input
/// mesh's, so copies split at UV seams keep their vertex's normal.
fn vertex_data(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    input: &Geometry,
    layout: &Layout,
) -> (Attributes, Vec<Option<json::Index<json::Accessor>>>) {
    let geometry: &Geometry = &layout.geometry;
    let vertex_count = geometry.positions.len();
    let (min, max) = bounds(&geometry.positions);
    // Positions, normals, joints and weights, and the triangles' indices.
    let per_vertex = if geometry.is_mesh() { 24 } else { 12 } + 24;
    bin.reserve(vertex_count * per_vertex + geometry.triangles.len() * 12);
    let positions = bin.view_with(Some(Target::ArrayBuffer), |data| {
        push_vec3(data, &geometry.positions)
    });
    let mut attributes = Attributes::new();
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

    let mut indices = vec![None; layout.groups.len()];
    if geometry.is_mesh() {
        let mut normals = vertex_normals(input);
        if let Some(map) = &layout.input_vertex {
            normals = map.iter().map(|&v| normals[v as usize]).collect();
        }
        let view = bin.view_with(Some(Target::ArrayBuffer), |data| push_vec3(data, &normals));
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
        for ((_, range), slot) in layout.groups.iter().zip(&mut indices) {
            let flat = geometry.triangles[range.clone()].iter().flatten();
            let (bytes, component) = if vertex_count < 65_536 {
                let bytes = flat.flat_map(|&i| (i as u16).to_le_bytes()).collect();
                (bytes, ComponentType::U16)
            } else {
                let bytes = flat.flat_map(|&i| i.to_le_bytes()).collect();
                (bytes, ComponentType::U32)
            };
            let view = bin.view(bytes, Some(Target::ElementArrayBuffer));
            *slot = Some(root.push(accessor(
                view,
                range.len() * 3,
                component,
                Type::Scalar,
                None,
            )));
        }
    }
    (attributes, indices)
}

/// JOINTS_0 (8-bit when every joint fits) and WEIGHTS_0, each vertex's influences cleaned
/// for glTF.
fn skin_attributes(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    scene: &ExportScene,
    layout: &Layout,
    attributes: &mut Attributes,
) -> Result<()> {
    let joints = scene.joints;
    let vertex_count = layout.geometry.positions.len();
    let narrow = joints.len() < 256;
    let cleaned: std::result::Result<Vec<_>, String> = layout
        .weights
        .par_iter()
        .map(|raw| clean_influences(raw, joints.len()))
        .collect();
    let Ok(cleaned) = cleaned else {
        // Named by the first bad vertex, whichever the threads met first.
        let bad = layout.weights.iter().enumerate().find_map(|(v, raw)| {
            clean_influences(raw, joints.len())
                .err()
                .map(|msg| (v, msg))
        });
        let (v, msg) = bad.unwrap_or((0, "unknown".into()));
        return Err(Error::Internal(format!(
            "skin weights of vertex {v}: {msg}"
        )));
    };
    let view = bin.view_with(Some(Target::ArrayBuffer), |data| {
        if narrow {
            push_each(data, &cleaned, |(ids, _)| ids.map(|id| id as u8));
        } else {
            push_each(data, &cleaned, |(ids, _)| {
                let mut b = [0u8; 8];
                for (chunk, id) in b.chunks_exact_mut(2).zip(ids) {
                    chunk.copy_from_slice(&id.to_le_bytes());
                }
                b
            });
        }
    });
    let component = if narrow {
        ComponentType::U8
    } else {
        ComponentType::U16
    };
    attributes.insert(
        Valid(json::mesh::Semantic::Joints(0)),
        root.push(accessor(view, vertex_count, component, Type::Vec4, None)),
    );
    let view = bin.view_with(Some(Target::ArrayBuffer), |data| {
        push_each(data, &cleaned, |(_, ws)| {
            let mut b = [0u8; 16];
            for (chunk, w) in b.chunks_exact_mut(4).zip(ws) {
                chunk.copy_from_slice(&w.to_le_bytes());
            }
            b
        });
    });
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
    Ok(())
}

/// Inverse bind matrices: the inverse of each joint's rest world matrix (rotation, then
/// translation to the head), built directly rather than by a general inversion.
fn inverse_bind_matrices(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    joints: &[ExportJoint],
    rotations: &[Quat],
) -> json::Index<json::Accessor> {
    let ibm_bytes = joints
        .iter()
        .zip(rotations)
        .flat_map(|(joint, &rot)| {
            let inv = rot.inverse();
            Mat4::from_rotation_translation(inv, -(inv * joint.head)).to_cols_array()
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    let view = bin.view(ibm_bytes, None);
    root.push(accessor(
        view,
        joints.len(),
        ComponentType::F32,
        Type::Mat4,
        None,
    ))
}

/// COLOR_0 (linear RGBA floats) and TEXCOORD_0, when the scan has them.
fn look_attributes(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    layout: &Layout,
    attributes: &mut Attributes,
) {
    let n = layout.geometry.positions.len();
    if let Some(colors) = &layout.colors {
        let bytes = colors
            .iter()
            .flatten()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let view = bin.view(bytes, Some(Target::ArrayBuffer));
        attributes.insert(
            Valid(json::mesh::Semantic::Colors(0)),
            root.push(accessor(view, n, ComponentType::F32, Type::Vec4, None)),
        );
    }
    if let Some(uvs) = &layout.uvs {
        let bytes = uvs.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        let view = bin.view(bytes, Some(Target::ArrayBuffer));
        attributes.insert(
            Valid(json::mesh::Semantic::TexCoords(0)),
            root.push(accessor(view, n, ComponentType::F32, Type::Vec2, None)),
        );
    }
}

/// The one mesh: a triangle or point primitive per material (the skin material when the
/// scan has none), all sharing the vertex attributes.
fn mesh_primitive(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    scene: &ExportScene,
    layout: &Layout,
    attributes: Attributes,
    indices: Vec<Option<json::Index<json::Accessor>>>,
) -> json::Index<json::Mesh> {
    let mode = if scene.geometry.is_mesh() {
        json::mesh::Mode::Triangles
    } else {
        json::mesh::Mode::Points
    };
    let materials = scene
        .appearance
        .map(|a| a.materials.as_slice())
        .unwrap_or_default();
    let mut primitives = Vec::with_capacity(layout.groups.len());
    for ((m, _), indices) in layout.groups.iter().zip(indices) {
        let material = match m.and_then(|m| materials.get(m)) {
            Some(m) => look::material(root, bin, m, layout.uvs.is_some()),
            None => skin_material(root, layout.colors.is_some()),
        };
        primitives.push(json::mesh::Primitive {
            attributes: attributes.clone(),
            extensions: None,
            extras: None,
            indices,
            material: Some(material),
            mode: Valid(mode),
            targets: None,
        });
    }
    root.push(json::Mesh {
        extensions: None,
        extras: look::mesh_extras(layout),
        name: Some(scene.mesh_name.clone()),
        primitives,
        weights: None,
    })
}

/// The default material: skin-coloured, or white under vertex colours (glTF multiplies
/// the factor with COLOR_0).
fn skin_material(root: &mut json::Root, vertex_colours: bool) -> json::Index<json::Material> {
    let (name, colour) = if vertex_colours {
        ("vertex_colour", [1.0; 4])
    } else {
        ("skin", SKIN_COLOUR)
    };
    root.push(json::Material {
        name: Some(name.to_string()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(colour),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.8),
            ..Default::default()
        },
        ..Default::default()
    })
}

/// Node 0 is the rig root, 1..=n the joints in input order.
pub(super) fn node_of_joint(i: usize) -> json::Index<json::Node> {
    json::Index::new(i as u32 + 1)
}

/// The node hierarchy: the rig root, the joints (rest pose relative to the parent), then
/// the end nodes of the leaves. The skinned mesh node comes after them.
fn joint_nodes(root: &mut json::Root, scene: &ExportScene, rotations: &[Quat]) {
    let joints = scene.joints;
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
}

/// The scene's extras as raw JSON (none for `null`).
fn scene_extras(scene: &ExportScene) -> Result<json::extras::Extras> {
    if scene.extras.is_null() {
        return Ok(None);
    }
    let text = serde_json::to_string(&scene.extras)
        .map_err(|e| Error::Internal(format!("cannot encode the scene extras: {e}")))?;
    let raw = json::extras::RawValue::from_string(text)
        .map_err(|e| Error::Internal(format!("cannot encode the scene extras: {e}")))?;
    Ok(Some(raw))
}

/// The buffer and its views into the document, then the glb container around the JSON and
/// the binary chunk.
fn finish(root: json::Root, bin: BinBuilder) -> Result<Glb> {
    finish_as(root, bin, serde_json::to_vec)
}

/// [`finish`] with the JSON chunk written by `encode` (a VRM adds its root extension).
pub(super) fn finish_as(
    mut root: json::Root,
    bin: BinBuilder,
    encode: impl FnOnce(&json::Root) -> serde_json::Result<Vec<u8>>,
) -> Result<Glb> {
    let (data, views) = bin.finish();
    root.buffer_views = views;
    root.push(json::Buffer {
        byte_length: USize64::from(data.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    let head = glb_head(&root, data.len(), encode)?;
    Ok(Glb { head, bin: data })
}

/// The glb container around a finished document and its (padded) binary chunk.
pub(super) fn finish_parts(root: &json::Root, data: &[u8]) -> Result<Vec<u8>> {
    let mut out = glb_head(root, data.len(), serde_json::to_vec)?;
    out.extend_from_slice(data);
    Ok(out)
}

/// Everything of the glb before the binary chunk's data (`bin_len` bytes, padded).
fn glb_head(
    root: &json::Root,
    bin_len: usize,
    encode: impl FnOnce(&json::Root) -> serde_json::Result<Vec<u8>>,
) -> Result<Vec<u8>> {
    let mut text =
        encode(root).map_err(|e| Error::Internal(format!("cannot encode the glTF JSON: {e}")))?;
    pad_to_4(&mut text, b' ');
    let total = 12 + 8 + text.len() + 8 + bin_len;
    let too_big = || Error::Internal(format!("the glb would be {total} bytes, over 4 GiB"));
    let total32 = u32::try_from(total).map_err(|_| too_big())?;
    let text32 = u32::try_from(text.len()).map_err(|_| too_big())?;
    let bin32 = u32::try_from(bin_len).map_err(|_| too_big())?;
    let mut out = Vec::with_capacity(total - bin_len);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&text32.to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(&bin32.to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    Ok(out)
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
    // At most four distinct joints: merged in a fixed array, no allocation per vertex.
    let mut merged = [(0u16, 0.0f32); 4];
    let mut len = 0;
    for &(joint, w) in raw {
        if !(w.is_finite() && w > 0.0) {
            continue;
        }
        if usize::from(joint) >= joint_count {
            return Err(format!(
                "joint {joint} does not exist ({joint_count} joints)"
            ));
        }
        match merged[..len].iter_mut().find(|(j, _)| *j == joint) {
            Some(slot) => slot.1 += w,
            None => {
                merged[len] = (joint, w);
                len += 1;
            }
        }
    }
    let merged = &mut merged[..len];
    // Scale by the largest weight first so that huge inputs cannot overflow the sum.
    let largest = merged.iter().map(|&(_, w)| w).fold(0.0f32, f32::max);
    let mut ids = [0u16; 4];
    let mut ws = [0f32; 4];
    if !(largest.is_finite() && largest > 0.0) {
        ws[0] = 1.0;
        return Ok((ids, ws));
    }
    for slot in merged.iter_mut() {
        slot.1 /= largest;
    }
    let sum: f32 = merged.iter().map(|&(_, w)| w).sum();
    for slot in merged.iter_mut() {
        slot.1 /= sum;
    }
    // Largest first (ties by joint): an insertion sort, at most four entries.
    let before = |a: &(u16, f32), b: &(u16, f32)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)).is_lt();
    for k in 1..merged.len() {
        let mut i = k;
        while i > 0 && before(&merged[i], &merged[i - 1]) {
            merged.swap(i, i - 1);
            i -= 1;
        }
    }
    // Zeros (underflow) sort last; they are dropped.
    for (k, &(j, w)) in merged.iter().filter(|&&(_, w)| w > 0.0).enumerate() {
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

pub(super) fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

pub(super) fn vec3_bytes(v: &[Vec3]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * 12);
    push_vec3(&mut out, v);
    out
}

/// Appends the vectors as little-endian f32 triples.
fn push_vec3(out: &mut Vec<u8>, v: &[Vec3]) {
    push_each(out, v, |p| {
        let mut b = [0u8; 12];
        for (chunk, x) in b.chunks_exact_mut(4).zip(p.to_array()) {
            chunk.copy_from_slice(&x.to_le_bytes());
        }
        b
    });
}

/// Appends `bytes(item)` for every item, the items converted in parallel.
fn push_each<T: Sync, const N: usize>(
    out: &mut Vec<u8>,
    items: &[T],
    bytes: impl Fn(&T) -> [u8; N] + Sync,
) {
    let start = out.len();
    out.resize(start + items.len() * N, 0);
    out[start..]
        .par_chunks_mut(N * 4096)
        .zip(items.par_chunks(4096))
        .for_each(|(dst, src)| {
            for (d, item) in dst.chunks_exact_mut(N).zip(src) {
                d.copy_from_slice(&bytes(item));
            }
        });
}

/// A JSON number holding exactly the f32 value (so min/max match the stored data bit for bit).
pub(super) fn number(x: f32) -> serde_json::Value {
    serde_json::Number::from_f64(f64::from(x))
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

pub(super) fn accessor(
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
pub(super) struct BinBuilder {
    data: Vec<u8>,
    views: Vec<json::buffer::View>,
}

impl BinBuilder {
    /// A builder that appends after an existing binary chunk and its views.
    pub(super) fn continuing(data: Vec<u8>, views: Vec<json::buffer::View>) -> Self {
        BinBuilder { data, views }
    }

    pub(super) fn view(
        &mut self,
        bytes: Vec<u8>,
        target: Option<Target>,
    ) -> json::Index<json::buffer::View> {
        self.view_with(target, |data| data.extend_from_slice(&bytes))
    }

    /// A view of what `fill` appends to the data (written in place, not copied in).
    pub(super) fn view_with(
        &mut self,
        target: Option<Target>,
        fill: impl FnOnce(&mut Vec<u8>),
    ) -> json::Index<json::buffer::View> {
        pad_to_4(&mut self.data, 0);
        let offset = self.data.len();
        fill(&mut self.data);
        self.views.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(self.data.len() - offset),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        });
        json::Index::new(self.views.len() as u32 - 1)
    }

    /// Room for `bytes` more, so that big attributes do not grow the data step by step.
    pub(super) fn reserve(&mut self, bytes: usize) {
        self.data.reserve(bytes);
    }

    /// The padded data and its views.
    pub(super) fn finish(mut self) -> (Vec<u8>, Vec<json::buffer::View>) {
        pad_to_4(&mut self.data, 0);
        (self.data, self.views)
    }
}

#[cfg(test)]
mod tests {
    use super::super::verify::{chain, cylinder, scene, scratch_dir, skin_weights, stick_human};
    use super::super::write_glb;
    use super::*;
    use std::fs;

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
