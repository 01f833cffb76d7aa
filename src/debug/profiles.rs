//! 06_profiles.png: the body's radius along each limb's chain, with the rig's joints
//! of that limb (issue #12's evidence picture).

use super::palette::{palette, part_colour};
use super::raster::Canvas;
use crate::graph::Part;
use glam::Vec3;
use std::path::Path;

/// Writes 06_profiles.png: for each arm and leg, the body's radius along its skeleton
/// chain (from the torso out to the tip, in % of the height) with the rig's joints of
/// that limb marked where they lie along it — the evidence the elbows, knees, wrists
/// and ankles are placed on (issue #12).
pub fn write_profiles(
    dir: &Path,
    sk: &crate::graph::CurveSkeleton,
    rig: &crate::humanoid::Rig,
    naming: &crate::humanoid::Naming,
) -> std::io::Result<()> {
    use crate::humanoid::Bone::*;
    std::fs::create_dir_all(dir)?;
    let (pw, ph) = (560u32, 300u32);
    let mut c = Canvas::new(2 * pw, 2 * ph + 24, [255, 255, 255]);
    c.text(
        6.0,
        6.0,
        "radius along each limb from the torso to the tip, with the joints of the rig",
        [0, 0, 0],
        2,
    );
    let h = rig.height.max(f32::MIN_POSITIVE);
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
        let (x0, y0) = (
            (k % 2) as f32 * pw as f32,
            24.0 + (k / 2) as f32 * ph as f32,
        );
        let end = rig.get(bones[2]).map_or(Vec3::NAN, |j| j.position);
        let chain = sk.limb_ending_nearest(*is_arm, end);
        let radii: Vec<f32> = chain.nodes.iter().map(|&n| sk.nodes[n].radius).collect();
        let line = crate::humanoid::Polyline::new(sk.chain_points(chain));
        let arc = line.arcs();
        let len = line.length().max(1e-6);
        // The scale leaves out the junction with the torso (its radius is the torso's).
        let rmax = 1.2
            * arc
                .iter()
                .zip(&radii)
                .filter(|(a, _)| **a > 0.1 * len)
                .map(|(_, r)| *r)
                .fold(1e-6f32, f32::max);
        let (left, top, w, hgt) = (x0 + 40.0, y0 + 30.0, pw as f32 - 60.0, ph as f32 - 60.0);
        let px = |s: f32, r: f32| (left + w * s / len, top + hgt * (1.0 - r / rmax));
        c.rect_outline(
            left as i64,
            top as i64,
            w as i64,
            hgt as i64,
            [120, 120, 120],
        );
        c.text(
            x0 + 8.0,
            y0 + 6.0,
            &format!(
                "{title}: chain {:.3} of the height, top of the scale {:.3}",
                len / h,
                rmax / h
            ),
            [0, 0, 0],
            1,
        );
        c.set_clip(left as i64, top as i64, w as i64, hgt as i64);
        let colour = if *is_arm {
            part_colour(Part::Arm)
        } else {
            part_colour(Part::Leg)
        };
        for (a, b) in arc
            .iter()
            .zip(&radii)
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| (w[0], w[1]))
        {
            let (p, q) = (px(*a.0, *a.1), px(*b.0, *b.1));
            c.line(p.0, p.1, q.0, q.1, colour, 2.0);
        }
        for (j, &bone) in bones.iter().enumerate() {
            let Some(joint) = rig.get(bone) else { continue };
            // Where along the chain the joint lies: at its nearest chain point.
            let Some(s) = line.arc_at_nearest_vertex(joint.position) else {
                continue;
            };
            let (x, _) = px(s, 0.0);
            let mark = palette(j * 3 + k);
            c.line(x, top, x, top + hgt, mark, 1.0);
            c.text(
                x + 3.0,
                top + 4.0 + 12.0 * j as f32,
                &naming.name(bone),
                mark,
                1,
            );
        }
        c.reset_clip();
    }
    c.save_png(&dir.join("06_profiles.png"))
}
