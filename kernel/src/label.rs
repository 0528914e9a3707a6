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
    fn of_run(y: u16, run: Run) -> Blob {
        let mut b = Blob {
            area: 0,
            left: run.start,
            right: run.end - 1,
            top: y,
            bottom: y,
            sum_x: 0,
            sum_y: 0,
        };
        b.add_run_stats(y, run);
        b
    }

    fn add_run(&mut self, y: u16, run: Run) {
        self.left = self.left.min(run.start);
        self.right = self.right.max(run.end - 1);
        self.bottom = self.bottom.max(y);
        self.add_run_stats(y, run);
    }

    fn add_run_stats(&mut self, y: u16, run: Run) {
        let n = run.len() as u64;
        // Σ x over [s, e) = (s + e - 1) · n / 2, computed without halving odd.
        self.sum_x += (run.start as u64 + run.end as u64 - 1) * n / 2;
        self.sum_y += y as u64 * n;
        self.area += n as u32;
    }

    fn merge(&mut self, o: &Blob) {
        self.area += o.area;
        self.left = self.left.min(o.left);
        self.right = self.right.max(o.right);
        self.top = self.top.min(o.top);
        self.bottom = self.bottom.max(o.bottom);
        self.sum_x += o.sum_x;
        self.sum_y += o.sum_y;
    }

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

#[derive(Clone, Copy)]
struct Slot {
    parent: u16,
    /// Row stamp (row + 1, so `u32`: row `u16::MAX` must not wrap to the
    /// stamp of "no row") of the last row whose runs resolved to this root.
    seen: u32,
    blob: Blob,
}

impl Slot {
    const EMPTY: Slot = Slot {
        parent: FREE,
        seen: 0,
        blob: Blob {
            area: 0,
            left: 0,
            right: 0,
            top: 0,
            bottom: 0,
            sum_x: 0,
            sum_y: 0,
        },
    };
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
    filter: AreaFilter,
    width: u16,
    prev: Vec<(Run, u16), R>,
    cur: Vec<(Run, u16), R>,
    slots: [Slot; L],
    free: Vec<u16, L>,
    out: Vec<Blob, B>,
    /// The smallest row acceptable next (`u32`: one past row `u16::MAX`).
    next_row: u32,
    rows: u16,
    flags: LabelFlags,
    blobs_total: u32,
    blobs_dropped: u32,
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
            filter,
            width,
            prev: Vec::new(),
            cur: Vec::new(),
            slots: [Slot::EMPTY; L],
            free: Vec::new(),
            out: Vec::new(),
            next_row: 0,
            rows: 0,
            flags: LabelFlags::default(),
            blobs_total: 0,
            blobs_dropped: 0,
            runs_total: 0,
        };
        s.reset();
        s
    }

    /// Forgets the current frame and starts a new one.
    pub fn reset(&mut self) {
        self.prev.clear();
        self.cur.clear();
        self.free.clear();
        for i in (0..L as u16).rev() {
            self.slots[i as usize].parent = FREE;
            // Cannot fail: the list holds L entries.
            let _ = self.free.push(i);
        }
        self.out.clear();
        self.next_row = 0;
        self.rows = 0;
        self.flags = LabelFlags::default();
        self.blobs_total = 0;
        self.blobs_dropped = 0;
        self.runs_total = 0;
    }

    /// Changes the area filter (takes effect for blobs finished from now on).
    pub fn set_filter(&mut self, filter: AreaFilter) {
        self.filter = filter;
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
            // A gap: nothing of the row above can touch this row. The row
            // above had stamp `next_row`, so `y` (larger) retires it all.
            self.retire_prev(y as u32);
            self.prev.clear();
        }
        self.push_checked(y, runs);
        Ok(())
    }

    /// [`push_row`](Self::push_row) without the checks; the caller has
    /// produced `runs` with [`crate::runs::extract`] and rows in order.
    pub(crate) fn push_checked(&mut self, y: u16, runs: &[Run]) {
        debug_assert!(self.check_runs(runs).is_ok());
        let stamp = y as u32 + 1;
        // Compared in u32: `end + reach` reaches 65536 at width `u16::MAX`.
        let reach = match self.connectivity {
            Connectivity::Four => 0u32,
            Connectivity::Eight => 1u32,
        };
        self.cur.clear();
        let mut j = 0usize;
        for &run in runs {
            self.runs_total += 1;
            // Skip runs of the row above that end before this run can touch.
            while j < self.prev.len() && self.prev[j].0.end as u32 + reach <= run.start as u32 {
                j += 1;
            }
            let mut label = FREE;
            let mut i = j;
            while i < self.prev.len() && (self.prev[i].0.start as u32) < run.end as u32 + reach {
                let r = self.find(self.prev[i].1);
                label = if label == FREE {
                    r
                } else {
                    self.union(label, r)
                };
                i += 1;
            }
            if label == FREE {
                match self.free.pop() {
                    Some(s) => {
                        self.slots[s as usize] = Slot {
                            parent: s,
                            seen: stamp,
                            blob: Blob::of_run(y, run),
                        };
                        label = s;
                    }
                    None => {
                        self.flags.slots_overflow = true;
                        continue;
                    }
                }
            } else {
                let slot = &mut self.slots[label as usize];
                slot.blob.add_run(y, run);
            }
            // Cannot fail: `cur` holds as many runs as `runs` may.
            let _ = self.cur.push((run, label));
        }
        // Resolve the labels of this row to their final roots.
        for k in 0..self.cur.len() {
            let r = self.find(self.cur[k].1);
            self.cur[k].1 = r;
            self.slots[r as usize].seen = stamp;
        }
        self.retire_prev(stamp);
        core::mem::swap(&mut self.prev, &mut self.cur);
        self.next_row = y as u32 + 1;
        self.rows = self.rows.saturating_add(1);
    }

    /// Frees the slots of the row above that this row did not continue.
    fn retire_prev(&mut self, stamp: u32) {
        for k in 0..self.prev.len() {
            let p = self.prev[k].1;
            let slot = self.slots[p as usize];
            if slot.parent == FREE {
                continue; // already handled via another run of the same blob
            }
            if slot.parent != p {
                self.release(p); // merged into another root this row
            } else if slot.seen != stamp {
                self.emit(slot.blob);
                self.release(p);
            }
        }
    }

    fn release(&mut self, s: u16) {
        self.slots[s as usize].parent = FREE;
        // Cannot fail: every slot is on the free list at most once.
        let _ = self.free.push(s);
    }

    fn emit(&mut self, blob: Blob) {
        self.blobs_total += 1;
        if !self.filter.keeps(blob.area) {
            return;
        }
        if self.out.push(blob).is_err() {
            self.flags.blobs_overflow = true;
            self.blobs_dropped += 1;
        }
    }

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

    fn union(&mut self, a: u16, b: u16) -> u16 {
        if a == b {
            return a;
        }
        // Keep the larger blob's slot as root so fewer stats move... both are
        // copies of a few words, so simply keep `a`.
        let bb = self.slots[b as usize].blob;
        self.slots[a as usize].blob.merge(&bb);
        self.slots[b as usize].parent = a;
        a
    }

    /// Ends the frame: every blob still open is finished. Returns the blobs
    /// that passed the area filter, in the order they were finished.
    pub fn finish(&mut self) -> &[Blob] {
        // A stamp no row pushed so far can have: the next row's.
        let stamp = self.next_row + 1;
        self.retire_prev(stamp);
        self.prev.clear();
        &self.out
    }

    /// The blobs finished so far.
    pub fn blobs(&self) -> &[Blob] {
        &self.out
    }

    /// Capacity events of this frame.
    pub fn flags(&self) -> LabelFlags {
        self.flags
    }

    /// Blobs finished this frame, before the area filter.
    pub fn blobs_total(&self) -> u32 {
        self.blobs_total
    }

    /// Blobs that passed the filter but did not fit the output.
    pub fn blobs_dropped(&self) -> u32 {
        self.blobs_dropped
    }

    /// Runs seen this frame.
    pub fn runs_total(&self) -> u32 {
        self.runs_total
    }

    /// Slots in use now.
    pub fn live(&self) -> usize {
        L - self.free.len()
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::runs::extract;
    use std::vec::Vec as StdVec;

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
