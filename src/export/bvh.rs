//! A BVH rest skeleton (hierarchy and one frame at rest), for tools that read motion
//! capture skeletons — Blender's BVH importer among them.

use glam::Vec3;
use std::fmt::Write;

/// One joint: name, parent (earlier in the list), head and tail in the output frame.
pub struct BvhJoint {
    pub name: String,
    pub parent: Option<usize>,
    pub head: Vec3,
    pub tail: Vec3,
}

/// BVH names may not hold spaces or colons (the Mixamo prefix): they become `_`.
fn bvh_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_whitespace() || c == ':' {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// The BVH text: ROOT at the first joint with six channels, every other joint with
/// three rotation channels, an End Site at the tail of each leaf; one motion frame of
/// zeros (the rest pose).
pub fn to_bvh(joints: &[BvhJoint]) -> String {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            if p < joints.len() && p != i {
                children[p].push(i);
            }
        }
    }
    let mut out = String::from("HIERARCHY\n");
    let mut channels = 0usize;
    fn emit(
        out: &mut String,
        joints: &[BvhJoint],
        children: &[Vec<usize>],
        i: usize,
        depth: usize,
        channels: &mut usize,
    ) {
        let pad = "  ".repeat(depth);
        let j = &joints[i];
        let offset = match j.parent {
            Some(p) => j.head - joints[p].head,
            None => j.head,
        };
        let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(out, "{pad}{kind} {}", bvh_name(&j.name));
        let _ = writeln!(out, "{pad}{{");
        let _ = writeln!(
            out,
            "{pad}  OFFSET {:.6} {:.6} {:.6}",
            offset.x, offset.y, offset.z
        );
        if j.parent.is_none() {
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
            *channels += 6;
        } else {
            let _ = writeln!(out, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
            *channels += 3;
        }
        if children[i].is_empty() {
            let end = j.tail - j.head;
            let _ = writeln!(out, "{pad}  End Site");
            let _ = writeln!(out, "{pad}  {{");
            let _ = writeln!(
                out,
                "{pad}    OFFSET {:.6} {:.6} {:.6}",
                end.x, end.y, end.z
            );
            let _ = writeln!(out, "{pad}  }}");
        }
        for &c in &children[i] {
            emit(out, joints, children, c, depth + 1, channels);
        }
        let _ = writeln!(out, "{pad}}}");
    }
    if let Some(root) = joints.iter().position(|j| j.parent.is_none()) {
        emit(&mut out, joints, &children, root, 0, &mut channels);
    }
    let mut frame = Vec::with_capacity(channels);
    if let Some(root) = joints.iter().find(|j| j.parent.is_none()) {
        frame.extend([root.head.x, root.head.y, root.head.z].map(|v| format!("{v:.6}")));
    }
    while frame.len() < channels {
        frame.push("0.000000".into());
    }
    let _ = writeln!(
        out,
        "MOTION\nFrames: 1\nFrame Time: 0.033333\n{}",
        frame.join(" ")
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hierarchy_offsets_and_one_frame() {
        let joints = vec![
            BvhJoint {
                name: "hips".into(),
                parent: None,
                head: Vec3::new(0.0, 1.0, 0.0),
                tail: Vec3::new(0.0, 1.2, 0.0),
            },
            BvhJoint {
                name: "spine".into(),
                parent: Some(0),
                head: Vec3::new(0.0, 1.2, 0.0),
                tail: Vec3::new(0.0, 1.5, 0.0),
            },
            BvhJoint {
                name: "mixamorig:LeftUpLeg".into(),
                parent: Some(0),
                head: Vec3::new(0.1, 0.95, 0.0),
                tail: Vec3::new(0.1, 0.5, 0.0),
            },
        ];
        let text = to_bvh(&joints);
        assert!(text.starts_with("HIERARCHY\nROOT hips\n{\n  OFFSET 0.000000 1.000000 0.000000"));
        assert!(text.contains("JOINT mixamorig_LeftUpLeg"));
        assert!(text.contains("OFFSET 0.100000 -0.050000 0.000000"));
        assert_eq!(text.matches("End Site").count(), 2);
        let frame = text.lines().last().unwrap_or_default();
        assert_eq!(frame.split_whitespace().count(), 6 + 3 + 3);
        assert_eq!(text.matches('{').count(), text.matches('}').count());
    }
}
