//! Single-pass connected-component labelling over runs.
//!
//! Rows arrive top to bottom as lists of [`Run`]s. Each run of the current
//! row is compared with the runs of the row above by a two-pointer sweep; a
//! run that touches none opens a new blob, a run that touches several joins
//! them (union-find over *slots*, each slot holding the running statistics of
//! one blob). When a row is done, every blob that no run of that row touched
//! can never grow again: it is finished, filtered by area and moved to the
//! output, and its slot is recycled. No label image exists; memory depends on
//! the width, not on the number of rows.
//!
//! # Bounds
//! With `R` runs per row, at most `R` blobs are alive after a row (one per
//! run at most), and at most `2R` while a row is being merged (those of the
//! row above plus new ones). So `L = 2R` slots never overflow; with
//! `R = ⌈W/2⌉` nothing overflows at all. Fewer slots are allowed: a run that
//! finds no free slot is dropped and the frame is flagged
//! ([`LabelFlags::slots_overflow`]). `B` bounds the finished blobs kept per
//! frame; more set [`LabelFlags::blobs_overflow`] (and are counted).
//!
//! # Panics
//! Never. Run lists are checked at [`Labeler::push_row`] (sorted, disjoint,
//! inside `u16`); slot indices are bounded by construction (`L ≤ u16::MAX`).

use crate::runs::Run;
use heapless::Vec;

/// How pixels touch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Connectivity {
    /// Edge neighbours only.
    Four,
    /// Edge and corner neighbours (OpenCV's default).
    #[default]
    Eight,
}

/// Statistics of one connected component, as OpenCV's
/// `connectedComponentsWithStats` reports them (full-frame coordinates).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Blob {
    /// Pixel count.
    pub area: u32,
    /// Leftmost column.
    pub left: u16,
    /// Rightmost column (inclusive).
    pub right: u16,
    /// Top row.
    pub top: u16,
    /// Bottom row (inclusive).
    pub bottom: u16,
    /// Σ x over the pixels.
    pub sum_x: u64,
    /// Σ y over the pixels.
    pub sum_y: u64,
}

impl Blob {
    /// Bounding-box width.
    pub const fn width(&self) -> u16 {
        self.right - self.left + 1
    }

    /// Bounding-box height.
    pub const fn height(&self) -> u16 {
        self.bottom - self.top + 1
    }

    /// Centroid column.
    pub fn cx(&self) -> f64 {
        self.sum_x as f64 / self.area as f64
    }

    /// Centroid row.
    pub fn cy(&self) -> f64 {
        self.sum_y as f64 / self.area as f64
    }
}

/// A run list handed to [`Labeler::push_row`] was not usable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum LabelError {
    /// A run is empty, reversed, overlaps or touches the one before it, or
    /// lies beyond the configured width.
    BadRuns,
    /// More runs than the labeller's `R` (runs per row) holds.
    TooManyRuns {
        /// Runs given.
        got: usize,
        /// The capacity `R`.
        max: usize,
    },
    /// Rows must come strictly top to bottom.
    RowOrder {
        /// The row given.
        got: u16,
        /// The smallest row acceptable (`u16::MAX` once row `u16::MAX` was
        /// given: no row can follow it).
        expected: u16,
    },
}

impl core::fmt::Display for LabelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LabelError::BadRuns => f.write_str("runs must be non-empty, sorted and separated"),
            LabelError::TooManyRuns { got, max } => {
                write!(f, "{got} runs in one row, the labeller holds {max}")
            }
            LabelError::RowOrder { got, expected } => {
                write!(
                    f,
                    "row {got} given, rows must come in order from {expected}"
                )
            }
        }
    }
}

impl core::error::Error for LabelError {}

/// Capacity events of one frame. Any of them makes the frame untrustworthy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LabelFlags {
    /// A run found no free slot and was dropped.
    pub slots_overflow: bool,
    /// More finished blobs passed the filter than the output holds.
    pub blobs_overflow: bool,
}

impl LabelFlags {
    /// True when anything overflowed.
    pub const fn any(&self) -> bool {
        self.slots_overflow || self.blobs_overflow
    }
}

const FREE: u16 = u16::MAX;

/// One labeller slot: a blob's running statistics and its union-find link,
/// packed into 32 bytes (a [`Blob`] plus the two links would be 40).
#[derive(Clone, Copy)]
struct Slot {
    area: u32,
    left: u16,
    right: u16,
    top: u16,
    bottom: u16,
    parent: u16,
    /// The last row whose runs resolved to this root (the row itself, not
    /// row + 1: every `u16` is a valid row, so "no row" is not a stamp;
    /// ending a frame retires every root instead, see [`retire`]).
    seen: u16,
    sum_x: u64,
    sum_y: u64,
}

// The packing above is part of the memory bound the crate doc states.
const _: () = assert!(core::mem::size_of::<Slot>() == 32);

impl Slot {
    const EMPTY: Slot = Slot {
        area: 0,
        left: 0,
        right: 0,
        top: 0,
        bottom: 0,
        parent: FREE,
        seen: 0,
        sum_x: 0,
        sum_y: 0,
    };

    /// A new root holding one run.
    #[inline]
    fn of_run(me: u16, y: u16, run: Run) -> Slot {
        let mut s = Slot {
            area: 0,
            left: run.start,
            right: run.end - 1,
            top: y,
            bottom: y,
            parent: me,
            seen: y,
            sum_x: 0,
            sum_y: 0,
        };
        s.add_run_stats(y, run);
        s
    }

    /// Stats per run, not per pixel: a run adds its area, Σx in closed form
    /// and Σy = y · length.
    #[inline]
    fn add_run(&mut self, y: u16, run: Run) {
        self.left = self.left.min(run.start);
        self.right = self.right.max(run.end - 1);
        self.bottom = self.bottom.max(y);
        self.add_run_stats(y, run);
    }

    #[inline]
    fn add_run_stats(&mut self, y: u16, run: Run) {
        let n = run.len() as u64;
        // Σ x over [s, e) = (s + e - 1) · n / 2, computed without halving odd.
        self.sum_x += (run.start as u64 + run.end as u64 - 1) * n / 2;
        self.sum_y += y as u64 * n;
        self.area += n as u32;
    }

    #[inline]
    fn merge(&mut self, o: &Slot) {
        self.area += o.area;
        self.left = self.left.min(o.left);
        self.right = self.right.max(o.right);
        self.top = self.top.min(o.top);
        self.bottom = self.bottom.max(o.bottom);
        self.sum_x += o.sum_x;
        self.sum_y += o.sum_y;
    }

    fn blob(&self) -> Blob {
        Blob {
            area: self.area,
            left: self.left,
            right: self.right,
            top: self.top,
            bottom: self.bottom,
            sum_x: self.sum_x,
            sum_y: self.sum_y,
        }
    }
}

/// The slots and their union-find, apart from the row buffers so that a row
/// can be merged while both are borrowed.
struct Forest<const L: usize> {
    slots: [Slot; L],
    /// Recycled slots. Slots `fresh..L` have not been used this frame and are
    /// handed out in order, so starting a frame touches no slot at all.
    free: Vec<u16, L>,
    fresh: u16,
}

impl<const L: usize> Forest<L> {
    /// A free slot: a recycled one, else the next never-used one.
    #[inline]
    fn alloc(&mut self) -> Option<u16> {
        if let Some(s) = self.free.pop() {
            return Some(s);
        }
        if (self.fresh as usize) < L {
            self.fresh += 1;
            return Some(self.fresh - 1);
        }
        None
    }

    #[inline]
    fn release(&mut self, s: u16) {
        self.slots[s as usize].parent = FREE;
        // Cannot fail: every slot is on the free list at most once.
        let _ = self.free.push(s);
    }

    #[inline]
    fn find(&mut self, mut s: u16) -> u16 {
        let mut root = s;
        while self.slots[root as usize].parent != root {
            root = self.slots[root as usize].parent;
        }
        while self.slots[s as usize].parent != root {
            let next = self.slots[s as usize].parent;
            self.slots[s as usize].parent = root;
            s = next;
        }
        root
    }

    /// Joins root `b` into root `a` (both are copies of a few words, so the
    /// root kept is simply `a`).
    #[inline]
    fn union(&mut self, a: u16, b: u16) -> u16 {
        if a == b {
            return a;
        }
        let bb = self.slots[b as usize];
        self.slots[a as usize].merge(&bb);
        self.slots[b as usize].parent = a;
        a
    }
}

/// Where finished blobs go: the area filter and the output list.
struct Sink<const B: usize> {
    filter: AreaFilter,
    out: Vec<Blob, B>,
    overflow: bool,
    total: u32,
    dropped: u32,
}

impl<const B: usize> Sink<B> {
    fn emit(&mut self, blob: Blob) {
        self.total += 1;
        if !self.filter.keeps(blob.area) {
            return;
        }
        if self.out.push(blob).is_err() {
            self.overflow = true;
            self.dropped += 1;
        }
    }

    fn clear(&mut self) {
        self.out.clear();
        self.overflow = false;
        self.total = 0;
        self.dropped = 0;
    }
}

/// Frees the slots of the row above (`prev`) that row `row` did not
/// continue, emitting the finished blobs; `None` (a gap in the rows, or the
/// end of the frame) retires them all.
fn retire<const L: usize, const B: usize>(
    prev: &[(Run, u16)],
    forest: &mut Forest<L>,
    sink: &mut Sink<B>,
    row: Option<u16>,
) {
    for &(_, p) in prev {
        let slot = &forest.slots[p as usize];
        if slot.parent == FREE {
            continue; // already handled via another run of the same blob
        }
        if slot.parent != p {
            forest.release(p); // merged into another root this row
        } else if Some(slot.seen) != row {
            sink.emit(slot.blob());
            forest.release(p);
        }
    }
}

/// Which finished blobs to keep: `min_area <= area <= max_area`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct AreaFilter {
    /// Smallest area kept (inclusive).
    pub min_area: u32,
    /// Largest area kept (inclusive).
    pub max_area: u32,
}

impl AreaFilter {
    /// Keeps every blob.
    pub const ALL: AreaFilter = AreaFilter {
        min_area: 0,
        max_area: u32::MAX,
    };

    /// Whether a blob of `area` pixels is kept.
    pub const fn keeps(&self, area: u32) -> bool {
        self.min_area <= area && area <= self.max_area
    }
}

/// The streaming labeller.
///
/// * `R` — runs per row (≤ ⌈W/2⌉ needed),
/// * `L` — blob slots (≤ `2R` needed),
/// * `B` — finished blobs kept per frame.
pub struct Labeler<const R: usize, const L: usize, const B: usize> {
    connectivity: Connectivity,
    width: u16,
    /// The runs of the row above (`rows_buf[pi]`) and of this row
    /// (`rows_buf[pi ^ 1]`) with their labels; moving to the next row flips
    /// `pi` instead of moving the buffers.
    rows_buf: [Vec<(Run, u16), R>; 2],
    pi: usize,
    forest: Forest<L>,
    sink: Sink<B>,
    /// The smallest row acceptable next (`u32`: one past row `u16::MAX`).
    next_row: u32,
    rows: u16,
    slots_overflow: bool,
    runs_total: u32,
}

impl<const R: usize, const L: usize, const B: usize> Labeler<R, L, B> {
    /// A labeller for rows of `width` pixels.
    pub fn new(width: u16, connectivity: Connectivity, filter: AreaFilter) -> Self {
        const {
            assert!(R > 0, "R (runs per row) must be > 0");
            assert!(
                L > 0 && L < u16::MAX as usize,
                "L (slots) must be in 1..65535"
            );
            assert!(B > 0, "B (blobs out) must be > 0");
        }
        let mut s = Labeler {
            connectivity,
            width,
            rows_buf: [Vec::new(), Vec::new()],
            pi: 0,
            forest: Forest {
                slots: [Slot::EMPTY; L],
                free: Vec::new(),
                fresh: 0,
            },
            sink: Sink {
                filter,
                out: Vec::new(),
                overflow: false,
                total: 0,
                dropped: 0,
            },
            next_row: 0,
            rows: 0,
            slots_overflow: false,
            runs_total: 0,
        };
        s.reset();
        s
    }

    /// Forgets the current frame and starts a new one.
    pub fn reset(&mut self) {
        self.rows_buf[0].clear();
        self.rows_buf[1].clear();
        // O(1): no slot is reachable from an empty row buffer, and slots are
        // initialised when handed out.
        self.forest.free.clear();
        self.forest.fresh = 0;
        self.sink.clear();
        self.next_row = 0;
        self.rows = 0;
        self.slots_overflow = false;
        self.runs_total = 0;
    }

    /// Changes the area filter (takes effect for blobs finished from now on).
    pub fn set_filter(&mut self, filter: AreaFilter) {
        self.sink.filter = filter;
    }

    /// Checks a run list: at most `R` runs, non-empty, sorted, separated by
    /// at least one background pixel, inside the width.
    pub fn check_runs(&self, runs: &[Run]) -> Result<(), LabelError> {
        // More than R would not fit the row buffer and be lost without a
        // flag (found by fuzzing).
        if runs.len() > R {
            return Err(LabelError::TooManyRuns {
                got: runs.len(),
                max: R,
            });
        }
        let mut min_start = 0u32;
        for r in runs {
            if (r.start as u32) < min_start || r.end <= r.start || r.end > self.width {
                return Err(LabelError::BadRuns);
            }
            min_start = r.end as u32 + 1;
        }
        Ok(())
    }

    /// Adds row `y` with its runs. Rows must increase; a skipped row counts as
    /// a row without laser.
    pub fn push_row(&mut self, y: u16, runs: &[Run]) -> Result<(), LabelError> {
        if self.rows > 0 && (y as u32) < self.next_row {
            return Err(LabelError::RowOrder {
                got: y,
                expected: self.next_row.min(u16::MAX as u32) as u16,
            });
        }
        self.check_runs(runs)?;
        if self.rows > 0 && y as u32 > self.next_row {
            // A gap: nothing of the row above can touch this row.
            let prev = &mut self.rows_buf[self.pi];
            retire(prev, &mut self.forest, &mut self.sink, None);
            prev.clear();
        }
        self.push_checked(y, runs);
        Ok(())
    }

    /// [`push_row`](Self::push_row) without the checks; the caller has
    /// produced `runs` with [`crate::runs::extract`] and rows in order.
    ///
    /// One two-pointer sweep over this row's runs and the row above's: `j`
    /// never moves back, so a row costs O(runs here + runs above) plus the
    /// union-find work.
    pub(crate) fn push_checked(&mut self, y: u16, runs: &[Run]) {
        debug_assert!(self.check_runs(runs).is_ok());
        // Compared in u32: `end + reach` reaches 65536 at width `u16::MAX`.
        let reach = match self.connectivity {
            Connectivity::Four => 0u32,
            Connectivity::Eight => 1u32,
        };
        let [b0, b1] = &mut self.rows_buf;
        let (prev, cur) = if self.pi == 0 { (b0, b1) } else { (b1, b0) };
        let prev: &[(Run, u16)] = prev;
        let forest = &mut self.forest;
        cur.clear();
        let mut j = 0usize;
        self.runs_total += runs.len() as u32;
        for &run in runs {
            // Skip runs of the row above that end before this run can touch.
            while j < prev.len() && prev[j].0.end as u32 + reach <= run.start as u32 {
                j += 1;
            }
            let mut label = FREE;
            let mut last = FREE;
            for &(p, l) in &prev[j..] {
                if p.start as u32 >= run.end as u32 + reach {
                    break;
                }
                // Runs of one blob in the row above share a label; its root
                // has already been joined.
                if l == last {
                    continue;
                }
                last = l;
                let r = forest.find(l);
                label = if label == FREE {
                    r
                } else {
                    forest.union(label, r)
                };
            }
            if label == FREE {
                match forest.alloc() {
                    Some(s) => {
                        forest.slots[s as usize] = Slot::of_run(s, y, run);
                        label = s;
                    }
                    None => {
                        self.slots_overflow = true;
                        continue;
                    }
                }
            } else {
                forest.slots[label as usize].add_run(y, run);
            }
            // Cannot fail: `cur` holds as many runs as `runs` may.
            let _ = cur.push((run, label));
        }
        // Resolve the labels of this row to their final roots.
        for e in cur.iter_mut() {
            let r = forest.find(e.1);
            e.1 = r;
            forest.slots[r as usize].seen = y;
        }
        retire(prev, forest, &mut self.sink, Some(y));
        self.pi ^= 1;
        self.next_row = y as u32 + 1;
        self.rows = self.rows.saturating_add(1);
    }

    /// Ends the frame: every blob still open is finished. Returns the blobs
    /// that passed the area filter, in the order they were finished.
    pub fn finish(&mut self) -> &[Blob] {
        let prev = &mut self.rows_buf[self.pi];
        retire(prev, &mut self.forest, &mut self.sink, None);
        prev.clear();
        &self.sink.out
    }

    /// The blobs finished so far.
    pub fn blobs(&self) -> &[Blob] {
        &self.sink.out
    }

    /// Capacity events of this frame.
    pub fn flags(&self) -> LabelFlags {
        LabelFlags {
            slots_overflow: self.slots_overflow,
            blobs_overflow: self.sink.overflow,
        }
    }

    /// Blobs finished this frame, before the area filter.
    pub fn blobs_total(&self) -> u32 {
        self.sink.total
    }

    /// Blobs that passed the filter but did not fit the output.
    pub fn blobs_dropped(&self) -> u32 {
        self.sink.dropped
    }

    /// Runs seen this frame.
    pub fn runs_total(&self) -> u32 {
        self.runs_total
    }

    /// Slots in use now.
    pub fn live(&self) -> usize {
        self.forest.fresh as usize - self.forest.free.len()
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::runs::extract;
    use std::vec::Vec as StdVec;

    /// Flood fill over a mask: (area, left, right, top, bottom, Σx, Σy) per
    /// component, sorted. Shares no code with the labeller.
    fn flood(mask: &[bool], w: usize, h: usize, eight: bool) -> StdVec<[u64; 7]> {
        let mut seen = std::vec![false; mask.len()];
        let mut out = StdVec::new();
        for start in 0..mask.len() {
            if !mask[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            let mut stack = std::vec![start];
            let mut b = [0, u64::MAX, 0, u64::MAX, 0, 0, 0];
            while let Some(i) = stack.pop() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                b[0] += 1;
                b[1] = b[1].min(x as u64);
                b[2] = b[2].max(x as u64);
                b[3] = b[3].min(y as u64);
                b[4] = b[4].max(y as u64);
                b[5] += x as u64;
                b[6] += y as u64;
                for (dx, dy) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    if !eight && dx != 0 && dy != 0 {
                        continue;
                    }
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            out.push(b);
        }
        out.sort();
        out
    }

    use proptest::prelude::*;

    proptest! {
        /// Random masks from sparse to dense, both connectivities, labelled
        /// twice by one labeller (so a reused labeller starts clean), against
        /// the flood fill. Capacities are the documented worst case.
        #[test]
        fn matches_flood_fill(
            w in 1usize..24,
            h in 1usize..16,
            density in 0u32..100,
            seed in any::<u64>(),
            eight in any::<bool>(),
        ) {
            let mut x = seed | 1;
            let mask: StdVec<bool> = (0..w * h)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x % 100) < density as u64
                })
                .collect();
            let conn = if eight { Connectivity::Eight } else { Connectivity::Four };
            let mut l: Labeler<12, 24, 400> = Labeler::new(w as u16, conn, AreaFilter::ALL);
            for _ in 0..2 {
                l.reset();
                for y in 0..h {
                    let scores: StdVec<u8> = mask[y * w..(y + 1) * w].iter().map(|&m| m as u8).collect();
                    let mut runs: Vec<Run, 12> = Vec::new();
                    extract(&scores, 0, &mut runs).unwrap();
                    l.push_row(y as u16, &runs).unwrap();
                }
                let mut got: StdVec<[u64; 7]> = l
                    .finish()
                    .iter()
                    .map(|b| [b.area as u64, b.left as u64, b.right as u64, b.top as u64, b.bottom as u64, b.sum_x, b.sum_y])
                    .collect();
                got.sort();
                prop_assert!(!l.flags().any());
                prop_assert_eq!(&got, &flood(&mask, w, h, eight));
            }
        }
    }

    /// Labels an image given as rows of `#`/`.` and returns sorted
    /// (area, left, top, width, height) tuples.
    fn label(rows: &[&str], conn: Connectivity) -> StdVec<(u32, u16, u16, u16, u16)> {
        let w = rows[0].len() as u16;
        let mut l: Labeler<16, 32, 16> = Labeler::new(w, conn, AreaFilter::ALL);
        for (y, r) in rows.iter().enumerate() {
            let scores: StdVec<u8> = r.bytes().map(|b| (b == b'#') as u8).collect();
            let mut runs: Vec<Run, 16> = Vec::new();
            extract(&scores, 0, &mut runs).unwrap();
            l.push_row(y as u16, &runs).unwrap();
        }
        let mut v: StdVec<_> = l
            .finish()
            .iter()
            .map(|b| (b.area, b.left, b.top, b.width(), b.height()))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn diagonal_joins_only_at_eight() {
        let img = ["#..", ".#.", "..#"];
        assert_eq!(label(&img, Connectivity::Eight), [(3, 0, 0, 3, 3)]);
        assert_eq!(label(&img, Connectivity::Four).len(), 3);
    }

    #[test]
    fn u_shape_merges_on_the_last_row() {
        let img = ["#.#.#", "#.#.#", "#####"];
        assert_eq!(label(&img, Connectivity::Four), [(11, 0, 0, 5, 3)]);
    }

    #[test]
    fn blobs_finish_early_and_slots_recycle() {
        let mut l: Labeler<4, 2, 8> = Labeler::new(4, Connectivity::Eight, AreaFilter::ALL);
        for y in 0..100u16 {
            let runs = if y % 2 == 0 {
                &[Run { start: 0, end: 2 }][..]
            } else {
                &[][..]
            };
            l.push_row(y, runs).unwrap();
            assert!(l.live() <= 1);
        }
        assert_eq!(l.finish().len(), 8);
        assert!(l.flags().blobs_overflow);
        assert_eq!(l.blobs_total(), 50);
        assert_eq!(l.blobs_dropped(), 42);
    }

    #[test]
    fn centroid_and_filter() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(
            8,
            Connectivity::Eight,
            AreaFilter {
                min_area: 2,
                max_area: 4,
            },
        );
        l.push_row(10, &[Run { start: 2, end: 5 }, Run { start: 7, end: 8 }])
            .unwrap();
        let b = l.finish();
        assert_eq!(b.len(), 1);
        assert_eq!((b[0].cx(), b[0].cy()), (3.0, 10.0));
    }

    #[test]
    fn bad_runs_and_row_order_are_errors() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(8, Connectivity::Eight, AreaFilter::ALL);
        let touching = [Run { start: 0, end: 2 }, Run { start: 2, end: 3 }];
        assert_eq!(l.push_row(0, &touching), Err(LabelError::BadRuns));
        assert_eq!(
            l.push_row(0, &[Run { start: 7, end: 9 }]),
            Err(LabelError::BadRuns)
        );
        assert_eq!(
            l.push_row(0, &[Run { start: 3, end: 3 }]),
            Err(LabelError::BadRuns)
        );
        l.push_row(5, &[]).unwrap();
        assert_eq!(
            l.push_row(5, &[]),
            Err(LabelError::RowOrder {
                got: 5,
                expected: 6
            })
        );
    }

    /// Regressions from the `labeler_runs` fuzz target: row `u16::MAX` was
    /// accepted twice in a row (the row counter saturated), and more runs
    /// than `R` were accepted and the extra ones lost without a flag.
    #[test]
    fn fuzz_regressions_last_row_and_too_many_runs() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(8, Connectivity::Eight, AreaFilter::ALL);
        l.push_row(u16::MAX - 1, &[Run { start: 0, end: 2 }])
            .unwrap();
        l.push_row(u16::MAX, &[Run { start: 0, end: 2 }]).unwrap();
        assert!(matches!(
            l.push_row(u16::MAX, &[Run { start: 0, end: 2 }]),
            Err(LabelError::RowOrder { .. })
        ));
        assert_eq!(l.finish().len(), 1);

        let mut l: Labeler<4, 5, 3> = Labeler::new(64, Connectivity::Eight, AreaFilter::ALL);
        let five: StdVec<Run> = (0..5)
            .map(|i| Run {
                start: 5 + 10 * i,
                end: 10 + 10 * i,
            })
            .collect();
        assert_eq!(
            l.push_row(0, &five),
            Err(LabelError::TooManyRuns { got: 5, max: 4 })
        );
        l.push_row(1, &five[..4]).unwrap();
        assert_eq!(l.finish().len(), 3);
        assert!(l.flags().blobs_overflow);
    }

    #[test]
    fn slot_exhaustion_is_flagged_not_a_panic() {
        let mut l: Labeler<8, 2, 8> = Labeler::new(8, Connectivity::Four, AreaFilter::ALL);
        let runs = [
            Run { start: 0, end: 1 },
            Run { start: 2, end: 3 },
            Run { start: 4, end: 5 },
        ];
        l.push_row(0, &runs).unwrap();
        assert!(l.flags().slots_overflow);
        l.finish();
    }

    #[test]
    fn skipped_rows_split_blobs() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(4, Connectivity::Eight, AreaFilter::ALL);
        l.push_row(0, &[Run { start: 0, end: 2 }]).unwrap();
        l.push_row(2, &[Run { start: 0, end: 2 }]).unwrap();
        assert_eq!(l.finish().len(), 2);
    }

    /// Regression: at width `u16::MAX` a run ends at 65535 and `end + 1`
    /// (8-connectivity reach) overflowed `u16`: a panic in debug builds and a
    /// wrapped comparison (every run above skipped, blobs split) in release.
    #[test]
    fn full_u16_width_does_not_overflow_the_reach() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(u16::MAX, Connectivity::Eight, AreaFilter::ALL);
        let last = [Run {
            start: 65533,
            end: 65535,
        }];
        l.push_row(0, &last).unwrap();
        l.push_row(
            1,
            &[
                Run { start: 0, end: 1 },
                Run {
                    start: 65532,
                    end: 65533,
                },
            ],
        )
        .unwrap();
        let b = l.finish();
        assert_eq!(b.len(), 2);
        let big = b.iter().find(|b| b.area == 3).unwrap();
        assert_eq!(
            (big.left, big.right, big.top, big.bottom),
            (65532, 65534, 0, 1)
        );
    }

    /// Regression: the row stamp was `y + 1` in `u16`, so row `u16::MAX`
    /// stamped its blobs 0, which is also what `finish` computed as the
    /// "no row" stamp: its blobs were never emitted (a clean-looking, empty
    /// result), and the same row could be pushed twice.
    #[test]
    fn the_last_u16_row_is_emitted_and_cannot_repeat() {
        let mut l: Labeler<4, 8, 8> = Labeler::new(8, Connectivity::Eight, AreaFilter::ALL);
        l.push_row(u16::MAX - 1, &[Run { start: 0, end: 2 }])
            .unwrap();
        l.push_row(
            u16::MAX,
            &[Run { start: 1, end: 3 }, Run { start: 5, end: 6 }],
        )
        .unwrap();
        assert_eq!(
            l.push_row(u16::MAX, &[]),
            Err(LabelError::RowOrder {
                got: u16::MAX,
                expected: u16::MAX
            })
        );
        let mut v: StdVec<_> = l
            .finish()
            .iter()
            .map(|b| (b.area, b.top, b.bottom))
            .collect();
        v.sort();
        assert_eq!(v, [(1, u16::MAX, u16::MAX), (4, u16::MAX - 1, u16::MAX)]);
        assert!(!l.flags().any());
    }
}
