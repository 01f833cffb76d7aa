//! `--debug-dir` for a scan that was refused: the pictures of as much as was computed,
//! and a note in the error when that is less than the usual 01–03.

use super::args::Common;
use glam::Vec3;
use slicerig::debug::{render_views, Scene, PICTURE_SIZE};
use slicerig::error::Error;
use slicerig::geometry::Geometry;
use slicerig::pipeline;
use slicerig::skeleton::normalize::{self, BodyFrame};
use std::path::Path;

/// The picture of a scan refused before its decomposition (two bodies, a surface too
/// sparse to close): only the points exist to draw.
pub const POINTS_PNG: &str = "00_points.png";

/// `--debug-dir DIR` must be a folder or not exist yet; found out before any work.
pub fn check_debug_dir(dir: Option<&Path>) -> slicerig::error::Result<()> {
    match dir {
        Some(d) if d.exists() && !d.is_dir() => Err(Error::bad_input(
            format!("--debug-dir {}", d.display()),
            "exists and is not a directory",
        )),
        _ => Ok(()),
    }
}

/// With `--debug-dir`, a scan that could not be rigged still gets the pictures of its
/// decomposition (slices, solid, centres, region tree), to see why; one refused before
/// the decomposition gets its points, and the error says so. `loaded` is the scan when
/// the caller still holds it; otherwise it is read again. Returns the error to report.
pub fn debug_after_failure(
    common: &Common,
    input: &Path,
    loaded: Option<&Geometry>,
    e: Error,
) -> Error {
    let (Some(dir), Error::BadInput { path, msg }) = (&common.debug_dir, &e) else {
        return e;
    };
    let read;
    let g = match loaded {
        Some(g) => g,
        None => match slicerig::io::load(input) {
            Ok(g) => {
                read = g;
                &read
            }
            Err(_) => return note(path, msg, "nothing drawn, the scan could not be read"),
        },
    };
    let pts = pipeline::slicing_points(g);
    let seams = pipeline::surface_seams(g, &pts);
    let Ok(params) = common.params.params() else {
        return e;
    };
    // The error stays the one line it is; the pictures are a best effort.
    match slicerig::debug::write_failed_stages(dir, &pts, &seams, &params) {
        Ok(true) => e,
        Ok(false) => match write_points(dir, &pts) {
            Ok(()) => note(
                path,
                msg,
                &format!(
                    "refused before the slicing: only the points drawn, in {}",
                    dir.join(POINTS_PNG).display()
                ),
            ),
            Err(why) => note(path, msg, &format!("no pictures: {why}")),
        },
        Err(why) => note(path, msg, &format!("no pictures: {why}")),
    }
}

fn note(path: &str, msg: &str, what: &str) -> Error {
    Error::bad_input(path, format!("{msg} (--debug-dir: {what})"))
}

/// [`POINTS_PNG`]: the points, front and side, viewed along their main trend as up.
fn write_points(dir: &Path, points: &[Vec3]) -> std::io::Result<()> {
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    if points.len() < 4 || !(hi - lo).is_finite() {
        return Err(std::io::Error::other(
            "the points span no measurable region",
        ));
    }
    std::fs::create_dir_all(dir)?;
    let frame = BodyFrame::from_pca(&normalize::pca(points));
    let up = frame.dir_to_input(Vec3::Y).normalize_or(Vec3::Y);
    let front = frame.dir_to_input(Vec3::Z).normalize_or(Vec3::Z);
    let mut scene = Scene {
        title: format!("{} points (refused before the slicing)", points.len()),
        ..Default::default()
    };
    if points.len() < 20_000 {
        // A sparse cloud's faint 1-px dots would hide it: discs show each point.
        scene.markers = points.iter().map(|p| (*p, [60, 60, 60], 1.5)).collect();
    } else {
        // At most about 60,000 points, evenly strided, as the other pictures draw them.
        let step = (points.len() / 60_000).max(1);
        let sample = points.iter().step_by(step);
        scene.points = sample.map(|p| (*p, [90, 90, 90])).collect();
    }
    render_views(&dir.join(POINTS_PNG), &scene, up, front, PICTURE_SIZE)
}
