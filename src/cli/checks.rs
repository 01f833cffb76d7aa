//! What `rig` says about a rig it is about to write: a given front that the scan's own
//! front contradicts, a given front along the body's up, an input unit no glTF reader
//! takes. Refusals are bad input (exit 2) and come before anything is written.

use super::ui::{axis_name, thousands};
use glam::Vec3;
use slicerig::error::{Error, Result};
use slicerig::pipeline::{OutFrame, RigOptions, RigOutput};
use std::path::Path;

/// A detected front at least this sure is worth a warning when `--front` contradicts it
/// (0 is a guess, 1 every cue agreeing; the dev scans all detect theirs at 0.99–1.00).
pub const SURE_FRONT: f32 = 0.5;

/// A body taller than this in its own unit is not in metres (people are under 2.6 m).
pub const METRES_AT_MOST: f32 = 10.0;

/// `rig DIR`: the folder is for `batch`.
pub fn not_a_directory(input: &Path) -> Result<()> {
    if input.is_dir() {
        return Err(Error::bad_input(
            input,
            format!(
                "is a directory: use slicerig batch {} -o OUTDIR",
                input.display()
            ),
        ));
    }
    Ok(())
}

fn describe(d: Vec3) -> String {
    let name = axis_name(d);
    if name.is_empty() {
        format!("({:.2}, {:.2}, {:.2})", d.x, d.y, d.z)
    } else {
        name.to_string()
    }
}

/// `--front` checked against the scan: refused when it runs along the detected up (no
/// `--up` given; with one, [`super::args`] refused it already), and a warning when it
/// contradicts a front detected with [`SURE_FRONT`] or more. The given front is obeyed.
pub fn given_front(out: &RigOutput, opts: &RigOptions, flag: &str) -> Result<Option<String>> {
    let Some(given) = opts.front else {
        return Ok(None);
    };
    let up = out.rig.up;
    let cos = given.normalize_or_zero().dot(up);
    if opts.up.is_none() && cos.abs() > 0.5 {
        return Err(Error::bad_input(
            format!("--front {flag}"),
            format!(
                "{:.0}° from the detected up {}: the front must be at least 60° from the up (|cos| ≤ 0.5); pass --up too if the detected one is wrong",
                cos.clamp(-1.0, 1.0).acos().to_degrees(),
                describe(up)
            ),
        ));
    }
    let sk = &out.skeleton;
    let detected = (sk.front - up * sk.front.dot(up)).normalize_or_zero();
    if sk.front_confidence < SURE_FRONT || detected.dot(out.rig.front) >= 0.0 {
        return Ok(None);
    }
    Ok(Some(format!(
        "--front {flag} contradicts the detected front {} (confidence {:.2}): obeyed, so left and right follow the given front",
        describe(detected),
        sk.front_confidence
    )))
}

/// `--frame input` keeps the scan's unit, but glTF's is the metre: a warning when the
/// body is clearly not measured in metres.
pub fn frame_unit(out: &RigOutput, opts: &RigOptions) -> Option<String> {
    let sk = &out.skeleton;
    if opts.frame != OutFrame::Input || sk.height <= METRES_AT_MOST {
        return None;
    }
    let unit = match sk.unit {
        "mm" => "millimetres",
        "cm" => "centimetres",
        "dm" => "decimetres",
        "in" => "inches",
        _ => "not metres",
    };
    let tall = thousands(sk.height.round() as usize);
    Some(format!(
        "--frame input keeps the scan's unit: the body is {tall} units tall, which looks like {unit}, and glTF readers take metres (it will load {tall} m tall); --frame gltf writes metres"
    ))
}
