//! The conductor of the curve-skeleton stage: points in, a named curve skeleton in the
//! input's frame out. Each step is a module of its own; this file only wires them (the
//! order is in [`crate::skeleton`]).

use crate::skeleton::contact;
use crate::skeleton::facing::facing;
use crate::skeleton::graph::{self, CurveSkeleton};
use crate::skeleton::grooves;
use crate::skeleton::limb_loop;
use crate::skeleton::normalize::{self, BodyFrame, Pca};
use crate::skeleton::readings::Reading;
use crate::skeleton::refine::{self, RefineParams};
use crate::skeleton::regions::{self, Region};
use crate::skeleton::seams::{self, Seam};
use crate::skeleton::slice::{self, Layers, Slicing};
use crate::skeleton::voxel::{self, Grid};
use glam::Vec3;

/// User-facing parameters; every default works across poses and bodies.
#[derive(Clone, Copy, Debug)]
pub struct SkeletonParams {
    /// m_layerTotal of eq. 2: layers across the main trend's extent.
    pub layers: usize,
    /// Grid cells across the main trend's extent (the grid size μ = extent / cells).
    pub grid_cells: usize,
    /// Search step ξ of the connection rule, as a fraction of the extent.
    pub search_step: f32,
    /// Interpolation points per joining line (Table 2).
    pub interpolation_points: usize,
    /// The body's up in the input frame, when the user knows it: the head is then
    /// looked for at the top.
    pub up: Option<Vec3>,
    /// Most points the skeleton is read from: a bigger cloud is subsampled for it (the
    /// skin weights still cover every point).
    pub max_points: usize,
    /// What the layers are level sets of: slicerig's geodesic distance (the default) or
    /// the paper's height along the main trend ([`crate::skeleton::paper`]).
    pub slicing: Slicing,
    /// The paper's grid size μ in metres (`--grid-size`, horizontal slicing only); when
    /// none, μ = extent / `grid_cells`.
    pub grid_size: Option<f32>,
}

impl Default for SkeletonParams {
    fn default() -> Self {
        SkeletonParams {
            layers: 64,
            grid_cells: 128,
            search_step: 0.01,
            interpolation_points: 7,
            up: None,
            max_points: 300_000,
            slicing: Slicing::Geodesic,
            grid_size: None,
        }
    }
}

/// The decomposition stages (§4.1–4.2): frame, grid, layers, regions, extremities.
#[derive(Clone)]
pub struct Stages {
    pub frame: BodyFrame,
    pub pca: Pca,
    /// Extent of the oriented bounding box's longest side.
    pub extent: f32,
    pub grid: Grid,
    pub solid: Vec<bool>,
    /// The cells that hold points (specks dropped): what the body's outside is seen
    /// against ([`voxel::open_directions`]). Empty when a mode does not keep it.
    pub surface: Vec<bool>,
    /// Depth of each cell of the full body (cells to the outside).
    pub depth: Vec<f32>,
    pub layers: Layers,
    pub regions: Vec<Region>,
    pub region_of: Vec<u32>,
    pub root_region: usize,
    /// Leaf regions after pruning: the extremities.
    pub leaves: Vec<usize>,
    /// The surface's seams the solid was cut along ([`crate::skeleton::seams`]), input frame;
    /// empty when there were none or the cut would have severed a part.
    pub seams: Vec<Seam>,
    /// Seconds spent in each stage, in order.
    pub timings: Vec<(&'static str, f64)>,
}

/// Everything the stages produced, for the rig, the debug pictures and the tests.
#[derive(Clone)]
pub struct SkeletonResult {
    pub stages: Stages,
    /// The skeleton in the body frame (local coordinates).
    pub local: CurveSkeleton,
    /// The skeleton in the input's frame.
    pub skeleton: CurveSkeleton,
    /// Detected up and front, unit vectors in the input frame.
    pub up: Vec3,
    pub front: Vec3,
    /// How sure the front is: 0 (a guess) to 1 (all cues agree strongly).
    pub front_confidence: f32,
    /// Standing height along `up`, in input units.
    pub height: f32,
    pub unit: &'static str,
    pub to_metres: f32,
    /// Which reading of the scan gave this skeleton.
    pub reading: Reading,
    /// The paper's steps, when the skeleton is the paper's (`--slicing horizontal`).
    pub paper: Option<Box<crate::skeleton::paper::Trace>>,
}

/// Why no skeleton could be made.
#[derive(Debug, Clone)]
pub struct SkeletonError(pub String);

/// PCA with each axis' sign fixed by the third moment, so a rotated copy of the same
/// body gets the same body frame.
fn oriented_pca(points: &[Vec3]) -> Pca {
    let mut p = normalize::pca(points);
    let m = p.mean.as_dvec3();
    for k in 0..2 {
        let a = p.axes[k].as_dvec3();
        let skew: f64 = points
            .iter()
            .map(|q| (q.as_dvec3() - m).dot(a).powi(3))
            .sum();
        if skew < 0.0 {
            p.axes[k] = -p.axes[k];
        }
    }
    p.axes[2] = p.axes[0].cross(p.axes[1]).normalize_or(p.axes[2]);
    p
}

/// Normalisation, grid, layers and regions: everything up to the extremities.
pub fn decompose(
    points: &[Vec3],
    seams: &[Seam],
    params: &SkeletonParams,
) -> Result<Stages, SkeletonError> {
    decompose_peeled(points, seams, params, 0.0)
}

/// [`decompose`] with the body's outer `peel` cells removed before slicing.
pub(crate) fn decompose_peeled(
    points: &[Vec3],
    seams: &[Seam],
    params: &SkeletonParams,
    peel: f32,
) -> Result<Stages, SkeletonError> {
    if points.len() < 100 {
        return Err(SkeletonError(format!(
            "only {} points; a human scan needs at least 100",
            points.len()
        )));
    }
    let mut laps = crate::timing::Laps::start();
    let Normalised {
        pca,
        frame,
        local,
        lo,
        hi,
        extent,
    } = normalise(points)?;
    laps.lap("normalize (PCA, frame)");
    let Voxels {
        grid,
        body: SolidBody { seams, surface, .. },
        depth,
    } = voxelise(&local, (lo, hi, extent), &frame, seams, params, &mut laps)?;
    let thickness = slice::layer_thickness(extent, params.layers).max(grid.size * 1.8);
    let core: Vec<bool> = depth.iter().map(|&d| d > peel).collect();
    let solid = if peel > 0.0 {
        voxel::keep_large_components(&grid, &core, 1.0)
    } else {
        core
    };
    let sliced = slice_solid(&grid, &solid, &depth, thickness, extent)?;
    laps.lap("layers and regions");
    let Sliced {
        layers,
        regions,
        region_of,
        root_region,
        leaves,
    } = sliced;
    Ok(Stages {
        frame,
        pca,
        extent,
        grid,
        solid,
        surface,
        depth,
        layers,
        regions,
        region_of,
        root_region,
        leaves,
        seams,
        timings: laps.into_vec(),
    })
}

/// How alike the two hands' directions must be for their seams to be crossed (cos 45°).
const SAME_WAY: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// Hands that overlap (arms held forward, one hand over the other) meet along seams,
/// and the cut takes the overlap out of the solid: the hands' tips, grown through the
/// cut solid, stop where the overlap starts. They grow through the cells of the seams
/// between the two hands too — a seam whose two sides lie nearest the two arms' chains,
/// each ahead of its arm's end; a hand on a thigh meets it along a seam as well, and its
/// tip must not run on into the thigh.
fn hand_tips_across_seams(sk: &mut CurveSkeleton, stages: &Stages, tip_reach: f32) {
    if stages.seams.is_empty() {
        return;
    }
    let chains: Vec<Vec<Vec3>> = sk.chains().iter().map(|c| sk.chain_points(c)).collect();
    // The chain (index into `chains`: 2 and 3 are the arms) nearest p.
    let nearest = |p: Vec3| {
        chains
            .iter()
            .enumerate()
            .map(|(k, pts)| {
                let d = pts
                    .iter()
                    .map(|q| q.distance_squared(p))
                    .fold(f32::INFINITY, f32::min);
                (k, d)
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(k, _)| k)
    };
    // Each hand's end and the way its tip grows (as `refine::chain_tip` reads them).
    let (Some(e0), Some(e1)) = (
        refine::end_and_direction(&chains[2], sk.arms[0].part),
        refine::end_and_direction(&chains[3], sk.arms[1].part),
    ) else {
        return;
    };
    // Overlapping hands point the same way; forearms crossed over each other point
    // apart, and their hands lie on the other arm.
    if e0.1.dot(e1.1) < SAME_WAY {
        return;
    }
    // Ahead of an arm's end: crossed forearms meet along a seam behind the hands, and a
    // tip grown across it would run on into the other arm.
    let slack = stages.grid.size;
    let ahead = [e0, e1].map(|(end, dir)| move |p: Vec3| (p - end).dot(dir) >= -slack);
    let between: Vec<Seam> = seams_to_local(&stages.frame, &stages.seams)
        .into_iter()
        .filter(|s| match (nearest(s.a), nearest(s.b)) {
            (Some(2), Some(3)) => ahead[0](s.a) && ahead[1](s.b),
            (Some(3), Some(2)) => ahead[1](s.a) && ahead[0](s.b),
            _ => false,
        })
        .collect();
    if between.is_empty() {
        return;
    }
    let mut depth = stages.depth.clone();
    for i in seams::seam_cells(&stages.grid, &between) {
        depth[i] = depth[i].max(1.0);
    }
    for a in 0..2 {
        sk.tips[1 + a] =
            refine::chain_tip(&stages.grid, &depth, tip_reach, &sk.nodes, &sk.arms[a], &[]);
    }
}

/// Seams given in the input's frame, in the body frame.
fn seams_to_local(frame: &BodyFrame, seams: &[Seam]) -> Vec<Seam> {
    seams
        .iter()
        .map(|s| Seam {
            a: frame.to_local(s.a),
            b: frame.to_local(s.b),
            ..*s
        })
        .collect()
}

/// The cloud normalised (§4.1): its PCA, the body frame, the points in that frame and
/// their oriented bounding box.
struct Normalised {
    pca: Pca,
    frame: BodyFrame,
    local: Vec<Vec3>,
    lo: Vec3,
    hi: Vec3,
    /// The box's longest side.
    extent: f32,
}

/// The body frame of the points, refused when the points are no body (a line, a
/// plane) or their extent cannot be measured in f32 grids.
fn normalise(points: &[Vec3]) -> Result<Normalised, SkeletonError> {
    let pca = oriented_pca(points);
    let [l1, l2, l3] = pca.eigenvalues;
    if l1.is_nan() || l1 <= 0.0 || l2 < l1 * 1e-4 {
        return Err(SkeletonError(
            "the points lie on a line, not on a body".into(),
        ));
    }
    if l3 < l1 * 1e-5 {
        return Err(SkeletonError(
            "the points lie on a plane, not on a body".into(),
        ));
    }
    let frame = BodyFrame::from_pca(&pca);
    let local = frame.points_to_local(points);
    let (lo, hi) = normalize::oriented_bounds(&local);
    let extent = (hi - lo).max_element();
    // f32 grids need room: coordinates within ±1e30 (no scanner's unit comes close) and
    // an extent that a grid cell can still divide.
    let span = lo.abs().max(hi.abs()).max_element();
    if !(extent.is_finite() && span.is_finite() && span < 1e30) {
        return Err(SkeletonError(
            "the coordinates are too large to measure (their extent overflows)".into(),
        ));
    }
    if extent < 1e-30 || extent < span * 1e-6 {
        return Err(SkeletonError(
            "the points span too small a region to measure at their coordinates' precision".into(),
        ));
    }
    Ok(Normalised {
        pca,
        frame,
        local,
        lo,
        hi,
        extent,
    })
}

/// The grid over the box and the cells the points occupy. Grid: μ from the extent,
/// coarsened where the cloud is too sparse to close the surface.
fn occupancy_grid(
    local: &[Vec3],
    lo: Vec3,
    hi: Vec3,
    extent: f32,
    params: &SkeletonParams,
) -> (Grid, Vec<bool>) {
    let mut size = extent / params.grid_cells.max(16) as f32;
    let mut grid = Grid::covering(lo, hi, size);
    let mut occ = voxel::occupancy(&grid, local);
    let filled = occ.iter().filter(|&&o| o).count().max(1);
    let per_cell = local.len() as f32 / filled as f32;
    if per_cell < 3.0 {
        // Coarser cells until the surface closes (at most 24 across the extent).
        size = (size * (3.0 / per_cell).sqrt()).min(extent / 24.0);
        grid = Grid::covering(lo, hi, size);
        occ = voxel::occupancy(&grid, local);
    }
    (grid, occ)
}

/// The voxel body.
struct SolidBody {
    /// The surface's cells, specks dropped.
    surface: Vec<bool>,
    solid: Vec<bool>,
    /// The seams the solid was cut along (input frame).
    seams: Vec<Seam>,
}

/// The surface without specks, and the solid body inside it: gaps bridged, one body
/// kept (a second of similar size is refused), cut along the seams when that severs no
/// part.
fn solid_body(
    grid: &Grid,
    occ: &[bool],
    extent: f32,
    frame: &BodyFrame,
    seams: &[Seam],
) -> Result<SolidBody, SkeletonError> {
    // Outliers and specks: drop surface components far smaller than the body (a
    // foot torn off by a hole in the scan is not a speck: it is bridged back below).
    let surface = voxel::keep_large_components(grid, occ, 0.003);
    let solid = voxel::solid_fill(grid, &surface, 5);
    // The bridged body is rebuilt from its labels below, keeping the largest part.
    // Pieces torn off by a hole or a missing band (a hand below a belly band) are joined
    // back across gaps of up to 5.5 % of the extent (7 cells at the default grid).
    let max_gap = (0.055 * extent / grid.size).ceil() as usize;
    let (_, label, component_sizes) = voxel::bridge_gaps_labelled(grid, &solid, max_gap, 0.003);
    // One person per scan: a second body of similar size is refused, not ignored.
    let mut sizes = component_sizes.clone();
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    if sizes.len() > 1 && sizes[1] * 2 >= sizes[0] {
        let n = sizes.iter().filter(|&&s| s * 2 >= sizes[0]).count();
        return Err(SkeletonError(format!(
            "found {n} separate bodies of similar size; slicerig rigs one person per scan"
        )));
    }
    let solid = voxel::keep_large_labels(&label, &component_sizes, 1.0);
    let (solid, seams) = cut_seams(grid, solid, frame, seams);
    Ok(SolidBody {
        surface,
        solid,
        seams,
    })
}

/// A body whose surface did not close (too sparse, or torn open) fills only a part
/// of what the points span: refused.
fn check_closed(grid: &Grid, surface: &[bool], solid: &[bool]) -> Result<(), SkeletonError> {
    let span = |set: &[bool]| {
        let ys = set
            .iter()
            .enumerate()
            .filter(|(_, v)| **v)
            .map(|(i, _)| grid.cell(i).y);
        let (lo_y, hi_y) = ys.fold((i32::MAX, i32::MIN), |(a, b), y| (a.min(y), b.max(y)));
        if hi_y < lo_y {
            0.0
        } else {
            (hi_y - lo_y + 1) as f32
        }
    };
    if span(solid) < 0.7 * span(surface) {
        return Err(SkeletonError(format!(
            "the surface does not close into a body: the solid fills {:.0} % of the points' length (too sparse or torn open)",
            100.0 * span(solid) / span(surface).max(1.0)
        )));
    }
    Ok(())
}

/// The voxel body of `points` in `frame`, on the default grid: grid, solid, depth and
/// the extent. The paper's horizontal mode builds its skeleton without it; its rig's
/// self-check, front and surface are measured on it.
pub(crate) fn voxel_body(
    points: &[Vec3],
    frame: &BodyFrame,
) -> Result<(Grid, Vec<bool>, Vec<f32>, f32), SkeletonError> {
    let local = frame.points_to_local(points);
    let (lo, hi) = normalize::oriented_bounds(&local);
    let extent = (hi - lo).max_element();
    let params = SkeletonParams::default();
    let mut laps = crate::timing::Laps::start();
    let v = voxelise(&local, (lo, hi, extent), frame, &[], &params, &mut laps)?;
    Ok((v.grid, v.body.solid, v.depth, extent))
}

/// The voxel body of points in the body frame: the grid's occupancy, the solid (cut
/// along `seams`, checked closed) and every cell's depth.
struct Voxels {
    grid: Grid,
    body: SolidBody,
    depth: Vec<f32>,
}

/// Grid occupancy → solid fill → depth for the points `local` (in `frame`, with their
/// oriented box `lo`, `hi` and its longest side), each step lapped on `laps`.
fn voxelise(
    local: &[Vec3],
    (lo, hi, extent): (Vec3, Vec3, f32),
    frame: &BodyFrame,
    seams: &[Seam],
    params: &SkeletonParams,
    laps: &mut crate::timing::Laps,
) -> Result<Voxels, SkeletonError> {
    let (grid, occ) = occupancy_grid(local, lo, hi, extent, params);
    laps.lap("grid occupancy");
    let body = solid_body(&grid, &occ, extent, frame, seams)?;
    laps.lap("solid fill");
    check_closed(&grid, &body.surface, &body.solid)?;
    let depth = voxel::depth(&grid, &body.solid);
    laps.lap("depth");
    Ok(Voxels { grid, body, depth })
}

/// Layers, regions and extremities of a solid body.
struct Sliced {
    layers: Layers,
    regions: Vec<Region>,
    region_of: Vec<u32>,
    root_region: usize,
    leaves: Vec<usize>,
}

/// Slices a solid from its deepest cell (§4.2) and finds the extremities.
fn slice_solid(
    grid: &Grid,
    solid: &[bool],
    depth: &[f32],
    thickness: f32,
    extent: f32,
) -> Result<Sliced, SkeletonError> {
    let root = slice::deepest_cell(depth)
        .filter(|&r| solid[r])
        .ok_or_else(|| SkeletonError("no solid body found".into()))?;
    let layers = slice::slice(grid, solid, root, Slicing::Geodesic, thickness);
    let (regions, region_of) = regions::grow_regions(grid, &layers);
    let root_region = region_of[root] as usize;
    let leaves = graph::extremities(&regions, root_region, 0.08 * extent, 5);
    Ok(Sliced {
        layers,
        regions,
        region_of,
        root_region,
        leaves,
    })
}

/// Limbs in contact ([`contact`]): the solid with the contacts of every fused branch
/// cut away, or `None` when no branch looks fused.
pub fn cut_contacts(stages: &Stages) -> Option<Vec<bool>> {
    let branches = contact::fused_branches(&stages.regions, &stages.leaves, 0.08 * stages.extent);
    let mut solid = stages.solid.clone();
    let mut any = false;
    for b in &branches {
        let cells = contact::contact_cells(&stages.grid, &stages.regions, b);
        if let Some(cut) = cut_cells(&stages.grid, &solid, &cells) {
            solid = cut;
            any = true;
        }
    }
    // Then touches between branches that part far below (a forearm over the head).
    let touch = contact::branch_contacts(
        &stages.grid,
        &stages.regions,
        &stages.region_of,
        0.1 * stages.extent,
    );
    if let Some(cut) = cut_cells(&stages.grid, &solid, &touch) {
        solid = cut;
        any = true;
    }
    any.then_some(solid)
}

/// Limbs met from both ends ([`limb_loop`]: a hand resting on a thigh or a hip of an arm
/// joined at the shoulder too): the solid cut where each such hand enters what it rests
/// on, and the places of the leaves the cut takes away (the arms' meetings, which give
/// way to hands). `None` when there is none or the cut would sever a part.
pub fn cut_limb_loops(stages: &Stages) -> Option<(Vec<bool>, Vec<Vec3>)> {
    let scale = limb_loop::LoopScale {
        apart: 0.1 * stages.extent,
        lower_by: 0.08 * stages.extent,
        hand: 0.08 * stages.extent,
    };
    let loops = limb_loop::limb_loops(
        &stages.grid,
        &stages.regions,
        &stages.region_of,
        &stages.leaves,
        scale,
    );
    let cells: Vec<usize> = loops.iter().flat_map(|l| l.cells.iter().copied()).collect();
    let solid = cut_cells(&stages.grid, &stages.solid, &cells)?;
    let opened = loops
        .iter()
        .map(|l| stages.regions[l.leaf].centre)
        .collect();
    Some((solid, opened))
}

/// Limbs pressed along the body ([`grooves`]): the solid cut along the grooves of its
/// cross-sections, or `None` when there are none or the cut would sever a part.
pub fn cut_grooves(stages: &Stages) -> Option<Vec<bool>> {
    let cells = grooves::groove_cells(&stages.grid, &stages.solid, stages.extent);
    cut_cells(&stages.grid, &stages.solid, &cells)
}

/// The solid cut along the surface's seams (given in the input's frame), when the cut
/// severs no part.
fn cut_seams(
    grid: &Grid,
    solid: Vec<bool>,
    frame: &BodyFrame,
    seams: &[Seam],
) -> (Vec<bool>, Vec<Seam>) {
    if seams.is_empty() {
        return (solid, Vec::new());
    }
    let cells = seams::seam_cells(grid, &seams_to_local(frame, seams));
    match cut_cells(grid, &solid, &cells) {
        Some(cut) => (cut, seams.to_vec()),
        None => (solid, Vec::new()),
    }
}

/// `solid` without `cells`, when that removes something and severs no part: the
/// largest piece must keep 99.5 % of what remains (a cut through the neck would leave
/// the head apart, and that is not a contact).
fn cut_cells(grid: &Grid, solid: &[bool], cells: &[usize]) -> Option<Vec<bool>> {
    let mut cut = solid.to_vec();
    for &i in cells {
        cut[i] = false;
    }
    let count = |s: &[bool]| s.iter().filter(|&&v| v).count();
    let left = count(&cut);
    if left == count(solid) {
        return None;
    }
    let kept = voxel::keep_large_components(grid, &cut, 1.0);
    (count(&kept) as f32 >= 0.995 * left as f32).then_some(kept)
}

/// Slices the stages again from a solid with contacts cut (the depth follows the cut).
pub fn reslice(stages: &mut Stages, solid: Vec<bool>) -> Result<(), SkeletonError> {
    let depth = voxel::depth(&stages.grid, &solid);
    let s = slice_solid(
        &stages.grid,
        &solid,
        &depth,
        stages.layers.thickness,
        stages.extent,
    )?;
    stages.solid = solid;
    stages.depth = depth;
    stages.layers = s.layers;
    stages.regions = s.regions;
    stages.region_of = s.region_of;
    stages.root_region = s.root_region;
    stages.leaves = s.leaves;
    Ok(())
}

/// Topology, connection and refinement (§4.3–4.4), then up, front and units.
pub fn skeletonize(
    points: &[Vec3],
    stages: Stages,
    params: &SkeletonParams,
) -> Result<SkeletonResult, SkeletonError> {
    let (stages, naming) = name_extremities(stages, false, params);
    let topo = naming.map_err(|e| SkeletonError(e.message))?;
    skeletonize_named(points, stages, topo, params)
}

/// Names the extremities (the labels of §4.2), timed with the stages.
pub(crate) fn name_extremities(
    mut stages: Stages,
    strict: bool,
    params: &SkeletonParams,
) -> (Stages, Result<graph::Topology, graph::NotHuman>) {
    let clock = std::time::Instant::now();
    let up = local_up(&stages, params);
    let naming = graph::identify(
        &stages.regions,
        stages.root_region,
        &stages.leaves,
        strict,
        up,
    );
    stages
        .timings
        .push(("labels (identify)", clock.elapsed().as_secs_f64()));
    (stages, naming)
}

/// The user's up (`params.up`) in the body frame of `stages`.
pub(crate) fn local_up(stages: &Stages, params: &SkeletonParams) -> Option<Vec3> {
    params
        .up
        .map(|u| (stages.frame.rotation.transpose() * u).normalize_or_zero())
}

/// [`skeletonize`] once the extremities are named.
pub(crate) fn skeletonize_named(
    points: &[Vec3],
    stages: Stages,
    topo: graph::Topology,
    params: &SkeletonParams,
) -> Result<SkeletonResult, SkeletonError> {
    let Stages {
        frame,
        extent,
        grid,
        solid,
        layers,
        regions,
        ..
    } = &stages;
    let (frame, extent, thickness) = (*frame, *extent, layers.thickness);
    let mut laps = crate::timing::Laps::start();
    let rp = RefineParams {
        search_distance: thickness,
        search_step: params.search_step * extent,
        merge_distance: 0.12 * extent,
        interpolation_points: params.interpolation_points,
        band: thickness,
        smoothing: 2,
        tip_reach: 0.15 * extent,
    };
    let voxels = refine::Voxels {
        grid,
        solid,
        depth: &stages.depth,
        surface: &stages.surface,
    };
    let mut local_sk = refine::build_skeleton(regions, &topo, &voxels, &rp);
    hand_tips_across_seams(&mut local_sk, &stages, rp.tip_reach);
    laps.lap("connect and refine");

    // Up: from the feet to the head. Front: the feet point forward.
    let last = |c: &graph::Chain| {
        local_sk
            .chain_points(c)
            .last()
            .copied()
            .unwrap_or(Vec3::ZERO)
    };
    let feet = (last(&local_sk.legs[0]) + last(&local_sk.legs[1])) * 0.5;
    let up_l = (last(&local_sk.head) - feet).normalize_or(Vec3::Y);
    let heights: Vec<f32> = points
        .iter()
        .map(|p| frame.to_local(*p).dot(up_l))
        .collect();
    let hmin = heights.iter().copied().fold(f32::INFINITY, f32::min);
    let hmax = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let height = hmax - hmin;
    let (front_l, front_confidence) = facing(&local_sk, up_l, height, grid, solid, &stages.depth);
    refine::settle_neck(&mut local_sk, front_l, grid, solid, &stages.depth);
    laps.lap("up and front");
    let mut stages = stages;
    stages.timings.extend(laps.into_vec());
    let facing = Facing {
        up: up_l,
        front: front_l,
        confidence: front_confidence,
        height,
    };
    Ok(into_result(stages, local_sk, facing))
}

/// The body's up and front in the body frame, how sure the front is, and the height.
pub(crate) struct Facing {
    pub up: Vec3,
    pub front: Vec3,
    pub confidence: f32,
    pub height: f32,
}

/// The skeleton mapped back to the input's frame, with its unit guessed from the height.
pub(crate) fn into_result(stages: Stages, local_sk: CurveSkeleton, f: Facing) -> SkeletonResult {
    let Facing {
        up: up_l,
        front: front_l,
        confidence: front_confidence,
        height,
    } = f;
    let frame = stages.frame;
    let (unit, to_metres) = normalize::guess_unit(height);
    let skeleton = in_input_frame(&frame, &local_sk);
    SkeletonResult {
        up: frame.dir_to_input(up_l).normalize(),
        front: frame.dir_to_input(front_l).normalize(),
        local: local_sk,
        skeleton,
        stages,
        front_confidence,
        height,
        unit,
        to_metres,
        reading: Reading::default(),
        paper: None,
    }
}

/// The body-frame skeleton `local` in the input's frame.
fn in_input_frame(frame: &BodyFrame, local: &CurveSkeleton) -> CurveSkeleton {
    let mut skeleton = local.clone();
    for n in &mut skeleton.nodes {
        n.position = frame.to_input(n.position);
    }
    for t in &mut skeleton.tips {
        *t = frame.to_input(*t);
    }
    let [a0, a1] = &mut skeleton.arms;
    let [l0, l1] = &mut skeleton.legs;
    for c in [&mut skeleton.head, a0, a1, l0, l1] {
        for q in &mut c.beyond {
            *q = frame.to_input(*q);
        }
    }
    skeleton
}

/// Keeps the skeleton's edges inside the surface of `points` (the slicing points, input
/// frame) to a fraction of a cell ([`refine::keep_clear`]), once the rig has been read
/// from it: a detour around a hollow the solid's fill closed is the skeleton's course,
/// not a bend of the limb, so the rig reads the chains without it. Does nothing in the
/// paper's mode (no surface cells kept).
pub fn keep_inside(r: &mut SkeletonResult, points: &[Vec3]) {
    let stages = &r.stages;
    if stages.surface.is_empty() {
        return;
    }
    let frame = stages.frame;
    let local: Vec<Vec3> = points.iter().map(|p| frame.to_local(*p)).collect();
    let cells = refine::PointCells::new(&stages.grid, &local);
    let surface = refine::Surface {
        cells: &cells,
        solid: &stages.solid,
    };
    refine::keep_clear(&mut r.local, &surface);
    r.skeleton = in_input_frame(&frame, &r.local);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::extract;

    /// A cloud of `n` points spread over `scale` around `centre` (a lattice: no rng).
    fn cloud(centre: Vec3, scale: Vec3, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let f = |k: usize| ((i * k * 7919) % 1000) as f32 / 1000.0 - 0.5;
                centre + Vec3::new(f(1), f(3), f(7)) * scale
            })
            .collect()
    }

    #[test]
    fn coordinates_near_the_f32_limit_are_refused_not_overflowed() {
        // Found by fuzzing: finite points up to ±3e38 overflowed the grid's dims.
        let pts = cloud(Vec3::ZERO, Vec3::new(3e38, 1e38, 2e38), 500);
        let e = extract(&pts, &[], &SkeletonParams::default())
            .err()
            .expect("refused");
        assert!(e.0.contains("too large"), "{}", e.0);
    }

    #[test]
    fn a_cloud_too_small_for_its_coordinates_is_refused() {
        // A body 1e-31 across, and a 1 mm body at 1e7 (below f32's precision there):
        // refused (as a line, a plane or too small), never a panic or a huge grid.
        for pts in [
            cloud(Vec3::ZERO, Vec3::new(1e-31, 2e-31, 3e-31), 500),
            cloud(Vec3::splat(1e7), Vec3::new(1e-3, 2e-3, 3e-3), 500),
            cloud(Vec3::splat(3e3), Vec3::new(1e-3, 2e-3, 3e-3), 500),
        ] {
            assert!(extract(&pts, &[], &SkeletonParams::default()).is_err());
        }
    }

    #[test]
    fn a_degenerate_cell_size_gives_a_bounded_grid() {
        let g = Grid::covering(Vec3::ZERO, Vec3::ONE, 0.0);
        assert!(g.dims.min_element() >= 1 && g.dims.max_element() <= 1_000_002);
    }
}
