//! 06_profiles.png: the body's radius along each limb's chain, with the rig's joints
//! of that limb (issue #12's evidence picture).

use super::palette::{bone_colour, side_legend};
use super::raster::{Canvas, WHITE};
use super::views::{draw_legend, PICTURE_SIZE};
use crate::rig::{Bone, Naming, Polyline, Rig};
use crate::skeleton::graph::CurveSkeleton;
use glam::Vec3;
use std::path::Path;

/// Height of the title band above the four charts.
const TITLE_H: u32 = 24;

/// Writes 06_profiles.png: for each arm and leg, the body's radius along its skeleton
/// chain (from the torso out to the tip, in % of the height) with the rig's joints of
/// that limb marked where they lie along it — the evidence the elbows, knees, wrists
/// and ankles are placed on (issue #12). Each limb is drawn in its side's colour.
pub fn write_profiles(
    dir: &Path,
    sk: &CurveSkeleton,
    rig: &Rig,
    naming: &Naming,
) -> std::io::Result<()> {
    use crate::rig::Bone::*;
    std::fs::create_dir_all(dir)?;
    let (width, height) = PICTURE_SIZE;
    let (pw, ph) = (width / 2, (height - TITLE_H) / 2);
    let mut c = Canvas::new(width, height, WHITE);
    c.text(
        6.0,
        6.0,
        "radius along each limb from the torso to the tip, with the joints of the rig",
        [0, 0, 0],
        2,
    );
    draw_legend(&mut c, &side_legend(false), 1);
    let limbs = [
        ("left arm", [LeftUpperArm, LeftLowerArm, LeftHand], true),
        ("right arm", [RightUpperArm, RightLowerArm, RightHand], true),
        ("left leg", [LeftUpperLeg, LeftLowerLeg, LeftFoot], false),
        (
            "right leg",
            [RightUpperLeg, RightLowerLeg, RightFoot],
            false,
        ),
    ];
    for (k, (title, bones, is_arm)) in limbs.iter().enumerate() {
        let panel = Panel {
            x0: (k % 2) as f32 * pw as f32,
            y0: TITLE_H as f32 + (k / 2) as f32 * ph as f32,
            w: pw as f32,
            h: ph as f32,
        };
        let end = rig.get(bones[2]).map_or(Vec3::NAN, |j| j.position);
        let chain = sk.limb_ending_nearest(*is_arm, end);
        let radii: Vec<f32> = chain.nodes.iter().map(|&n| sk.nodes[n].radius).collect();
        let line = Polyline::new(sk.chain_points(chain));
        let limb = Limb {
            title,
            bones,
            radii: &radii,
            line: &line,
        };
        draw_profile(&mut c, &panel, &limb, rig, naming);
    }
    c.save_png(&dir.join("06_profiles.png"))
}

/// Where one limb's chart goes: top-left corner and size.
struct Panel {
    x0: f32,
    y0: f32,
    w: f32,
    h: f32,
}

/// One limb: its name, its three bones (root to tip), the radius at each chain node
/// and the chain's course.
struct Limb<'a> {
    title: &'a str,
    bones: &'a [Bone; 3],
    radii: &'a [f32],
    line: &'a Polyline,
}

/// One limb's chart: the radius against the arc length, and a line with the name at
/// each of its joints, all in the colour of the limb's side.
fn draw_profile(c: &mut Canvas, panel: &Panel, limb: &Limb, rig: &Rig, naming: &Naming) {
    let h = rig.height.max(f32::MIN_POSITIVE);
    let arc = limb.line.arcs();
    let len = limb.line.length().max(1e-6);
    // The scale leaves out the junction with the torso (its radius is the torso's).
    let rmax = 1.2
        * arc
            .iter()
            .zip(limb.radii)
            .filter(|(a, _)| **a > 0.1 * len)
            .map(|(_, r)| *r)
            .fold(1e-6f32, f32::max);
    let (left, top, w, hgt) = (
        panel.x0 + 40.0,
        panel.y0 + 30.0,
        panel.w - 60.0,
        panel.h - 60.0,
    );
    let px = |s: f32, r: f32| (left + w * s / len, top + hgt * (1.0 - r / rmax));
    c.rect_outline(
        left as i64,
        top as i64,
        w as i64,
        hgt as i64,
        [120, 120, 120],
    );
    c.text(
        panel.x0 + 8.0,
        panel.y0 + 6.0,
        &format!(
            "{}: chain {:.3} of the height, top of the scale {:.3}",
            limb.title,
            len / h,
            rmax / h
        ),
        [0, 0, 0],
        1,
    );
    c.set_clip(left as i64, top as i64, w as i64, hgt as i64);
    let colour = bone_colour(limb.bones[0]);
    for (a, b) in arc
        .iter()
        .zip(limb.radii)
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| (w[0], w[1]))
    {
        let (p, q) = (px(*a.0, *a.1), px(*b.0, *b.1));
        c.line(p.0, p.1, q.0, q.1, colour, 2.0);
    }
    for (j, &bone) in limb.bones.iter().enumerate() {
        let Some(joint) = rig.get(bone) else { continue };
        // Where along the chain the joint lies: at its nearest chain point.
        let Some(s) = limb.line.arc_at_nearest_vertex(joint.position) else {
            continue;
        };
        let (x, _) = px(s, 0.0);
        c.line(x, top, x, top + hgt, colour, 1.0);
        c.text(
            x + 3.0,
            top + 4.0 + 12.0 * j as f32,
            &naming.name(bone),
            colour,
            1,
        );
    }
    c.reset_clip();
}
