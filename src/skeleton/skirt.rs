//! Legs inside a skirt — beyond §4.2, whose regions part the legs where the solid does.
//!
//! A dress or a skirt joins the thighs into one piece down to its hem: the layers part
//! the legs only below it, so the torso chain runs on from the pelvis to the hem and the
//! leg chains start there, at the thighs or the knees. The crotch cannot be seen, so the
//! legs are traced up the torso chain to where a pelvis stands in a body of that height:
//! [`legs_through_the_skirt`] moves the legs' junction up to the torso node nearest
//! [`PELVIS`] of the standing height above the floor. The self-check then judges the rig
//! as any other, and the pipeline takes it only when no reading passes as it is.

use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// Where the legs' junction (the crotch, just below the hip joints) lies above the
/// floor, in standing height: the hip joints stand at 0.50–0.54 on the bodies and the
/// artists' characters here (median 0.524).
pub const PELVIS: f32 = 0.47;
/// A standing leg's chain below the hem drops at least this share of its length (the
/// foot's forward run and the chain's wander take the rest).
const STANDING: f32 = 0.6;
/// The legs part below this height above the floor only under a skirt (or a coat): the
/// crotch of a standing body lies at 0.44–0.50.
const PARTED_LOW: f32 = 0.4;

/// `sk` with its legs' junction moved up the torso chain to [`PELVIS`] of `height` above
/// the floor (the lower of the two feet's tips along `up`), both legs running along the
/// torso's old lower part; none when the legs part at [`PARTED_LOW`] or higher, do not
/// stand (each chain dropping [`STANDING`] of its length), or an arm joins the torso
/// below the new junction.
pub fn legs_through_the_skirt(sk: &CurveSkeleton, up: Vec3, height: f32) -> Option<CurveSkeleton> {
    let h = height.max(f32::MIN_POSITIVE);
    let floor = sk.tips[3].dot(up).min(sk.tips[4].dot(up));
    let above = |i: usize| (sk.nodes[i].position.dot(up) - floor) / h;
    let torso = &sk.torso.nodes;
    let &junction = torso.first()?;
    if above(junction) >= PARTED_LOW || sk.legs.iter().any(|l| l.nodes.first() != Some(&junction)) {
        return None;
    }
    // Standing legs below the hem: each chain drops most of its length. A kneeling or
    // seated body's legs also part low, but they run along the floor or forward.
    for leg in &sk.legs {
        let pts = sk.chain_points(leg);
        let length: f32 = pts.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        let lowest = pts.iter().map(|p| p.dot(up)).fold(f32::INFINITY, f32::min);
        let drop = sk.nodes[junction].position.dot(up) - lowest;
        if drop < STANDING * length {
            return None;
        }
    }
    let k = (1..torso.len()).min_by(|&a, &b| {
        (above(torso[a]) - PELVIS)
            .abs()
            .total_cmp(&(above(torso[b]) - PELVIS).abs())
    })?;
    if torso.len() - k < 2 || above(torso[k]) <= above(junction) {
        return None;
    }
    let upper = &torso[k..];
    if sk
        .arms
        .iter()
        .chain([&sk.head])
        .any(|c| c.nodes.first().is_none_or(|s| !upper.contains(s)))
    {
        return None;
    }
    let mut out = sk.clone();
    out.torso.nodes = upper.to_vec();
    for (leg, old) in out.legs.iter_mut().zip(&sk.legs) {
        let nodes: Vec<usize> = torso[..=k]
            .iter()
            .rev()
            .chain(old.nodes.iter().skip(1))
            .copied()
            .collect();
        *leg = Chain {
            nodes,
            ..old.clone()
        };
    }
    out.rebuild_edges();
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::stick::{stick_skeleton, FREE_ARM};

    /// The stick figure with its legs parted at `split` (height above the floor): the
    /// torso chain runs down the middle to there, and each leg leaves it.
    fn parted_at(split: f32) -> CurveSkeleton {
        let sk = stick_skeleton(&FREE_ARM);
        let floor = sk.tips[3].y.min(sk.tips[4].y);
        let h = 1.8;
        // Extend the torso down the middle to the split, the legs starting there.
        let mut out = sk.clone();
        let pelvis = sk.torso.nodes[0];
        let mut below: Vec<usize> = Vec::new();
        let top = sk.nodes[pelvis].position.y;
        let mut y = top - 0.03;
        while y > floor + split * h {
            out.nodes.push(crate::skeleton::graph::SkeletonNode {
                position: Vec3::new(0.0, y, 0.0),
                part: crate::skeleton::graph::Part::Torso,
                radius: 0.1,
            });
            below.push(out.nodes.len() - 1);
            y -= 0.03;
        }
        let &junction = below.last().unwrap_or(&pelvis);
        out.torso.nodes = below
            .iter()
            .rev()
            .copied()
            .chain(sk.torso.nodes.iter().copied())
            .collect();
        for leg in &mut out.legs {
            // The leg's own nodes below the split.
            let keep: Vec<usize> = leg
                .nodes
                .iter()
                .copied()
                .filter(|&i| out.nodes[i].position.y < floor + split * h)
                .collect();
            leg.nodes = std::iter::once(junction).chain(keep).collect();
        }
        out.rebuild_edges();
        out
    }

    #[test]
    fn legs_parted_at_a_skirts_hem_start_at_the_pelvis() {
        let sk = parted_at(0.3);
        let h = 1.8;
        let floor = sk.tips[3].y.min(sk.tips[4].y);
        let out = legs_through_the_skirt(&sk, Vec3::Y, h).expect("parted at the hem");
        let junction = out.legs[0].nodes[0];
        assert_eq!(out.legs[1].nodes[0], junction);
        assert_eq!(out.torso.nodes[0], junction);
        let at = (out.nodes[junction].position.y - floor) / h;
        assert!((at - PELVIS).abs() < 0.02, "junction at {at}");
        // Each leg runs down the old torso line to the hem, then on to its foot.
        for (leg, old) in out.legs.iter().zip(&sk.legs) {
            assert_eq!(leg.nodes.last(), old.nodes.last());
            let ys: Vec<f32> = leg.nodes.iter().map(|&i| out.nodes[i].position.y).collect();
            assert!(ys.windows(2).all(|w| w[1] <= w[0] + 1e-4), "{ys:?}");
        }
        assert!(out.is_tree());
    }

    #[test]
    fn kneeling_legs_parted_low_stay() {
        // Parted low, but each leg then runs forward along the floor.
        let mut sk = parted_at(0.3);
        for i in 0..sk.nodes.len() {
            let p = sk.nodes[i].position;
            if sk.legs.iter().any(|l| l.nodes[1..].contains(&i)) {
                sk.nodes[i].position = Vec3::new(p.x, 0.1, 0.8 - p.y);
            }
        }
        assert!(legs_through_the_skirt(&sk, Vec3::Y, 1.8).is_none());
    }

    #[test]
    fn legs_parted_at_the_crotch_stay() {
        // The stick figure's legs part at the pelvis, 0.92 of 1.8 m above the floor's 0.03.
        let sk = stick_skeleton(&FREE_ARM);
        assert!(legs_through_the_skirt(&sk, Vec3::Y, 1.8).is_none());
        assert!(legs_through_the_skirt(&parted_at(0.45), Vec3::Y, 1.8).is_none());
    }
}
