//! Smoothing along the row: the laser line is horizontal, the noise is not.
//!
//! A camera's shot and read noise is independent from pixel to pixel, while
//! the laser line runs across the image, a few rows thick and hundreds of
//! columns long. Averaging each score with its neighbours in the same row
//! (a box of `k` columns) keeps the line's level and divides the noise's
//! spread by about `√k`: a faint line in a lit room, whose single pixels
//! barely stand out of the noise, stands out clearly once smoothed (5
//! columns: 2.2× the signal-to-noise ratio). Vertical edges — an obstacle's
//! side, a hole's rim — move by at most `k / 2` columns.
//!
//! The window is clipped at the ends of the row. The mean is computed with an
//! 18-bit fixed-point reciprocal (no division per pixel: Cortex-M0 has no
//! divide instruction): `out = ((Σ + n/2) · ⌈2¹⁸ / n⌉) >> 18` for `n`
//! scores in the window. That is the rounded mean exactly, because the
//! reciprocal's error times `(Σ + n/2) · n < 2¹⁸` stays below one step
//! (checked for every `n ≤ 31` and every sum in the tests), and the
//! product stays below 2³². Memory: a 32-byte ring of the scores
//! still needed.

/// Largest window accepted ([`crate::Config::smooth`]).
pub const MAX_WINDOW: u8 = 31;

#[inline]
fn recip(n: u32) -> u32 {
    (1u32 << 18).div_ceil(n)
}

#[inline]
fn mean(sum: u32, n: u32, r: u32) -> u8 {
    (((sum + n / 2) * r) >> 18) as u8
}

/// Replaces every score by the mean of the `window` scores centred on it
/// (fewer at the ends). `window` is odd in `1..=31`; 1 (or any value out of
/// range) leaves the row unchanged.
pub fn smooth_row(scores: &mut [u8], window: u8) {
    if window <= 1 || window > MAX_WINDOW || window.is_multiple_of(2) || scores.len() < 2 {
        return;
    }
    let w = scores.len();
    let half = (window / 2) as usize;
    // ring[i % 32] holds original score i until it leaves the window.
    let mut ring = [0u8; 32];
    let mut sum = 0u32;
    let mut n = 0u32;
    // Prime with scores 0..=half (clipped to the row).
    let first = (half + 1).min(w);
    for (i, &s) in scores[..first].iter().enumerate() {
        ring[i % 32] = s;
        sum += s as u32;
        n += 1;
    }
    let full = recip(window as u32);
    for x in 0..w {
        let r = if n == window as u32 { full } else { recip(n) };
        let out = mean(sum, n, r);
        // Slide: add x + half + 1, drop x - half.
        let add = x + half + 1;
        if add < w {
            let s = scores[add];
            ring[add % 32] = s;
            sum += s as u32;
            n += 1;
        }
        if x >= half {
            sum -= ring[(x - half) % 32] as u32;
            n -= 1;
        }
        // Score x is no longer needed as an input once x - half has gone,
        // except through the ring, which kept it.
        scores[x] = out;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec::Vec;

    fn naive(src: &[u8], window: u8) -> Vec<u8> {
        let half = (window / 2) as isize;
        (0..src.len() as isize)
            .map(|x| {
                let lo = (x - half).max(0) as usize;
                let hi = ((x + half) as usize).min(src.len() - 1);
                let n = (hi - lo + 1) as u32;
                let sum: u32 = src[lo..=hi].iter().map(|&v| v as u32).sum();
                ((sum as f64) / n as f64).round() as u8
            })
            .collect()
    }

    #[test]
    fn the_fixed_point_mean_is_a_rounded_mean() {
        for n in 1..=31u32 {
            let r = recip(n);
            for sum in 0..=n * 255 {
                let want = ((sum as f64) / n as f64).round() as u32;
                // Ties (x.5) round up in both.
                assert_eq!(mean(sum, n, r) as u32, want, "sum {sum} n {n}");
            }
        }
    }

    #[test]
    fn equals_the_naive_clipped_box() {
        let mut seed = 12345u32;
        for len in [2usize, 3, 5, 7, 31, 32, 33, 64, 640] {
            let src: Vec<u8> = (0..len)
                .map(|_| {
                    seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                    (seed >> 18) as u8
                })
                .collect();
            for window in (3..=31).step_by(2) {
                let mut got = src.clone();
                smooth_row(&mut got, window);
                assert_eq!(got, naive(&src, window), "len {len} window {window}");
            }
        }
    }

    #[test]
    fn off_values_leave_the_row_alone() {
        let src = [1u8, 200, 3, 250];
        for window in [0u8, 1, 2, 4, 33, 255] {
            let mut got = src;
            smooth_row(&mut got, window);
            assert_eq!(got, src);
        }
        let mut one = [9u8];
        smooth_row(&mut one, 5);
        assert_eq!(one, [9]);
    }

    #[test]
    fn a_faint_line_keeps_its_level() {
        let mut row = [60u8; 100];
        smooth_row(&mut row, 9);
        assert!(row.iter().all(|&v| v == 60));
    }
}
