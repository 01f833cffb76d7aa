//! The scan's look in the glb: vertex colours (COLOR_0), texture coordinates (TEXCOORD_0),
//! and its materials with their embedded images, one primitive per material.
//!
//! In: the scene's geometry, weights and [`Appearance`]. Out: the [`Layout`] of the output
//! vertices — an input vertex whose corners carry different UVs is split into copies (each
//! with the original's weights), recorded in the mesh's extras as `input_vertex` — and the
//! glTF materials. Without an appearance the layout is the input itself, unchanged.

use std::borrow::Cow;
use std::collections::HashMap;
use std::ops::Range;

use gltf_json as json;
use json::validation::Checked::Valid;

use super::gltf::BinBuilder;
use super::ExportScene;
use crate::geometry::{Appearance, Geometry, Material};

/// The output vertices and how the triangles fall into primitives.
pub(super) struct Layout<'a> {
    /// Positions (copies at UV seams appended after the input's vertices) and triangles
    /// (grouped by material).
    pub geometry: Cow<'a, Geometry>,
    pub weights: Cow<'a, [[(u16, f32); 4]]>,
    /// Output vertex → input vertex, when the scan has UVs (the identity on the first
    /// input-count vertices, then the copies).
    pub input_vertex: Option<Vec<u32>>,
    pub uvs: Option<Vec<[f32; 2]>>,
    pub colors: Option<Vec<[f32; 4]>>,
    /// Per primitive: its material (an index into the appearance's) and its triangles.
    pub groups: Vec<(Option<usize>, Range<usize>)>,
}

impl<'a> Layout<'a> {
    pub fn new(scene: &ExportScene<'a>) -> Layout<'a> {
        let geometry = scene.geometry;
        let all = 0..geometry.triangles.len();
        let Some(look) = scene.appearance else {
            return Layout {
                geometry: Cow::Borrowed(geometry),
                weights: Cow::Borrowed(scene.weights),
                input_vertex: None,
                uvs: None,
                colors: None,
                groups: vec![(None, all)],
            };
        };
        let uv_ok = look.has_uvs() && look.uv_triangles.len() == geometry.triangles.len();
        let (mut split, input_vertex, uvs) = if uv_ok {
            let (g, map, uvs) = split_seams(geometry, look);
            (g, Some(map), Some(uvs))
        } else {
            (geometry.clone(), None, None)
        };
        let groups = group_by_material(&mut split, look);
        // Each output vertex takes its input vertex's weights and colour.
        let map = input_vertex
            .clone()
            .unwrap_or_else(|| (0..geometry.positions.len() as u32).collect());
        let weights = map.iter().map(|&v| scene.weights[v as usize]).collect();
        let colors = look.colors.as_ref().and_then(|c| {
            (c.len() == geometry.positions.len())
                .then(|| map.iter().map(|&v| c[v as usize]).collect())
        });
        Layout {
            geometry: Cow::Owned(split),
            weights: Cow::Owned(weights),
            input_vertex,
            uvs,
            colors,
            groups,
        }
    }
}

/// One UV per vertex, as glTF needs: a vertex keeps the first UV its corners give it; a
/// corner with another UV gets a copy of the vertex (appended, one per distinct UV).
fn split_seams(g: &Geometry, look: &Appearance) -> (Geometry, Vec<u32>, Vec<[f32; 2]>) {
    let n = g.positions.len();
    let mut input_vertex: Vec<u32> = (0..n as u32).collect();
    let mut uvs = vec![[0.0f32; 2]; n];
    let mut first: Vec<Option<[u32; 2]>> = vec![None; n];
    let mut copies: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut positions = g.positions.clone();
    let mut triangles = Vec::with_capacity(g.triangles.len());
    for (tri, uvt) in g.triangles.iter().zip(&look.uv_triangles) {
        let mut out = [0u32; 3];
        for k in 0..3 {
            let v = tri[k];
            let uv = look.uvs.get(uvt[k] as usize).copied().unwrap_or_default();
            // Corners that agree on the value share the vertex, whatever their `vt` index.
            let key = uv.map(f32::to_bits);
            out[k] = match first[v as usize] {
                None => {
                    first[v as usize] = Some(key);
                    uvs[v as usize] = uv;
                    v
                }
                Some(f) if f == key => v,
                Some(_) => *copies.entry((v, key)).or_insert_with(|| {
                    input_vertex.push(v);
                    positions.push(g.positions[v as usize]);
                    uvs.push(uv);
                    input_vertex.len() as u32 - 1
                }),
            };
        }
        triangles.push(out);
    }
    let split = Geometry {
        positions,
        triangles,
    };
    (split, input_vertex, uvs)
}

/// Sorts the triangles by material (stably) and returns each material's range; with no
/// materials, one group without one.
fn group_by_material(g: &mut Geometry, look: &Appearance) -> Vec<(Option<usize>, Range<usize>)> {
    let count = look.materials.len();
    if count == 0 {
        return vec![(None, 0..g.triangles.len())];
    }
    let of = |t: usize| {
        look.triangle_material
            .get(t)
            .map_or(0, |&m| (m as usize).min(count - 1))
    };
    let mut order: Vec<usize> = (0..g.triangles.len()).collect();
    order.sort_by_key(|&t| of(t));
    let triangles: Vec<[u32; 3]> = order.iter().map(|&t| g.triangles[t]).collect();
    let mut groups: Vec<(Option<usize>, Range<usize>)> = Vec::new();
    for (pos, &t) in order.iter().enumerate() {
        let m = of(t);
        match groups.last_mut() {
            Some((Some(last), range)) if *last == m => range.end = pos + 1,
            _ => groups.push((Some(m), pos..pos + 1)),
        }
    }
    if groups.is_empty() {
        // A point cloud with a material.
        groups.push((Some(0), 0..0));
    }
    g.triangles = triangles;
    groups
}

/// A glTF material: the base colour, and the texture embedded in the binary chunk when
/// there is one and the mesh has UVs to place it.
pub(super) fn material(
    root: &mut json::Root,
    bin: &mut BinBuilder,
    m: &Material,
    has_uvs: bool,
) -> json::Index<json::Material> {
    let texture = m.texture.as_ref().filter(|_| has_uvs).map(|t| {
        let view = bin.view(t.bytes.clone(), None);
        let image = root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType(t.mime.to_string())),
            name: Some(m.name.clone()),
            uri: None,
            extensions: None,
            extras: None,
        });
        let sampler = root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
            ..Default::default()
        });
        let texture = root.push(json::Texture {
            name: Some(m.name.clone()),
            sampler: Some(sampler),
            source: image,
            extensions: None,
            extras: None,
        });
        json::texture::Info {
            index: texture,
            tex_coord: 0,
            extensions: None,
            extras: None,
        }
    });
    // Without its image a textured material shows grey rather than a white blank.
    let base = if m.texture.is_some() && texture.is_none() {
        [0.8, 0.8, 0.8, 1.0]
    } else {
        m.base_color
    };
    root.push(json::Material {
        name: Some(m.name.clone()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(base),
            base_color_texture: texture,
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.8),
            ..Default::default()
        },
        ..Default::default()
    })
}

/// The mesh's extras: the output → input vertex map, when vertices were laid out anew.
pub(super) fn mesh_extras(layout: &Layout) -> json::extras::Extras {
    let map = layout.input_vertex.as_ref()?;
    let text = serde_json::to_string(&serde_json::json!({ "input_vertex": map })).ok()?;
    json::extras::RawValue::from_string(text).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn seams_split_into_copies_with_the_map() {
        // Two triangles sharing the edge 1–2; vertex 2's corners disagree on the UV.
        let g = Geometry {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
        };
        let look = Appearance {
            uvs: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [0.0, 1.0],
                [1.0, 1.0],
                [0.5, 0.5],
                [1.0, 0.0],
            ],
            // Corner 1 of the second triangle uses vt 5, equal in value to vt 1: no split.
            uv_triangles: vec![[0, 1, 2], [5, 3, 4]],
            ..Default::default()
        };
        let (split, map, uvs) = split_seams(&g, &look);
        assert_eq!(map, vec![0, 1, 2, 3, 2]);
        assert_eq!(split.triangles, vec![[0, 1, 2], [1, 3, 4]]);
        assert_eq!(split.positions[4], Vec3::Y);
        assert_eq!(uvs[4], [0.5, 0.5]);
        assert_eq!(uvs[2], [0.0, 1.0]);
    }

    #[test]
    fn one_primitive_per_material_sharing_the_vertices() {
        use super::super::verify::{cylinder, scene, skin_weights, stick_human};
        let joints = stick_human();
        let g = cylinder(0.0, 1.85, 0.2, 9, 7);
        let weights = skin_weights(&g.positions, &joints);
        let grey = |name: &str, c: f32| Material {
            name: name.to_string(),
            base_color: [c, c, c, 1.0],
            texture: None,
        };
        let half = g.triangles.len() / 2;
        let look = Appearance {
            colors: Some(vec![[0.5, 0.25, 1.0, 1.0]; g.positions.len()]),
            materials: vec![grey("upper", 0.2), grey("lower", 0.9)],
            triangle_material: (0..g.triangles.len())
                .map(|t| u32::from(t % 2 == 0))
                .collect(),
            ..Default::default()
        };
        let mut s = scene(&g, &joints, &weights);
        s.appearance = Some(&look);
        let glb = super::super::to_glb(&s).expect("export");
        let doc = gltf::Gltf::from_slice(&glb).expect("reads back");
        let prims: Vec<_> = doc.meshes().next().expect("mesh").primitives().collect();
        assert_eq!(prims.len(), 2);
        let counts: Vec<usize> = prims
            .iter()
            .map(|p| p.indices().expect("indices").count())
            .collect();
        assert_eq!(counts.iter().sum::<usize>(), g.triangles.len() * 3);
        assert!(counts[0] / 3 >= half && counts[1] / 3 >= half);
        let names: Vec<_> = prims
            .iter()
            .map(|p| p.material().pbr_metallic_roughness().base_color_factor()[0])
            .collect();
        assert_eq!(names, [0.2, 0.9]);
        for p in &prims {
            assert!(p.get(&gltf::Semantic::Colors(0)).is_some());
            assert_eq!(
                p.get(&gltf::Semantic::Positions).expect("pos").count(),
                g.positions.len()
            );
        }
    }
}
