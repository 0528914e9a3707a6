//! SSE2 box sums for x86-64: a running (prefix) sum in 16-bit lanes.
//!
//! Why: the portable path builds each window from pair sums and taps (11
//! columns: two passes and four taps over widened scores), about 7
//! instructions per pixel on x86-64 and half of the default pipeline on
//! the real photographs; each level is written to a small stack array
//! that the next one reads back at once, unaligned. A prefix sum needs one
//! pass and one subtraction whatever the window: `Σ s[x - h ..= x + h] =
//! P[x + h + 1] − P[x − h]` with `P[i] = Σ s[..i]`. It runs about as many
//! instructions (callgrind) but a quarter less time (`laserline bench` on
//! the real photographs, defaults: 102 → 74 µs a frame). Its sums wrap in 16
//! bits, but a window's true sum is at most 31 · 255 < 2¹⁶, so the wrapping
//! difference is exact. Within a vector the prefix takes three shifted adds
//! (log-step over 8 lanes) and the running total is carried from lane 7.
//!
//! aarch64 keeps the portable path (there it vectorises well and SIMD
//! prefix sums would need `unsafe` NEON intrinsics). The means are the
//! portable path's [`super::mean16`] in vector form, so the output equals
//! [`super::smooth_row_sliding`] exactly (tests below and in the parent).

use super::mean16;
use crate::pixel::x86::load;
use safe_arch::{
    add_i16_m128i as add16, byte_shl_imm_u128_m128i as bshl, m128i,
    mul_i16_keep_low_m128i as mullo16, mul_u16_keep_high_m128i as mulhi16,
    pack_i16_to_u8_m128i as pack_u8, set_splat_i16_m128i as splat16, shr_imm_u16_m128i as srl16,
    shuffle_ai_f32_all_m128i as pshufd, shuffle_ai_i16_h64all_m128i as pshufhw,
    store_unaligned_m128i, sub_i16_m128i as sub16, unpack_high_i8_m128i, unpack_low_i8_m128i,
    zeroed_m128i,
};

/// Output pixels per block: the block's prefix sums (and the window's
/// reach) live in a stack buffer.
const BLK: usize = 256;
/// Prefix sums kept per block: the block and its window (`k ≤ 31`), and
/// up to 15 more from the last 16 scores added at once.
const SPAN: usize = BLK + 31 + 15;

/// The sums are kept as little-endian bytes (`p[2i], p[2i + 1]` is sum
/// `i`), so that 8 of them are one unaligned load or store.
#[inline(always)]
fn load_sums(p: &[u8], i: usize) -> m128i {
    load(&p[2 * i..])
}

#[inline(always)]
fn store_sums(p: &mut [u8], i: usize, v: m128i) {
    let mut a = [0u8; 16];
    store_unaligned_m128i(&mut a, v);
    p[2 * i..2 * i + 16].copy_from_slice(&a);
}

#[inline(always)]
fn sum_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[2 * i], p[2 * i + 1]])
}

#[inline(always)]
fn set_sum(p: &mut [u8], i: usize, v: u16) {
    p[2 * i..2 * i + 2].copy_from_slice(&v.to_le_bytes());
}

/// The inclusive prefix of 8 lanes plus `carry` (the running total in every
/// lane); returns the sums and the new carry.
#[inline(always)]
fn prefix8(v: m128i, carry: m128i) -> (m128i, m128i) {
    let v = add16(v, bshl::<2>(v));
    let v = add16(v, bshl::<4>(v));
    let v = add16(v, bshl::<8>(v));
    let v = add16(v, carry);
    // Lane 7 into every lane: 7 into lanes 4..8, then 32-bit lane 3 into all.
    let c = pshufd::<0xFF>(pshufhw::<0xFF>(v));
    (v, c)
}

/// Appends the prefix sums of 16 scores `s[..16]` at `p[at..at + 16]`.
#[inline(always)]
fn push16(p: &mut [u8], at: usize, s: &[u8], carry: m128i) -> m128i {
    let v = load(s);
    let z = zeroed_m128i();
    let (lo, c) = prefix8(unpack_low_i8_m128i(v, z), carry);
    let (hi, c) = prefix8(unpack_high_i8_m128i(v, z), c);
    store_sums(p, at, lo);
    store_sums(p, at + 8, hi);
    c
}

/// The rounded mean of 8 window sums, as [`mean16`] lane by lane.
#[inline(always)]
fn means8(sum: m128i, half: m128i, r_hi: m128i, r_lo: m128i) -> m128i {
    let a = add16(sum, half);
    srl16::<2>(add16(mullo16(a, r_hi), mulhi16(a, r_lo)))
}

/// Smooths the interior `scores[half..w - half]` of a row with the box of
/// `k = 2 · half + 1` columns (the caller has saved the clipped ends and
/// checked `3 ≤ k ≤ 31`, `w ≥ 2k`). `r_hi`, `r_lo`: the halves of the
/// reciprocal of `k` (see [`mean16`]).
pub(super) fn smooth_interior(scores: &mut [u8], half: usize, r_hi: u16, r_lo: u16) {
    let w = scores.len();
    let k = 2 * half + 1;
    let end = w - half;
    // `p[j]` is the (wrapping) sum of scores `base .. base + j` with
    // `base = x0 - half`: output x of the block needs `p[x - x0 + k] -
    // p[x - x0]`, so the block needs `p[..BLK + k]`.
    let mut p = [0u8; 2 * SPAN];
    // `black_box`: knowing where the reciprocal comes from, LLVM rebuilds
    // the multiply-high in 32-bit lanes (four `pmuludq` and their
    // shuffles instead of one `pmulhuw`; callgrind: the prefix path then
    // cost more than the pair sums it replaces).
    let (vh, vhi, vlo) = (
        splat16(half as i16),
        splat16(r_hi as i16),
        core::hint::black_box(splat16(r_lo as i16)),
    );
    let mut x0 = half;
    // The block's prefix sums known so far: `p[..have]`, from scores
    // `x0 - half ..`; `carry` is `p[have - 1]` in every lane (zero at
    // first: `p[0]` is the empty sum).
    let mut have = 1usize;
    let mut carry = zeroed_m128i();
    loop {
        let len = (end - x0).min(BLK);
        // Extend to `p[..len + k]` (scores `x0 - half .. x0 + len + half`,
        // all still the originals: outputs so far end at `x0`).
        let need = len + k;
        let base = x0 - half;
        while have < need && base + have + 15 <= w {
            carry = push16(&mut p, have, &scores[base + have - 1..], carry);
            have += 16;
        }
        // The row's last few scores, one at a time.
        while have < need {
            let next = sum_at(&p, have - 1).wrapping_add(scores[base + have - 1] as u16);
            set_sum(&mut p, have, next);
            have += 1;
            carry = splat16(next as i16);
        }
        let mut out = [0u8; 16];
        let mut i = 0;
        while i + 16 <= len {
            let lo = sub16(load_sums(&p, i + k), load_sums(&p, i));
            let hi = sub16(load_sums(&p, i + 8 + k), load_sums(&p, i + 8));
            let (lo, hi) = (means8(lo, vh, vhi, vlo), means8(hi, vh, vhi, vlo));
            store_unaligned_m128i(&mut out, pack_u8(lo, hi));
            scores[x0 + i..x0 + i + 16].copy_from_slice(&out);
            i += 16;
        }
        for j in i..len {
            let sum = sum_at(&p, j + k).wrapping_sub(sum_at(&p, j));
            scores[x0 + j] = mean16(sum, half as u16, r_hi, r_lo);
        }
        x0 += len;
        if x0 >= end {
            break;
        }
        // The next block starts `len` (= BLK) further on: keep the sums it
        // shares with this one.
        p.copy_within(2 * len..2 * have, 0);
        have -= len;
    }
}

#[cfg(test)]
mod tests {
    use super::super::smooth_row_sliding;
    extern crate std;
    use std::vec::Vec;

    /// The whole row through the prefix path, whatever `smooth_row` picks.
    fn smooth(scores: &mut [u8], window: u8) {
        super::super::smooth_row_prefix(scores, window);
    }

    #[test]
    fn prefix_path_equals_the_sliding_window_at_every_length() {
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
        // The prefix wraps many times over; the differences stay exact.
        for window in (3..=31u8).step_by(2) {
            let mut row = [255u8; 2048];
            smooth(&mut row, window);
            assert!(row.iter().all(|&v| v == 255), "window {window}");
        }
    }
}
