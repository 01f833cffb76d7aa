//! A retargeted [`Animation`] as a glTF animation: one time accessor shared by every
//! channel, a rotation channel per bone node, a translation channel on the hips node, all
//! linearly interpolated (glTF slerps rotations).

use glam::Quat;
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::animation::{Interpolation, Property};
use json::validation::Checked::Valid;

use super::gltf::{accessor, number, vec3_bytes, BinBuilder};
use crate::motion::Animation;

/// Adds `anim` to the document: `nodes[i]` is the node of the animation's bone `i`, and
/// `nodes[hips]` gets the translation channel.
pub(super) fn add_animation(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    anim: &Animation,
    nodes: &[json::Index<json::Node>],
    hips: usize,
) {
    let times: Vec<u8> = anim.times.iter().flat_map(|t| t.to_le_bytes()).collect();
    let view = bin.view(times, None);
    let mut input = accessor(
        view,
        anim.times.len(),
        ComponentType::F32,
        Type::Scalar,
        None,
    );
    let (first, last) = (
        anim.times.first().copied().unwrap_or(0.0),
        anim.times.last().copied().unwrap_or(0.0),
    );
    input.min = Some(serde_json::Value::Array(vec![number(first)]));
    input.max = Some(serde_json::Value::Array(vec![number(last)]));
    let input = root.push(input);

    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut channel = |root: &mut json::Root,
                       bin: &mut BinBuilder,
                       bytes: Vec<u8>,
                       kind: Type,
                       node: json::Index<json::Node>,
                       path: Property| {
        let view = bin.view(bytes, None);
        let output = root.push(accessor(
            view,
            anim.times.len(),
            ComponentType::F32,
            kind,
            None,
        ));
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: None,
            input,
            interpolation: Valid(Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32 - 1),
            target: json::animation::Target {
                extensions: None,
                extras: None,
                node,
                path: Valid(path),
            },
            extensions: None,
            extras: None,
        });
    };
    for (track, &node) in anim.rotations.iter().zip(nodes) {
        channel(
            root,
            bin,
            quat_bytes(track),
            Type::Vec4,
            node,
            Property::Rotation,
        );
    }
    if let Some(&node) = nodes.get(hips) {
        let bytes = vec3_bytes(&anim.hips_translation);
        channel(root, bin, bytes, Type::Vec3, node, Property::Translation);
    }
    root.push(json::Animation {
        extensions: None,
        extras: None,
        channels,
        name: Some(anim.name.clone()),
        samplers,
    });
}

fn quat_bytes(q: &[Quat]) -> Vec<u8> {
    q.iter()
        .flat_map(|q| q.to_array())
        .flat_map(f32::to_le_bytes)
        .collect()
}
