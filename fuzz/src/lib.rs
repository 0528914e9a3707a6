//! Shared pieces of the laserline fuzz targets: a byte reader for the
//! hand-encoded inputs (so seed files can be written by hand), an
//! independent scorer and line-profile reference, and the comparison of the
//! kernel's blobs with the reference labeller's.
//!
//! Inputs are read one byte at a time through `arbitrary::Unstructured`
//! (`u8` consumes exactly one byte from the front, zero once the data is
//! exhausted), so every field of a seed is at a known offset: see
//! `corpus/README.md`.

use arbitrary::Unstructured;
use laserline_kernel::{Blob, Channel, PixelFormat};
use laserline_tests::reference::{self, RefBlob};

/// One-byte-at-a-time reader over the fuzz input.
pub struct Bytes<'a>(pub Unstructured<'a>);

impl<'a> Bytes<'a> {
    /// Reads `data` from the start.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes(Unstructured::new(data))
    }
    /// The next byte, 0 when the input is exhausted.
    pub fn u8(&mut self) -> u8 {
        self.0.arbitrary::<u8>().unwrap_or(0)
    }
    /// Two bytes, little endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    /// Everything not read yet.
    pub fn rest(self) -> &'a [u8] {
        self.0.take_rest()
    }
}

/// Every pixel format the kernel scores, indexed by a byte.
pub const FORMATS: [PixelFormat; 7] = [
    PixelFormat::Gray8,
    PixelFormat::Rgb24,
    PixelFormat::Bgr24,
    PixelFormat::Rgba32,
    PixelFormat::Bgra32,
    PixelFormat::Yuyv,
    PixelFormat::Uyvy,
];

/// Every channel, indexed by a byte.
pub const CHANNELS: [Channel; 4] = [Channel::Red, Channel::Redness, Channel::Luma, Channel::Cr];

/// Whether `channel` can be computed from `format`, from DESIGN.md §3 (not
/// from the kernel's own table).
pub fn supports(format: PixelFormat, channel: Channel) -> bool {
    let yuv = matches!(format, PixelFormat::Yuyv | PixelFormat::Uyvy);
    let colour = !matches!(format, PixelFormat::Gray8);
    match channel {
        Channel::Luma => true,
        Channel::Red | Channel::Redness => colour,
        Channel::Cr => yuv,
        _ => false,
    }
}

/// Bytes of one row of `width` pixels (packed 4:2:2 rounds up to a pair).
pub fn row_bytes(format: PixelFormat, width: usize) -> usize {
    match format {
        PixelFormat::Gray8 => width,
        PixelFormat::Rgb24 | PixelFormat::Bgr24 => 3 * width,
        PixelFormat::Rgba32 | PixelFormat::Bgra32 => 4 * width,
        PixelFormat::Yuyv | PixelFormat::Uyvy => 4 * width.div_ceil(2),
        _ => usize::MAX,
    }
}

fn clamp(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// The score of every pixel of a row, written from the formulas in the
/// `pixel` module's documentation, one pixel at a time. `None` for a format
/// this reference does not know (a newer kernel format: compare nothing).
pub fn score_row(
    format: PixelFormat,
    channel: Channel,
    row: &[u8],
    width: usize,
) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(width);
    for x in 0..width {
        let s = match format {
            PixelFormat::Gray8 => row[x],
            PixelFormat::Rgb24 | PixelFormat::Bgr24 | PixelFormat::Rgba32 | PixelFormat::Bgra32 => {
                let n = if matches!(format, PixelFormat::Rgb24 | PixelFormat::Bgr24) {
                    3
                } else {
                    4
                };
                let p = &row[x * n..x * n + 3];
                let (r, g, b) = if matches!(format, PixelFormat::Rgb24 | PixelFormat::Rgba32) {
                    (p[0], p[1], p[2])
                } else {
                    (p[2], p[1], p[0])
                };
                match channel {
                    Channel::Red => r,
                    // Above the knee at 192 a clipped (white) pixel scores
                    // 2·(R − 192) at least.
                    Channel::Redness => r.saturating_sub(g.max(b)).max(clamp(2 * (r as i32 - 192))),
                    Channel::Luma => ((77 * r as u32 + 150 * g as u32 + 29 * b as u32) >> 8) as u8,
                    _ => return None,
                }
            }
            PixelFormat::Yuyv | PixelFormat::Uyvy => {
                let q = &row[(x / 2) * 4..(x / 2) * 4 + 4];
                let (y0, u, y1, v) = if format == PixelFormat::Yuyv {
                    (q[0], q[1], q[2], q[3])
                } else {
                    (q[1], q[0], q[3], q[2])
                };
                let y = if x % 2 == 0 { y0 } else { y1 };
                let (u, v) = (u as i32 - 128, v as i32 - 128);
                match channel {
                    Channel::Luma => y,
                    Channel::Cr => clamp(2 * v),
                    // BT.601 in 1/32 units: R−G = 0.344U' + 2.116V', R−B = 1.402V' − 1.772U'.
                    Channel::Redness => {
                        let red = clamp(y as i32 + ((45 * v) >> 5)) as i32;
                        clamp((11 * u + 68 * v).min(45 * v - 57 * u) >> 5)
                            .max(clamp(2 * (red - 192)))
                    }
                    Channel::Red => clamp(y as i32 + ((45 * v) >> 5)),
                    _ => return None,
                }
            }
            _ => return None,
        };
        out.push(s);
    }
    Some(out)
}

/// A blob as a comparable tuple: area, left, top, width, height, and the
/// exact bits of the centroid.
pub type BlobKey = (u32, u32, u32, u32, u32, u64, u64);

/// The kernel's blob as a [`BlobKey`].
pub fn key_of(b: &Blob) -> BlobKey {
    (
        b.area,
        b.left as u32,
        b.top as u32,
        b.width() as u32,
        b.height() as u32,
        b.cx().to_bits(),
        b.cy().to_bits(),
    )
}

/// The reference blob as a [`BlobKey`].
pub fn key_of_ref(b: &RefBlob) -> BlobKey {
    (
        b.area,
        b.left,
        b.top,
        b.width,
        b.height,
        b.cx.to_bits(),
        b.cy.to_bits(),
    )
}

/// Sorted keys of the kernel's blobs.
pub fn kernel_keys(blobs: &[Blob]) -> Vec<BlobKey> {
    let mut v: Vec<_> = blobs.iter().map(key_of).collect();
    v.sort_unstable();
    v
}

/// The reference labelling of `mask` (`width × rows`, first row `y0`): all
/// blobs as sorted keys.
pub fn reference_keys(
    mask: &[bool],
    width: usize,
    rows: usize,
    eight: bool,
    y0: u32,
) -> Vec<BlobKey> {
    let mut v: Vec<_> = reference::label(mask, width, rows, eight, y0)
        .iter()
        .map(key_of_ref)
        .collect();
    v.sort_unstable();
    v
}

/// Number of runs of `true` in a row of the mask.
pub fn runs_in(row: &[bool]) -> usize {
    row.iter()
        .enumerate()
        .filter(|&(i, &m)| m && (i == 0 || !row[i - 1]))
        .count()
}

/// The line profile of one column as DESIGN.md §3 and the `line` module
/// describe it: the vertical segment of laser pixels (bridging up to `gap`
/// rows) with the highest score, then the largest total excess score (the
/// first one on ties), its weighted centroid row, total and thickness.
pub fn reference_column(
    scores: &[u8],
    threshold: u8,
    top: u16,
    gap: u16,
) -> Option<(f32, u64, u16)> {
    // u64: the sums of a tall stripe do not fit 32 bits. A segment goes on
    // across at most `gap` rows without laser; its thickness is the span
    // from its first to its last laser row. The kept segment is the one
    // with the highest score, then the largest total (the first on ties).
    let mut segs: Vec<(u8, u64, u64, u16)> = Vec::new(); // peak, Σw, Σw·dy, rows
    let (mut w, mut wy, mut peak) = (0u64, 0u64, 0u8);
    let mut open: Option<(usize, usize)> = None; // (first, last) laser row
    for (dy, &s) in scores.iter().enumerate() {
        if s <= threshold {
            continue;
        }
        if let Some((first, last)) = open {
            if dy - last > gap as usize + 1 {
                segs.push((peak, w, wy, (last - first + 1) as u16));
                (w, wy, peak) = (0, 0, 0);
                open = None;
            }
        }
        let first = open.map_or(dy, |(f, _)| f);
        open = Some((first, dy));
        let e = (s - threshold) as u64;
        w += e;
        wy += e * dy as u64;
        peak = peak.max(s);
    }
    if let Some((first, last)) = open {
        segs.push((peak, w, wy, (last - first + 1) as u16));
    }
    let mut best: Option<(u8, u64, u64, u16)> = None;
    for s in segs {
        if best.is_none_or(|b| s.0 > b.0 || (s.0 == b.0 && s.1 > b.1)) {
            best = Some(s);
        }
    }
    let (_, best_w, best_wy, best_rows) = best?;
    let rel = if best_w == 0 {
        0.0
    } else {
        best_wy as f32 / best_w as f32
    };
    Some((top as f32 + rel, best_w, best_rows))
}

/// A column's peak as `LineProfile::peak` describes it: the highest score
/// (none when it is 0) and the first row with it, when that row is within
/// 254 rows of the top.
pub fn reference_peak(scores: &[u8], top: u16) -> Option<(u16, u8)> {
    let max = *scores.iter().max()?;
    let first = scores.iter().position(|&v| v == max)?;
    (max > 0 && first < 254).then_some((top + first as u16, max))
}
