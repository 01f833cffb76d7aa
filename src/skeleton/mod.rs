//! The curve skeleton: surface points in (any frame, any unit), a named curve skeleton
//! in the input's frame out ([`SkeletonResult`]). The paper's stages, in order:
//!
//! 1. [`normalize`] (§4.1): points → PCA main trend, oriented box, body frame.
//! 2. [`voxel`]: points in the body frame → grid, surface occupancy, solid, depth.
//! 3. [`slice`](mod@slice) (§4.2, eq. 2): solid → layers of thickness h along the
//!    geodesic distance from the torso's deepest cell.
//! 4. [`regions`] (§4.2 grid growth): layers → connected regions, each with its L1
//!    median (a skeleton candidate) and area.
//! 5. [`graph`] (labels by area, §4.2–4.3): region tree → extremities, named head, arms,
//!    legs ([`graph::Topology`]); also the skeleton's own types.
//! 6. [`refine`] (§4.3 connection rule, eqs. 3–7; §4.4 refinement): named region
//!    chains → [`graph::CurveSkeleton`] in the body frame.
//! 7. `facing` (beyond the paper): the skeleton → up (feet to head) and front, then the skeleton mapped
//!    back to the input's frame and unit.
//!
//! Beyond the paper, for limbs that touch: [`seams`] (sheets of the surface pressed
//! together, cut from the solid before slicing), [`contact`] (contacts seen in the
//! region tree, cut and sliced again), [`limb_loop`] (a limb met from both ends, its
//! resting hand cut from what it rests on), [`grooves`] (limbs pressed along the body, parted
//! along the grooves of the cross-sections), [`resting_hand`] (an arm the slices reached
//! from its hand, turned round to start at the shoulder), [`skirt`] (legs parted only at a
//! skirt's hem, traced up to the pelvis) and [`readings`] (the retries:
//! the scan read again when its rig fails the self-check). The conductor that wires the stages, times them
//! and maps the result back to the input's frame is `decompose` ([`decompose()`] for
//! stages 1–4, [`skeletonize`] for 5–7, [`extract`] for all with the retries).
//!
//! [`paper`] is the paper's method as written, step by step (`--slicing horizontal`):
//! a separate path, so that the geodesic one stays as it is.

// The stages, in the paper's order (the declarations are kept apart so they stay so).
pub mod normalize;

pub mod voxel;

pub mod slice;

pub mod regions;

pub mod graph;

pub mod refine;

// Up and front, once the skeleton is built.
mod facing;

// Beyond the paper: parting limbs that touch, and the retries.
pub mod seams;

pub mod contact;
pub mod limb_loop;

pub mod grooves;

pub mod resting_hand;

pub mod skirt;

pub mod readings;

// The paper's method as written (horizontal slices), beside the geodesic one.
pub mod paper;

// The conductor.
mod decompose;

pub use decompose::{
    cut_contacts, cut_grooves, cut_limb_loops, decompose, keep_inside, reslice, skeletonize,
    SkeletonError, SkeletonParams, SkeletonResult, Stages,
};
pub use readings::{extract, extract_accepted, extract_parted, Reading};
