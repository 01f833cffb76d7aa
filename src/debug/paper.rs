//! The pictures of the paper's method (`--slicing horizontal`, [`crate::skeleton::paper`]):
//! its slices, its region centres by label, its initial skeleton (like the paper's
//! Fig. 4, 6 and 14), in place of the geodesic mode's 01–03.

use super::palette::palette;
use super::raster::Rgb;
use super::scene::Scene;
use super::views::{render_views, PICTURE_SIZE};
use crate::skeleton::paper::{PaperSkeleton, Trace};
use glam::Vec3;
use std::path::Path;

const LIGHT: Rgb = [200, 200, 200];
const DARK: Rgb = [40, 40, 40];
const RED: Rgb = [220, 0, 0];

/// Writes 01_slices, 02_centres and 03_initial of the paper's steps into `dir`.
pub fn write_paper_stages(
    dir: &Path,
    points: &[Vec3],
    t: &Trace,
    up: Vec3,
    front: Vec3,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let step = (points.len() / 60_000).max(1);
    let pictures = [
        ("01_slices.png", slices(t, points, step)),
        ("02_centres.png", centres(t, points, step)),
        ("03_initial.png", initial(t, points, step)),
    ];
    for (name, s) in &pictures {
        render_views(&dir.join(name), s, up, front, PICTURE_SIZE)?;
    }
    Ok(())
}

/// Picture 1: the horizontal slices: points coloured by slice, the reference layer's in black.
fn slices(t: &Trace, points: &[Vec3], step: usize) -> Scene {
    let reference = t.labels.as_ref().map(|l| l.reference_layer as u32);
    let mut s = Scene {
        title: format!(
            "horizontal slices: {} of h = {:.3}, reference layer {}",
            t.params.layers,
            t.thickness,
            reference.map_or("none".into(), |r| r.to_string())
        ),
        legend: vec![("reference layer".into(), DARK)],
        ..Default::default()
    };
    for (p, &l) in points.iter().zip(&t.slice_of).step_by(step) {
        let c = if Some(l) == reference {
            DARK
        } else {
            palette(l as usize)
        };
        s.points.push((*p, c));
    }
    s
}

/// Picture 2: region centres coloured by label, the body "M" in black; centres the
/// winding rule removed as small red dots.
fn centres(t: &Trace, points: &[Vec3], step: usize) -> Scene {
    let mut s = Scene {
        title: format!(
            "region centres by label: {} regions, {} labels, {} outside removed",
            t.regions.len(),
            t.labels.as_ref().map_or(0, |l| l.count),
            t.inside.iter().filter(|i| !**i).count()
        ),
        legend: vec![("body M".into(), DARK), ("removed".into(), RED)],
        ..Default::default()
    };
    s.points = points.iter().step_by(step).map(|p| (*p, LIGHT)).collect();
    for (i, r) in t.regions.iter().enumerate() {
        let p = t.frame.to_input(r.centre);
        if !t.inside[i] {
            s.markers.push((p, RED, 1.5));
            continue;
        }
        let c = match &t.labels {
            Some(l) if l.label[i] == l.main => DARK,
            Some(l) => palette(l.label[i] + 1),
            None => LIGHT,
        };
        s.markers.push((p, c, 3.0));
    }
    s
}

/// Picture 3: the initial skeleton (black: within parts; red: limbs joined to the
/// body), the optimised one's joining lines (blue) and the outcome in the title.
fn initial(t: &Trace, points: &[Vec3], step: usize) -> Scene {
    let (_, ends) = t.tree_and_ends();
    let outcome = match &t.named {
        Ok(_) => format!("a tree with {ends} ends"),
        // The picture font has no apostrophe or semicolon.
        Err(why) => why.replace(';', ",").replace('\'', ""),
    };
    let mut s = Scene {
        title: format!("initial skeleton lines, optimised: {outcome}"),
        legend: vec![
            ("within a part".into(), DARK),
            ("connection".into(), RED),
            ("centralised".into(), [30, 90, 220]),
        ],
        ..Default::default()
    };
    s.points = points.iter().step_by(step).map(|p| (*p, LIGHT)).collect();
    let at = |sk: &PaperSkeleton, i: usize| t.frame.to_input(sk.points[i]);
    for e in &t.initial.edges {
        s.lines
            .push((at(&t.initial, e[0]), at(&t.initial, e[1]), DARK));
    }
    for c in &t.initial.connections {
        s.lines
            .push((at(&t.initial, c.branch), at(&t.initial, c.main), RED));
        s.markers.push((at(&t.initial, c.main), RED, 4.0));
    }
    let o = &t.optimised;
    for c in &o.connections {
        let mut line = vec![c.branch];
        line.extend(&c.line);
        line.push(c.main);
        for w in line.windows(2) {
            s.lines.push((at(o, w[0]), at(o, w[1]), [30, 90, 220]));
        }
    }
    s
}
