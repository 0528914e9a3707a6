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
//! The window is clipped at the ends of the row. The mean is computed with a
//! fixed-point reciprocal (no division per pixel: Cortex-M0 has no divide
//! instruction): `out = ((Σ + n/2) · ⌈2¹⁸ / n⌉) >> 18` for `n` scores in
//! the window. That is the rounded mean exactly, because the reciprocal's
//! error times `(Σ + n/2) · n < 2¹⁸` stays below one step (checked for
//! every `n ≤ 31` and every sum in the tests), and the product stays below
//! 2³². The vectorised path does the same in 16-bit lanes. Memory: a few
//! hundred bytes of stack per row (the block's widened scores and their
//! pair sums); nothing kept between rows.

/// Largest window accepted ([`crate::Config::smooth`]).
pub const MAX_WINDOW: u8 = 31;

/// `⌈2¹⁸ / n⌉` for every window size `n`: a table, not a division per
/// clipped end pixel (ten a row with the default window at 640, each tens
/// of cycles, and no divide instruction at all on Cortex-M0).
const RECIPS: [u32; MAX_WINDOW as usize + 1] = {
    let mut t = [0u32; MAX_WINDOW as usize + 1];
    let mut n = 1;
    while n < t.len() {
        t[n] = (1u32 << 18).div_ceil(n as u32);
        n += 1;
    }
    t
};

#[inline]
fn recip(n: u32) -> u32 {
    match RECIPS.get(n as usize) {
        Some(&r) if n > 0 => r,
        _ => (1u32 << 18).div_ceil(n.max(1)),
    }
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
/// [`BLOCK`] pixels, widened once to 16-bit lanes (a sum is at most
/// 31 · 255), whose box sums are built log-step — pair sums, then sums of
/// four, then eight ([`levels`] picks how far), and a window is a few taps
/// of those (11 = 4 + 4 + 2 + 1: two passes and 4 taps, not 11 taps) —
/// then a multiply-high mean per pixel; the clipped
/// ends go pixel by pixel, each window the last one and one more score.
/// On x86-64 the interior comes instead from an SSE2 running sum of the
/// window's differences, one pass whatever the window (`smooth/x86.rs`:
/// the same output in less time). The sliding window
/// ([`smooth_row_sliding`], a loop-carried sum: about 30 instructions per
/// pixel) is the reference both are tested against, and serves short rows.
pub fn smooth_row(scores: &mut [u8], window: u8) {
    #[cfg(target_arch = "x86_64")]
    smooth_row_running(scores, window);
    #[cfg(not(target_arch = "x86_64"))]
    smooth_row_levels(scores, window, levels(window as usize));
}

#[cfg(target_arch = "x86_64")]
mod x86;

/// [`smooth_row`] on x86-64: the interior from an SSE2 running sum (see
/// `x86`), the clipped ends as on every target. (A scan of this kind in
/// portable Rust did not pay on aarch64: LLVM made the in-vector scan
/// scalar, and the A72 estimate's default pipeline rose from 584k to 754k
/// instructions a frame.)
#[cfg(target_arch = "x86_64")]
fn smooth_row_running(scores: &mut [u8], window: u8) {
    let Some(half) = block_half(scores, window) else {
        return;
    };
    let (w, k) = (scores.len(), window as usize);
    let (left, right) = clipped_ends(scores, half);
    let full = recip(k as u32);
    x86::smooth_interior(scores, half, (full >> 16) as u16, full as u16);
    scores[..half].copy_from_slice(&left[..half]);
    scores[w - half..].copy_from_slice(&right[..half]);
}

/// The window's half-width when `scores` takes a block path (running sums
/// or pair sums); `None` when the row is already done: a window that is
/// off (1, even or out of range) leaves it alone, and a row shorter than
/// `2 · window` goes through the sliding window.
fn block_half(scores: &mut [u8], window: u8) -> Option<usize> {
    if window <= 1 || window > MAX_WINDOW || window.is_multiple_of(2) || scores.len() < 2 {
        return None;
    }
    if scores.len() < 2 * window as usize {
        smooth_row_sliding(scores, window);
        return None;
    }
    Some(window as usize / 2)
}

/// The means of the `half` first and last columns, whose windows the row's
/// ends clip, from the original scores (`w ≥ 2 · half + 1`).
fn clipped_ends(scores: &[u8], half: usize) -> ([u8; 16], [u8; 16]) {
    // Each window is the last one and one more score (from the left end,
    // or the right going back): a running sum, not a sum per window. The
    // windows hold at most `2 · half <= 30` scores, so their reciprocals
    // come straight from the table (no bounds check, no fallback: 28
    // aarch64 instructions a pixel were 5 % of a frame's).
    let half = half.min(MAX_WINDOW as usize / 2);
    let w = scores.len();
    let (head, tail) = (&scores[..2 * half], &scores[w - 2 * half..]);
    let mut left = [0u8; 16];
    let mut right = [0u8; 16];
    let mut sum: u32 = head[..half].iter().map(|&s| s as u32).sum();
    for ((o, &s), n) in left[..half].iter_mut().zip(&head[half..]).zip(half + 1..) {
        sum += s as u32;
        *o = mean(sum, n as u32, RECIPS[n & MAX_WINDOW as usize]);
    }
    let mut sum: u32 = tail[half..].iter().map(|&s| s as u32).sum();
    for (i, (o, &s)) in right[..half]
        .iter_mut()
        .zip(&tail[..half])
        .enumerate()
        .rev()
    {
        // Column `w − half + i`, whose window starts at `w − 2·half + i`
        // and holds `2 · half − i` scores.
        sum += s as u32;
        let n = 2 * half - i;
        *o = mean(sum, n as u32, RECIPS[n & MAX_WINDOW as usize]);
    }
    (left, right)
}

#[cfg(not(target_arch = "x86_64"))]
/// [`smooth_row`] with sums of up to `2^level` scores (`level <= 3`), for
/// the tests to check every level against the sliding window. Each level
/// is its own copy of the loop (the level a constant: the passes and the
/// taps' bookkeeping unrolled; 5 % fewer instructions than one loop for
/// all levels).
fn smooth_row_levels(scores: &mut [u8], window: u8, level: usize) {
    smooth_row_levels_in::<BLOCK>(scores, window, level);
}

#[cfg(any(test, not(target_arch = "x86_64")))]
/// [`smooth_row_levels`] in blocks of `BLK` pixels (64 or 128).
///
/// Four copies of the loop are 13 KB of Thumb code where one is 3 KB, and
/// a microcontroller has no vector unit for them to pay off: there every
/// window takes sums of four (any level is exact).
fn smooth_row_levels_in<const BLK: usize>(scores: &mut [u8], window: u8, level: usize) {
    #[cfg(any(test, target_arch = "x86_64", target_arch = "aarch64"))]
    match level {
        0 => smooth_row_at::<0, BLK>(scores, window),
        1 => smooth_row_at::<1, BLK>(scores, window),
        2 => smooth_row_at::<2, BLK>(scores, window),
        _ => smooth_row_at::<3, BLK>(scores, window),
    }
    #[cfg(not(any(test, target_arch = "x86_64", target_arch = "aarch64")))]
    {
        let _ = level;
        smooth_row_at::<2, BLK>(scores, window);
    }
}

/// Pixels per block of the vectorised path: the block's sums stay in
/// registers while its taps are added (x86-64 has 16 vector registers, 8
/// of them for 64 sums; aarch64 has 32, and 128 pixels a block cost it 4 %
/// fewer instructions in the smoothing, x86-64 6 % more).
#[cfg(target_arch = "aarch64")]
pub const BLOCK: usize = 128;
/// Pixels per block of the vectorised path (see the aarch64 value).
#[cfg(not(target_arch = "aarch64"))]
pub const BLOCK: usize = 64;
/// The largest block the code serves (the tests run both sizes).
#[cfg(any(test, not(target_arch = "x86_64")))]
const MAX_BLOCK: usize = 128;
/// Each level's array for the largest block: the block, the window's
/// reach (at most 30 more; 32) and room for the shifted read of the next
/// level (entries past the block's span stay zero).
#[cfg(any(test, not(target_arch = "x86_64")))]
const MAX_PAD: usize = MAX_BLOCK + 32 + 8;
/// Highest level of pair sums (sums of `2^MAX_LEVEL` scores).
const MAX_LEVEL: usize = 3;

/// Taps of a window of `k` with sums of up to `2^level` scores: `k >> level`
/// of the widest, one of each narrower one that `k`'s low bits need.
const fn taps(k: usize, level: usize) -> usize {
    (k >> level) + (k & ((1 << level) - 1)).count_ones() as usize
}

/// The level of pair sums for a window of `k`: each level is one more pass
/// over the block's widened scores, each tap one add of a shifted block.
/// The cheapest total wins, the lower level on a tie ([`levels_with`]).
/// What a pass costs against a tap was measured per target:
///
/// * aarch64 (qemu instruction counts, 640x480 defaults, 11 columns,
///   2026-12-20: levels 0–3 cost 293.7, 250.3, 257.6 and 273.1 k
///   instructions a frame in the smoothing): a pass about 2.4 taps, so
///   3 → 0, 5 → 0, 11 → 1 (six pair sums and one), 25 and 31 → 3;
/// * elsewhere (callgrind, x86-64, 11 columns: 26.6, 24.5, 22.4 and
///   23.1 M on the same frames; microcontrollers take level 2 whatever
///   this says): about 1.25 taps, so 3 → 0, 5 → 1, 11 → 2 (fours, a pair
///   and one: 4 taps), 25 and 31 → 3.
pub const fn levels(k: usize) -> usize {
    #[cfg(target_arch = "aarch64")]
    const COST: (usize, usize) = AARCH64_PLAN_COST;
    #[cfg(not(target_arch = "aarch64"))]
    const COST: (usize, usize) = X86_PLAN_COST;
    levels_with(k, COST.0, COST.1)
}

/// A pass's and a tap's cost in [`levels`]'s plan on aarch64 (measured
/// there: a pass about 2.4 taps).
#[cfg(any(test, target_arch = "aarch64"))]
const AARCH64_PLAN_COST: (usize, usize) = (12, 5);
/// The same measured on x86-64 (a pass about 1.25 taps), for every other
/// target.
#[cfg(any(test, not(target_arch = "aarch64")))]
const X86_PLAN_COST: (usize, usize) = (5, 4);

/// The level with the least `pass · level + tap · taps(k, level)`.
pub const fn levels_with(k: usize, pass: usize, tap: usize) -> usize {
    const fn cost(k: usize, l: usize, pass: usize, tap: usize) -> usize {
        pass * l + tap * taps(k, l)
    }
    let mut best = 0;
    let mut l = 1;
    while l <= MAX_LEVEL {
        if cost(k, l, pass, tap) < cost(k, best, pass, tap) {
            best = l;
        }
        l += 1;
    }
    best
}

/// [`mean`] in 16-bit lanes (a multiply-high instead of a 32-bit
/// multiply): with `r = r_hi · 2¹⁶ + r_lo`, `(a · r) >> 16` is exactly
/// `a · r_hi + ((a · r_lo) >> 16)`, and `>> 18` is two more bits; `a =
/// sum + half` stays below 2¹³. Equal to [`mean`] for every window and sum
/// (exhaustive test). (A shorter reciprocal with a shift that depends on
/// the window would save the `a · r_hi`, but LLVM then merges the two
/// shifts into one of a 32-bit product and no longer vectorises it as a
/// multiply-high.)
#[inline(always)]
fn mean16(sum: u16, half: u16, r_hi: u16, r_lo: u16) -> u8 {
    let a = sum + half;
    let q = a * r_hi + ((a as u32 * r_lo as u32) >> 16) as u16;
    (q >> 2) as u8
}

#[cfg(any(test, not(target_arch = "x86_64")))]
/// [`smooth_row`] with sums of up to `2^LEVEL` scores, in blocks of
/// `BLK` pixels.
fn smooth_row_at<const LEVEL: usize, const BLK: usize>(scores: &mut [u8], window: u8) {
    let Some(half) = block_half(scores, window) else {
        return;
    };
    let (w, k) = (scores.len(), window as usize);
    let level = const {
        assert!(LEVEL <= MAX_LEVEL);
        LEVEL
    };
    const { assert!(BLK == 64 || BLK == 128) };
    // The block's widened scores and their window's reach; each level's
    // array in `lv`.
    let span = BLK + 32;
    let pad = span + 8;
    // The clipped ends, from the original scores; written last.
    let (left, right) = clipped_ends(scores, half);
    let full = recip(k as u32);
    // `full < 2^17`: its high and low 16 bits for `mean16`.
    let (r_hi, r_lo) = ((full >> 16) as u16, full as u16);
    // The taps: where each starts in `lv` (level · pad + offset into the
    // block's window).
    let mut tap = [0u16; 32];
    let mut n = 0;
    let mut off = 0usize;
    for _ in 0..k >> level {
        tap[n] = (level * pad + off) as u16;
        n += 1;
        off += 1 << level;
    }
    for b in (0..level).rev() {
        if k & (1 << b) != 0 {
            tap[n] = (b * pad + off) as u16;
            n += 1;
            off += 1 << b;
        }
    }
    // `lv[i]` (level 0) is the original score `x0 - half + i` (zero past
    // the row); `lv[b · pad + i]` the sum of `2^b` of them from `i`. In
    // place: a block overwrites scores its successor still needs, which
    // level 0 carries.
    let mut lv = [0u16; MAX_PAD * (MAX_LEVEL + 1)];
    widen(&mut lv[..span], &scores[..span.min(w)]);
    let end = w - half;
    let mut x0 = half;
    loop {
        for b in 1..=level {
            let (lo, hi) = lv.split_at_mut(b * pad);
            let src = &lo[(b - 1) * pad..];
            let sh = 1 << (b - 1);
            for ((d, &a), &c) in hi[..span]
                .iter_mut()
                .zip(&src[..span])
                .zip(&src[sh..sh + span])
            {
                *d = a + c;
            }
        }
        // The first tap is the sums' start (not zeros and an add).
        let t0 = tap[0] as usize;
        let mut acc: [u16; BLK] = match lv.get(t0..t0 + BLK) {
            Some(first) => core::array::from_fn(|i| first[i]),
            None => [0; BLK], // never: as below
        };
        for &t in tap.get(1..n).unwrap_or(&[]) {
            let t = t as usize;
            let Some(src) = lv.get(t..t + BLK) else {
                break; // never: an offset + BLK <= k - 1 + BLK < span
            };
            for (a, &v) in acc.iter_mut().zip(src) {
                *a += v;
            }
        }
        let len = (end - x0).min(BLK);
        if len == BLK {
            means(&mut scores[x0..x0 + BLK], &acc, half as u16, r_hi, r_lo);
        } else {
            means(&mut scores[x0..x0 + len], &acc, half as u16, r_hi, r_lo);
        }
        x0 += len;
        if x0 >= end {
            break;
        }
        // The next block's window starts `BLK` further on: keep the
        // widened scores it shares with this one, widen the rest (not
        // overwritten yet: they start at `x0 - half + 32 >= x0`).
        lv.copy_within(BLK..span, 0);
        let from = x0 - half + (span - BLK);
        let dst = &mut lv[span - BLK..span];
        if from + BLK <= w {
            widen(dst, &scores[from..from + BLK]);
        } else {
            widen(dst, &scores[from.min(w)..]);
        }
    }
    scores[..half].copy_from_slice(&left[..half]);
    scores[w - half..].copy_from_slice(&right[..half]);
}

#[cfg(any(test, not(target_arch = "x86_64")))]
/// The rounded means of the sums `acc` into `out`. (Leaving out the
/// multiply by `r_hi` where it is zero, every window from 5 up, makes LLVM
/// merge the shifts again, and the loop three times as long.)
#[inline(always)]
fn means(out: &mut [u8], acc: &[u16], half: u16, r_hi: u16, r_lo: u16) {
    for (o, &a) in out.iter_mut().zip(acc) {
        *o = mean16(a, half, r_hi, r_lo);
    }
}

#[cfg(any(test, not(target_arch = "x86_64")))]
/// `dst[i] = src[i]` widened, zero past `src`'s end.
#[inline(always)]
fn widen(dst: &mut [u16], src: &[u8]) {
    let (head, tail) = dst.split_at_mut(src.len().min(dst.len()));
    for (d, &v) in head.iter_mut().zip(src) {
        *d = v as u16;
    }
    tail.fill(0);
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
    fn levels_are_the_cheapest_plan() {
        // x86-64's measured costs (the portable path's elsewhere).
        let x86 = |k| levels_with(k, X86_PLAN_COST.0, X86_PLAN_COST.1);
        assert_eq!([x86(3), x86(5), x86(11), x86(25), x86(31)], [0, 1, 2, 3, 3]);
        // aarch64's.
        let a64 = |k| levels_with(k, AARCH64_PLAN_COST.0, AARCH64_PLAN_COST.1);
        assert_eq!([a64(3), a64(5), a64(11), a64(25), a64(31)], [0, 0, 1, 3, 3]);
        assert_eq!((taps(11, 1), taps(25, 2), taps(31, 3)), (6, 7, 6));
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
            prop_assert_eq!(&fast, &slow);
            // Every level of pair sums, not only the one `levels` picks.
            // and both block sizes (aarch64 uses 128).
            for level in 0..=MAX_LEVEL {
                let mut fast = src.clone();
                smooth_row_levels_in::<64>(&mut fast, window, level);
                prop_assert_eq!(&fast, &slow, "level {} block 64", level);
                let mut fast = src.clone();
                smooth_row_levels_in::<128>(&mut fast, window, level);
                prop_assert_eq!(&fast, &slow, "level {} block 128", level);
            }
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
            for len in (2..300).chain([383, 384, 385, 640, 700]) {
                let mut fast = src[..len].to_vec();
                let mut slow = fast.clone();
                smooth_row_sliding(&mut slow, window);
                for level in 0..=MAX_LEVEL {
                    let mut fast = src[..len].to_vec();
                    smooth_row_levels_in::<64>(&mut fast, window, level);
                    assert_eq!(fast, slow, "len {len} window {window} level {level}");
                    let mut fast = src[..len].to_vec();
                    smooth_row_levels_in::<128>(&mut fast, window, level);
                    assert_eq!(
                        fast, slow,
                        "len {len} window {window} level {level} block 128"
                    );
                }
                smooth_row(&mut fast, window);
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
