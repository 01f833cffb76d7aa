//! Reading scans from disk, checking them, and sampling points on mesh surfaces.
//!
//! In: a path to a scan file. Out: a [`Geometry`] (positions, and triangles when the file
//! is a mesh) that has passed [`validate`]; [`sample_surface`] turns a mesh into evenly
//! spread points for the skeleton. Errors are one-line [`Error`]s naming the file.
//!
//! Supported inputs: PLY (ascii and binary, either byte order), Wavefront OBJ, glTF 2.0
//! (`.glb` and `.gltf`), and plain point lists (`.xyz`, `.pts`, `.csv`, `.txt`, `.asc`).
//! The format comes from the extension (any case); when the extension is unknown, or the
//! content plainly belongs to another format, the content decides.
//! One reader per format (`ply`, `obj`, `gltf`, `xyz`), each turning bytes or text
//! into a `Geometry` or a message; [`load`] picks the reader and adds the file name.
//!
//! Positions are kept in file order and count (OBJ and PLY vertices are never reordered,
//! deduplicated or dropped), because the rig is written back onto the input's vertices.

mod bvh;
mod gltf;
mod mtl;
mod obj;
mod ply;
mod sample;
#[cfg(test)]
mod tests;
mod xyz;

pub use bvh::read_bvh;

/// Reads animation `clip` (the first when `None`) of a skinned glTF rig as a motion clip.
pub fn read_gltf_clip(path: &Path, clip: Option<&str>) -> Result<crate::motion::Clip> {
    let bytes = read_file(path)?;
    let name = clip
        .map(str::to_string)
        .or_else(|| path.file_stem().map(|s| s.to_string_lossy().to_string()))
        .unwrap_or_else(|| "clip".into());
    gltf::parse_clip(&bytes, path.parent(), clip, name)
        .map_err(|msg| Error::bad_input(path, format!("cannot read a clip from it: {msg}")))
}
pub use ply::points_bytes as ply_points_bytes;
pub use sample::{sample_surface, subsample};

use std::path::Path;

use crate::error::{Error, Result};
use crate::geometry::{Appearance, Geometry};

/// The fewest points a scan may have to be worth rigging.
pub const MIN_POINTS: usize = 100;

/// Reads a scan: format by extension (case-insensitive) and, where the extension is unknown
/// or wrong, by sniffing the content ("ply\n" magic, "glTF" magic, "v " lines for OBJ,
/// numeric columns for xyz). The result has passed [`validate`].
pub fn load(path: &Path) -> Result<Geometry> {
    read(path, false).map(|(geometry, _)| geometry)
}

/// Reads a scan as [`load`] does, with its look: vertex colours, texture coordinates and
/// materials when the file has them (an OBJ's material libraries and textures are read from
/// beside it; what cannot be read becomes a warning in the [`Appearance`]).
pub fn load_scan(path: &Path) -> Result<(Geometry, Appearance)> {
    read(path, true)
}

/// [`load_scan`]; without `look`, an OBJ's material libraries and textures are not read
/// (the shape alone needs none of them).
fn read(path: &Path, look: bool) -> Result<(Geometry, Appearance)> {
    let bytes = read_file(path)?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        let msg = if bytes.is_empty() {
            "empty file"
        } else {
            "empty file (only whitespace)"
        };
        return Err(Error::bad_input(path, msg));
    }
    let plain = |g: Geometry| (g, Appearance::default());
    let (geometry, appearance) = match detect(path, &bytes) {
        Ok(Format::Ply) => ply::parse(&bytes),
        Ok(Format::Obj) => obj::parse(&String::from_utf8_lossy(&bytes)).map(|scan| {
            if look {
                mtl::appearance(scan, path.parent())
            } else {
                plain(scan.geometry)
            }
        }),
        Ok(Format::Gltf) => gltf::parse(&bytes, path.parent()),
        Ok(Format::Xyz) => xyz::parse(&String::from_utf8_lossy(&bytes)).map(plain),
        Err(msg) => Err(msg),
    }
    .map_err(|msg| Error::bad_input(path, one_line(&msg)))?;
    validate(path, &geometry)?;
    Ok((geometry, appearance))
}

/// Checks what every later stage relies on: finite coordinates, at least [`MIN_POINTS`]
/// points, and triangles that only use existing vertices. Vertices and triangles are named
/// by their place in the file as ordinals ("the 18th vertex"), which read the same whether
/// the format counts from 0 (PLY) or from 1 (OBJ).
pub fn validate(path: &Path, g: &Geometry) -> Result<()> {
    for (i, p) in g.positions.iter().enumerate() {
        if p.is_nan() {
            return Err(Error::bad_input(
                path,
                format!("the {} vertex has a NaN coordinate", ordinal(i + 1)),
            ));
        }
        if !p.is_finite() {
            return Err(Error::bad_input(
                path,
                format!("the {} vertex has an infinite coordinate", ordinal(i + 1)),
            ));
        }
    }
    let n = g.positions.len();
    // A mesh is sampled over its faces for the skeleton: a low-poly body has few
    // vertices but a whole surface.
    let sampled = n >= 4 && !g.triangles.is_empty();
    if n < MIN_POINTS && !sampled {
        let what = if n == 0 {
            "no points".to_string()
        } else {
            format!("only {n} point{}", if n == 1 { "" } else { "s" })
        };
        return Err(Error::bad_input(
            path,
            format!("{what}; a human scan needs at least {MIN_POINTS}"),
        ));
    }
    for (t, tri) in g.triangles.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(Error::bad_input(
                path,
                format!(
                    "the {} triangle uses vertex index {i} (counted from 0), past the {n} vertices",
                    ordinal(t + 1)
                ),
            ));
        }
    }
    Ok(())
}

/// `n` as an English ordinal: 1st, 2nd, 3rd, 4th, 11th, 12th, 13th, 21st, 112th.
pub fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

// ---------------------------------------------------------------------------------------
// Reading and format detection
// ---------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ply,
    Obj,
    Gltf,
    Xyz,
}

const KNOWN_EXTENSIONS: &str = "ply, obj, glb, gltf, xyz, pts, csv, txt, asc";

pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    use std::io::ErrorKind;
    std::fs::read(path).map_err(|e| {
        let msg = match e.kind() {
            ErrorKind::NotFound => "file not found".to_string(),
            ErrorKind::PermissionDenied => "cannot read the file: permission denied".to_string(),
            ErrorKind::IsADirectory => "is a directory, not a file".to_string(),
            _ => format!("cannot read the file: {e}"),
        };
        Error::bad_input(path, msg)
    })
}

fn extension_format(path: &Path) -> Option<Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "ply" => Some(Format::Ply),
        "obj" => Some(Format::Obj),
        "glb" | "gltf" => Some(Format::Gltf),
        "xyz" | "pts" | "csv" | "txt" | "asc" => Some(Format::Xyz),
        _ => None,
    }
}

/// Formats that announce themselves in their first bytes.
fn magic_format(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Some(Format::Ply);
    }
    if bytes.starts_with(b"glTF") {
        return Some(Format::Gltf);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let first = text.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'{') && contains(text, b"\"asset\"") {
        return Some(Format::Gltf);
    }
    None
}

/// Text formats, recognised by their lines: OBJ by `v ` lines, point lists by numeric columns.
fn text_format(bytes: &[u8]) -> Option<Format> {
    const PREFIX: usize = 64 * 1024;
    let mut head = &bytes[..bytes.len().min(PREFIX)];
    if head.len() < bytes.len() {
        // Only whole lines.
        if let Some(nl) = head.iter().rposition(|&b| b == b'\n') {
            head = &head[..nl];
        }
    }
    let text = String::from_utf8_lossy(head);
    let is_obj_vertex = |l: &str| {
        let l = l.trim_start();
        l.starts_with("v ") || l.starts_with("v\t")
    };
    if text.lines().any(is_obj_vertex) {
        return Some(Format::Obj);
    }
    if xyz::looks_like_points(&text) {
        return Some(Format::Xyz);
    }
    None
}

fn detect(path: &Path, bytes: &[u8]) -> std::result::Result<Format, String> {
    if let Some(f) = magic_format(bytes) {
        return Ok(f);
    }
    let sniffed = text_format(bytes);
    match (extension_format(path), sniffed) {
        (_, Some(f)) => Ok(f),
        (Some(Format::Ply), None) => {
            Err("not a PLY file: it does not start with the 'ply' magic line".to_string())
        }
        (Some(Format::Gltf), None) => Err(
            "not a glTF file: neither the binary 'glTF' magic nor a JSON document with an \"asset\" field"
                .to_string(),
        ),
        (Some(f), None) => Ok(f),
        (None, None) => {
            let ext = match path.extension() {
                Some(e) => format!("the extension '.{}' is not one of", e.to_string_lossy()),
                None => "no file extension among".to_string(),
            };
            Err(format!(
                "unknown format: {ext} {KNOWN_EXTENSIONS}, and the content is neither PLY, glTF, \
                 OBJ nor a list of x y z numbers"
            ))
        }
    }
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

/// Messages are one line: newlines from embedded library errors become spaces.
fn one_line(msg: &str) -> String {
    msg.split(['\n', '\r'])
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A token from the user's file, quoted and shortened for a message.
fn quote(token: &str) -> String {
    const MAX: usize = 32;
    let mut s: String = token.chars().take(MAX).collect();
    if token.chars().nth(MAX).is_some() {
        s.push('…');
    }
    format!("'{}'", s.escape_debug())
}

/// Fan triangulation of a polygon, skipping polygons with fewer than three corners.
fn push_fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    if let Some((&first, rest)) = poly.split_first() {
        for pair in rest.windows(2) {
            out.push([first, pair[0], pair[1]]);
        }
    }
}
