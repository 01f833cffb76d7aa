//! A clip added to a rig already written: the glb read back (its skin's joints named by one
//! of slicerig's presets, their rest pose from the node hierarchy), the clip retargeted onto
//! it, and the glb written again with the animation appended — the mesh, skin and look are
//! carried over byte for byte.

use glam::{Mat4, Quat, Vec3};
use gltf_json as json;
use json::validation::USize64;

use super::animation::add_animation;
use super::gltf::{finish_parts, BinBuilder};
use crate::motion::{retarget, Motion, Target, TargetBone};
use crate::rig::{Bone, Naming};

/// The presets a node name is looked up in.
const NAMINGS: [Naming; 4] = [
    Naming::Vrm,
    Naming::Mixamo { prefix: true },
    Naming::Mixamo { prefix: false },
    Naming::Blender,
];

/// The glb with `motion` retargeted onto its rig and added as an animation.
pub fn with_animation(glb: &[u8], motion: &Motion) -> Result<Vec<u8>, String> {
    let parts =
        gltf::binary::Glb::from_slice(glb).map_err(|e| format!("not a binary glTF: {e}"))?;
    let mut root: json::Root = serde_json::from_slice(&parts.json)
        .map_err(|e| format!("its glTF JSON does not parse: {e}"))?;
    let bin = parts.bin.map(|b| b.into_owned()).unwrap_or_default();
    if root.buffers.len() > 1 || root.buffers.first().is_some_and(|b| b.uri.is_some()) {
        return Err(
            "its data lies outside the glb (external buffers): write the rig as one .glb".into(),
        );
    }
    let (target, nodes) = target_of(&root)?;
    let anim = retarget(&motion.clip, &motion.map, &target)?;
    let hips = target
        .bones
        .iter()
        .position(|b| b.bone == Bone::Hips)
        .unwrap_or(0);
    let views = std::mem::take(&mut root.buffer_views);
    let mut builder = BinBuilder::continuing(bin, views);
    add_animation(&mut root, &mut builder, &anim, &nodes, hips);
    let (data, views) = builder.finish();
    root.buffer_views = views;
    match root.buffers.first_mut() {
        Some(buffer) => buffer.byte_length = USize64::from(data.len()),
        None => {
            root.buffers.push(json::Buffer {
                byte_length: USize64::from(data.len()),
                name: None,
                uri: None,
                extensions: None,
                extras: None,
            });
        }
    }
    finish_parts(&root, &data).map_err(|e| e.to_string())
}

fn bone_of(name: &str) -> Option<Bone> {
    Bone::ALL
        .iter()
        .copied()
        .find(|&b| NAMINGS.iter().any(|n| n.name(b) == name))
}

/// The skin's joints as a retargeting target, and the node of each target bone.
fn target_of(root: &json::Root) -> Result<(Target, Vec<json::Index<json::Node>>), String> {
    let skin = root
        .skins
        .first()
        .ok_or("it has no skin: rig the scan first (slicerig rig)")?;
    let n = root.nodes.len();
    let mut parent = vec![None; n];
    for (i, node) in root.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            if c.value() < n {
                parent[c.value()] = Some(i);
            }
        }
    }
    let world: Vec<Mat4> = (0..n).map(|i| world_of(root, &parent, i)).collect();
    let mut bones = Vec::new();
    let mut nodes = Vec::new();
    let mut unknown = Vec::new();
    for j in &skin.joints {
        let node = root
            .nodes
            .get(j.value())
            .ok_or("a skin joint points past the nodes")?;
        let name = node.name.clone().unwrap_or_default();
        match bone_of(&name) {
            Some(b) => {
                bones.push((b, j.value()));
                nodes.push(*j);
            }
            None => unknown.push(name),
        }
    }
    if !unknown.is_empty() && bones.len() < Bone::ALL.len() / 2 {
        return Err(format!(
            "its joints are not named by a slicerig preset (vrm, mixamo, blender): {}",
            unknown.join(", ")
        ));
    }
    let index_of_node = |node: usize| bones.iter().position(|&(_, nd)| nd == node);
    let target_bones = bones
        .iter()
        .map(|&(bone, node)| {
            let (_, rot, head) = world[node].to_scale_rotation_translation();
            let mut up = parent[node];
            while let Some(p) = up.filter(|&p| index_of_node(p).is_none()) {
                up = parent[p];
            }
            let kids: Vec<usize> = root.nodes[node]
                .children
                .iter()
                .flatten()
                .map(|c| c.value())
                .collect();
            let main = kids
                .iter()
                .copied()
                .find(|&c| {
                    root.nodes[c]
                        .name
                        .as_deref()
                        .and_then(bone_of)
                        .is_some_and(|cb| is_main_child(bone, cb))
                })
                .or(kids.first().copied());
            let tail = main
                .map(|c| world[c].w_axis.truncate())
                .unwrap_or(head + rot * Vec3::Y * 0.05);
            TargetBone {
                bone,
                parent: up.and_then(index_of_node),
                head,
                tail,
                rest: rot.normalize(),
            }
        })
        .collect::<Vec<_>>();
    let hips = bones
        .iter()
        .find(|(b, _)| *b == Bone::Hips)
        .ok_or("its skin has no hips joint")?;
    let root_parent = parent[hips.1].map(|p| world[p]).unwrap_or(Mat4::IDENTITY);
    // The retargeter needs parents before children, as slicerig writes them.
    if target_bones
        .iter()
        .enumerate()
        .any(|(i, b)| b.parent.is_some_and(|p| p >= i))
    {
        return Err("its skin lists a joint before its parent".into());
    }
    Ok((
        Target {
            bones: target_bones,
            root_parent,
            up: recorded_up(root),
        },
        nodes,
    ))
}

/// The body's up slicerig recorded in the scene's extras (`slicerig.up`), if any.
fn recorded_up(root: &json::Root) -> Option<Vec3> {
    let scene = root.scene.map(|s| s.value()).unwrap_or(0);
    let extras = root.scenes.get(scene)?.extras.as_ref()?;
    let value: serde_json::Value = serde_json::from_str(extras.get()).ok()?;
    let up = value.get("slicerig")?.get("up")?.as_array()?;
    let v: Vec<f32> = up
        .iter()
        .filter_map(|x| x.as_f64())
        .map(|x| x as f32)
        .collect();
    (v.len() == 3)
        .then(|| Vec3::new(v[0], v[1], v[2]))
        .and_then(Vec3::try_normalize)
}

/// The child that continues a bone's line: the spine up through the neck, each limb.
fn is_main_child(bone: Bone, child: Bone) -> bool {
    match bone {
        Bone::Hips => child == Bone::Spine,
        Bone::Chest => child == Bone::UpperChest || child == Bone::Neck,
        Bone::UpperChest => child == Bone::Neck,
        _ => child.parent() == Some(bone),
    }
}

fn local_of(node: &json::Node) -> Mat4 {
    if let Some(m) = node.matrix {
        return Mat4::from_cols_array(&m);
    }
    let t = node.translation.map(Vec3::from).unwrap_or(Vec3::ZERO);
    let r = node
        .rotation
        .map(|q| Quat::from_array(q.0))
        .unwrap_or(Quat::IDENTITY);
    let s = node.scale.map(Vec3::from).unwrap_or(Vec3::ONE);
    Mat4::from_scale_rotation_translation(s, r, t)
}

fn world_of(root: &json::Root, parent: &[Option<usize>], i: usize) -> Mat4 {
    let mut m = local_of(&root.nodes[i]);
    let mut k = i;
    let mut guard = 0;
    while let Some(p) = parent[k] {
        m = local_of(&root.nodes[p]) * m;
        k = p;
        guard += 1;
        if guard > parent.len() {
            break;
        }
    }
    m
}
