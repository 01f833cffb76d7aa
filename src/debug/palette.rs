//! Colours: distinct ones for indexed things (layers, regions, joints) and one
//! per body part.

use super::raster::Rgb;
use crate::graph::Part;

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

/// The colour of a body part in the skeleton pictures.
pub fn part_colour(p: Part) -> Rgb {
    match p {
        Part::Torso => [200, 30, 30],
        Part::Head => [30, 30, 200],
        Part::Arm => [20, 150, 40],
        Part::Leg => [200, 120, 0],
    }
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
}
