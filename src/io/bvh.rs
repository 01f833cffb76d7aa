//! BVH motion capture: the HIERARCHY (joints, offsets, channels, end sites) and the MOTION
//! frames, into a [`Clip`]. Rotations are Euler angles in degrees applied in the order the
//! channels list them; the rest pose is every channel at zero.

use std::path::Path;

use glam::{Quat, Vec3};

use crate::error::{Error, Result};
use crate::motion::{Clip, ClipJoint, Pose};

/// More joints than any motion capture skeleton has: a bound on malformed files.
const MAX_JOINTS: usize = 4096;

/// One channel of a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Channel {
    Position(usize),
    Rotation(Vec3),
}

/// Reads a BVH file into a clip named after the file.
pub fn read_bvh(path: &Path) -> Result<Clip> {
    let bytes = super::read_file(path)?;
    let text = String::from_utf8_lossy(&bytes);
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "clip".into());
    parse_bvh(&text, name)
        .map_err(|msg| Error::bad_input(path, format!("not a BVH file I can read: {msg}")))
}

/// Whitespace-separated words with their line numbers.
struct Words<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(n, l)| l.split_whitespace().map(move |w| (n + 1, w)))
            .collect();
        Words { words, at: 0 }
    }
    fn next(&mut self) -> std::result::Result<&'a str, String> {
        let w = self.words.get(self.at).map(|&(_, w)| w);
        self.at += 1;
        w.ok_or_else(|| "the file ends early".to_string())
    }
    fn line(&self) -> usize {
        self.words
            .get(self.at.saturating_sub(1))
            .map(|&(n, _)| n)
            .unwrap_or(0)
    }
    fn expect(&mut self, want: &str) -> std::result::Result<(), String> {
        let w = self.next()?;
        if w.eq_ignore_ascii_case(want) {
            Ok(())
        } else {
            Err(format!(
                "line {}: expected '{want}', found '{w}'",
                self.line()
            ))
        }
    }
    fn number(&mut self) -> std::result::Result<f32, String> {
        let w = self.next()?;
        match w.parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!(
                "line {}: '{w}' is not a finite number",
                self.line()
            )),
        }
    }
    fn count(&mut self) -> std::result::Result<usize, String> {
        let w = self.next()?;
        w.parse::<usize>()
            .map_err(|_| format!("line {}: '{w}' is not a count", self.line()))
    }
}

/// The hierarchy as read: joints (end sites included) and each joint's channels.
struct Hierarchy {
    joints: Vec<ClipJoint>,
    channels: Vec<Vec<Channel>>,
}

pub(crate) fn parse_bvh(text: &str, name: String) -> std::result::Result<Clip, String> {
    let mut w = Words::new(text);
    w.expect("HIERARCHY")?;
    w.expect("ROOT")?;
    let mut h = Hierarchy {
        joints: Vec::new(),
        channels: Vec::new(),
    };
    let root = w.next()?.to_string();
    joint_block(&mut w, &mut h, None, root)?;
    w.expect("MOTION")?;
    w.expect("Frames:")?;
    let frames = w.count()?;
    w.expect("Frame")?;
    w.expect("Time:")?;
    let frame_time = w.number()?;
    if frame_time <= 0.0 {
        return Err(format!(
            "line {}: the frame time must be positive",
            w.line()
        ));
    }
    if frames == 0 {
        return Err("the clip has no frames".into());
    }
    let per_frame: usize = h.channels.iter().map(Vec::len).sum();
    let available = w.words.len().saturating_sub(w.at);
    if available < frames.saturating_mul(per_frame) {
        return Err(format!(
            "{frames} frames of {per_frame} channels need {} numbers after 'Frame Time', the file has {available}",
            frames.saturating_mul(per_frame)
        ));
    }
    let mut poses = Vec::with_capacity(frames);
    for _ in 0..frames {
        poses.push(frame(&mut w, &h)?);
    }
    Ok(Clip {
        name,
        joints: h.joints,
        frame_time,
        frames: poses,
    })
}

/// One frame's numbers: each joint's channels in hierarchy order.
fn frame(w: &mut Words, h: &Hierarchy) -> std::result::Result<Pose, String> {
    let mut local = Vec::with_capacity(h.joints.len());
    let mut root = h.joints.first().map(|j| j.offset).unwrap_or(Vec3::ZERO);
    for (i, channels) in h.channels.iter().enumerate() {
        let mut q = Quat::IDENTITY;
        for ch in channels {
            let x = w.number()?;
            match *ch {
                // Position channels move the root; on other joints they are rare and ignored.
                Channel::Position(axis) if i == 0 => root[axis] += x,
                Channel::Position(_) => {}
                Channel::Rotation(axis) => q *= Quat::from_axis_angle(axis, x.to_radians()),
            }
        }
        local.push(q.normalize());
    }
    Ok(Pose { root, local })
}

/// A joint's block, `{ OFFSET … CHANNELS … (JOINT … | End Site …)* }`, after its name.
fn joint_block(
    w: &mut Words,
    h: &mut Hierarchy,
    parent: Option<usize>,
    name: String,
) -> std::result::Result<(), String> {
    if h.joints.len() >= MAX_JOINTS {
        return Err(format!("more than {MAX_JOINTS} joints"));
    }
    w.expect("{")?;
    w.expect("OFFSET")?;
    let offset = Vec3::new(w.number()?, w.number()?, w.number()?);
    w.expect("CHANNELS")?;
    let n = w.count()?;
    if n > 6 {
        return Err(format!(
            "line {}: a joint has at most 6 channels, '{name}' has {n}",
            w.line()
        ));
    }
    let mut channels = Vec::with_capacity(n);
    for _ in 0..n {
        channels.push(
            channel(w.next()?)
                .ok_or_else(|| format!("line {}: unknown channel on joint '{name}'", w.line()))?,
        );
    }
    let me = h.joints.len();
    h.joints.push(ClipJoint {
        name: name.clone(),
        parent,
        offset,
        rest: Quat::IDENTITY,
    });
    h.channels.push(channels);
    loop {
        let word = w.next()?;
        match word {
            "}" => return Ok(()),
            "JOINT" => {
                let child = w.next()?.to_string();
                joint_block(w, h, Some(me), child)?
            }
            "End" => {
                w.expect("Site")?;
                w.expect("{")?;
                w.expect("OFFSET")?;
                let offset = Vec3::new(w.number()?, w.number()?, w.number()?);
                w.expect("}")?;
                h.joints.push(ClipJoint {
                    name: format!("{name}_end"),
                    parent: Some(me),
                    offset,
                    rest: Quat::IDENTITY,
                });
                h.channels.push(Vec::new());
            }
            other => {
                return Err(format!(
                    "line {}: expected JOINT, End Site or '}}' in joint '{name}', found '{other}'",
                    w.line()
                ))
            }
        }
    }
}

fn channel(word: &str) -> Option<Channel> {
    Some(match word.to_ascii_lowercase().as_str() {
        "xposition" => Channel::Position(0),
        "yposition" => Channel::Position(1),
        "zposition" => Channel::Position(2),
        "xrotation" => Channel::Rotation(Vec3::X),
        "yrotation" => Channel::Rotation(Vec3::Y),
        "zrotation" => Channel::Rotation(Vec3::Z),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_BONES: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 1 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n JOINT Knee\n {\n  OFFSET 0 -0.5 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 -0.5 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0 0 0 0 0 0 0\n1 0 0 90 0 0 0 0 0\n";

    #[test]
    fn a_small_clip_reads_with_its_end_site_and_frames() {
        let clip = parse_bvh(TWO_BONES, "t".into()).unwrap();
        assert_eq!(clip.joints.len(), 3);
        assert_eq!(clip.joints[2].name, "Knee_end");
        assert_eq!(clip.joints[2].parent, Some(1));
        assert_eq!(clip.frames.len(), 2);
        assert!((clip.duration() - 0.5).abs() < 1e-6);
        // Frame 1: the root moved 1 along x and turned 90° about z, so the knee points +x.
        let (mut rot, mut pos) = (Vec::new(), Vec::new());
        clip.world(&clip.frames[1], &mut rot, &mut pos);
        assert!((pos[0] - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-5);
        assert!(
            (pos[2] - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-5,
            "{:?}",
            pos[2]
        );
    }

    #[test]
    fn malformed_files_name_the_problem() {
        let short = TWO_BONES.replace("1 0 0 90 0 0 0 0 0\n", "");
        assert!(parse_bvh(&short, "t".into())
            .unwrap_err()
            .contains("numbers"));
        let bad = TWO_BONES.replace("OFFSET 0 -0.5 0\n  CHANNELS", "OFFSET 0 x 0\n  CHANNELS");
        assert!(parse_bvh(&bad, "t".into())
            .unwrap_err()
            .contains("'x' is not a finite number"));
        assert!(parse_bvh("ply\n", "t".into())
            .unwrap_err()
            .contains("HIERARCHY"));
        let chan = TWO_BONES.replace(
            "Zrotation Yrotation Xrotation\n  End",
            "Zrotation Yrotation Wrotation\n  End",
        );
        assert!(parse_bvh(&chan, "t".into())
            .unwrap_err()
            .contains("unknown channel"));
    }
}
