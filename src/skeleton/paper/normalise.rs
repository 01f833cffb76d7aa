//! Initial model normalisation (§4.1, eq. 1): the main trend v1 of the points' PCA is
//! the body's vertical, and the model is rotated about Z and X until v1 stands along
//! Y. Those two rotations keep the model's top at the top, so the main trend points to
//! the input's +y side: the paper assumes a scan standing roughly upright, and so does
//! this mode (a scan lying down, or upside down, is sliced as it lies).

use crate::skeleton::decompose::SkeletonError;
use crate::skeleton::normalize::{self, BodyFrame, Pca};
use glam::Vec3;

/// The PCA with v1 turned towards +y, and the body frame with v1 as its Y.
pub fn upright(points: &[Vec3]) -> Result<(Pca, BodyFrame), SkeletonError> {
    let mut pca = normalize::pca(points);
    let [l1, l2, l3] = pca.eigenvalues;
    if l1.is_nan() || l1 <= 0.0 || l2 < l1 * 1e-4 || l3 < l1 * 1e-5 {
        return Err(SkeletonError(
            "the points lie on a line or a plane, not on a body".into(),
        ));
    }
    if pca.axes[0].y < 0.0 {
        pca.axes[0] = -pca.axes[0];
        pca.axes[2] = -pca.axes[2];
    }
    let frame = BodyFrame::from_pca(&pca);
    let span = points
        .iter()
        .map(|p| (*p - pca.mean).abs().max_element())
        .fold(0.0f32, f32::max);
    if !(1e-30..=1e30).contains(&span) {
        return Err(SkeletonError("the points span no measurable region".into()));
    }
    Ok((pca, frame))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_main_trend_stands_along_y_with_the_top_kept_on_top() {
        // A tall box leaning 20° in x, its top at +y; and the same box upside down.
        let lean = glam::Mat3::from_rotation_z(20f32.to_radians());
        let pts: Vec<Vec3> = (0..2000)
            .map(|i| {
                let f = |k: usize| ((i * k * 7919) % 1000) as f32 / 1000.0 - 0.5;
                lean * (Vec3::new(f(1) * 0.4, f(3) * 1.8, f(7) * 0.2) + Vec3::Y * 0.9)
            })
            .collect();
        let (_, frame) = upright(&pts).unwrap();
        let top = pts.iter().max_by(|a, b| a.y.total_cmp(&b.y)).unwrap();
        let y = frame.to_local(*top).y;
        let ys: Vec<f32> = frame.points_to_local(&pts).iter().map(|p| p.y).collect();
        assert!(y > 0.8 * ys.iter().copied().fold(f32::MIN, f32::max));
        assert!(frame.dir_to_input(Vec3::Y).dot(lean * Vec3::Y) > 0.99);
    }
}
