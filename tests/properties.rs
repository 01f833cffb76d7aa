//! Properties of the whole pipeline on random clouds — blobs, boxes, line segments and
//! stick humans made of capsules, in random frames and units: it never panics, a
//! skeleton comes out of `skeleton::extract` exactly when `pipeline::rig_file` rigs
//! the same points from a file, and everything it returns is finite and lies within
//! the input's bounding box grown by 10 % of its size on every side.

use glam::{EulerRot, Quat, Vec3};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use slicerig::pipeline::{self, OutFrame, RigOptions, SurfaceMode};
use slicerig::rig::Bone;
use slicerig::skeleton::{self, SkeletonParams};
use std::path::PathBuf;

/// A tiny deterministic generator for the points of one case (proptest picks the seed).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / ((1u64 << 24) as f32)
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
            let l = v.length();
            if (0.05..=1.0).contains(&l) {
                return v / l;
            }
        }
    }
}

/// A frame and unit: rotation, scale (0.5 mm … 2 km a unit) and offset.
#[derive(Debug, Clone)]
struct Placement {
    angles: (f32, f32, f32),
    scale: f32,
    offset: Vec3,
}

impl Placement {
    fn apply(&self, pts: &mut [Vec3]) {
        let (a, b, c) = self.angles;
        let q = Quat::from_euler(EulerRot::YXZ, a, b, c);
        for p in pts {
            *p = q * *p * self.scale + self.offset;
        }
    }
}

fn placement() -> impl Strategy<Value = Placement> {
    (
        (-3.2f32..3.2, -3.2f32..3.2, -3.2f32..3.2),
        prop_oneof![Just(1.0f32), Just(100.0), Just(1000.0), 0.3f32..3.0],
        (-5.0f32..5.0, -5.0f32..5.0, -5.0f32..5.0),
    )
        .prop_map(|(angles, scale, (x, y, z))| Placement {
            angles,
            scale,
            offset: Vec3::new(x, y, z) * scale,
        })
}

/// A capsule: the segment a–b swept by a ball of radius r.
#[derive(Debug, Clone, Copy)]
struct Capsule {
    a: Vec3,
    b: Vec3,
    r: f32,
}

impl Capsule {
    fn distance(&self, p: Vec3) -> f32 {
        let ab = self.b - self.a;
        let t = if ab.length_squared() > 0.0 {
            ((p - self.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (self.a + ab * t - p).length()
    }
    fn area(&self) -> f32 {
        let l = (self.b - self.a).length();
        2.0 * std::f32::consts::PI * self.r * l + 4.0 * std::f32::consts::PI * self.r * self.r
    }
    /// A uniform point on the capsule's surface.
    fn sample(&self, rng: &mut Rng) -> Vec3 {
        let axis = self.b - self.a;
        let l = axis.length();
        let dir = axis.normalize_or(Vec3::Y);
        let side = 2.0 * l;
        let caps = 4.0 * self.r;
        if rng.next() * (side + caps) < side {
            let e1 = dir.any_orthonormal_vector();
            let e2 = dir.cross(e1);
            let th = rng.range(0.0, std::f32::consts::TAU);
            self.a + axis * rng.next() + (e1 * th.cos() + e2 * th.sin()) * self.r
        } else {
            let u = rng.unit();
            let end = if u.dot(dir) >= 0.0 { self.b } else { self.a };
            end + u * self.r
        }
    }
}

/// Points on the surface of a union of capsules (points inside another one dropped).
fn union_surface(parts: &[Capsule], n: usize, rng: &mut Rng) -> Vec<Vec3> {
    let total: f32 = parts.iter().map(Capsule::area).sum();
    let mut out = Vec::with_capacity(n);
    for c in parts {
        let k = (n as f32 * c.area() / total.max(1e-12)).ceil() as usize;
        for _ in 0..k {
            let p = c.sample(rng);
            if parts.iter().all(|o| o.distance(p) >= o.r * 0.999) {
                out.push(p);
            }
        }
    }
    out
}

/// A standing stick human, 1.7 units tall, with random proportions and pose.
#[derive(Debug, Clone)]
struct Human {
    arm_out: f32,
    elbow: f32,
    leg_out: f32,
    knee: f32,
    thickness: f32,
    points: usize,
    noise: f32,
    seed: u64,
}

fn human() -> impl Strategy<Value = Human> {
    (
        0.35f32..1.5,
        0.0f32..0.8,
        0.05f32..0.35,
        0.0f32..0.5,
        0.8f32..1.25,
        3000usize..9000,
        0.0f32..0.004,
        any::<u64>(),
    )
        .prop_map(
            |(arm_out, elbow, leg_out, knee, thickness, points, noise, seed)| Human {
                arm_out,
                elbow,
                leg_out,
                knee,
                thickness,
                points,
                noise,
                seed,
            },
        )
}

impl Human {
    fn points(&self) -> Vec<Vec3> {
        let (parts, _) = self.parts();
        let mut rng = Rng(self.seed);
        let mut pts = union_surface(&parts, self.points, &mut rng);
        for p in &mut pts {
            *p += rng.unit() * self.noise * rng.next();
        }
        pts
    }

    /// Where the shoulders, elbows, hips and knees are (+x is the figure's left).
    fn truth(&self) -> Vec<(Bone, Vec3)> {
        self.parts().1
    }

    /// The capsules, and the joints where they meet.
    fn parts(&self) -> (Vec<Capsule>, Vec<(Bone, Vec3)>) {
        let mut truth = Vec::new();
        let t = self.thickness;
        let mut parts = vec![
            Capsule {
                a: Vec3::new(0.0, 0.95, 0.0),
                b: Vec3::new(0.0, 1.38, 0.0),
                r: 0.14 * t,
            },
            Capsule {
                a: Vec3::new(0.0, 1.38, 0.0),
                b: Vec3::new(0.0, 1.5, 0.0),
                r: 0.05 * t,
            },
            Capsule {
                a: Vec3::new(0.0, 1.58, 0.0),
                b: Vec3::new(0.0, 1.62, 0.01),
                r: 0.1 * t,
            },
        ];
        use Bone::*;
        for side in [-1.0f32, 1.0] {
            // The bones of this side (+x is the figure's left).
            let pick = |l: [Bone; 2], r: [Bone; 2]| if side > 0.0 { l } else { r };
            // Arm: down and out by arm_out from the vertical, the forearm bent forward.
            let shoulder = Vec3::new(side * 0.2 * t, 1.4, 0.0);
            let upper = Vec3::new(side * self.arm_out.sin(), -self.arm_out.cos(), 0.0);
            let elbow = shoulder + upper * 0.3;
            let fore = (upper + Vec3::Z * self.elbow).normalize();
            let hand = elbow + fore * 0.3;
            let [ua, la] = pick([LeftUpperArm, LeftLowerArm], [RightUpperArm, RightLowerArm]);
            truth.push((ua, shoulder));
            truth.push((la, elbow));
            parts.push(Capsule {
                a: shoulder,
                b: elbow,
                r: 0.045 * t,
            });
            parts.push(Capsule {
                a: elbow,
                b: hand,
                r: 0.038 * t,
            });
            // Leg: out by leg_out, the knee bent forward, a foot pointing forward.
            let hip = Vec3::new(side * 0.09 * t, 0.95, 0.0);
            let thigh = Vec3::new(side * self.leg_out.sin(), -self.leg_out.cos(), 0.0);
            let knee = hip + (thigh + Vec3::Z * self.knee).normalize() * 0.44;
            let ankle = Vec3::new(knee.x + side * 0.02, 0.08, knee.z - 0.02);
            let [ul, ll] = pick([LeftUpperLeg, LeftLowerLeg], [RightUpperLeg, RightLowerLeg]);
            truth.push((ul, hip));
            truth.push((ll, knee));
            parts.push(Capsule {
                a: hip,
                b: knee,
                r: 0.07 * t,
            });
            parts.push(Capsule {
                a: knee,
                b: ankle,
                r: 0.05 * t,
            });
            parts.push(Capsule {
                a: ankle,
                b: ankle + Vec3::new(0.0, -0.03, 0.16),
                r: 0.04 * t,
            });
        }
        (parts, truth)
    }
}

/// Gaussian-ish blobs.
fn blobs() -> impl Strategy<Value = Vec<Vec3>> {
    (1usize..6, 30usize..800, any::<u64>()).prop_map(|(k, per, seed)| {
        let mut rng = Rng(seed);
        let mut pts = Vec::new();
        for _ in 0..k {
            let c = rng.unit() * rng.range(0.0, 2.0);
            let r = Vec3::new(
                rng.range(0.01, 1.0),
                rng.range(0.01, 1.0),
                rng.range(0.01, 1.0),
            );
            for _ in 0..per {
                let s = (0..3).map(|_| rng.next()).sum::<f32>() - 1.5;
                pts.push(c + rng.unit() * r * s);
            }
        }
        pts
    })
}

/// The surfaces of a few boxes (with their insides when `solid`).
fn boxes() -> impl Strategy<Value = Vec<Vec3>> {
    (1usize..4, 500usize..4000, any::<bool>(), any::<u64>()).prop_map(|(k, n, solid, seed)| {
        let mut rng = Rng(seed);
        let mut pts = Vec::new();
        for _ in 0..k {
            let c = rng.unit() * rng.range(0.0, 1.0);
            let half = Vec3::new(
                rng.range(0.02, 1.0),
                rng.range(0.02, 1.0),
                rng.range(0.02, 1.0),
            );
            for i in 0..n {
                let mut p = Vec3::new(rng.next(), rng.next(), rng.next()) * 2.0 - 1.0;
                if !solid {
                    let axis = i % 3;
                    p[axis] = if rng.next() < 0.5 { -1.0 } else { 1.0 };
                }
                pts.push(c + p * half);
            }
        }
        pts
    })
}

/// Line segments with a little thickness (or none).
fn segments() -> impl Strategy<Value = Vec<Vec3>> {
    (1usize..9, 50usize..1200, 0.0f32..0.05, any::<u64>()).prop_map(|(k, per, r, seed)| {
        let mut rng = Rng(seed);
        let mut pts = Vec::new();
        let mut start = Vec3::ZERO;
        for _ in 0..k {
            // Each segment starts on an earlier one half the time: trees and stars.
            let a = if rng.next() < 0.5 { start } else { rng.unit() };
            let b = a + rng.unit() * rng.range(0.05, 1.5);
            for _ in 0..per {
                let t = rng.next();
                pts.push(a.lerp(b, t) + rng.unit() * r * rng.next());
            }
            start = a.lerp(b, rng.next());
        }
        pts
    })
}

fn bounds(pts: &[Vec3]) -> (Vec3, Vec3) {
    pts.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Within the bounding box grown by 10 % of its size on each side (plus rounding).
fn inside(p: Vec3, (lo, hi): (Vec3, Vec3)) -> bool {
    let size = hi - lo;
    let grow = size * 0.1 + Vec3::splat(size.max_element() * 1e-5);
    p.is_finite() && p.cmpge(lo - grow).all() && p.cmple(hi + grow).all()
}

fn scratch_file(tag: &str) -> PathBuf {
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "slicerig-prop-{tag}-{}-{k}.ply",
        std::process::id()
    ))
}

fn write_ply(path: &std::path::Path, pts: &[Vec3]) {
    let mut data = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        pts.len()
    )
    .into_bytes();
    for p in pts {
        for c in p.to_array() {
            data.extend_from_slice(&c.to_le_bytes());
        }
    }
    std::fs::write(path, data).expect("write a scratch ply");
}

/// The properties, on one cloud; returns whether a rig came out.
fn check(pts: &[Vec3], tag: &str) -> Result<bool, TestCaseError> {
    let params = SkeletonParams::default();
    let extracted = skeleton::extract(pts, &[], &params);
    let path = scratch_file(tag);
    write_ply(&path, pts);
    let opts = RigOptions {
        params,
        naming: slicerig::rig::Naming::Vrm,
        frame: OutFrame::Input,
        up: None,
        front: None,
        allow_doubtful: false,
        surface: SurfaceMode::Points,
        faces: None,
    };
    let rigged = pipeline::rig_file(&path, &opts);
    let _ = std::fs::remove_file(&path);
    let b = bounds(pts);
    if let Ok(r) = &extracted {
        prop_assert!(r.up.is_finite() && r.front.is_finite());
        prop_assert!((r.up.length() - 1.0).abs() < 1e-3);
        prop_assert!(r.height.is_finite() && r.height >= 0.0);
        prop_assert!((0.0..=1.0).contains(&r.front_confidence));
        let deg = r.skeleton.degree();
        for (i, n) in r.skeleton.nodes.iter().enumerate() {
            if deg[i] > 0 {
                prop_assert!(
                    inside(n.position, b),
                    "node {i} at {} outside {b:?}",
                    n.position
                );
                prop_assert!(n.radius.is_finite());
            }
        }
        for t in &r.skeleton.tips {
            prop_assert!(inside(*t, b), "tip {t} outside {b:?}");
        }
    }
    // The same points from a file: the same verdict (io only refuses what extract
    // cannot use either: fewer than 100 points, non-finite ones), except that a rig may
    // still fail its self-check.
    let verdicts = format!(
        "extract {:?} but rig_file {:?}",
        extracted.as_ref().err(),
        rigged.as_ref().err().map(|e| e.to_string())
    );
    match (&extracted, &rigged) {
        (Ok(_), Ok(_)) | (Err(_), Err(_)) => {}
        (Ok(_), Err(e)) => prop_assert!(e.to_string().contains("self-check"), "{}", verdicts),
        (Err(_), Ok(_)) => prop_assert!(false, "{}", verdicts),
    }
    if let Ok(out) = &rigged {
        prop_assert!(!out.rig.joints.is_empty());
        for j in &out.rig.joints {
            prop_assert!(
                inside(j.position, b),
                "{:?} at {} outside {b:?}",
                j.bone,
                j.position
            );
            prop_assert!(
                inside(j.tail, b),
                "{:?} tail {} outside {b:?}",
                j.bone,
                j.tail
            );
            prop_assert!((0.0..=1.0).contains(&j.confidence));
        }
        prop_assert_eq!(out.weights.len(), pts.len());
        for w in &out.weights {
            let sum: f32 = w.iter().map(|(_, x)| x).sum();
            prop_assert!((sum - 1.0).abs() < 1e-3, "weights sum to {sum}");
            prop_assert!(w
                .iter()
                .all(|(j, x)| x.is_finite() && (*j as usize) < out.rig.joints.len()));
        }
        // The glb is made from it without error, in both frames.
        for frame in [OutFrame::Input, OutFrame::Gltf] {
            let glb = scratch_file(tag).with_extension("glb");
            let o = RigOptions { frame, ..opts };
            let written = pipeline::write_rig_glb(out, &path, &glb, &o, true);
            let _ = std::fs::remove_file(&glb);
            prop_assert!(
                written.is_ok(),
                "{:?}",
                written.err().map(|e| e.to_string())
            );
        }
    }
    Ok(rigged.is_ok())
}

/// No silent failure: a stick human's rig, once written, has its shoulders, elbows,
/// hips and knees within 15 % of the height of where the capsules put them (left and
/// right as the figure has them). Returns whether it was rigged; a refusal is no
/// failure here, a wrong rig is.
fn rigged_right(h: &Human, place: &Placement, tag: &str) -> Result<bool, TestCaseError> {
    let mut pts = h.points();
    place.apply(&mut pts);
    let path = scratch_file(tag);
    write_ply(&path, &pts);
    let opts = RigOptions {
        params: SkeletonParams::default(),
        naming: slicerig::rig::Naming::Vrm,
        frame: OutFrame::Input,
        up: None,
        front: None,
        allow_doubtful: false,
        surface: SurfaceMode::Points,
        faces: None,
    };
    let rigged = pipeline::rig_of(&path, &slicerig::io::load(&path).expect("load"), &opts);
    let _ = std::fs::remove_file(&path);
    let Ok(r) = rigged else { return Ok(false) };
    let tolerance = 0.15 * 1.7 * place.scale;
    for (bone, mut at) in h.truth() {
        place.apply(std::slice::from_mut(&mut at));
        let j = r.rig.get(bone).map(|j| j.position);
        let off = j.map_or(f32::INFINITY, |p| (p - at).length());
        prop_assert!(
            off <= tolerance,
            "{bone:?} {:.1} % of the height off (confidence {:.2})",
            100.0 * off / (1.7 * place.scale),
            r.check.confidence
        );
    }
    Ok(true)
}

/// A fixed seed and no regression files: CI runs the same cases every time, so a
/// failure is a change in the code, not in the dice.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x51ce_0001),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn stick_humans(h in human(), place in placement()) {
        let mut pts = h.points();
        place.apply(&mut pts);
        check(&pts, "human")?;
    }

    #[test]
    fn stick_humans_are_rigged_right_or_refused(h in human(), place in placement()) {
        rigged_right(&h, &place, "right")?;
    }

    #[test]
    fn blobs_never_panic(mut pts in blobs(), place in placement()) {
        place.apply(&mut pts);
        check(&pts, "blob")?;
    }
}

// Boxes and segments take longer per case (more of them go through every retry).
proptest! {
    #![proptest_config(config(16))]

    #[test]
    fn boxes_never_panic(mut pts in boxes(), place in placement()) {
        place.apply(&mut pts);
        check(&pts, "box")?;
    }

    #[test]
    fn segments_never_panic(mut pts in segments(), place in placement()) {
        place.apply(&mut pts);
        check(&pts, "segment")?;
    }
}

/// The stick humans are humans: most of them are rigged (so the properties above are
/// not checked on errors alone).
#[test]
fn most_stick_humans_are_rigged() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut rigged = 0;
    let n = 12;
    for _ in 0..n {
        let h = human().new_tree(&mut runner).expect("a human").current();
        if check(&h.points(), "count").expect("properties hold") {
            rigged += 1;
        }
    }
    // At least 5 of 12: the figures have 3,000–9,000 points, below what rigs reliably,
    // and their arms end at the wrist (no hand), so a sparse arm chain that stops short
    // is refused by arms_reach_the_hands (8 of these 12 rigged before it, 7 after), and
    // two more by margins_together (their checks' margins multiply to 0.013 and 0.014,
    // below every right rig of the real-body sets, 0.022), so 5 now.
    assert!(rigged >= 5, "only {rigged} of {n} stick humans rigged");
}

/// A raised arm pressed against the side of the head fuses with it in the solid: the
/// plain slicing finds no head. The contact is cut (`slicerig::skeleton::contact`) and the head
/// comes out as its own extremity.
#[test]
fn raised_arm_against_the_head_is_cut_apart() {
    let cap = |a: [f32; 3], b: [f32; 3], r: f32| Capsule {
        a: Vec3::from(a),
        b: Vec3::from(b),
        r,
    };
    let mut parts = vec![
        cap([0.0, 0.95, 0.0], [0.0, 1.38, 0.0], 0.14),
        cap([0.0, 1.38, 0.0], [0.0, 1.5, 0.0], 0.05),
        cap([0.0, 1.58, 0.0], [0.0, 1.62, 0.01], 0.1),
        // Left arm down.
        cap([-0.2, 1.4, 0.0], [-0.3, 1.12, 0.0], 0.045),
        cap([-0.3, 1.12, 0.0], [-0.33, 0.83, 0.05], 0.038),
        // Right arm raised: the upper arm passes 9 mm from the head at its height, the
        // forearm 5 mm from the top of the head (the grid is 16 mm): they fuse.
        cap([0.18, 1.4, 0.0], [0.13, 1.78, 0.0], 0.045),
        cap([0.13, 1.78, 0.0], [0.1, 2.05, 0.0], 0.038),
    ];
    for side in [-1.0f32, 1.0] {
        let (hip, knee, ankle) = (
            [side * 0.09, 0.95, 0.0],
            [side * 0.11, 0.51, 0.02],
            [side * 0.12, 0.08, 0.0],
        );
        parts.push(cap(hip, knee, 0.07));
        parts.push(cap(knee, ankle, 0.05));
        parts.push(cap(ankle, [side * 0.12, 0.05, 0.16], 0.04));
    }
    let pts = union_surface(&parts, 20_000, &mut Rng(7));
    let params = SkeletonParams::default();
    let plain = skeleton::decompose(&pts, &[], &params).expect("decomposes");
    assert!(
        skeleton::skeletonize(&pts, plain, &params).is_err(),
        "the plain slicing already separates head and arm: the test shows nothing"
    );
    let r = skeleton::extract(&pts, &[], &params).expect("a skeleton");
    let sk = &r.skeleton;
    assert!(
        sk.is_tree() && sk.end_count() == 5,
        "{} ends",
        sk.end_count()
    );
    let head_tip = sk.tips[0];
    assert!(
        (head_tip - Vec3::new(0.0, 1.72, 0.0)).length() < 0.1,
        "head tip at {head_tip}"
    );
    let raised = sk.tips[1].y.max(sk.tips[2].y);
    assert!(raised > 1.9, "the raised hand ends at y = {raised}");
}
