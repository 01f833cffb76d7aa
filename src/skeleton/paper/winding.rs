//! Skeleton point regularisation (§4.3, Fig. 9–10): a region's centre that lies
//! outside its own projection's outline C, by the non-zero winding number rule, is
//! removed.

use super::slices::ProjectedRegion;
use crate::skeleton::regions;
use glam::{Vec2, Vec3Swizzles};

/// The winding number of the closed curve made of the oriented `edges` around `p`
/// ([`regions::winding_of_edges`], the rule the geodesic mode has).
pub fn winding_number(p: Vec2, edges: &[[Vec2; 2]]) -> i32 {
    regions::winding_of_edges(p, edges.iter().copied())
}

/// Whether each region's centre lies inside its outline (winding number non-zero).
pub fn inside(regions: &[ProjectedRegion]) -> Vec<bool> {
    regions
        .iter()
        .map(|r| winding_number(r.centre.xz(), &r.outline) != 0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit square's edges, counter-clockwise, each split in two.
    fn square() -> Vec<[Vec2; 2]> {
        let c = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 0.5),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.5, 1.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, 0.5),
        ];
        (0..8).map(|i| [c[i], c[(i + 1) % 8]]).collect()
    }

    #[test]
    fn inside_a_square_its_winding_is_one_outside_zero() {
        let e = square();
        assert_eq!(winding_number(Vec2::new(0.5, 0.5), &e), 1);
        assert_eq!(winding_number(Vec2::new(1.5, 0.5), &e), 0);
        assert_eq!(winding_number(Vec2::new(0.5, -0.1), &e), 0);
        // The edges in any order: the sum does not care.
        let mut shuffled = e.clone();
        shuffled.reverse();
        assert_eq!(winding_number(Vec2::new(0.25, 0.75), &shuffled), 1);
    }
}
