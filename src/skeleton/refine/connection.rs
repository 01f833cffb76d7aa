//! Where each branch joins the torso line. The connection rule (§4.3, eqs. 3–7) picks
//! the connection point on the main part for each branch's own connection point;
//! bifurcation merging (§4.4, Fig. 16) then makes close ones one. In: the branches'
//! candidates and the torso line; out: [`Junctions`].

use super::candidates::Candidates;
use super::RefineParams;
use glam::Vec3;

/// The connection point on the main part for a branch (eqs. 3–7). `q` is the branch's
/// connection point, `q2` the next point of the same branch (q' in the paper). The
/// search point p = q + (d + kξ)·(q − q')/|q − q'| lies on the branch's extension into
/// the body; among the main-part points within the range d + kξ of q, the one whose
/// direction from q makes the smallest angle with q→p is chosen. The range grows by ξ
/// until a candidate is found.
pub fn connection_point(q: Vec3, q2: Vec3, main: &[Vec3], d: f32, xi: f32) -> Option<usize> {
    let dir = (q - q2).normalize_or_zero();
    if main.is_empty() {
        return None;
    }
    for k in 0..10_000 {
        let range = d + k as f32 * xi;
        let p = q + dir * range;
        let qp = p - q;
        let mut best: Option<(f32, usize)> = None;
        for (i, m) in main.iter().enumerate() {
            let qm = *m - q;
            let len = qm.length();
            if len > range {
                continue;
            }
            // angle between q→p_i and q→p (eqs. 3, 4)
            let cos = if len < 1e-9 {
                1.0
            } else {
                qm.dot(qp) / (len * qp.length().max(1e-12))
            };
            let angle = cos.clamp(-1.0, 1.0).acos();
            if best.is_none_or(|(a, _)| angle < a) {
                best = Some((angle, i));
            }
        }
        if let Some((_, i)) = best {
            return Some(i);
        }
        if xi <= 0.0 {
            break;
        }
    }
    None
}

/// Where each branch leaves the torso line: indices into it, which are also the
/// indices of the torso's nodes (they come first).
pub(super) struct Junctions {
    /// The connection point on the torso line of each branch (head, arms, legs).
    conn: Vec<usize>,
    /// The head always leaves from the top of the torso and the legs from its bottom:
    /// the torso line is trimmed to run between them.
    neck_end: usize,
    pelvis_end: usize,
}

impl Junctions {
    /// The torso node branch `k` starts from: the head's at the neck, the legs' at the
    /// pelvis, an arm's at its connection point but never below the pelvis.
    pub(super) fn start(&self, k: usize) -> usize {
        if k == 0 {
            self.neck_end
        } else if k >= 3 {
            self.pelvis_end
        } else {
            self.conn[k].max(self.pelvis_end)
        }
    }

    /// The torso nodes an arm may start from: from the pelvis to the neck (either order).
    pub(super) fn torso_range(&self) -> (usize, usize) {
        (self.pelvis_end, self.neck_end)
    }

    /// The torso's chain: its nodes from the pelvis to the neck.
    pub(super) fn torso_chain(&self) -> Vec<usize> {
        let lo = self.pelvis_end.min(self.neck_end);
        let hi = self.pelvis_end.max(self.neck_end);
        let mut torso_chain: Vec<usize> = (lo..=hi).collect();
        if self.pelvis_end > self.neck_end {
            torso_chain.reverse();
        }
        torso_chain
    }
}

/// The branches' connection points on the torso line, merged where close.
pub(super) fn junctions(
    branches: &[Candidates],
    torso: &[Vec3],
    params: &RefineParams,
) -> Junctions {
    let mut conn = connection_points(branches, torso, params);
    merge_bifurcations(&mut conn, torso, params.merge_distance);
    Junctions {
        neck_end: conn[0],
        pelvis_end: conn[3].min(conn[4]),
        conn,
    }
}

/// Connection points on the torso by the angle rule (eqs. 3–7): the head's is the
/// torso line's end; each limb's is found from its first candidates.
fn connection_points(branches: &[Candidates], torso: &[Vec3], params: &RefineParams) -> Vec<usize> {
    let mut conn: Vec<usize> = Vec::new();
    for (k, b) in branches.iter().enumerate() {
        let p = &b.points;
        if k == 0 {
            conn.push(torso.len() - 1);
            continue;
        }
        let q = p.first().copied().unwrap_or(torso[0]);
        let q2 = p.get(2).or(p.get(1)).copied().unwrap_or(q + Vec3::Y);
        conn.push(
            connection_point(q, q2, torso, params.search_distance, params.search_step).unwrap_or(0),
        );
    }
    conn
}

/// Bifurcation merging (Fig. 16): the arms' connection points, when close, become
/// one (the higher: the base of the neck); the legs' one (the pelvis). The head
/// continues the torso line, so its end is not merged with the arms'.
fn merge_bifurcations(conn: &mut [usize], torso: &[Vec3], merge_distance: f32) {
    for (a, b, upper) in [(1usize, 2usize, true), (3, 4, false)] {
        let target = if upper {
            conn[a].max(conn[b])
        } else {
            conn[a].min(conn[b])
        };
        if (torso[conn[a]] - torso[conn[b]]).length() <= merge_distance {
            conn[a] = target;
            conn[b] = target;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connection_rule_prefers_the_branch_direction() {
        // A vertical torso line; a branch coming in from the right, rising toward x=0,y=1.
        let main: Vec<Vec3> = (0..11)
            .map(|i| Vec3::new(0.0, i as f32 * 0.1, 0.0))
            .collect();
        let q = Vec3::new(0.3, 0.7, 0.0);
        let q2 = Vec3::new(0.6, 0.4, 0.0);
        // Within the first range only y=0.7 is reachable: the nearest wins.
        assert_eq!(connection_point(q, q2, &main, 0.05, 0.05), Some(7));
        // With y = 0.6, 0.7, 0.8 in range, the one along the branch's extension wins.
        assert_eq!(connection_point(q, q2, &main, 0.35, 0.05), Some(8));
    }
}
