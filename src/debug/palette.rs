//! Colours: distinct ones for indexed things (layers, regions, joints) and one
//! per body part.

use super::raster::Rgb;
use crate::rig::Bone;
use crate::skeleton::graph::Part;

/// A distinct colour for index `i` (for regions/parts), readable on white.
///
/// The first 16 are picked by hand to be far apart; after them hues advance
/// by the golden ratio (so neighbouring indices still differ strongly) with
/// saturation and value cycling, and light results are darkened.
pub fn palette(i: usize) -> Rgb {
    const FIRST: [Rgb; 16] = [
        [200, 30, 30],
        [30, 90, 200],
        [30, 150, 50],
        [215, 110, 0],
        [130, 50, 170],
        [0, 150, 160],
        [180, 40, 130],
        [120, 90, 30],
        [100, 145, 0],
        [20, 40, 120],
        [220, 70, 100],
        [0, 100, 80],
        [150, 100, 215],
        [70, 100, 130],
        [90, 40, 20],
        [80, 0, 210],
    ];
    if let Some(&c) = FIRST.get(i) {
        return c;
    }
    const GOLDEN: f64 = 0.618_033_988_749_895;
    let hue = (i as f64 * GOLDEN).fract();
    let sat = [0.80, 0.95, 0.65][i % 3];
    let val = [0.85, 0.65, 0.75][(i / 3) % 3];
    let rgb = hsv_to_rgb(hue, sat, val);
    // Luma of the colour; keep it well below white.
    let luma = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    let k = if luma > 0.5 { 0.5 / luma } else { 1.0 };
    rgb.map(|c| (c * k * 255.0).round().clamp(0.0, 255.0) as u8)
}

fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [f64; 3] {
    let h6 = h.rem_euclid(1.0) * 6.0;
    let sector = h6.floor();
    let f = h6 - sector;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match sector as u8 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Which side of the person a limb or joint lies on; the torso and head are in the middle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
    Middle,
}

/// The person's left, in every picture that shows limbs (04, 05, 06).
pub const LEFT: Rgb = [20, 90, 215];
/// The person's right.
pub const RIGHT: Rgb = [215, 45, 25];
/// The torso: pelvis to neck.
pub const TORSO: Rgb = [85, 85, 85];
/// The head.
pub const HEAD: Rgb = [20, 150, 50];

/// The colour of a skeleton chain: the torso and head by part, the limbs by side.
pub fn part_colour(p: Part, side: Side) -> Rgb {
    match (p, side) {
        (Part::Head, _) => HEAD,
        (Part::Torso, _) | (_, Side::Middle) => TORSO,
        (_, Side::Left) => LEFT,
        (_, Side::Right) => RIGHT,
    }
}

/// The side of the person a rig bone belongs to.
pub fn bone_side(b: Bone) -> Side {
    use Bone::*;
    match b {
        Hips | Spine | Chest | UpperChest | Neck | Head => Side::Middle,
        LeftShoulder | LeftUpperArm | LeftLowerArm | LeftHand | LeftUpperLeg | LeftLowerLeg
        | LeftFoot | LeftToes => Side::Left,
        RightShoulder | RightUpperArm | RightLowerArm | RightHand | RightUpperLeg
        | RightLowerLeg | RightFoot | RightToes => Side::Right,
    }
}

/// The colour of a rig bone, as [`part_colour`] colours the chain it lies on.
pub fn bone_colour(b: Bone) -> Rgb {
    match (b, bone_side(b)) {
        (Bone::Head, _) => HEAD,
        (_, Side::Middle) => TORSO,
        (_, Side::Left) => LEFT,
        (_, Side::Right) => RIGHT,
    }
}

/// The key to [`LEFT`] and [`RIGHT`], and with `middle` to [`TORSO`] and [`HEAD`].
pub fn side_legend(middle: bool) -> Vec<(String, Rgb)> {
    let mut keys = vec![("left".to_string(), LEFT), ("right".to_string(), RIGHT)];
    if middle {
        keys.push(("torso".to_string(), TORSO));
        keys.push(("head".to_string(), HEAD));
    }
    keys
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_is_distinct_and_dark_enough() {
        let colours: Vec<Rgb> = (0..64).map(palette).collect();
        let dist = |a: &Rgb, b: &Rgb| -> i32 {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| (i32::from(x) - i32::from(y)).abs())
                .sum()
        };
        for (i, a) in colours.iter().enumerate() {
            let luma =
                0.2126 * f32::from(a[0]) + 0.7152 * f32::from(a[1]) + 0.0722 * f32::from(a[2]);
            assert!(luma <= 0.5 * 255.0 + 1.0, "palette({i}) = {a:?} too light");
            for (j, b) in colours.iter().enumerate().skip(i + 1) {
                // The hand-picked ones are all far apart; later ones at
                // least differ from their near neighbours.
                if j < 16 || j - i < 4 {
                    assert!(dist(a, b) >= 80, "palette({i}) {a:?} ~ palette({j}) {b:?}");
                }
            }
        }
        let _ = palette(usize::MAX);
    }

    #[test]
    fn sides_are_told_apart_the_same_way_everywhere() {
        let keys = [LEFT, RIGHT, TORSO, HEAD];
        for (i, a) in keys.iter().enumerate() {
            let luma =
                0.2126 * f32::from(a[0]) + 0.7152 * f32::from(a[1]) + 0.0722 * f32::from(a[2]);
            assert!(luma <= 0.5 * 255.0, "{a:?} too light on white");
            for b in &keys[i + 1..] {
                let d: i32 = a
                    .iter()
                    .zip(b)
                    .map(|(&x, &y)| (i32::from(x) - i32::from(y)).abs())
                    .sum();
                assert!(d >= 150, "{a:?} ~ {b:?}");
            }
        }
        use Bone::*;
        assert_eq!(bone_colour(LeftHand), part_colour(Part::Arm, Side::Left));
        assert_eq!(bone_colour(RightToes), part_colour(Part::Leg, Side::Right));
        assert_eq!(bone_colour(Chest), part_colour(Part::Torso, Side::Middle));
        assert_eq!(bone_colour(Head), part_colour(Part::Head, Side::Middle));
        let left = Bone::ALL.iter().filter(|b| bone_side(**b) == Side::Left);
        let right = Bone::ALL.iter().filter(|b| bone_side(**b) == Side::Right);
        assert_eq!((left.count(), right.count()), (8, 8));
    }
}
