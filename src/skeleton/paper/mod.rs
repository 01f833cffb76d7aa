//! The paper's method as written (`--slicing horizontal`), beside slicerig's own
//! geodesic slicing: points in, the paper's curve skeleton out, named for the rig. One
//! module per step of the paper, in its order:
//!
//! 1. [`normalise`] (§4.1, eq. 1): PCA main trend, the model rotated upright.
//! 2. [`slices`] (§4.2, eq. 2, Fig. 5, 7): horizontal slices of thickness h, each
//!    projected and split into regions by grid growth (grid size μ), L1-median
//!    centres, areas S by strips.
//! 3. [`labels`] (§4.2, Definition 1): the reference layer, the body "M" by area, the
//!    labels spread slice by slice.
//! 4. [`winding`] (§4.3): centres outside their projection removed (winding number).
//! 5. [`connection`] (§4.3, eqs. 3–7, Fig. 11–14): points joined within a part, limbs
//!    joined to the body by the connection rule.
//! 6. [`bifurcation`] (§4.4, Fig. 16): bifurcation points merged into the highest.
//! 7. [`centralise`] (§4.4, Table 2): interpolation points on the joining lines, each
//!    moved to its band's centre.
//! 8. [`naming`]: the limbs named arms and legs by where they join, for the rig.
//!
//! Nothing of slicerig's own is added to these steps (no solid, no retries, no
//! pruning), so that where the paper fails, this fails. The rig downstream still needs
//! a body to check joints against and a front: the voxel solid is built for the
//! self-check, the front and a cloud's surface only, never for the skeleton.

pub mod bifurcation;
pub mod centralise;
pub mod connection;
pub mod labels;
pub mod naming;
pub mod normalise;
pub mod slices;
pub mod winding;

use crate::skeleton::decompose::{self, SkeletonError, SkeletonParams, SkeletonResult, Stages};
use crate::skeleton::graph::CurveSkeleton;
use crate::skeleton::normalize::{self, BodyFrame};
use crate::skeleton::readings::Reading;
use crate::skeleton::slice::{self, Slicing};
use glam::Vec3;
use labels::Labels;
use slices::ProjectedRegion;

/// The paper's skeleton: its points (region centres, then interpolation points), each
/// with its part's label, joined within parts by `edges` and to the body by
/// `connections`. Body frame.
#[derive(Clone, Debug, Default)]
pub struct PaperSkeleton {
    pub points: Vec<Vec3>,
    pub label: Vec<usize>,
    pub radius: Vec<f32>,
    /// The region each point is the centre of (none for interpolation points).
    pub region: Vec<Option<usize>>,
    pub edges: Vec<[usize; 2]>,
    pub connections: Vec<Connection>,
    /// The label of the body part "M".
    pub main: usize,
}

impl PaperSkeleton {
    /// How many limb labels ("N") hold a point.
    pub fn label_count_without_main(&self) -> usize {
        let mut l: Vec<usize> = self
            .label
            .iter()
            .copied()
            .filter(|&l| l != self.main)
            .collect();
        l.sort_unstable();
        l.dedup();
        l.len()
    }
}

/// A limb joined to the body: its connection point, the body's, and the interpolation
/// points between them (from the limb's side).
#[derive(Clone, Debug)]
pub struct Connection {
    pub label: usize,
    pub branch: usize,
    pub main: usize,
    pub line: Vec<usize>,
}

/// The paper's parameters, in model units.
#[derive(Clone, Copy, Debug)]
pub struct PaperParams {
    /// m_layerTotal (eq. 2).
    pub layers: usize,
    /// The grid size μ of grid growth and of the area strips.
    pub grid_size: f32,
    /// Interpolation points m per joining line (Table 2).
    pub interpolation_points: usize,
    /// Search distance d and step ξ of the connection rule.
    pub search_distance: f32,
    pub search_step: f32,
}

/// Every step's result, for the pictures and the comparison.
#[derive(Clone, Debug)]
pub struct Trace {
    pub frame: BodyFrame,
    pub params: PaperParams,
    /// y_min of eq. 2 and the thickness h.
    pub y_min: f32,
    pub thickness: f32,
    /// The slice of each input point.
    pub slice_of: Vec<u32>,
    pub regions: Vec<ProjectedRegion>,
    pub labels: Option<Labels>,
    /// Whether each region's centre passed the winding rule.
    pub inside: Vec<bool>,
    pub initial: PaperSkeleton,
    /// After bifurcation merging and centralisation.
    pub optimised: PaperSkeleton,
    /// The named skeleton (body frame), or why the paper's skeleton is no human's.
    pub named: Result<CurveSkeleton, String>,
    pub timings: Vec<(&'static str, f64)>,
}

impl Trace {
    /// Whether the optimised skeleton is a tree, and its number of ends.
    pub fn tree_and_ends(&self) -> (bool, usize) {
        naming::tree_and_ends(&self.optimised)
    }
}

/// Runs the paper's steps on `points` (any frame; the paper's up is the input's +y
/// side of the main trend).
pub fn trace(points: &[Vec3], params: &SkeletonParams) -> Result<Trace, SkeletonError> {
    let mut laps = crate::timing::Laps::start();
    let (_, frame) = normalise::upright(points)?;
    let local = frame.points_to_local(points);
    let (y_min, y_max) = local
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let pp = paper_params(params, y_max - y_min);
    laps.lap("paper: normalise (PCA, upright)");
    let h = slices::thickness(y_min, y_max, pp.layers);
    let slice_of = slices::slice_of_points(&local, y_min, h, pp.layers);
    let regions = slices::projected_regions(&local, &slice_of, pp.layers, y_min, h, pp.grid_size);
    laps.lap("paper: slices and regions");
    let labels = labels::label_regions(&regions, &local, pp.layers, h);
    laps.lap("paper: reference layer and labels");
    let inside = winding::inside(&regions);
    let (initial, optimised, named) = match &labels {
        Some(l) => {
            let initial = connection::initial_skeleton(
                &regions,
                l,
                &inside,
                pp.search_distance,
                pp.search_step,
            );
            let mut optimised = initial.clone();
            bifurcation::merge_bifurcations(&mut optimised);
            centralise::centralise(&mut optimised, &local, pp.interpolation_points, h);
            let tip = |end: usize, before: usize| tip_of(&optimised, &regions, &local, end, before);
            let named = naming::name_parts(&optimised, &tip);
            (initial, optimised, named)
        }
        None => (
            PaperSkeleton::default(),
            PaperSkeleton::default(),
            Err("no slice holds a region".into()),
        ),
    };
    laps.lap("paper: connection, bifurcations, centralisation");
    Ok(Trace {
        frame,
        params: pp,
        y_min,
        thickness: h,
        slice_of,
        regions,
        labels,
        inside,
        initial,
        optimised,
        named,
        timings: laps.into_vec(),
    })
}

/// The paper's parameters from the command line's: μ from `--grid-size` (metres, the
/// unit guessed from the height) or `--grid-cells`; d = h; ξ a share of the height.
fn paper_params(params: &SkeletonParams, height: f32) -> PaperParams {
    let (_, to_metres) = normalize::guess_unit(height);
    let grid_size = match params.grid_size {
        Some(mu) => mu / to_metres,
        None => height / params.grid_cells.max(1) as f32,
    };
    PaperParams {
        layers: params.layers.max(1),
        grid_size: grid_size.max(height * 1e-4),
        interpolation_points: params.interpolation_points,
        search_distance: slices::thickness(0.0, height, params.layers),
        search_step: params.search_step * height,
    }
}

/// The surface point a chain ends at: of the end point's region, the point farthest
/// from the chain's point before it (the rig measures limbs to the fingertips).
fn tip_of(
    sk: &PaperSkeleton,
    regions: &[ProjectedRegion],
    local: &[Vec3],
    end: usize,
    before: usize,
) -> Vec3 {
    let from = sk.points[before];
    sk.region[end]
        .map(|r| &regions[r].points)
        .and_then(|pts| {
            pts.iter()
                .map(|&i| local[i as usize])
                .max_by(|a, b| (*a - from).length().total_cmp(&(*b - from).length()))
        })
        .unwrap_or(sk.points[end])
}

/// The paper's skeleton of `points`, named for the rig, or why there is none (exit 2
/// upstream). The self-check runs on it as on any skeleton.
pub fn extract(points: &[Vec3], params: &SkeletonParams) -> Result<SkeletonResult, SkeletonError> {
    if points.len() < 100 {
        return Err(SkeletonError(format!(
            "only {} points; a human scan needs at least 100",
            points.len()
        )));
    }
    let mut trace = trace(points, params)?;
    let local_sk = match &trace.named {
        Ok(sk) => sk.clone(),
        Err(why) => {
            return Err(SkeletonError(format!(
                "the paper's method (--slicing horizontal) fails here: {why}"
            )))
        }
    };
    let clock = std::time::Instant::now();
    let (grid, solid, depth, extent) = decompose::voxel_body(points, &trace.frame)?;
    let layers = slice::slice(&grid, &solid, 0, Slicing::Horizontal, trace.thickness);
    let mut timings = std::mem::take(&mut trace.timings);
    timings.push(("solid for the self-check", clock.elapsed().as_secs_f64()));
    let frame = trace.frame;
    let stages = Stages {
        frame,
        pca: normalize::pca(points),
        extent,
        region_of: vec![u32::MAX; solid.len()],
        grid,
        solid,
        surface: Vec::new(),
        depth,
        layers,
        regions: Vec::new(),
        root_region: 0,
        leaves: Vec::new(),
        seams: Vec::new(),
        timings,
    };
    let mut r = finish(points, stages, local_sk);
    r.reading = Reading::default();
    r.paper = Some(Box::new(trace));
    Ok(r)
}

/// Up is the paper's vertical (the body frame's Y); the front, which the paper never
/// needs, is found as for the geodesic skeleton, for the rig's left and right.
fn finish(points: &[Vec3], stages: Stages, local_sk: CurveSkeleton) -> SkeletonResult {
    let ys = points.iter().map(|p| stages.frame.to_local(*p).y);
    let (lo, hi) = ys.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let height = hi - lo;
    let (front, confidence) = crate::skeleton::facing::facing(
        &local_sk,
        Vec3::Y,
        height,
        &stages.grid,
        &stages.solid,
        &stages.depth,
    );
    let facing = decompose::Facing {
        up: Vec3::Y,
        front,
        confidence,
        height,
    };
    decompose::into_result(stages, local_sk, facing)
}
