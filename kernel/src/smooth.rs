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
///
/// Rows of at least `2 · window` pixels take the vectorised path: blocks of
/// [`BLOCK`] pixels whose box sums are `window` shifted adds of 16-bit lanes
/// (a sum is at most 31 · 255), then the same fixed-point mean per pixel;
/// the clipped ends go pixel by pixel. The sliding window
/// ([`smooth_row_sliding`], a loop-carried sum: about 30 instructions per
/// pixel, three quarters of a whole 640x480 frame before this path) is the
/// reference it is tested against, and serves short rows.
pub fn smooth_row(scores: &mut [u8], window: u8) {
    if window <= 1 || window > MAX_WINDOW || window.is_multiple_of(2) || scores.len() < 2 {
        return;
    }
    let w = scores.len();
    let k = window as usize;
    let half = k / 2;
    if w < 2 * k {
        smooth_row_sliding(scores, window);
        return;
    }
    // The clipped ends, from the original scores; written last.
    let mut left = [0u8; 16];
    let mut right = [0u8; 16];
    for (x, o) in left[..half].iter_mut().enumerate() {
        *o = clipped_mean(scores, x, half);
    }
    for (x, o) in (w - half..w).zip(right[..half].iter_mut()) {
        *o = clipped_mean(scores, x, half);
    }
    let full = recip(k as u32);
    // `full < 2^17`: its high and low 16 bits for `mean16`.
    let (r_hi, r_lo) = ((full >> 16) as u16, full as u16);
    // Interior pixels `half..w - half`, block by block, in place. `buf`
    // holds the original scores from `x0 - 16` (the 16 before `x0` come
    // from `carry`: the block before has overwritten them) to
    // `x0 + BLOCK + 15`; copies of a fixed length, so no `memcpy` calls.
    let mut carry = [0u8; 16];
    carry[16 - half..].copy_from_slice(&scores[..half]);
    let end = w - half;
    let mut x0 = half;
    while x0 < end {
        let len = (end - x0).min(BLOCK);
        let mut buf = [0u8; 16 + BLOCK + 16];
        buf[..16].copy_from_slice(&carry);
        if x0 + BLOCK + 15 <= w {
            buf[16..16 + BLOCK + 15].copy_from_slice(&scores[x0..x0 + BLOCK + 15]);
        } else {
            buf[16..16 + w - x0].copy_from_slice(&scores[x0..]);
        }
        carry.copy_from_slice(&buf[len..len + 16]);
        let mut acc = [0u16; BLOCK];
        for i in 0..k {
            // Tap `i` of pixel `x0 + j` is original `x0 + j - half + i`.
            let Some(src) = buf.get(16 - half + i..16 - half + i + BLOCK) else {
                break; // never: 16 - half + i + BLOCK <= 16 + half + BLOCK
            };
            for (a, &b) in acc.iter_mut().zip(src) {
                *a += b as u16;
            }
        }
        for (o, &a) in scores[x0..x0 + len].iter_mut().zip(&acc) {
            *o = mean16(a, half as u16, r_hi, r_lo);
        }
        x0 += len;
    }
    scores[..half].copy_from_slice(&left[..half]);
    scores[w - half..].copy_from_slice(&right[..half]);
}

/// Pixels per block of the vectorised path.
pub const BLOCK: usize = 64;

/// [`mean`] in 16-bit lanes (a multiply-high instead of a 32-bit
/// multiply): with `r = r_hi · 2¹⁶ + r_lo`, `(a · r) >> 16` is exactly
/// `a · r_hi + ((a · r_lo) >> 16)`, and `>> 18` is two more bits; `a =
/// sum + half` stays below 2¹³. Equal to [`mean`] for every window and sum
/// (exhaustive test).
#[inline(always)]
fn mean16(sum: u16, half: u16, r_hi: u16, r_lo: u16) -> u8 {
    let a = sum + half;
    let q = a * r_hi + ((a as u32 * r_lo as u32) >> 16) as u16;
    (q >> 2) as u8
}

/// The mean of the window centred on `x` clipped to the row (`x ± half`).
fn clipped_mean(scores: &[u8], x: usize, half: usize) -> u8 {
    let lo = x.saturating_sub(half);
    let hi = (x + half).min(scores.len() - 1);
    let n = (hi - lo + 1) as u32;
    let sum: u32 = scores[lo..=hi].iter().map(|&s| s as u32).sum();
    mean(sum, n, recip(n))
}

/// [`smooth_row`] as a sliding window, one pixel at a time: the reference
/// for the vectorised path, and the path of short rows.
pub fn smooth_row_sliding(scores: &mut [u8], window: u8) {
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
    fn the_16_bit_mean_equals_the_32_bit_one() {
        for n in (3..=31u32).step_by(2) {
            let r = recip(n);
            let (r_hi, r_lo) = ((r >> 16) as u16, r as u16);
            for sum in 0..=n * 255 {
                assert_eq!(
                    mean16(sum as u16, (n / 2) as u16, r_hi, r_lo),
                    mean(sum, n, r),
                    "sum {sum} n {n}"
                );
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

    use proptest::prelude::*;

    proptest! {
        /// The vectorised path against the sliding window, for every odd
        /// window, rows from 2 pixels to several blocks (block edges, short
        /// rows, ends), smooth and noisy scores.
        #[test]
        fn vectorised_path_equals_the_sliding_window(
            src in proptest::collection::vec(
                prop_oneof![4 => any::<u8>(), 1 => Just(255u8), 1 => Just(0u8)], 2..400),
            w_half in 0u8..16,
        ) {
            let window = 2 * w_half + 1;
            let mut fast = src.clone();
            let mut slow = src.clone();
            smooth_row(&mut fast, window);
            smooth_row_sliding(&mut slow, window);
            prop_assert_eq!(fast, slow);
        }
    }

    #[test]
    fn vectorised_path_equals_the_sliding_window_at_every_length() {
        let mut seed = 99u32;
        let src: Vec<u8> = (0..700)
            .map(|_| {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                (seed >> 23) as u8
            })
            .collect();
        for window in (3..=31).step_by(2) {
            for len in (2..200).chain([255, 256, 257, 640, 700]) {
                let mut fast = src[..len].to_vec();
                let mut slow = fast.clone();
                smooth_row(&mut fast, window);
                smooth_row_sliding(&mut slow, window);
                assert_eq!(fast, slow, "len {len} window {window}");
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
