//! `slicerig inspect`: a scan's points and bounds, then what `rig` would find in it
//! (unit, up, front, parts, heights, the self-check's verdict), as text or JSON.
//! Writes nothing.

use super::args::ParamArgs;
use super::ui::axis_name;
use glam::Vec3;
use slicerig::error::{Error, Result};
use slicerig::geometry::{Appearance, Geometry};
use slicerig::pipeline::{self, Rigged};
use std::path::Path;

pub fn inspect_cmd(input: &Path, json: bool, params: &ParamArgs) -> Result<()> {
    let (g, look) = slicerig::io::load_scan(input)?;
    let (lo, hi) = bounds(&g);
    // As `rig` does with no --up/--front, weights aside.
    let opts = pipeline::RigOptions {
        params: params.params()?,
        naming: slicerig::rig::Naming::Vrm,
        frame: pipeline::OutFrame::Input,
        up: None,
        front: None,
        allow_doubtful: true,
        surface: pipeline::SurfaceMode::Points,
        faces: None,
    };
    let found = pipeline::rig_of(input, &g, &opts);
    if json {
        let mut v = describe_json(input, &g, (lo, hi), &found)?;
        v["look"] = look_json(&look);
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        print_geometry(input, &g, (lo, hi));
        println!("look        {}", look_text(&look));
        if let Ok(r) = &found {
            print_rig(r);
        }
    }
    found.map(|_| ())
}

fn bounds(g: &Geometry) -> (Vec3, Vec3) {
    g.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The up the skeleton found (feet → head) against the rig's (ankles → neck): how far
/// the two estimates agree.
fn up_confidence(r: &Rigged) -> f32 {
    r.skeleton.up.dot(r.rig.up).clamp(0.0, 1.0)
}

fn to_value<T: serde::Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::Internal(e.to_string()))
}

/// `inspect --json`: the geometry, then the rig's findings or the error.
fn describe_json(
    input: &Path,
    g: &Geometry,
    (lo, hi): (Vec3, Vec3),
    found: &Result<Rigged>,
) -> Result<serde_json::Value> {
    let mut v = serde_json::json!({
        "input": input.display().to_string(),
        "kind": if g.is_mesh() { "mesh" } else { "point cloud" },
        "points": g.positions.len(),
        "triangles": g.triangles.len(),
        "bounds": {"min": lo.to_array(), "max": hi.to_array(), "size": (hi - lo).to_array()},
    });
    let r = match found {
        Ok(r) => r,
        Err(e) => {
            v["error"] = e.to_string().into();
            return Ok(v);
        }
    };
    let (sk, rig, stature) = (&r.skeleton, &r.rig, r.stature);
    let chains = &sk.skeleton;
    let n = |c: &slicerig::skeleton::graph::Chain| c.nodes.len();
    let obj = v
        .as_object_mut()
        .ok_or_else(|| Error::Internal("json".into()))?;
    obj.insert("unit".into(), sk.unit.into());
    obj.insert("to_metres".into(), sk.to_metres.into());
    obj.insert("up".into(), rig.up.to_array().into());
    obj.insert("up_confidence".into(), up_confidence(r).into());
    obj.insert("front".into(), rig.front.to_array().into());
    obj.insert("front_confidence".into(), sk.front_confidence.into());
    obj.insert("reading".into(), to_value(&sk.reading)?);
    obj.insert(
        "parts".into(),
        serde_json::json!({
            "torso": n(&chains.torso),
            "head": n(&chains.head),
            "arms": [n(&chains.arms[0]), n(&chains.arms[1])],
            "legs": [n(&chains.legs[0]), n(&chains.legs[1])],
        }),
    );
    obj.insert(
        "heights".into(),
        serde_json::json!({
            "extent_along_up": sk.height,
            "stature": stature,
            "stature_m": stature * sk.to_metres,
        }),
    );
    obj.insert("joints".into(), rig.joints.len().into());
    obj.insert("self_check".into(), to_value(&r.check)?);
    Ok(v)
}

/// What the output keeps of the scan's look: colours, UVs, materials and their images.
fn look_json(look: &Appearance) -> serde_json::Value {
    serde_json::json!({
        "vertex_colours": look.colors.is_some(),
        "uvs": look.has_uvs(),
        "materials": look.materials.iter().map(|m| serde_json::json!({
            "name": m.name,
            "base_colour": m.base_color,
            "texture": m.texture.as_ref().map(|t| t.mime),
        })).collect::<Vec<_>>(),
        "warnings": look.warnings,
    })
}

/// The look in a few words: `vertex colours`, `UVs, 1 material (image/png)`, `none`.
fn look_text(look: &Appearance) -> String {
    let mut parts: Vec<String> = Vec::new();
    if look.colors.is_some() {
        parts.push("vertex colours".into());
    }
    if look.has_uvs() {
        parts.push("UVs".into());
    }
    if !look.materials.is_empty() {
        let images: Vec<&str> = look
            .materials
            .iter()
            .filter_map(|m| m.texture.as_ref().map(|t| t.mime))
            .collect();
        let n = look.materials.len();
        let what = if n == 1 { "material" } else { "materials" };
        parts.push(if images.is_empty() {
            format!("{n} {what}, no image")
        } else {
            format!("{n} {what} ({})", images.join(", "))
        });
    }
    if parts.is_empty() {
        "none (the glb gets slicerig's skin colour)".into()
    } else {
        parts.join(", ")
    }
}

fn vec_text(a: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", a.x, a.y, a.z)
}

/// The text form's first lines: what the file holds.
fn print_geometry(input: &Path, g: &Geometry, (lo, hi): (Vec3, Vec3)) {
    println!("input       {}", input.display());
    if g.is_mesh() {
        println!(
            "geometry    mesh: {} vertices, {} triangles",
            g.positions.len(),
            g.triangles.len()
        );
    } else {
        println!("geometry    point cloud: {} points", g.positions.len());
    }
    println!("bounds      min {} max {}", vec_text(lo), vec_text(hi));
    println!("size        {}", vec_text(hi - lo));
}

/// The text form's other lines: what `rig` found.
fn print_rig(r: &Rigged) {
    let (sk, stature) = (&r.skeleton, &r.stature);
    let (up, front) = (&r.rig.up, &r.rig.front);
    let c = &sk.skeleton;
    println!(
        "unit        {} (guessed from the height; 1 unit = {} m)",
        sk.unit, sk.to_metres
    );
    println!(
        "up          {} {} confidence {:.2}",
        vec_text(*up),
        axis_name(*up),
        up_confidence(r)
    );
    println!(
        "front       {} {} confidence {:.2}",
        vec_text(*front),
        axis_name(*front),
        sk.front_confidence
    );
    println!(
        "parts       nodes per chain: torso {}, head {}, arms {} + {}, legs {} + {}",
        c.torso.nodes.len(),
        c.head.nodes.len(),
        c.arms[0].nodes.len(),
        c.arms[1].nodes.len(),
        c.legs[0].nodes.len(),
        c.legs[1].nodes.len()
    );
    println!(
        "heights     extent along up {:.4}, stature {:.4} ({:.3} m)",
        sk.height,
        stature,
        stature * sk.to_metres
    );
    let verdict = if r.check.passed() {
        "passes".to_string()
    } else {
        format!("fails: {}", r.check.reason())
    };
    println!(
        "self-check  confidence {:.2}, {verdict}",
        r.check.confidence
    );
    println!("reading     {}", sk.reading);
}
