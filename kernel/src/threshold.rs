//! Automatic threshold from the stripe's own scores.
//!
//! A fixed threshold cannot serve a dark pipe and a lit room: on a lit beige
//! floor every pixel's red value passes 80, in the dark a faint line never
//! does. The automatic threshold looks at two levels of the stripe:
//!
//! * the **background**: the median score and its spread (the 75th
//!   percentile), robust because the laser covers a few percent of the
//!   stripe at most;
//! * the **line**: the median over columns of each column's peak score,
//!   which is the laser wherever the line crosses at least half the width.
//!
//! The threshold sits above the background noise (`median + k · spread`)
//! and, when a line is clearly present, part way up to the line level, so
//! that it adapts to the laser's brightness as well as the floor's. It is
//! clamped to `[min, 254]` so that a uniform stripe never labels everything.
//!
//! Statistics come from a [`Histogram`] of one frame; the detector keeps the
//! previous frame's, or makes a priming pass over the stripe when frames are
//! independent (files) — see [`crate::Detector`].

/// A 256-bin histogram of scores plus the per-column peaks.
#[derive(Clone)]
pub struct Histogram {
    bins: [u32; 256],
    total: u32,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// An empty histogram.
    pub const fn new() -> Self {
        Histogram {
            bins: [0; 256],
            total: 0,
        }
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.bins = [0; 256];
        self.total = 0;
    }

    /// Adds every score of a row.
    ///
    /// A block of sixteen zero scores (the ridge's scores away from the
    /// line: most of a stripe) is one addition. Counted one by one, equal
    /// scores form a chain through one bin in memory, each increment
    /// waiting for the last one's store: with the default ridge the
    /// histogram was a quarter of the pipeline (x86-64). Other scores are
    /// counted one by one: on aarch64 (and the microcontrollers) taken apart
    /// from 64-bit loads with shifts (a byte load per score was a third of
    /// the loop there), on x86-64 one byte load per score, which its
    /// addressing does for free. The counts are the same as one
    /// [`add`](Self::add) per score (tested).
    #[inline]
    pub fn add_row(&mut self, scores: &[u8]) {
        let mut blocks = scores.chunks_exact(16);
        for c in &mut blocks {
            if all_zero(c) {
                self.bins[0] += 16;
            } else {
                self.add_scattered(c);
            }
        }
        self.add_scattered(blocks.remainder());
        self.total = self.total.saturating_add(scores.len() as u32);
    }

    /// Adds every fourth score of a row, from `phase` (0..=3; taken modulo
    /// 4): `scores[phase]`, `scores[phase + 4]`, … A stream samples its
    /// statistics so, a quarter of the columns of every fourth row with the
    /// phase turning from one sampled row to the next, so that every column
    /// counts alike: counting is a score's dearest step after scoring
    /// (x86-64: about 0.7 cycle per score, a fifth of the plain pipeline
    /// when it counted every column), and the quantiles the threshold takes
    /// do not need sixteen thousand samples. Zero blocks as in
    /// [`add_row`](Self::add_row); the counts are the same as one
    /// [`add`](Self::add) per sampled score (tested).
    #[inline]
    pub fn add_quarter(&mut self, scores: &[u8], phase: usize) {
        let phase = phase % 4;
        let mut blocks = scores.chunks_exact(16);
        for c in &mut blocks {
            if all_zero(c) {
                self.bins[0] += 4;
            } else {
                for j in 0..4 {
                    self.bins[c[phase + 4 * j] as usize] += 1;
                }
            }
        }
        let mut n = 4 * (scores.len() / 16) as u32;
        for &s in blocks.remainder().iter().skip(phase).step_by(4) {
            self.bins[s as usize] += 1;
            n += 1;
        }
        self.total = self.total.saturating_add(n);
    }

    #[inline(always)]
    fn add_scattered(&mut self, scores: &[u8]) {
        #[cfg(target_arch = "x86_64")]
        for &s in scores {
            self.bins[s as usize] += 1;
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut words = scores.chunks_exact(8);
            for c in &mut words {
                let Ok(b) = <[u8; 8]>::try_from(c) else {
                    continue; // never: chunks of 8
                };
                let w = u64::from_le_bytes(b);
                for i in 0..8 {
                    self.bins[((w >> (8 * i)) & 0xff) as usize] += 1;
                }
            }
            for &s in words.remainder() {
                self.bins[s as usize] += 1;
            }
        }
    }

    /// Adds one score.
    #[inline]
    pub fn add(&mut self, s: u8) {
        self.bins[s as usize] += 1;
        self.total = self.total.saturating_add(1);
    }

    /// Number of scores added.
    pub fn total(&self) -> u32 {
        self.total
    }

    /// The smallest score `s` with at least `q` (0..=1) of the scores `<= s`.
    pub fn quantile(&self, q: f32) -> u8 {
        if self.total == 0 {
            return 0;
        }
        let want = libm::ceilf(q.clamp(0.0, 1.0) * self.total as f32).max(1.0) as u64;
        let mut acc = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            acc += n as u64;
            if acc >= want {
                return i as u8;
            }
        }
        255
    }
}

/// Whether a block of 16 scores is all zero: one 128-bit compare.
/// (`iter().all(..)` compiled to sixteen byte compares, each a branch out
/// of the loop at the first nonzero score, on x86-64 and aarch64 alike.)
#[inline(always)]
fn all_zero(c: &[u8]) -> bool {
    <[u8; 16]>::try_from(c).is_ok_and(|b| u128::from_ne_bytes(b) == 0)
}

/// Parameters of the automatic rule.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct AutoParams {
    /// Never below this.
    pub min: u8,
    /// Background spreads above the median (`median + noise_k · (p75 − median)`).
    pub noise_k: f32,
    /// Fraction of the way from the background to the line level.
    pub line_frac: f32,
}

impl Default for AutoParams {
    fn default() -> Self {
        AutoParams {
            min: 8,
            noise_k: 4.0,
            line_frac: 0.5,
        }
    }
}

/// The automatic threshold from a histogram of the stripe and the median of
/// the per-column peaks.
pub fn choose(hist: &Histogram, median_peak: u8, p: &AutoParams) -> u8 {
    let med = hist.quantile(0.5) as f32;
    let p75 = hist.quantile(0.75) as f32;
    let noise = med + p.noise_k * (p75 - med).max(2.0);
    let line = med + p.line_frac * (median_peak as f32 - med);
    let t = noise.max(line).max(p.min as f32).min(254.0);
    t as u8
}

/// The median of a set of per-column peaks, computed with small
/// histograms so that it needs no sorting buffer.
///
/// The peaks of a line are mostly one value, and counted in one histogram
/// they form a chain of increments through one bin, each waiting for the
/// last one's store (x86-64: 3.5 % of a plain frame). Four histograms, one
/// per column modulo 4, make four chains that run side by side; 16-bit
/// bins (2 KiB of stack in all) hold up to 4 · 65535 peaks, and more go
/// through [`Histogram`]. The result is [`Histogram::quantile`]'s at 0.5
/// (tested).
pub fn median_of(peaks: &[u8]) -> u8 {
    if peaks.len() > 4 * u16::MAX as usize {
        let mut h = Histogram::new();
        for &p in peaks {
            h.add(p);
        }
        return h.quantile(0.5);
    }
    let mut h = [[0u16; 256]; 4];
    let mut quads = peaks.chunks_exact(4);
    for q in &mut quads {
        for (h, &p) in h.iter_mut().zip(q) {
            h[p as usize] += 1;
        }
    }
    for (h, &p) in h.iter_mut().zip(quads.remainder()) {
        h[p as usize] += 1;
    }
    // `quantile(0.5)`: the first bin where at least ceil(n / 2) (and at
    // least one) are counted.
    let want = peaks.len().div_ceil(2).max(1);
    let mut acc = 0;
    for i in 0..256 {
        acc += h.iter().map(|h| h[i] as usize).sum::<usize>();
        if acc >= want {
            return i as u8;
        }
    }
    0
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    #[test]
    fn quantiles() {
        let mut h = Histogram::new();
        h.add_row(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]);
        assert_eq!(h.quantile(0.5), 5);
        assert_eq!(h.quantile(0.9), 9);
        assert_eq!(h.quantile(1.0), 10);
        assert_eq!(h.quantile(0.0), 1);
        assert_eq!(Histogram::new().quantile(0.5), 0);
    }

    #[test]
    fn add_row_counts_as_one_add_per_score() {
        let mut seed = 7u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
            seed
        };
        for len in [0usize, 1, 7, 8, 9, 15, 16, 17, 640, 643] {
            // Scattered scores: mostly zeros and small values, as ridge
            // scores are; and runs of equal scores of any length, so that
            // words of eight equal scores, all-but-one equal and the run
            // ends in every position of a word all occur.
            for runs in [false, true] {
                let mut row = std::vec::Vec::new();
                while row.len() < len {
                    let r = next();
                    let v = match r >> 29 {
                        0..=3 => 0,
                        4..=6 => (r >> 20) as u8 % 16,
                        _ => (r >> 16) as u8,
                    };
                    let n = if runs { 1 + (r >> 8) as usize % 20 } else { 1 };
                    row.extend(core::iter::repeat_n(v, n.min(len - row.len())));
                }
                let (mut a, mut b) = (Histogram::new(), Histogram::new());
                a.add_row(&row);
                for &s in &row {
                    b.add(s);
                }
                assert_eq!((a.bins, a.total), (b.bins, b.total), "len {len}");
            }
        }
        // The extremes: all zero, all 255, and one odd score per word.
        for row in [
            [0u8; 24],
            [255; 24],
            core::array::from_fn(|i| (i % 8 == 7) as u8),
        ] {
            let (mut a, mut b) = (Histogram::new(), Histogram::new());
            a.add_row(&row);
            row.iter().for_each(|&s| b.add(s));
            assert_eq!((a.bins, a.total), (b.bins, b.total), "{row:?}");
        }
    }

    #[test]
    fn add_quarter_counts_every_fourth_score_from_its_phase() {
        let mut seed = 11u32;
        for len in [0usize, 1, 3, 4, 5, 15, 16, 17, 19, 20, 33, 640, 643] {
            for zeros in [false, true] {
                // Zeros in runs (whole zero blocks, and blocks with one
                // score set) or scattered scores.
                let row: std::vec::Vec<u8> = (0..len)
                    .map(|i| {
                        seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                        if zeros && (i / 16) % 3 != 2 {
                            ((i / 16) % 3 == 1 && i % 16 == (seed >> 28) as usize) as u8 * 9
                        } else {
                            (seed >> 24) as u8
                        }
                    })
                    .collect();
                for phase in 0..6 {
                    let mut a = Histogram::new();
                    a.add_quarter(&row, phase);
                    let mut b = Histogram::new();
                    for &s in row.iter().skip(phase % 4).step_by(4) {
                        b.add(s);
                    }
                    assert_eq!(
                        (a.bins, a.total),
                        (b.bins, b.total),
                        "len {len} phase {phase}"
                    );
                }
            }
        }
    }

    #[test]
    fn lit_floor_threshold_sits_between_floor_and_line() {
        // Floor redness ~15 ± 10, a line of redness ~90.
        let mut h = Histogram::new();
        for i in 0..10_000u32 {
            h.add((5 + (i * 7919) % 21) as u8);
        }
        let t = choose(&h, 90, &AutoParams::default());
        assert!(t > 25 && t < 90, "{t}");
    }

    #[test]
    fn dark_scene_is_clamped_to_the_minimum() {
        let mut h = Histogram::new();
        h.add_row(&[0; 1000]);
        assert_eq!(
            choose(&h, 0, &AutoParams::default()),
            AutoParams::default().min
        );
        assert_eq!(median_of(&[3, 1, 2]), 2);
    }

    proptest::proptest! {
        /// The four-histogram median is one histogram's 0.5 quantile, for
        /// every length (remainders of 0..=3 columns) and for peaks mostly
        /// of one value, as a line's are.
        #[test]
        fn median_of_is_the_histogram_median(
            peaks in proptest::collection::vec(
                proptest::prop_oneof![proptest::strategy::Just(200u8), 0u8..=255],
                0..700,
            )
        ) {
            let mut h = Histogram::new();
            for &p in &peaks {
                h.add(p);
            }
            proptest::prop_assert_eq!(median_of(&peaks), h.quantile(0.5));
        }
    }
}
