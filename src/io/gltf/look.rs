//! The look of a glTF input: COLOR_0, TEXCOORD_0 and each primitive's material (its base
//! colour factor and base colour texture), gathered primitive by primitive as the reader
//! merges them into one mesh.
//!
//! In: the primitives as they are read, the document and its buffers. Out: the
//! [`Appearance`] of the merged mesh (one UV per vertex, so each corner's UV is its
//! vertex's); an image that cannot be read is a warning.

use std::borrow::Cow;
use std::path::Path;

use gltf::accessor::Dimensions;
use gltf::Semantic;

use super::{base64_decode, component, layout, percent_decode, Res};
use crate::geometry::{Appearance, Material, Texture};
use crate::io::mtl::why;

#[derive(Default)]
pub(super) struct Look {
    colors: Vec<[f32; 4]>,
    any_color: bool,
    uvs: Vec<[f32; 2]>,
    any_uv: bool,
    /// The document's material of each slot (None: the primitive had none).
    slots: Vec<Option<usize>>,
    triangle_material: Vec<u32>,
}

impl Look {
    /// The colours and UVs of a primitive's `n` vertices (white and 0 when it has none).
    pub fn vertices(
        &mut self,
        prim: &gltf::Primitive,
        buffers: &[Cow<[u8]>],
        n: usize,
        what: &str,
    ) -> Res<()> {
        match prim.get(&Semantic::Colors(0)) {
            Some(acc) => {
                let c = read_floats(&acc, buffers, n, &format!("{what} COLOR_0"))?;
                let alpha = acc.dimensions() == Dimensions::Vec4;
                self.colors.extend(
                    c.iter()
                        .map(|v| [v[0], v[1], v[2], if alpha { v[3] } else { 1.0 }]),
                );
                self.any_color = true;
            }
            None => self.colors.extend(std::iter::repeat_n([1.0; 4], n)),
        }
        match prim.get(&Semantic::TexCoords(0)) {
            Some(acc) => {
                let t = read_floats(&acc, buffers, n, &format!("{what} TEXCOORD_0"))?;
                self.uvs.extend(t.iter().map(|v| [v[0], v[1]]));
                self.any_uv = true;
            }
            None => self.uvs.extend(std::iter::repeat_n([0.0; 2], n)),
        }
        Ok(())
    }

    /// The material of the primitive's `added` triangles.
    pub fn triangles(&mut self, prim: &gltf::Primitive, added: usize) {
        let m = prim.material().index();
        let slot = self.slots.iter().position(|&s| s == m).unwrap_or_else(|| {
            self.slots.push(m);
            self.slots.len() - 1
        });
        self.triangle_material
            .extend(std::iter::repeat_n(slot as u32, added));
    }

    pub fn finish(
        self,
        doc: &gltf::Document,
        buffers: &[Cow<[u8]>],
        dir: Option<&Path>,
        triangles: &[[u32; 3]],
    ) -> Appearance {
        let mut warnings = Vec::new();
        // Only materials that say something: a file whose every primitive has the
        // default material keeps slicerig's skin colour.
        let materials: Vec<Material> = if self.slots.iter().any(Option::is_some) {
            self.slots
                .iter()
                .map(|&m| material(doc, m, buffers, dir, &mut warnings))
                .collect()
        } else {
            Vec::new()
        };
        let (uvs, uv_triangles) = if self.any_uv {
            (self.uvs, triangles.to_vec())
        } else {
            (Vec::new(), Vec::new())
        };
        Appearance {
            colors: self.any_color.then_some(self.colors),
            uvs,
            uv_triangles,
            triangle_material: if materials.is_empty() {
                Vec::new()
            } else {
                self.triangle_material
            },
            materials,
            warnings,
        }
    }
}

/// An accessor of 2 to 4 components as floats (normalised integers scaled to 0–1),
/// checked to hold one element per vertex.
fn read_floats(
    acc: &gltf::Accessor,
    buffers: &[Cow<[u8]>],
    n: usize,
    what: &str,
) -> Res<Vec<[f32; 4]>> {
    let k = match acc.dimensions() {
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        _ => return Err(format!("{what}: not a VEC2, VEC3 or VEC4 accessor")),
    };
    let l = layout(acc, buffers, what)?;
    if l.count != n {
        return Err(format!("{what}: {} elements for {n} vertices", l.count));
    }
    let (dt, norm) = (acc.data_type(), acc.normalized());
    Ok((0..l.count)
        .map(|i| {
            let e = l.element(i);
            let mut v = [0f32; 4];
            for (j, slot) in v.iter_mut().enumerate().take(k) {
                let c = component(dt, e, j, norm);
                *slot = if c.is_finite() { c } else { 0.0 };
            }
            v
        })
        .collect())
}

/// A document material as kept: its base colour factor and its base colour image.
fn material(
    doc: &gltf::Document,
    index: Option<usize>,
    buffers: &[Cow<[u8]>],
    dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Material {
    let Some(m) = index.and_then(|i| doc.materials().nth(i)) else {
        return Material {
            name: "default".to_string(),
            base_color: [1.0; 4],
            texture: None,
        };
    };
    let i = m.index().unwrap_or(0);
    let name = doc.as_json().materials.get(i).and_then(|j| j.name.clone());
    let name = name.unwrap_or_else(|| format!("material {i}"));
    let pbr = m.pbr_metallic_roughness();
    let texture = pbr.base_color_texture().and_then(|info| {
        let image = info.texture().source();
        let read = image_bytes(&image, buffers, dir)
            .and_then(|b| Texture::from_bytes(b).ok_or_else(|| "neither PNG nor JPEG".to_string()));
        read.map_err(|why| {
            warnings.push(format!(
                "the base colour image of material '{name}' is not kept: {why}"
            ))
        })
        .ok()
    });
    Material {
        name,
        base_color: pbr.base_color_factor(),
        texture,
    }
}

fn image_bytes(image: &gltf::Image, buffers: &[Cow<[u8]>], dir: Option<&Path>) -> Res<Vec<u8>> {
    match image.source() {
        gltf::image::Source::View { view, .. } => {
            let buffer = buffers.get(view.buffer().index()).ok_or("missing buffer")?;
            let end = view.offset().checked_add(view.length()).ok_or("bad view")?;
            buffer
                .get(view.offset()..end)
                .map(<[u8]>::to_vec)
                .ok_or_else(|| "its buffer view lies past the end of its buffer".to_string())
        }
        gltf::image::Source::Uri { uri, .. } => {
            if let Some(rest) = uri.strip_prefix("data:") {
                let (_, payload) = rest
                    .split_once(";base64,")
                    .ok_or("only base64 data URIs are supported")?;
                base64_decode(payload)
            } else if uri.contains("://") {
                Err(format!("remote URI {uri} is not read"))
            } else {
                let file = dir.unwrap_or(Path::new("")).join(percent_decode(uri));
                std::fs::read(&file)
                    .map_err(|e| format!("cannot read {}: {}", file.display(), why(&e)))
            }
        }
    }
}
