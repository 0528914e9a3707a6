//! SSE2 fast paths for x86-64, where SSE2 is always present.
//!
//! Why: on x86-64 the portable block code of the parent module does not
//! vectorise for the 3-byte and 4:2:2 layouts (without SSSE3's `pshufb`
//! LLVM finds no cheap de-interleave and scalarises: callgrind counted
//! about 7 instructions per RGB24 pixel and 12 per YUYV pixel). aarch64 does
//! not need this: there the portable code becomes `ld3`/`ld4` loops.
//!
//! The intrinsics come through `safe_arch`, which wraps each one in a safe
//! function behind `#[cfg(target_feature = "sse2")]` (always true on
//! x86-64): calling `core::arch` directly would need `unsafe`, which this
//! crate forbids, even though SSE2 is part of the target. The results equal the scalar reference exactly
//! (property tests in the parent module, and an exhaustive chroma test).

use super::{CLIP_KNEE, RB_U, RB_V, RED_V, RG_U, RG_V};
use safe_arch::{
    add_i16_m128i as add16, add_i8_m128i as add8, min_i16_m128i as min16,
    mul_i16_keep_low_m128i as mullo16, set_splat_i8_m128i as splat8, shl_imm_u32_m128i,
    shr_imm_i16_m128i, shr_imm_u32_m128i,
};
use safe_arch::{
    bitand_m128i as and, bitor_m128i as or, load_unaligned_m128i, m128i, max_u8_m128i as max_u8,
    min_u8_m128i as min_u8, mul_i16_horizontal_add_m128i as madd16,
    pack_i16_to_u8_m128i as pack_u8, pack_i32_to_i16_m128i as pack_i16,
    set_splat_i16_m128i as splat16, set_splat_i32_m128i as splat32, shr_imm_i32_m128i as sra32,
    shr_imm_u16_m128i as srl16, store_unaligned_m128i, sub_i16_m128i as sub16,
    sub_saturating_u8_m128i as subs_u8, unpack_high_i64_m128i, unpack_low_i8_m128i,
};

/// The high 16 bits of each 32-bit lane, moved down.
#[inline(always)]
fn srl32(x: m128i) -> m128i {
    shr_imm_u32_m128i::<16>(x)
}

/// The low 16 bits of each 32-bit lane, moved up.
#[inline(always)]
fn shl32(x: m128i) -> m128i {
    shl_imm_u32_m128i::<16>(x)
}

/// Arithmetic `>> 5` of 16-bit lanes: from 1/32 units.
#[inline(always)]
fn sra5(x: m128i) -> m128i {
    shr_imm_i16_m128i::<5>(x)
}

/// The first 16 bytes of `b` (at least 16 long) as one unaligned load;
/// also the smoothing's (`smooth/x86.rs`).
#[inline(always)]
pub(crate) fn load(b: &[u8]) -> m128i {
    let mut a = [0u8; 16];
    a.copy_from_slice(&b[..16]);
    load_unaligned_m128i(&a)
}

#[inline(always)]
fn store(v: m128i, out: &mut [u8; 16]) {
    store_unaligned_m128i(out, v);
}

/// `[a0, b0, a1, b1, …, a7, b7]`.
#[inline(always)]
fn lo8(a: m128i, b: m128i) -> m128i {
    unpack_low_i8_m128i(a, b)
}

/// The upper half of `a` in both halves.
#[inline(always)]
fn hi64(a: m128i) -> m128i {
    unpack_high_i64_m128i(a, a)
}

/// Splits 48 bytes of packed 3-byte pixels into the 16 bytes at offset 0,
/// 1 and 2 of each pixel (the SSE2 de-interleave network OpenCV also uses:
/// four rounds of byte interleaving undo the stride 3).
#[cfg_attr(all(target_feature = "ssse3", not(test)), allow(dead_code))]
#[inline(always)]
fn deinterleave3(s: &[u8]) -> [m128i; 3] {
    let (t00, t01, t02) = (load(&s[..16]), load(&s[16..32]), load(&s[32..48]));
    let t10 = lo8(t00, hi64(t01));
    let t11 = lo8(hi64(t00), t02);
    let t12 = lo8(t01, hi64(t02));
    let t20 = lo8(t10, hi64(t11));
    let t21 = lo8(hi64(t10), t12);
    let t22 = lo8(t11, hi64(t12));
    let t30 = lo8(t20, hi64(t21));
    let t31 = lo8(hi64(t20), t22);
    let t32 = lo8(t21, hi64(t22));
    [
        lo8(t30, hi64(t31)),
        lo8(hi64(t30), t32),
        lo8(t31, hi64(t32)),
    ]
}

/// `pshufb` control bytes that move byte `3 · i + k` of a 48-byte group of
/// 3-byte pixels to lane `i`, from the group's 16-byte part `part`; lanes
/// whose byte lies in another part get `0x80` (zero).
#[cfg(target_feature = "ssse3")]
const fn pick3(k: usize, part: usize) -> [u8; 16] {
    let mut m = [0x80u8; 16];
    let mut i = 0;
    while i < 16 {
        let at = 3 * i + k;
        if at / 16 == part {
            m[i] = (at % 16) as u8;
        }
        i += 1;
    }
    m
}

/// As [`deinterleave3`], with SSSE3's byte shuffle: three shuffles and two
/// `or`s per channel (15 instructions) instead of the 24-step network.
/// Compiled where the target has SSSE3 (`x86-64-v2` and up: this
/// workspace's `.cargo/config.toml`); equal to the network (test below).
#[cfg(target_feature = "ssse3")]
#[inline(always)]
fn deinterleave3_ssse3(s: &[u8]) -> [m128i; 3] {
    use safe_arch::shuffle_av_i8z_all_m128i as shuf;
    const M: [[[u8; 16]; 3]; 3] = {
        let mut m = [[[0u8; 16]; 3]; 3];
        let mut k = 0;
        while k < 3 {
            let mut p = 0;
            while p < 3 {
                m[k][p] = pick3(k, p);
                p += 1;
            }
            k += 1;
        }
        m
    };
    let t = [load(&s[..16]), load(&s[16..32]), load(&s[32..48])];
    let ch = |k: usize| {
        let m = |p: usize| m128i::from(M[k][p]);
        or(or(shuf(t[0], m(0)), shuf(t[1], m(1))), shuf(t[2], m(2)))
    };
    [ch(0), ch(1), ch(2)]
}

/// The three channels of 16 pixels: by byte shuffles where the target has
/// SSSE3, else by the SSE2 network.
#[inline(always)]
fn split3(s: &[u8]) -> [m128i; 3] {
    #[cfg(target_feature = "ssse3")]
    {
        deinterleave3_ssse3(s)
    }
    #[cfg(not(target_feature = "ssse3"))]
    {
        deinterleave3(s)
    }
}

/// Red (`redness == false`) or R − max(G, B) of 3-byte pixels with red at
/// byte `RI` and green/blue at `GI`/`BI`, 16 pixels at a time. Returns the
/// pixels done (whole blocks); the caller scores the rest.
pub(super) fn rgb3<const RI: usize, const GI: usize, const BI: usize>(
    src: &[u8],
    out: &mut [u8],
    redness: bool,
) -> usize {
    let mut done = 0;
    for (o, s) in out.chunks_exact_mut(16).zip(src.chunks_exact(48)) {
        // Always 16 bytes (chunks_exact); the `else` is never taken.
        let Ok(o) = <&mut [u8; 16]>::try_from(o) else {
            continue;
        };
        let c = split3(s);
        let v = if redness {
            // max(R − max(G, B), 2 · (R − 192)), both saturating (the
            // doubled part is at most 126: no overflow).
            let knee = subs_u8(c[RI], splat8(CLIP_KNEE as i8));
            max_u8(subs_u8(c[RI], max_u8(c[GI], c[BI])), add8(knee, knee))
        } else {
            c[RI]
        };
        store(v, o);
        done += 16;
    }
    done
}

/// Packed 4:2:2, 16 pixels (8 pairs, 32 bytes) at a time: luma, or redness
/// from the chroma (`min(11·U' + 68·V', 45·V' − 57·U') >> 5`, clamped, as
/// the scalar `yuv_redness`), in SSE2 (the path of a build without SSSE3;
/// `yuv422_ssse3` otherwise). `UYVY` is the byte order `U Y0 V Y1`
/// instead of `Y0 U Y1 V`. Returns the pixels done.
pub(super) fn yuv422<const UYVY: bool>(src: &[u8], out: &mut [u8], redness: bool) -> usize {
    let mut done = 0;
    let low = splat16(0x00ff);
    for (o, s) in out.chunks_exact_mut(16).zip(src.chunks_exact(32)) {
        let Ok(o) = <&mut [u8; 16]>::try_from(o) else {
            continue;
        };
        let (a, b) = (load(&s[..16]), load(&s[16..32]));
        // As u16 lanes, a pair is [Y0 | U << 8, Y1 | V << 8] (YUYV) or
        // [U | Y0 << 8, V | Y1 << 8] (UYVY).
        let (lum, chroma) = if UYVY {
            ([srl16::<8>(a), srl16::<8>(b)], [and(a, low), and(b, low)])
        } else {
            ([and(a, low), and(b, low)], [srl16::<8>(a), srl16::<8>(b)])
        };
        let v = if redness {
            let k = splat16(128);
            // [11, 68] and [-57, 45] per (U', V') lane pair.
            let w = |u: i8, v: i8| splat32(((v as i32) << 16) | (u as i32 & 0xffff));
            let (kg, kb) = (w(RG_U, RG_V), w(RB_U, RB_V));
            // `min(a, b) >> 5 = min(a >> 5, b >> 5)`, and the shifted sums
            // fit i16: shift both, pack to i16 and take one `pminsw` (SSE2
            // has no 32-bit minimum).
            let (c0, c1) = (sub16(chroma[0], k), sub16(chroma[1], k));
            let rg = pack_i16(sra32::<5>(madd16(c0, kg)), sra32::<5>(madd16(c1, kg)));
            let rb = pack_i16(sra32::<5>(madd16(c0, kb)), sra32::<5>(madd16(c1, kb)));
            // One score per pair, clamped to 0..=255 by the unsigned pack
            // (as `clamp_u8`), then one per pixel.
            let pairs = pack_u8(min16(rg, rb), min16(rg, rb));
            let per_px = lo8(pairs, pairs);
            // The knee: 2 · (R − 192) with R = clamp(Y + (45·V' >> 5))
            // (`yuv_red`), V' per pixel from its pair. `clamp(x, 0, 255) −
            // 192` floored at 0 is `clamp(x − 192, 0, 63)`: the unsigned
            // pack floors, a byte minimum caps.
            let knee = |lum: m128i, uv: m128i| {
                let vv = srl32(uv);
                let v_px = sub16(or(vv, shl32(vv)), k);
                let r = add16(lum, sra5(mullo16(v_px, splat16(RED_V as i16))));
                sub16(r, splat16(CLIP_KNEE as i16))
            };
            let d = min_u8(
                pack_u8(knee(lum[0], chroma[0]), knee(lum[1], chroma[1])),
                splat8((255 - CLIP_KNEE) as i8),
            );
            max_u8(per_px, add8(d, d))
        } else {
            pack_u8(lum[0], lum[1])
        };
        store(v, o);
        done += 16;
    }
    done
}

/// As [`yuv422`] with SSSE3: each weighted sum one `pmaddubsw` of the
/// unsigned chroma bytes by signed 8-bit weights in 1/32 units (the
/// reference's `yuv_redness` and `yuv_red`), and the knee in bytes: 16
/// pixels in 25 instructions, 5 of them shuffles.
///
/// The knee per pixel is `clamp(Y + c − 192, 0, 63)` with `c = (45·V') >> 5`
/// per pair: that is `Y − d` saturating, `d = 192 − c` (14..=372) clamped
/// to 255 by the unsigned pack (where `d > 255` the knee is 0 either way,
/// as Y is at most 255), then capped at 63. So R is never formed per pixel:
/// the pair's `d` and redness are packed side by side and each widened to
/// its two pixels by one byte unpack.
#[cfg(target_feature = "ssse3")]
pub(super) fn yuv422_ssse3<const UYVY: bool>(src: &[u8], out: &mut [u8], redness: bool) -> usize {
    use safe_arch::mul_u8i8_add_horizontal_saturating_m128i as maddubs;
    use safe_arch::unpack_high_i8_m128i as hi8;
    if !redness {
        return yuv422::<UYVY>(src, out, redness);
    }
    let low = splat16(0x00ff);
    // Weights per (U, V) byte pair, and what 128 in each chroma byte adds
    // (subtracted back: the sums are then of U' and V').
    let w_rg = splat16(((RG_V as i16) << 8) | RG_U as u8 as i16);
    let w_rb = splat16(((RB_V as i16) << 8) | RB_U as u8 as i16);
    let w_v = splat16((RED_V as i16) << 8);
    let off_rg = splat16(128 * (RG_U as i16 + RG_V as i16));
    let off_rb = splat16(128 * (RB_U as i16 + RB_V as i16));
    // 192 − ((45·V − 45·128) >> 5) = (192 + 45·128 / 32) − ((45·V) >> 5):
    // 45·128 is a multiple of 32, so the floor is unchanged.
    let d0 = splat16(CLIP_KNEE as i16 + 4 * RED_V as i16);
    let mut done = 0;
    for (o, s) in out.chunks_exact_mut(16).zip(src.chunks_exact(32)) {
        let Ok(o) = <&mut [u8; 16]>::try_from(o) else {
            continue;
        };
        let (a, b) = (load(&s[..16]), load(&s[16..32]));
        // As u16 lanes a pair is [Y0 | U << 8, Y1 | V << 8] (YUYV) or
        // [U | Y0 << 8, V | Y1 << 8] (UYVY): the 16 lumas, and the 8
        // pairs as `[U0, V0, U1, V1, …]`, by a mask or shift and a pack.
        let (lum, uv) = if UYVY {
            (
                pack_u8(srl16::<8>(a), srl16::<8>(b)),
                pack_u8(and(a, low), and(b, low)),
            )
        } else {
            (
                pack_u8(and(a, low), and(b, low)),
                pack_u8(srl16::<8>(a), srl16::<8>(b)),
            )
        };
        // `min(a, b) >> 5 = min(a >> 5, b >> 5)`.
        let rg = sub16(maddubs(uv, w_rg), off_rg);
        let rb = sub16(maddubs(uv, w_rb), off_rb);
        let m = sra5(min16(rg, rb));
        let d = sub16(d0, srl16::<5>(maddubs(uv, w_v)));
        // Per pair, clamped to 0..=255: redness in bytes 0..8, d in 8..16.
        let md = pack_u8(m, d);
        let t = min_u8(subs_u8(lum, hi8(md, md)), splat8((255 - CLIP_KNEE) as i8));
        store(max_u8(lo8(md, md), add8(t, t)), o);
        done += 16;
    }
    done
}

#[cfg(all(test, target_feature = "ssse3"))]
mod tests {
    use super::*;

    /// The shuffle path and the SSE2 network split every byte position of
    /// many groups alike (the network stays the path of an SSE2-only
    /// build, and is tested here against the shuffle as well as, through
    /// the parent module, against the scalar reference there).
    #[test]
    fn shuffle_and_network_split_alike() {
        let mut s = [0u8; 48];
        for seed in 0..512u32 {
            for (i, b) in s.iter_mut().enumerate() {
                *b =
                    (seed.wrapping_mul(2_654_435_761).rotate_left(i as u32) ^ (i as u32 * 7)) as u8;
            }
            let a: [[u8; 16]; 3] = deinterleave3(&s).map(|v| v.into());
            let b: [[u8; 16]; 3] = deinterleave3_ssse3(&s).map(|v| v.into());
            assert_eq!(a, b, "seed {seed}");
            for (k, ch) in a.iter().enumerate() {
                for (i, &v) in ch.iter().enumerate() {
                    assert_eq!(v, s[3 * i + k], "seed {seed} channel {k} pixel {i}");
                }
            }
        }
    }
}
