//! Limbs pressed along the body — beyond §4.2, whose regions by grid growth take every
//! connected piece of a layer as one limb.
//!
//! An arm hanging against the side, thighs pressed together, forearms crossed on the
//! chest: in the solid the two parts fuse along their length, and the seams that part
//! them on a mesh ([`crate::skeleton::seams`]) are not there in a scan, which holds only
//! the outside. What is left of the contact is the *groove* on either side of it. Seen
//! in a cross-section across the main trend, the fused piece is a torso with a disc
//! pressed into its side, and the outline turns sharply inwards where they meet, in
//! front and behind. Parts are cut at such concave corners by the *short-cut rule* of
//! part segmentation: two grooves are joined by a straight cut when the cut lies
//! inside, is short, and parts off a piece at least half as wide as the cut is long
//! (a forearm's cut runs across it; a flat hand is thinner than its cut). The cut's
//! cells are taken from the solid, so the body can be sliced again with the limb apart;
//! above the armpit the cross-section has no grooves, so the arm stays joined at the
//! shoulder.

use crate::skeleton::voxel::Grid;
use rayon::prelude::*;

/// A boundary cell is in a groove when at least this fraction of the window around it
/// is inside (a straight edge gives a half, a right-angled inward corner three
/// quarters).
pub const CONCAVE: f32 = 0.64;
/// The window's half-width, as a fraction of the extent (4.4 cm on a 1.75 m body), and
/// at least 4 cells, so that the outline's steps from cell to cell do not count as
/// grooves.
const WINDOW: f32 = 0.025;
/// The longest cut, as a fraction of the extent (a thigh's depth, about 19 cm).
const LONGEST: f32 = 0.11;
/// A cut parts off a piece whose equivalent diameter is at least the cut's length over
/// this (an arm's cut runs across its diameter; a hand lying flat is half as thick as
/// its cut is long).
const SHORT: f32 = 2.0;
/// The smallest piece a cut may part off: a disc of this radius, as a fraction of the
/// extent (a thin wrist, about 2 cm).
const SMALLEST: f32 = 0.012;
/// A groove runs along the limb: cuts of neighbouring cross-sections are joined across
/// gaps of up to this many sections, and a run of cuts shorter than [`SHORTEST_RUN`] (a
/// fraction of the extent, 7 cm on a 1.75 m body) is no contact (a chin over the neck,
/// a fold at the armpit).
const GAP: usize = 3;
const SHORTEST_RUN: f32 = 0.04;
/// How far a cut goes on past its grooves, in cells.
const PAST: f32 = 2.0;
/// At most this many grooves per cross-section (the deepest): a noisy outline has many
/// small ones, and each pair is tried.
const MOST_GROOVES: usize = 16;

/// The scale of one grid: the window's half-width, the longest cut and the smallest
/// piece, in cells.
#[derive(Clone, Copy, Debug)]
struct Scale {
    window: usize,
    longest: f32,
    smallest: usize,
}

impl Scale {
    fn of(cell: f32, extent: f32) -> Scale {
        let cells = |f: f32| f * extent / cell.max(f32::MIN_POSITIVE);
        Scale {
            window: cells(WINDOW).round().clamp(4.0, 12.0) as usize,
            longest: cells(LONGEST),
            smallest: (std::f32::consts::PI * cells(SMALLEST).powi(2)).ceil() as usize,
        }
    }
}

/// The cells of `solid` on a cut between grooves of some cross-section across the
/// grid's Y axis (the main trend), `extent` its length in the grid's unit. Sorted,
/// each once.
pub fn groove_cells(grid: &Grid, solid: &[bool], extent: f32) -> Vec<usize> {
    let scale = Scale::of(grid.size, extent);
    let (nx, ny, nz) = (
        grid.dims.x as usize,
        grid.dims.y as usize,
        grid.dims.z as usize,
    );
    let at = |k: usize, y: usize| k % nx + nx * (y + ny * (k / nx));
    // Holes inside a section (a sparse scan's unfilled cells) are no outline: filled.
    let sections: Vec<Vec<bool>> = (0..ny)
        .into_par_iter()
        .map(|y| filled((0..nx * nz).map(|k| solid[at(k, y)]).collect(), nx, nz))
        .collect();
    let mut cuts: Vec<Vec<usize>> = sections
        .par_iter()
        .map(|section| section_cuts(&Section::new(section.clone(), nx, nz), scale))
        .collect();
    bridge_gaps(&mut cuts, &sections, nx, nz);
    seal_between_sections(&mut cuts, &sections, nx, nz);
    let mut cut = vec![false; solid.len()];
    for (y, c) in cuts.iter().enumerate() {
        for &k in c {
            cut[at(k, y)] = solid[at(k, y)];
        }
    }
    let shortest = (SHORTEST_RUN * extent / grid.size.max(f32::MIN_POSITIVE)).ceil() as i32;
    let kept = long_runs(grid, &cut, shortest);
    widened(grid, solid, &kept)
}

/// `cells` and their solid 26-neighbours: where the groove moves between sections, or a
/// section borrowed its neighbours' cut, a thin cut leaves a gap a cell wide.
fn widened(grid: &Grid, solid: &[bool], cells: &[usize]) -> Vec<usize> {
    let nb = crate::skeleton::voxel::neighbours26();
    let mut out: Vec<usize> = cells.to_vec();
    for &i in cells {
        let c = grid.cell(i);
        for (d, _) in nb.iter() {
            let m = c + *d;
            if grid.contains(m) && solid[grid.index(m)] {
                out.push(grid.index(m));
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// `mask` with every cell outside it that the section's border cannot reach (through
/// cells outside, side by side) put inside.
fn filled(mut mask: Vec<bool>, w: usize, h: usize) -> Vec<bool> {
    let mut outside = vec![false; mask.len()];
    let mut stack: Vec<usize> = (0..mask.len())
        .filter(|&i| {
            let (x, y) = (i % w, i / w);
            !mask[i] && (x == 0 || y == 0 || x + 1 == w || y + 1 == h)
        })
        .collect();
    for &i in &stack {
        outside[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        let mut visit = |j: usize| {
            if !mask[j] && !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        };
        if x > 0 {
            visit(i - 1);
        }
        if x + 1 < w {
            visit(i + 1);
        }
        if y > 0 {
            visit(i - w);
        }
        if y + 1 < h {
            visit(i + w);
        }
    }
    for (m, &o) in mask.iter_mut().zip(&outside) {
        *m = !o;
    }
    mask
}

/// A cell of a section between two sections at most [`GAP`] apart that are both cut
/// within a cell of its column is cut too: a groove the outline's noise hid for a
/// section or two still parts the limb there.
fn bridge_gaps(cuts: &mut [Vec<usize>], sections: &[Vec<bool>], w: usize, h: usize) {
    let marked: Vec<Vec<bool>> = cuts
        .iter()
        .map(|c| {
            let mut m = vec![false; w * h];
            for &k in c {
                m[k] = true;
            }
            m
        })
        .collect();
    // Per section, whether a column (or its 8 neighbours) is cut there.
    let near: Vec<Vec<bool>> = marked
        .par_iter()
        .map(|m| {
            let mut n = m.clone();
            for (k, _) in m.iter().enumerate().filter(|(_, &v)| v) {
                for j in around(k, w, h) {
                    n[j] = true;
                }
            }
            n
        })
        .collect();
    let ny = cuts.len();
    for (y, cut) in cuts.iter_mut().enumerate() {
        for k in 0..w * h {
            if !sections[y][k] || marked[y][k] {
                continue;
            }
            let below = (1..=GAP).any(|g| y >= g && marked[y - g][k]);
            let above = (1..=GAP).any(|g| y + g < ny && near[y + g][k]);
            let below_near = (1..=GAP).any(|g| y >= g && near[y - g][k]);
            let above_exact = (1..=GAP).any(|g| y + g < ny && marked[y + g][k]);
            if (below && above) || (below_near && above_exact) {
                cut.push(k);
            }
        }
        cut.sort_unstable();
        cut.dedup();
    }
}

/// Each section's pieces once its cuts are taken out: a label per cell (`u32::MAX`
/// outside or on a cut), 8-connected.
fn section_pieces(section: &[bool], cut: &[usize], w: usize, h: usize) -> Vec<u32> {
    let mut open = section.to_vec();
    for &k in cut {
        open[k] = false;
    }
    Section::new(open, w, h).pieces().0
}

/// The piece of `to` each piece of `from` overlaps most, column by column.
fn best_match(from: &[u32], to: &[u32]) -> std::collections::HashMap<u32, u32> {
    let mut overlap: std::collections::HashMap<(u32, u32), usize> = Default::default();
    for (&a, &b) in from.iter().zip(to) {
        if a != u32::MAX && b != u32::MAX {
            *overlap.entry((a, b)).or_default() += 1;
        }
    }
    let mut best: std::collections::HashMap<u32, (usize, u32)> = Default::default();
    for (&(a, b), &n) in &overlap {
        let e = best.entry(a).or_insert((0, u32::MAX));
        if (n, std::cmp::Reverse(b)) > (e.0, std::cmp::Reverse(e.1)) {
            *e = (n, b);
        }
    }
    best.into_iter().map(|(a, (_, b))| (a, b)).collect()
}

/// Where a limb's piece in one section touches another piece of the next (the groove
/// moved by more than the cut is wide between them), the touching cells of the next
/// section are cut as well, so that the parts stay apart in 3-D, not only section by
/// section. Pieces that are one part in a section (the shoulder above the armpit) are
/// left joined.
fn seal_between_sections(cuts: &mut [Vec<usize>], sections: &[Vec<bool>], w: usize, h: usize) {
    let pieces: Vec<Vec<u32>> = (0..sections.len())
        .into_par_iter()
        .map(|y| section_pieces(&sections[y], &cuts[y], w, h))
        .collect();
    for y in 0..sections.len().saturating_sub(1) {
        if cuts[y].is_empty() && cuts[y + 1].is_empty() {
            continue;
        }
        let (lo, hi) = (&pieces[y], &pieces[y + 1]);
        let up = best_match(lo, hi);
        let down = best_match(hi, lo);
        let mut extra = Vec::new();
        for (k, &a) in lo.iter().enumerate() {
            if a == u32::MAX {
                continue;
            }
            for j in around(k, w, h).chain([k]) {
                let b = hi[j];
                if b != u32::MAX && up.get(&a) != Some(&b) && down.get(&b) != Some(&a) {
                    extra.push(j);
                }
            }
        }
        if !extra.is_empty() {
            cuts[y + 1].extend(extra);
            cuts[y + 1].sort_unstable();
            cuts[y + 1].dedup();
        }
    }
}

/// The cut cells in 26-connected runs spanning at least `shortest` sections along Y.
fn long_runs(grid: &Grid, cut: &[bool], shortest: i32) -> Vec<usize> {
    let (label, sizes) = crate::skeleton::voxel::components(grid, cut);
    let mut span = vec![(i32::MAX, i32::MIN); sizes.len()];
    for (i, &l) in label.iter().enumerate() {
        if l != u32::MAX {
            let y = grid.cell(i).y;
            let s = &mut span[l as usize];
            *s = (s.0.min(y), s.1.max(y));
        }
    }
    let long = |l: u32| l != u32::MAX && span[l as usize].1 - span[l as usize].0 + 1 >= shortest;
    (0..cut.len()).filter(|&i| long(label[i])).collect()
}

/// A 2-D mask, `w` × `h`, row-major.
struct Section {
    mask: Vec<bool>,
    w: usize,
    h: usize,
}

impl Section {
    fn new(mask: Vec<bool>, w: usize, h: usize) -> Section {
        Section { mask, w, h }
    }

    fn at(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.w
            && (y as usize) < self.h
            && self.mask[y as usize * self.w + x as usize]
    }

    fn xy(&self, i: usize) -> (isize, isize) {
        ((i % self.w) as isize, (i / self.w) as isize)
    }

    /// Per cell, the fraction of the `(2r + 1)²` window around it that is inside, for
    /// the boundary cells (inside, with a side-neighbour outside); 0 elsewhere.
    fn concavity(&self, r: usize) -> Vec<f32> {
        let (w, h) = (self.w, self.h);
        // Summed area: sum[(y) * (w + 1) + x] counts the cells above and left of (x, y).
        let mut sum = vec![0u32; (w + 1) * (h + 1)];
        for y in 0..h {
            for x in 0..w {
                sum[(y + 1) * (w + 1) + x + 1] =
                    sum[y * (w + 1) + x + 1] + sum[(y + 1) * (w + 1) + x] - sum[y * (w + 1) + x]
                        + u32::from(self.mask[y * w + x]);
            }
        }
        let area = ((2 * r + 1) * (2 * r + 1)) as f32;
        (0..w * h)
            .map(|i| {
                let (x, y) = self.xy(i);
                let edge = self.mask[i]
                    && [(1, 0), (-1, 0), (0, 1), (0, -1)]
                        .iter()
                        .any(|&(dx, dy)| !self.at(x + dx, y + dy));
                if !edge {
                    return 0.0;
                }
                let (x0, y0) = (
                    (x - r as isize).max(0) as usize,
                    (y - r as isize).max(0) as usize,
                );
                let (x1, y1) = ((x as usize + r + 1).min(w), (y as usize + r + 1).min(h));
                let inside = sum[y1 * (w + 1) + x1] + sum[y0 * (w + 1) + x0]
                    - sum[y0 * (w + 1) + x1]
                    - sum[y1 * (w + 1) + x0];
                inside as f32 / area
            })
            .collect()
    }

    /// The grooves: of each 8-connected run of boundary cells at least [`CONCAVE`], its
    /// most concave cell; the deepest [`MOST_GROOVES`].
    fn grooves(&self, r: usize) -> Vec<usize> {
        let c = self.concavity(r);
        let mut seen = vec![false; c.len()];
        let mut found: Vec<(f32, usize)> = Vec::new();
        for start in 0..c.len() {
            if seen[start] || c[start] < CONCAVE {
                continue;
            }
            seen[start] = true;
            let mut stack = vec![start];
            let mut best = (c[start], start);
            while let Some(i) = stack.pop() {
                if c[i] > best.0 {
                    best = (c[i], i);
                }
                for j in around(i, self.w, self.h) {
                    if self.mask[j] && !seen[j] && c[j] >= CONCAVE {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            found.push(best);
        }
        found.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        found.truncate(MOST_GROOVES);
        found.into_iter().map(|(_, i)| i).collect()
    }

    /// The cells of the straight cut from `a` to `b`, carried [`PAST`] cells on past
    /// either groove (so that it still reaches the outside when a neighbouring section
    /// borrows it) and thickened so that no 8-connected path crosses it; `None` when the
    /// cut between the grooves leaves the mask.
    fn cut(&self, a: usize, b: usize) -> Option<Vec<usize>> {
        let (pa, pb) = (self.xy(a), self.xy(b));
        let (dx, dy) = ((pb.0 - pa.0) as f32, (pb.1 - pa.1) as f32);
        let len = (dx * dx + dy * dy).sqrt().max(1.0);
        let steps = (2.0 * len).ceil() as isize;
        let past = (2.0 * PAST) as isize;
        let mut cells = Vec::with_capacity(steps as usize * 3);
        for s in -past..=steps + past {
            let t = s as f32 / steps as f32;
            let (x, y) = (
                (pa.0 as f32 + t * dx).round() as isize,
                (pa.1 as f32 + t * dy).round() as isize,
            );
            if !self.at(x, y) {
                if (0..=steps).contains(&s) {
                    return None;
                }
                continue;
            }
            for (ox, oy) in [(0, 0), (1, 0), (0, 1)] {
                if self.at(x + ox, y + oy) {
                    cells.push((y + oy) as usize * self.w + (x + ox) as usize);
                }
            }
        }
        cells.sort_unstable();
        cells.dedup();
        Some(cells)
    }

    /// The areas of the 8-connected pieces of the mask, largest first.
    fn piece_areas(&self) -> Vec<usize> {
        let (label, count) = self.pieces();
        let mut areas = vec![0usize; count];
        for &l in label.iter().filter(|&&l| l != u32::MAX) {
            areas[l as usize] += 1;
        }
        areas.sort_unstable_by(|a, b| b.cmp(a));
        areas
    }

    /// The 8-connected pieces of the mask: a label per cell (`u32::MAX` outside) and
    /// how many there are.
    fn pieces(&self) -> (Vec<u32>, usize) {
        let mut label = vec![u32::MAX; self.mask.len()];
        let mut next = 0u32;
        for start in 0..self.mask.len() {
            if !self.mask[start] || label[start] != u32::MAX {
                continue;
            }
            label[start] = next;
            let mut stack = vec![start];
            while let Some(i) = stack.pop() {
                for j in around(i, self.w, self.h) {
                    if self.mask[j] && label[j] == u32::MAX {
                        label[j] = next;
                        stack.push(j);
                    }
                }
            }
            next += 1;
        }
        (label, next as usize)
    }
}

/// The cells around cell `k` of a `w` × `h` section, side by side or corner to corner,
/// in [`NEIGHBOURS8`]'s order.
fn around(k: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = ((k % w) as isize, (k / w) as isize);
    NEIGHBOURS8.into_iter().filter_map(move |(dx, dy)| {
        let (mx, my) = (x + dx, y + dy);
        (mx >= 0 && my >= 0 && mx < w as isize && my < h as isize)
            .then(|| my as usize * w + mx as usize)
    })
}

const NEIGHBOURS8: [(isize, isize); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// The cells of one cross-section on its short cuts, shortest first; each cut is kept
/// when it parts off a new piece of at least the smallest area whose equivalent
/// diameter is at least the cut's length over [`SHORT`].
fn section_cuts(section: &Section, scale: Scale) -> Vec<usize> {
    let grooves = section.grooves(scale.window);
    if grooves.len() < 2 {
        return Vec::new();
    }
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (k, &a) in grooves.iter().enumerate() {
        for &b in &grooves[k + 1..] {
            let (pa, pb) = (section.xy(a), section.xy(b));
            let len = (((pa.0 - pb.0).pow(2) + (pa.1 - pb.1).pow(2)) as f32).sqrt();
            if (2.0..=scale.longest).contains(&len) {
                pairs.push((len, a, b));
            }
        }
    }
    pairs.sort_unstable_by(|p, q| p.0.total_cmp(&q.0).then((p.1, p.2).cmp(&(q.1, q.2))));
    let mut current = Section::new(section.mask.clone(), section.w, section.h);
    let big = |areas: &[usize]| areas.iter().filter(|&&a| a >= scale.smallest).count();
    let mut pieces = big(&current.piece_areas());
    let mut out = Vec::new();
    for (len, a, b) in pairs {
        let Some(cells) = current.cut(a, b) else {
            continue;
        };
        let mut trial = Section::new(current.mask.clone(), current.w, current.h);
        for &i in &cells {
            trial.mask[i] = false;
        }
        let areas = trial.piece_areas();
        if big(&areas) <= pieces {
            continue;
        }
        // The new piece is the smallest big one: it must be about as wide as the cut.
        let smallest_big = areas
            .iter()
            .copied()
            .filter(|&a| a >= scale.smallest)
            .min()
            .unwrap_or(0);
        let diameter = (4.0 * smallest_big as f32 / std::f32::consts::PI).sqrt();
        if len > SHORT * diameter {
            continue;
        }
        pieces = big(&areas);
        current = trial;
        out.extend(cells);
    }
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w` × `h` mask of ellipses (centre x, centre y, radius x, radius y), in cells.
    fn ellipses(w: usize, h: usize, shapes: &[(f32, f32, f32, f32)]) -> Section {
        let mask = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
                shapes.iter().any(|&(cx, cy, rx, ry)| {
                    ((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2) <= 1.0
                })
            })
            .collect();
        Section::new(mask, w, h)
    }

    /// A 1.75 m body on the default grid of 128 cells: 1.37 cm cells.
    fn scale() -> Scale {
        Scale::of(1.0, 128.0)
    }

    /// A cut is made, and every cell of it lies in the columns `xs` of a section `w` wide.
    fn assert_cut_between(cut: &[usize], w: usize, xs: std::ops::RangeInclusive<f32>) {
        assert!(!cut.is_empty());
        for &i in cut {
            let x = (i % w) as f32;
            assert!(xs.contains(&x), "cut at x {x}");
        }
    }

    #[test]
    fn an_arm_pressed_into_the_torso_is_parted_along_its_grooves() {
        // A torso 30 × 20 cm, an arm 9 cm across pressed 1.5 cm into its side.
        let (w, h) = (60, 40);
        let s = ellipses(w, h, &[(24.0, 20.0, 11.0, 7.5), (37.5, 20.0, 3.3, 3.3)]);
        let cut = section_cuts(&s, scale());
        assert_cut_between(&cut, w, 32.0..=37.0);
        let mut rest = Section::new(s.mask.clone(), w, h);
        for &i in &cut {
            rest.mask[i] = false;
        }
        assert_eq!(rest.piece_areas().len(), 2);
    }

    #[test]
    fn a_plain_torso_or_a_shallow_dent_is_not_cut() {
        let (w, h) = (60, 40);
        assert!(section_cuts(&ellipses(w, h, &[(30.0, 20.0, 11.0, 7.5)]), scale()).is_empty());
        // Shallow wide dents in front and behind (a spine's furrow, a belly's fold): no
        // groove sharp enough to cut at.
        let mut s = ellipses(w, h, &[(30.0, 20.0, 11.0, 7.5)]);
        let dents = ellipses(w, h, &[(30.0, 36.0, 10.0, 10.0), (30.0, 4.0, 10.0, 10.0)]);
        for (m, d) in s.mask.iter_mut().zip(&dents.mask) {
            *m &= !d;
        }
        assert!(s.mask.iter().filter(|&&m| m).count() > 200);
        assert!(section_cuts(&s, scale()).is_empty());
    }

    #[test]
    fn thighs_pressed_together_are_parted() {
        let (w, h) = (50, 40);
        let s = ellipses(w, h, &[(18.0, 20.0, 6.0, 6.5), (29.0, 20.0, 6.0, 6.5)]);
        let cut = section_cuts(&s, scale());
        assert_cut_between(&cut, w, 22.0..=25.0);
    }

    #[test]
    fn the_grid_cut_runs_along_the_limb_and_stops_where_it_joins() {
        // A torso with an arm pressed into its side for the lower part of its height and
        // joined to it by a shoulder above: the cut is only where they lie side by side.
        let grid = Grid {
            origin: glam::Vec3::ZERO,
            size: 1.0,
            dims: glam::IVec3::new(50, 40, 30),
        };
        let mut solid = vec![false; grid.len()];
        for (i, s) in solid.iter_mut().enumerate() {
            let c = grid.cell(i).as_vec3() + glam::Vec3::splat(0.5);
            let torso = ((c.x - 20.0) / 11.0).powi(2) + ((c.z - 15.0) / 7.5).powi(2) <= 1.0;
            let arm = (c.x - 33.5).powi(2) + (c.z - 15.0).powi(2) <= 3.3 * 3.3;
            let shoulder = c.y > 28.0 && (10.0..=36.0).contains(&c.x) && (c.z - 15.0).abs() < 7.0;
            *s = (torso || arm || shoulder) && c.y > 2.0 && c.y < 36.0;
        }
        let cut = groove_cells(&grid, &solid, 128.0);
        assert!(!cut.is_empty());
        for &i in &cut {
            let c = grid.cell(i);
            assert!(c.y <= 28, "cut at height {}", c.y);
            assert!((28..=33).contains(&c.x), "cut at x {}", c.x);
        }
    }
}
