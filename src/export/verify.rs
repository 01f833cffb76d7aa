//! Test support: small scenes to export (joint chains, a stick human, a cylinder, awkward
//! skin weights) and the read-back of a glb with the `gltf` crate, checked against the scene
//! it came from, one named check per part of the file.

use std::collections::HashMap;
use std::fs;
use std::path::PathBuf;

use glam::{Mat4, Quat, Vec3};

use super::gltf::bounds;
use super::{ExportJoint, ExportScene};
use crate::geometry::Geometry;

pub(super) fn joint(
    name: &str,
    parent: Option<usize>,
    head: [f32; 3],
    tail: [f32; 3],
) -> ExportJoint {
    ExportJoint {
        name: name.to_string(),
        parent,
        head: Vec3::from(head),
        tail: Vec3::from(tail),
        roll_hint: Vec3::Z,
    }
}

/// Three joints along a bent line; the last bone runs along +Z, parallel to its roll hint.
pub(super) fn chain() -> Vec<ExportJoint> {
    vec![
        joint("hips", None, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        joint("spine", Some(0), [0.0, 1.0, 0.0], [0.5, 1.8, 0.1]),
        joint("head", Some(1), [0.5, 1.8, 0.1], [0.5, 1.8, 1.0]),
    ]
}

pub(super) fn stick_human() -> Vec<ExportJoint> {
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
pub(super) fn cylinder(bottom: f32, top: f32, radius: f32, rings: u32, segments: u32) -> Geometry {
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
pub(super) fn skin_weights(points: &[Vec3], joints: &[ExportJoint]) -> Vec<[(u16, f32); 4]> {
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

pub(super) fn scene<'a>(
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
        appearance: None,
        animation: None,
    }
}

pub(super) fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slicerig-export-{}-{tag}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("create a temporary folder");
    dir
}

/// With SLICERIG_EXPORT_KEEP set to a folder, keep a copy of a test's glb there (to run the
/// Khronos validator on it).
pub(super) fn keep(name: &str, bytes: &[u8]) {
    if let Some(dir) = std::env::var_os("SLICERIG_EXPORT_KEEP") {
        let dir = PathBuf::from(dir);
        fs::create_dir_all(&dir).expect("create the keep folder");
        fs::write(dir.join(name), bytes).expect("keep a glb");
    }
}

pub(super) fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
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
pub(super) fn check_export(bytes: &[u8], scene: &ExportScene) {
    let gltf = gltf::Gltf::from_slice(bytes).expect("the gltf crate reads the glb");
    let doc = &gltf.document;
    let blob = gltf.blob.as_deref().expect("a BIN chunk");
    assert_eq!(
        doc.as_json().asset.generator.as_deref(),
        Some(scene.generator.as_str())
    );
    let (rig, mesh_node) = check_hierarchy(doc, scene);
    let skin = mesh_node.skin().expect("the mesh node is skinned");
    check_joints(doc, blob, scene, &rig, &skin);
    check_views(doc, &skin);
    let mesh = mesh_node.mesh().expect("a mesh");
    let prims: Vec<_> = mesh.primitives().collect();
    assert_eq!(prims.len(), 1);
    check_vertices(&prims[0], blob, scene.geometry);
    check_weights(&prims[0], blob, scene);
}

/// Hierarchy: [rig root, skinned mesh node] at the scene root, neither transformed; the rig
/// root's one child is the skin's first joint, which is also its skeleton. The scene's
/// extras are the input's. Returns the rig root and the mesh node.
fn check_hierarchy<'a>(
    doc: &'a gltf::Document,
    scene: &ExportScene,
) -> (gltf::Node<'a>, gltf::Node<'a>) {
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
    assert_eq!(joint_nodes.len(), scene.joints.len());
    let rig_children: Vec<_> = rig.children().map(|c| c.index()).collect();
    assert_eq!(rig_children, vec![joint_nodes[0].index()]);
    assert_eq!(
        skin.skeleton().map(|s| s.index()),
        Some(joint_nodes[0].index())
    );
    (rig.clone(), mesh_node.clone())
}

/// Joints: names, parents, world rest pose, inverse bind matrices, end nodes.
fn check_joints(
    doc: &gltf::Document,
    blob: &[u8],
    scene: &ExportScene,
    rig: &gltf::Node,
    skin: &gltf::Skin,
) {
    let data = |b: gltf::Buffer| (b.index() == 0).then_some(blob);
    let joints = scene.joints;
    let n = joints.len();
    let joint_nodes: Vec<_> = skin.joints().collect();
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
}

/// Buffer views: 4-byte aligned, targets only on vertex and index data.
fn check_views(doc: &gltf::Document, skin: &gltf::Skin) {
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
}

/// The mesh primitive: double-sided material, the input's positions with exact bounds,
/// and unit normals and the input's triangles (16-bit indices when they fit) for a mesh,
/// points without either for a cloud.
fn check_vertices(prim: &gltf::Primitive, blob: &[u8], geometry: &Geometry) {
    let data = |b: gltf::Buffer| (b.index() == 0).then_some(blob);
    assert!(prim.material().double_sided());
    let reader = prim.reader(data);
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
}

/// Skin weights: 8-bit joint indices when they fit; per vertex, weights summing to 1, unused
/// slots (0, 0), no joint twice, and the same influences as the input, normalised.
fn check_weights(prim: &gltf::Primitive, blob: &[u8], scene: &ExportScene) {
    let data = |b: gltf::Buffer| (b.index() == 0).then_some(blob);
    let reader = prim.reader(data);
    let n = scene.joints.len();
    let vertices = scene.geometry.positions.len();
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
        let (expected, total) = expected_influences(&scene.weights[v]);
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

/// The input's influences with repeated joints merged (or the root alone for none), and
/// their total before normalising.
fn expected_influences(raw: &[(u16, f32); 4]) -> (Vec<(u16, f32)>, f32) {
    let mut expected: Vec<(u16, f32)> = Vec::new();
    for &(j, x) in raw {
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
    (expected, total)
}

#[cfg(test)]
mod tests {
    use super::super::{to_glb, write_glb};
    use super::*;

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
}
