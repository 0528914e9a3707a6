//! Runs: the laser pixels of one row as `[start, end)` intervals.
//!
//! A row of `w` pixels holds at most ⌈w/2⌉ runs (laser and background
//! pixels alternating), so a buffer of that many runs can never overflow.
//! A smaller buffer is allowed; when a row has more runs than fit, the runs
//! that fit are kept and [`RunOverflow`] is returned so the frame is flagged.

use heapless::Vec;

/// One horizontal interval of laser pixels: columns `start..end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Run {
    /// First laser column.
    pub start: u16,
    /// One past the last laser column.
    pub end: u16,
}

impl Run {
    /// Number of pixels in the run.
    pub const fn len(&self) -> u16 {
        self.end - self.start
    }

    /// A run always holds at least one pixel; this is for clippy's sake.
    pub const fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// The row had more runs than the buffer holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RunOverflow;

impl core::fmt::Display for RunOverflow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("more runs in one row than the run buffer holds")
    }
}

impl core::error::Error for RunOverflow {}

/// Worst-case number of runs in a row of `width` pixels.
pub const fn max_runs(width: usize) -> usize {
    width.div_ceil(2)
}

/// Extracts the runs of pixels whose score is strictly greater than
/// `threshold`, appending them to `out` (which is cleared first).
///
/// `scores.len()` must be at most `u16::MAX`; longer rows are cut there.
pub fn extract<const R: usize>(
    scores: &[u8],
    threshold: u8,
    out: &mut Vec<Run, R>,
) -> Result<(), RunOverflow> {
    out.clear();
    let scores = &scores[..scores.len().min(u16::MAX as usize)];
    let mut x = 0usize;
    let n = scores.len();
    // Skip background a block at a time: most of a stripe is not laser, and
    // most rows have none at all.
    while x < n {
        while x + SKIP <= n && block_max(&scores[x..x + SKIP]) <= threshold {
            x += SKIP;
        }
        while x + 8 <= n {
            let chunk = u64::from_le_bytes([
                scores[x],
                scores[x + 1],
                scores[x + 2],
                scores[x + 3],
                scores[x + 4],
                scores[x + 5],
                scores[x + 6],
                scores[x + 7],
            ]);
            if any_above(chunk, threshold) {
                break;
            }
            x += 8;
        }
        while x < n && scores[x] <= threshold {
            x += 1;
        }
        if x >= n {
            break;
        }
        let start = x;
        while x < n && scores[x] > threshold {
            x += 1;
        }
        let run = Run {
            start: start as u16,
            end: x as u16,
        };
        if out.push(run).is_err() {
            return Err(RunOverflow);
        }
    }
    Ok(())
}

/// Pixels the fast skip tests at once.
const SKIP: usize = 64;

/// The largest score of a block (the compiler makes this a few vector
/// `max` instructions).
#[inline(always)]
fn block_max(block: &[u8]) -> u8 {
    block.iter().fold(0, |a, &b| a.max(b))
}

/// True when any byte lane of `chunk` is strictly greater than `t`
/// (SWAR: add `127 - t` to each lane's low 7 bits and look at bit 7).
#[inline(always)]
fn any_above(chunk: u64, t: u8) -> bool {
    const LO7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    const HI: u64 = 0x8080_8080_8080_8080;
    if t >= 0x80 {
        // Only lanes with bit 7 set can exceed t; compare their low bits.
        let hi = chunk & HI;
        if hi == 0 {
            return false;
        }
        let add = u64::from_ne_bytes([0x7f - (t & 0x7f); 8]);
        let low = (chunk & LO7) + add; // lane > 0x7f iff low7 > t&0x7f
        (low & hi) != 0
    } else {
        // Lane > t iff bit 7 set, or low7 + (127 - t) carries into bit 7.
        let add = u64::from_ne_bytes([0x7f - t; 8]);
        let low = (chunk & LO7) + add;
        ((low | chunk) & HI) != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs(scores: &[u8], t: u8) -> std::vec::Vec<(u16, u16)> {
        let mut v: Vec<Run, 64> = Vec::new();
        extract(scores, t, &mut v).unwrap();
        v.iter().map(|r| (r.start, r.end)).collect()
    }

    extern crate std;

    #[test]
    fn strict_threshold() {
        assert_eq!(runs(&[0, 80, 81, 81, 80, 255], 80), [(2, 4), (5, 6)]);
        assert_eq!(runs(&[255; 3], 255), []);
        assert_eq!(runs(&[1; 3], 0), [(0, 3)]);
    }

    #[test]
    fn long_rows_cross_the_fast_skip() {
        let mut row = [0u8; 40];
        row[17] = 200;
        row[39] = 9;
        assert_eq!(runs(&row, 8), [(17, 18), (39, 40)]);
    }

    #[test]
    fn overflow_keeps_what_fits() {
        let row = [9u8, 0, 9, 0, 9];
        let mut v: Vec<Run, 2> = Vec::new();
        assert_eq!(extract(&row, 0, &mut v), Err(RunOverflow));
        assert_eq!(v.len(), 2);
        assert_eq!(max_runs(5), 3);
    }

    /// The obvious per-pixel loop, the reference for the block skip and the
    /// SWAR skip.
    fn reference(scores: &[u8], t: u8) -> std::vec::Vec<(u16, u16)> {
        let mut v = std::vec::Vec::new();
        let mut start = None;
        for (x, &s) in scores.iter().enumerate() {
            match (s > t, start) {
                (true, None) => start = Some(x),
                (false, Some(s0)) => {
                    v.push((s0 as u16, x as u16));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s0) = start {
            v.push((s0 as u16, scores.len() as u16));
        }
        v
    }

    use proptest::prelude::*;

    proptest! {
        /// Sparse rows (mostly background with a few bright pixels, as a
        /// stripe is) and dense ones, at random thresholds.
        #[test]
        fn extract_matches_reference(
            row in proptest::collection::vec(
                prop_oneof![8 => 0u8..40, 1 => any::<u8>(), 1 => 200u8..=255], 0..300),
            t in any::<u8>(),
        ) {
            let mut v: Vec<Run, 300> = Vec::new();
            extract(&row, t, &mut v).unwrap();
            let got: std::vec::Vec<_> = v.iter().map(|r| (r.start, r.end)).collect();
            prop_assert_eq!(got, reference(&row, t));
        }
    }

    #[test]
    fn swar_matches_scalar_for_every_threshold_and_value() {
        for t in 0..=255u8 {
            for v in 0..=255u8 {
                let chunk = u64::from_le_bytes([0, 0, v, 0, 0, 0, 0, 0]);
                assert_eq!(any_above(chunk, t), v > t, "v={v} t={t}");
            }
        }
    }
}
