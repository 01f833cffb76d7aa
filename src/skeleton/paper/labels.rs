//! The reference layer and the labels (§4.2, Definition 1, "body part determination"):
//! the lowest slice with the most regions is the reference layer L; each of its
//! regions starts a label, the largest by area S is the body part "M", the others
//! limbs "N"; the labels then spread slice by slice up and down from L, a centre taking
//! the label of a centre of the slice before within the thickness h of it.

use super::slices::ProjectedRegion;
use glam::Vec3;
use std::collections::HashMap;

/// The labels of the regions.
#[derive(Clone, Debug)]
pub struct Labels {
    /// The reference layer L.
    pub reference_layer: usize,
    /// The label of the body part "M"; every other label is a limb "N".
    pub main: usize,
    /// The label of each region.
    pub label: Vec<usize>,
    /// The region of the slice before (towards L) each region took its label from.
    pub from: Vec<Option<usize>>,
    /// How many labels there are.
    pub count: usize,
}

/// Definition 1: the lowest slice that has the most regions.
pub fn reference_layer(regions: &[ProjectedRegion], layer_total: usize) -> Option<usize> {
    let mut count = vec![0usize; layer_total.max(1)];
    for r in regions {
        count[r.layer] += 1;
    }
    let most = *count.iter().max()?;
    (most > 0).then(|| count.iter().position(|&c| c == most).unwrap_or(0))
}

/// Labels every region. "Within the slice thickness": each point of a region of the
/// next slice takes the label of its nearest point of the slice before, when within h
/// of it, and the region the label most of its points took (a slice where an arm meets
/// the torso is mostly torso); centres of consecutive slices are h
/// apart in y by construction, so their distance alone would cut every sloping limb
/// into pieces. A region that comes within h of none starts a label of its own (a limb
/// "N"). `local` are the points the regions index.
pub fn label_regions(
    regions: &[ProjectedRegion],
    local: &[Vec3],
    layer_total: usize,
    h: f32,
) -> Option<Labels> {
    let reference = reference_layer(regions, layer_total)?;
    let mut by_layer: Vec<Vec<usize>> = vec![Vec::new(); layer_total.max(1)];
    for (i, r) in regions.iter().enumerate() {
        by_layer[r.layer].push(i);
    }
    let mut label = vec![usize::MAX; regions.len()];
    let mut from = vec![None; regions.len()];
    let mut count = 0;
    for &i in &by_layer[reference] {
        label[i] = count;
        count += 1;
    }
    let main = by_layer[reference]
        .iter()
        .copied()
        .max_by(|&a, &b| regions[a].area.total_cmp(&regions[b].area))
        .map(|i| label[i])?;
    let up = (reference + 1..layer_total).map(|l| (l, l - 1));
    let down = (0..reference).rev().map(|l| (l, l + 1));
    for (layer, before) in up.chain(down) {
        let near = NearPoints::new(regions, &by_layer[before], local, h);
        for &i in &by_layer[layer] {
            match near.nearest_region(&regions[i], local) {
                Some(j) => {
                    label[i] = label[j];
                    from[i] = Some(j);
                }
                None => {
                    label[i] = count;
                    count += 1;
                }
            }
        }
    }
    Some(Labels {
        reference_layer: reference,
        main,
        label,
        from,
        count,
    })
}

/// The points of one slice's regions hashed in cubes of side h, for "which region
/// comes within h".
struct NearPoints {
    cubes: HashMap<(i32, i32, i32), Vec<(Vec3, usize)>>,
    h: f32,
}

impl NearPoints {
    fn new(regions: &[ProjectedRegion], ids: &[usize], local: &[Vec3], h: f32) -> Self {
        let mut cubes: HashMap<(i32, i32, i32), Vec<(Vec3, usize)>> = HashMap::new();
        for &j in ids {
            for &p in &regions[j].points {
                let q = local[p as usize];
                cubes.entry(cube(q, h)).or_default().push((q, j));
            }
        }
        NearPoints { cubes, h }
    }

    /// The region most of `r`'s points take their label from: each point votes for the
    /// region of its nearest point within h (the point iteration); none when no point
    /// comes within h.
    fn nearest_region(&self, r: &ProjectedRegion, local: &[Vec3]) -> Option<usize> {
        let mut votes: HashMap<usize, usize> = HashMap::new();
        for &p in &r.points {
            if let Some(j) = self.nearest(local[p as usize]) {
                *votes.entry(j).or_default() += 1;
            }
        }
        votes
            .into_iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|(j, _)| j)
    }

    /// The region of the point nearest `q`, when within h.
    fn nearest(&self, q: Vec3) -> Option<usize> {
        let (x, y, z) = cube(q, self.h);
        let mut best: Option<(f32, usize)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(v) = self.cubes.get(&(x + dx, y + dy, z + dz)) else {
                        continue;
                    };
                    for (o, j) in v {
                        let d = (*o - q).length();
                        if d <= self.h && best.is_none_or(|(b, _)| d < b) {
                            best = Some((d, *j));
                        }
                    }
                }
            }
        }
        best.map(|(_, j)| j)
    }
}

fn cube(p: Vec3, h: f32) -> (i32, i32, i32) {
    let q = p / h.max(f32::MIN_POSITIVE);
    (q.x.floor() as i32, q.y.floor() as i32, q.z.floor() as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A region of `layer` (slices 0.1 thick) made of a small cross of points at x.
    fn region(local: &mut Vec<Vec3>, layer: usize, x: f32, area: f32) -> ProjectedRegion {
        let y = layer as f32 * 0.1;
        let first = local.len() as u32;
        for (dx, dy) in [
            (0.0, 0.0),
            (0.01, 0.0),
            (-0.01, 0.0),
            (0.0, 0.049),
            (0.0, -0.049),
        ] {
            local.push(Vec3::new(x + dx, y + 0.05 + dy, 0.0));
        }
        ProjectedRegion {
            layer,
            points: (first..first + 5).collect(),
            centre: Vec3::new(x, y + 0.05, 0.0),
            area,
            outline: vec![],
        }
    }

    #[test]
    fn the_widest_region_of_the_lowest_fullest_slice_is_the_body() {
        // Slice 0: two legs; slices 1-2: arm, body, arm (the arms sloping by 0.05 a
        // slice, more than the centres may move); slice 3: the head.
        let mut local = Vec::new();
        let spec = [
            (0, -0.06, 0.01),
            (0, 0.06, 0.01),
            (1, -0.4, 0.003),
            (1, 0.0, 0.06),
            (1, 0.4, 0.003),
            (2, -0.45, 0.003),
            (2, 0.0, 0.06),
            (2, 0.45, 0.003),
            (3, 0.0, 0.02),
            (3, 0.9, 0.001),
        ];
        let regions: Vec<ProjectedRegion> = spec
            .iter()
            .map(|&(l, x, a)| region(&mut local, l, x, a))
            .collect();
        let l = label_regions(&regions, &local, 4, 0.1).unwrap();
        assert_eq!(l.reference_layer, 1);
        assert_eq!(l.label[3], l.main);
        // The arms keep their labels up the slope, the head joins the body; the legs,
        // within h of the body's points, join it too; a speck far off starts a label.
        assert_eq!(l.label[5], l.label[2]);
        assert_eq!(l.label[7], l.label[4]);
        assert_eq!((l.label[8], l.from[8]), (l.main, Some(6)));
        assert_eq!((l.label[0], l.label[1]), (l.main, l.main));
        assert_eq!(l.label[9], 3);
        assert_eq!(l.count, 4);
    }
}
