//! From regions to a labelled curve skeleton (§4.2 labels, §4.3 connection).
//!
//! The regions of the geodesic layers form a tree rooted at the torso's deepest
//! point. Short side branches (fingers, noise) are pruned; the five longest
//! extremities remain. The topology then names them without any assumption about the
//! input's axes: the head is the extremity nearest the root along the body, the legs
//! are the two farthest from the head along the skeleton, the arms the other two.

use crate::skeleton::regions::Region;
use glam::Vec3;

/// Body part of a skeleton node: the paper's torso "M" and limbs "N", named.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    Torso,
    Head,
    Arm,
    Leg,
}

/// A chain of region indices from the body outwards.
#[derive(Clone, Debug)]
pub struct RegionChain {
    pub part: Part,
    /// Region indices; `regions[0]` is the branch's junction with the body (for limbs
    /// and the head) or the pelvis end (for the torso).
    pub regions: Vec<usize>,
}

/// The region tree after pruning, with the five extremities named.
#[derive(Clone, Debug)]
pub struct Topology {
    pub root: usize,
    pub torso: RegionChain,
    pub head: RegionChain,
    pub arms: [RegionChain; 2],
    pub legs: [RegionChain; 2],
}

/// Why a shape is not a human: too few limbs, or none at all.
#[derive(Debug, Clone)]
pub struct NotHuman {
    pub message: String,
    /// The shape itself is not a human's (limbs that wander, no thighs, no head), as
    /// opposed to limbs that may only be fused by contact: finer grids and contact
    /// cuts are not worth trying.
    pub shapeless: bool,
}

impl NotHuman {
    fn fused(message: String) -> NotHuman {
        NotHuman {
            message,
            shapeless: false,
        }
    }
    fn shapeless(message: String) -> NotHuman {
        NotHuman {
            message,
            shapeless: true,
        }
    }
}

/// The region indices from `r` up to the tree's root (r first).
pub fn path_to_root(regions: &[Region], mut r: usize) -> Vec<usize> {
    let mut p = vec![r];
    while let Some(q) = regions[r].parent {
        p.push(q);
        r = q;
        if p.len() > regions.len() {
            break; // a cycle would be a bug; never loop forever
        }
    }
    p
}

/// The extremities of the region tree once branches shorter than `min_branch` are
/// pruned, reduced to the `keep` longest. Returns leaf regions.
pub fn extremities(regions: &[Region], root: usize, min_branch: f32, keep: usize) -> Vec<usize> {
    let n = regions.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, r) in regions.iter().enumerate() {
        if let Some(p) = r.parent {
            children[p].push(i);
        }
    }
    // reach: the largest height in each subtree (children before parents).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| regions[b].min_height.total_cmp(&regions[a].min_height));
    let mut reach: Vec<f32> = regions.iter().map(|r| r.min_height).collect();
    for &r in &order {
        if let Some(p) = regions[r].parent {
            reach[p] = reach[p].max(reach[r]);
        }
    }
    let mut alive = vec![false; n];
    // Walk down from the root, keeping children whose subtree reaches far enough.
    let mut stack = vec![root];
    alive[root] = true;
    while let Some(r) = stack.pop() {
        let base = regions[r].min_height;
        let best = children[r]
            .iter()
            .map(|&c| reach[c])
            .fold(f32::NEG_INFINITY, f32::max);
        for &c in &children[r] {
            if reach[c] - base >= min_branch || reach[c] == best {
                alive[c] = true;
                stack.push(c);
            }
        }
    }
    let live_children =
        |r: usize, alive: &[bool]| children[r].iter().filter(|&&c| alive[c]).count();
    let mut leaves: Vec<usize> = (0..n)
        .filter(|&r| alive[r] && live_children(r, &alive) == 0)
        .collect();
    // Too many: drop the extremity with the shortest branch until `keep` remain.
    while leaves.len() > keep {
        let branch_len = |leaf: usize, alive: &[bool]| {
            let mut r = leaf;
            while let Some(p) = regions[r].parent {
                if live_children(p, alive) > 1 || p == root {
                    return regions[leaf].min_height - regions[p].min_height;
                }
                r = p;
            }
            regions[leaf].min_height
        };
        let (k, &leaf) = leaves
            .iter()
            .enumerate()
            .min_by(|a, b| branch_len(*a.1, &alive).total_cmp(&branch_len(*b.1, &alive)))
            .expect("non-empty");
        // Kill the branch up to its junction.
        let mut r = leaf;
        loop {
            alive[r] = false;
            match regions[r].parent {
                Some(p) if live_children(p, &alive) == 0 && p != root => r = p,
                _ => break,
            }
        }
        leaves.remove(k);
        leaves = (0..n)
            .filter(|&r| alive[r] && live_children(r, &alive) == 0)
            .collect();
    }
    leaves
}

fn chain_length(regions: &[Region], path: &[usize]) -> f32 {
    path.windows(2)
        .map(|w| (regions[w[0]].centre - regions[w[1]].centre).length())
        .sum()
}

/// Both nodes' paths to the root, and the index in each of their lowest common
/// ancestor.
fn paths_to_lca(regions: &[Region], a: usize, b: usize) -> (Vec<usize>, Vec<usize>, usize, usize) {
    let pa = path_to_root(regions, a);
    let pb = path_to_root(regions, b);
    let (mut ia, mut ib) = (pa.len(), pb.len());
    while ia > 0 && ib > 0 && pa[ia - 1] == pb[ib - 1] {
        ia -= 1;
        ib -= 1;
    }
    let (ia, ib) = (ia.min(pa.len() - 1), ib.min(pb.len() - 1));
    (pa, pb, ia, ib)
}

/// Path from `a` to `b` through the tree (a first).
fn tree_path(regions: &[Region], a: usize, b: usize) -> Vec<usize> {
    let (pa, pb, ia, ib) = paths_to_lca(regions, a, b);
    let mut path: Vec<usize> = pa[..=ia].to_vec();
    path.extend(pb[..ib].iter().rev());
    path
}

/// Names the five extremities and cuts the tree into torso, head, arm and leg chains.
///
/// `strict` also asks the head to end wider than the hands ([`head_ends_wide`]); the
/// caller keeps a relaxed naming aside for when no strict one passes.
pub fn identify(
    regions: &[Region],
    root: usize,
    leaves: &[usize],
    strict: bool,
    up: Option<Vec3>,
) -> Result<Topology, NotHuman> {
    // One extremity or none is a blob (a sphere), not limbs in contact: contacts hide
    // a hand or a leg, never all four limbs and the head's end.
    if leaves.len() < 2 {
        return Err(NotHuman::shapeless(format!(
            "found {} extremities, a human has five (head, two hands, two feet)",
            leaves.len()
        )));
    }
    if leaves.len() < 5 {
        return Err(NotHuman::fused(format!(
            "found {} extremities, a human has five (head, two hands, two feet)",
            leaves.len()
        )));
    }
    // The head is the extremity closest to the torso's deepest point along the body
    // — the first, by that distance, whose naming passes the limb checks (a head is
    // wider than the arms, legs are wider than arms).
    let mut order: Vec<usize> = leaves.to_vec();
    order.sort_by(|a, b| regions[*a].min_height.total_cmp(&regions[*b].min_height));
    // With the body's up given (`--up`), the highest extremity is tried first: a head
    // taken at the wrong end is then named right, or refused, never kept.
    if let Some(u) = up {
        order.sort_by(|a, b| {
            regions[*b]
                .centre
                .dot(u)
                .total_cmp(&regions[*a].centre.dot(u))
        });
    }
    let mut first_error: Option<NotHuman> = None;
    let mut all_shapeless = true;
    for &head in &order {
        match name_with_head(regions, root, leaves, head, strict) {
            Ok(t) => return Ok(t),
            Err(e) => {
                all_shapeless &= e.shapeless;
                first_error.get_or_insert(e);
            }
        }
    }
    let mut e =
        first_error.unwrap_or_else(|| NotHuman::fused("no extremity can be the head".into()));
    // Shapeless only when no naming at all failed for a reason that contact explains.
    e.shapeless = all_shapeless;
    Err(e)
}

/// Names the extremities given which is the head; checks the result.
fn name_with_head(
    regions: &[Region],
    root: usize,
    leaves: &[usize],
    head: usize,
    strict: bool,
) -> Result<Topology, NotHuman> {
    let mut others: Vec<(f32, usize)> = leaves
        .iter()
        .filter(|&&l| l != head)
        .map(|&l| (chain_length(regions, &tree_path(regions, head, l)), l))
        .collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0));
    let arms = [others[0].1, others[1].1];
    let legs = [others[2].1, others[3].1];

    // Pelvis junction: where the legs meet. Neck junction: the higher of the places
    // where an arm leaves the path to the head.
    let leg_path = tree_path(regions, legs[0], legs[1]);
    let pelvis = lca(regions, legs[0], legs[1]);
    let _ = leg_path;
    let head_path = path_to_root(regions, head);
    let pos_on_head_path = |r: usize| head_path.iter().position(|&x| x == r);
    let arm_junctions = arms.map(|a| lca(regions, a, head));
    let neck = *arm_junctions
        .iter()
        .min_by_key(|&&j| pos_on_head_path(j).unwrap_or(usize::MAX))
        .expect("two arms");

    let torso = RegionChain {
        part: Part::Torso,
        regions: tree_path(regions, pelvis, neck),
    };
    let head_chain = RegionChain {
        part: Part::Head,
        regions: tree_path(regions, neck, head),
    };
    let arm_chain = |i: usize| RegionChain {
        part: Part::Arm,
        regions: tree_path(regions, arm_junctions[i], arms[i]),
    };
    let leg_chain = |i: usize| RegionChain {
        part: Part::Leg,
        regions: tree_path(regions, pelvis, legs[i]),
    };
    let topo = Topology {
        root,
        torso,
        head: head_chain,
        arms: [arm_chain(0), arm_chain(1)],
        legs: [leg_chain(0), leg_chain(1)],
    };
    check_limbs(regions, &topo)?;
    if strict {
        head_ends_wide(regions, &topo)?;
    }
    Ok(topo)
}

/// The head's branch ends in the skull, much wider than a hand: the median radius of
/// its last third at least 1.3 times the arms'. The margin is thin where hands touch
/// (on the first slicing of the dev inputs and their noisy and sparse variants, right
/// namings go down to 1.19, a raised hand named as the head to 1.14); a right naming
/// refused here is still kept aside by `skeleton::extract`, and the finer slicings
/// usually pass. Net effect measured: noisy and sparse `one_arm_up` scans' worst joint
/// 10–48 % → 2–8 %, a sparse `male_arms_forward` 1.49 → 1.74 % mean.
pub fn head_ends_wide(regions: &[Region], topo: &Topology) -> Result<(), NotHuman> {
    let end_radius = |c: &RegionChain| {
        let tail = &c.regions[c.regions.len() * 2 / 3..];
        let mut r: Vec<f32> = tail.iter().map(|&i| regions[i].radius()).collect();
        r.sort_by(f32::total_cmp);
        r.get(r.len() / 2).copied().unwrap_or(0.0)
    };
    let head = end_radius(&topo.head);
    let hand = end_radius(&topo.arms[0]).max(end_radius(&topo.arms[1]));
    if head < 1.3 * hand {
        return Err(NotHuman::fused(format!(
            "the head's end is no wider than a hand's ({head:.3} and {hand:.3}): a hand taken for the head"
        )));
    }
    Ok(())
}

/// Checks that the named chains look like a human's: arms and legs are long and thin
/// beside the torso. A sphere, a box or a blob can yield five extremities, but not
/// limbs.
pub fn check_limbs(regions: &[Region], topo: &Topology) -> Result<(), NotHuman> {
    let median_radius = |c: &RegionChain| {
        let mut r: Vec<f32> = c.regions.iter().map(|&i| regions[i].radius()).collect();
        r.sort_by(f32::total_cmp);
        r.get(r.len() / 2).copied().unwrap_or(0.0)
    };
    let torso = median_radius(&topo.torso).max(median_radius(&topo.head));
    let arm = median_radius(&topo.arms[0]).max(median_radius(&topo.arms[1]));
    let leg = 0.5 * (median_radius(&topo.legs[0]) + median_radius(&topo.legs[1]));
    let head = median_radius(&topo.head);
    if head < arm || leg < arm {
        return Err(NotHuman::fused(format!(
            "no human limb structure: the extremities' widths (head {head:.3}, arms {arm:.3}, legs {leg:.3}) do not fit a human's"
        )));
    }
    // Legs meet the torso well below where the arms and the head do; a blob's
    // "limbs" all leave from one place.
    let torso_len = chain_length(regions, &topo.torso.regions);
    let leg_len = 0.5
        * (chain_length(regions, &topo.legs[0].regions)
            + chain_length(regions, &topo.legs[1].regions));
    if torso_len < 0.2 * leg_len {
        return Err(NotHuman::shapeless(format!(
            "no human limb structure: no torso between the legs and the arms (it is {:.0} % of a leg's length)",
            100.0 * torso_len / leg_len.max(f32::MIN_POSITIVE)
        )));
    }
    // Thighs and a head are far wider than the corners of a box: legs at least 30 %
    // of the torso's width, the head 15 % (humans: 37 % and 25 % at the least, on the
    // dev scans torn, turned or whole; a filled cube: 27 % and 8 %).
    if leg < 0.3 * torso || head < 0.15 * torso {
        return Err(NotHuman::shapeless(format!(
            "no human limb structure: the legs are {:.0} % and the head {:.0} % as wide as the torso",
            100.0 * leg / torso.max(f32::MIN_POSITIVE),
            100.0 * head / torso.max(f32::MIN_POSITIVE)
        )));
    }
    // A limb is a tube that runs from its junction to its end: its chain at most 2.5
    // times as long as the straight line (a fully bent elbow gives 1.4; the chains of
    // a shapeless cloud wander).
    for c in topo.arms.iter().chain(&topo.legs) {
        let (Some(&a), Some(&b)) = (c.regions.first(), c.regions.last()) else {
            continue;
        };
        let straight = (regions[a].centre - regions[b].centre).length();
        let len = chain_length(regions, &c.regions);
        if len > 2.5 * straight {
            return Err(NotHuman::shapeless(format!(
                "no human limb structure: a limb wanders ({:.1} times longer than from its start to its end)",
                len / straight.max(f32::MIN_POSITIVE)
            )));
        }
    }
    for (what, c) in [
        ("arm", &topo.arms[0]),
        ("arm", &topo.arms[1]),
        ("leg", &topo.legs[0]),
        ("leg", &topo.legs[1]),
    ] {
        let len = chain_length(regions, &c.regions);
        let rad = median_radius(c);
        if len < 3.0 * rad || rad > 1.2 * torso {
            return Err(NotHuman::shapeless(format!(
                "no human limb structure: an {what} is {:.0} % as wide as the torso and {:.1} times as long as it is wide",
                100.0 * rad / torso.max(f32::MIN_POSITIVE),
                len / rad.max(f32::MIN_POSITIVE)
            )));
        }
    }
    Ok(())
}

fn lca(regions: &[Region], a: usize, b: usize) -> usize {
    let (pa, _, ia, _) = paths_to_lca(regions, a, b);
    pa[ia]
}

/// A point of the curve skeleton.
#[derive(Clone, Debug)]
pub struct SkeletonNode {
    pub position: Vec3,
    pub part: Part,
    /// Local radius of the body around the node (from the region's area).
    pub radius: f32,
}

/// A chain of node indices from the body outwards.
#[derive(Clone, Debug)]
pub struct Chain {
    pub part: Part,
    pub nodes: Vec<usize>,
    /// Points past the last node, in fingers and toes: too thin to hold a skeleton
    /// node inside the body, kept so that the limb keeps its length.
    pub beyond: Vec<Vec3>,
}

impl Chain {
    /// The chain's course over `nodes`: its nodes' positions, then the points beyond.
    pub fn course(&self, nodes: &[SkeletonNode]) -> Vec<Vec3> {
        self.nodes
            .iter()
            .map(|&i| nodes[i].position)
            .chain(self.beyond.iter().copied())
            .collect()
    }
}

/// The curve skeleton: a tree of nodes, cut into the six chains of a human.
#[derive(Clone, Debug)]
pub struct CurveSkeleton {
    pub nodes: Vec<SkeletonNode>,
    pub edges: Vec<[usize; 2]>,
    /// torso (pelvis → neck), head (neck → top), arms (shoulder → hand), legs (pelvis → foot).
    pub torso: Chain,
    pub head: Chain,
    pub arms: [Chain; 2],
    pub legs: [Chain; 2],
    /// The body's surface at the end of each branch — head top, fingertips, toe tips —
    /// in the order head, arms[0], arms[1], legs[0], legs[1]. Not skeleton nodes: they
    /// lie on the surface, not inside.
    pub tips: [Vec3; 5],
    /// The head chain's node at the skull's centre, where the straight head line
    /// from the neck ends (none when the head had no thick core).
    pub skull: Option<usize>,
}

impl CurveSkeleton {
    pub fn degree(&self) -> Vec<usize> {
        let mut d = vec![0; self.nodes.len()];
        for e in &self.edges {
            d[e[0]] += 1;
            d[e[1]] += 1;
        }
        d
    }
    pub fn chains(&self) -> [&Chain; 6] {
        [
            &self.torso,
            &self.head,
            &self.arms[0],
            &self.arms[1],
            &self.legs[0],
            &self.legs[1],
        ]
    }
    /// Length of a chain from its first node to `tip`, through its points beyond.
    pub fn chain_length(&self, c: &Chain, tip: Vec3) -> f32 {
        self.course_to_tip(c, tip)
            .windows(2)
            .map(|w| (w[1] - w[0]).length())
            .sum()
    }
    /// Each arm's length, shoulder to fingertip.
    pub fn arm_lengths(&self) -> [f32; 2] {
        [0, 1].map(|i| self.chain_length(&self.arms[i], self.tips[1 + i]))
    }
    /// The arm (`arm`) or leg chain whose surface tip lies nearest `p` (the first on a
    /// tie): the limb a hand or foot joint belongs to.
    pub fn limb_ending_nearest(&self, arm: bool, p: Vec3) -> &Chain {
        let (chains, tips) = if arm {
            (&self.arms, [self.tips[1], self.tips[2]])
        } else {
            (&self.legs, [self.tips[3], self.tips[4]])
        };
        &chains[usize::from((tips[1] - p).length() < (tips[0] - p).length())]
    }
    /// Where the skull's node lies in the head chain: the straight head line is
    /// `head.nodes[..=k]`.
    pub fn skull_in_head(&self) -> Option<usize> {
        let skull = self.skull?;
        self.head.nodes.iter().position(|&i| i == skull)
    }
    /// The chain's course: its nodes, then the points beyond them.
    pub fn chain_points(&self, c: &Chain) -> Vec<Vec3> {
        c.course(&self.nodes)
    }
    /// The chain's course ([`Self::chain_points`]) with its surface `tip` last.
    pub fn course_to_tip(&self, c: &Chain, tip: Vec3) -> Vec<Vec3> {
        let mut pts = self.chain_points(c);
        pts.push(tip);
        pts
    }
    /// Rebuilds the edge list from the chains (consecutive nodes are joined).
    pub fn rebuild_edges(&mut self) {
        let mut edges: Vec<[usize; 2]> = Vec::new();
        for c in self.chains() {
            for w in c.nodes.windows(2) {
                let e = [w[0].min(w[1]), w[0].max(w[1])];
                if w[0] != w[1] && !edges.contains(&e) {
                    edges.push(e);
                }
            }
        }
        self.edges = edges;
    }
    /// Number of ends (degree-1 nodes).
    pub fn end_count(&self) -> usize {
        self.degree().iter().filter(|&&d| d == 1).count()
    }
    /// True when the node graph is a tree (connected, |E| = |V| − 1 over used nodes).
    pub fn is_tree(&self) -> bool {
        let used: Vec<bool> = self.degree().iter().map(|&d| d > 0).collect();
        let nv = used.iter().filter(|&&u| u).count();
        if nv == 0 || self.edges.len() + 1 != nv {
            return false;
        }
        let mut sets = crate::geometry::DisjointSets::new(self.nodes.len());
        for e in &self.edges {
            sets.union(e[0], e[1]);
        }
        let roots: std::collections::HashSet<usize> = (0..self.nodes.len())
            .filter(|&i| used[i])
            .map(|i| sets.find(i))
            .collect();
        roots.len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of regions of the given radii (areas of discs), each the parent's child.
    fn chain(regions: &mut Vec<Region>, part: Part, radii: &[f32]) -> RegionChain {
        let mut ids = Vec::new();
        for &r in radii {
            let parent = regions.len().checked_sub(1);
            regions.push(Region {
                layer: regions.len() as u32,
                cells: vec![],
                centre: Vec3::ZERO,
                area: std::f32::consts::PI * r * r,
                min_height: 0.0,
                entry_cell: 0,
                parent,
            });
            ids.push(regions.len() - 1);
        }
        RegionChain { part, regions: ids }
    }

    fn topology(head_end: f32) -> (Vec<Region>, Topology) {
        let mut regions = Vec::new();
        let torso = chain(&mut regions, Part::Torso, &[0.15; 6]);
        // A neck, then the head's end; arms thin to 0.04 at the hands.
        let head = chain(
            &mut regions,
            Part::Head,
            &[0.06, 0.06, 0.09, head_end, head_end, head_end],
        );
        let arm = [0.06, 0.05, 0.05, 0.04, 0.04, 0.04];
        let arms = [
            chain(&mut regions, Part::Arm, &arm),
            chain(&mut regions, Part::Arm, &arm),
        ];
        let leg = [0.09; 6];
        let legs = [
            chain(&mut regions, Part::Leg, &leg),
            chain(&mut regions, Part::Leg, &leg),
        ];
        let topo = Topology {
            root: 0,
            torso,
            head,
            arms,
            legs,
        };
        (regions, topo)
    }

    #[test]
    fn a_head_ends_wider_than_the_hands() {
        let (regions, topo) = topology(0.08);
        assert!(head_ends_wide(&regions, &topo).is_ok());
        // A raised hand taken for the head: it ends as thin as the other hand.
        let (regions, topo) = topology(0.045);
        let e = head_ends_wide(&regions, &topo).unwrap_err();
        assert!(
            !e.shapeless,
            "a fused naming, worth another try: {}",
            e.message
        );
    }

    #[test]
    fn one_extremity_is_refused_at_once_and_four_are_worth_a_retry() {
        let (regions, topo) = topology(0.08);
        let one = identify(&regions, 0, &[topo.head.regions[5]], true, None).unwrap_err();
        assert!(one.shapeless, "{}", one.message);
        let ends: Vec<usize> = [&topo.head, &topo.arms[0], &topo.legs[0], &topo.legs[1]]
            .iter()
            .map(|c| c.regions[5])
            .collect();
        let four = identify(&regions, 0, &ends, true, None).unwrap_err();
        assert!(!four.shapeless, "{}", four.message);
    }

    #[test]
    fn a_chain_is_measured_through_its_points_beyond_once() {
        let mut sk = crate::rig::stick::stick_skeleton(&crate::rig::stick::FREE_ARM);
        let arm = sk.arms[0].clone();
        let tip = sk.tips[1];
        let before = sk.chain_length(&arm, tip);
        // Two finger points beyond the hand, in line with the tip: the course grows by
        // what they add, not by a second pass over them.
        let end = sk.chain_points(&arm).last().copied().unwrap_or(Vec3::ZERO);
        let ahead = (tip - end).normalize_or_zero();
        let mut fingers = arm.clone();
        fingers.beyond = vec![end + ahead * 0.01, end + ahead * 0.02];
        sk.arms[0] = fingers.clone();
        let after = sk.chain_length(&fingers, tip);
        assert!((after - before).abs() < 1e-4, "{before} -> {after}");
    }
}
