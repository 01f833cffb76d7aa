//! From the paper's skeleton to the rig's named one: the limbs joined at the upper
//! bifurcation point are the arms, those joined at the lower the legs (the paper's
//! labels by area and position); the body "M" runs from the legs' junction to the
//! arms' (the torso) and on to its highest point (the head). Anything else — not four
//! limbs, not two at each end, no body above the arms — is the paper's method failing
//! on this scan, and is said so.

use super::bifurcation::degrees;
use super::{Connection, PaperSkeleton};
use crate::skeleton::graph::{Chain, CurveSkeleton, Part, SkeletonNode};
use glam::Vec3;
use std::collections::VecDeque;

/// Whether the skeleton is a tree and how many ends it has (points of degree one).
pub fn tree_and_ends(sk: &PaperSkeleton) -> (bool, usize) {
    let deg = degrees(sk);
    let used = deg.iter().filter(|&&d| d > 0).count();
    let lines = sk.edges.len()
        + sk.connections
            .iter()
            .map(|c| c.line.len() + 1)
            .sum::<usize>();
    let ends = deg.iter().filter(|&&d| d == 1).count();
    let connected = used > 0 && {
        let adj = adjacency(sk, |_| true);
        let start = deg.iter().position(|&d| d > 0).unwrap_or(0);
        path_lengths(&adj, start)
            .iter()
            .filter(|d| d.is_some())
            .count()
            == used
    };
    (connected && lines + 1 == used, ends)
}

/// Neighbours of every point over the lines whose both ends pass `keep`, with the
/// connections' interpolation lines.
fn adjacency(sk: &PaperSkeleton, keep: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
    let mut adj = vec![Vec::new(); sk.points.len()];
    let mut link = |a: usize, b: usize| {
        if keep(a) && keep(b) {
            adj[a].push(b);
            adj[b].push(a);
        }
    };
    for e in &sk.edges {
        link(e[0], e[1]);
    }
    for c in &sk.connections {
        let line = connection_path(c);
        for w in line.windows(2) {
            link(w[0], w[1]);
        }
    }
    adj
}

/// A connection's points from the body's point to the limb's.
fn connection_path(c: &Connection) -> Vec<usize> {
    let mut v = vec![c.main];
    v.extend(c.line.iter().rev());
    v.push(c.branch);
    v
}

/// Breadth-first predecessors from `start` (None where unreached; `start` its own).
fn path_lengths(adj: &[Vec<usize>], start: usize) -> Vec<Option<usize>> {
    let mut pred = vec![None; adj.len()];
    pred[start] = Some(start);
    let mut queue = VecDeque::from([start]);
    while let Some(a) = queue.pop_front() {
        for &b in &adj[a] {
            if pred[b].is_none() {
                pred[b] = Some(a);
                queue.push_back(b);
            }
        }
    }
    pred
}

/// The path from `start` to `end` over `pred` (from [`path_lengths`] at `start`).
fn path(pred: &[Option<usize>], start: usize, end: usize) -> Option<Vec<usize>> {
    let mut p = vec![end];
    let mut at = end;
    while at != start {
        at = pred[at]?;
        p.push(at);
        if p.len() > pred.len() {
            return None;
        }
    }
    p.reverse();
    Some(p)
}

/// The named skeleton, or why the paper's skeleton is not a human's. The tree must
/// have five ends: the head is the body's highest point (Definition 2), the two lowest
/// other ends are the feet, the other two the hands. `tip_of` gives the surface point
/// at a chain's end (its last point, and the one before).
pub fn name_parts(
    sk: &PaperSkeleton,
    tip_of: &dyn Fn(usize, usize) -> Vec3,
) -> Result<CurveSkeleton, String> {
    let (tree, ends) = tree_and_ends(sk);
    if !tree || ends != 5 {
        return Err(format!(
            "the skeleton is {} with {ends} ends ({} limb labels joined to the body); a human's is a tree with five",
            if tree { "a tree" } else { "no tree" },
            sk.connections.len()
        ));
    }
    let deg = degrees(sk);
    let head = (0..sk.points.len())
        .filter(|&i| sk.label[i] == sk.main)
        .max_by(|&a, &b| sk.points[a].y.total_cmp(&sk.points[b].y))
        .ok_or("no body part")?;
    if deg[head] != 1 {
        return Err("the body's highest point is no end of the skeleton".into());
    }
    let mut others: Vec<usize> = (0..sk.points.len())
        .filter(|&i| deg[i] == 1 && i != head)
        .collect();
    others.sort_by(|&a, &b| sk.points[a].y.total_cmp(&sk.points[b].y));
    let (feet, hands) = ([others[0], others[1]], [others[2], others[3]]);
    let pred = path_lengths(&adjacency(sk, |_| true), head);
    let to_head = |e: usize| {
        let mut p = path(&pred, head, e).unwrap_or_default();
        p.reverse();
        p
    };
    let [foot0, foot1] = feet.map(to_head);
    let pelvis = *foot0
        .iter()
        .find(|n| foot1.contains(n))
        .ok_or("the legs do not meet")?;
    let spine = to_head(pelvis);
    let junction = |hand: &[usize]| hand.iter().position(|n| spine.contains(n));
    let [arm0, arm1] = hands.map(to_head);
    let (Some(j0), Some(j1)) = (junction(&arm0), junction(&arm1)) else {
        return Err("an arm does not join the body".into());
    };
    let on_spine = |n: usize| spine.iter().position(|&s| s == n).unwrap_or(0);
    // The arms' junction nearer the head is the neck's end of the torso.
    let neck = on_spine(arm0[j0]).max(on_spine(arm1[j1]));
    if neck == 0 {
        return Err("the arms join the body at the crotch".into());
    }
    if neck + 1 >= spine.len() {
        return Err("no head: the body's line ends where the arms join".into());
    }
    let outwards = |p: &[usize], upto: usize| p[..=upto].iter().rev().copied().collect::<Vec<_>>();
    let mut build = Builder::default();
    let torso = build.chain(sk, &spine[..=neck], Part::Torso);
    let head_chain = build.chain(sk, &spine[neck..], Part::Head);
    let arms = [(&arm0, j0), (&arm1, j1)].map(|(p, j)| outwards(p, j));
    let legs = [&foot0, &foot1].map(|p| {
        let j = p.iter().position(|&n| n == pelvis).unwrap_or(0);
        outwards(p, j)
    });
    let arm_chains = [&arms[0], &arms[1]].map(|p| build.chain(sk, p, Part::Arm));
    let leg_chains = [&legs[0], &legs[1]].map(|p| build.chain(sk, p, Part::Leg));
    let end = |p: &[usize]| tip_of(p[p.len() - 1], p[p.len().saturating_sub(2)]);
    let mut out = CurveSkeleton {
        nodes: build.nodes,
        edges: Vec::new(),
        tips: [
            end(&spine),
            end(&arms[0]),
            end(&arms[1]),
            end(&legs[0]),
            end(&legs[1]),
        ],
        torso,
        head: head_chain,
        arms: arm_chains,
        legs: leg_chains,
        skull: None,
    };
    out.rebuild_edges();
    Ok(out)
}

/// The rig's nodes, each of the paper's points once.
#[derive(Default)]
struct Builder {
    nodes: Vec<SkeletonNode>,
    index: std::collections::HashMap<usize, usize>,
}

impl Builder {
    fn chain(&mut self, sk: &PaperSkeleton, points: &[usize], part: Part) -> Chain {
        let nodes = points
            .iter()
            .map(|&i| {
                *self.index.entry(i).or_insert_with(|| {
                    self.nodes.push(SkeletonNode {
                        position: sk.points[i],
                        part,
                        radius: sk.radius[i],
                    });
                    self.nodes.len() - 1
                })
            })
            .collect();
        Chain {
            part,
            nodes,
            beyond: Vec::new(),
        }
    }
}
