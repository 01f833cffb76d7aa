//! Wavefront material libraries (MTL) and the colour textures they name, for OBJ input.
//!
//! In: an [`ObjScan`] (its `mtllib` and `usemtl` names) and the OBJ file's folder. Out: the
//! geometry and its [`Appearance`]: one material per `usemtl` name with its `Kd` colour and
//! its `map_Kd` image (PNG or JPEG, bytes kept as they are). A missing or unreadable library
//! or image is a warning, never an error: the rig does not need the look.

use std::path::{Path, PathBuf};

use super::obj::ObjScan;
use crate::geometry::{Appearance, Geometry, Material, Texture};

/// The colour of a material without `Kd` or whose texture is missing (MTL's usual default).
const GREY: [f32; 4] = [0.8, 0.8, 0.8, 1.0];

/// A material as an MTL file describes it.
#[derive(Default)]
struct MtlEntry {
    kd: Option<[f32; 3]>,
    map_kd: Option<String>,
    /// The folder of the MTL file (texture paths are relative to it).
    dir: PathBuf,
}

pub fn appearance(obj: ObjScan, dir: Option<&Path>) -> (Geometry, Appearance) {
    let dir = dir.unwrap_or(Path::new(""));
    let mut warnings = Vec::new();
    let mut library: Vec<(String, MtlEntry)> = Vec::new();
    if !obj.material_names.is_empty() {
        for lib in &obj.mtllibs {
            let path = dir.join(lib.replace('\\', "/"));
            match std::fs::read(&path) {
                Ok(bytes) => library.extend(parse_mtl(&String::from_utf8_lossy(&bytes), &path)),
                Err(e) => warnings.push(format!(
                    "material library {} cannot be read ({}): materials are grey",
                    path.display(),
                    why(&e)
                )),
            }
        }
    }
    let materials = obj
        .material_names
        .iter()
        .map(|name| match library.iter().find(|(n, _)| n == name) {
            Some((_, entry)) => material(name, entry, dir, &mut warnings),
            None => {
                if !library.is_empty() {
                    warnings.push(format!(
                        "material '{name}' is in no material library: it is grey"
                    ));
                }
                Material {
                    name: name.clone(),
                    base_color: GREY,
                    texture: None,
                }
            }
        })
        .collect();
    let appearance = Appearance {
        colors: obj.colors,
        uvs: obj.uvs,
        uv_triangles: obj.uv_triangles,
        materials,
        triangle_material: obj.triangle_material,
        warnings,
    };
    (obj.geometry, appearance)
}

/// The material of an MTL entry; its texture read from disk (relative to the MTL file, or
/// failing that, beside the OBJ).
fn material(name: &str, entry: &MtlEntry, obj_dir: &Path, warnings: &mut Vec<String>) -> Material {
    let kd = entry.kd.map(|[r, g, b]| [r, g, b, 1.0]);
    let mut texture = None;
    if let Some(file) = &entry.map_kd {
        let rel = file.replace('\\', "/");
        let beside = Path::new(&rel).file_name().map(|f| obj_dir.join(f));
        let first = entry.dir.join(&rel);
        let read = std::fs::read(&first).or_else(|e| beside.as_ref().map_or(Err(e), std::fs::read));
        texture = match read {
            Ok(bytes) => {
                let t = Texture::from_bytes(bytes);
                if t.is_none() {
                    warnings.push(format!(
                        "texture {} of material '{name}' is neither PNG nor JPEG: not embedded",
                        first.display()
                    ));
                }
                t
            }
            Err(e) => {
                warnings.push(format!(
                    "texture {} of material '{name}' cannot be read ({}): the mesh is grey",
                    first.display(),
                    why(&e)
                ));
                None
            }
        };
    }
    let base_color = match (&texture, kd) {
        // The image is the colour; MTL's Kd beside a map is mostly an exporter's default.
        (Some(_), _) => [1.0; 4],
        (None, Some(kd)) => kd,
        (None, None) => GREY,
    };
    Material {
        name: name.to_string(),
        base_color,
        texture,
    }
}

/// A file error in a few words ("not found", "permission denied").
pub(super) fn why(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "not found".to_string(),
        kind => kind.to_string(),
    }
}

/// The `newmtl` entries of an MTL file with their `Kd` and `map_Kd`.
fn parse_mtl(text: &str, path: &Path) -> Vec<(String, MtlEntry)> {
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut out: Vec<(String, MtlEntry)> = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or_default().trim();
        let Some((key, rest)) = line.split_once(char::is_whitespace) else {
            continue;
        };
        let rest = rest.trim();
        match key {
            "newmtl" => out.push((
                rest.to_string(),
                MtlEntry {
                    dir: dir.clone(),
                    ..Default::default()
                },
            )),
            "Kd" => {
                let v: Vec<f32> = rest
                    .split_ascii_whitespace()
                    .filter_map(|t| t.parse().ok())
                    .collect();
                if let (Some(last), [r, g, b, ..]) = (out.last_mut(), v.as_slice()) {
                    last.1.kd = Some([*r, *g, *b].map(|c| c.clamp(0.0, 1.0)));
                }
            }
            "map_Kd" => {
                if let Some(last) = out.last_mut() {
                    last.1.map_kd = map_file(rest);
                }
            }
            _ => {}
        }
    }
    out
}

/// The file name of a `map_Kd` line: after its options (`-o 0 0 0 file.png`) the last token;
/// without options the whole rest, so names with spaces survive.
fn map_file(rest: &str) -> Option<String> {
    if rest.starts_with('-') {
        rest.split_ascii_whitespace().last().map(str::to_string)
    } else {
        (!rest.is_empty()).then(|| rest.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mtl_entries_colours_and_maps() {
        let text = "# lib\nnewmtl skin\nKd 0.5 0.25 1.5\nmap_Kd -o 0 0 0 tex/skin.png\n\
                    newmtl cloth\nKd 0.1 0.2 0.3\nnewmtl spaced\nmap_Kd my skin.jpg\n";
        let m = parse_mtl(text, Path::new("dir/a.mtl"));
        assert_eq!(m.len(), 3);
        assert_eq!(m[0].0, "skin");
        assert_eq!(m[0].1.kd, Some([0.5, 0.25, 1.0]));
        assert_eq!(m[0].1.map_kd.as_deref(), Some("tex/skin.png"));
        assert_eq!(m[0].1.dir, Path::new("dir"));
        assert_eq!(m[1].1.map_kd, None);
        assert_eq!(m[2].1.map_kd.as_deref(), Some("my skin.jpg"));
    }

    #[test]
    fn only_png_and_jpeg_are_textures() {
        assert!(Texture::from_bytes(b"\x89PNG\r\n\x1a\nrest".to_vec()).is_some());
        assert!(Texture::from_bytes(vec![0xFF, 0xD8, 0xFF, 0xE0]).is_some());
        assert!(Texture::from_bytes(b"GIF89a".to_vec()).is_none());
    }
}
