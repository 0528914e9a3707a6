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
    /// On aarch64 (and the microcontrollers) eight scores come from one
    /// 64-bit load and are taken apart with shifts: a byte load per score
    /// was a third of the loop (aarch64: 6 instructions per score, now
    /// about 4; the whole default pipeline 4.5 % fewer). x86-64 loads a
    /// byte into an index in one instruction, and the shifts cost it 1.6 %
    /// more, so it counts byte by byte. The counts are the same (tested
    /// against one [`add`](Self::add) per score, both ways).
    #[inline]
    pub fn add_row(&mut self, scores: &[u8]) {
        #[cfg(target_arch = "x86_64")]
        self.add_bytes(scores);
        #[cfg(not(target_arch = "x86_64"))]
        self.add_words(scores);
    }

    #[inline]
    #[cfg_attr(not(any(test, target_arch = "x86_64")), allow(dead_code))]
    fn add_bytes(&mut self, scores: &[u8]) {
        for &s in scores {
            self.bins[s as usize] += 1;
        }
        self.total = self.total.saturating_add(scores.len() as u32);
    }

    #[inline]
    #[cfg_attr(all(not(test), target_arch = "x86_64"), allow(dead_code))]
    fn add_words(&mut self, scores: &[u8]) {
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
        self.total = self.total.saturating_add(scores.len() as u32);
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

/// The median of a set of per-column peaks, computed with a small
/// histogram so that it needs no sorting buffer.
pub fn median_of(peaks: &[u8]) -> u8 {
    let mut h = Histogram::new();
    for &p in peaks {
        h.add(p);
    }
    h.quantile(0.5)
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
        for len in [0usize, 1, 7, 8, 9, 15, 16, 17, 640, 643] {
            let row: std::vec::Vec<u8> = (0..len)
                .map(|_| {
                    seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                    // Mostly zeros and small values, as ridge scores are.
                    match seed >> 29 {
                        0..=3 => 0,
                        4..=6 => (seed >> 20) as u8 % 16,
                        _ => (seed >> 16) as u8,
                    }
                })
                .collect();
            let (mut a, mut b, mut c) = (Histogram::new(), Histogram::new(), Histogram::new());
            a.add_words(&row);
            c.add_bytes(&row);
            for &s in &row {
                b.add(s);
            }
            assert_eq!((a.bins, a.total), (b.bins, b.total), "len {len}");
            assert_eq!((c.bins, c.total), (b.bins, b.total), "len {len}");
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
}
