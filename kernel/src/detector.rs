//! The frame pipeline: rows in, blobs and line profile out.
//!
//! [`Detector`] owns every buffer of the pipeline (score row, runs, labeller,
//! profile, statistics) and checks each row once at the entry
//! ([`Detector::push_row`]); past that point nothing is checked again and
//! nothing can panic.

use crate::config::{Config, ConfigError, Threshold};
use crate::label::{Blob, LabelFlags, Labeler};
use crate::lanes::Lanes;
use crate::line::LineProfile;
use crate::pixel::{self, PixelError};
use crate::ridge;
use crate::runs::{self, Run};
use crate::smooth;
use crate::threshold::{self, AutoParams, Histogram};
use heapless::Vec;

/// What went wrong with a row or a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FrameError {
    /// The row's bytes do not fit the configured format and width.
    Pixel(PixelError),
    /// A stripe row came out of order (each stripe row exactly once, top to
    /// bottom).
    RowOrder {
        /// The row given.
        got: u16,
        /// The row expected next.
        expected: u16,
    },
    /// A frame buffer is shorter than `stride × height` demands.
    ShortFrame {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// `finish` was called before every stripe row was pushed.
    Incomplete {
        /// The row expected next.
        expected: u16,
    },
}

impl From<PixelError> for FrameError {
    fn from(e: PixelError) -> Self {
        FrameError::Pixel(e)
    }
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FrameError::Pixel(e) => write!(f, "{e}"),
            FrameError::RowOrder { got, expected } => {
                write!(f, "row {got} given, row {expected} expected next")
            }
            FrameError::ShortFrame { needed, got } => {
                write!(f, "frame has {got} bytes, {needed} needed")
            }
            FrameError::Incomplete { expected } => {
                write!(f, "frame ended before stripe row {expected}")
            }
        }
    }
}

impl core::error::Error for FrameError {}

/// Capacity events of one frame. Any of them makes the frame's result
/// untrustworthy, and the decision is `Stop`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrameFlags {
    /// A row had more runs than `R`; the extra runs were dropped.
    pub runs_overflow: bool,
    /// The labeller ran out of slots (`L`); a run was dropped.
    pub slots_overflow: bool,
    /// More blobs passed the filter than `B`; the extra were dropped.
    pub blobs_overflow: bool,
}

impl FrameFlags {
    /// True when anything overflowed.
    pub const fn overflow(&self) -> bool {
        self.runs_overflow || self.slots_overflow || self.blobs_overflow
    }

    fn with_label(mut self, l: LabelFlags) -> Self {
        self.slots_overflow |= l.slots_overflow;
        self.blobs_overflow |= l.blobs_overflow;
        self
    }
}

/// The numbers of one finished frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrameSummary {
    /// The threshold the frame was labelled with.
    pub threshold: u8,
    /// Stripe rows processed.
    pub rows: u16,
    /// Runs found.
    pub runs: u32,
    /// Blobs finished, before the area filter.
    pub blobs_total: u32,
    /// Blobs kept (passed the filter and fit the output).
    pub blobs_kept: u32,
    /// Blobs that passed the filter but did not fit.
    pub blobs_dropped: u32,
    /// Columns with a line point.
    pub line_columns: u16,
    /// Capacity events.
    pub flags: FrameFlags,
}

/// Start threshold for an automatic stream that was never primed.
const UNPRIMED_THRESHOLD: u8 = 64;

/// The whole per-frame pipeline for frames up to `W` pixels wide.
///
/// * `W` — max width; `R` — runs per row (⌈W/2⌉ never overflows);
/// * `L` — labeller slots (`2R` never overflows); `B` — blobs kept per frame;
/// * `RING` — rows of scores kept for the ridge score: a ridge distance `d`
///   needs `2d + 1` ([`ridge::ring_rows`]); the default, 31, serves every
///   `d` up to [`ridge::MAX_DISTANCE`]. A configuration whose ridge needs
///   more is a [`ConfigError::RidgeRing`]. At least 1 (with `ridge = 0`
///   the one row holds the laser-off scores).
///
/// See the crate documentation for a worked example and the memory figures.
pub struct Detector<
    const W: usize,
    const R: usize,
    const L: usize,
    const B: usize,
    const RING: usize = { ridge::RING },
> {
    config: Config,
    auto: AutoParams,
    labeler: Labeler<R, L, B>,
    profile: LineProfile<W>,
    /// The row being emitted; with a ridge, first the laser-off scores.
    scores: Lanes<W>,
    /// The last `2·ridge + 1` rows of scores, by `(y − top) % RING`;
    /// without a ridge, row 0 holds the laser-off scores.
    ring: [Lanes<W>; RING],
    runs: Vec<Run, R>,
    hist: Histogram,
    threshold: u8,
    /// Threshold for the next frame, from this one's statistics.
    next_auto: Option<u8>,
    next_row: u16,
    in_frame: bool,
    flags: FrameFlags,
}

impl<const W: usize, const R: usize, const L: usize, const B: usize, const RING: usize>
    Detector<W, R, L, B, RING>
{
    /// A detector for frames described by `config`.
    pub fn new(config: Config) -> Result<Self, ConfigError> {
        const {
            assert!(W > 0 && W <= u16::MAX as usize, "W must be in 1..=65535");
            assert!(RING > 0, "RING must be at least 1");
        };
        config.validate(W)?;
        if ridge::ring_rows(config.ridge) > RING {
            return Err(ConfigError::RidgeRing {
                ridge: config.ridge,
                max: ((RING - 1) / 2).min(ridge::MAX_DISTANCE as usize) as u8,
            });
        }
        let mut d = Detector {
            config,
            auto: AutoParams::default(),
            labeler: Labeler::new(config.width, config.connectivity, config.area_filter()),
            profile: LineProfile::new(),
            scores: Lanes::ZERO,
            ring: [Lanes::ZERO; RING],
            runs: Vec::new(),
            hist: Histogram::new(),
            threshold: 0,
            next_auto: None,
            next_row: config.stripe.start,
            in_frame: false,
            flags: FrameFlags::default(),
        };
        d.threshold = d.start_threshold();
        Ok(d)
    }

    /// The configuration in force.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Tunes the automatic threshold rule.
    pub fn set_auto_params(&mut self, p: AutoParams) {
        self.auto = p;
    }

    fn start_threshold(&self) -> u8 {
        match self.config.threshold {
            Threshold::Fixed(t) => t,
            _ => self.next_auto.unwrap_or(UNPRIMED_THRESHOLD),
        }
    }

    fn width(&self) -> usize {
        self.config.width as usize
    }

    fn begin(&mut self) {
        self.threshold = self.start_threshold();
        self.labeler.reset();
        self.profile.reset(
            self.config.width,
            self.config.stripe.start,
            self.config.line_gap,
        );
        self.hist.clear();
        self.next_row = self.config.stripe.start;
        self.flags = FrameFlags::default();
        self.in_frame = true;
    }

    /// Primes the automatic threshold from a whole frame without labelling
    /// it: one extra pass over the stripe. Use it when frames are
    /// independent (files) or on the first frame of a stream. It takes the
    /// columns' peaks in the line profile: the last frame's profile is gone
    /// after it (its blobs stay).
    pub fn prime(&mut self, frame: &[u8], stride: usize) -> Result<(), FrameError> {
        self.check_frame(frame, stride)?;
        self.prime_inner(frame, None, stride)
    }

    fn prime_inner(
        &mut self,
        frame: &[u8],
        off: Option<&[u8]>,
        stride: usize,
    ) -> Result<(), FrameError> {
        self.hist.clear();
        let c = &self.config;
        self.profile.reset(c.width, c.stripe.start, c.line_gap);
        for y in self.config.stripe.start..self.config.stripe.end {
            let at = y as usize * stride;
            self.feed(y, &frame[at..], off.map(|o| &o[at..]), false)?;
        }
        self.flush(false);
        self.next_auto = Some(self.auto_from_stats());
        self.in_frame = false;
        Ok(())
    }

    /// Scores row `y` (channel, minus the ambient row, smoothed) and emits
    /// whatever row is complete now: `y` itself, or `y − ridge`.
    fn feed(
        &mut self,
        y: u16,
        row: &[u8],
        off: Option<&[u8]>,
        label: bool,
    ) -> Result<(), FrameError> {
        let w = self.width();
        let c = self.config;
        let d = c.ridge as u16;
        let top = c.stripe.start;
        // The laser-off scores go where nothing is kept: the ridge
        // overwrites `scores` later; without a ridge the ring is unused.
        let (dst, ambient) = if d == 0 {
            (&mut self.scores[..w], &mut self.ring[0][..w])
        } else {
            (
                &mut self.ring[(y - top) as usize % RING][..w],
                &mut self.scores[..w],
            )
        };
        if let Some(off) = off {
            pixel::score_row(c.format, c.channel, off, ambient)?;
        }
        pixel::score_row(c.format, c.channel, row, dst)?;
        if off.is_some() {
            pixel::subtract_ambient(dst, ambient);
        }
        if c.smooth > 1 {
            // A window of one is the identity; skipping the call saves its
            // set-up on every row (3 % of the plain pipeline's instructions).
            smooth::smooth_row(dst, c.smooth);
        }
        if d == 0 {
            self.emit(y, label);
        } else if y >= top + d {
            self.ridge_into_scores(y - d, true);
            self.emit(y - d, label);
        }
        Ok(())
    }

    /// Emits the rows still held in the ring at the end of the stripe.
    fn flush(&mut self, label: bool) {
        let d = self.config.ridge as u16;
        if d == 0 {
            return;
        }
        let (top, end) = (self.config.stripe.start, self.config.stripe.end);
        for yo in end.saturating_sub(d).max(top)..end {
            self.ridge_into_scores(yo, false);
            self.emit(yo, label);
        }
    }

    /// The ridge score of row `yo` into `self.scores`, from the ring; the row
    /// `d` below is there when `below`.
    fn ridge_into_scores(&mut self, yo: u16, below: bool) {
        let w = self.width();
        let d = self.config.ridge as u16;
        let top = self.config.stripe.start;
        let slot = |y: u16| (y - top) as usize % RING;
        let centre = &self.ring[slot(yo)][..w];
        let above = (yo >= top + d).then(|| &self.ring[slot(yo - d)][..w]);
        let below = below.then(|| &self.ring[slot(yo + d)][..w]);
        ridge::ridge_row(centre, above, below, &mut self.scores[..w]);
    }

    fn auto_from_stats(&self) -> u8 {
        let med_peak = threshold::median_of(self.profile.peaks());
        threshold::choose(&self.hist, med_peak, &self.auto)
    }

    fn check_frame(&self, frame: &[u8], stride: usize) -> Result<(), FrameError> {
        let row = self.config.format.row_bytes(self.width());
        if stride < row {
            return Err(PixelError::ShortRow {
                needed: row,
                got: stride,
            }
            .into());
        }
        let needed = stride * (self.config.stripe.end as usize - 1) + row;
        if frame.len() < needed {
            return Err(FrameError::ShortFrame {
                needed,
                got: frame.len(),
            });
        }
        Ok(())
    }

    /// Feeds row `y` of the frame. Rows outside the stripe are ignored
    /// (`Ok(false)`); stripe rows must come in order, each once. The first
    /// stripe row starts a new frame.
    pub fn push_row(&mut self, y: u16, row: &[u8]) -> Result<bool, FrameError> {
        self.push_row_inner(y, row, None)
    }

    /// As [`push_row`](Self::push_row), with the same row of a laser-off
    /// frame whose scores are subtracted first (ambient rejection).
    pub fn push_row_minus(&mut self, y: u16, row: &[u8], off: &[u8]) -> Result<bool, FrameError> {
        self.push_row_inner(y, row, Some(off))
    }

    fn push_row_inner(
        &mut self,
        y: u16,
        row: &[u8],
        off: Option<&[u8]>,
    ) -> Result<bool, FrameError> {
        if !self.config.stripe.contains(y) {
            return Ok(false);
        }
        if y == self.config.stripe.start {
            self.begin();
        } else if !self.in_frame || y != self.next_row {
            return Err(FrameError::RowOrder {
                got: y,
                expected: if self.in_frame {
                    self.next_row
                } else {
                    self.config.stripe.start
                },
            });
        }
        self.feed(y, row, off, true)?;
        self.next_row = y + 1;
        Ok(true)
    }

    /// Takes row `y`, now complete in `self.scores`: statistics for the
    /// automatic threshold, and with `label` the runs, labeller and profile.
    fn emit(&mut self, y: u16, label: bool) {
        let w = self.width();
        let scores = &self.scores[..w];
        let auto = matches!(self.config.threshold, Threshold::Auto);
        if !label {
            // Priming: every row counts.
            self.hist.add_row(scores);
            self.profile.push_peaks(y, scores);
            return;
        }
        if runs::extract(scores, self.threshold, &mut self.runs).is_err() {
            self.flags.runs_overflow = true;
        }
        // Statistics for the next frame's automatic threshold. Every row for
        // the peaks (the line is thin); for the histogram, a quarter of the
        // columns of every fourth row, the phase turning from one sampled
        // row to the next (`Histogram::add_quarter`).
        if auto {
            self.profile.push_peaks(y, scores);
            let dy = (y - self.config.stripe.start) as usize;
            if dy.is_multiple_of(4) {
                self.hist.add_quarter(scores, dy / 4);
            }
        }
        self.profile.push_row(y, scores, &self.runs, self.threshold);
        self.labeler.push_checked(y, &self.runs);
    }

    /// Ends the frame after its last stripe row and returns its numbers. The
    /// blobs and the profile stay readable until the next frame begins.
    pub fn finish(&mut self) -> Result<FrameSummary, FrameError> {
        if !self.in_frame || self.next_row != self.config.stripe.end {
            return Err(FrameError::Incomplete {
                expected: if self.in_frame {
                    self.next_row
                } else {
                    self.config.stripe.start
                },
            });
        }
        self.in_frame = false;
        self.flush(true);
        let kept = self.labeler.finish().len() as u32;
        self.profile.finish();
        self.flags = self.flags.with_label(self.labeler.flags());
        if matches!(self.config.threshold, Threshold::Auto) {
            self.next_auto = Some(self.auto_from_stats());
        }
        let line_columns = self.profile.line_columns();
        Ok(FrameSummary {
            threshold: self.threshold,
            rows: self.config.stripe.len(),
            runs: self.labeler.runs_total(),
            blobs_total: self.labeler.blobs_total(),
            blobs_kept: kept,
            blobs_dropped: self.labeler.blobs_dropped(),
            line_columns,
            flags: self.flags,
        })
    }

    /// Runs a whole frame held in memory: `stride` bytes per row, rows from
    /// the top of the frame. With `prime`, an automatic threshold is first
    /// chosen from this frame itself (independent frames); otherwise from the
    /// previous frame's statistics (a stream), priming only the first frame.
    pub fn process_frame(
        &mut self,
        frame: &[u8],
        stride: usize,
        prime: bool,
    ) -> Result<FrameSummary, FrameError> {
        self.process_inner(frame, stride, None, prime)
    }

    /// As [`process_frame`](Self::process_frame), subtracting a laser-off
    /// frame of the same layout.
    pub fn process_frame_minus(
        &mut self,
        frame: &[u8],
        off: &[u8],
        stride: usize,
        prime: bool,
    ) -> Result<FrameSummary, FrameError> {
        self.process_inner(frame, stride, Some(off), prime)
    }

    fn process_inner(
        &mut self,
        frame: &[u8],
        stride: usize,
        off: Option<&[u8]>,
        prime: bool,
    ) -> Result<FrameSummary, FrameError> {
        self.check_frame(frame, stride)?;
        if let Some(off) = off {
            self.check_frame(off, stride)?;
        }
        let auto = matches!(self.config.threshold, Threshold::Auto);
        if auto && off.is_none() && (prime || self.next_auto.is_none()) {
            self.prime(frame, stride)?;
        }
        if auto && off.is_some() && (prime || self.next_auto.is_none()) {
            self.prime_minus(frame, off.unwrap_or(frame), stride)?;
        }
        for y in self.config.stripe.start..self.config.stripe.end {
            let at = y as usize * stride;
            match off {
                Some(off) => self.push_row_minus(y, &frame[at..], &off[at..])?,
                None => self.push_row(y, &frame[at..])?,
            };
        }
        self.finish()
    }

    fn prime_minus(&mut self, frame: &[u8], off: &[u8], stride: usize) -> Result<(), FrameError> {
        self.prime_inner(frame, Some(off), stride)
    }

    /// The blobs of the last finished frame (after the area filter).
    pub fn blobs(&self) -> &[Blob] {
        self.labeler.blobs()
    }

    /// The line profile of the last finished frame.
    pub fn profile(&self) -> &LineProfile<W> {
        &self.profile
    }

    /// The threshold the current or last frame uses.
    pub fn threshold(&self) -> u8 {
        self.threshold
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Span;
    use crate::pixel::PixelFormat;

    type Small = Detector<16, 8, 16, 8>;

    fn gray_config(w: u16, h: u16) -> Config {
        let mut c = Config::new(w, h, PixelFormat::Gray8);
        c.stripe = Span::new(0, h);
        c.corridor = Span::new(0, w);
        c.threshold = Threshold::Fixed(100);
        c.min_area = 1;
        c
    }

    #[test]
    fn a_horizontal_line_is_one_blob_and_a_full_profile() {
        let (w, h) = (16u16, 8u16);
        let mut frame = [0u8; 128];
        frame[3 * 16..4 * 16].fill(200);
        let mut d = Small::new(gray_config(w, h)).unwrap();
        let s = d.process_frame(&frame, 16, false).unwrap();
        assert_eq!(s.blobs_kept, 1);
        assert_eq!(s.line_columns, 16);
        assert!(!s.flags.overflow());
        let b = d.blobs()[0];
        assert_eq!(
            (b.area, b.left, b.top, b.width(), b.height()),
            (16, 0, 3, 16, 1)
        );
        assert_eq!(d.profile().at(5).unwrap().row, 3.0);
    }

    #[test]
    fn rows_out_of_order_or_missing_are_errors() {
        let mut d = Small::new(gray_config(16, 8)).unwrap();
        let row = [0u8; 16];
        assert_eq!(
            d.push_row(1, &row),
            Err(FrameError::RowOrder {
                got: 1,
                expected: 0
            })
        );
        d.push_row(0, &row).unwrap();
        assert_eq!(
            d.push_row(2, &row),
            Err(FrameError::RowOrder {
                got: 2,
                expected: 1
            })
        );
        assert_eq!(d.finish(), Err(FrameError::Incomplete { expected: 1 }));
        assert!(matches!(
            d.push_row(1, &row[..3]),
            Err(FrameError::Pixel(_))
        ));
        assert!(matches!(
            d.process_frame(&[0; 100], 16, false),
            Err(FrameError::ShortFrame { .. })
        ));
    }

    /// The ring sized for the ridge: a smaller one is a configuration
    /// error naming the ridge, never a panic; `2d + 1` rows give the same
    /// results as the default 31.
    #[test]
    fn the_ring_must_hold_the_ridge() {
        let mut c = gray_config(16, 12);
        c.ridge = 3;
        assert_eq!(
            Detector::<16, 8, 16, 8, 6>::new(c).err(),
            Some(ConfigError::RidgeRing { ridge: 3, max: 2 })
        );
        assert_eq!(ConfigError::RidgeRing { ridge: 3, max: 2 }.field(), "ridge");
        let mut frame = [20u8; 16 * 12];
        frame[5 * 16..6 * 16].fill(200);
        frame[9 * 16..9 * 16 + 8].fill(120);
        let mut tight = Detector::<16, 8, 16, 8, 7>::new(c).unwrap();
        let mut wide = Small::new(c).unwrap();
        assert_eq!(
            tight.process_frame(&frame, 16, false),
            wide.process_frame(&frame, 16, false)
        );
        assert_eq!(tight.blobs(), wide.blobs());
        // Without a ridge one row suffices, laser-off frame included.
        c.ridge = 0;
        let off = [20u8; 16 * 12];
        let mut one = Detector::<16, 8, 16, 8, 1>::new(c).unwrap();
        let mut wide = Small::new(c).unwrap();
        assert_eq!(
            one.process_frame_minus(&frame, &off, 16, false),
            wide.process_frame_minus(&frame, &off, 16, false)
        );
        assert_eq!(one.blobs(), wide.blobs());
    }

    #[test]
    fn noise_overflows_runs_and_is_flagged() {
        let mut d: Detector<16, 2, 4, 8> = Detector::new(gray_config(16, 2)).unwrap();
        let mut frame = [0u8; 32];
        for (i, v) in frame.iter_mut().enumerate() {
            *v = if i % 2 == 0 { 255 } else { 0 };
        }
        let s = d.process_frame(&frame, 16, false).unwrap();
        assert!(s.flags.runs_overflow);
        assert!(s.flags.overflow());
    }

    /// The automatic threshold on the scores themselves (no ridge).
    #[test]
    fn auto_threshold_finds_a_line_on_a_bright_floor() {
        let (w, h) = (16u16, 8u16);
        let mut c = gray_config(w, h);
        c.threshold = Threshold::Auto;
        c.ridge = 0;
        let mut frame = [0u8; 128];
        for (i, v) in frame.iter_mut().enumerate() {
            *v = 120 + (i * 37 % 11) as u8;
        }
        frame[5 * 16..6 * 16].fill(230);
        let mut d = Small::new(c).unwrap();
        let s = d.process_frame(&frame, 16, true).unwrap();
        assert!(s.threshold > 130 && s.threshold < 230, "{}", s.threshold);
        assert_eq!(d.blobs().len(), 1);
        assert_eq!(d.blobs()[0].top, 5);
    }

    #[test]
    fn laser_off_frame_is_subtracted() {
        let mut frame = [0u8; 128];
        frame.fill(150); // bright ambient everywhere
        let off = frame;
        frame[2 * 16..3 * 16].fill(255);
        let mut c = gray_config(16, 8);
        c.ridge = 0; // the subtraction alone
        let mut d = Small::new(c).unwrap();
        // Without the reference the whole frame is laser: one big blob.
        d.process_frame(&frame, 16, false).unwrap();
        assert_eq!(d.blobs()[0].area, 128);
        // With it only the line is (255 - 150 = 105 > 100).
        let s = d.process_frame_minus(&frame, &off, 16, false).unwrap();
        assert_eq!(s.blobs_kept, 1);
        assert_eq!((d.blobs()[0].top, d.blobs()[0].area), (2, 16));
    }

    /// The ridge score: a bright surface is not laser, a thin line on it
    /// is, without any laser-off frame; and every row is emitted once, in
    /// order, `ridge` rows late or at `finish`.
    #[test]
    fn the_ridge_keeps_thin_lines_and_drops_surfaces() {
        let (w, h) = (16usize, 12usize);
        let mut frame = [20u8; 16 * 12];
        // A bright surface over rows 6.. in the left half, a line on row 3
        // across the right half and on row 9 across the surface.
        for y in 6..h {
            frame[y * w..y * w + 8].fill(200);
        }
        frame[3 * w + 8..4 * w].fill(180);
        frame[9 * w..9 * w + 8].fill(255);
        let mut c = gray_config(w as u16, h as u16);
        c.threshold = Threshold::Fixed(40);
        c.ridge = 2;
        let mut d = Small::new(c).unwrap();
        let s = d.process_frame(&frame, w, false).unwrap();
        let mut tops: heapless::Vec<(u16, u16, u32), 8> = d
            .blobs()
            .iter()
            .map(|b| (b.top, b.bottom, b.area))
            .collect();
        tops.sort_unstable();
        assert_eq!(tops[..], [(3, 3, 8), (9, 9, 8)], "{s:?}");
        assert_eq!(d.profile().at(2).unwrap().row, 9.0);
        assert_eq!(d.profile().at(12).unwrap().row, 3.0);
        // Without the ridge the surface is one big blob.
        c.ridge = 0;
        let mut d = Small::new(c).unwrap();
        d.process_frame(&frame, w, false).unwrap();
        assert!(d.blobs().iter().any(|b| b.area >= 6 * 8));
        // A stripe shorter than the ridge distance still emits every row.
        c.ridge = 15;
        c.stripe = Span::new(2, 5);
        let mut d = Small::new(c).unwrap();
        let s = d.process_frame(&frame, w, false).unwrap();
        assert_eq!(s.rows, 3);
        assert_eq!(d.profile().at(12).unwrap().row, 3.0);
    }

    proptest::proptest! {
        /// A frame held whole gives what the same rows pushed one by one
        /// give: any stripe, up to the frame's last row, rows padded past
        /// their bytes, with and without a laser-off frame and the ridge.
        #[test]
        fn a_whole_frame_equals_its_rows_pushed(
            bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 1200),
            off_bytes in proptest::collection::vec(0u8..60, 1200),
            top in 0u16..11, rows in 1u16..12, pad in 0usize..24,
            with_off: bool, ridge in 0u8..3, auto: bool,
        ) {
            let (w, h) = (24u16, 12u16);
            let stripe = Span::new(top, (top + rows).min(h));
            let mut c = Config::new(w, h, PixelFormat::Rgb24);
            c.stripe = stripe;
            c.corridor = Span::new(0, w);
            c.threshold = if auto { Threshold::Auto } else { Threshold::Fixed(40) };
            c.ridge = ridge;
            c.min_area = 1;
            let row = 3 * w as usize;
            let stride = row + pad;
            // The frame ends with the last row's bytes, as `check_frame`
            // allows: no padding after it.
            let len = stride * (h as usize - 1) + row;
            let (frame, off) = (&bytes[..len], &off_bytes[..len]);
            let mut whole = Detector::<24, 16, 32, 16, 8>::new(c).unwrap();
            let mut rows_ = Detector::<24, 16, 32, 16, 8>::new(c).unwrap();
            // Two frames, so that the second one's priming is its own.
            for frame in [frame, &bytes[bytes.len() - len..]] {
                let a = if with_off {
                    whole.process_frame_minus(frame, off, stride, true)
                } else {
                    whole.process_frame(frame, stride, true)
                }
                .unwrap();
                if with_off {
                    rows_.prime_minus(frame, off, stride).unwrap();
                } else {
                    rows_.prime(frame, stride).unwrap();
                }
                for y in stripe.start..stripe.end {
                    let at = y as usize * stride;
                    if with_off {
                        rows_.push_row_minus(y, &frame[at..], &off[at..]).unwrap();
                    } else {
                        rows_.push_row(y, &frame[at..]).unwrap();
                    }
                }
                let b = rows_.finish().unwrap();
                proptest::prop_assert_eq!(a, b);
                proptest::prop_assert_eq!(whole.blobs(), rows_.blobs());
            }
        }
    }
}
