//! Initial model normalisation (§4.1): the main trend by PCA (eq. 1), the oriented
//! bounding box, and the body frame every later stage works in.
//!
//! The paper rotates the model so that its main trend is vertical. We keep the
//! rotation as a [`BodyFrame`] so every result can be mapped back into the input's
//! frame and unit. Which end of the main trend is the head is *not* decided here:
//! it falls out of the skeleton's topology later (see `graph::identify`).

use glam::{DVec3, Mat3, Vec3};

/// Principal component analysis of a point set (eq. 1).
#[derive(Clone, Copy, Debug)]
pub struct Pca {
    /// The mean point `p_m`.
    pub mean: Vec3,
    /// Unit eigenvectors of the covariance matrix M, by decreasing eigenvalue;
    /// `axes[0]` is the main trend v1. Right-handed.
    pub axes: [Vec3; 3],
    /// Eigenvalues λ1 ≥ λ2 ≥ λ3.
    pub eigenvalues: [f32; 3],
}

/// Covariance of the points about their mean, eigen-decomposed (eq. 1). Sums in f64
/// so that a million points far from the origin (say 1e7 mm offsets) stay exact.
pub fn pca(points: &[Vec3]) -> Pca {
    let n = points.len().max(1) as f64;
    let mean = points.iter().fold(DVec3::ZERO, |a, p| a + p.as_dvec3()) / n;
    let mut c = [[0.0f64; 3]; 3];
    for p in points {
        let d = p.as_dvec3() - mean;
        let d = [d.x, d.y, d.z];
        for (i, row) in c.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += d[i] * d[j];
            }
        }
    }
    for row in c.iter_mut() {
        for v in row.iter_mut() {
            *v /= n;
        }
    }
    let (vals, vecs) = symmetric_eigen(c);
    let mut axes = [vecs[0].as_vec3(), vecs[1].as_vec3(), vecs[2].as_vec3()];
    // Right-handed, so that the body frame is a rotation.
    if axes[0].cross(axes[1]).dot(axes[2]) < 0.0 {
        axes[2] = -axes[2];
    }
    Pca {
        mean: mean.as_vec3(),
        axes,
        eigenvalues: [vals[0] as f32, vals[1] as f32, vals[2] as f32],
    }
}

/// Jacobi eigen-decomposition of a symmetric 3×3 matrix: eigenvalues in decreasing
/// order with their unit eigenvectors.
pub fn symmetric_eigen(m: [[f64; 3]; 3]) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-15 * scale.max(1e-300) {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J: columns p, q, then rows p, q.
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let vkp = row[p];
                let vkq = row[q];
                row[p] = c * vkp - s * vkq;
                row[q] = s * vkp + c * vkq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let vals = order.map(|i| a[i][i]);
    let vecs = order.map(|i| DVec3::new(v[0][i], v[1][i], v[2][i]).normalize_or(DVec3::X));
    (vals, vecs)
}

/// The body frame of §4.1: origin at the mean, local +Y along the main trend (the
/// paper's "vertical"), local X and Z along the other two principal axes, so the
/// oriented bounding box is axis-aligned in it.
#[derive(Clone, Copy, Debug)]
pub struct BodyFrame {
    pub origin: Vec3,
    /// Columns are the local X, Y, Z axes expressed in input coordinates.
    pub rotation: Mat3,
}

impl BodyFrame {
    /// Main trend v1 → local Y, v2 → local X, v3 → local Z (right-handed).
    pub fn from_pca(p: &Pca) -> Self {
        let y = p.axes[0];
        let x = p.axes[1];
        let z = x.cross(y).normalize_or(p.axes[2]);
        BodyFrame {
            origin: p.mean,
            rotation: Mat3::from_cols(x, y, z),
        }
    }
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        self.rotation.transpose() * (p - self.origin)
    }
    pub fn to_input(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.origin
    }
    pub fn dir_to_input(&self, d: Vec3) -> Vec3 {
        self.rotation * d
    }
    /// Points in local coordinates, mean subtracted in f64 first so far-off inputs keep precision.
    pub fn points_to_local(&self, points: &[Vec3]) -> Vec<Vec3> {
        let rt = self.rotation.transpose().as_dmat3();
        let o = self.origin.as_dvec3();
        points
            .iter()
            .map(|p| (rt * (p.as_dvec3() - o)).as_vec3())
            .collect()
    }
}

/// The oriented bounding box in the body frame: min and max corner.
pub fn oriented_bounds(local: &[Vec3]) -> (Vec3, Vec3) {
    local.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The unit a body of this standing height is most plausibly measured in, and the
/// factor to metres. A person is 0.5 m to 2.5 m tall; pick the unit that makes it so.
pub fn guess_unit(height: f32) -> (&'static str, f32) {
    for (name, to_m) in [
        ("m", 1.0f32),
        ("cm", 0.01),
        ("mm", 0.001),
        ("in", 0.0254),
        ("dm", 0.1),
    ] {
        let h = height * to_m;
        if (0.4..=2.6).contains(&h) {
            return (name, to_m);
        }
    }
    ("unknown", 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipsoid_cloud(axes: [Vec3; 3], radii: [f32; 3], centre: Vec3) -> Vec<Vec3> {
        let mut pts = Vec::new();
        let mut s = 12345u32;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32 * 2.0 - 1.0
        };
        for _ in 0..5000 {
            let v = Vec3::new(rnd(), rnd(), rnd());
            if v.length() <= 1.0 {
                pts.push(
                    centre
                        + axes[0] * v.x * radii[0]
                        + axes[1] * v.y * radii[1]
                        + axes[2] * v.z * radii[2],
                );
            }
        }
        pts
    }

    #[test]
    fn main_trend_follows_the_longest_axis() {
        let a = Vec3::new(1.0, 2.0, 0.5).normalize();
        let b = a.any_orthonormal_vector();
        let c = a.cross(b);
        let pts = ellipsoid_cloud([a, b, c], [10.0, 3.0, 1.0], Vec3::new(1e3, -5.0, 7.0));
        let p = pca(&pts);
        assert!(p.axes[0].dot(a).abs() > 0.999, "{:?}", p.axes);
        assert!(p.axes[1].dot(b).abs() > 0.99);
        assert!(p.eigenvalues[0] > p.eigenvalues[1] && p.eigenvalues[1] > p.eigenvalues[2]);
        let f = BodyFrame::from_pca(&p);
        let q = Vec3::new(3.0, 4.0, 5.0);
        assert!((f.to_input(f.to_local(q)) - q).length() < 1e-3);
        assert!((f.rotation.determinant() - 1.0).abs() < 1e-4);
    }

    #[test]
    fn units_from_height() {
        assert_eq!(guess_unit(1.75).0, "m");
        assert_eq!(guess_unit(175.0).0, "cm");
        assert_eq!(guess_unit(1750.0).0, "mm");
    }
}
