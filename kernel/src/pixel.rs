//! Pixel formats and laser scores.
//!
//! A camera row arrives in the camera's own layout and is turned into one
//! *score* byte per pixel: how laser-like the pixel is. A pixel is laser when
//! its score is strictly greater than the threshold (OpenCV's
//! `THRESH_BINARY`).
//!
//! | channel | score |
//! | --- | --- |
//! | [`Channel::Red`] | R |
//! | [`Channel::Redness`] | max(R − max(G, B), 2 · (R − 192)), saturating at 0 |
//! | [`Channel::Luma`] | Y (BT.601, `(77R + 150G + 29B) >> 8` for RGB) |
//! | [`Channel::Cr`] | 2 · (V − 128), saturating at 0 and 255 (YUV formats only) |
//!
//! Redness has a knee at 192: a laser bright enough to clip the sensor is
//! white in its core (bloom fills green and blue), where R − max(G, B) is
//! about zero. A pixel whose red is near saturation has lost its colour,
//! so it scores by how close to saturation it is (126 at 255). A broad
//! bright surface that clips as well is taken away by the ridge score
//! ([`crate::ridge`]), which keeps only what is thin.
//!
//! For YUYV/UYVY, [`Channel::Redness`] is computed from the chroma bytes
//! alone (and the knee from the red it implies, below): with BT.601,
//! R − G = 0.344·U' + 2.116·V' and R − B = 1.402·V' − 1.772·U'
//! (U' = U − 128, V' = V − 128); Y cancels, so no RGB conversion is needed.
//! [`Channel::Red`] for YUV is Y + 1.402·V'. The weights are in 1/32 units
//! (11 and 68; 45 and −57; 45), each within 0.6 % of BT.601's: small enough
//! to be signed bytes, so that on x86-64 one `pmaddubsw` forms a weighted
//! sum of two bytes, and every sum fits 16 bits on every target.

/// How the bytes of one row are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum PixelFormat {
    /// One byte per pixel, luminance.
    Gray8,
    /// Three bytes per pixel: R, G, B.
    Rgb24,
    /// Three bytes per pixel: B, G, R.
    Bgr24,
    /// Four bytes per pixel: R, G, B, A.
    Rgba32,
    /// Four bytes per pixel: B, G, R, A.
    Bgra32,
    /// Packed 4:2:2, `Y0 U Y1 V` per pixel pair (V4L2 `YUYV`).
    Yuyv,
    /// Packed 4:2:2, `U Y0 V Y1` per pixel pair (V4L2 `UYVY`).
    Uyvy,
}

impl PixelFormat {
    /// Bytes one row of `width` pixels occupies (without stride padding).
    ///
    /// Packed 4:2:2 formats store pixels in pairs, so an odd width still
    /// needs a whole final pair.
    pub const fn row_bytes(self, width: usize) -> usize {
        match self {
            PixelFormat::Gray8 => width,
            PixelFormat::Rgb24 | PixelFormat::Bgr24 => width * 3,
            PixelFormat::Rgba32 | PixelFormat::Bgra32 => width * 4,
            PixelFormat::Yuyv | PixelFormat::Uyvy => width.div_ceil(2) * 4,
        }
    }

    /// True for the packed YUV formats, which carry chroma.
    pub const fn is_yuv(self) -> bool {
        matches!(self, PixelFormat::Yuyv | PixelFormat::Uyvy)
    }

    /// True for formats from which R can be recovered.
    pub const fn has_colour(self) -> bool {
        !matches!(self, PixelFormat::Gray8)
    }

    /// Whether `channel` can be computed from this format.
    pub const fn supports(self, channel: Channel) -> bool {
        match channel {
            Channel::Luma => true,
            Channel::Red | Channel::Redness => self.has_colour(),
            Channel::Cr => self.is_yuv(),
        }
    }
}

/// Which laser score to compute per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Channel {
    /// The red value alone (the 2022 thesis).
    Red,
    /// R − max(G, B): a red laser is red, a lit beige floor is not.
    #[default]
    Redness,
    /// Brightness, for grey cameras or infrared lasers.
    Luma,
    /// The V (Cr) chroma of a YUV camera, read without conversion.
    Cr,
}

/// Why a row could not be scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum PixelError {
    /// The row holds fewer bytes than the format needs for the width.
    ShortRow {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// The channel cannot be computed from this format (e.g. `Cr` from RGB).
    Unsupported,
}

impl core::fmt::Display for PixelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PixelError::ShortRow { needed, got } => {
                write!(f, "row has {got} bytes, the format needs {needed}")
            }
            PixelError::Unsupported => f.write_str("channel not available in this pixel format"),
        }
    }
}

impl core::error::Error for PixelError {}

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86;

/// Where the redness knee starts (see the module documentation).
pub const CLIP_KNEE: u8 = 192;

/// `2 · (x − CLIP_KNEE)`, saturating at 0.
#[inline(always)]
fn clipped(x: u8) -> u8 {
    x.saturating_sub(CLIP_KNEE).saturating_mul(2)
}

#[inline(always)]
fn redness(r: u8, g: u8, b: u8) -> u8 {
    r.saturating_sub(g.max(b)).max(clipped(r))
}

#[inline(always)]
fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((77 * r as u32 + 150 * g as u32 + 29 * b as u32) >> 8) as u8
}

#[inline(always)]
fn clamp_u8(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// Weights of U' and V' in R − G and R − B, and of V' in R − Y, in 1/32
/// units (BT.601: 0.344, 2.116; −1.772, 1.402; 1.402).
pub(crate) const RG_U: i8 = 11;
pub(crate) const RG_V: i8 = 68;
pub(crate) const RB_U: i8 = -57;
pub(crate) const RB_V: i8 = 45;
pub(crate) const RED_V: i8 = 45;

/// Redness of a YUV pixel from its chroma alone: `min(R − G, R − B)` in
/// 1/32 units, floored, clamped to a byte. Every sum fits `i16` (at most
/// 79 · 128), so the vectorised paths take 8 lanes per 128-bit register,
/// and `>> 5` is a floor, which commutes with `min`.
#[inline(always)]
fn yuv_redness(u: u8, v: u8) -> u8 {
    let u = u as i16 - 128;
    let v = v as i16 - 128;
    let r_g = RG_U as i16 * u + RG_V as i16 * v;
    let r_b = RB_U as i16 * u + RB_V as i16 * v;
    (r_g.min(r_b) >> 5).clamp(0, 255) as u8
}

/// R of a YUV pixel, `Y + 1.402·V'` (1/32 units for V', floored), clamped.
#[inline(always)]
fn yuv_red(y: u8, v: u8) -> u8 {
    let v = v as i16 - 128;
    (y as i16 + ((RED_V as i16 * v) >> 5)).clamp(0, 255) as u8
}

/// [`yuv_cr`] in 16-bit arithmetic.
#[inline(always)]
fn yuv_cr16(v: u8) -> u8 {
    (2 * (v as i16 - 128)).clamp(0, 255) as u8
}

#[inline(always)]
fn yuv_cr(v: u8) -> u8 {
    clamp_u8(2 * (v as i32 - 128))
}

#[inline(always)]
fn rgb_score(channel: Channel, r: u8, g: u8, b: u8) -> u8 {
    match channel {
        Channel::Red => r,
        Channel::Redness => redness(r, g, b),
        Channel::Luma => luma(r, g, b),
        Channel::Cr => 0,
    }
}

/// Scores packed RGB-like pixels of `N` bytes with red, green and blue at
/// byte offsets `RI`, `GI`, `BI` (constants, so every index is known at
/// compile time). Monomorphised per channel so no loop holds a match.
fn score_rgb<const N: usize, const RI: usize, const GI: usize, const BI: usize>(
    src: &[u8],
    out: &mut [u8],
    channel: Channel,
) {
    #[cfg(target_arch = "x86_64")]
    if N == 3 && matches!(channel, Channel::Red | Channel::Redness) {
        let redness_ch = channel == Channel::Redness;
        let done = x86::rgb3::<RI, GI, BI>(src, out, redness_ch);
        let (src, out) = (&src[done * N..], &mut out[done..]);
        if redness_ch {
            score_rgb_scalar::<N, RI, GI, BI>(src, out, redness);
        } else {
            score_rgb_scalar::<N, RI, GI, BI>(src, out, |r, _, _| r);
        }
        return;
    }
    match channel {
        Channel::Red => blocks::<N, RI, GI, BI>(src, out, |r, _, _| r),
        Channel::Redness => blocks::<N, RI, GI, BI>(src, out, redness),
        Channel::Luma => blocks::<N, RI, GI, BI>(src, out, luma),
        Channel::Cr => blocks::<N, RI, GI, BI>(src, out, |r, g, b| rgb_score(Channel::Cr, r, g, b)),
    }
}

/// Pixels scored per block by the fast path: two vectors' worth on
/// aarch64 (`ld3`/`ld4` twice a step: 11 instructions per 16 pixels became
/// 10 per 16, 48.1 k → 42.7 k a 640x480 RGB24 frame), one elsewhere.
#[cfg(target_arch = "aarch64")]
const BLOCK: usize = 32;
/// Pixels scored per block by the fast path (see the aarch64 value).
#[cfg(not(target_arch = "aarch64"))]
const BLOCK: usize = 16;

/// The fast path: whole blocks of [`BLOCK`] pixels as fixed-size arrays with
/// constant offsets, which the compiler turns into vector code (on aarch64
/// `ld3`/`ld4` de-interleaving loads, lane-wise `umax` and `uqsub`), then the
/// tail by [`score_rgb_scalar`].
#[inline(always)]
fn blocks<const N: usize, const RI: usize, const GI: usize, const BI: usize>(
    src: &[u8],
    out: &mut [u8],
    f: impl Fn(u8, u8, u8) -> u8 + Copy,
) {
    let mut o_blocks = out.chunks_exact_mut(BLOCK);
    let mut s_blocks = src.chunks_exact(BLOCK * N);
    for (o, s) in (&mut o_blocks).zip(&mut s_blocks) {
        // Always a whole block (chunks_exact); the `else` is never taken.
        let Ok(o) = <&mut [u8; BLOCK]>::try_from(o) else {
            continue;
        };
        for (k, o) in o.iter_mut().enumerate() {
            *o = f(s[N * k + RI], s[N * k + GI], s[N * k + BI]);
        }
    }
    score_rgb_scalar::<N, RI, GI, BI>(s_blocks.remainder(), o_blocks.into_remainder(), f);
}

/// The reference: one pixel at a time. The fast path must match it exactly
/// (property test below).
#[inline(always)]
fn score_rgb_scalar<const N: usize, const RI: usize, const GI: usize, const BI: usize>(
    src: &[u8],
    out: &mut [u8],
    f: impl Fn(u8, u8, u8) -> u8,
) {
    for (o, px) in out.iter_mut().zip(src.chunks_exact(N)) {
        *o = f(px[RI], px[GI], px[BI]);
    }
}

/// Byte offsets of `[Y0, U, Y1, V]` inside one packed 4:2:2 pair.
const fn yuv_offsets(format: PixelFormat) -> [usize; 4] {
    match format {
        PixelFormat::Uyvy => [1, 0, 3, 2],
        _ => [0, 1, 2, 3],
    }
}

/// The reference for packed 4:2:2: one pixel pair at a time (the last pair
/// of an odd width writes one pixel). The fast path must match it exactly.
fn score_yuv_scalar(src: &[u8], out: &mut [u8], channel: Channel, format: PixelFormat) {
    let [y0, u, y1, v] = yuv_offsets(format);
    let mut pairs = out.chunks_mut(2).zip(src.chunks_exact(4));
    macro_rules! each {
        (|$p:ident| $a:expr, $b:expr) => {
            for (o, $p) in &mut pairs {
                o[0] = $a;
                if let Some(o1) = o.get_mut(1) {
                    *o1 = $b;
                }
            }
        };
    }
    match channel {
        Channel::Luma => each!(|p| p[y0], p[y1]),
        Channel::Cr => each!(|p| yuv_cr(p[v]), yuv_cr(p[v])),
        Channel::Redness => each!(
            |p| yuv_redness(p[u], p[v]).max(clipped(yuv_red(p[y0], p[v]))),
            yuv_redness(p[u], p[v]).max(clipped(yuv_red(p[y1], p[v])))
        ),
        Channel::Red => each!(|p| yuv_red(p[y0], p[v]), yuv_red(p[y1], p[v])),
    }
}

/// Packed 4:2:2 fast path: whole pixel pairs with constant byte offsets
/// `[Y0, U, Y1, V]` and 16-bit arithmetic, which the compiler vectorises
/// (SSE2 by hand on x86-64, see `x86`); an odd last pixel goes to the
/// reference.
fn score_yuv<const Y0: usize, const U: usize, const Y1: usize, const V: usize>(
    src: &[u8],
    out: &mut [u8],
    channel: Channel,
    format: PixelFormat,
) {
    // A plain loop over whole pairs, which the loop vectoriser turns into
    // 16 pairs per iteration (a fixed-size block here was unrolled and
    // scalarised instead: 10 aarch64 instructions per pixel).
    #[inline(always)]
    fn go<const Y0: usize, const U: usize, const Y1: usize, const V: usize>(
        src: &[u8],
        out: &mut [u8],
        f: impl Fn(u8, u8, u8, u8) -> (u8, u8),
    ) -> usize {
        // `as_chunks`, not `chunks_exact`: the stride must be a constant
        // for the vectoriser, and a chunk iterator keeps it in a field.
        let (outs, _) = out.as_chunks_mut::<2>();
        let (pairs, _) = src.as_chunks::<4>();
        let n = outs.len().min(pairs.len());
        for (o, p) in outs.iter_mut().zip(pairs) {
            // Bytes taken from one 32-bit word, not indexed: indexed, only
            // U and V are loaded, at stride 4, and aarch64 got a byte-by-byte
            // gather; from the word it is `uzp` and shifts on 16-bit lanes.
            let w = u32::from_le_bytes(*p);
            let byte = |i: usize| (w >> (8 * i)) as u8;
            let (a, b) = f(byte(Y0), byte(U), byte(Y1), byte(V));
            *o = [a, b];
        }
        2 * n
    }
    #[cfg(target_arch = "x86_64")]
    if matches!(channel, Channel::Luma | Channel::Redness) {
        let redness_ch = channel == Channel::Redness;
        #[cfg(target_feature = "ssse3")]
        let done = if U == 0 {
            x86::yuv422_ssse3::<true>(src, out, redness_ch)
        } else {
            x86::yuv422_ssse3::<false>(src, out, redness_ch)
        };
        #[cfg(not(target_feature = "ssse3"))]
        let done = if U == 0 {
            x86::yuv422::<true>(src, out, redness_ch)
        } else {
            x86::yuv422::<false>(src, out, redness_ch)
        };
        score_yuv_scalar(&src[done * 2..], &mut out[done..], channel, format);
        return;
    }
    let done = match channel {
        Channel::Luma => go::<Y0, U, Y1, V>(src, out, |y0, _, y1, _| (y0, y1)),
        Channel::Cr => go::<Y0, U, Y1, V>(src, out, |_, _, _, v| (yuv_cr16(v), yuv_cr16(v))),
        Channel::Redness => go::<Y0, U, Y1, V>(src, out, |y0, u, y1, v| {
            let r = yuv_redness(u, v);
            (
                r.max(clipped(yuv_red(y0, v))),
                r.max(clipped(yuv_red(y1, v))),
            )
        }),
        Channel::Red => {
            go::<Y0, U, Y1, V>(src, out, |y0, _, y1, v| (yuv_red(y0, v), yuv_red(y1, v)))
        }
    };
    score_yuv_scalar(&src[done * 2..], &mut out[done..], channel, format);
}

/// Scores the first `out.len()` pixels of `src` into `out`.
///
/// `src` must hold at least [`PixelFormat::row_bytes`]`(out.len())` bytes;
/// extra bytes (stride padding) are ignored.
pub fn score_row(
    format: PixelFormat,
    channel: Channel,
    src: &[u8],
    out: &mut [u8],
) -> Result<(), PixelError> {
    let needed = format.row_bytes(out.len());
    if src.len() < needed {
        return Err(PixelError::ShortRow {
            needed,
            got: src.len(),
        });
    }
    if !format.supports(channel) {
        return Err(PixelError::Unsupported);
    }
    let src = &src[..needed];
    match format {
        PixelFormat::Gray8 => out.copy_from_slice(src),
        PixelFormat::Rgb24 => score_rgb::<3, 0, 1, 2>(src, out, channel),
        PixelFormat::Bgr24 => score_rgb::<3, 2, 1, 0>(src, out, channel),
        PixelFormat::Rgba32 => score_rgb::<4, 0, 1, 2>(src, out, channel),
        PixelFormat::Bgra32 => score_rgb::<4, 2, 1, 0>(src, out, channel),
        PixelFormat::Yuyv => score_yuv::<0, 1, 2, 3>(src, out, channel, format),
        PixelFormat::Uyvy => score_yuv::<1, 0, 3, 2>(src, out, channel, format),
    }
    Ok(())
}

/// Subtracts an ambient (laser-off) score row, saturating at zero.
pub fn subtract_ambient(scores: &mut [u8], ambient: &[u8]) {
    for (s, a) in scores.iter_mut().zip(ambient) {
        *s = s.saturating_sub(*a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgb_channels() {
        let row = [200u8, 50, 60, 10, 20, 30];
        let mut out = [0u8; 2];
        score_row(PixelFormat::Rgb24, Channel::Red, &row, &mut out).unwrap();
        assert_eq!(out, [200, 10]);
        score_row(PixelFormat::Rgb24, Channel::Redness, &row, &mut out).unwrap();
        assert_eq!(out, [140, 0]);
        score_row(PixelFormat::Bgr24, Channel::Red, &row, &mut out).unwrap();
        assert_eq!(out, [60, 30]);
        score_row(
            PixelFormat::Rgba32,
            Channel::Redness,
            &[9, 1, 2, 255],
            &mut out[..1],
        )
        .unwrap();
        assert_eq!(out[0], 7);
    }

    #[test]
    fn luma_of_white_is_255() {
        let mut out = [0u8; 1];
        score_row(
            PixelFormat::Rgb24,
            Channel::Luma,
            &[255, 255, 255],
            &mut out,
        )
        .unwrap();
        assert_eq!(out, [255]);
    }

    #[test]
    fn short_rows_and_bad_channels_are_errors() {
        let mut out = [0u8; 3];
        assert_eq!(
            score_row(PixelFormat::Rgb24, Channel::Red, &[0; 8], &mut out),
            Err(PixelError::ShortRow { needed: 9, got: 8 })
        );
        assert_eq!(
            score_row(PixelFormat::Rgb24, Channel::Cr, &[0; 9], &mut out),
            Err(PixelError::Unsupported)
        );
        assert_eq!(
            score_row(PixelFormat::Gray8, Channel::Redness, &[0; 3], &mut out),
            Err(PixelError::Unsupported)
        );
    }

    #[test]
    fn yuyv_odd_width_uses_a_whole_pair() {
        assert_eq!(PixelFormat::Yuyv.row_bytes(3), 8);
        let row = [10u8, 128, 20, 128, 30, 128, 40, 128];
        let mut out = [0u8; 3];
        score_row(PixelFormat::Yuyv, Channel::Luma, &row, &mut out).unwrap();
        assert_eq!(out, [10, 20, 30]);
        let uyvy = [128u8, 10, 128, 20];
        score_row(PixelFormat::Uyvy, Channel::Luma, &uyvy, &mut out[..2]).unwrap();
        assert_eq!(&out[..2], &[10, 20]);
    }

    /// BT.601 round trip: a saturated red pixel converted to YUV keeps a
    /// high redness, a grey one has none.
    #[test]
    fn yuv_redness_matches_rgb() {
        fn to_yuv(r: f32, g: f32, b: f32) -> (u8, u8, u8) {
            let y = 0.299 * r + 0.587 * g + 0.114 * b;
            let u = 128.0 + (b - y) / 1.772;
            let v = 128.0 + (r - y) / 1.402;
            (y as u8, u as u8, v as u8)
        }
        for &(r, g, b) in &[
            (250.0, 60.0, 70.0),
            (200.0, 190.0, 180.0),
            (120.0, 40.0, 30.0),
        ] {
            let (y, u, v) = to_yuv(r, g, b);
            let want = (r - f32::max(g, b)).max(0.0);
            let got = yuv_redness(u, v) as f32;
            assert!(
                (got - want).abs() <= 4.0,
                "rgb {r},{g},{b}: {got} vs {want}"
            );
            let red = yuv_red(y, v) as f32;
            assert!((red - r).abs() <= 4.0);
        }
    }

    extern crate std;
    use proptest::prelude::*;
    use std::vec::Vec;

    /// Every RGB-like format and channel through the block fast path against
    /// the one-pixel-at-a-time reference, for rows of every length (whole
    /// blocks, tails and both).
    fn reference(format: PixelFormat, channel: Channel, src: &[u8], out: &mut [u8]) {
        let (n, [r, g, b]) = match format {
            PixelFormat::Rgb24 => (3, [0, 1, 2]),
            PixelFormat::Bgr24 => (3, [2, 1, 0]),
            PixelFormat::Rgba32 => (4, [0, 1, 2]),
            PixelFormat::Bgra32 => (4, [2, 1, 0]),
            _ => unreachable!(),
        };
        for (o, px) in out.iter_mut().zip(src.chunks_exact(n)) {
            *o = rgb_score(channel, px[r], px[g], px[b]);
        }
    }

    proptest! {
        #[test]
        fn block_path_matches_scalar_reference(
            bytes in proptest::collection::vec(any::<u8>(), 0..400),
            fmt in 0usize..4,
            ch in 0usize..3,
        ) {
            let format = [PixelFormat::Rgb24, PixelFormat::Bgr24, PixelFormat::Rgba32, PixelFormat::Bgra32][fmt];
            let channel = [Channel::Red, Channel::Redness, Channel::Luma][ch];
            let w = bytes.len() / format.row_bytes(1);
            let mut fast = Vec::from_iter(core::iter::repeat_n(0u8, w));
            let mut slow = fast.clone();
            score_row(format, channel, &bytes, &mut fast).unwrap();
            reference(format, channel, &bytes, &mut slow);
            prop_assert_eq!(fast, slow);
        }
    }

    proptest! {
        #[test]
        fn yuv_block_path_matches_scalar_reference(
            bytes in proptest::collection::vec(any::<u8>(), 0..400),
            w_cut in 0usize..2,
            uyvy in any::<bool>(),
            ch in 0usize..4,
        ) {
            let format = if uyvy { PixelFormat::Uyvy } else { PixelFormat::Yuyv };
            let channel = [Channel::Red, Channel::Redness, Channel::Luma, Channel::Cr][ch];
            // Even and odd widths (an odd width uses half of the last pair).
            let w = ((bytes.len() / 4) * 2).saturating_sub(w_cut);
            let mut fast = Vec::from_iter(core::iter::repeat_n(0u8, w));
            let mut slow = fast.clone();
            score_row(format, channel, &bytes, &mut fast).unwrap();
            score_yuv_scalar(&bytes[..format.row_bytes(w)], &mut slow, channel, format);
            prop_assert_eq!(fast, slow);
        }
    }

    /// Every (U, V) pair through the block path (SSE2 on x86-64, the
    /// portable blocks elsewhere) against the pair-at-a-time reference, in
    /// both byte orders: the chroma arithmetic has no untested corner.
    /// The 16-bit form of Cr in the portable path is checked directly too,
    /// as on x86-64 the SSE2 path takes luma and redness.
    #[test]
    fn yuv_block_path_matches_reference_for_every_chroma_pair() {
        for format in [PixelFormat::Yuyv, PixelFormat::Uyvy] {
            let [y0, u, y1, v] = yuv_offsets(format);
            for channel in [Channel::Red, Channel::Redness, Channel::Luma, Channel::Cr] {
                // 16 pairs (one 32-pixel block) per row, 4096 rows.
                let mut src = [0u8; 64];
                for row in 0..4096u32 {
                    for k in 0..16u32 {
                        let uv = row * 16 + k;
                        let p = &mut src[4 * k as usize..4 * k as usize + 4];
                        p[u] = (uv >> 8) as u8;
                        p[v] = uv as u8;
                        p[y0] = (uv * 7) as u8;
                        p[y1] = (uv * 13 + 5) as u8;
                    }
                    let (mut fast, mut slow) = ([0u8; 32], [0u8; 32]);
                    score_row(format, channel, &src, &mut fast).unwrap();
                    score_yuv_scalar(&src, &mut slow, channel, format);
                    assert_eq!(fast, slow, "{format:?} {channel:?} row {row}");
                }
            }
        }
        for u in 0..=255u8 {
            assert_eq!(yuv_cr16(u), yuv_cr(u), "v={u}");
        }
    }

    /// Every (Y, V) pair, at a few U, through score_row against the
    /// reference: the redness knee depends on luma and V per pixel.
    #[test]
    fn yuv_redness_knee_matches_reference_for_every_luma_and_chroma() {
        for format in [PixelFormat::Yuyv, PixelFormat::Uyvy] {
            let [y0, u, y1, v] = yuv_offsets(format);
            for uu in [0u8, 60, 128, 200, 255] {
                let mut src = [0u8; 64];
                for row in 0..4096u32 {
                    for k in 0..16u32 {
                        let yv = row * 16 + k;
                        let p = &mut src[4 * k as usize..4 * k as usize + 4];
                        p[u] = uu;
                        p[v] = (yv >> 8) as u8;
                        p[y0] = yv as u8;
                        p[y1] = 255 - yv as u8;
                    }
                    let (mut fast, mut slow) = ([0u8; 32], [0u8; 32]);
                    score_row(format, Channel::Redness, &src, &mut fast).unwrap();
                    score_yuv_scalar(&src, &mut slow, Channel::Redness, format);
                    assert_eq!(fast, slow, "{format:?} u {uu} row {row}");
                }
            }
        }
    }

    /// RGB24/BGR24 red and redness over many 16-pixel blocks of every byte
    /// value in every position (the SSE2 de-interleave on x86-64).
    #[test]
    fn rgb_block_path_matches_reference_for_every_byte_position() {
        let mut src = [0u8; 48 * 4 + 7];
        for seed in 0..=255u32 {
            for (i, b) in src.iter_mut().enumerate() {
                *b = (seed.wrapping_mul(31).wrapping_add(i as u32 * 97) ^ (i as u32 >> 2)) as u8;
            }
            let w = src.len() / 3;
            for format in [PixelFormat::Rgb24, PixelFormat::Bgr24] {
                for channel in [Channel::Red, Channel::Redness, Channel::Luma] {
                    let mut fast = std::vec![0u8; w];
                    let mut slow = fast.clone();
                    score_row(format, channel, &src, &mut fast).unwrap();
                    reference(format, channel, &src, &mut slow);
                    assert_eq!(fast, slow, "{format:?} {channel:?} seed {seed}");
                }
            }
        }
    }

    #[test]
    fn cr_is_zero_for_grey() {
        let mut out = [9u8; 2];
        score_row(
            PixelFormat::Yuyv,
            Channel::Cr,
            &[100, 128, 100, 128],
            &mut out,
        )
        .unwrap();
        assert_eq!(out, [0, 0]);
        score_row(
            PixelFormat::Yuyv,
            Channel::Cr,
            &[100, 128, 100, 200],
            &mut out,
        )
        .unwrap();
        assert_eq!(out, [144, 144]);
    }
}
