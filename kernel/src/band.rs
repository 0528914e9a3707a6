//! Finding the laser's row band from the frames themselves (`--stripe auto`).
//!
//! The stripe should hold every row the line can take: the floor line and
//! the nearer rows it jumps to on obstacles. [`BandFinder`] looks at whole
//! frames (a one-off cost at start-up, not the per-frame path): for every
//! second column ([`column_step`]) it finds the row of the strongest score,
//! and keeps it only when it is a *thin* bright peak — brighter by a margin
//! than the pixels a few rows above and below ([`thin_rows`]), and when the
//! neighbouring sampled column peaks within three rows of it. A red box in
//! ambient light is red over many rows and fails the first test; a noise
//! spike fails the second. The rows of the kept peaks from all frames seen
//! form a histogram; the band is its 2nd..98th percentile, leaving out
//! peaks far from its quartiles (a red thing elsewhere in view:
//! [`FENCE_IQR`]), widened by a margin for obstacles and holes.
//!
//! Both tests measure angles, not pixels, in frames larger than 640×480:
//! the real drive's 85 frames scaled up to 1280×960 and 1640×1232 give
//! bands of rows 358–620 and 461–795 against 179–310 at their own size
//! (2 and 2.57 times), and one frame at 2592×1944 and 3280×2464 rows
//! 869–1249 and 1101–1581 against 214–309. With the tests in pixels, the
//! first two reached up to rows 179 and 186, and the last two found no
//! line and fell back to the whole height.

use crate::config::Span;
use crate::pixel::{self, Channel, PixelError, PixelFormat};

/// Rows above and below a peak that must be clearly darker, in a frame up
/// to 480 rows tall ([`thin_rows`]).
const THIN: usize = 6;
/// How much darker (score units) they must be.
const MARGIN: u8 = 24;

/// The rows above and below a peak that the thin-peak test scores in a
/// frame `height` rows tall: 6 up to 559 rows, 1/80 of the height from 560
/// (the same angle as 6 of 480). The line is as thick in the image as the
/// optics make it, and a sensor with more rows has more of them across it:
/// a 2–4 px line at 480 rows is 8–16 px at 1944 (a 5 MP camera at full
/// size), where 6 rows from its peak were still on the line and the real
/// drive's frames, scaled to that size, showed no line at all.
pub const fn thin_rows(height: u16) -> usize {
    let t = height as usize / 80;
    if t > THIN {
        t
    } else {
        THIN
    }
}

/// The columns the finder samples in a frame `width` columns wide: every
/// second one up to 959 columns, every 1/320 of the width from 960, so
/// that the continuity test compares columns the same angle apart at any
/// size (in frames scaled up from 640 columns, every second column saw the
/// same speck of floor texture as its neighbour and took it for a line).
pub const fn column_step(width: u16) -> usize {
    let s = width as usize / 320;
    if s > 2 {
        s
    } else {
        2
    }
}

/// Peak rows farther from the quartiles of all of them than this many times
/// the distance between the quartiles (and [`FENCE_MIN`]) are left out of
/// the band ([`BandFinder::band`]): a red thing far from the line that
/// passes both tests in a few columns of some frames, not the line. The
/// real drive's line lies in rows 245–280, and a red thing at the top of
/// its view (rows 0–20) passes in a few columns of a few frames. With the
/// drive's colours cooler (red × 0.8, blue × 1.2), at a gamma of 0.7 or
/// 1.6 times as bright, enough passed for the 2nd percentile to reach row
/// 0: every frame's stripe held the upper image too (rows 0–310), the
/// kernel took twice as long (397–497 µs a frame against about 200), and a
/// line point at row 0 read as an obstacle. With the fences the stripes
/// are rows 215–310, 178–310 and 217–309, and the drive's own 184–310
/// (179–310 before), its verdicts and gaps the same. 3, 4 and 6 times
/// (a rough numpy copy of the tests, every second frame) put the band's
/// top within 12 rows of each other on the drive; 6 keeps the most of the
/// line's own spread. The line on an obstacle lies within a few times the
/// floor line's spread of it; a line beyond that (an obstacle against the
/// lens) leaves the stripe and reads as a hole, which stops.
pub const FENCE_IQR: f32 = 6.0;

/// The least reach of the fences, as a fraction of the height: a single
/// frame's flat line has quartiles a row or two apart, and the line on a
/// box in it is tens of rows away.
pub const FENCE_MIN: f32 = 0.1;

/// Accumulates peak rows over frames of at most `W` columns and `H` rows.
pub struct BandFinder<const W: usize, const H: usize> {
    format: PixelFormat,
    channel: Channel,
    width: u16,
    height: u16,
    rows: [u32; H],
    peak: [u8; W],
    peak_row: [u16; W],
    scores: [u8; W],
    columns: u32,
    frames: u32,
}

/// Why no band could be found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BandError {
    /// The frame size is zero or beyond the finder's capacity.
    Size,
    /// A frame was shorter than its size needs.
    Pixel(PixelError),
    /// Too few columns showed a thin laser peak.
    NoLine,
}

impl core::fmt::Display for BandError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            BandError::Size => f.write_str("frame size beyond the band finder's capacity"),
            BandError::Pixel(e) => write!(f, "{e}"),
            BandError::NoLine => f.write_str("no thin laser line found in the frames"),
        }
    }
}

impl core::error::Error for BandError {}

impl<const W: usize, const H: usize> BandFinder<W, H> {
    /// A finder for `width × height` frames.
    pub fn new(
        width: u16,
        height: u16,
        format: PixelFormat,
        channel: Channel,
    ) -> Result<Self, BandError> {
        if width == 0 || height == 0 || width as usize > W || height as usize > H {
            return Err(BandError::Size);
        }
        if !format.supports(channel) {
            return Err(BandError::Pixel(PixelError::Unsupported));
        }
        Ok(BandFinder {
            format,
            channel,
            width,
            height,
            rows: [0; H],
            peak: [0; W],
            peak_row: [0; W],
            scores: [0; W],
            columns: 0,
            frames: 0,
        })
    }

    /// Adds one whole frame, `stride` bytes per row.
    pub fn add_frame(&mut self, frame: &[u8], stride: usize) -> Result<(), BandError> {
        let (w, h) = (self.width as usize, self.height as usize);
        let row_bytes = self.format.row_bytes(w);
        if stride < row_bytes || frame.len() < stride * (h - 1) + row_bytes {
            return Err(BandError::Pixel(PixelError::ShortRow {
                needed: stride * (h - 1) + row_bytes,
                got: frame.len(),
            }));
        }
        self.peak[..w].fill(0);
        self.peak_row[..w].fill(0);
        let step = column_step(self.width);
        for y in 0..h {
            let row = &frame[y * stride..];
            pixel::score_row(self.format, self.channel, row, &mut self.scores[..w])
                .map_err(BandError::Pixel)?;
            for x in (0..w).step_by(step) {
                if self.scores[x] > self.peak[x] {
                    self.peak[x] = self.scores[x];
                    self.peak_row[x] = y as u16;
                }
            }
        }
        // Thin-peak test: score the pixels `thin` rows above and below.
        let thin = thin_rows(self.height);
        for x in (0..w).step_by(step) {
            let (p, r) = (self.peak[x], self.peak_row[x] as usize);
            let mut side = 0u8;
            for yy in [r.checked_sub(thin), Some(r + thin).filter(|&v| v < h)]
                .into_iter()
                .flatten()
            {
                let px = &frame[yy * stride..];
                let mut one = [0u8; 2];
                // Score the pixel pair containing x (YUYV pairs share chroma).
                let x0 = x & !1;
                let n = (w - x0).min(2);
                let off = self.format.row_bytes(x0);
                pixel::score_row(self.format, self.channel, &px[off..], &mut one[..n])
                    .map_err(BandError::Pixel)?;
                side = side.max(one[x - x0]);
            }
            // `scores` is free now: reuse it as the per-column "thin" flag.
            self.scores[x] = (p >= side.saturating_add(MARGIN) && p > MARGIN) as u8;
        }
        // Continuity: a line's neighbour column peaks within 3 rows; a noise
        // spike's does not. (Not scaled with the height: at 1944 rows, with
        // every second column sampled, 12 rows let more texture through,
        // the band's top at row 122 against 338 with 3.)
        for x in (0..w).step_by(step) {
            if self.scores[x] == 0 {
                continue;
            }
            let r = self.peak_row[x];
            let near = |n: usize| self.scores[n] == 1 && self.peak_row[n].abs_diff(r) <= 3;
            let left = x >= step && near(x - step);
            let right = x + step < w && near(x + step);
            if left || right {
                self.rows[r as usize] += 1;
                self.columns += 1;
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Frames added so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The band: 2nd..98th percentile of the peak rows within the fences
    /// ([`FENCE_IQR`]), widened by `margin` (fraction of the height) on both
    /// sides.
    pub fn band(&self, margin: f32) -> Result<Span, BandError> {
        let step = column_step(self.width) as u32;
        let sampled = (self.width as u32).div_ceil(step) * self.frames.max(1);
        if self.columns * 5 < sampled {
            return Err(BandError::NoLine);
        }
        let h = self.height as usize;
        let rows = &self.rows[..h];
        // The row at quantile `f` of the peaks in `rows[from..to]`.
        let q = |f: f32, from: usize, to: usize| -> usize {
            let n: u32 = rows[from..to].iter().sum();
            let want = libm::ceilf(f * n as f32).max(1.0) as u32;
            let mut acc = 0u32;
            for (i, &c) in rows.iter().enumerate().take(to).skip(from) {
                acc += c;
                if acc >= want {
                    return i;
                }
            }
            to.saturating_sub(1)
        };
        // The fences: the quartiles moved out by FENCE_IQR times their
        // distance, and by at least FENCE_MIN of the height.
        let (q1, q3) = (q(0.25, 0, h), q(0.75, 0, h));
        let reach = ((FENCE_IQR * (q3 - q1) as f32) as usize)
            .max(libm::ceilf(FENCE_MIN * h as f32) as usize);
        let (from, to) = (
            q1.saturating_sub(reach),
            q3.saturating_add(reach + 1).min(h),
        );
        let (lo, hi) = (q(0.02, from, to), q(0.98, from, to));
        let m = libm::ceilf(margin.max(0.0) * self.height as f32) as usize;
        let top = lo.saturating_sub(m);
        // An infinite margin saturates to the whole frame (no overflow).
        let bottom = hi.saturating_add(1).saturating_add(m).min(h);
        Ok(Span::new(top as u16, bottom as u16))
    }
}

/// The stripe around a calibrated floor line, as `laserline calibrate
/// stripe` prints it: the 2nd..98th percentile of `sorted` (the floor's
/// row in each column where it was seen, ascending), widened by `margin`
/// (fraction of `height`) on both sides, at least one row. `None` when
/// `sorted` is empty.
pub fn stripe_around(sorted: &[f32], height: u16, margin: f64) -> Option<Span> {
    let last = sorted.len().checked_sub(1)?;
    let q = |f: f64| sorted[(libm::round(last as f64 * f) as usize).min(last)] as f64;
    let (h, m) = (height as f64, margin * height as f64);
    let top = libm::floor(q(0.02) - m).max(0.0) as u16;
    let bottom = libm::ceil(q(0.98) + 1.0 + m).min(h) as u16;
    Some(Span::new(top, bottom.max(top + 1).min(height)))
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    /// Pixel (x, y) of an RGB24 frame `w` pixels wide.
    fn put(f: &mut [u8], w: usize, x: usize, y: usize, rgb: [u8; 3]) {
        f[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&rgb);
    }

    #[test]
    fn stripe_around_takes_the_percentiles_and_the_margin() {
        // 101 rows 200..=300: the 2nd and 98th percentiles are 202 and 298;
        // 5 % of 480 is 24 rows either side.
        let rows: std::vec::Vec<f32> = (200..=300).map(|r| r as f32).collect();
        let s = stripe_around(&rows, 480, 0.05).unwrap();
        assert_eq!((s.start, s.end), (178, 323));
        // Clipped to the frame, at least one row, none without rows.
        let s = stripe_around(&[5.0, 470.0], 480, 0.5).unwrap();
        assert_eq!((s.start, s.end), (0, 480));
        let s = stripe_around(&[479.5], 480, 0.0).unwrap();
        assert_eq!((s.start, s.end), (479, 480));
        assert_eq!(stripe_around(&[], 480, 0.05), None);
    }

    #[test]
    fn finds_a_thin_line_and_ignores_a_red_box() {
        const W: usize = 64;
        const H: usize = 48;
        let mut f = std::vec![10u8; W * H * 3];
        let mut set = |x: usize, y: usize, rgb: [u8; 3]| put(&mut f, W, x, y, rgb);
        for x in 0..W {
            set(x, 30 + x / 32, [220, 40, 40]); // the laser, two rows of tilt
        }
        for y in 2..20 {
            for x in 0..20 {
                set(x, y, [250, 30, 30]); // a red box: red over many rows
            }
        }
        let mut b: BandFinder<W, H> =
            BandFinder::new(W as u16, H as u16, PixelFormat::Rgb24, Channel::Redness).unwrap();
        b.add_frame(&f, W * 3).unwrap();
        let band = b.band(0.0).unwrap();
        assert_eq!(band, Span::new(30, 32), "{band:?}");
        assert_eq!(b.band(0.1).unwrap(), Span::new(25, 37));
        // Found by the frame_bytes fuzz target: `hi + 1 + m` overflowed.
        assert_eq!(b.band(f32::INFINITY).unwrap(), Span::new(0, H as u16));
        assert_eq!(b.band(f32::MAX).unwrap(), Span::new(0, H as u16));
    }

    /// A thin red thing far from the line, in a few columns of one frame
    /// of four, passes both tests there; the band leaves it out, but keeps
    /// the line where a box brought it nearer.
    #[test]
    fn a_red_thing_far_from_the_line_does_not_widen_the_band() {
        const W: usize = 64;
        const H: usize = 240;
        let mut b: BandFinder<W, H> =
            BandFinder::new(W as u16, H as u16, PixelFormat::Rgb24, Channel::Redness).unwrap();
        for k in 0..4 {
            let mut f = std::vec![10u8; W * H * 3];
            for x in 0..W {
                // The laser at row 150; in the last frame a box over the
                // right 24 columns brings it 15 rows nearer.
                let y = if k == 3 && x >= 40 { 135 } else { 150 };
                put(&mut f, W, x, y, [220, 40, 40]);
            }
            if k == 0 {
                for x in 0..12 {
                    put(&mut f, W, x, 5, [250, 30, 30]); // a red strip, one row
                }
            }
            b.add_frame(&f, W * 3).unwrap();
        }
        // Of 128 sampled peaks, 6 (4.7 %) at row 5: without the fences the
        // 2nd percentile, the band then rows 5..151.
        assert_eq!(b.band(0.0).unwrap(), Span::new(135, 151));
    }

    proptest::proptest! {
        /// However far from the line a red strip lies, in up to a tenth
        /// of the columns of one frame of `frames`, the band holds the
        /// line's rows, and not the strip's when it is far from them: the
        /// strip does not decide where the stripe is.
        #[test]
        fn a_band_holds_the_line_wherever_a_small_red_thing_is(
            line in 8usize..110,
            tilt in 0usize..4,
            strip in 0usize..120,
            from in 0usize..54,
            len in 1usize..7,
            frames in 1u32..4,
        ) {
            const W: usize = 64;
            const H: usize = 120;
            let mut b: BandFinder<W, H> =
                BandFinder::new(W as u16, H as u16, PixelFormat::Rgb24, Channel::Redness)
                    .unwrap();
            let row = |x: usize| (line + x * tilt / W).min(H - 1);
            for k in 0..frames {
                let mut f = std::vec![10u8; W * H * 3];
                for x in 0..W {
                    put(&mut f, W, x, row(x), [220, 40, 40]);
                }
                if k == 0 {
                    for x in from..from + len {
                        put(&mut f, W, x, strip, [250, 30, 30]);
                    }
                }
                b.add_frame(&f, W * 3).unwrap();
            }
            let band = b.band(0.0).unwrap();
            let held = |r: usize| (band.start as usize..band.end as usize).contains(&r);
            for x in 0..W {
                proptest::prop_assert!(
                    held(row(x)),
                    "{band:?} misses the line's row {} at column {x}", row(x)
                );
            }
            // Beyond the fences' least reach (12 rows at 120) and the
            // line's tilt, the strip is left out.
            let far = strip + 20 < line || strip > line + tilt + 20;
            proptest::prop_assert!(!far || !held(strip), "{band:?} holds the strip at {strip}");
        }
    }

    /// A 5 MP frame (1944 rows) sees the same line 14 rows thick: found,
    /// where a fixed 6 rows from its peak were still on it. A red surface
    /// 60 rows tall is still not a line.
    #[test]
    fn finds_a_thick_line_in_a_tall_frame() {
        const W: usize = 64;
        const H: usize = 1944;
        assert_eq!(
            (thin_rows(240), thin_rows(480), thin_rows(H as u16)),
            (6, 6, 24)
        );
        let mut f = std::vec![10u8; W * H * 3];
        let mut set = |x: usize, y: usize, rgb: [u8; 3]| put(&mut f, W, x, y, rgb);
        for x in 0..W {
            for dy in 0..14 {
                // A broad profile: 6 rows from its peak it is within the
                // margin of it.
                let level = 220 - 3 * (dy as i32 - 7).unsigned_abs() as u8;
                set(x, 1200 + x / 16 + dy, [level, 40, 40]);
            }
        }
        for y in 300..360 {
            for x in 0..W / 2 {
                set(x, y, [250, 30, 30]);
            }
        }
        let mut b: BandFinder<W, H> =
            BandFinder::new(W as u16, H as u16, PixelFormat::Rgb24, Channel::Redness).unwrap();
        b.add_frame(&f, W * 3).unwrap();
        let band = b.band(0.0).unwrap();
        assert!(band.start >= 1200 && band.end <= 1200 + 4 + 14, "{band:?}");
    }

    /// Specks of texture 3 columns wide, brighter than the line, in a
    /// 1280-column frame: two columns apart the same speck peaks in both,
    /// so sampling every second column took them for a line and the band
    /// reached up to them; four apart (1/320 of the width) they are specks.
    #[test]
    fn specks_a_few_columns_wide_are_not_a_line_in_a_wide_frame() {
        const W: usize = 1280;
        const H: usize = 960;
        assert_eq!(
            (column_step(640), column_step(1280), column_step(1640)),
            (2, 4, 5)
        );
        let mut f = std::vec![10u8; W * H * 3];
        let mut set = |x: usize, y: usize, rgb: [u8; 3]| put(&mut f, W, x, y, rgb);
        for x in 0..W {
            for dy in 0..3 {
                set(x, 700 + dy, [220, 40, 40]);
            }
        }
        // A speck every 16 columns (a fifth of the sampled columns see
        // one), at rows 100..300.
        for k in 0..W / 16 {
            let (x0, y0) = (16 * k, 100 + (k * 37) % 200);
            for x in x0..x0 + 3 {
                for y in y0..y0 + 3 {
                    set(x, y, [250, 30, 30]);
                }
            }
        }
        let mut b: BandFinder<W, H> =
            BandFinder::new(W as u16, H as u16, PixelFormat::Rgb24, Channel::Redness).unwrap();
        b.add_frame(&f, W * 3).unwrap();
        // Every column peaks on the line's first row (its rows are equal).
        assert_eq!(b.band(0.0).unwrap(), Span::new(700, 701));
    }

    #[test]
    fn no_line_is_an_error_not_a_band() {
        let f = [10u8; 16 * 16];
        let mut b: BandFinder<16, 16> =
            BandFinder::new(16, 16, PixelFormat::Gray8, Channel::Luma).unwrap();
        b.add_frame(&f, 16).unwrap();
        assert_eq!(b.band(0.05), Err(BandError::NoLine));
        assert!(b.add_frame(&f[..100], 16).is_err());
        assert!(BandFinder::<16, 16>::new(17, 16, PixelFormat::Gray8, Channel::Luma).is_err());
    }
}
