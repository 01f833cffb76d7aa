//! Which picture each stage of a run gets: 01_slices … 05_rig, front and side.

use super::palette::{bone_colour, palette, part_colour, side_legend, Side};
use super::raster::Rgb;
use super::scene::Scene;
use super::views::{render_views, PICTURE_SIZE};
use crate::skeleton::graph::{Chain, CurveSkeleton};
use crate::skeleton::{SkeletonResult, Stages};
use glam::Vec3;
use std::path::Path;

const GREY: Rgb = [150, 150, 150];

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
    let pictures = [
        ("01_slices.png", slices(r, &sample)),
        ("01b_solid.png", solid(r)),
        ("02_centres.png", centres(r, &sample)),
        ("03_initial.png", initial(r, &sample)),
    ];
    for (name, s) in &pictures {
        render_views(&dir.join(name), s, up, front, PICTURE_SIZE)?;
    }
    Ok(())
}

/// 1. Layers: points coloured by the layer they fall in.
fn slices(r: &Stages, sample: &[Vec3]) -> Scene {
    let layer_of = |p: Vec3| {
        let l = r.frame.to_local(p);
        r.grid
            .cell_of(l)
            .map(|c| r.layers.layer[r.grid.index(c)])
            .unwrap_or(u32::MAX)
    };
    let mut s = Scene {
        title: "slices (geodesic layers)".into(),
        ..Default::default()
    };
    for p in sample {
        let l = layer_of(*p);
        let c = if l == u32::MAX {
            GREY
        } else {
            palette(l as usize)
        };
        s.points.push((*p, c));
    }
    s
}

/// 1b. The solid body: its cells, darker the deeper they lie. Deeper cells are drawn
/// over shallower ones, so each pixel shows the deepest cell behind it and the core
/// of every part stands out dark.
fn solid(r: &Stages) -> Scene {
    let mut s = Scene {
        title: "solid body (cells by depth)".into(),
        cell_size: r.grid.size,
        legend: vec![
            ("surface".into(), depth_colour(0.0)),
            ("deepest".into(), depth_colour(1.0)),
        ],
        ..Default::default()
    };
    let max_depth = r.depth.iter().copied().fold(1.0f32, f32::max);
    let mut cells: Vec<(f32, Vec3)> = (r.solid.iter().enumerate())
        .filter(|(_, inside)| **inside)
        .map(|(i, _)| {
            let t = (r.depth[i] / max_depth).clamp(0.0, 1.0);
            (t, r.frame.to_input(r.grid.centre(r.grid.cell(i))))
        })
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    s.cells = cells
        .into_iter()
        .map(|(t, p)| (p, depth_colour(t)))
        .collect();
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
    s
}

/// Light blue at the surface (`t` = 0) to deep navy at the deepest cell (`t` = 1).
fn depth_colour(t: f32) -> Rgb {
    let mix = |a: f32, b: f32| (a + (b - a) * t).round() as u8;
    [mix(175.0, 10.0), mix(200.0, 20.0), mix(250.0, 110.0)]
}

/// 2. Region centres (skeleton candidates) over the points.
fn centres(r: &Stages, sample: &[Vec3]) -> Scene {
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
    s
}

/// 3. Initial skeleton lines: the region tree, its leaves (the extremities) in red.
fn initial(r: &Stages, sample: &[Vec3]) -> Scene {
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
    s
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
    if params.slicing == crate::skeleton::slice::Slicing::Horizontal {
        let Ok(t) = crate::skeleton::paper::trace(points, params) else {
            return Ok(false);
        };
        let up = t.frame.dir_to_input(Vec3::Y).normalize_or(Vec3::Y);
        let front = t.frame.dir_to_input(Vec3::Z).normalize_or(Vec3::Z);
        super::paper::write_paper_stages(dir, points, &t, up, front)?;
        return Ok(true);
    }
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
    match &r.paper {
        Some(t) => super::paper::write_paper_stages(dir, points, t, r.up, r.front)?,
        None => write_stages(dir, points, &r.stages, r.up, r.front)?,
    }
    let s = optimised(&r.skeleton, &preview(points), r.up, r.front);
    render_views(
        &dir.join("04_skeleton.png"),
        &s,
        r.up,
        r.front,
        PICTURE_SIZE,
    )
}

/// Picture 4, the optimised skeleton: the torso and head by part, the limbs by the
/// person's side.
fn optimised(sk: &CurveSkeleton, sample: &[Vec3], up: Vec3, front: Vec3) -> Scene {
    let mut s = Scene {
        title: "optimised skeleton".into(),
        legend: side_legend(true),
        ..Default::default()
    };
    s.points = sample.iter().map(|p| (*p, [200, 200, 200])).collect();
    let [arms, legs] = [&sk.arms, &sk.legs].map(|pair| sides(sk, pair, up, front));
    let sided = [
        (&sk.torso, Side::Middle),
        (&sk.head, Side::Middle),
        (&sk.arms[0], arms[0]),
        (&sk.arms[1], arms[1]),
        (&sk.legs[0], legs[0]),
        (&sk.legs[1], legs[1]),
    ];
    for (c, side) in sided {
        let colour = part_colour(c.part, side);
        for w in c.nodes.windows(2) {
            s.lines
                .push((sk.nodes[w[0]].position, sk.nodes[w[1]].position, colour));
        }
        for &i in &c.nodes {
            s.markers.push((sk.nodes[i].position, colour, 2.5));
        }
    }
    s
}

/// Which of two arms (or legs) is the person's left: the one lying further along
/// `up × front` — the rule the rig names them by (`humanoid::build_rig`), here with the
/// skeleton's own up and front.
fn sides(sk: &CurveSkeleton, pair: &[Chain; 2], up: Vec3, front: Vec3) -> [Side; 2] {
    let left_dir = up.cross(front);
    let along = |c: &Chain| {
        let pts = sk.chain_points(c);
        pts.iter().map(|p| p.dot(left_dir)).sum::<f32>() / pts.len().max(1) as f32
    };
    if along(&pair[0]) >= along(&pair[1]) {
        [Side::Left, Side::Right]
    } else {
        [Side::Right, Side::Left]
    }
}

/// A scene titled `title` holding a preview of `points` in one colour.
fn over_points(title: String, points: &[Vec3], colour: Rgb) -> Scene {
    Scene {
        title,
        points: preview(points).into_iter().map(|p| (p, colour)).collect(),
        ..Default::default()
    }
}

/// Writes 05_rig.png: the joints and bones with their names, the person's left and
/// right in their colours.
pub fn write_rig(
    dir: &Path,
    points: &[Vec3],
    rig: &crate::rig::Rig,
    naming: &crate::rig::Naming,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut s = over_points("rig".into(), points, [200, 200, 200]);
    s.legend = side_legend(true);
    for j in &rig.joints {
        let c = bone_colour(j.bone);
        s.lines.push((j.position, j.tail, c));
        s.markers.push((j.position, c, 4.0));
        s.labels.push((j.position, naming.name(j.bone), c));
    }
    render_views(&dir.join("05_rig.png"), &s, rig.up, rig.front, PICTURE_SIZE)
}

/// 07_surface.png: the closed surface built over a point cloud (issue #16), its edges
/// drawn over the points, so where it spans a gap the scan never saw shows.
pub fn write_surface(
    dir: &Path,
    points: &[Vec3],
    surface: &crate::geometry::Geometry,
    rig: &crate::rig::Rig,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let title = format!(
        "surface: {} triangles over {} points",
        surface.triangles.len(),
        points.len()
    );
    let mut s = over_points(title, points, [150, 150, 150]);
    const EDGE: Rgb = [40, 90, 200];
    // A third of the triangles' edges: enough to see the surface, and the points
    // between them.
    for t in surface.triangles.iter().step_by(3) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let p = |i: u32| surface.positions[i as usize];
            s.lines.push((p(a), p(b), EDGE));
        }
    }
    render_views(
        &dir.join("07_surface.png"),
        &s,
        rig.up,
        rig.front,
        PICTURE_SIZE,
    )
}
