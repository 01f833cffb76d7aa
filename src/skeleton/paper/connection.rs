//! Skeleton point connection (§4.3, Fig. 11–14): the skeleton points of one part are
//! joined slice to slice; each limb "N" is then joined to the body "M" — its own
//! connection point is its lowest point when it reaches above the body's highest,
//! else its highest (Fig. 12); the body's connection point is found by the angle rule
//! of eqs. 3–7 within the growing search range d + kξ
//! ([`refine::connection_point`], the same rule the geodesic mode uses).

use super::labels::Labels;
use super::slices::ProjectedRegion;
use super::{Connection, PaperSkeleton};
use crate::skeleton::refine;
use glam::Vec3;

/// The initial skeleton: the centres left by the winding rule (`inside`), joined within
/// their parts and each limb joined to the body. `d` is the search distance, `xi` the
/// search step ξ.
pub fn initial_skeleton(
    regions: &[ProjectedRegion],
    labels: &Labels,
    inside: &[bool],
    d: f32,
    xi: f32,
) -> PaperSkeleton {
    let mut sk = PaperSkeleton {
        main: labels.main,
        ..Default::default()
    };
    let mut node_of = vec![usize::MAX; regions.len()];
    for (r, reg) in regions.iter().enumerate() {
        if inside[r] {
            node_of[r] = sk.points.len();
            sk.points.push(reg.centre);
            sk.label.push(labels.label[r]);
            sk.radius.push(reg.radius());
            sk.region.push(Some(r));
        }
    }
    // Fig. 11: a point joins the point of its part in the slice before, past the ones
    // the winding rule removed.
    for r in 0..regions.len() {
        if node_of[r] == usize::MAX {
            continue;
        }
        let mut j = labels.from[r];
        while let Some(k) = j.filter(|&k| node_of[k] == usize::MAX) {
            j = labels.from[k];
        }
        if let Some(k) = j {
            sk.edges.push([node_of[k], node_of[r]]);
        }
    }
    join_limbs(&mut sk, labels.count, d, xi);
    sk
}

/// Fig. 12: the index in `branch` of a limb's connection point: its lowest point q2
/// when its highest q1 reaches the body's highest point p1 (`main_top`), else q1.
pub fn branch_connection_point(branch: &[Vec3], main_top: f32) -> Option<usize> {
    let by_y = |a: &&Vec3, b: &&Vec3| a.y.total_cmp(&b.y);
    let top = branch.iter().enumerate().max_by(|a, b| by_y(&a.1, &b.1))?;
    let bottom = branch.iter().enumerate().min_by(|a, b| by_y(&a.1, &b.1))?;
    Some(if top.1.y >= main_top { bottom.0 } else { top.0 })
}

/// Joins every limb to the body by the connection rule.
fn join_limbs(sk: &mut PaperSkeleton, label_count: usize, d: f32, xi: f32) {
    let main_nodes: Vec<usize> = (0..sk.points.len())
        .filter(|&i| sk.label[i] == sk.main)
        .collect();
    let main_pts: Vec<Vec3> = main_nodes.iter().map(|&i| sk.points[i]).collect();
    let Some(main_top) = main_pts.iter().map(|p| p.y).reduce(f32::max) else {
        return;
    };
    for label in (0..label_count).filter(|&l| l != sk.main) {
        let nodes: Vec<usize> = (0..sk.points.len())
            .filter(|&i| sk.label[i] == label)
            .collect();
        let pts: Vec<Vec3> = nodes.iter().map(|&i| sk.points[i]).collect();
        let Some(k) = branch_connection_point(&pts, main_top) else {
            continue;
        };
        let q = pts[k];
        // q': the point of the same branch closest to q.
        let q2 = pts
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .min_by(|a, b| (*a.1 - q).length().total_cmp(&(*b.1 - q).length()))
            .map(|(_, p)| *p)
            .unwrap_or(q);
        if let Some(m) = refine::connection_point(q, q2, &main_pts, d, xi) {
            sk.connections.push(Connection {
                label,
                branch: nodes[k],
                main: main_nodes[m],
                line: Vec::new(),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hanging_limb_joins_at_its_top_a_raised_one_at_its_bottom() {
        let hanging = [0.9, 1.2, 1.0].map(|y| Vec3::new(0.3, y, 0.0));
        assert_eq!(branch_connection_point(&hanging, 1.6), Some(1));
        let raised = [1.5, 1.9, 1.7].map(|y| Vec3::new(0.3, y, 0.0));
        assert_eq!(branch_connection_point(&raised, 1.6), Some(0));
        assert_eq!(branch_connection_point(&[], 1.6), None);
    }

    #[test]
    fn a_limb_joins_the_body_where_its_line_points() {
        // The body: a vertical line of points every 5 cm. A limb hanging to the right
        // and rising towards the body at 45°: its top q at (0.2, 1.2), q' below-right.
        let mut sk = PaperSkeleton::default();
        for i in 0..=20 {
            sk.points.push(Vec3::new(0.0, 0.6 + 0.05 * i as f32, 0.0));
            sk.label.push(0);
            sk.radius.push(0.1);
            sk.region.push(None);
        }
        for (x, y) in [(0.2, 1.2), (0.3, 1.1), (0.4, 1.0)] {
            sk.points.push(Vec3::new(x, y, 0.0));
            sk.label.push(1);
            sk.radius.push(0.03);
            sk.region.push(None);
        }
        join_limbs(&mut sk, 2, 0.25, 0.02);
        assert_eq!(sk.connections.len(), 1);
        let c = &sk.connections[0];
        assert_eq!(c.branch, 21);
        // Body points within 0.25 of q: y from 1.05 to 1.35; along the limb's line
        // (up-left at 45°) the one at y = 1.35 is closest in angle (the nearest, at
        // y = 1.2, lies 45° off it).
        assert!(
            (sk.points[c.main].y - 1.35).abs() < 1e-4,
            "{}",
            sk.points[c.main]
        );
    }
}
