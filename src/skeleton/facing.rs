//! Up and front: which way the body faces, from the skeleton in the body frame (beyond
//! the paper, which assumes a scan standing upright and facing the viewer). In: the
//! curve skeleton, its up and the body's solid; out: the front and how sure it is.

use crate::skeleton::graph::{Chain, CurveSkeleton};
use crate::skeleton::normalize;
use crate::skeleton::refine;
use crate::skeleton::voxel::Grid;
use glam::Vec3;

/// Which way the body faces, perpendicular to `up`. The line: a torso is wider from
/// side to side than from front to back, so the front–back line is the minor axis of
/// the torso's cross-sections. The sign: the feet reach forward from the ankles.
/// Confidence grows with both the torso's flatness and the feet's agreement.
pub(super) fn facing(
    sk: &CurveSkeleton,
    up: Vec3,
    height: f32,
    grid: &Grid,
    solid: &[bool],
    depth: &[f32],
) -> (Vec3, f32) {
    let flat = |v: Vec3| v - up * v.dot(up);
    let pos = |i: usize| sk.nodes[i].position;
    // Torso cross-sections at 25 %–75 % of the torso line.
    let torso: Vec<Vec3> = sk.torso.nodes.iter().map(|&i| pos(i)).collect();
    let radius = sk
        .torso
        .nodes
        .iter()
        .map(|&i| sk.nodes[i].radius)
        .fold(0.0f32, f32::max)
        .max(grid.size * 4.0);
    let mut cov = [[0.0f64; 3]; 3];
    let n = torso.len();
    for (k, q) in torso.iter().enumerate() {
        let t = k as f32 / (n.max(2) - 1) as f32;
        if !(0.25..=0.75).contains(&t) {
            continue;
        }
        let cells = refine::section_cells(grid, solid, *q, up, grid.size * 2.0, radius * 1.5);
        if cells.is_empty() {
            continue;
        }
        let mean = cells.iter().copied().sum::<Vec3>() / cells.len() as f32;
        for c in &cells {
            let d = flat(*c - mean);
            let d = [d.x as f64, d.y as f64, d.z as f64];
            for (i, row) in cov.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v += d[i] * d[j];
                }
            }
        }
    }
    let (vals, vecs) = normalize::symmetric_eigen(cov);
    let lateral = flat(vecs[0].as_vec3()).normalize_or(up.any_orthonormal_vector());
    let torso_line = up.cross(lateral).normalize_or(up.any_orthonormal_vector());
    let flatness = if vals[0] > 0.0 {
        (1.0 - (vals[1] / vals[0]) as f32).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let front_line = front_line_of(sk, up, height, torso_line, 6.0 * flatness);
    let mut vote = 0.0f32;
    // The soles are read on the whole body: a peeled solid has lost them.
    let body: Vec<bool> = depth.iter().map(|&d| d > 0.0).collect();
    let sole = Floor {
        grid,
        solid: &body,
        up,
        floor: floor_of(grid, &body, up),
        height,
    };
    for leg in &sk.legs {
        let pts: Vec<Vec3> = sk.chain_points(leg);
        let Some(&tip) = pts.last() else { continue };
        if let Some(ankle) = ankle_of(&pts, tip, up, height) {
            vote += foot_vote(flat(tip - ankle), front_line, height);
            vote += knee_vote(&pts, ankle, front_line, height);
        }
        vote += sole_vote(&pts, &sole, front_line);
    }
    let conf = ((vote.abs() / 2.0).min(1.0) * (2.0 * flatness).min(1.0)).clamp(0.0, 1.0);
    let front = if vote >= 0.0 { front_line } else { -front_line };
    (front, conf)
}

/// The ankle of a leg chain: its last point more than 7 % of the height above `tip`.
fn ankle_of(leg: &[Vec3], tip: Vec3, up: Vec3, height: f32) -> Option<Vec3> {
    let tip_h = tip.dot(up);
    leg.iter()
        .rev()
        .find(|p| p.dot(up) - tip_h > 0.07 * height)
        .copied()
}

/// What the leg's end says of the front: the toes reach forward from the ankle. An end
/// longer across `up` than any foot (a fifth of the height; the ankle-to-toe length
/// is about a ninth) is the shin and foot lying along the floor, kneeling: the knee is
/// the chain's last point that high, and a knee bends the shin back, so it votes the
/// other way. `foot` is the end across `up`, from the ankle to the tip.
fn foot_vote(foot: Vec3, front_line: Vec3, height: f32) -> f32 {
    let along = foot.dot(front_line) / (0.07 * height);
    if foot.length() > 0.2 * height {
        -along
    } else {
        along
    }
}

/// The solid's lowest height along `up`: the soles of feet that stand.
fn floor_of(grid: &Grid, solid: &[bool], up: Vec3) -> f32 {
    solid
        .iter()
        .enumerate()
        .filter(|(_, &s)| s)
        .map(|(i, _)| grid.centre(grid.cell(i)).dot(up))
        .fold(f32::INFINITY, f32::min)
}

/// The body's solid and its floor, for [`sole_vote`].
struct Floor<'a> {
    grid: &'a Grid,
    solid: &'a [bool],
    up: Vec3,
    floor: f32,
    height: f32,
}

/// What a foot standing on the floor says of the front, from the solid rather than the
/// chain (which often ends above the ankle): the sole reaches ahead of the shin's line
/// (toes about a ninth of the height ahead of the ankle, the heel a fortieth behind).
/// The shin is the leg chain's course from 4 % to 25 % of the height above the floor,
/// standing within 20° of `up` (a floor read across an `up` tilted by a bow cuts the
/// heels alone: a bowing body's shins lean 23–28° from it); it is carried down to the
/// sole, and the sole's section there (the solid's cells in the lowest 3 % of the
/// height, joined to it) votes by how far its middle lies ahead, ±2 at most. A foot off
/// the floor (raised, kneeling) or a leg without a standing shin says nothing.
fn sole_vote(leg: &[Vec3], f: &Floor, front_line: Vec3) -> f32 {
    let above = |p: Vec3| p.dot(f.up) - f.floor;
    let shin: Vec<Vec3> = leg
        .iter()
        .copied()
        .filter(|&p| (0.04 * f.height..=0.25 * f.height).contains(&above(p)))
        .collect();
    let (Some(&lo), Some(&hi)) = (
        shin.iter().min_by(|a, b| above(**a).total_cmp(&above(**b))),
        shin.iter().max_by(|a, b| above(**a).total_cmp(&above(**b))),
    ) else {
        return 0.0;
    };
    let rise = above(hi) - above(lo);
    let flat = |v: Vec3| v - f.up * v.dot(f.up);
    if above(lo) > 0.12 * f.height || rise < 0.06 * f.height || flat(hi - lo).length() > 0.36 * rise
    {
        return 0.0;
    }
    let sole_h = 0.015 * f.height;
    let at_sole = lo + (hi - lo) * ((sole_h - above(lo)) / rise);
    let band = 0.03 * f.height;
    let cells = refine::section_cells(f.grid, f.solid, at_sole, f.up, band, 0.15 * f.height);
    if cells.len() < 4 {
        return 0.0;
    }
    let mid = cells.iter().copied().sum::<Vec3>() / cells.len() as f32;
    (flat(mid - at_sole).dot(front_line) / (0.015 * f.height)).clamp(-2.0, 2.0)
}

/// A bent knee points forward, whatever the pose: the chain's point farthest from the
/// line from the hip to the ankle lies in front of it. Kneeling, the feet point back
/// and outvote the toes' rule; the knee's bend says where the front is. Counts by how
/// far the knee stands off that line (a straight leg says nothing). Ankle-to-toe votes
/// are up to about ±1.5 each; a right-angled knee gives about +6.
fn knee_vote(leg: &[Vec3], ankle: Vec3, front_line: Vec3, height: f32) -> f32 {
    let Some(&hip) = leg.first() else { return 0.0 };
    leg.iter()
        .take_while(|p| **p != ankle)
        .map(|&p| p - crate::geometry::closest_on_segment(p, hip, ankle))
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .map_or(0.0, |bend| {
            // Below 2 % of the height the bend is the chain's own wobble.
            let depth = bend.length();
            if depth < 0.02 * height {
                0.0
            } else {
                bend.dot(front_line) / (0.03 * height)
            }
        })
}

/// The front–back line from every cue that has one, each an unsigned line across `up`
/// with a weight, averaged on the doubled angle: the torso's minor axis (`torso_line`,
/// weighted by its flatness), each foot's direction, and the lines at right angles to
/// the two shoulders' and the two hips' separation. A round torso (a mannequin, a
/// stick figure) or one hidden by arms held on it no longer decides alone.
fn front_line_of(
    sk: &CurveSkeleton,
    up: Vec3,
    height: f32,
    torso_line: Vec3,
    torso_weight: f32,
) -> Vec3 {
    let e1 = up.any_orthonormal_vector();
    let e2 = up.cross(e1);
    let mut sum = glam::Vec2::ZERO;
    let mut add = |line: Vec3, w: f32| {
        let (x, y) = (line.dot(e1), line.dot(e2));
        let l2 = x * x + y * y;
        if l2 > 1e-12 && w > 0.0 {
            sum += glam::Vec2::new(x * x - y * y, 2.0 * x * y) / l2 * w;
        }
    };
    add(torso_line, torso_weight);
    let flat = |v: Vec3| v - up * v.dot(up);
    let pos = |i: usize| sk.nodes[i].position;
    for (leg, tip) in sk.legs.iter().zip(&sk.tips[3..5]) {
        if let Some(ankle) = ankle_of(&sk.chain_points(leg), *tip, up, height) {
            let foot = flat(*tip - ankle);
            if foot.length() > 0.04 * height {
                add(foot, 1.0);
            }
        }
    }
    let starts = |c: &[Chain; 2]| Some((pos(*c[0].nodes.first()?), pos(*c[1].nodes.first()?)));
    for (pair, min_apart) in [(starts(&sk.arms), 0.12), (starts(&sk.legs), 0.05)] {
        if let Some((a, b)) = pair {
            let lateral = flat(a - b);
            if lateral.length() > min_apart * height {
                add(up.cross(lateral), 1.0);
            }
        }
    }
    if sum.length() < 1e-6 {
        return torso_line;
    }
    let angle = 0.5 * sum.y.atan2(sum.x);
    (e1 * angle.cos() + e2 * angle.sin()).normalize_or(torso_line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bent_knee_votes_for_the_front_and_a_straight_leg_does_not() {
        let v = Vec3::new;
        let front = Vec3::Z;
        // Kneeling: the thigh straight down, the shin back along the floor.
        let kneel: Vec<Vec3> = (0..=20)
            .map(|k| {
                let t = k as f32 / 20.0;
                if t <= 0.5 {
                    v(0.0, 0.9 - 0.9 * t, 0.0)
                } else {
                    v(0.0, 0.45, -0.9 * (t - 0.5))
                }
            })
            .collect();
        let ankle = kneel[19];
        assert!(knee_vote(&kneel, ankle, front, 1.7) > 3.0);
        assert!(knee_vote(&kneel, ankle, -front, 1.7) < -3.0);
        let straight: Vec<Vec3> = (0..=20)
            .map(|k| v(0.0, 0.9 - 0.04 * k as f32, 0.001))
            .collect();
        assert_eq!(knee_vote(&straight, straight[18], front, 1.7), 0.0);
    }

    #[test]
    fn a_foot_votes_for_where_it_points_and_a_shin_on_the_floor_against() {
        let h = 1.7;
        // Standing: the toes 0.11 of the height ahead of the ankle.
        assert!(foot_vote(Vec3::Z * 0.11 * h, Vec3::Z, h) > 1.0);
        // Kneeling: from the knee, shin and foot 0.35 of the height back along the floor.
        assert!(foot_vote(-Vec3::Z * 0.35 * h, Vec3::Z, h) > 3.0);
        assert!(foot_vote(Vec3::Z * 0.35 * h, Vec3::Z, h) < -3.0);
    }

    /// A standing leg on a box foot: the shin a column of cells, the foot a slab on the
    /// floor reaching 0.11 of the height ahead of it and 0.03 behind.
    fn standing_foot() -> (Grid, Vec<bool>, Vec<Vec3>) {
        let h = 1.0;
        let grid = Grid::covering(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 0.5, 0.2), 0.01);
        let solid: Vec<bool> = (0..grid.len())
            .map(|i| {
                let p = grid.centre(grid.cell(i));
                let shin = p.x.abs() < 0.04 && p.z.abs() < 0.04;
                let foot = p.y < 0.05 * h && p.x.abs() < 0.04 && (-0.03..0.11).contains(&p.z);
                shin || foot
            })
            .collect();
        let leg = (0..=20)
            .map(|k| Vec3::new(0.0, 0.5 - 0.022 * k as f32, 0.0))
            .collect();
        (grid, solid, leg)
    }

    #[test]
    fn a_standing_sole_votes_for_where_the_toes_reach_and_a_raised_foot_says_nothing() {
        let (grid, solid, leg) = standing_foot();
        let floor = floor_of(&grid, &solid, Vec3::Y);
        let f = Floor {
            grid: &grid,
            solid: &solid,
            up: Vec3::Y,
            floor,
            height: 1.0,
        };
        assert!(sole_vote(&leg, &f, Vec3::Z) > 1.5);
        assert!(sole_vote(&leg, &f, -Vec3::Z) < -1.5);
        // The same leg lifted: its chain ends a fifth of the height above the floor.
        let raised: Vec<Vec3> = leg.iter().map(|p| *p + Vec3::Y * 0.2).collect();
        assert_eq!(sole_vote(&raised, &f, Vec3::Z), 0.0);
    }
}
