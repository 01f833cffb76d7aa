//! Bifurcation point processing (§4.4, Fig. 16): the body's points of degree three or
//! more are its bifurcation points; where there is more than one, the highest is the
//! reference point and the limbs joined at the others are joined at it instead.
//!
//! Read for the points where limbs join the body, per end of the body: the paper's
//! rule, applied to every point of degree three, would join the legs at the shoulders
//! (where the legs are limbs "N") or move the crotch of the body's own line there; its
//! Fig. 16 and 17 merge the bifurcations of the shoulders among themselves and those of
//! the crotch among themselves. The body's points are split at the middle of its
//! height, and the rule runs in each half.

use super::PaperSkeleton;

/// The degree of every point (the part's own lines and the limbs' connections, through
/// their interpolation points).
pub fn degrees(sk: &PaperSkeleton) -> Vec<usize> {
    let mut d = vec![0usize; sk.points.len()];
    for e in &sk.edges {
        d[e[0]] += 1;
        d[e[1]] += 1;
    }
    for c in &sk.connections {
        d[c.branch] += 1;
        d[c.main] += 1;
        for &q in &c.line {
            d[q] += 2;
        }
    }
    d
}

/// Merges the bifurcation points where limbs join, in each half of the body, into the
/// half's highest one.
/// Returns how many were merged away.
pub fn merge_bifurcations(sk: &mut PaperSkeleton) -> usize {
    let deg = degrees(sk);
    let main: Vec<usize> = (0..sk.points.len())
        .filter(|&i| sk.label[i] == sk.main)
        .collect();
    let ys = main.iter().map(|&i| sk.points[i].y);
    let (lo, hi) = ys.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let middle = 0.5 * (lo + hi);
    let mut merged = 0;
    for upper in [false, true] {
        let group: Vec<usize> = main
            .iter()
            .copied()
            .filter(|&i| deg[i] >= 3 && (sk.points[i].y >= middle) == upper)
            .filter(|&i| sk.connections.iter().any(|c| c.main == i))
            .collect();
        let Some(&reference) = group
            .iter()
            .max_by(|&&a, &&b| sk.points[a].y.total_cmp(&sk.points[b].y))
        else {
            continue;
        };
        for c in &mut sk.connections {
            if c.main != reference && group.contains(&c.main) {
                c.main = reference;
            }
        }
        merged += group.len() - 1;
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::super::Connection;
    use super::*;
    use glam::Vec3;

    /// A body line from y = 0.9 to 1.7 (label 0), with four limbs of two points each
    /// joined at the given body points.
    fn body_with_limbs(joins: [usize; 4]) -> PaperSkeleton {
        let mut sk = PaperSkeleton::default();
        let add = |p: Vec3, l: usize, sk: &mut PaperSkeleton| {
            sk.points.push(p);
            sk.label.push(l);
            sk.radius.push(0.05);
            sk.region.push(None);
            sk.points.len() - 1
        };
        for i in 0..9 {
            add(Vec3::new(0.0, 0.9 + 0.1 * i as f32, 0.0), 0, &mut sk);
        }
        for i in 0..8 {
            sk.edges.push([i, i + 1]);
        }
        for (k, &j) in joins.iter().enumerate() {
            let x = if k % 2 == 0 { 0.3 } else { -0.3 };
            let y = sk.points[j].y;
            let a = add(Vec3::new(x, y, 0.0), k + 1, &mut sk);
            let b = add(Vec3::new(x, y - 0.2, 0.0), k + 1, &mut sk);
            sk.edges.push([a, b]);
            sk.connections.push(Connection {
                label: k + 1,
                branch: a,
                main: j,
                line: vec![],
            });
        }
        sk
    }

    #[test]
    fn the_shoulders_merge_into_the_higher_and_the_crotch_stays_apart() {
        // Arms at body points 6 and 7 (y 1.5, 1.6), legs both at point 0 (the crotch).
        let mut sk = body_with_limbs([6, 7, 0, 0]);
        let before = degrees(&sk);
        assert_eq!((before[6], before[7], before[0]), (3, 3, 3));
        assert_eq!(merge_bifurcations(&mut sk), 1);
        let mains: Vec<usize> = sk.connections.iter().map(|c| c.main).collect();
        assert_eq!(mains, vec![7, 7, 0, 0]);
        let after = degrees(&sk);
        assert_eq!((after[6], after[7], after[0]), (2, 4, 3));
    }

    #[test]
    fn legs_joined_at_two_points_meet_at_the_higher() {
        // (A leg joined at the line's lowest point alone makes no bifurcation there.)
        let mut sk = body_with_limbs([7, 7, 1, 2]);
        assert_eq!(merge_bifurcations(&mut sk), 1);
        let mains: Vec<usize> = sk.connections.iter().map(|c| c.main).collect();
        assert_eq!(mains, vec![7, 7, 2, 2]);
    }
}
