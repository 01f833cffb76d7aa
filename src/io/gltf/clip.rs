//! A glTF rig's own animation as a motion clip: the skin's joints at rest (their world
//! placement from the node hierarchy) and one animation's rotation channels (and the root
//! joint's translation), sampled evenly in time.

use std::borrow::Cow;
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use gltf::accessor::Dimensions;
use gltf::animation::{Interpolation, Property};

use super::{component, layout, open, Res};
use crate::motion::{Clip, ClipJoint, Pose};

/// The densest channel's rate, kept within these frames per second.
const MIN_FPS: f32 = 1.0;
const MAX_FPS: f32 = 120.0;

/// One channel's keys: times and values (quaternions as xyzw, translations in xyz).
struct Track {
    times: Vec<f32>,
    values: Vec<[f32; 4]>,
    step: bool,
    /// CUBICSPLINE keys hold (in-tangent, value, out-tangent): the value is the middle.
    cubic: bool,
}

impl Track {
    fn value(&self, k: usize) -> [f32; 4] {
        let i = if self.cubic { 3 * k + 1 } else { k };
        self.values.get(i).copied().unwrap_or([0.0, 0.0, 0.0, 1.0])
    }

    /// The keys around `t` and how far between them.
    fn at(&self, t: f32) -> (usize, usize, f32) {
        let n = self.times.len();
        let after = self.times.partition_point(|&x| x <= t);
        if after == 0 {
            return (0, 0, 0.0);
        }
        if after >= n {
            return (n - 1, n - 1, 0.0);
        }
        let (a, b) = (self.times[after - 1], self.times[after]);
        let f = if self.step || b <= a {
            0.0
        } else {
            (t - a) / (b - a)
        };
        (after - 1, after, f)
    }

    fn rotation(&self, t: f32) -> Quat {
        let (i, j, f) = self.at(t);
        let q = |k: usize| Quat::from_array(self.value(k)).normalize();
        q(i).slerp(q(j), f).normalize()
    }

    fn translation(&self, t: f32) -> Vec3 {
        let (i, j, f) = self.at(t);
        let v = |k: usize| {
            let [x, y, z, _] = self.value(k);
            Vec3::new(x, y, z)
        };
        v(i).lerp(v(j), f)
    }
}

/// Reads animation `wanted` (by name; the first when `None`) of a glTF file's skinned rig.
pub fn parse_clip(
    bytes: &[u8],
    dir: Option<&Path>,
    wanted: Option<&str>,
    name: String,
) -> Res<Clip> {
    let (doc, buffers) = open(bytes, dir)?;
    let skin = doc
        .skins()
        .next()
        .ok_or("it has no skin: a clip is read from a skinned rig's animation")?;
    let names: Vec<String> = doc
        .animations()
        .map(|a| a.name().unwrap_or("").to_string())
        .collect();
    let anim = match wanted {
        None => doc.animations().next(),
        Some(w) => doc.animations().find(|a| a.name() == Some(w)),
    }
    .ok_or_else(|| match (wanted, names.is_empty()) {
        (_, true) => "it has no animation".to_string(),
        (Some(w), false) => format!(
            "it has no animation '{w}'; its animations: {}",
            names.join(", ")
        ),
        (None, false) => "it has no animation".to_string(),
    })?;

    let n = doc.nodes().len();
    let mut parent = vec![None; n];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let local: Vec<Mat4> = doc
        .nodes()
        .map(|nd| Mat4::from_cols_array_2d(&nd.transform().matrix()))
        .collect();
    let world = |i: usize| {
        let mut m = local[i];
        let (mut k, mut guard) = (i, 0);
        while let (Some(p), true) = (parent[k], guard <= n) {
            m = local[p] * m;
            k = p;
            guard += 1;
        }
        m
    };
    let depth = |i: usize| {
        let (mut d, mut k) = (0, i);
        while let (Some(p), true) = (parent[k], d <= n) {
            d += 1;
            k = p;
        }
        d
    };
    let mut nodes: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    nodes.sort_by_key(|&i| (depth(i), i));
    nodes.dedup();
    let tracks = read_tracks(&anim, &buffers)?;
    // The rest is the bind pose (the inverse of each joint's inverse bind matrix), which is
    // the pose the rig was built in (a T-pose or an A-pose); the nodes' own transforms may
    // hold any pose an exporter left them in.
    // Skinning maps a vertex by inverse(mesh node) · joint · inverse bind: at bind time
    // the joint's world transform is the mesh node's times the inverse bind matrix's inverse.
    let mesh_world = doc
        .nodes()
        .find(|nd| nd.skin().is_some_and(|sk| sk.index() == skin.index()))
        .map(|nd| world(nd.index()))
        .unwrap_or(Mat4::IDENTITY);
    let bind: Vec<(usize, Mat4)> = bind_pose(&skin, &buffers)?
        .into_iter()
        .map(|(nd, m)| (nd, mesh_world * m))
        .collect();
    let bind_of = |nd: usize| {
        bind.iter()
            .find(|(n, _)| *n == nd)
            .map(|&(_, m)| m)
            .unwrap_or_else(|| world(nd))
    };
    let rig = RestRig::new(&nodes, &parent, &bind_of);
    let roots = rig.parent.iter().filter(|p| p.is_none()).count();
    if roots != 1 {
        return Err(format!(
            "its skin's joints form {roots} trees; a clip's skeleton is one tree"
        ));
    }
    let (joints, ends) = rig.clip_joints(&doc);
    let frames = sample(&rig, &tracks, &parent, &bind_of, joints.len(), &ends)?;
    let frame_time = frames.1;
    Ok(Clip {
        name,
        joints,
        frame_time,
        frames: frames.0,
    })
}

/// Each skin joint's world transform at bind time, from its inverse bind matrix.
fn bind_pose(skin: &gltf::Skin, buffers: &[Cow<[u8]>]) -> Res<Vec<(usize, Mat4)>> {
    let Some(acc) = skin.inverse_bind_matrices() else {
        return Ok(Vec::new());
    };
    if acc.dimensions() != Dimensions::Mat4 {
        return Err("the skin's inverse bind matrices are not MAT4".into());
    }
    let l = layout(&acc, buffers, "inverse bind matrices")?;
    let mut out = Vec::new();
    for (i, joint) in skin.joints().enumerate().take(l.count) {
        let e = l.element(i);
        let cols: Vec<f32> = (0..16)
            .map(|k| component(acc.data_type(), e, k, false))
            .collect();
        let m = Mat4::from_cols_slice(&cols);
        if m.determinant().abs() > 1e-12 && cols.iter().all(|x| x.is_finite()) {
            out.push((joint.index(), m.inverse()));
        }
    }
    Ok(out)
}

/// Rotation and translation tracks by node.
type Tracks = Vec<(usize, Property, Track)>;

fn read_tracks(anim: &gltf::Animation, buffers: &[Cow<[u8]>]) -> Res<Tracks> {
    let mut out = Vec::new();
    for ch in anim.channels() {
        let property = ch.target().property();
        if !matches!(property, Property::Rotation | Property::Translation) {
            continue;
        }
        let sampler = ch.sampler();
        let what = format!("animation channel {}", ch.index());
        let input = sampler.input();
        let l = layout(&input, buffers, &what)?;
        let times: Vec<f32> = (0..l.count)
            .map(|i| component(input.data_type(), l.element(i), 0, input.normalized()))
            .collect();
        let output = sampler.output();
        let width = match output.dimensions() {
            Dimensions::Vec4 => 4,
            Dimensions::Vec3 => 3,
            _ => return Err(format!("{what}: output is neither VEC3 nor VEC4")),
        };
        let lo = layout(&output, buffers, &what)?;
        let values: Vec<[f32; 4]> = (0..lo.count)
            .map(|i| {
                let e = lo.element(i);
                let mut v = [0.0, 0.0, 0.0, 1.0];
                for (k, slot) in v.iter_mut().enumerate().take(width) {
                    *slot = component(output.data_type(), e, k, output.normalized());
                }
                v
            })
            .collect();
        if times.is_empty()
            || times
                .iter()
                .chain(values.iter().flatten())
                .any(|x| !x.is_finite())
        {
            return Err(format!(
                "{what}: no keys, or keys that are not finite numbers"
            ));
        }
        let track = Track {
            times,
            values,
            step: sampler.interpolation() == Interpolation::Step,
            cubic: sampler.interpolation() == Interpolation::CubicSpline,
        };
        out.push((ch.target().node().index(), property, track));
    }
    if out.is_empty() {
        return Err("its animation moves no joint (no rotation or translation channels)".into());
    }
    Ok(out)
}

/// The skin's joints at rest, parents first.
struct RestRig {
    nodes: Vec<usize>,
    /// Index (into `nodes`) of each joint's parent joint.
    parent: Vec<Option<usize>>,
    rot: Vec<Quat>,
    pos: Vec<Vec3>,
}

impl RestRig {
    fn new(nodes: &[usize], node_parent: &[Option<usize>], world: &dyn Fn(usize) -> Mat4) -> Self {
        let parent = nodes
            .iter()
            .map(|&nd| {
                let mut up = node_parent[nd];
                let mut guard = 0;
                while let Some(p) = up {
                    if let Some(k) = nodes.iter().position(|&x| x == p) {
                        return Some(k);
                    }
                    up = node_parent[p];
                    guard += 1;
                    if guard > node_parent.len() {
                        break;
                    }
                }
                None
            })
            .collect();
        let (rot, pos) = nodes
            .iter()
            .map(|&nd| {
                let (_, r, t) = world(nd).to_scale_rotation_translation();
                (r.normalize(), t)
            })
            .unzip();
        RestRig {
            nodes: nodes.to_vec(),
            parent,
            rot,
            pos,
        }
    }

    /// The clip's joints (the skin's, then an end beyond each leaf, half its bone on) and
    /// for each end the joint it ends.
    fn clip_joints(&self, doc: &gltf::Document) -> (Vec<ClipJoint>, Vec<usize>) {
        let names: Vec<String> = doc
            .nodes()
            .map(|nd| {
                nd.name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("node{}", nd.index()))
            })
            .collect();
        let mut joints: Vec<ClipJoint> = (0..self.nodes.len())
            .map(|i| {
                let (offset, rest) = match self.parent[i] {
                    Some(p) => (
                        self.rot[p].inverse() * (self.pos[i] - self.pos[p]),
                        (self.rot[p].inverse() * self.rot[i]).normalize(),
                    ),
                    None => (self.pos[i], self.rot[i]),
                };
                ClipJoint {
                    name: names[self.nodes[i]].clone(),
                    parent: self.parent[i],
                    offset,
                    rest,
                }
            })
            .collect();
        let mut ends = Vec::new();
        for i in 0..self.nodes.len() {
            if self.parent.contains(&Some(i)) {
                continue;
            }
            let Some(p) = self.parent[i] else { continue };
            let along = 0.5 * (self.pos[i] - self.pos[p]);
            joints.push(ClipJoint {
                name: format!("{}_end", joints[i].name),
                parent: Some(i),
                offset: self.rot[i].inverse() * along,
                rest: Quat::IDENTITY,
            });
            ends.push(i);
        }
        (joints, ends)
    }
}

/// The frames, evenly spaced at the densest channel's rate, and the frame time.
fn sample(
    rig: &RestRig,
    tracks: &Tracks,
    node_parent: &[Option<usize>],
    world: &dyn Fn(usize) -> Mat4,
    count: usize,
    ends: &[usize],
) -> Res<(Vec<Pose>, f32)> {
    let end = tracks
        .iter()
        .filter_map(|(_, _, t)| t.times.last().copied())
        .fold(0.0f32, f32::max);
    // The clip's time starts at 0 (before its first key each channel holds that key), as
    // players count it.
    let start = tracks
        .iter()
        .filter_map(|(_, _, t)| t.times.first().copied())
        .fold(0.0f32, f32::min);
    let fps = tracks
        .iter()
        .filter(|(_, _, t)| t.times.len() > 1)
        .map(|(_, _, t)| {
            (t.times.len() - 1) as f32 / (t.times[t.times.len() - 1] - t.times[0]).max(1e-6)
        })
        .fold(MIN_FPS, f32::max)
        .min(MAX_FPS);
    let frames = ((end - start) * fps).round() as usize + 1;
    // A joint's animated local rotation is relative to its parent node; between the parent
    // joint and that node the rest pose holds.
    let bridge: Vec<Quat> = (0..rig.nodes.len())
        .map(|i| {
            let up = node_parent[rig.nodes[i]]
                .map(world)
                .unwrap_or(Mat4::IDENTITY);
            let (_, up_rot, _) = up.to_scale_rotation_translation();
            let joint_rot = rig.parent[i].map(|p| rig.rot[p]).unwrap_or(Quat::IDENTITY);
            (joint_rot.inverse() * up_rot).normalize()
        })
        .collect();
    let root_parent = rig
        .nodes
        .first()
        .and_then(|&nd| node_parent[nd])
        .map(world)
        .unwrap_or(Mat4::IDENTITY);
    let track_of = |i: usize, prop: Property| {
        tracks
            .iter()
            .find(|(nd, p, _)| *nd == rig.nodes[i] && *p == prop)
            .map(|(_, _, t)| t)
    };
    let mut poses = Vec::with_capacity(frames);
    for f in 0..frames {
        let t = start + f as f32 / fps;
        let mut local = Vec::with_capacity(count);
        for (i, b) in bridge.iter().enumerate() {
            local.push(match track_of(i, Property::Rotation) {
                Some(track) => (*b * track.rotation(t)).normalize(),
                None => match rig.parent[i] {
                    Some(p) => (rig.rot[p].inverse() * rig.rot[i]).normalize(),
                    None => rig.rot[i],
                },
            });
        }
        local.extend(ends.iter().map(|_| Quat::IDENTITY));
        let root = match track_of(0, Property::Translation) {
            Some(track) => root_parent.transform_point3(track.translation(t)),
            None => rig.pos.first().copied().unwrap_or(Vec3::ZERO),
        };
        poses.push(Pose { root, local });
    }
    Ok((poses, 1.0 / fps))
}
