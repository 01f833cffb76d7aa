//! The readings of a scan — going beyond §4.2, whose single slicing assumes the limbs
//! apart. The body as it is is read first; when its rig fails the self-check, the scan
//! is read again: cut along the surface's seams, on finer grids, peeled, with contacts
//! in the region tree cut, with the head named without its width rule, and last, where
//! the surface has no seams, cut along the grooves of its cross-sections. The first
//! reading whose rig passes is taken; which one it was travels with the skeleton.

use crate::skeleton::decompose::{
    cut_contacts, cut_grooves, cut_limb_loops, decompose_peeled, local_up, name_extremities,
    reslice, skeletonize_named, SkeletonError, SkeletonParams, SkeletonResult, Stages,
};
use crate::skeleton::graph;
use crate::skeleton::seams::Seam;
use crate::skeleton::slice::Slicing;
use glam::Vec3;

/// A reading of the scan: the first is the body as it is; the others, tried when a
/// rig fails its self-check, part limbs that touch (see [`extract_parted`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Reading {
    /// The grid's cells across the body, as a multiple of the default.
    pub grid_factor: f32,
    /// Outer cells peeled off the solid, in cells.
    pub peel: f32,
    /// Whether the solid was cut along the surface's seams.
    pub parted_at_seams: bool,
    /// Whether contacts found in the region tree were cut and the body sliced again.
    pub contacts_cut: bool,
    /// Whether the solid was cut along the grooves of its cross-sections (limbs pressed
    /// along the body, [`crate::skeleton::grooves`]) before it was sliced.
    pub grooves_cut: bool,
    /// Whether the extremities were named without the head's width rule.
    pub relaxed_naming: bool,
    /// Whether arms reached from their resting hands were turned round to start at the
    /// shoulder ([`crate::skeleton::resting_hand`]).
    pub arms_from_the_shoulder: bool,
    /// Whether legs parted only below a skirt were traced up to the pelvis
    /// ([`crate::skeleton::skirt`]).
    pub legs_through_the_skirt: bool,
}

impl Default for Reading {
    fn default() -> Self {
        Reading {
            grid_factor: 1.0,
            peel: 0.0,
            parted_at_seams: false,
            contacts_cut: false,
            grooves_cut: false,
            relaxed_naming: false,
            arms_from_the_shoulder: false,
            legs_through_the_skirt: false,
        }
    }
}

impl Reading {
    /// The body as it is, at the default grid.
    pub fn is_first(&self) -> bool {
        *self == Reading::default()
    }
}

/// In a few words: "the body as it is", or what was changed, e.g. "cut along the
/// surface's seams, peeled 1.5 cells".
impl std::fmt::Display for Reading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_first() {
            return write!(f, "the body as it is");
        }
        let mut parts: Vec<String> = Vec::new();
        if self.parted_at_seams {
            parts.push("cut along the surface's seams".into());
        }
        if self.grid_factor != 1.0 {
            parts.push(format!("a {}x finer grid", self.grid_factor));
        }
        if self.grooves_cut {
            parts.push("cut along the cross-sections' grooves".into());
        }
        if self.peel > 0.0 {
            parts.push(format!("peeled {} cells", self.peel));
        }
        if self.contacts_cut {
            parts.push("contacts cut".into());
        }
        if self.relaxed_naming {
            parts.push("the head named without its width rule".into());
        }
        if self.arms_from_the_shoulder {
            parts.push("arms read from the shoulder".into());
        }
        if self.legs_through_the_skirt {
            parts.push("legs traced up through the skirt".into());
        }
        write!(f, "{}", parts.join(", "))
    }
}

/// Extracts the curve skeleton of a human from surface points (any frame, any unit).
///
/// Limbs that nearly touch (a raised arm beside the head) fuse at a coarse grid; when
/// no human structure comes out, the grid is refined (as far as the points' density
/// allows) and the extraction tried again. The first error is reported if all fail.
///
/// Every attempt names the extremities strictly (the head must end wider than the
/// hands). The first naming that passes all but that rule is kept aside and taken only
/// when no attempt gives a strict one (it may take a raised hand for a head whose own
/// end is fused with the arm).
pub fn extract(
    points: &[Vec3],
    seams: &[Seam],
    params: &SkeletonParams,
) -> Result<SkeletonResult, SkeletonError> {
    extract_parted(points, &|| seams.to_vec(), params, &mut |_| true)
}

/// [`extract`], where each skeleton found is offered to `accept` (the rig's self-check)
/// and a rejected one makes the next attempt run (finer grids, peeling, contact cuts).
/// When every skeleton found is rejected, the first of them is returned, for the caller
/// to report why.
pub fn extract_accepted(
    points: &[Vec3],
    params: &SkeletonParams,
    accept: &mut dyn FnMut(&SkeletonResult) -> bool,
) -> Result<SkeletonResult, SkeletonError> {
    extract_parted(points, &Vec::new, params, accept)
}

/// The readings, each (grid factor, peel, cut along the seams). The body as it is
/// first; then cut along the surface's seams (parts that touch, parted where the
/// surface says they are apart), alone and with a shallow peel that clears the wedge
/// around a contact's rim; then finer grids; then peeling the body's outer cells — a
/// contact is shallow, a real joint deep — which costs the thin ends of limbs; last, cut
/// along the grooves of the cross-sections (limbs pressed along the body, which no seam
/// parts in a scan), at the default grid and at a finer one, where a thin arm's grooves
/// span more cells.
const READINGS: [Try; 9] = [
    Try::grid(1.0),
    Try::seams(0.0),
    Try::seams(1.5),
    Try::grid(1.5),
    Try::grid(2.0),
    Try::peel(1.5),
    Try::peel(2.5),
    Try::grooves(1.0),
    Try::grooves(2.0),
];

/// One reading of [`READINGS`]: the grid factor, the peel, whether the solid is cut
/// along the surface's seams and whether at the cross-sections' grooves.
#[derive(Clone, Copy)]
struct Try {
    factor: f32,
    peel: f32,
    seams: bool,
    grooves: bool,
}

impl Try {
    const fn grid(factor: f32) -> Try {
        Try {
            factor,
            peel: 0.0,
            seams: false,
            grooves: false,
        }
    }
    const fn seams(peel: f32) -> Try {
        Try {
            factor: 1.0,
            peel,
            seams: true,
            grooves: false,
        }
    }
    const fn peel(peel: f32) -> Try {
        Try {
            peel,
            ..Try::grid(1.0)
        }
    }
    const fn grooves(factor: f32) -> Try {
        Try {
            grooves: true,
            ..Try::grid(factor)
        }
    }
}

/// [`extract_accepted`] with the surface's seams ([`crate::skeleton::seams`], input
/// frame) as further readings: when the body as it is fails, the solid is cut along
/// them, so parts that only touch are parted before it is sliced again. `seams` is
/// called once, and only if the first reading fails.
pub fn extract_parted(
    points: &[Vec3],
    seams: &dyn Fn() -> Vec<Seam>,
    params: &SkeletonParams,
    accept: &mut dyn FnMut(&SkeletonResult) -> bool,
) -> Result<SkeletonResult, SkeletonError> {
    // The paper's method reads the scan once, as it is: no seams, no other readings.
    if params.slicing == Slicing::Horizontal {
        let r = crate::skeleton::paper::extract(points, params)?;
        accept(&r);
        return Ok(r);
    }
    let found = std::cell::OnceCell::new();
    let mut attempts = Attempts {
        accept,
        rejected: None,
        first_error: None,
        fallback: None,
    };
    for Try {
        factor,
        peel,
        seams: cut,
        grooves,
    } in READINGS
    {
        let p = SkeletonParams {
            grid_cells: (params.grid_cells as f32 * factor) as usize,
            ..*params
        };
        let seams: &[Seam] = if cut {
            match found.get_or_init(seams).as_slice() {
                [] => continue,
                s => s,
            }
        } else {
            &[]
        };
        if grooves {
            // The grooves come after every other reading, the relaxed head rule
            // included, and only where the surface has no seams: a mesh's seams part
            // what touches from the surface itself (on meshes the grooves wrote a rig
            // 16.5 % off where the seams refused).
            if let Some(r) = attempts.offer_relaxed() {
                return Ok(r);
            }
            if found.get().is_some_and(|s| !s.is_empty()) {
                continue;
            }
        }
        let reading = Reading {
            grid_factor: factor,
            peel,
            parted_at_seams: cut,
            grooves_cut: grooves,
            ..Reading::default()
        };
        // A shape that does not even decompose (flat, sparse, torn open) is refused at
        // once: the retries are for limbs fused by contact, not for those.
        let mut stages = match decompose_peeled(points, seams, &p, peel) {
            Ok(s) => s,
            Err(e) if attempts.none_yet() => return Err(e),
            Err(_) => continue,
        };
        if grooves && cut_grooves(&stages).is_none_or(|s| reslice(&mut stages, s).is_err()) {
            continue;
        }
        if let Some(r) = read_body(points, stages, &p, reading, &mut attempts)? {
            return Ok(r);
        }
    }
    attempts.finish()
}

/// What the readings found so far.
struct Attempts<'a> {
    /// The rig's self-check.
    accept: &'a mut dyn FnMut(&SkeletonResult) -> bool,
    /// The first skeleton the self-check rejected. Once there is one, the attempts after
    /// it only look for a better one: their own failures no longer refuse the scan.
    rejected: Option<SkeletonResult>,
    /// The first error, reported when no reading gives a skeleton.
    first_error: Option<SkeletonError>,
    /// The first skeleton named without the head's width rule (see [`keep_relaxed`]).
    fallback: Option<SkeletonResult>,
}

impl Attempts<'_> {
    /// `r`, read as `reading`, when the self-check accepts it; else it is kept as the
    /// first rejected, if it is.
    fn offer(&mut self, mut r: SkeletonResult, reading: Reading) -> Option<SkeletonResult> {
        r.reading = reading;
        if (self.accept)(&r) {
            return Some(r);
        }
        self.rejected.get_or_insert(r);
        None
    }

    /// Whether nothing came of the readings yet: a failure now refuses the scan.
    fn none_yet(&self) -> bool {
        self.first_error.is_none() && self.rejected.is_none()
    }

    /// The skeleton kept aside with the relaxed head rule, offered (once), if accepted.
    fn offer_relaxed(&mut self) -> Option<SkeletonResult> {
        let r = self.fallback.take()?;
        let reading = r.reading;
        self.offer(r, reading)
    }

    /// When every reading failed: the relaxed naming (if not offered yet); then the
    /// first rejected skeleton; then the first error.
    fn finish(mut self) -> Result<SkeletonResult, SkeletonError> {
        if let Some(r) = self.offer_relaxed() {
            return Ok(r);
        }
        self.rejected.ok_or_else(|| {
            self.first_error
                .unwrap_or_else(|| SkeletonError("no skeleton found".into()))
        })
    }
}

/// Names the extremities of `stages` and offers their skeleton; when they cannot be
/// named, limbs may touch, and the body is read again with its contacts cut
/// ([`read_cut`]). Naming is cheap and tells whether limbs may be in contact. A shape
/// that is not a human's at the first try (wandering limbs, no thighs) is refused at
/// once: finer grids and cuts only part limbs that touch. An accepted skeleton, if any.
fn read_body(
    points: &[Vec3],
    stages: Stages,
    params: &SkeletonParams,
    reading: Reading,
    attempts: &mut Attempts,
) -> Result<Option<SkeletonResult>, SkeletonError> {
    let (stages, naming) = name_extremities(stages, true, params);
    let stages = match naming {
        Ok(topo) => {
            return Ok(match skeletonize_named(points, stages, topo, params) {
                Ok(r) => attempts.offer(r, reading),
                Err(e) => {
                    attempts.first_error.get_or_insert(e);
                    None
                }
            })
        }
        Err(e) if e.shapeless && attempts.none_yet() => return Err(SkeletonError(e.message)),
        Err(e) => {
            attempts.first_error.get_or_insert(SkeletonError(e.message));
            keep_relaxed(points, &stages, params, reading, &mut attempts.fallback);
            stages
        }
    };
    Ok(read_cut(points, stages, params, reading, attempts))
}

/// The body of `stages` with its contacts cut, named and offered again (see
/// [`cut_apart`]); an accepted skeleton, if it is.
fn read_cut(
    points: &[Vec3],
    stages: Stages,
    params: &SkeletonParams,
    reading: Reading,
    attempts: &mut Attempts,
) -> Option<SkeletonResult> {
    let stages = cut_apart(stages)?;
    let (stages, naming) = name_extremities(stages, true, params);
    let cut = Reading {
        contacts_cut: true,
        ..reading
    };
    match naming {
        Ok(topo) => skeletonize_named(points, stages, topo, params)
            .ok()
            .and_then(|r| attempts.offer(r, cut)),
        Err(_) => {
            keep_relaxed(points, &stages, params, cut, &mut attempts.fallback);
            None
        }
    }
}

/// When limbs touch, cut the contacts (up to three rounds, each on the body sliced
/// again): the stages sliced after the cut, or `None` when nothing was cut or the cut
/// lost an extremity.
fn cut_apart(stages: Stages) -> Option<Stages> {
    let (solid, mut opened) = next_cut(&stages)?;
    let kept: Vec<Vec3> = stages
        .leaves
        .iter()
        .map(|&l| stages.regions[l].centre)
        .collect();
    let mut stages = stages;
    let mut solid = Some(solid);
    // Each round cuts what the previous slicing still shows touching.
    for _round in 0..3 {
        let Some(s) = solid.take() else { break };
        if reslice(&mut stages, s).is_err() {
            break;
        }
        solid = next_cut(&stages).map(|(s, more)| {
            opened.extend(more);
            s
        });
    }
    // A cut separates what touched; it must not lose an extremity that was there
    // before (a cut through an arm can leave a stub that outranks the head), except
    // where two fronts met in a limb joined at both ends: that leaf gives way to a hand.
    let near = 0.06 * stages.extent;
    let all_kept = kept
        .iter()
        .filter(|k| !opened.iter().any(|o| o.distance(**k) <= near))
        .all(|k| {
            stages
                .leaves
                .iter()
                .any(|&l| (stages.regions[l].centre - *k).length() <= near)
        });
    all_kept.then_some(stages)
}

/// The next cut of [`cut_apart`]: a limb joined at both ends opened at its resting hand
/// ([`cut_limb_loops`]), else the contacts ([`cut_contacts`]); with the places of the
/// leaves it is meant to take away.
fn next_cut(stages: &Stages) -> Option<(Vec<bool>, Vec<Vec3>)> {
    cut_limb_loops(stages).or_else(|| cut_contacts(stages).map(|s| (s, Vec::new())))
}

/// Keeps the skeleton of `stages` named without the head's width rule, when no other
/// is kept yet and that naming passes.
fn keep_relaxed(
    points: &[Vec3],
    stages: &Stages,
    params: &SkeletonParams,
    reading: Reading,
    fallback: &mut Option<SkeletonResult>,
) {
    if fallback.is_some() {
        return;
    }
    let up = local_up(stages, params);
    if let Ok(topo) = graph::identify(
        &stages.regions,
        stages.root_region,
        &stages.leaves,
        false,
        up,
    ) {
        *fallback = skeletonize_named(points, stages.clone(), topo, params)
            .ok()
            .map(|mut r| {
                r.reading = Reading {
                    relaxed_naming: true,
                    ..reading
                };
                r
            });
    }
}
