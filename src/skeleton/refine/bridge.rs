//! The bridge follows the body (§4.3, the joining line): an arm's joining line from
//! its connection point on the torso line to its own first candidate runs inside the
//! body. The solid fill closes the gap between an arm hanging at the side and the
//! torso, so a joining line across that gap looks inside the solid; seen against the
//! surface cells, its points see out of the body in many directions
//! ([`voxel::open_directions`]). When the connection rule's joining line leaves the
//! body, the connection point moves within the torso line's upper half (and the line
//! may go straight rather than along the arm's axis) to the node whose line strays
//! least, each node moved counting against it. In: the torso line, the branch's
//! candidates, the voxel body; out: the connection point and its joining line.

use super::candidates::Candidates;
use super::centralise::joining_line;
use super::regularise::Owners;
use super::{Body, RefineParams};
use crate::skeleton::voxel;
use glam::Vec3;

/// A point that sees out of the body in at least this many of the 26 directions is
/// outside it. A point in a closed body sees out of none, and a scan's holes (a sole,
/// an armpit the scanner missed) open a few; a point beside the body sees out of 17 or
/// more. At 4, more lines were moved, and moving an arm's root moved its elbow too
/// (`female_arms_down` cloud 3.6 → 6.9 %, `big_man_arms_forward` scan 4.2 → 7.1 %).
const OPEN: u32 = 7;

/// How far a polyline strays from the body's inside, sampled every half cell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Stray {
    /// Samples outside the body, seen against its surface cells.
    pub(super) outside: usize,
    /// Samples on the solid's outer cell layer, where the surface may run either side.
    pub(super) skin: usize,
}

impl Stray {
    /// One number to compare lines by: an outside sample counts as four on the skin.
    pub(super) fn cost(self) -> usize {
        4 * self.outside + self.skin
    }
}

/// How far the polyline `line` strays from the body ([`Stray`]).
pub(super) fn stray(body: &Body, line: &[Vec3]) -> Stray {
    let step = body.grid.size * 0.5;
    let mut st = Stray::default();
    for w in line.windows(2) {
        let n = ((w[1] - w[0]).length() / step).ceil().max(1.0) as usize;
        // Each segment's end is the next one's start: counted once.
        for i in 0..n {
            let p = w[0].lerp(w[1], i as f32 / n as f32);
            match body.grid.cell_of(p) {
                Some(c) if voxel::open_directions(body.grid, body.surface, c) < OPEN => {
                    st.skin += (body.depth[body.grid.index(c)] < 1.5) as usize;
                }
                _ => st.outside += 1,
            }
        }
    }
    st
}

/// A joining line: where it leaves the torso line, its interpolation points and their
/// nodes' radius.
pub(super) struct Join {
    pub(super) start: usize,
    pub(super) line: Vec<Vec3>,
    pub(super) radius: f32,
}

/// The arm's joining line from the connection rule's `start`, or — when that one
/// strays from the body — from the torso node of the upper half of `range` (the torso
/// line's pelvis and neck ends) whose line, along the arm's axis or straight, strays
/// least, counting the nodes moved from `start`.
/// `None` when the branch has no candidates.
pub(super) fn arm_join(
    body: &Body,
    params: &RefineParams,
    (owners, id): (&Owners, u8),
    torso: &[Vec3],
    (range, start): ((usize, usize), usize),
    branch: &Candidates,
) -> Option<Join> {
    let &q = branch.points.first()?;
    if body.surface.is_empty() {
        // Nothing to judge the line against (a mode that keeps no surface cells).
        let (line, radius) = joining_line(body, params, torso[start], branch, true, false)?;
        return Some(Join {
            start,
            line,
            radius,
        });
    }
    let make = |s: usize, along_axis: bool| {
        joining_line(body, params, torso[s], branch, along_axis, false).map(|(line, radius)| {
            // Judged where regularisation will leave the points: pulled into the solid.
            let path: Vec<Vec3> = std::iter::once(owners.pull(body, torso[s], radius, 0))
                .chain(line.iter().map(|&p| owners.pull(body, p, radius, id)))
                .chain(std::iter::once(owners.pull(body, q, radius, id)))
                .collect();
            let out = stray(body, &path);
            (
                out,
                Join {
                    start: s,
                    line,
                    radius,
                },
            )
        })
    };
    let (out, first) = make(start, true)?;
    // Only a line that leaves the body is replaced; one that merely runs along the
    // solid's outer layer (a slim shoulder) stays the connection rule's: moving the
    // arm's root for that moved elbows more than it gained (`big_man_arms_forward`).
    if out.outside == 0 {
        return Some(first);
    }
    // An arm joins the upper half of the torso line: below it lie the belly and the
    // hips, where a hand resting on them meets the body, not the arm's root. Each
    // torso node moved costs as much as one sample on the solid's outer layer: a line
    // that strays a little is not traded for one far from the connection rule's.
    let mut best = (out.cost(), first);
    let (pelvis, neck) = range;
    let upper = if neck >= pelvis {
        (pelvis + neck).div_ceil(2)..=neck
    } else {
        neck..=(pelvis + neck) / 2
    };
    for s in upper.filter(|&s| s < torso.len()) {
        for along_axis in [true, false] {
            if s == start && along_axis {
                continue;
            }
            let Some((out, join)) = make(s, along_axis) else {
                continue;
            };
            let cost = out.cost() + s.abs_diff(start);
            if cost < best.0 {
                best = (cost, join);
            }
        }
    }
    Some(best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::voxel::{self, Grid};

    /// Two columns joined by a bar across their tops (an arm hanging beside the torso,
    /// joined at the shoulder), the gap between them filled as the solid fill does.
    fn arch() -> (Grid, Vec<bool>, Vec<bool>, Vec<f32>) {
        let grid = Grid::covering(Vec3::new(-0.5, -0.2, -0.3), Vec3::new(0.5, 1.2, 0.3), 0.05);
        let body = |p: Vec3| {
            let column = (0.15..0.35).contains(&p.x.abs());
            let bar = p.x.abs() < 0.35 && (0.8..1.0).contains(&p.y);
            p.z.abs() < 0.1 && (0.0..1.0).contains(&p.y) && (column || bar)
        };
        let gap = |p: Vec3| p.x.abs() < 0.15 && (0.0..0.8).contains(&p.y) && p.z.abs() < 0.1;
        let n = grid.len();
        let inside: Vec<bool> = (0..n).map(|i| body(grid.centre(grid.cell(i)))).collect();
        let solid: Vec<bool> = (0..n)
            .map(|i| inside[i] || gap(grid.centre(grid.cell(i))))
            .collect();
        // The surface: cells of the body with a neighbour outside it.
        let surface: Vec<bool> = (0..n)
            .map(|i| {
                let c = grid.cell(i);
                inside[i]
                    && voxel::neighbours26()
                        .iter()
                        .any(|(d, _)| !grid.contains(c + *d) || !inside[grid.index(c + *d)])
            })
            .collect();
        let depth = voxel::depth(&grid, &solid);
        (grid, solid, surface, depth)
    }

    #[test]
    fn a_line_across_the_filled_gap_strays_and_one_over_the_bar_does_not() {
        let (grid, solid, surface, depth) = arch();
        let body = Body::bare(&grid, &solid, &depth, &surface);
        let (a, b) = (Vec3::new(-0.25, 0.4, 0.0), Vec3::new(0.25, 0.4, 0.0));
        // The solid calls the gap inside; seen against the surface it is not.
        assert!(super::super::inside(
            &grid,
            &solid,
            Vec3::new(0.0, 0.4, 0.0)
        ));
        let across = stray(&body, &[a, b]);
        assert!(across.outside >= 4, "{across:?}");
        let over = [a, Vec3::new(-0.25, 0.9, 0.0), Vec3::new(0.25, 0.9, 0.0), b];
        assert_eq!(stray(&body, &over), Stray::default());
    }
}
