//! Keeps labels apart: each label in turn takes the nearest free spot around its anchor.
//!
//! Greedy, in the order given: a label's candidate boxes lie right of the anchor (first,
//! as the pictures always put them), left of it, and above or below it, each shifted
//! step by step further out; the first, nearest one that stays inside the panel and
//! overlaps neither a box already placed nor an obstacle (the markers, the panel's own
//! text) wins. A label that had to move gets a leader line from its anchor.

/// An axis-aligned box in pixels: top-left corner, width and height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

impl Rect {
    /// The square of half-side `r` around `p`: what a disc marker covers.
    pub fn around(p: [f32; 2], r: f32) -> Rect {
        Rect {
            x: p[0] - r,
            y: p[1] - r,
            w: 2.0 * r,
            h: 2.0 * r,
        }
    }

    /// Whether the two boxes share any area (touching edges do not count).
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    fn inside(&self, b: &Rect) -> bool {
        self.x >= b.x
            && self.y >= b.y
            && self.x + self.w <= b.x + b.w
            && self.y + self.h <= b.y + b.h
    }

    /// The point of the box nearest `p`.
    pub fn nearest(&self, p: [f32; 2]) -> [f32; 2] {
        [
            p[0].clamp(self.x, self.x + self.w),
            p[1].clamp(self.y, self.y + self.h),
        ]
    }

    /// Distance from `p` to the box (0 inside it).
    pub fn distance(&self, p: [f32; 2]) -> f32 {
        let q = self.nearest(p);
        (q[0] - p[0]).hypot(q[1] - p[1])
    }
}

/// Where one label went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub rect: Rect,
    /// Not at its usual spot beside the anchor: draw a leader line to it.
    pub moved: bool,
}

/// How many steps out a label may move: sideways by half its width, up or down by its
/// height.
const STEPS_ACROSS: i32 = 4;
const STEPS_UP: i32 = 12;

/// Places one box of `size` per `anchor`, `gap` pixels clear of it, inside `bounds`
/// and off `obstacles`. Returns, per label, where it went, or `None` when no candidate
/// was free (such a label is better left out than drawn over another). Placed boxes
/// never overlap each other nor an obstacle; non-finite anchors get `None`.
pub fn place_labels(
    labels: &[([f32; 2], [f32; 2])],
    gap: f32,
    bounds: Rect,
    obstacles: &[Rect],
) -> Vec<Option<Placement>> {
    let mut taken: Vec<Rect> = obstacles.to_vec();
    let mut out = Vec::with_capacity(labels.len());
    for &(anchor, size) in labels {
        let fits = |r: &Rect| r.inside(&bounds) && !taken.iter().any(|t| t.overlaps(r));
        let found = if anchor.iter().chain(&size).all(|v| v.is_finite()) {
            candidates(anchor, size, gap).into_iter().find(fits)
        } else {
            None
        };
        out.push(found.map(|rect| {
            taken.push(rect);
            Placement {
                rect,
                moved: rect.distance(anchor) > gap + 0.5,
            }
        }));
    }
    out
}

/// Every box a label may take around `anchor`, nearest first; right of the anchor wins
/// a tie with left of it, left wins over above and below.
fn candidates(anchor: [f32; 2], [w, h]: [f32; 2], gap: f32) -> Vec<Rect> {
    let [ax, ay] = anchor;
    let mut all: Vec<(f32, Rect)> = Vec::new();
    let mut push = |x: f32, y: f32, rank: f32| {
        let r = Rect { x, y, w, h };
        all.push((r.distance(anchor) + rank, r));
    };
    for i in 0..=STEPS_ACROSS {
        let dx = gap + i as f32 * 0.5 * w;
        for j in 0..=2 * STEPS_UP {
            // 0, -1, +1, -2, +2, …: up before down.
            let k = if j % 2 == 0 { j / 2 } else { -(j + 1) / 2 };
            let y = ay - 0.5 * h + k as f32 * (h + 1.0);
            push(ax + dx, y, 0.0);
            push(ax - dx - w, y, 0.25);
        }
    }
    for k in 0..STEPS_UP {
        let dy = gap + k as f32 * (h + 1.0);
        push(ax - 0.5 * w, ay - dy - h, 0.5);
        push(ax - 0.5 * w, ay + dy, 0.5);
    }
    // A stable sort keeps the order above among equally near boxes.
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    all.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic generator (xorshift) so the test needs no crate.
    fn next(state: &mut u64) -> f32 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn placed_labels_never_overlap() {
        let bounds = Rect {
            x: 0.0,
            y: 0.0,
            w: 600.0,
            h: 900.0,
        };
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        for round in 0..50 {
            // Crowds of labels, many on one spot (like hips and upper legs in a side view).
            let n = 5 + round % 40;
            let spread = if round % 2 == 0 { 40.0 } else { 500.0 };
            let labels: Vec<([f32; 2], [f32; 2])> = (0..n)
                .map(|_| {
                    let a = [
                        50.0 + spread * next(&mut seed),
                        100.0 + spread * next(&mut seed),
                    ];
                    (a, [20.0 + 90.0 * next(&mut seed), 11.0])
                })
                .collect();
            let obstacles: Vec<Rect> = labels.iter().map(|l| Rect::around(l.0, 4.0)).collect();
            let placed = place_labels(&labels, 7.0, bounds, &obstacles);
            assert_eq!(placed.len(), labels.len());
            let boxes: Vec<Rect> = placed.iter().flatten().map(|p| p.rect).collect();
            for (i, a) in boxes.iter().enumerate() {
                assert!(a.inside(&bounds), "{a:?}");
                assert!(
                    !obstacles.iter().any(|o| o.overlaps(a)),
                    "{a:?} on a marker"
                );
                for b in &boxes[i + 1..] {
                    assert!(!a.overlaps(b), "round {round}: {a:?} overlaps {b:?}");
                }
            }
            if spread > 100.0 && n < 20 {
                assert_eq!(boxes.len(), n, "round {round}: room for all");
            }
        }
    }

    #[test]
    fn a_lone_label_sits_right_of_its_anchor_and_moves_only_when_it_must() {
        let bounds = Rect {
            x: 0.0,
            y: 0.0,
            w: 300.0,
            h: 300.0,
        };
        let one = place_labels(&[([100.0, 100.0], [50.0, 11.0])], 6.0, bounds, &[]);
        let p = one[0].expect("placed");
        assert_eq!((p.rect.x, p.moved), (106.0, false));
        // Near the right edge it goes to the left, still unmoved.
        let edge = place_labels(&[([280.0, 100.0], [50.0, 11.0])], 6.0, bounds, &[]);
        let p = edge[0].expect("placed");
        assert_eq!((p.rect.x + p.rect.w, p.moved), (274.0, false));
        // Five labels on one anchor: right, left, above and below it, then one that has
        // to move away and is marked so.
        let five = place_labels(&[([100.0, 100.0], [50.0, 11.0]); 5], 6.0, bounds, &[]);
        let five: Vec<Placement> = five.into_iter().flatten().collect();
        assert_eq!(five.len(), 5);
        let spots: Vec<[f32; 2]> = five.iter().map(|p| [p.rect.x, p.rect.y]).collect();
        assert_eq!(
            spots[..4],
            [[106.0, 94.5], [44.0, 94.5], [75.0, 83.0], [75.0, 106.0]]
        );
        assert_eq!(
            five.iter().map(|p| p.moved).collect::<Vec<_>>(),
            [false, false, false, false, true]
        );
        // No room, and non-finite anchors: left out.
        let tiny = Rect { w: 20.0, ..bounds };
        assert_eq!(
            place_labels(&[([10.0, 10.0], [50.0, 11.0])], 6.0, tiny, &[]),
            [None]
        );
        let nan = place_labels(&[([f32::NAN, 1.0], [5.0, 5.0])], 1.0, bounds, &[]);
        assert_eq!(nan, [None]);
    }
}
