//! Evenly spread points on a mesh's surface, for the skeleton: a mesh's vertices crowd where
//! the modeller put detail, its area does not.
//!
//! In: a [`Geometry`], a point count and a seed. Out: that many points, the same ones for
//! the same inputs.

use glam::Vec3;

use crate::geometry::Geometry;

/// Area-weighted, deterministic uniform sampling of `n` points on a mesh's triangles: the
/// same geometry, `n` and `seed` always give the same points. Degenerate triangles (zero or
/// non-finite area) and triangles with out-of-range indices contribute nothing. Returns an
/// empty `Vec` when no triangle has positive area (a point cloud, for instance); use the
/// positions directly then.
pub fn sample_surface(g: &Geometry, n: usize, seed: u64) -> Vec<Vec3> {
    let mut tris: Vec<[Vec3; 3]> = Vec::with_capacity(g.triangles.len());
    let mut cumulative: Vec<f64> = Vec::with_capacity(g.triangles.len());
    let mut total = 0.0f64;
    for t in &g.triangles {
        let corner = |k: usize| g.positions.get(t[k] as usize).copied();
        let (Some(a), Some(b), Some(c)) = (corner(0), corner(1), corner(2)) else {
            continue;
        };
        let (ad, bd, cd) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let area = 0.5 * (bd - ad).cross(cd - ad).length();
        if !(area.is_finite() && area > 0.0) {
            continue;
        }
        total += area;
        tris.push([a, b, c]);
        cumulative.push(total);
    }
    if tris.is_empty() || n == 0 {
        return Vec::new();
    }
    let last = tris.len() - 1;
    let mut rng = SplitMix64(seed);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let u = rng.next_f64() * total;
        let k = cumulative.partition_point(|&c| c <= u).min(last);
        let [a, b, c] = tris[k];
        // Square-root warp of two uniforms gives a uniform point in the triangle.
        let s = rng.next_f64().sqrt();
        let r = rng.next_f64();
        let p = a.as_dvec3() * (1.0 - s) + b.as_dvec3() * (s * (1.0 - r)) + c.as_dvec3() * (s * r);
        out.push(p.as_vec3());
    }
    out
}

/// `n` of the points, chosen uniformly at random (the same ones for the same inputs and
/// `seed`), in their input order; all of them when there are at most `n`.
pub fn subsample(points: &[Vec3], n: usize, seed: u64) -> Vec<Vec3> {
    if points.len() <= n {
        return points.to_vec();
    }
    // The first n places of a partial Fisher–Yates shuffle, then back in input order.
    let mut index: Vec<u32> = (0..points.len() as u32).collect();
    let mut rng = SplitMix64(seed);
    for k in 0..n {
        let left = (index.len() - k) as u64;
        let pick = k + (rng.next_u64() % left) as usize;
        index.swap(k, pick);
    }
    index.truncate(n);
    index.sort_unstable();
    index.iter().map(|&i| points[i as usize]).collect()
}

/// SplitMix64: tiny, fast, and good enough for sampling; any seed (0 included) is fine.
pub(super) struct SplitMix64(pub(super) u64);

impl SplitMix64 {
    pub(super) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::tests::cloud;

    #[test]
    fn subsample_keeps_n_distinct_points_in_order() {
        let pts: Vec<Vec3> = (0..1000).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        let s = subsample(&pts, 100, 7);
        assert_eq!(s.len(), 100);
        assert!(
            s.windows(2).all(|w| w[0].x < w[1].x),
            "in input order, no repeats"
        );
        assert_eq!(s, subsample(&pts, 100, 7));
        assert_ne!(s, subsample(&pts, 100, 8));
        // Spread over the whole input, not its start.
        assert!(s.iter().filter(|p| p.x >= 500.0).count() > 30);
        assert_eq!(subsample(&pts, 5000, 7), pts);
    }

    #[test]
    fn sample_surface_is_deterministic_uniform_and_skips_degenerates() {
        // Two triangles with areas 1 and 3 (in the z = 0 plane), and degenerate ones far away.
        let g = Geometry {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(13.0, 0.0, 0.0),
                Vec3::new(10.0, 2.0, 0.0),
                Vec3::new(100.0, 100.0, 100.0),
                Vec3::new(101.0, 101.0, 101.0),
                Vec3::new(102.0, 102.0, 102.0),
            ],
            triangles: vec![
                [6, 7, 8], // collinear
                [0, 1, 2],
                [6, 6, 6], // a point
                [3, 4, 5],
                [0, 1, 99], // out of range
            ],
        };
        let a = sample_surface(&g, 20_000, 7);
        assert_eq!(a.len(), 20_000);
        assert_eq!(a, sample_surface(&g, 20_000, 7));
        assert_ne!(a, sample_surface(&g, 20_000, 8));
        assert_eq!(sample_surface(&g, 5, 0).len(), 5);
        let mut small = 0usize;
        for p in &a {
            assert_eq!(p.z, 0.0, "degenerate triangle sampled: {p}");
            if p.x < 5.0 {
                assert!(
                    p.x >= 0.0 && p.y >= 0.0 && p.x + p.y / 2.0 <= 1.0 + 1e-5,
                    "{p}"
                );
                small += 1;
            } else {
                let q = *p - Vec3::new(10.0, 0.0, 0.0);
                assert!(
                    q.x >= 0.0 && q.y >= 0.0 && q.x / 3.0 + q.y / 2.0 <= 1.0 + 1e-5,
                    "{p}"
                );
            }
        }
        let frac = small as f64 / a.len() as f64;
        assert!((frac - 0.25).abs() < 0.015, "area weighting off: {frac}");
        // Uniform within a triangle: the mean is the centroid.
        let big: Vec<Vec3> = a.iter().filter(|p| p.x >= 5.0).copied().collect();
        let mean = big.iter().fold(Vec3::ZERO, |s, &p| s + p) / big.len() as f32;
        let centroid = Vec3::new(10.0 + 13.0 + 10.0, 2.0, 0.0) / 3.0;
        assert!((mean - centroid).length() < 0.03, "{mean} vs {centroid}");
        // Nothing to sample.
        assert!(sample_surface(&g, 0, 1).is_empty());
        let cloud_only = Geometry {
            positions: cloud(200),
            triangles: vec![],
        };
        assert!(sample_surface(&cloud_only, 100, 1).is_empty());
    }
}
