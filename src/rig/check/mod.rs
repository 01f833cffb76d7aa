//! The rig's self-check: every rig is measured against what any human body obeys before
//! anything is written, and a rig that fails a check is retried with another reading of
//! the scan or refused with the check's name. Plain data in (the rig, its curve
//! skeleton, the body's solid), a [`RigCheck`] out.
//!
//! Each check is independent of the rule that placed the joints where it can be: the
//! solid comes from the points, the chain lengths and radii from the skeleton, so a
//! joint placed by proportion on the wrong limb still fails.

use super::{Bone, Rig};
use crate::skeleton::graph::{Chain, CurveSkeleton};
use crate::skeleton::normalize::BodyFrame;
use crate::skeleton::voxel::Grid;
use glam::{IVec3, Vec3};

mod limbs;
mod reach;
use limbs::{arms_hang_check, bend_checks, limb_checks};
use reach::{bones_reach_the_body, head_reaches_the_crown};

/// The body's solid, for inside tests in the input frame.
#[derive(Clone, Copy)]
pub struct Body<'a> {
    pub frame: &'a BodyFrame,
    pub grid: &'a Grid,
    /// Depth of each cell (0 outside the body).
    pub depth: &'a [f32],
}

impl Body<'_> {
    /// How deep inside the solid `p` (input frame) lies, in input units: its distance to
    /// the nearest cell outside, 0 outside.
    pub fn depth_at(&self, p: Vec3) -> f32 {
        self.grid
            .cell_of(self.frame.to_local(p))
            .map_or(0.0, |c| self.depth[self.grid.index(c)] * self.grid.size)
    }
    /// How far `p` (input frame) lies outside the solid, in input units: 0 inside,
    /// `reach` when no solid cell is that near.
    pub fn outside_distance(&self, p: Vec3, reach: f32) -> f32 {
        let q = self.frame.to_local(p);
        let size = self.grid.size;
        let c = ((q - self.grid.origin) / size).floor();
        if !c.is_finite() {
            return reach;
        }
        let c = c.as_ivec3();
        if self.grid.contains(c) && self.depth[self.grid.index(c)] > 0.0 {
            return 0.0;
        }
        let r = (reach / size).ceil().clamp(1.0, 64.0) as i32;
        let mut best = reach;
        // Shell by shell (cells k steps away along some axis): every centre in shell k
        // lies at least k − ½ cells from q, so once the best is nearer the rest cannot win.
        for k in 1..=r {
            if best <= (k as f32 - 0.5) * size {
                break;
            }
            for dz in -k..=k {
                for dy in -k..=k {
                    let on_face = dz.abs() == k || dy.abs() == k;
                    let step = if on_face { 1 } else { 2 * k };
                    let mut dx = -k;
                    while dx <= k {
                        let m = c + IVec3::new(dx, dy, dz);
                        if self.grid.contains(m) && self.depth[self.grid.index(m)] > 0.0 {
                            best = best.min((self.grid.centre(m) - q).length());
                        }
                        dx += step;
                    }
                }
            }
        }
        best
    }
}

/// One named check: its measured value against its limit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Check {
    pub name: &'static str,
    pub passed: bool,
    /// The measured value, in the unit `limit` has.
    pub value: f32,
    pub limit: f32,
    /// 0 (at or past the limit) to 1 (where a plain standing body is).
    pub score: f32,
    /// What was measured, in a few words (which joint, which limb).
    pub detail: String,
}

/// Every check of one rig and the confidence they give it.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RigCheck {
    pub checks: Vec<Check>,
    /// 0 to 1: the weakest check's score.
    pub confidence: f32,
    /// 0 to 1: how surely the rig's shape passes ([`RigCheck::sureness_of`]), which
    /// `margins_together` checks.
    pub sureness: f32,
}

impl RigCheck {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
    pub fn failed(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.passed)
    }
    /// How surely the rig's shape passes, 0 to 1: the product of the shape checks'
    /// scores, so that several narrow margins count against it more than one. The
    /// points' density is left out: it says how sure the joints are, not whether this
    /// reading of the shape is right, and it changes with the reading's grid.
    pub fn sureness_of(checks: &[Check]) -> f32 {
        checks
            .iter()
            .filter(|c| c.name != DENSITY && c.name != TOGETHER)
            .map(|c| c.score)
            .product()
    }
    /// The verdict in a few words, for `-v`: "failed name, name", or "passed, sure
    /// 0.87 (name 0.52, …)" with the checks scoring under 0.9.
    pub fn verdict(&self) -> String {
        if !self.passed() {
            let failed: Vec<&str> = self.failed().map(|c| c.name).collect();
            return format!("failed {}", failed.join(", "));
        }
        let narrow: Vec<String> = (self.checks.iter())
            .filter(|c| c.score < 0.9)
            .map(|c| format!("{} {:.2}", c.name, c.score))
            .collect();
        format!("passed, sure {:.2} ({})", self.sureness, narrow.join(", "))
    }
    /// The failed checks in one line: "name (detail), name (detail)".
    pub fn reason(&self) -> String {
        self.failed()
            .map(|c| format!("{} ({})", c.name, c.detail))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Each joint's confidence from its placement, lowered by how far it lies outside the
/// body (0 at 4 % of the height) and by the rig's own confidence: a joint of a doubtful
/// rig is doubtful too.
pub fn joint_confidences(rig: &mut Rig, body: &Body, check: &RigCheck) {
    let h = rig.height.max(f32::MIN_POSITIVE);
    let rig_factor = 0.25 + 0.75 * check.confidence;
    for j in &mut rig.joints {
        let inside = 1.0 - (body.outside_distance(j.position, 0.05 * h) / (0.04 * h)).min(1.0);
        j.confidence = (j.confidence * inside * rig_factor).clamp(0.0, 1.0);
    }
}

/// A check that passes while `value >= limit`; `good` is where a plain body scores 1.
fn at_least(name: &'static str, value: f32, limit: f32, good: f32, detail: String) -> Check {
    let score = ((value - limit) / (good - limit)).clamp(0.0, 1.0);
    Check {
        name,
        passed: value >= limit,
        value,
        limit,
        score: if value.is_finite() { score } else { 0.0 },
        detail,
    }
}

/// A check that passes while `value <= limit`.
fn at_most(name: &'static str, value: f32, limit: f32, good: f32, detail: String) -> Check {
    let mut c = at_least(name, -value, -limit, -good, detail);
    c.value = value;
    c.limit = limit;
    c
}

/// Median body radius over the inner half of a chain (upper arm, thigh).
fn root_radius(sk: &CurveSkeleton, c: &Chain) -> f32 {
    let n = c.nodes.len().div_ceil(2).max(1);
    let mut r: Vec<f32> = c
        .nodes
        .iter()
        .take(n)
        .map(|&i| sk.nodes[i].radius)
        .collect();
    if r.is_empty() {
        return 0.0;
    }
    r.sort_by(f32::total_cmp);
    r[r.len() / 2]
}

/// What the checks need besides the rig.
pub struct Evidence<'a> {
    pub skeleton: &'a CurveSkeleton,
    pub body: Body<'a>,
    /// The up the user gave (`--up`), if any.
    pub user_up: Option<Vec3>,
    /// How many points the skeleton was extracted from.
    pub points: usize,
    /// Whether the skeleton's reading cut the body along the grooves of its
    /// cross-sections ([`crate::skeleton::grooves`]): the last resort, which asks the
    /// rig to be surer ([`GROOVES_SURENESS`]).
    pub cut_along_grooves: bool,
}

/// Measures the rig against the body. Limits are set well outside what the dev bodies,
/// their variations and the bodies of other artists measure (see the README's table),
/// so that a check fails only where a joint is far off.
pub fn check_rig(rig: &Rig, ev: &Evidence) -> RigCheck {
    let mut checks = inside_checks(rig, ev);
    checks.extend(side_checks(rig, ev.skeleton));
    checks.extend(spine_checks(rig));
    checks.extend(limb_checks(ev.skeleton, rig.height));
    checks.push(arms_hang_check(ev.skeleton, rig));
    checks.extend(bend_checks(rig));
    checks.extend(ev.user_up.map(|u| head_up_check(rig, u)));
    checks.push(bones_reach_the_body(rig, &ev.body));
    checks.extend(head_reaches_the_crown(rig, &ev.body));
    let sureness = RigCheck::sureness_of(&checks);
    checks.push(margins_together(sureness, ev.cut_along_grooves));
    checks.push(density_check(ev));
    let confidence = checks.iter().map(|c| c.score).fold(1.0f32, f32::min);
    RigCheck {
        checks,
        confidence,
        sureness,
    }
}

/// The rig's height (never zero) and a joint's position (NaN when it has none).
fn height_and_pos(rig: &Rig) -> (f32, impl Fn(Bone) -> Vec3 + '_) {
    let pos = |b: Bone| rig.get(b).map_or(Vec3::NAN, |j| j.position);
    (rig.height.max(f32::MIN_POSITIVE), pos)
}

/// Every joint inside the body, within a tolerance for thin parts and the grid; and
/// no bone with more than a quarter of its length well outside.
fn inside_checks(rig: &Rig, ev: &Evidence) -> Vec<Check> {
    let (h, _) = height_and_pos(rig);
    let (worst_joint, worst_out) = rig
        .joints
        .iter()
        .map(|j| (j.bone, ev.body.outside_distance(j.position, 0.2 * h)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Bone::Hips, 0.0));
    // Bones: the share of each bone's length more than 3 % of height outside.
    let (worst_bone, worst_share) = rig
        .joints
        .iter()
        .filter_map(|j| {
            j.parent
                .map(|p| (j.bone, rig.joints[p].position, j.position))
        })
        .map(|(b, a, c)| {
            let n = 12;
            let out = (0..=n)
                .filter(|&k| {
                    let p = a.lerp(c, k as f32 / n as f32);
                    ev.body.outside_distance(p, 0.05 * h) > 0.03 * h
                })
                .count();
            (b, out as f32 / (n + 1) as f32)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Bone::Hips, 0.0));
    vec![
        at_most(
            "joints_inside",
            worst_out / h,
            0.04,
            0.01,
            format!(
                "{} {:.1} % of height outside",
                worst_joint.vrm(),
                100.0 * worst_out / h
            ),
        ),
        at_most(
            "bones_inside",
            worst_share,
            0.25,
            0.0,
            format!(
                "the bone to {} {:.0} % outside",
                worst_bone.vrm(),
                100.0 * worst_share
            ),
        ),
    ]
}

/// The hip joints: the left one on the left, both under the skeleton's torso line (its
/// lower third), not beside it; each shoulder on its own side of the neck.
fn side_checks(rig: &Rig, sk: &CurveSkeleton) -> Vec<Check> {
    let (h, pos) = height_and_pos(rig);
    let left = rig.up.cross(rig.front).normalize_or(Vec3::X);
    let torso = sk.chain_points(&sk.torso);
    let mut lower: Vec<f32> = torso
        .iter()
        .take(torso.len().div_ceil(3))
        .map(|p| p.dot(left))
        .collect();
    lower.sort_by(f32::total_cmp);
    let (hl, hr) = (pos(Bone::LeftUpperLeg), pos(Bone::RightUpperLeg));
    let hips_apart = (hl - hr).dot(left) / h;
    let midline = lower
        .get(lower.len() / 2)
        .copied()
        .unwrap_or(pos(Bone::Hips).dot(left));
    let off = ((hl + hr).dot(left) * 0.5 - midline).abs() / h;
    let neck_mid = pos(Bone::Neck).dot(left);
    let shoulders = (pos(Bone::LeftUpperArm).dot(left) - neck_mid)
        .min(neck_mid - pos(Bone::RightUpperArm).dot(left))
        / h;
    vec![
        at_least(
            "hips_apart",
            hips_apart,
            0.03,
            0.09,
            format!(
                "the left hip {:.1} % of height left of the right",
                100.0 * hips_apart
            ),
        ),
        at_most(
            "hips_under_the_torso",
            off,
            0.08,
            0.01,
            format!(
                "the hips {:.1} % of height beside the torso line",
                100.0 * off
            ),
        ),
        at_least(
            "shoulders_on_their_sides",
            shoulders,
            0.04,
            0.08,
            format!(
                "a shoulder joint {:.1} % of height from the midline",
                100.0 * shoulders
            ),
        ),
    ]
}

/// The spine runs away from the hips (spine, chest, neck, head each farther), and the
/// feet lie below the hips along the body's up (from the ankles to the neck): a "foot"
/// up by the head is an arm or a knee taken for a leg.
fn spine_checks(rig: &Rig) -> Vec<Check> {
    let (h, pos) = height_and_pos(rig);
    let hp = pos(Bone::Hips);
    let order = [
        Bone::Spine,
        Bone::Chest,
        Bone::UpperChest,
        Bone::Neck,
        Bone::Head,
    ]
    .windows(2)
    .map(|w| ((pos(w[1]) - hp).length() - (pos(w[0]) - hp).length()) / h)
    .fold(f32::INFINITY, f32::min);
    let drop = [Bone::LeftFoot, Bone::RightFoot]
        .map(|b| (hp - pos(b)).dot(rig.up) / h)
        .into_iter()
        .fold(f32::INFINITY, f32::min);
    vec![
        at_least(
            "spine_runs_to_the_head",
            order,
            0.0,
            0.04,
            format!("a spine step of {:.1} % of height", 100.0 * order),
        ),
        at_least(
            "feet_below_the_hips",
            drop,
            0.0,
            0.3,
            format!(
                "a foot {:.0} % of height {} the hips",
                100.0 * drop.abs(),
                if drop >= 0.0 { "below" } else { "above" }
            ),
        ),
    ]
}

/// With `--up` given, the head is at its top end.
fn head_up_check(rig: &Rig, up: Vec3) -> Check {
    let (h, pos) = height_and_pos(rig);
    let u = up.normalize_or(rig.up);
    let rise = (pos(Bone::Head) - pos(Bone::Hips)).dot(u) / h;
    at_least(
        "head_up_as_given",
        rise,
        0.1,
        0.3,
        format!(
            "the head {:.0} % of height {} the hips along --up",
            100.0 * rise.abs(),
            if rise >= 0.0 { "above" } else { "below" }
        ),
    )
}

/// The check of the other checks' margins together.
const TOGETHER: &str = "margins_together";

/// Several checks near their limits at once: each passes, but a right rig is rarely
/// narrow on many. The product of the shape checks' scores (`sureness`) was at least
/// 0.022 on the 344 right rigs of every set that pass the other checks, and the limit
/// lies below that: a tree pose's
/// leg chain run from the foot to the pelvis (26 % off) had 0.0008, five checks narrow
/// at once; an arm chain stopped at the chest (a hand 15.8 % off) 0.010.
fn margins_together(sureness: f32, cut_along_grooves: bool) -> Check {
    let (limit, good, why) = if cut_along_grooves {
        let why = format!(", and a body cut along its grooves needs {GROOVES_SURENESS}");
        (GROOVES_SURENESS, 0.6, why)
    } else {
        (0.015, 0.1, String::new())
    };
    at_least(
        TOGETHER,
        sureness,
        limit,
        good,
        format!("the checks' margins multiply to {sureness:.3}{why}"),
    )
}

/// The sureness a rig needs when its skeleton was read with the body cut along the
/// grooves of its cross-sections. That reading is the last resort: it cuts wherever
/// two parts meet at a crease, and so also where a hand lies on a thigh or a bowed torso
/// folds; the rigs it wrote 15–54 % off measured 0.03 and 0.26, the right ones it
/// rescued 0.31–1.00 and three at 0.05–0.24 (refused by this), on the hard-pose,
/// clothed, held-out and scanner sets.
pub const GROOVES_SURENESS: f32 = 0.3;

/// The check of the points' density, which only lowers the confidence.
const DENSITY: &str = "point_density";

/// Points per cell of the body's outer layer: a sparse cloud places joints less surely
/// (at 15,000 points a hip can be 10 % off), which only the confidence says.
fn density_check(ev: &Evidence) -> Check {
    let shell = ev
        .body
        .depth
        .iter()
        .filter(|&&d| d > 0.0 && d < 1.5)
        .count()
        .max(1);
    let density = ev.points as f32 / shell as f32;
    at_least(
        DENSITY,
        density,
        0.0,
        3.0,
        format!("{density:.1} points per surface cell (confidence only)"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_run_from_limit_to_good() {
        let c = at_least("x", 0.5, 0.0, 1.0, String::new());
        assert!(c.passed);
        assert!((c.score - 0.5).abs() < 1e-6);
        let c = at_most("y", 2.0, 1.0, 0.0, String::new());
        assert!(!c.passed);
        assert_eq!(c.score, 0.0);
        assert_eq!(c.value, 2.0);
        let c = at_most("z", 0.25, 1.0, 0.0, String::new());
        assert!(c.passed);
        assert!((c.score - 0.75).abs() < 1e-6);
    }

    #[test]
    fn many_narrow_margins_fail_together_and_density_does_not_count() {
        let narrow = |name| at_least(name, 0.3, 0.0, 1.0, String::new());
        // Three checks each at 0.3 of their margin: 0.027 together, passes.
        let three: Vec<Check> = vec![narrow("a"), narrow("b"), narrow("c")];
        let s = RigCheck::sureness_of(&three);
        assert!((s - 0.027).abs() < 1e-4 && margins_together(s, false).passed);
        // Five at once: 0.0024, fails.
        let mut five = three.clone();
        five.extend([narrow("d"), narrow("e")]);
        assert!(!margins_together(RigCheck::sureness_of(&five), false).passed);
        // The points' density and the check itself are left out of the product.
        let mut with = three.clone();
        with.push(at_least(DENSITY, 0.0, 0.0, 3.0, String::new()));
        with.push(at_least(TOGETHER, 0.0, 0.01, 0.1, String::new()));
        assert_eq!(RigCheck::sureness_of(&with), s);
    }

    /// The stick figure of the humanoid tests with a solid of 6 cm around every edge,
    /// and its rig (1.8 tall, y up, z front, +x left).
    fn stick_body() -> (CurveSkeleton, Grid, Vec<f32>, Rig) {
        let v = Vec3::new;
        let free = crate::rig::stick::FREE_ARM;
        let mut sk = crate::rig::stick::stick_skeleton(&free);
        // Thighs thicker than arms, as on a person.
        for n in &mut sk.nodes {
            if n.part == crate::skeleton::graph::Part::Leg {
                n.radius = 0.07;
            }
        }
        let grid = Grid::covering(v(-0.5, -0.1, -0.4), v(0.5, 1.9, 0.4), 0.02);
        let segments: Vec<[Vec3; 2]> = sk
            .edges
            .iter()
            .map(|e| [sk.nodes[e[0]].position, sk.nodes[e[1]].position])
            .collect();
        let depth = (0..grid.len())
            .map(|i| {
                let c = grid.centre(grid.cell(i));
                let near = segments.iter().any(|[a, b]| {
                    (crate::geometry::closest_on_segment(c, *a, *b) - c).length() < 0.06
                });
                if near {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let rig = crate::rig::build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
        (sk, grid, depth, rig)
    }

    fn run(
        sk: &CurveSkeleton,
        grid: &Grid,
        depth: &[f32],
        rig: &Rig,
        up: Option<Vec3>,
    ) -> RigCheck {
        let frame = BodyFrame {
            origin: Vec3::ZERO,
            rotation: glam::Mat3::IDENTITY,
        };
        let ev = Evidence {
            skeleton: sk,
            body: Body {
                frame: &frame,
                grid,
                depth,
            },
            user_up: up,
            points: 100_000,
            cut_along_grooves: false,
        };
        check_rig(rig, &ev)
    }

    #[test]
    fn a_body_cut_along_its_grooves_needs_a_surer_rig() {
        let plain = margins_together(0.2, false);
        let grooved = margins_together(0.2, true);
        assert!(plain.passed && !grooved.passed, "{}", grooved.detail);
        assert!(margins_together(0.5, true).passed);
    }

    #[test]
    fn an_arm_leaving_the_waist_must_hang_down_from_it() {
        let v = Vec3::new;
        let arms_hang = |arm: &[Vec3]| {
            let sk = crate::rig::stick::stick_skeleton(arm);
            let rig = crate::rig::build_rig(&sk, Vec3::Y, Vec3::Z, 1.8);
            arms_hang_check(&sk, &rig)
        };
        // An arm against the side: its chain leaves the torso low and runs down.
        let resting = arms_hang(&[v(0.0, 1.1, 0.0), v(0.2, 1.08, 0.0), v(0.24, 0.85, 0.0)]);
        assert!(resting.passed, "{}", resting.detail);
        // A hand on the hip: the chain leaves the waist at the hand and climbs to the
        // elbow.
        let akimbo = arms_hang(&[v(0.0, 1.1, 0.0), v(0.2, 1.1, -0.02), v(0.32, 1.45, -0.1)]);
        assert!(!akimbo.passed, "{}", akimbo.detail);
        assert!(akimbo.detail.contains("above"), "{}", akimbo.detail);
    }

    #[test]
    fn an_arm_that_stops_at_the_elbow_does_not_reach_the_hand() {
        let v = Vec3::new;
        let reach = |arm: &[Vec3]| {
            let sk = crate::rig::stick::stick_skeleton(arm);
            limb_checks(&sk, 1.8)
                .into_iter()
                .find(|c| c.name == "arms_reach_the_hands")
                .map(|c| (c.passed, c.value))
        };
        let whole = crate::rig::stick::FREE_ARM;
        let (ok, full) = reach(&whole).unwrap_or((false, 0.0));
        assert!(ok, "{full}");
        // The arm ends at the elbow: forearm and hand fused to the hip and cut away.
        let (ok, short) = reach(&[whole[0], whole[1], v(0.22, 1.2, 0.0)]).unwrap_or((true, 1.0));
        assert!(!ok && short < full, "{short}");
    }

    #[test]
    fn a_leg_whose_chain_crosses_a_folded_knee_is_too_short() {
        let leg_check = |sk: &CurveSkeleton| {
            limb_checks(sk, 1.8)
                .into_iter()
                .find(|c| c.name == "legs_long_enough")
                .map(|c| (c.passed, c.value))
        };
        let sk = crate::rig::stick::stick_skeleton(&crate::rig::stick::FREE_ARM);
        let (ok, whole) = leg_check(&sk).unwrap_or((false, 0.0));
        assert!(ok, "{whole}");
        // The right leg's chain stops at mid-thigh and jumps to the foot (a calf
        // pressed on the thigh, the knee's loop lost): its tip is pulled up to there.
        let mut cut = sk.clone();
        cut.tips[4] = Vec3::new(-0.1, 0.6, 0.1);
        let keep = cut.legs[1].nodes.len() / 3;
        cut.legs[1].nodes.truncate(keep);
        let (ok, short) = leg_check(&cut).unwrap_or((true, 1.0));
        assert!(!ok && short < 0.48, "{short}");
    }

    #[test]
    fn a_folded_forearm_a_slid_elbow_a_short_arm_and_a_knee_off_its_place_fail() {
        let (_, _, _, rig) = stick_body();
        let bends = |r: &Rig| {
            bend_checks(r)
                .into_iter()
                .filter(|c| !c.passed)
                .map(|c| c.name)
                .collect::<Vec<_>>()
        };
        assert!(bends(&rig).is_empty(), "{:?}", bends(&rig));
        let at = |r: &Rig, b: Bone| r.index(b).unwrap_or(0);
        // The "hand" back up beside the hanging upper arm, 20° from it.
        let mut folded = rig.clone();
        let (e, hd) = (at(&rig, Bone::LeftLowerArm), at(&rig, Bone::LeftHand));
        let elbow = folded.joints[e].position;
        folded.joints[hd].position = elbow + Vec3::new(0.0, 0.25, 0.08);
        assert_eq!(bends(&folded), ["forearms_not_folded_on_hanging_arms"]);
        // The same fold with the upper arm raised (a hand on the head) is a pose.
        let s = at(&rig, Bone::LeftUpperArm);
        let shoulder = folded.joints[s].position;
        folded.joints[e].position = shoulder + Vec3::new(0.25, 0.15, 0.0);
        folded.joints[hd].position = shoulder + Vec3::new(0.05, 0.25, 0.0);
        assert!(bends(&folded).is_empty(), "{:?}", bends(&folded));
        // A knee two thirds of the way down to the ankle.
        let mut low_knee = rig.clone();
        let (hip, k, f) = (
            at(&rig, Bone::LeftUpperLeg),
            at(&rig, Bone::LeftLowerLeg),
            at(&rig, Bone::LeftFoot),
        );
        let (ph, pf) = (rig.joints[hip].position, rig.joints[f].position);
        low_knee.joints[k].position = ph.lerp(pf, 0.7);
        assert_eq!(bends(&low_knee), ["thighs_as_long_as_shins"]);
        // A knee put at the hip (a chain across a folded knee).
        let mut high_knee = rig.clone();
        high_knee.joints[k].position = ph.lerp(pf, 0.08);
        assert_eq!(
            bends(&high_knee),
            ["thighs_not_shorter_than_half_the_shins"]
        );
        // An elbow slid a quarter of the way down from the shoulder, then three quarters.
        let (ps, ph) = (rig.joints[s].position, rig.joints[hd].position);
        for t in [0.25, 0.75] {
            let mut slid = rig.clone();
            slid.joints[e].position = ps.lerp(ph, t);
            assert_eq!(bends(&slid), ["upper_arms_as_long_as_forearms"], "{t}");
        }
        // An arm folded into half its length (a loop closed on the head, read short).
        let mut short = rig.clone();
        for b in [e, hd] {
            short.joints[b].position = ps.lerp(rig.joints[b].position, 0.45);
        }
        assert_eq!(bends(&short), ["arm_bones_long_enough"]);
    }

    #[test]
    fn a_plain_rig_passes_and_a_broken_one_names_its_check() {
        let (sk, grid, depth, rig) = stick_body();
        let ok = run(&sk, &grid, &depth, &rig, Some(Vec3::Y));
        assert!(ok.passed(), "{}", ok.reason());
        assert!(ok.confidence > 0.3, "{}", ok.confidence);

        // Hip joints crossed: the left one on the right.
        let mut crossed = rig.clone();
        let (l, r) = (
            crossed.index(Bone::LeftUpperLeg).unwrap_or(0),
            crossed.index(Bone::RightUpperLeg).unwrap_or(0),
        );
        let (pl, pr) = (crossed.joints[l].position, crossed.joints[r].position);
        crossed.joints[l].position = pr;
        crossed.joints[r].position = pl;
        let c = run(&sk, &grid, &depth, &crossed, None);
        assert!(!c.passed());
        assert!(c.reason().contains("hips_apart"), "{}", c.reason());
        assert_eq!(c.confidence, 0.0);

        // Upside down for the user's up.
        let c = run(&sk, &grid, &depth, &rig, Some(-Vec3::Y));
        assert!(c.reason().contains("head_up_as_given"), "{}", c.reason());
    }

    #[test]
    fn an_elbow_behind_the_back_fails_and_is_settled_into_the_arm() {
        let (sk, grid, depth, rig) = stick_body();
        let mut bent = rig.clone();
        let e = bent.index(Bone::LeftLowerArm).unwrap_or(0);
        bent.joints[e].position += Vec3::new(0.0, 0.0, -0.25);
        let c = run(&sk, &grid, &depth, &bent, None);
        assert!(c.reason().contains("joints_inside"), "{}", c.reason());
        let frame = BodyFrame {
            origin: Vec3::ZERO,
            rotation: glam::Mat3::IDENTITY,
        };
        let body = Body {
            frame: &frame,
            grid: &grid,
            depth: &depth,
        };
        crate::rig::settle_middle_joints(&mut bent, &sk, |p| body.outside_distance(p, 0.4), 0.02);
        let c = run(&sk, &grid, &depth, &bent, None);
        assert!(c.passed(), "{}", c.reason());
        let moved = bent.joints[e].position;
        assert!(
            (moved - rig.joints[e].position).length() < 0.1,
            "elbow at {moved}"
        );
    }

    #[test]
    fn a_head_bone_that_stops_short_of_the_crown_fails() {
        let (sk, grid, depth, rig) = stick_body();
        let crown = |r: &Rig| {
            run(&sk, &grid, &depth, r, None)
                .checks
                .into_iter()
                .find(|c| c.name == "head_reaches_the_crown")
                .map(|c| (c.passed, c.value))
        };
        let (ok, whole) = crown(&rig).unwrap_or((false, 1.0));
        assert!(ok && whole < 0.015, "{whole}");
        // The head's chain stopped 12 cm below the top of the head: the crown, the
        // standing height and the skull base all low.
        let mut short = rig.clone();
        let head = short.index(Bone::Head).unwrap_or(0);
        short.joints[head].tail -= Vec3::Y * 0.12;
        let (ok, low) = crown(&short).unwrap_or((true, 0.0));
        assert!(!ok && low > 0.04, "{low}");
    }

    #[test]
    fn outside_distance_of_a_box() {
        let frame = BodyFrame {
            origin: Vec3::ZERO,
            rotation: glam::Mat3::IDENTITY,
        };
        let grid = Grid::covering(Vec3::ZERO, Vec3::splat(1.0), 0.1);
        let depth: Vec<f32> = (0..grid.len())
            .map(|i| {
                let c = grid.centre(grid.cell(i));
                if c.cmpge(Vec3::splat(0.2)).all() && c.cmple(Vec3::splat(0.8)).all() {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let body = Body {
            frame: &frame,
            grid: &grid,
            depth: &depth,
        };
        assert_eq!(body.outside_distance(Vec3::splat(0.5), 1.0), 0.0);
        let d = body.outside_distance(Vec3::new(0.5, 0.5, 1.1), 1.0);
        assert!((0.25..0.4).contains(&d), "{d}");
        assert_eq!(body.outside_distance(Vec3::new(9.0, 9.0, 9.0), 0.5), 0.5);
    }
}
