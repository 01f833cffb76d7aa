//! Skeleton centralisation (§4.4, Table 2, Fig. 18): each line joining a limb's
//! connection point to the body's gets m interpolation points q_0 … q_{m−1}; each is
//! moved to the centre o_i of the band C of the points near it (V, within h) in its own
//! slice projection (within h/2 of its height), and the line runs q → q_0 … q_{m−1} → p.

use super::PaperSkeleton;
use crate::skeleton::regions::l1_median;
use glam::Vec3;

/// The centre of the band of `points` around `q`: those within `h` of it and within
/// h/2 of its height, projected onto its plane; `q` itself when there are none.
pub fn band_centre(points: &[Vec3], q: Vec3, h: f32) -> Vec3 {
    let band: Vec<Vec3> = points
        .iter()
        .filter(|p| (**p - q).length() <= h && (p.y - q.y).abs() <= 0.5 * h)
        .map(|p| Vec3::new(p.x, q.y, p.z))
        .collect();
    if band.is_empty() {
        q
    } else {
        l1_median(&band)
    }
}

/// Inserts and centres `m` interpolation points on every connection line.
pub fn centralise(sk: &mut PaperSkeleton, points: &[Vec3], m: usize, h: f32) {
    for k in 0..sk.connections.len() {
        let (q, p) = (sk.connections[k].branch, sk.connections[k].main);
        let (a, b) = (sk.points[q], sk.points[p]);
        // The limb's own width: the paper gives interpolation points none.
        let radius = sk.radius[q];
        let label = sk.connections[k].label;
        let mut line = Vec::with_capacity(m);
        for i in 0..m {
            let t = (i + 1) as f32 / (m + 1) as f32;
            let qi = band_centre(points, a + (b - a) * t, h);
            line.push(sk.points.len());
            sk.points.push(qi);
            sk.label.push(label);
            sk.radius.push(radius);
            sk.region.push(None);
        }
        sk.connections[k].line = line;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interpolation_point_moves_to_the_middle_of_its_band() {
        // A horizontal tube of radius 0.05 along x at y = 1, z = 0, sampled on its surface.
        let mut pts = Vec::new();
        for i in 0..200 {
            for k in 0..24 {
                let a = k as f32 / 24.0 * std::f32::consts::TAU;
                pts.push(Vec3::new(
                    i as f32 * 0.005,
                    1.0 + 0.05 * a.cos(),
                    0.05 * a.sin(),
                ));
            }
        }
        // A point off-centre in z inside the tube goes back to its axis.
        let o = band_centre(&pts, Vec3::new(0.5, 1.0, 0.03), 0.1);
        assert!(o.z.abs() < 0.01 && (o.y - 1.0).abs() < 1e-6, "{o}");
        // Nothing near: it stays.
        let far = Vec3::new(5.0, 5.0, 5.0);
        assert_eq!(band_centre(&pts, far, 0.1), far);
    }
}
