//! SSE2 box sums for x86-64: the sliding window as a running sum.
//!
//! Why: the portable path builds each window from pair sums and taps (11
//! columns: two passes and four taps over widened scores), about 7
//! instructions per pixel on x86-64; each level is written to a small
//! stack array that the next one reads back at once, unaligned. Here
//! the window slides: `S[x] = S[x − 1] + s[x + h] − s[x − h − 1]`, so the
//! window sums are the running sum of those differences, which two
//! unaligned loads of the row give 16 columns at a time, whatever the
//! window. The 16 columns are split into even and odd ones by a mask and
//! a shift (16-bit lanes), so that one running sum over 8 lanes (three
//! shifted adds) of the pairs' differences gives the odd columns' sums,
//! and one subtraction the even ones'; the total is carried from lane 7.
//! The sums
//! wrap in 16 bits, but a window's true sum is at most 31 · 255 < 2¹⁶, so
//! the wrapping arithmetic is exact.
//!
//! History, measured side by side (`laserline-compare`, 640x480 RGB24,
//! defaults, best of 30): prefix sums of the row kept in a stack buffer
//! and read back at `x + h + 1` and `x − h` took the pipeline to 4.43–4.48×
//! the plain read; the sliding differences, with no buffer, 3.98–4.00×.
//! Widening each half by byte unpacks and scanning both took 15 byte
//! shuffles per 16 columns, all on one port; the even/odd split takes 5
//! (640x480 defaults, best of 20–30 alternating runs of the a72 probe:
//! YUYV 43.8 → 38.1 µs, RGB24 44.5 → 39.1 µs a frame, with the means
//! below that skip a zero `r_hi`).
//!
//! aarch64 keeps the portable path (there it vectorises well and SIMD
//! running sums would need `unsafe` NEON intrinsics). The means are the
//! portable path's [`super::mean16`] in vector form, so the output equals
//! [`super::smooth_row_sliding`] exactly (tests below and in the parent).

use super::mean16;
use crate::pixel::x86::load;
use safe_arch::{
    add_i16_m128i as add16, bitand_m128i as and, bitor_m128i as or,
    byte_shl_imm_u128_m128i as bshl, m128i, mul_i16_keep_low_m128i as mullo16,
    mul_u16_keep_high_m128i as mulhi16, set_i64_m128i, set_splat_i16_m128i as splat16,
    shl_all_u16_m128i, shr_imm_u16_m128i as srl16, shuffle_ai_f32_all_m128i as pshufd,
    shuffle_ai_i16_h64all_m128i as pshufhw, store_unaligned_m128i, sub_i16_m128i as sub16,
};

/// The inclusive prefix of 8 lanes plus `carry` (the running total in every
/// lane); returns the sums and the new carry. The vector's own total
/// (lane 7: into lanes 4..8, then 32-bit lane 3 into all) is taken before
/// the carry is added, so that the chain from one vector to the next is
/// one add.
#[inline(always)]
fn prefix8(v: m128i, carry: m128i) -> (m128i, m128i) {
    let v = add16(v, bshl::<2>(v));
    let v = add16(v, bshl::<4>(v));
    let v = add16(v, bshl::<8>(v));
    let t = pshufd::<0xFF>(pshufhw::<0xFF>(v));
    (add16(v, carry), add16(carry, t))
}

/// The rounded mean of 8 window sums, as [`mean16`] lane by lane, from
/// `a = sum + half` (the running sums carry the `half`). Without `HI`
/// (`r_hi` zero: every window of 5 or more) the mean is one multiply-high
/// and a shift.
#[inline(always)]
fn means8<const HI: bool>(a: m128i, r_hi: m128i, r_lo: m128i) -> m128i {
    let q = mulhi16(a, r_lo);
    let q = if HI { add16(mullo16(a, r_hi), q) } else { q };
    srl16::<2>(q)
}

/// Smooths the interior `scores[half..w - half]` of a row with the box of
/// `k = 2 · half + 1` columns (the caller has saved the clipped ends and
/// checked `3 ≤ k ≤ 31`, `w ≥ 2k`). `r_hi`, `r_lo`: the halves of the
/// reciprocal of `k` (see [`mean16`]).
///
/// The window slides: `S[x] = S[x − 1] + s[x + h] − s[x − h − 1]`, so the
/// sums are the running (prefix) sum of those differences, 16 columns per
/// step from two unaligned loads of the row itself. The loads reach back
/// `h + 1 ≤ 16` columns, so each step's means are stored one step late,
/// after the next step has read what they overwrite. The sums wrap in 16
/// bits; a window's true sum is at most 31 · 255 < 2¹⁶, so they are exact.
pub(super) fn smooth_interior(scores: &mut [u8], half: usize, r_hi: u16, r_lo: u16) {
    if r_hi == 0 {
        interior::<false>(scores, half, r_hi, r_lo)
    } else {
        interior::<true>(scores, half, r_hi, r_lo)
    }
}

/// [`smooth_interior`], with or without the `r_hi` part of the means.
#[inline(always)]
fn interior<const HI: bool>(scores: &mut [u8], half: usize, r_hi: u16, r_lo: u16) {
    let w = scores.len();
    let k = 2 * half + 1;
    let end = w - half;
    // `black_box`: knowing where the reciprocal comes from, LLVM rebuilds
    // the multiply-high in 32-bit lanes (four `pmuludq` and their
    // shuffles instead of one `pmulhuw`).
    let (vhi, vlo) = (
        splat16(r_hi as i16),
        core::hint::black_box(splat16(r_lo as i16)),
    );
    let low = splat16(0x00ff);
    // A shift by a count in a register, the count through `black_box`:
    // with a constant shift LLVM folds the odd means' multiply-high, shift
    // and shift into 32-bit multiplies again (about 10 more instructions).
    let by8 = core::hint::black_box(set_i64_m128i(0, 8));
    let mut sum: u16 = scores[..k].iter().map(|&v| v as u16).sum();
    let first = mean16(sum, half as u16, r_hi, r_lo);
    let mut carry = splat16((sum + half as u16) as i16);
    let mut x = half + 1;
    let mut late: Option<(usize, m128i)> = None;
    while x + 16 + half <= w {
        let (a, b) = (load(&scores[x + half..]), load(&scores[x - half - 1..]));
        // The differences of the even and odd columns, each in 8 lanes,
        // split by a mask and a shift (no byte shuffles: those share one
        // port, which the widening unpacks made the bound).
        let d_even = sub16(and(a, low), and(b, low));
        let d_odd = sub16(srl16::<8>(a), srl16::<8>(b));
        // The running sum at the odd columns is the carry plus the
        // prefix of the pairs' sums; the even ones are one odd
        // difference short of it.
        let (odd, c) = prefix8(add16(d_even, d_odd), carry);
        carry = c;
        let even = sub16(odd, d_odd);
        let v = or(
            means8::<HI>(even, vhi, vlo),
            shl_all_u16_m128i(means8::<HI>(odd, vhi, vlo), by8),
        );
        if let Some((at, v)) = late.replace((x, v)) {
            store(scores, at, v);
        }
        x += 16;
    }
    // The carry is the running sum plus `half` in every lane (`sum +
    // half` itself when no step ran).
    sum = <[u16; 8]>::from(carry)[0].wrapping_sub(half as u16);
    // The rest one at a time, from a copy of the originals it reads (the
    // late store overwrites some): columns `x − h − 1 ..` (fewer than 16
    // outputs remain, so at most 16 + 2 · 15 + 1 bytes).
    let from = x - half - 1;
    let mut orig = [0u8; 48];
    orig[..w - from].copy_from_slice(&scores[from..]);
    if let Some((at, v)) = late {
        store(scores, at, v);
    }
    for x in x..end {
        sum = sum + orig[x + half - from] as u16 - orig[x - half - 1 - from] as u16;
        scores[x] = mean16(sum, half as u16, r_hi, r_lo);
    }
    scores[half] = first;
}

/// `v` into `scores[at..at + 16]`.
#[inline(always)]
fn store(scores: &mut [u8], at: usize, v: m128i) {
    let mut a = [0u8; 16];
    store_unaligned_m128i(&mut a, v);
    scores[at..at + 16].copy_from_slice(&a);
}

#[cfg(test)]
mod tests {
    use super::super::smooth_row_sliding;
    extern crate std;
    use std::vec::Vec;

    /// The whole row through the running-sum path, whatever `smooth_row` picks.
    fn smooth(scores: &mut [u8], window: u8) {
        super::super::smooth_row_running(scores, window);
    }

    #[test]
    fn running_path_equals_the_sliding_window_at_every_length() {
        let mut seed = 7u32;
        let src: Vec<u8> = (0..1400)
            .map(|_| {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                match seed >> 29 {
                    0 => 255,
                    1 => 0,
                    _ => (seed >> 21) as u8,
                }
            })
            .collect();
        for window in (3..=31u8).step_by(2) {
            let lens = (2 * window as usize..340).chain([511, 512, 513, 640, 1023, 1400]);
            for len in lens {
                let mut fast = src[..len].to_vec();
                let mut slow = fast.clone();
                smooth(&mut fast, window);
                smooth_row_sliding(&mut slow, window);
                assert_eq!(fast, slow, "len {len} window {window}");
            }
        }
    }

    #[test]
    fn all_saturated_scores_do_not_overflow_the_window() {
        // The running sum wraps many times over; the differences stay exact.
        for window in (3..=31u8).step_by(2) {
            let mut row = [255u8; 2048];
            smooth(&mut row, window);
            assert!(row.iter().all(|&v| v == 255), "window {window}");
        }
    }
}
