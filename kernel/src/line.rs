//! The line profile: where the laser is in every column.
//!
//! Built in the same pass as the labelling, from the same runs. In each
//! column the laser pixels form vertical *segments* (consecutive laser rows).
//! The profile keeps, per column, the segment with the highest score (on a
//! tie, the largest total excess score, score − threshold), and reports its
//! score-weighted centroid row (sub-pixel) and that total as the strength.
//! The laser is the brightest red thing in its column; a red tape on the
//! floor or the face of a red box may cover more rows, and so add up to
//! more, but it is not as bright. Using one segment rather than every
//! laser pixel of the column keeps an isolated noise pixel or a faint
//! reflection rows away from moving the line: the centroid of all pixels
//! would land between them, on no surface at all.
//!
//! A segment may skip up to `gap` rows without laser (see
//! [`Config::line_gap`](crate::Config::line_gap)): a laser bright enough to
//! clip the sensor is white in its core, and a white pixel has no redness,
//! so the line reads as two thin red edges with a hole between them. Taking
//! the stronger edge would put the line a few rows off its centre, on one
//! side or the other from column to column; bridging the hole puts it on
//! the centre, where the centroid of the two edges is.
//!
//! The runner-up segment is kept too ([`LineProfile::second`]): the
//! steering may find the line there, on the floor, under something
//! brighter.
//!
//! Each column's *peak* is kept as well ([`LineProfile::peak`]): its highest
//! score, laser or not, and the row of it. The automatic threshold takes
//! the line's level from the peaks, and where a column has no segment at
//! all the peak is where a line too faint for the threshold would be: on a
//! red rug the ridge score keeps only what the laser adds over the red,
//! less than over the floor, and a threshold set half-way to the line's
//! usual level misses it. The steering takes such peaks for floor only
//! where a whole gap of them lies along the floor line ([`crate::decide`]).
//!
//! Memory: 34 bytes per column (the open segment, one array per field:
//! 12, so that adding a row is a vectorised loop; the best and runner-up
//! finished segments, packed: 20; the peak and its row: 2). The sums are
//! 32-bit: a segment's Σ w is at most 255 · [`MAX_ROWS`] (20 bits, kept under the
//! peak in one word, so that "brighter, then stronger" is one compare), and
//! Σ w · (y − top) at most 255 · `MAX_ROWS`² / 2 < 2³¹.
//! [`Config::validate`](crate::Config::validate)
//! bounds the stripe to `MAX_ROWS` rows; a profile fed directly ignores
//! rows farther below its top. (With the old unbounded stripe the 32-bit
//! sum overflowed at about 5800 rows: found by fuzzing.)

use crate::lanes::Lanes;
use crate::runs::Run;

/// Rows below the stripe top a profile takes: the sums above fit 32 bits.
pub const MAX_ROWS: u16 = 4096;

/// A peak's row byte for "too far below the top to say".
const NO_ROW: u8 = u8::MAX;

/// Bits of a segment's key below the peak: Σ w.
const W_BITS: u32 = 24;
const W_MASK: u32 = (1 << W_BITS) - 1;

/// The laser in one column.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LinePoint {
    /// Sub-pixel row of the line, full-frame coordinates.
    pub row: f32,
    /// Total excess score of the segment (Σ (score − threshold)).
    pub strength: u32,
    /// Rows the segment spans, first to last laser row (bridged rows
    /// included).
    pub thickness: u16,
    /// Highest score in the segment.
    pub peak: u8,
}

/// A column's highest score ([`LineProfile::peak`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ColumnPeak {
    /// The first row with the highest score, full-frame coordinates.
    pub row: u16,
    /// The score.
    pub score: u8,
}

/// A finished segment: `key` = highest score << 24 | Σw, Σw·(y − top),
/// rows spanned (0: none). Packed like [`Done`].
#[derive(Clone, Copy, Default)]
#[repr(C, packed(2))]
struct Seg {
    key: u32,
    wy: u32,
    rows: u16,
}

impl Seg {
    const NONE: Seg = Seg {
        key: 0,
        wy: 0,
        rows: 0,
    };

    /// The brightest segment is the laser; at the same peak, the stronger:
    /// the key's order.
    #[inline]
    fn beats(&self, o: &Seg) -> bool {
        self.rows > 0 && (o.rows == 0 || self.key > o.key)
    }
}

/// A column's finished segments: the best and the runner-up so far, packed
/// to 2-byte alignment (20 bytes; a field is only ever read or written by
/// value, never borrowed).
#[derive(Clone, Copy, Default)]
#[repr(C, packed(2))]
struct Done {
    best: Seg,
    second: Seg,
}

const _: () = assert!(core::mem::size_of::<Done>() == 20);

impl Done {
    const NONE: Done = Done {
        best: Seg::NONE,
        second: Seg::NONE,
    };

    #[inline]
    fn take(&mut self, seg: Seg) {
        let (best, second) = (self.best, self.second);
        if seg.beats(&best) {
            self.second = best;
            self.best = seg;
        } else if seg.beats(&second) {
            self.second = seg;
        }
    }
}

/// Per-column line positions for frames up to `W` pixels wide.
///
/// The open segments are kept as one array per field (12 bytes a column),
/// so that adding a row of laser pixels is a loop the compiler vectorises;
/// the finished ones, touched only when a segment ends, beside them.
pub struct LineProfile<const W: usize> {
    /// Open segment per column: highest score << 24 | Σw (0 when none is
    /// open).
    key: [u32; W],
    /// Σw·(y − top) of the open segment (0 when none is open).
    wy: [u32; W],
    /// Last row of the open segment (+1, 0 = none open).
    last: [u16; W],
    /// First row of the open segment (+1, like `last`).
    first: [u16; W],
    /// Best and second-best finished segments so far.
    done: [Done; W],
    /// Per column, the highest score of any pixel, and its row (see
    /// [`push_peaks`](Self::push_peaks)).
    peak: Lanes<W>,
    peak_row: Lanes<W>,
    width: u16,
    top: u16,
    gap: u16,
    finished: bool,
}

impl<const W: usize> LineProfile<W> {
    /// An empty profile.
    pub fn new() -> Self {
        const { assert!(W > 0 && W <= u16::MAX as usize, "W must be in 1..=65535") };
        LineProfile {
            key: [0; W],
            wy: [0; W],
            last: [0; W],
            first: [0; W],
            done: [Done::NONE; W],
            peak: Lanes::ZERO,
            peak_row: Lanes::ZERO,
            width: 0,
            top: 0,
            gap: 0,
            finished: false,
        }
    }

    /// Starts a frame of `width` columns whose stripe begins at row `top`;
    /// a segment may bridge up to `gap` rows without laser.
    pub fn reset(&mut self, width: u16, top: u16, gap: u16) {
        self.width = width.min(W as u16);
        self.top = top;
        self.gap = gap;
        self.finished = false;
        let w = self.width as usize;
        self.key[..w].fill(0);
        self.wy[..w].fill(0);
        self.last[..w].fill(0);
        self.first[..w].fill(0);
        self.done[..w].fill(Done::NONE);
        self.peak[..w].fill(0);
        self.peak_row[..w].fill(0);
    }

    /// Adds the laser pixels of row `y`: `runs` over `scores`, each weighted
    /// by its excess over `threshold`. A row above the top or
    /// [`MAX_ROWS`] or more below it is ignored.
    pub fn push_row(&mut self, y: u16, scores: &[u8], runs: &[Run], threshold: u8) {
        let dy = y.wrapping_sub(self.top);
        if dy >= MAX_ROWS {
            return;
        }
        let stamp = dy + 1;
        let dy = dy as u32;
        let w = (self.width as usize).min(scores.len());
        // Rows come in increasing order, so `stamp > last` for an open
        // segment; u32 so that a gap near u16::MAX cannot wrap.
        let reach = self.gap as u32 + 1;
        // A column whose open segment ended more than `gap` rows ago closes
        // it first (rare: found by one vectorised pass per run). Its last
        // row + 1 is in `1..=stamp - reach - 1`, which `l - 1` (wrapping:
        // 0, none open, becomes the largest) tells in one unsigned 16-bit
        // compare.
        let limit = (stamp as u32)
            .saturating_sub(reach + 1)
            .min(u16::MAX as u32) as u16;
        let gone = |l: u16| l.wrapping_sub(1) < limit;
        for run in runs {
            let (s, e) = (run.start as usize, (run.end as usize).min(w));
            if s >= e {
                continue;
            }
            if self.last[s..e].iter().fold(false, |a, &l| a | gone(l)) {
                for x in s..e {
                    if gone(self.last[x]) {
                        self.close(x);
                    }
                }
            }
            // Every column now continues its open segment or has none, and
            // one with none has key and Σw·y 0: the same arithmetic for
            // both. Three loops of one element width each: each vectorises
            // on x86-64 and aarch64 alike (one loop over all four fields
            // did not on aarch64).
            let (last, first) = (&mut self.last[s..e], &mut self.first[s..e]);
            for (f, &l) in first.iter_mut().zip(&*last) {
                *f = if l == 0 { stamp } else { *f };
            }
            last.fill(stamp);
            let (key, wy) = (&mut self.key[s..e], &mut self.wy[s..e]);
            for ((k, w), &v) in key.iter_mut().zip(wy.iter_mut()).zip(&scores[s..e]) {
                let wgt = v.saturating_sub(threshold) as u32;
                // The peak byte: `max` with the same Σw under the new peak
                // raises it exactly when `v` is higher. Σw stays below 2^20.
                *k = (*k).max((*k & W_MASK) | (v as u32) << W_BITS) + wgt;
                *w += wgt * dy;
            }
        }
    }

    /// Column `x`'s open segment, if it has one, as a finished one.
    #[inline]
    fn open_segment(&self, x: usize) -> Option<Seg> {
        let last = self.last[x];
        (last > 0).then(|| Seg {
            key: self.key[x],
            wy: self.wy[x],
            rows: last.wrapping_sub(self.first[x]).wrapping_add(1),
        })
    }

    /// Ends column `x`'s open segment, if any, into its finished ones.
    #[inline]
    fn close(&mut self, x: usize) {
        if let Some(seg) = self.open_segment(x) {
            self.done[x].take(seg);
        }
        self.key[x] = 0;
        self.wy[x] = 0;
        self.last[x] = 0;
    }

    /// Takes every score of row `y` (laser or not) into each column's
    /// peak: the highest score and the first row that has it. The row is
    /// kept in a byte: a peak 254 or more rows below the top has none. A
    /// row above the top or [`MAX_ROWS`] or more below it is ignored.
    ///
    /// The detector feeds it on every stripe row when its threshold is
    /// automatic: the peaks are the threshold's line level (their median),
    /// and where a column has no laser segment at all, its peak is the
    /// best guess of a line too faint for the threshold, which the steering
    /// may find on the floor ([`crate::decide`]).
    pub fn push_peaks(&mut self, y: u16, scores: &[u8]) {
        let dy = y.wrapping_sub(self.top);
        if dy >= MAX_ROWS {
            return;
        }
        // Row + 1, 0 for none, NO_ROW for too far down: bytes like the
        // peaks, so that the update vectorises (16-bit rows beside 8-bit
        // peaks did not: the plain pipeline took about 40 % longer).
        let stamp = (dy + 1).min(NO_ROW as u16) as u8;
        let w = (self.width as usize).min(scores.len());
        let (peaks, rows) = (&mut self.peak[..w], &mut self.peak_row[..w]);
        // 32 columns a step (two vectors), then the rest: the loop's own
        // count and branch once per two vectors.
        let update = |p: &mut [u8], r: &mut [u8], s: &[u8]| {
            for ((p, r), &s) in p.iter_mut().zip(r.iter_mut()).zip(s) {
                let up = s > *p;
                *p = (*p).max(s);
                *r = if up { stamp } else { *r };
            }
        };
        let mut pc = peaks.chunks_exact_mut(32);
        let mut rc = rows.chunks_exact_mut(32);
        let mut sc = scores[..w].chunks_exact(32);
        for ((p, r), s) in (&mut pc).zip(&mut rc).zip(&mut sc) {
            update(p, r, s);
        }
        update(pc.into_remainder(), rc.into_remainder(), sc.remainder());
    }

    /// The peak of column `x` ([`push_peaks`](Self::push_peaks)): its first
    /// row (full-frame) and score; `None` when no row scored above 0, or
    /// the peak lies 254 or more rows below the top, or peaks were not
    /// taken, or `x` is beyond the width.
    pub fn peak(&self, x: u16) -> Option<ColumnPeak> {
        if x >= self.width {
            return None;
        }
        let r = self.peak_row[x as usize];
        (r > 0 && r < NO_ROW).then(|| ColumnPeak {
            row: self.top.wrapping_add(r as u16 - 1),
            score: self.peak[x as usize],
        })
    }

    /// Every column's peak score (0 when peaks were not taken).
    pub fn peaks(&self) -> &[u8] {
        &self.peak[..self.width as usize]
    }

    /// Closes every open segment. Called once at the end of the frame.
    pub fn finish(&mut self) {
        if !self.finished {
            let w = self.width as usize;
            for x in 0..w {
                if let Some(seg) = self.open_segment(x) {
                    self.done[x].take(seg);
                }
            }
            self.key[..w].fill(0);
            self.wy[..w].fill(0);
            self.last[..w].fill(0);
            self.finished = true;
        }
    }

    /// Columns in the profile.
    pub fn width(&self) -> u16 {
        self.width
    }

    /// The line in column `x`, `None` when it has no laser (or is beyond the
    /// width). Meaningful after [`finish`](Self::finish).
    pub fn at(&self, x: u16) -> Option<LinePoint> {
        let d = self.done.get(x as usize).filter(|_| x < self.width)?;
        self.point(&{ d.best })
    }

    /// The runner-up segment of column `x` (the second brightest), if any:
    /// where something brighter hides the line, the line may be this.
    pub fn second(&self, x: u16) -> Option<LinePoint> {
        let d = self.done.get(x as usize).filter(|_| x < self.width)?;
        self.point(&{ d.second })
    }

    fn point(&self, s: &Seg) -> Option<LinePoint> {
        if s.rows == 0 {
            return None;
        }
        let w = s.key & W_MASK;
        let rel = if w == 0 { 0.0 } else { s.wy as f32 / w as f32 };
        Some(LinePoint {
            row: self.top as f32 + rel,
            strength: w,
            thickness: s.rows,
            peak: (s.key >> W_BITS) as u8,
        })
    }

    /// The columns `0..width` with their line points.
    pub fn iter(&self) -> impl Iterator<Item = (u16, Option<LinePoint>)> + '_ {
        (0..self.width).map(move |x| (x, self.at(x)))
    }

    /// How many columns have a line ([`at`](Self::at) is `Some`), without
    /// forming each point. Meaningful after [`finish`](Self::finish).
    pub fn line_columns(&self) -> u16 {
        let w = (self.width as usize).min(W);
        self.done[..w].iter().filter(|d| d.best.rows != 0).count() as u16
    }
}

impl<const W: usize> Default for LineProfile<W> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    fn run(s: u16, e: u16) -> Run {
        Run { start: s, end: e }
    }

    /// A clipped (white) core scores nothing: its two red edges are one
    /// line, centred between them, when the hole is within the gap.
    #[test]
    fn a_clipped_core_is_bridged() {
        let edges = |p: &mut LineProfile<1>| {
            for y in [10u16, 11, 17, 18] {
                p.push_row(y, &[50], &[run(0, 1)], 10);
            }
            p.finish();
        };
        let mut p: LineProfile<1> = LineProfile::new();
        p.reset(1, 0, 5);
        edges(&mut p);
        let pt = p.at(0).unwrap();
        assert!((pt.row - 14.0).abs() < 1e-6, "{pt:?}");
        assert_eq!((pt.thickness, p.second(0)), (9, None));
        // A gap of 4 rows does not bridge a hole of 5: two segments, the
        // first (equal strength) kept.
        p.reset(1, 0, 4);
        edges(&mut p);
        assert!((p.at(0).unwrap().row - 10.5).abs() < 1e-6);
        assert!((p.second(0).unwrap().row - 17.5).abs() < 1e-6);
    }

    #[test]
    fn weighted_centroid_of_one_segment() {
        let mut p: LineProfile<4> = LineProfile::new();
        p.reset(4, 100, 0);
        p.push_row(100, &[0, 20, 0, 0], &[run(1, 2)], 10);
        p.push_row(101, &[0, 40, 0, 0], &[run(1, 2)], 10);
        p.finish();
        let pt = p.at(1).unwrap();
        // weights 10 and 30 at rows 100 and 101
        assert!((pt.row - 100.75).abs() < 1e-6);
        assert_eq!((pt.strength, pt.thickness), (40, 2));
        assert_eq!(p.at(0), None);
        assert_eq!(p.at(9), None);
    }

    #[test]
    fn strongest_segment_wins_over_noise() {
        let mut p: LineProfile<1> = LineProfile::new();
        p.reset(1, 0, 0);
        p.push_row(0, &[30], &[run(0, 1)], 10); // lone noise pixel
        for y in 5..8 {
            p.push_row(y, &[90], &[run(0, 1)], 10);
        }
        p.push_row(12, &[50], &[run(0, 1)], 10);
        p.finish();
        let pt = p.at(0).unwrap();
        assert!((pt.row - 6.0).abs() < 1e-6);
        // The runner-up is the brighter of the other two.
        assert!((p.second(0).unwrap().row - 12.0).abs() < 1e-6);
    }

    /// A saturated column as tall as a profile takes: Σ w·dy stays below
    /// 2³¹ (a 32-bit sum of an unbounded stripe overflowed near 5800 rows;
    /// regression from the `frame_bytes` fuzz target), and rows past the
    /// bound are ignored, not wrapped.
    #[test]
    fn tall_saturated_column_does_not_overflow() {
        let mut p: LineProfile<1> = LineProfile::new();
        p.reset(1, 0, 0);
        for y in 0..6000 {
            p.push_row(y, &[255], &[run(0, 1)], 0);
        }
        p.finish();
        let n = MAX_ROWS as u32;
        let pt = p.at(0).unwrap();
        assert_eq!((pt.strength, pt.thickness), (255 * n, MAX_ROWS));
        assert!((pt.row - (n - 1) as f32 / 2.0).abs() < 1e-3, "{}", pt.row);
        // A row above the top is ignored too.
        p.reset(1, 100, 0);
        p.push_row(99, &[255], &[run(0, 1)], 0);
        p.finish();
        assert_eq!(p.at(0), None);
    }

    /// The peak of each column as a plain scan finds it: the highest
    /// score and the first row with it, if within 254 rows of the top.
    fn naive_peak(col: &[u8], top: u16) -> Option<ColumnPeak> {
        let max = *col.iter().max()?;
        let first = col.iter().position(|&v| v == max)?;
        (max > 0 && first < 254).then_some(ColumnPeak {
            row: top + first as u16,
            score: max,
        })
    }

    #[test]
    fn peaks_take_every_score_and_the_first_row_of_the_highest() {
        let mut p: LineProfile<4> = LineProfile::new();
        p.reset(4, 100, 0);
        // Column 0: a flat top (102..=104), its first row; column 1: one
        // peak; column 2: the same score again later; column 3: nothing.
        let rows: [[u8; 4]; 7] = [
            [10, 0, 50, 0],
            [60, 5, 0, 0],
            [90, 9, 50, 0],
            [90, 30, 0, 0],
            [90, 7, 0, 0],
            [40, 2, 50, 0],
            [90, 0, 0, 0],
        ];
        for (i, r) in rows.iter().enumerate() {
            p.push_peaks(100 + i as u16, r);
        }
        let at = |x| p.peak(x).map(|k| (k.row, k.score));
        assert_eq!(at(0), Some((102, 90)));
        assert_eq!(at(1), Some((103, 30)));
        assert_eq!(at(2), Some((100, 50)));
        assert_eq!(at(3), None);
        assert_eq!(at(4), None);
        assert_eq!(p.peaks(), &[90, 30, 50, 0]);
        // Outside the stripe's reach: ignored.
        p.push_peaks(99, &[255; 4]);
        p.push_peaks(100 + MAX_ROWS, &[255; 4]);
        assert_eq!(p.peaks(), &[90, 30, 50, 0]);
        // A new frame forgets them.
        p.reset(4, 100, 0);
        assert_eq!((p.peak(0), p.peaks()), (None, &[0u8; 4][..]));
        // Far down a tall stripe: the score counts, the row is not kept.
        p.push_peaks(100 + 300, &[9; 4]);
        assert_eq!((p.peak(0), p.peaks()), (None, &[9u8; 4][..]));
    }

    /// A column's segments as the module docs define them, one row at a
    /// time: laser rows (score above the threshold) with holes of at most
    /// `gap` rows bridged; each keyed by its peak, then Σ (score −
    /// threshold); the best and the runner-up, the earlier on a tie.
    fn naive_segments(col: &[u8], top: u16, gap: u16, t: u8) -> [Option<LinePoint>; 2] {
        // (first, last, peak, Σw, Σw·dy) of each segment, in row order.
        let mut segs: std::vec::Vec<(usize, usize, u8, u32, u32)> = std::vec::Vec::new();
        for (dy, &v) in col.iter().enumerate().filter(|(_, &v)| v > t) {
            let w = (v - t) as u32;
            match segs.last_mut() {
                Some(s) if dy - s.1 <= gap as usize + 1 => {
                    s.1 = dy;
                    s.2 = s.2.max(v);
                    s.3 += w;
                    s.4 += w * dy as u32;
                }
                _ => segs.push((dy, dy, v, w, w * dy as u32)),
            }
        }
        let key = |s: &(usize, usize, u8, u32, u32)| ((s.2 as u32) << 24) | s.3;
        let mut order: std::vec::Vec<usize> = (0..segs.len()).collect();
        // Stable: on equal keys the earlier segment stays first.
        order.sort_by(|&a, &b| key(&segs[b]).cmp(&key(&segs[a])));
        let point = |i: usize| {
            let s = segs[i];
            LinePoint {
                row: top as f32
                    + if s.3 == 0 {
                        0.0
                    } else {
                        s.4 as f32 / s.3 as f32
                    },
                strength: s.3,
                thickness: (s.1 - s.0 + 1) as u16,
                peak: s.2,
            }
        };
        [
            order.first().map(|&i| point(i)),
            order.get(1).map(|&i| point(i)),
        ]
    }

    proptest::proptest! {
        /// Rows pushed as the detector pushes them (runs from the
        /// threshold, then the row): every column's best and runner-up
        /// segment equal the naive column scan's, whatever the runs'
        /// lengths (the vectorised loop and its tail), gaps and ties.
        #[test]
        fn segments_equal_a_plain_column_scan(
            cols in proptest::collection::vec(
                proptest::collection::vec(
                    proptest::prop_oneof![0u8..3, 40u8..60, proptest::strategy::Just(200u8), proptest::num::u8::ANY],
                    12,
                ),
                1..40,
            ),
            top in 0u16..300,
            gap in 0u16..4,
            t in proptest::prop_oneof![proptest::strategy::Just(0u8), 1u8..80],
        ) {
            let w = cols.len();
            let mut p: LineProfile<40> = LineProfile::new();
            p.reset(w as u16, top, gap);
            for dy in 0..12u16 {
                let row: std::vec::Vec<u8> = cols.iter().map(|c| c[dy as usize]).collect();
                let mut runs: heapless::Vec<Run, 40> = heapless::Vec::new();
                crate::runs::extract(&row, t, &mut runs).unwrap();
                p.push_row(top + dy, &row, &runs, t);
            }
            p.finish();
            for (x, c) in cols.iter().enumerate() {
                let [best, second] = naive_segments(c, top, gap, t);
                proptest::prop_assert_eq!(p.at(x as u16), best, "column {}", x);
                proptest::prop_assert_eq!(p.second(x as u16), second, "column {}", x);
            }
            let with_line = (0..w as u16).filter(|&x| p.at(x).is_some()).count();
            proptest::prop_assert_eq!(p.line_columns() as usize, with_line);
        }

        /// The branch-free update equals a plain scan of each column,
        /// whatever the scores (ties, zeros, stripes taller than a byte).
        #[test]
        fn peaks_equal_a_plain_scan(
            cols in proptest::collection::vec(
                proptest::collection::vec(
                    proptest::prop_oneof![0u8..3, proptest::strategy::Just(200u8), proptest::num::u8::ANY],
                    300,
                ),
                1..9,
            ),
            top in 0u16..5000,
        ) {
            let w = cols.len();
            let mut p: LineProfile<8> = LineProfile::new();
            p.reset(w as u16, top, 0);
            for dy in 0..300u16 {
                let row: std::vec::Vec<u8> = cols.iter().map(|c| c[dy as usize]).collect();
                p.push_peaks(top + dy, &row);
            }
            for (x, c) in cols.iter().enumerate() {
                proptest::prop_assert_eq!(p.peak(x as u16), naive_peak(c, top));
                proptest::prop_assert_eq!(p.peaks()[x], *c.iter().max().unwrap());
            }
        }
    }

    /// The packed key orders segments as "brighter, then stronger".
    #[test]
    fn the_key_orders_by_peak_then_strength() {
        let seg = |peak: u32, w: u32| Seg {
            key: peak << W_BITS | w,
            wy: 0,
            rows: 1,
        };
        assert!(seg(200, 1).beats(&seg(199, 255 * MAX_ROWS as u32)));
        assert!(seg(200, 11).beats(&seg(200, 10)));
        assert!(!seg(200, 10).beats(&seg(200, 10)));
        assert!(seg(0, 0).beats(&Seg::NONE));
        assert!(!Seg::NONE.beats(&seg(0, 0)));
    }
}
