//! Skeleton chains as polylines with arc-length lookups: where along a limb a joint
//! sits, where it bends, which point of the torso line is nearest.

use crate::skeleton::graph::{Chain, CurveSkeleton};
use glam::Vec3;

/// A polyline with arc-length lookups.
pub(crate) struct Polyline {
    pts: Vec<Vec3>,
    cum: Vec<f32>,
}

impl Polyline {
    pub(crate) fn new(pts: Vec<Vec3>) -> Self {
        let mut cum = vec![0.0];
        for w in pts.windows(2) {
            let last = *cum.last().unwrap_or(&0.0);
            cum.push(last + (w[1] - w[0]).length());
        }
        Polyline { pts, cum }
    }
    pub(crate) fn length(&self) -> f32 {
        *self.cum.last().unwrap_or(&0.0)
    }
    /// The arc length at each vertex, from 0 at the first.
    pub(crate) fn arcs(&self) -> &[f32] {
        &self.cum
    }
    /// The arc length at the vertex nearest `p` (none for an empty polyline).
    pub(crate) fn arc_at_nearest_vertex(&self, p: Vec3) -> Option<f32> {
        self.pts
            .iter()
            .zip(&self.cum)
            .min_by(|a, b| {
                (*a.0 - p)
                    .length_squared()
                    .total_cmp(&(*b.0 - p).length_squared())
            })
            .map(|(_, &s)| s)
    }
    /// The arc length of the polyline's point nearest `p`, on any segment (none when it
    /// has fewer than two points).
    pub(crate) fn arc_at_nearest_point(&self, p: Vec3) -> Option<f32> {
        self.pts
            .windows(2)
            .zip(&self.cum)
            .map(|(w, &s0)| {
                let q = crate::geometry::closest_on_segment(p, w[0], w[1]);
                ((q - p).length_squared(), s0 + (q - w[0]).length())
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, s)| s)
    }
    /// The straight line fitted (PCA) to the points at arc lengths `arcs`: a point on it
    /// (their mean) and its unit direction; none when the points give no direction.
    pub(crate) fn line_through(&self, arcs: impl IntoIterator<Item = f32>) -> Option<(Vec3, Vec3)> {
        let pts: Vec<Vec3> = arcs.into_iter().map(|s| self.at(s)).collect();
        let fit = crate::skeleton::normalize::pca(&pts);
        let u = fit.axes[0];
        (u.is_finite() && fit.eigenvalues[0] > 0.0).then_some((fit.mean, u))
    }
    /// The vertices with arc lengths between `a` and `b`.
    pub(crate) fn points_between(&self, a: f32, b: f32) -> impl Iterator<Item = Vec3> + '_ {
        self.pts
            .iter()
            .zip(&self.cum)
            .filter(move |(_, &s)| s >= a && s <= b)
            .map(|(p, _)| *p)
    }
    /// The point at arc length `s` (clamped; extrapolated linearly past the ends).
    pub(crate) fn at(&self, s: f32) -> Vec3 {
        let n = self.pts.len();
        if n == 0 {
            return Vec3::ZERO;
        }
        if n == 1 {
            return self.pts[0];
        }
        let s = s.clamp(0.0, self.length());
        let k = self.cum.partition_point(|&c| c < s).clamp(1, n - 1);
        let (a, b) = (self.pts[k - 1], self.pts[k]);
        let seg = self.cum[k] - self.cum[k - 1];
        let t = if seg > 0.0 {
            (s - self.cum[k - 1]) / seg
        } else {
            0.0
        };
        a.lerp(b, t)
    }
    /// The first point whose straight-line distance from the start reaches `d`
    /// (interpolated along the segment that crosses it; the end if none does).
    pub(crate) fn at_distance_from_start(&self, d: f32) -> Vec3 {
        let Some(&start) = self.pts.first() else {
            return Vec3::ZERO;
        };
        for w in self.pts.windows(2) {
            let (da, db) = ((w[0] - start).length(), (w[1] - start).length());
            if da < d && db >= d {
                let t = if db > da { (d - da) / (db - da) } else { 0.0 };
                return w[0].lerp(w[1], t);
            }
        }
        *self.pts.last().unwrap_or(&start)
    }

    /// The arc length past `s0` at which the polyline first lies `d` away from its point
    /// at `s0` in a straight line: a rigid bone's length along a chain that wavers,
    /// where arc length would overshoot. A chain that folds back before (a knee bent
    /// past a right angle with its shin shorter than `d`: the thigh runs back towards
    /// the ankle) gives its farthest point instead, once it has come back by `d / 6`
    /// (more than a waver); one that does neither gives its length.
    pub(crate) fn arc_at_distance(&self, s0: f32, d: f32) -> f32 {
        let p0 = self.at(s0);
        let mut prev = (s0, 0.0f32);
        let mut farthest = (s0, 0.0f32);
        for (i, &s) in self.cum.iter().enumerate() {
            if s <= s0 {
                continue;
            }
            let dist = (self.pts[i] - p0).length();
            if dist >= d {
                let t = if dist > prev.1 {
                    (d - prev.1) / (dist - prev.1)
                } else {
                    0.0
                };
                return prev.0 + (s - prev.0) * t;
            }
            if dist > farthest.1 {
                farthest = (s, dist);
            } else if dist < farthest.1 - d / 6.0 {
                return farthest.0;
            }
            prev = (s, dist);
        }
        self.length()
    }

    /// The point of strongest bend between arc lengths `lo` and `hi`, with the bend's
    /// depth (distance from the chord) — for elbows and knees.
    pub(crate) fn bend(&self, lo: f32, hi: f32) -> (f32, f32) {
        let a = self.at(lo);
        let b = self.at(hi);
        let chord = (b - a).normalize_or_zero();
        let mut best = ((lo + hi) * 0.5, 0.0f32);
        let steps = 40;
        for i in 1..steps {
            let s = lo + (hi - lo) * i as f32 / steps as f32;
            let p = self.at(s) - a;
            let d = (p - chord * p.dot(chord)).length();
            if d > best.1 {
                best = (s, d);
            }
        }
        best
    }
}

pub(crate) fn chain_polyline(sk: &CurveSkeleton, c: &Chain) -> Polyline {
    Polyline::new(sk.chain_points(c))
}

/// The point of the polyline nearest `q` (none when it has fewer than two points).
pub(crate) fn closest_on(pl: &Polyline, q: Vec3) -> Option<Vec3> {
    pl.pts
        .windows(2)
        .map(|w| crate::geometry::closest_on_segment(q, w[0], w[1]))
        .min_by(|a, b| {
            (*a - q)
                .length_squared()
                .total_cmp(&(*b - q).length_squared())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bone_is_measured_in_a_straight_line_along_a_wavering_chain() {
        // A zigzag of 0.1 steps across a line along x: 0.5 along x takes more arc.
        let pts: Vec<Vec3> = (0..=20)
            .map(|i| Vec3::new(0.05 * i as f32, if i % 2 == 0 { 0.0 } else { 0.03 }, 0.0))
            .collect();
        let pl = Polyline::new(pts);
        let s = pl.arc_at_distance(0.0, 0.5);
        assert!(s > 0.55, "arc {s}");
        assert!(((pl.at(s) - pl.at(0.0)).length() - 0.5).abs() < 0.02);
        // From part-way along, and past the end.
        let s2 = pl.arc_at_distance(s, 0.25);
        assert!(((pl.at(s2) - pl.at(s)).length() - 0.25).abs() < 0.02);
        assert_eq!(pl.arc_at_distance(0.0, 5.0), pl.length());
    }

    #[test]
    fn a_chain_folded_back_short_of_the_distance_gives_its_fold() {
        // A shin of 0.4 then a thigh folded back along it at 30°: never 0.5 from the
        // ankle; the knee is the fold.
        let knee = Vec3::new(0.4, 0.0, 0.0);
        let back = Vec3::new(-(30f32.to_radians().cos()), 30f32.to_radians().sin(), 0.0);
        let mut pts: Vec<Vec3> = (0..=8).map(|i| knee * (i as f32 / 8.0)).collect();
        pts.extend((1..=8).map(|i| knee + back * (0.05 * i as f32)));
        let pl = Polyline::new(pts);
        let s = pl.arc_at_distance(0.0, 0.5);
        assert!((s - 0.4).abs() < 1e-4, "arc {s}");
    }

    #[test]
    fn polyline_arc_length_and_bend() {
        let pl = Polyline::new(vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ]);
        assert!((pl.length() - 2.0).abs() < 1e-6);
        assert!((pl.at(1.5) - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-6);
        let (s, d) = pl.bend(0.0, 2.0);
        assert!((s - 1.0).abs() < 0.06 && d > 0.6, "{s} {d}");
    }
}
