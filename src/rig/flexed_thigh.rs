//! The hip and knee joints of a flexed thigh, from the body's own shape (issue #12's
//! rules for the hip at the femoral head and the knee between the condyles, for the
//! seated and knee-up poses where the chain's junction and its rounded corner miss them).

use super::polyline::Polyline;
use glam::Vec3;

/// How far inside the front of a flexed knee its joint lies, in thigh depths (the
/// thigh's axis's depth inside the thigh): the condyles' centre behind the kneecap.
const KNEE_IN: f32 = 0.6;

/// The joints a flexed thigh gives: the hip (femoral head) and the knee, both on the
/// thigh's axis.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FlexedThigh {
    pub hip: Vec3,
    pub knee: Vec3,
}

/// What a leg's thigh axis ([`thigh_axis`], read once for both rules) gives: the hip and
/// knee of a thigh flexed forward ([`flexed_thigh`]), else, when `fold` allows it, the
/// knee of a leg folded hard ([`folded_knee`]).
pub(crate) fn thigh_joints(
    pl: &Polyline,
    s_knee: f32,
    trunk_up: Vec3,
    back: Vec3,
    h: f32,
    depth_at: &dyn Fn(Vec3) -> f32,
    fold: bool,
) -> (Option<FlexedThigh>, Option<Vec3>) {
    let Some(axis) = thigh_axis(pl, s_knee, h, depth_at) else {
        return (None, None);
    };
    let flexed = flexed_thigh(pl, s_knee, &axis, trunk_up, back, h, depth_at);
    let folded = (flexed.is_none() && fold)
        .then(|| folded_knee(pl, s_knee, &axis, h, depth_at))
        .flatten();
    (flexed, folded)
}

/// The hip joint of a thigh flexed forward against the trunk (seated, a knee raised), or
/// none for any other thigh. The slices through a flexed hip take in the thigh's root,
/// and the chain's junction, pulled into the fold, lies in front of and above the joint
/// (4–9 % of the height on the seated bodies here). The femoral head lies on the thigh's
/// axis traced back from the knee, as deep inside the buttock as the thigh's axis lies
/// inside the thigh: that far back from where the axis leaves the body. The axis runs
/// through the deepest points of the thigh's sections 4–12 % of the height above the
/// knee (the chain itself bows towards the fold). Taken where that axis points back
/// (within 45° of `back`, the body's back) and makes at least 45° with the trunk, and lands
/// 15–32 % of the height from the knee. The knee lies on the same axis, `KNEE_IN` thigh
/// depths inside where it leaves the front of the knee: the chain rounds the bend
/// inside it, 2–6 % of the height behind and below the joint (a knee that would move
/// more than 8 % stays). `pl` runs from the leg's
/// tip, `s_knee` is the knee's arc on it, `depth_at` gives the depth inside the body.
fn flexed_thigh(
    pl: &Polyline,
    s_knee: f32,
    axis: &ThighAxis,
    trunk_up: Vec3,
    back: Vec3,
    h: f32,
    depth_at: &dyn Fn(Vec3) -> f32,
) -> Option<FlexedThigh> {
    let knee = pl.at(s_knee);
    let u = axis.u;
    let flexed =
        u.dot(trunk_up) < 45f32.to_radians().cos() && u.dot(back) >= 45f32.to_radians().cos();
    if !flexed {
        return None;
    }
    let hip = axis.leaves(u, h, depth_at)? - u * axis.radius;
    // A knee more than 8 % of the height from the chain's bend stays at the bend: the
    // axis ran on through something touching the knee's front (a hand on it).
    let front = axis.knee_front(h, depth_at)?;
    let knee_on_axis = if (front - knee).length() <= 0.08 * h {
        front
    } else {
        knee
    };
    (0.15 * h..=0.32 * h)
        .contains(&(hip - knee).length())
        .then_some(FlexedThigh {
            hip,
            knee: knee_on_axis,
        })
}

/// The knee of a leg folded hard, the shin turned back along the thigh (a foot set on
/// the other knee, a tree pose; squatting): the chain cuts across the fold, 8–12 % of the
/// height inside the knee on FAUST's tree poses, and the bend of the chain is no joint.
/// The knee lies on the thigh's axis ([`thigh_axis`]), `KNEE_IN` thigh depths inside
/// where the axis leaves the knee's front, as for a flexed thigh. Taken where the thigh's
/// axis and the shin's line (the chain 4–12 % of the height below the knee) make less than
/// `FOLDED` degrees (or the chain itself folds that sharply near the knee's arc), and
/// the knee so found lies within 15 % of the height of the chain's.
fn folded_knee(
    pl: &Polyline,
    s_knee: f32,
    axis: &ThighAxis,
    h: f32,
    depth_at: &dyn Fn(Vec3) -> f32,
) -> Option<Vec3> {
    // Down the shin, from the knee's side (the line fitted from the ankle up, turned).
    let shin = -course(pl, s_knee - 0.12 * h, s_knee - 0.04 * h)?;
    // The fold is also looked for on the chain itself, within 8 % of the height of the
    // knee's arc: a knee read by a shin's length along a chain that cuts the fold lands
    // up the thigh, where the thigh's axis and the line below it are nearly straight
    // (92° on a FAUST tree pose whose chain folds by 46° 4 % of the height lower).
    let sharpest = (-4..=4)
        .filter_map(|k| chain_fold(pl, s_knee + 0.02 * h * k as f32, h))
        .fold(f32::INFINITY, f32::min);
    let angle = axis
        .u
        .dot(shin)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
        .min(sharpest);
    if angle >= FOLDED {
        return None;
    }
    // A thigh thinner than any (a sparse scan's shallow solid, an arm read as a leg)
    // gives no axis to trust: 0.049–0.067 of the height on the tree poses here, 0.014
    // and 0.023 where the knee so moved went 5–11 % off.
    if axis.radius < MIN_THIGH_DEPTH * h {
        return None;
    }
    let knee = axis.knee_front(h, depth_at)?;
    ((knee - pl.at(s_knee)).length() <= 0.15 * h).then_some(knee)
}

/// The angle in degrees between the chain's course 4–12 % of the height either side of
/// arc `s` (180 straight), or none where a side runs off the chain.
fn chain_fold(pl: &Polyline, s: f32, h: f32) -> Option<f32> {
    let up = course(pl, s + 0.04 * h, s + 0.12 * h)?;
    let down = course(pl, s - 0.04 * h, s - 0.12 * h)?;
    Some(up.dot(down).clamp(-1.0, 1.0).acos().to_degrees())
}

/// The chain's direction from arc `a` towards arc `b`: the line fitted to nine points
/// between them, or none where either runs off the chain.
fn course(pl: &Polyline, a: f32, b: f32) -> Option<Vec3> {
    if a.min(b) < 0.0 || a.max(b) > pl.length() {
        return None;
    }
    let (_, d) = pl.line_through((0..=8).map(|k| a + (b - a) * k as f32 / 8.0))?;
    Some(d * d.dot(pl.at(b) - pl.at(a)).signum())
}

/// The thinnest thigh (its axis's depth, as a share of the height) a folded knee is
/// read from.
const MIN_THIGH_DEPTH: f32 = 0.035;

/// The widest angle between a thigh's axis and its shin that counts as folded, in
/// degrees: a straight leg makes 180, a seated one about 90, FAUST's tree poses 35–60.
const FOLDED: f32 = 70.0;

/// A thigh's axis: through the deepest points of the thigh's sections 4–12 % of the
/// height above the knee at arc `s_knee` (the chain itself bows towards a fold), `u`
/// pointing to the hip, with the thigh's depth there.
struct ThighAxis {
    mean: Vec3,
    u: Vec3,
    radius: f32,
}

impl ThighAxis {
    /// Where the axis, from its middle along `dir`, first leaves the body.
    fn leaves(&self, dir: Vec3, h: f32, depth_at: &dyn Fn(Vec3) -> f32) -> Option<Vec3> {
        (1..=200)
            .map(|k| self.mean + dir * (k as f32 * 0.003 * h))
            .find(|&p| depth_at(p) <= 0.0)
    }
    /// The knee on the axis: `KNEE_IN` thigh depths inside where it leaves the knee.
    fn knee_front(&self, h: f32, depth_at: &dyn Fn(Vec3) -> f32) -> Option<Vec3> {
        Some(self.leaves(-self.u, h, depth_at)? + self.u * (KNEE_IN * self.radius))
    }
}

fn thigh_axis(
    pl: &Polyline,
    s_knee: f32,
    h: f32,
    depth_at: &dyn Fn(Vec3) -> f32,
) -> Option<ThighAxis> {
    let (lo, hi) = (s_knee + 0.04 * h, s_knee + 0.12 * h);
    let chain_dir = course(pl, lo, hi)?;
    let arcs = || (0..=8).map(move |k| lo + (hi - lo) * k as f32 / 8.0);
    let centres: Vec<Vec3> = arcs()
        .filter_map(|s| deepest_in_section(pl.at(s), chain_dir, 0.07 * h, depth_at))
        .collect();
    if centres.len() < 5 {
        return None;
    }
    let fit = crate::skeleton::normalize::pca(&centres);
    let u = fit.axes[0] * fit.axes[0].dot(chain_dir).signum();
    if !u.is_finite() {
        return None;
    }
    let mut radii: Vec<f32> = centres.iter().map(|&c| depth_at(c)).collect();
    radii.sort_by(f32::total_cmp);
    let radius = radii[radii.len() / 2];
    (radius > 0.0).then_some(ThighAxis {
        mean: fit.mean,
        u,
        radius,
    })
}

/// The middle of the deepest part of the body's section through `p` square to `u`,
/// within `reach` of `p`: the centroid of the samples at least 0.8 of the deepest.
fn deepest_in_section(
    p: Vec3,
    u: Vec3,
    reach: f32,
    depth_at: &dyn Fn(Vec3) -> f32,
) -> Option<Vec3> {
    const N: i32 = 12;
    let a = u.any_orthonormal_vector();
    let b = u.cross(a);
    let step = reach / N as f32;
    let samples: Vec<(Vec3, f32)> = (-N..=N)
        .flat_map(|i| (-N..=N).map(move |j| (i, j)))
        .map(|(i, j)| {
            let q = p + a * (i as f32 * step) + b * (j as f32 * step);
            (q, depth_at(q))
        })
        .collect();
    let deepest = samples.iter().map(|s| s.1).fold(0.0, f32::max);
    if deepest <= 0.0 {
        return None;
    }
    let near: Vec<Vec3> = samples
        .iter()
        .filter(|s| s.1 >= 0.8 * deepest)
        .map(|s| s.0)
        .collect();
    Some(near.iter().copied().sum::<Vec3>() / near.len() as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Depth inside a union of capsules (segment a–b, radius r).
    fn capsules(p: Vec3, caps: &[(Vec3, Vec3, f32)]) -> f32 {
        caps.iter()
            .map(|&(a, b, r)| r - (p - crate::geometry::closest_on_segment(p, a, b)).length())
            .fold(0.0, f32::max)
    }

    /// A seated body: a trunk up y, a thigh forward along z at x = 0.1, a shin down.
    fn seated(p: Vec3) -> f32 {
        let v = Vec3::new;
        capsules(
            p,
            &[
                (v(0.0, 0.05, 0.0), v(0.0, 0.7, 0.0), 0.15),
                (v(0.1, 0.0, -0.05), v(0.1, 0.0, 0.45), 0.08),
                (v(0.1, 0.0, 0.45), v(0.1, -0.45, 0.45), 0.06),
            ],
        )
    }

    #[test]
    fn a_seated_thighs_hip_lies_on_its_axis_behind_the_chains_junction() {
        let v = Vec3::new;
        // From the foot up the shin, then back along the thigh, bowing up into the fold
        // to a junction 10 cm above and 15 cm in front of the thigh's end.
        let mut pts = vec![v(0.1, -0.45, 0.47), v(0.1, 0.0, 0.45)];
        pts.extend((1..=8).map(|k| {
            let t = k as f32 / 8.0;
            v(0.1 - 0.1 * t, 0.1 * t * t, 0.45 - 0.35 * t)
        }));
        let pl = Polyline::new(pts);
        let s_knee = pl.arc_at_nearest_vertex(v(0.1, 0.0, 0.45)).unwrap_or(0.0);
        let (thigh, _) = thigh_joints(&pl, s_knee, Vec3::Y, -Vec3::Z, 1.8, &seated, true);
        let FlexedThigh { hip, knee } = thigh.expect("a flexed thigh");
        // On the thigh's axis (x = 0.1, y = 0), a thigh's depth in from its rear end.
        assert!((hip.x - 0.1).abs() < 0.015 && hip.y.abs() < 0.015, "{hip}");
        assert!((hip.z - (-0.13 + 0.08)).abs() < 0.02, "{hip}");
        assert!(seated(hip) > 0.0, "{hip}");
        // The knee on the axis too, in from the knee's front (z = 0.45 + 0.08) by 0.6 of
        // the thigh's 8 cm depth.
        assert!(
            (knee.x - 0.1).abs() < 0.015 && knee.y.abs() < 0.015,
            "{knee}"
        );
        assert!((knee.z - (0.53 - 0.6 * 0.08)).abs() < 0.015, "{knee}");
    }

    #[test]
    fn a_thigh_along_the_trunk_is_left_to_the_chain() {
        let v = Vec3::new;
        let standing = |p: Vec3| {
            capsules(
                p,
                &[
                    (v(0.0, 0.9, 0.0), v(0.0, 1.5, 0.0), 0.15),
                    (v(0.1, 0.5, 0.0), v(0.1, 0.95, 0.0), 0.08),
                ],
            )
        };
        let pl = Polyline::new(
            (0..=10)
                .map(|k| v(0.1, 0.5 + 0.05 * k as f32, 0.0))
                .collect(),
        );
        assert!(
            thigh_joints(&pl, 0.0, Vec3::Y, -Vec3::Z, 1.0, &standing, true)
                .0
                .is_none()
        );
        // Nor a thigh raised sideways (a tree pose): its axis does not point back.
        let side = Polyline::new(
            (0..=10)
                .map(|k| v(0.5 - 0.04 * k as f32, 0.9, 0.0))
                .collect(),
        );
        let tree = |p: Vec3| {
            capsules(
                p,
                &[
                    (v(0.0, 0.9, 0.0), v(0.0, 1.5, 0.0), 0.15),
                    (v(0.1, 0.9, 0.0), v(0.5, 0.9, 0.0), 0.08),
                ],
            )
        };
        assert!(
            thigh_joints(&side, 0.0, Vec3::Y, -Vec3::Z, 1.0, &tree, true)
                .0
                .is_none()
        );
    }

    #[test]
    fn a_folded_knee_lies_out_at_the_fold_not_on_the_chain_across_it() {
        let v = Vec3::new;
        // A tree pose's raised leg: the thigh out to the side and down to the knee, the
        // shin folded back (48°) to the foot on the other knee.
        let (hip, knee, ankle) = (v(0.1, 0.9, 0.0), v(0.5, 0.65, 0.0), v(0.15, 0.55, 0.0));
        let body = |p: Vec3| capsules(p, &[(hip, knee, 0.07), (knee, ankle, 0.05)]);
        // The chain cuts across the fold, 8 cm inside the knee.
        let inside =
            knee + ((hip - knee).normalize() + (ankle - knee).normalize()).normalize() * 0.08;
        let pts: Vec<Vec3> = (0..=10)
            .map(|k| ankle.lerp(inside, k as f32 / 10.0))
            .chain((1..=10).map(|k| inside.lerp(hip, k as f32 / 10.0)))
            .collect();
        let pl = Polyline::new(pts);
        let s_knee = pl.arc_at_nearest_vertex(inside).unwrap_or(0.0);
        // The thigh points up and out, not back: no flexed thigh, so the fold is read.
        let folded = |s: f32, body: &dyn Fn(Vec3) -> f32, pl: &Polyline| {
            thigh_joints(pl, s, Vec3::Y, -Vec3::Z, 1.7, body, true).1
        };
        let found = folded(s_knee, &body, &pl).expect("a folded knee");
        assert!(found.distance(knee) < 0.04, "{found} for {knee}");
        // A knee first read 6 % of the height up the thigh finds the fold all the same.
        let late = folded(s_knee + 0.06 * 1.7, &body, &pl).expect("a folded knee");
        assert!(late.distance(knee) < 0.04, "{late} for {knee}");
        // The same chain straightened: a leg that is not folded keeps its chain's knee.
        let straight = Polyline::new(
            (0..=20)
                .map(|k| v(0.1, 0.9 - 0.045 * k as f32, 0.0))
                .collect(),
        );
        let column = |p: Vec3| capsules(p, &[(v(0.1, 0.9, 0.0), v(0.1, 0.0, 0.0), 0.07)]);
        assert!(folded(0.45, &column, &straight).is_none());
    }
}
