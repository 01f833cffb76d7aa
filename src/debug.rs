//! `--debug-dir`: a picture of every stage, front and side (like the paper's Fig. 20).

use crate::draw::{palette, render_views, Rgb, Scene};
use crate::skeleton::graph::Part;
use crate::skeleton::{SkeletonResult, Stages};
use glam::Vec3;
use std::path::Path;

const GREY: Rgb = [150, 150, 150];

pub fn part_colour(p: Part) -> Rgb {
    match p {
        Part::Torso => [200, 30, 30],
        Part::Head => [30, 30, 200],
        Part::Arm => [20, 150, 40],
        Part::Leg => [200, 120, 0],
    }
}

/// At most about 60,000 of the points, evenly strided: enough to show the body.
fn preview(points: &[Vec3]) -> Vec<Vec3> {
    let step = (points.len() / 60_000).max(1);
    points.iter().step_by(step).copied().collect()
}

/// Writes 01_slices … 03_initial PNGs into `dir`, viewed with the given up and front.
pub fn write_stages(
    dir: &Path,
    points: &[Vec3],
    r: &Stages,
    up: Vec3,
    front: Vec3,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let sample = preview(points);
    let layer_of = |p: Vec3| {
        let l = r.frame.to_local(p);
        r.grid
            .cell_of(l)
            .map(|c| r.layers.layer[r.grid.index(c)])
            .unwrap_or(u32::MAX)
    };

    // 1. Layers: points coloured by the layer they fall in.
    let mut s = Scene {
        title: "slices (geodesic layers)".into(),
        ..Default::default()
    };
    for p in &sample {
        let l = layer_of(*p);
        let c = if l == u32::MAX {
            GREY
        } else {
            palette(l as usize)
        };
        s.points.push((*p, c));
    }
    render_views(&dir.join("01_slices.png"), &s, up, front, 500)?;

    // 1b. The solid body: its cells, darker the deeper they lie.
    let mut s = Scene {
        title: "solid body (cells by depth)".into(),
        ..Default::default()
    };
    let max_depth = r.depth.iter().copied().fold(1.0f32, f32::max);
    for (i, &inside) in r.solid.iter().enumerate() {
        if inside {
            let t = (r.depth[i] / max_depth).clamp(0.0, 1.0);
            let v = (220.0 - 200.0 * t) as u8;
            s.points
                .push((r.frame.to_input(r.grid.centre(r.grid.cell(i))), [v, v, 255]));
        }
    }
    // The seams the solid was cut along, in red: where touching parts were parted.
    for sm in &r.seams {
        s.lines.push((sm.a, sm.b, [230, 0, 0]));
    }
    if !r.seams.is_empty() {
        s.title = format!(
            "solid body (cells by depth), cut along {} seams",
            r.seams.len()
        );
    }
    render_views(&dir.join("01b_solid.png"), &s, up, front, 500)?;

    // 2. Region centres (skeleton candidates) over the points.
    let mut s = Scene {
        title: "region centres".into(),
        ..Default::default()
    };
    s.points = sample.iter().map(|p| (*p, GREY)).collect();
    for reg in &r.regions {
        s.markers.push((
            r.frame.to_input(reg.centre),
            palette(reg.layer as usize),
            2.0,
        ));
    }
    render_views(&dir.join("02_centres.png"), &s, up, front, 500)?;

    // 3. Initial skeleton lines: the region tree.
    let mut s = Scene {
        title: "initial skeleton lines (region tree)".into(),
        ..Default::default()
    };
    s.points = sample.iter().map(|p| (*p, [200, 200, 200])).collect();
    for reg in &r.regions {
        if let Some(pa) = reg.parent {
            s.lines.push((
                r.frame.to_input(reg.centre),
                r.frame.to_input(r.regions[pa].centre),
                [60, 60, 60],
            ));
        }
    }
    for &l in &r.leaves {
        s.markers
            .push((r.frame.to_input(r.regions[l].centre), [220, 0, 0], 5.0));
    }
    render_views(&dir.join("03_initial.png"), &s, up, front, 500)?;
    Ok(())
}

/// For a scan whose skeleton failed: the decomposition's pictures (01 … 03) when the
/// points decompose at all, viewed along the main trend (PCA) as up. Returns whether
/// pictures were written.
pub fn write_failed_stages(
    dir: &Path,
    points: &[Vec3],
    seams: &[crate::skeleton::seams::Seam],
    params: &crate::skeleton::SkeletonParams,
) -> std::io::Result<bool> {
    let Ok(st) = crate::skeleton::decompose(points, seams, params) else {
        return Ok(false);
    };
    let up = st.frame.dir_to_input(Vec3::Y).normalize_or(Vec3::Y);
    let front = st.frame.dir_to_input(Vec3::Z).normalize_or(Vec3::Z);
    write_stages(dir, points, &st, up, front)?;
    Ok(true)
}

/// Writes every stage's picture, 01 … 04, into `dir`.
pub fn write_skeleton_stages(
    dir: &Path,
    points: &[Vec3],
    r: &SkeletonResult,
) -> std::io::Result<()> {
    write_stages(dir, points, &r.stages, r.up, r.front)?;
    let sample = preview(points);
    let (up, front) = (r.up, r.front);

    // 4. The optimised skeleton, by part.
    let mut s = Scene {
        title: "optimised skeleton".into(),
        ..Default::default()
    };
    s.points = sample.iter().map(|p| (*p, [200, 200, 200])).collect();
    let sk = &r.skeleton;
    for c in sk.chains() {
        for w in c.nodes.windows(2) {
            s.lines.push((
                sk.nodes[w[0]].position,
                sk.nodes[w[1]].position,
                part_colour(c.part),
            ));
        }
        for &i in &c.nodes {
            s.markers
                .push((sk.nodes[i].position, part_colour(c.part), 2.5));
        }
    }
    render_views(&dir.join("04_skeleton.png"), &s, up, front, 500)?;
    Ok(())
}

/// Writes 05_rig.png: the joints and bones with their names.
pub fn write_rig(
    dir: &Path,
    points: &[Vec3],
    rig: &crate::humanoid::Rig,
    naming: &crate::humanoid::Naming,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut s = Scene {
        title: "rig".into(),
        ..Default::default()
    };
    s.points = preview(points)
        .into_iter()
        .map(|p| (p, [200, 200, 200]))
        .collect();
    for (i, j) in rig.joints.iter().enumerate() {
        let c = palette(i);
        s.lines.push((j.position, j.tail, c));
        s.markers.push((j.position, c, 4.0));
        s.labels.push((j.position, naming.name(j.bone), c));
    }
    render_views(&dir.join("05_rig.png"), &s, rig.up, rig.front, 600)
}

/// Writes 06_profiles.png: for each arm and leg, the body's radius along its skeleton
/// chain (from the torso out to the tip, in % of the height) with the rig's joints of
/// that limb marked where they lie along it — the evidence the elbows, knees, wrists
/// and ankles are placed on (issue #12).
pub fn write_profiles(
    dir: &Path,
    sk: &crate::skeleton::graph::CurveSkeleton,
    rig: &crate::humanoid::Rig,
    naming: &crate::humanoid::Naming,
) -> std::io::Result<()> {
    use crate::draw::Canvas;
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
