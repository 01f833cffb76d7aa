//! The command-line jobs as library calls: scan file in, skeleton or rig out.

use crate::error::{Error, Result};
use crate::export::{self, ExportJoint, ExportScene};
use crate::geometry::{Appearance, Geometry};
use crate::io;
use crate::motion::{retarget, Motion, Target, TargetBone};
use crate::rig::check::{self, RigCheck};
use crate::rig::skin;
use crate::rig::{self, Bone, Naming, Rig};
use crate::skeleton::normalize::{self, BodyFrame};
use crate::skeleton::seams::{self, Seam, SurfaceGraph};
use crate::skeleton::{self, SkeletonParams, SkeletonResult};
use crate::skeleton::{resting_hand, skirt};
use crate::surface;
use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

mod vrm;
pub use vrm::{write_rig_vrm, VrmRest, VRM_FRAME_INPUT_REFUSED};

/// Points a mesh is sampled with for slicing: a mesh's own vertices are dense on the
/// face and hands, which would bias the layers.
pub const MESH_SAMPLES: usize = 60_000;

/// Below this many points a refusal says the point count is likely why: from here
/// nine clouds in ten rig (random subsamples of four dense 30,000-point dev clouds, ten
/// each: 36 of 40 at 10,000, 39 of 40 at 15,000, 16 of 40 at 5,000).
pub const SPARSE_POINTS: usize = 10_000;

/// Below this many points a refusal blames the point count first: the method starts to
/// rig here (subsamples of six dense dev clouds, twenty each: 39 of 120 rig at 3,000, 16
/// at 2,500, 2 at 2,000 and at 1,500; at 1,000 none of 40, the surface no longer closes).
pub const MIN_POINTS_TO_RIG: usize = 3_000;

/// A refusal of a cloud of `points` points: few points blur a body into shapes it does
/// not have (limbs as wide as the torso, a body in pieces), so the count leads.
fn refusal(points: usize, why: String) -> String {
    if points < MIN_POINTS_TO_RIG {
        format!(
            "{points} points: too sparse, slicerig needs at least {MIN_POINTS_TO_RIG} ({SPARSE_POINTS} or more rig reliably); what failed: {why}"
        )
    } else if points < SPARSE_POINTS {
        format!("{why} (likely too sparse: {points} points; clouds of {SPARSE_POINTS} or more rig reliably)")
    } else {
        why
    }
}

/// The points the skeleton is extracted from: the cloud itself, or an area-uniform
/// sample of the mesh surface; at most the default [`SkeletonParams::max_points`].
pub fn slicing_points(g: &Geometry) -> Vec<Vec3> {
    slicing_points_within(g, SkeletonParams::default().max_points)
}

/// [`slicing_points`], at most `max_points` of them: a bigger cloud is subsampled
/// (uniformly at random, the same points every run).
pub fn slicing_points_within(g: &Geometry, max_points: usize) -> Vec<Vec3> {
    let max_points = max_points.max(1);
    if g.is_mesh() {
        let s = io::sample_surface(g, MESH_SAMPLES.min(max_points), 0x5eed);
        if !s.is_empty() {
            return s;
        }
    }
    io::subsample(&g.positions, max_points, 0x5eed)
}

/// Where the surface's sheets touch ([`crate::skeleton::seams`]): found on a mesh from its own
/// edges. A cloud has none to go by (its neighbours bridge every crease between two
/// touching parts; see the README on what was tried).
pub fn surface_seams(g: &Geometry, pts: &[Vec3]) -> Vec<Seam> {
    if !g.is_mesh() || pts.len() < 4 {
        return Vec::new();
    }
    let frame = BodyFrame::from_pca(&normalize::pca(pts));
    let (lo, hi) = normalize::oriented_bounds(&frame.points_to_local(pts));
    let extent = (hi - lo).max_element();
    let graph = SurfaceGraph::from_mesh(&g.positions, &g.triangles);
    // Sheets within two cells of the default grid fuse in the solid; parts closer than a
    // tenth of the body along the surface are one part (a fold, a crease).
    seams::seams(&graph, 2.0 * extent / 128.0, 0.1 * extent)
}

/// The skeleton of a loaded scan; errors name the file.
pub fn skeleton_of(
    path: &Path,
    g: &Geometry,
    params: &SkeletonParams,
) -> Result<(Vec<Vec3>, SkeletonResult)> {
    let pts = slicing_points_within(g, params.max_points);
    let mut r = skeleton::extract_parted(&pts, &|| surface_seams(g, &pts), params, &mut |_| true)
        .map_err(|e| Error::bad_input(path, refusal(pts.len(), e.0)))?;
    skeleton::keep_inside(&mut r, &pts);
    Ok((pts, r))
}

/// The skeleton as JSON: nodes (position, part, degree), edges, chains (their nodes,
/// the points beyond them and the surface tip), up, front, unit.
pub fn skeleton_json(r: &SkeletonResult, source: &Path) -> serde_json::Value {
    let sk = &r.skeleton;
    let deg = sk.degree();
    let nodes: Vec<serde_json::Value> = sk
        .nodes
        .iter()
        .enumerate()
        .filter(|(i, _)| deg[*i] > 0)
        .map(|(i, n)| {
            serde_json::json!({"id": i, "position": n.position.to_array(), "part": n.part, "degree": deg[i], "radius": n.radius})
        })
        .collect();
    // The surface tip at each branch's end (none for the torso): chains() lists the
    // torso first, then head, arms and legs in the tips' order.
    let tips = std::iter::once(None).chain(sk.tips.iter().map(|t| Some(t.to_array())));
    let chains: Vec<serde_json::Value> = sk
        .chains()
        .iter()
        .zip(tips)
        .map(|(c, tip)| {
            let beyond: Vec<[f32; 3]> = c.beyond.iter().map(|q| q.to_array()).collect();
            serde_json::json!({"part": c.part, "nodes": c.nodes, "beyond": beyond, "tip": tip})
        })
        .collect();
    let mut v = serde_json::json!({
        "source": source.display().to_string(),
        "nodes": nodes,
        "edges": sk.edges,
        "chains": chains,
        "up": r.up.to_array(),
        "front": r.front.to_array(),
        "front_confidence": r.front_confidence,
        "reading": r.reading,
        "unit": r.unit,
        "height": r.height,
    });
    add_paper(&mut v, r);
    v
}

/// The paper's mode says so in a JSON, with its own skeleton's shape (the default
/// mode's JSON is as it was).
fn add_paper(v: &mut serde_json::Value, r: &SkeletonResult) {
    if let Some(t) = &r.paper {
        let (tree, ends) = t.tree_and_ends();
        v["slicing"] = "horizontal".into();
        v["paper"] = serde_json::json!({
            "layers": t.params.layers,
            "thickness": t.thickness,
            "grid_size": t.params.grid_size,
            "interpolation_points": t.params.interpolation_points,
            "reference_layer": t.labels.as_ref().map(|l| l.reference_layer),
            "labels": t.labels.as_ref().map(|l| l.count),
            "regions": t.regions.len(),
            "tree": tree,
            "ends": ends,
        });
    }
}

/// Which frame the glb is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutFrame {
    /// The input's coordinates and units: the rig lands on the scan.
    Input,
    /// glTF's convention: +Y up, +Z front, metres, feet on y = 0, centred on x and z.
    Gltf,
}

pub struct RigOptions {
    pub params: SkeletonParams,
    pub naming: Naming,
    pub frame: OutFrame,
    pub up: Option<Vec3>,
    pub front: Option<Vec3>,
    /// Write a rig that fails its self-check (the failed checks go into its extras)
    /// instead of refusing the scan.
    pub allow_doubtful: bool,
    /// What a point cloud's output is skinned on: a closed mesh built from it, or its
    /// own points. Mesh inputs keep their own vertices either way.
    pub surface: SurfaceMode,
    /// At most this many triangles in a surface built over a cloud.
    pub faces: Option<usize>,
}

/// The skinned surface of a point cloud's output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SurfaceMode {
    /// A closed mesh reconstructed from the cloud ([`crate::surface`]).
    #[default]
    Mesh,
    /// The cloud's own points.
    Points,
}

/// Keeps the skeleton of `out` inside its surface ([`skeleton::keep_inside`]) before it
/// is written (skeleton JSON, debug pictures): the rig was read from the chains as they
/// were, and a rig written alone needs none of it. Returns the seconds it took.
pub fn keep_skeleton_inside(out: &mut RigOutput) -> f64 {
    let t = Instant::now();
    skeleton::keep_inside(&mut out.skeleton, &out.slicing_points);
    t.elapsed().as_secs_f64()
}

pub struct RigOutput {
    pub geometry: Geometry,
    /// The scan's colours, UVs and materials, kept for the glb.
    pub appearance: Appearance,
    pub slicing_points: Vec<Vec3>,
    pub skeleton: SkeletonResult,
    /// The rig in the input frame.
    pub rig: Rig,
    /// The self-check of the rig (every check, passed or not).
    pub check: RigCheck,
    pub weights: skin::Weights,
    /// When the geometry is a surface built from a point cloud: how many points it was
    /// built over.
    pub surface_from: Option<usize>,
    /// Wall times of the steps, in order: read, sample, the readings tried first, the
    /// kept skeleton's stages, the rigs and their self-checks, the weights.
    pub timings: Vec<(String, f64)>,
}

/// Up, front and standing height of the body, refined on a first rig: up from the
/// ankles to the neck (unless given), front made perpendicular to it (unless given).
pub fn body_frame(
    points: &[Vec3],
    sk: &SkeletonResult,
    up: Option<Vec3>,
    front: Option<Vec3>,
) -> (Vec3, Vec3, f32) {
    let flat = |f: Vec3, u: Vec3| (f - u * f.dot(u)).normalize_or(u.any_orthonormal_vector());
    let mut u = up.unwrap_or(sk.up).normalize_or(sk.up);
    let mut f = flat(front.unwrap_or(sk.front), u);
    let head_top = |u: Vec3| rig::head_top_height(points, &sk.skeleton, u);
    let mut h = rig::stature(&sk.skeleton, head_top(u), u);
    if up.is_none() {
        let first = rig::build_rig(&sk.skeleton, u, f, h);
        if let Some(better) = rig::rig_up(&first) {
            u = better;
            f = flat(front.unwrap_or(f), u);
            h = rig::stature(&sk.skeleton, head_top(u), u);
        }
    }
    (u, f, h)
}

/// A scan's rig before the weights: the points it was sliced from, its skeleton, the
/// refined standing height and the rig, all in the input frame.
pub struct Rigged {
    pub slicing_points: Vec<Vec3>,
    pub skeleton: SkeletonResult,
    pub stature: f32,
    pub rig: Rig,
    pub check: RigCheck,
    /// Wall times of the steps, in order: sampling, the readings tried first, the kept
    /// skeleton's stages, the rigs and their self-checks.
    pub timings: Vec<(String, f64)>,
}

/// The rig of one skeleton and its self-check: the body frame refined on a first rig,
/// the joints, those outside the body settled into it, then every check.
fn assemble(
    geometry: &Geometry,
    pts: &[Vec3],
    sk: &SkeletonResult,
    opts: &RigOptions,
) -> (Rig, f32, RigCheck) {
    let up = opts.up.map(|u| u.normalize()).unwrap_or(sk.up);
    let front = match opts.front {
        Some(f) => (f - up * f.dot(up)).normalize_or(sk.front),
        None => (sk.front - up * sk.front.dot(up)).normalize_or(up.any_orthonormal_vector()),
    };
    let (up, front, stature) = body_frame(pts, sk, opts.up.map(|_| up), opts.front.map(|_| front));
    let body = check::Body {
        frame: &sk.stages.frame,
        grid: &sk.stages.grid,
        depth: &sk.stages.depth,
    };
    let depth_at = |p: Vec3| body.depth_at(p);
    let mut rig = rig::build_rig_in(
        &sk.skeleton,
        up,
        front,
        stature,
        Some(&depth_at),
        sk.reading.legs_through_the_skirt,
    );
    // Joints placed by proportion along a limb's axis can overshoot on a shape that is
    // barely human; no joint of a person lies outside the scan's bounds.
    let (lo, hi) = crate::skeleton::normalize::oriented_bounds(&geometry.positions);
    for j in &mut rig.joints {
        j.position = j.position.clamp(lo, hi);
        j.tail = j.tail.clamp(lo, hi);
    }
    rig::settle_middle_joints(
        &mut rig,
        &sk.skeleton,
        |p| body.outside_distance(p, 0.2 * stature),
        0.01 * stature,
    );
    rig::ankles_above_the_heels(&mut rig, pts);
    rig::knees_mid_depth(&mut rig, pts);
    let evidence = check::Evidence {
        skeleton: &sk.skeleton,
        body,
        user_up: opts.up,
        points: pts.len(),
        cut_along_grooves: sk.reading.grooves_cut,
    };
    let check = check::check_rig(&rig, &evidence);
    check::joint_confidences(&mut rig, &body, &check);
    (rig, stature, check)
}

/// Other readings of a failed reading's skeleton `sk`, judged in the frame of its
/// failed `rig`, in the order they are tried: [`arms_turned`], [`legs_through_skirt`].
const REREADINGS: [fn(&SkeletonResult, &Rig) -> Option<SkeletonResult>; 2] =
    [arms_turned, legs_through_skirt];

/// `sk` with its arms turned round where the slices reached them from a resting hand
/// ([`resting_hand`]); none when no arm is so reached.
fn arms_turned(sk: &SkeletonResult, rig: &Rig) -> Option<SkeletonResult> {
    let arms = resting_hand::arms_from_the_shoulder(&sk.skeleton, rig.up, rig.height);
    if arms.is_empty() {
        return None;
    }
    let mut other = sk.clone();
    other.skeleton = resting_hand::with_turned_arms(&sk.skeleton, &arms);
    let frame = &sk.stages.frame;
    let local: Vec<resting_hand::TurnedArm> = arms
        .iter()
        .map(|a| resting_hand::TurnedArm {
            tip: frame.to_local(a.tip),
            ..a.clone()
        })
        .collect();
    other.local = resting_hand::with_turned_arms(&sk.local, &local);
    other.reading.arms_from_the_shoulder = true;
    Some(other)
}

/// `sk` with its legs traced up through a skirt ([`skirt`]); none when they part high.
fn legs_through_skirt(sk: &SkeletonResult, rig: &Rig) -> Option<SkeletonResult> {
    let legs = skirt::legs_through_the_skirt(&sk.skeleton, rig.up, rig.height)?;
    let mut other = sk.clone();
    // The same node indices in the body frame: the local skeleton's chains follow.
    other.local.torso = legs.torso.clone();
    other.local.legs = legs.legs.clone();
    other.local.rebuild_edges();
    other.skeleton = legs;
    other.reading.legs_through_the_skirt = true;
    Some(other)
}

/// Extracts the skeleton of a loaded scan and builds its rig (no weights); `--up` and
/// `--front` from `opts`. A rig that fails its self-check makes the skeleton's next
/// reading run, and is read again ([`REREADINGS`]); when no reading passes as it is, the
/// first re-read rig that passes is taken; when none does, the scan is refused naming
/// the failed checks (or, with `allow_doubtful`, the first rig is returned with its
/// failures). Errors name the file.
pub fn rig_of(path: &Path, geometry: &Geometry, opts: &RigOptions) -> Result<Rigged> {
    let t = Instant::now();
    let pts = slicing_points_within(geometry, opts.params.max_points);
    let sampled = t.elapsed().as_secs_f64();
    // The rigs the self-check saw: the one that passed is taken (extraction stops at
    // it); the first offered is the one returned when none passed.
    let (mut first, mut accepted) = (None, None);
    // The first failed reading whose rig passes when read again ([`REREADINGS`]: its arms
    // turned round, its legs traced up through a skirt): taken, with its skeleton, only
    // when no reading passes as it is (a hand on a hip that another reading parts is
    // read better there).
    let mut reread_rig: Option<(SkeletonResult, (Rig, f32, RigCheck))> = None;
    // Each rig built, timed, with its reading and its verdict (for `-v`).
    let mut rigs: Vec<(String, f64)> = Vec::new();
    let t = Instant::now();
    let sk = skeleton::extract_parted(
        &pts,
        &|| surface_seams(geometry, &pts),
        &opts.params,
        &mut |sk| {
            let t = Instant::now();
            let assembled = assemble(geometry, &pts, sk, opts);
            let passed = assembled.2.passed();
            rigs.push((
                format!(
                    "rig and self-check: {} — {}",
                    sk.reading,
                    assembled.2.verdict()
                ),
                t.elapsed().as_secs_f64(),
            ));
            if first.is_none() {
                first = Some(assembled.clone());
            }
            if passed {
                accepted = Some(assembled);
                return true;
            }
            if reread_rig.is_some() {
                return false;
            }
            // Each re-reading is built only when the one before it did not pass.
            for other in REREADINGS.iter().filter_map(|f| f(sk, &assembled.0)) {
                let t = Instant::now();
                let again = assemble(geometry, &pts, &other, opts);
                rigs.push((
                    format!(
                        "rig and self-check: {} — {}",
                        other.reading,
                        again.2.verdict()
                    ),
                    t.elapsed().as_secs_f64(),
                ));
                if again.2.passed() {
                    reread_rig = Some((other, again));
                    break;
                }
            }
            false
        },
    );
    let (sk, accepted) = match (accepted, reread_rig, sk) {
        (None, Some((other, again)), _) => (other, Some(again)),
        (accepted, _, sk) => (
            sk.map_err(|e| Error::bad_input(path, refusal(pts.len(), e.0)))?,
            accepted,
        ),
    };
    let extracted = t.elapsed().as_secs_f64();
    let (rig, stature, check) = match accepted.or(first) {
        Some(a) => a,
        None => assemble(geometry, &pts, &sk, opts),
    };
    if !check.passed() && !opts.allow_doubtful {
        let why = format!("the rig fails its self-check: {}", check.reason());
        return Err(Error::bad_input(
            path,
            format!(
                "{} (--allow-doubtful writes it anyway)",
                refusal(pts.len(), why)
            ),
        ));
    }
    // The accepted skeleton's own stages are timed inside it; the rest of the extraction
    // is the readings tried before it (and their rigs, timed apart).
    let stages = &sk.stages.timings;
    let inside: f64 = stages.iter().map(|(_, v)| v).sum();
    let rig_seconds: f64 = rigs.iter().map(|(_, v)| v).sum();
    let mut timings = vec![
        ("sample the surface".to_string(), sampled),
        (
            "skeleton readings tried before this one".to_string(),
            (extracted - rig_seconds - inside).max(0.0),
        ),
    ];
    timings.extend(stages.iter().map(|(s, v)| (s.to_string(), *v)));
    timings.extend(rigs);
    Ok(Rigged {
        slicing_points: pts,
        skeleton: sk,
        stature,
        rig,
        check,
        timings,
    })
}

/// Loads, extracts the skeleton, builds the rig and the weights, all in the input frame.
pub fn rig_file(path: &Path, opts: &RigOptions) -> Result<RigOutput> {
    let t = Instant::now();
    let (geometry, appearance) = io::load_scan(path)?;
    let read = t.elapsed().as_secs_f64();
    let r = rig_of(path, &geometry, opts)?;
    let mut timings = vec![("read".to_string(), read)];
    timings.extend(r.timings);
    let (geometry, appearance, surface_from) =
        if !geometry.is_mesh() && opts.surface == SurfaceMode::Mesh {
            let built = surface_over(
                geometry,
                appearance,
                &r.slicing_points,
                &r.skeleton,
                &r.rig,
                opts.faces,
            );
            timings.extend(
                built
                    .timings
                    .iter()
                    .map(|(s, v)| (format!("surface: {s}"), *v)),
            );
            (built.geometry, built.look, built.from_points)
        } else {
            (geometry, appearance, None)
        };
    let (weights, skin_steps) = skin::skin_weights_timed(&geometry, &r.rig);
    timings.extend(
        skin_steps
            .into_iter()
            .map(|(s, v)| (format!("skin weights: {s}"), v)),
    );
    Ok(RigOutput {
        timings,
        geometry,
        appearance,
        slicing_points: r.slicing_points,
        skeleton: r.skeleton,
        rig: r.rig,
        check: r.check,
        weights,
        surface_from,
    })
}

/// A cloud's closed surface ([`surface`]) in place of its points, with the number of
/// points it was built over and its steps' seconds; the cloud itself when no surface
/// comes out. Fitted to the
/// points the skeleton was sliced from (a huge cloud's subsample, dense enough for a
/// surface at the grid's scale), coloured from every point.
fn surface_over(
    cloud: Geometry,
    look: Appearance,
    slicing_points: &[Vec3],
    skeleton: &SkeletonResult,
    rig: &Rig,
    faces: Option<usize>,
) -> Surfaced {
    let colours = look
        .colors
        .as_deref()
        .map(|c| (cloud.positions.as_slice(), c));
    match surface::reconstruct(slicing_points, colours, &skeleton.stages, rig, faces) {
        Some(s) => Surfaced {
            geometry: s.geometry,
            look: Appearance {
                colors: s.colors,
                ..look
            },
            from_points: Some(cloud.positions.len()),
            timings: s.timings,
        },
        None => Surfaced {
            geometry: cloud,
            look,
            from_points: None,
            timings: Vec::new(),
        },
    }
}

/// What [`surface_over`] gives: the geometry to skin (the surface, or the cloud when
/// none came out), its look, the number of points a surface was built over (none for
/// the cloud itself) and the surface's steps' seconds.
struct Surfaced {
    geometry: Geometry,
    look: Appearance,
    from_points: Option<usize>,
    timings: Vec<(&'static str, f64)>,
}

/// The map from the input frame to the output frame: p ↦ scale · R (p − origin) + offset.
pub fn output_transform(out: &RigOutput, frame: OutFrame) -> (Mat3, f32, Vec3, Vec3) {
    match frame {
        OutFrame::Input => (Mat3::IDENTITY, 1.0, Vec3::ZERO, Vec3::ZERO),
        OutFrame::Gltf => {
            let up = out.rig.up;
            let front = out.rig.front;
            let left = up.cross(front).normalize_or(Vec3::X);
            // Rows: left → +X, up → +Y, front → +Z.
            let r = Mat3::from_cols(left, up, front).transpose();
            let scale = out.skeleton.to_metres;
            let hips = out
                .rig
                .joints
                .first()
                .map(|j| j.position)
                .unwrap_or(Vec3::ZERO);
            let floor = out
                .geometry
                .positions
                .iter()
                .map(|p| p.dot(up))
                .fold(f32::INFINITY, f32::min);
            // Centre on the hips in x and z, feet on y = 0.
            let hips_out = r * hips;
            let origin = Vec3::ZERO;
            let offset = Vec3::new(-hips_out.x * scale, -floor * scale, -hips_out.z * scale);
            (r, scale, origin, offset)
        }
    }
}

/// Writes the rig as a skinned glb.
pub fn write_rig_glb(
    out: &RigOutput,
    source: &Path,
    dest: &Path,
    opts: &RigOptions,
    force: bool,
) -> Result<()> {
    write_animated_glb(out, source, dest, opts, force, None)
}

/// The rig's bones at rest as a retargeting target (output frame, the glb's node rotations).
pub fn motion_target(joints: &[ExportJoint], bones: &[Bone], up: Vec3) -> Target {
    let rest = export::joint_world_rotations(joints);
    Target {
        bones: joints
            .iter()
            .zip(bones)
            .zip(rest)
            .map(|((j, &bone), rest)| TargetBone {
                bone,
                parent: j.parent,
                head: j.head,
                tail: j.tail,
                rest,
            })
            .collect(),
        root_parent: Mat4::IDENTITY,
        up: Some(up),
    }
}

/// Writes the rig as a skinned glb, with `motion` retargeted onto it as an animation.
pub fn write_animated_glb(
    out: &RigOutput,
    source: &Path,
    dest: &Path,
    opts: &RigOptions,
    force: bool,
    motion: Option<&Motion>,
) -> Result<()> {
    let posed = Posed {
        geometry: &out.geometry,
        rig: &out.rig,
        motion,
    };
    with_scene(out, posed, source, opts, |scene| {
        export::write_glb(dest, scene, force)
    })
}

/// What a scene shows: the mesh and joints (the scan's own, or reposed) and a clip.
pub struct Posed<'a> {
    pub geometry: &'a Geometry,
    pub rig: &'a Rig,
    pub motion: Option<&'a Motion>,
}

/// The glb's scene of `out` in the output frame, with its mesh, joints and clip from
/// `posed`, handed to `write`.
fn with_scene<T>(
    out: &RigOutput,
    posed: Posed,
    source: &Path,
    opts: &RigOptions,
    write: impl FnOnce(&ExportScene) -> Result<T>,
) -> Result<T> {
    let Posed {
        geometry,
        rig,
        motion,
    } = posed;
    let (r, scale, origin, offset) = output_transform(out, opts.frame);
    let map = |p: Vec3| r * (p - origin) * scale + offset;
    let geometry = Geometry {
        positions: geometry.positions.par_iter().map(|&p| map(p)).collect(),
        triangles: geometry.triangles.clone(),
    };
    let front_out = (r * out.rig.front).normalize_or(Vec3::Z);
    let joints: Vec<ExportJoint> = rig
        .joints
        .iter()
        .map(|j| ExportJoint {
            name: opts.naming.name(j.bone),
            parent: j.parent,
            head: map(j.position),
            tail: map(j.tail),
            roll_hint: front_out,
        })
        .collect();
    let (unit, to_m) = match opts.frame {
        OutFrame::Input => (out.skeleton.unit, out.skeleton.to_metres),
        OutFrame::Gltf => ("m", 1.0),
    };
    let animation = match motion {
        Some(m) => {
            let bones: Vec<Bone> = rig.joints.iter().map(|j| j.bone).collect();
            let target = motion_target(&joints, &bones, (r * out.rig.up).normalize_or(Vec3::Y));
            Some(retarget(&m.clip, &m.map, &target).map_err(|why| {
                Error::Internal(format!(
                    "cannot retarget {} onto the rig: {why}",
                    m.clip.name
                ))
            })?)
        }
        None => None,
    };
    let confidences: serde_json::Map<String, serde_json::Value> = rig
        .joints
        .iter()
        .map(|j| (opts.naming.name(j.bone), serde_json::json!(j.confidence)))
        .collect();
    let extras = serde_json::json!({
        "slicerig": {
            "source": source.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default(),
            "frame": match opts.frame { OutFrame::Input => "input", OutFrame::Gltf => "gltf" },
            "unit": unit,
            "to_metres": to_m,
            "detected_unit": out.skeleton.unit,
            "up": (r * out.rig.up).normalize_or(Vec3::Y).to_array(),
            "front": front_out.to_array(),
            "front_confidence": out.skeleton.front_confidence,
            "standing_height": out.rig.height * scale,
            "joint_confidence": confidences,
            "self_check": out.check,
            "reading": out.skeleton.reading,
            "weights": "bone heat (diffusion over the surface, nearest visible bones, body parts)",
        }
    });
    let name = source
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scan".into());
    let scene = ExportScene {
        geometry: &geometry,
        joints: &joints,
        weights: &out.weights,
        mesh_name: name,
        generator: format!("slicerig {}", env!("CARGO_PKG_VERSION")),
        extras,
        appearance: (!out.appearance.is_plain()).then_some(&out.appearance),
        animation: animation.as_ref(),
    };
    write(&scene)
}

/// The rig's joints as JSON for other tools: name, parent, head, tail (input frame or
/// glTF frame, as the glb), and a roll reference (the direction local +Z leans to).
pub fn rig_json(out: &RigOutput, opts: &RigOptions) -> serde_json::Value {
    let (r, scale, origin, offset) = output_transform(out, opts.frame);
    let map = |p: Vec3| r * (p - origin) * scale + offset;
    let front = (r * out.rig.front).normalize_or(Vec3::Z);
    let joints: Vec<serde_json::Value> = out
        .rig
        .joints
        .iter()
        .map(|j| {
            serde_json::json!({
                "name": opts.naming.name(j.bone),
                "parent": j.parent.map(|p| opts.naming.name(out.rig.joints[p].bone)),
                "head": map(j.position).to_array(),
                "tail": map(j.tail).to_array(),
                "roll_reference": front.to_array(),
                "confidence": j.confidence,
            })
        })
        .collect();
    let mut v = serde_json::json!({
        "joints": joints,
        "up": (r * out.rig.up).normalize_or(Vec3::Y).to_array(),
        "front": front.to_array(),
        "standing_height": out.rig.height * scale,
        "self_check": out.check,
        "reading": out.skeleton.reading,
    });
    add_paper(&mut v, &out.skeleton);
    v
}

/// Writes the rig's rest skeleton as BVH (same frame and names as the glb would have),
/// atomically; an existing file is replaced only with `force`.
pub fn write_rig_bvh(out: &RigOutput, dest: &Path, opts: &RigOptions, force: bool) -> Result<()> {
    let (r, scale, origin, offset) = output_transform(out, opts.frame);
    let map = |p: Vec3| r * (p - origin) * scale + offset;
    let joints: Vec<export::bvh::BvhJoint> = out
        .rig
        .joints
        .iter()
        .map(|j| export::bvh::BvhJoint {
            name: opts.naming.name(j.bone),
            parent: j.parent,
            head: map(j.position),
            tail: map(j.tail),
        })
        .collect();
    export::write_atomic(dest, export::bvh::to_bvh(&joints).as_bytes(), force)
}
