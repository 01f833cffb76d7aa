//! Skeleton connection and optimisation (§4.3 connection, §4.4 refinement).
//!
//! From the named region chains: skeleton candidates outside the body are removed;
//! each branch is joined to the torso at the connection point chosen by the angle
//! rule (eqs. 3–7) with the growing search range d + kξ; nearby bifurcation points
//! are merged (Fig. 16); the joining lines are centralised with interpolation points
//! (Table 2); chains are smoothed.
//!
//! In: the regions, their named chains ([`Topology`]), the body's grid, solid and
//! depth. Out: the [`CurveSkeleton`] in the body frame. The steps of
//! [`build_skeleton`], in order:
//!
//! 1. `candidates`: each branch's skeleton candidates, those outside the body removed
//!    (the winding-number rule of §4.3) and the wide caps at its junction dropped.
//! 2. `head`: the skull's centre and the neck, where the torso line ends.
//! 3. `centralise`: the torso line, interpolation points from the pelvis to the neck,
//!    each centred in its cross-section (Table 2); `candidates`: a limb cut where it
//!    crosses to the torso line's other side.
//! 4. `head`: the head line made straight from the neck to the skull's centre.
//! 5. `connection`: each branch's connection point on the torso line (eqs. 3–7),
//!    close ones merged (bifurcation merging, Fig. 16).
//! 6. `centralise`: each branch joined by its joining line's interpolation points, its
//!    candidates centred across it and smoothed (`bridge`: an arm's connection point
//!    moved within the torso line's upper half when its joining line would leave the
//!    body); `tips`: a limb's thin end set beyond its chain, and each chain's tip on
//!    the surface.
//! 7. `regularise`: points outside the body pulled inside (§4.3), detours and copies
//!    dropped.
//! 8. `clearance` (by [`crate::skeleton::keep_inside`], with the points, once the rig
//!    has been read): a node outside the surface moves inside, an edge that leaves it
//!    bends through a node put inside.
//!
//! Once the front is known, [`settle_neck`] moves the neck line back to the spine.

mod bridge;
mod candidates;
mod centralise;
mod clearance;
mod connection;
mod head;
mod regularise;
mod tips;

pub use candidates::{inside, remove_outside};
pub use centralise::{centre_across, section_cells, section_centre};
pub use clearance::{keep_clear, PointCells, Surface};
pub use connection::connection_point;
pub use head::{settle_neck, NECK_SPINE_DEPTH};
pub use regularise::{pull_inside, pull_inside_where};
pub use tips::{chain_tip, end_and_direction, farthest_ahead, Territory};

use crate::skeleton::graph::{Chain, CurveSkeleton, Part, RegionChain, SkeletonNode, Topology};
use crate::skeleton::regions::Region;
use crate::skeleton::voxel::Grid;
use candidates::Candidates;
use connection::Junctions;
use glam::Vec3;

/// Parameters of the connection and refinement steps, in model units.
#[derive(Clone, Copy, Debug)]
pub struct RefineParams {
    /// Initial search distance d of the connection rule.
    pub search_distance: f32,
    /// Search step ξ.
    pub search_step: f32,
    /// Bifurcation points closer than this are merged.
    pub merge_distance: f32,
    /// Interpolation points m per joining line (Table 2).
    pub interpolation_points: usize,
    /// Thickness of the band used to centre an interpolation point.
    pub band: f32,
    /// Laplacian smoothing passes over each chain.
    pub smoothing: usize,
    /// How far beyond a chain's end its surface tip may lie.
    pub tip_reach: f32,
}

/// The voxel body the skeleton is built in.
pub struct Voxels<'a> {
    pub grid: &'a Grid,
    pub solid: &'a [bool],
    /// Depth of each cell (cells to the outside).
    pub depth: &'a [f32],
    /// The cells that hold points (may be empty: then no bridge is checked).
    pub surface: &'a [bool],
}

/// What the steps read: the regions and the voxel body.
struct Body<'a> {
    regions: &'a [Region],
    grid: &'a Grid,
    solid: &'a [bool],
    /// Depth of each cell (cells to the outside).
    depth: &'a [f32],
    surface: &'a [bool],
}

#[cfg(test)]
impl<'a> Body<'a> {
    /// A body without regions, for the steps' unit tests.
    fn bare(grid: &'a Grid, solid: &'a [bool], depth: &'a [f32], surface: &'a [bool]) -> Self {
        Body {
            regions: &[],
            grid,
            solid,
            depth,
            surface,
        }
    }
}

/// Builds the optimised curve skeleton from the named region chains.
pub fn build_skeleton(
    regions: &[Region],
    topo: &Topology,
    voxels: &Voxels,
    params: &RefineParams,
) -> CurveSkeleton {
    let (grid, solid) = (voxels.grid, voxels.solid);
    let body = Body {
        regions,
        grid,
        solid,
        depth: voxels.depth,
        surface: voxels.surface,
    };
    let chains: [&RegionChain; 5] = [
        &topo.head,
        &topo.arms[0],
        &topo.arms[1],
        &topo.legs[0],
        &topo.legs[1],
    ];
    let (mut branches, head_regions) = candidates::branch_candidates(&body, &chains);

    // The torso line (the main part "M"): interpolation points from the pelvis (the
    // region where the legs part, moved up a layer) to the neck (the head branch's
    // first clean point), each centred in the torso's cross-section (Table 2).
    let pelvis = regions[topo.torso.regions[0]].centre;
    let skull = head::skull_centre(&body, head_regions);
    let neck = head::place_neck(&body, params, pelvis, skull, &mut branches[0]);
    let (torso, torso_radius) = centralise::torso_line(&body, params, &topo.torso, pelvis, neck);
    candidates::cut_crossings(&mut branches[1..], &torso, torso_radius);
    let mut nodes: Vec<SkeletonNode> = torso
        .iter()
        .map(|p| SkeletonNode {
            position: *p,
            part: Part::Torso,
            radius: torso_radius,
        })
        .collect();
    let straight_head = head::straighten_head(&mut branches[0], skull);

    let junctions = connection::junctions(&branches, &torso, params);
    let owners = regularise::Owners::new(&body, &chains);
    let (joined, skull_node) = join_branches(
        &body,
        &owners,
        params,
        &mut nodes,
        &branches,
        (&torso, &junctions),
        straight_head,
    );
    let mut sk = assemble(
        &body,
        params,
        nodes,
        joined,
        junctions.torso_chain(),
        skull_node,
    );
    regularise::regularise(&mut sk, &body, &owners);
    sk.rebuild_edges();
    sk
}

/// Joins each branch to the torso line: its chain starts at its junction's torso node,
/// runs along the joining line to the branch's own connection point, then along its
/// candidates, each centred across the branch (Table 2) and smoothed. A limb's thin
/// end goes beyond its chain. Also the node of the skull's centre, when the head line
/// is straight.
fn join_branches(
    body: &Body,
    owners: &regularise::Owners,
    params: &RefineParams,
    nodes: &mut Vec<SkeletonNode>,
    branches: &[Candidates],
    (torso, junctions): (&[Vec3], &Junctions),
    straight_head: bool,
) -> (Vec<Chain>, Option<usize>) {
    let mut chains: Vec<Chain> = Vec::new();
    let mut skull_node = None;
    for (k, b) in branches.iter().enumerate() {
        let straight = k == 0 && straight_head;
        // Interpolation points between the main connection point and the branch's
        // connection point, each moved to its cross-section's centre (Table 2); an
        // arm's moved along the torso line when its line would leave the body.
        let arm = (1..=2).contains(&k);
        let join = if arm {
            let ends = (junctions.torso_range(), junctions.start(k));
            bridge::arm_join(body, params, (owners, k as u8 + 1), torso, ends, b)
        } else {
            let start = junctions.start(k);
            centralise::joining_line(body, params, torso[start], b, arm, straight).map(
                |(line, radius)| bridge::Join {
                    start,
                    line,
                    radius,
                },
            )
        };
        let start = join.as_ref().map_or(junctions.start(k), |j| j.start);
        let mut chain = vec![start];
        if let Some(bridge::Join { line, radius, .. }) = join {
            for position in line {
                chain.push(nodes.len());
                nodes.push(SkeletonNode {
                    position,
                    part: b.part,
                    radius,
                });
            }
        }
        if straight && !b.points.is_empty() {
            skull_node = Some(nodes.len());
        }
        let mut line = centre_across(body.grid, body.solid, &b.points, &b.radii, params.band);
        centralise::smooth(&mut line, params.smoothing);
        let mut radii = b.radii.clone();
        if straight {
            head::straight_to_crown(body, torso[start], &mut line, &mut radii);
        }
        let beyond = if k > 0 {
            tips::split_thin_end(body, params, &mut line)
        } else {
            Vec::new()
        };
        for (pp, rr) in line.iter().zip(&radii) {
            chain.push(nodes.len());
            nodes.push(SkeletonNode {
                position: *pp,
                part: b.part,
                radius: *rr,
            });
        }
        chains.push(Chain {
            part: b.part,
            nodes: chain,
            beyond,
        });
    }
    (chains, skull_node)
}

/// The skeleton from its nodes, the torso chain and the branches' chains (head, arms,
/// legs in that order), each branch with its tip on the surface.
fn assemble(
    body: &Body,
    params: &RefineParams,
    nodes: Vec<SkeletonNode>,
    chains: Vec<Chain>,
    torso: Vec<usize>,
    skull: Option<usize>,
) -> CurveSkeleton {
    let mut it = chains.into_iter();
    let mut next = || {
        it.next().unwrap_or(Chain {
            part: Part::Torso,
            nodes: vec![],
            beyond: vec![],
        })
    };
    let head = next();
    let arm0 = next();
    let arm1 = next();
    let leg0 = next();
    let leg1 = next();
    let branches = [&head, &arm0, &arm1, &leg0, &leg1];
    let on_head = tips::hands_on_head(
        &head.course(&nodes),
        [&arm0.course(&nodes), &arm1.course(&nodes)],
        params.tip_reach,
    );
    let tip = |k: usize| {
        let others: &[Vec3] = if k == 0 { &on_head } else { &[] };
        tips::tip_of(body, params, &nodes, branches[k], others)
    };
    let tips = [tip(0), tip(1), tip(2), tip(3), tip(4)];
    CurveSkeleton {
        tips,
        skull,
        nodes,
        edges: Vec::new(),
        torso: Chain {
            part: Part::Torso,
            nodes: torso,
            beyond: vec![],
        },
        head,
        arms: [arm0, arm1],
        legs: [leg0, leg1],
    }
}
