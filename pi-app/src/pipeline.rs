//! One frame through the detector to a verdict and its JSON line, shared by
//! `replay` and `run` so both say exactly the same thing about a frame.
//!
//! Every detector option lives here once: the stripe (given, or found by
//! [`BandSearch`] for `--stripe auto`), the ambient reference
//! (`--laser-off`, or the dark frame of a strobed pair), the decision rule
//! (`steering` with hysteresis and `--nearer`, or the `thesis` baseline),
//! the range model and the blob list. The decisions themselves are the
//! kernel's.

use crate::frames::{self, Frame};
use crate::options::{self, DetectArgs};
use crate::ranges::Ranger;
use crate::report::{BlobJson, FrameLine, GapJson};
use anyhow::{anyhow, bail, Context, Result};
use laserline_kernel::band::BandFinder;
use laserline_kernel::decide::{self, Decision, Steering, Verdict};
use laserline_kernel::range::Ranging;
use laserline_kernel::{Detector, PixelFormat, Span};
use std::time::Instant;

/// The detector the app uses: up to 4096 columns, every capacity at its
/// worst case so that only a pathological frame can overflow.
pub type AppDetector = Detector<4096, 2048, 4096, 1024>;
/// The steering rule for the app's detector width.
pub type AppSteering = Steering<4096>;
/// The band finder for `--stripe auto`, as wide and tall as the detector.
pub type AppBandFinder = BandFinder<4096, 4096>;

/// A frame in memory, in one of the kernel's pixel formats. `data` may be a
/// driver buffer: only the stripe rows are read.
#[derive(Clone, Copy, Debug)]
pub struct FrameRef<'a> {
    pub data: &'a [u8],
    pub stride: usize,
    pub width: u32,
    pub height: u32,
    pub format: PixelFormat,
}

impl<'a> FrameRef<'a> {
    /// A decoded file's frame (packed rows).
    pub fn of(f: &'a Frame) -> FrameRef<'a> {
        FrameRef {
            data: &f.data,
            stride: f.stride(),
            width: f.width,
            height: f.height,
            format: f.format,
        }
    }
}

/// Everything known about one processed frame.
pub struct Outcome {
    pub line: FrameLine,
    /// The verdict, its decision being the one in force (the thesis rule's
    /// with `--rule thesis`).
    pub verdict: Verdict,
}

type Key = (u32, u32, PixelFormat);

/// The `--laser-off` frame, and a copy laid out at a stream's row stride
/// when that differs from the file's packed rows.
struct LaserOff {
    frame: Frame,
    at_stride: Option<(usize, Vec<u8>)>,
}

impl LaserOff {
    fn bytes(&mut self, stride: usize) -> &[u8] {
        let packed = self.frame.stride();
        if stride == packed {
            return &self.frame.data;
        }
        if self.at_stride.as_ref().map(|s| s.0) != Some(stride) {
            let h = self.frame.height as usize;
            let mut v = vec![0u8; stride * h];
            for y in 0..h {
                v[y * stride..y * stride + packed]
                    .copy_from_slice(&self.frame.data[y * packed..(y + 1) * packed]);
            }
            self.at_stride = Some((stride, v));
        }
        self.at_stride.as_ref().map(|s| &s.1[..]).unwrap_or(&[])
    }
}

/// A detector and a steering rule kept across the frames of a sequence.
pub struct Pipeline {
    args: DetectArgs,
    det: Option<(Box<AppDetector>, Key)>,
    /// The size of the frames so far.
    size: Option<(u32, u32)>,
    steering: Box<AppSteering>,
    band: Option<((u32, u32), Span)>,
    laser_off: Option<LaserOff>,
    ranger: Option<Ranger>,
    floor: Option<laserline::floor::Floor>,
    /// The last stripe widened for `--floor` that stderr was told of.
    widened: Option<Span>,
}

impl Pipeline {
    /// Checks the options and loads the files they name (`--laser-off`,
    /// `--range`).
    pub fn new(args: DetectArgs) -> Result<Pipeline> {
        args.validate()?;
        let laser_off = args
            .laser_off
            .as_deref()
            .map(frames::load)
            .transpose()
            .context("--laser-off")?
            .map(|frame| LaserOff {
                frame,
                at_stride: None,
            });
        let ranger = args.range.load()?;
        let floor = args
            .floor
            .as_deref()
            .map(laserline::floor::Floor::load)
            .transpose()?;
        let steering = Box::new(AppSteering::new(args.steering()));
        Ok(Pipeline {
            args,
            det: None,
            size: None,
            steering,
            band: None,
            laser_off,
            ranger,
            floor,
            widened: None,
        })
    }

    /// The options in force.
    pub fn args(&self) -> &DetectArgs {
        &self.args
    }

    /// Checks that the `--laser-off` frame (if any) fits frames of this
    /// size and format.
    pub fn check_laser_off(&self, (w, h, format): Key) -> Result<()> {
        let Some(o) = &self.laser_off else {
            return Ok(());
        };
        let of = &o.frame;
        if (of.width, of.height, of.format) != (w, h, format) {
            bail!(
                "{w}x{h} {format:?}, but the --laser-off frame is {}x{} {:?}",
                of.width,
                of.height,
                of.format
            );
        }
        Ok(())
    }

    /// Uses `band` as the stripe for frames of `size` (`--stripe auto`).
    /// The next frame rebuilds the detector.
    pub fn set_band(&mut self, size: (u32, u32), band: Span) {
        self.band = Some((size, band));
        self.det = None;
    }

    /// Forgets the hysteresis state: the next frame starts a new sequence
    /// (after the camera came back).
    pub fn new_sequence(&mut self) {
        self.steering.reset();
    }

    /// The detector of the last frame, for drawing it.
    pub fn detector(&self) -> Option<&AppDetector> {
        self.det.as_ref().map(|d| &*d.0)
    }

    /// Builds (or keeps) the detector for this frame's geometry. The
    /// stripe, corridor and range calibration are for one frame size: a
    /// frame of another size than the ones before it is an error, not a
    /// verdict on stale settings.
    pub fn prepare(
        &mut self,
        width: u32,
        height: u32,
        format: PixelFormat,
    ) -> Result<&AppDetector> {
        let key = (width, height, format);
        if self.det.as_ref().map(|d| d.1) != Some(key) {
            let band = self.band.filter(|b| b.0 == (width, height)).map(|b| b.1);
            let mut cfg = self.args.config(width, height, format, band)?;
            // With a calibrated floor, the stripe holds every row its band
            // lets the floor take: a tilt the band accepts must not move
            // the line out of view, where it would read as a hole.
            let floor_band = match &self.floor {
                Some(f) => {
                    let (band, need) = f.band(&self.args, &cfg)?;
                    if let Some(need) = need {
                        let s = cfg.stripe;
                        if need.start < s.start || need.end > s.end {
                            cfg.stripe = Span::new(s.start.min(need.start), s.end.max(need.end));
                            // Once per stripe: at the first frame, and again
                            // when `--stripe auto` has found its band.
                            if self.widened != Some(cfg.stripe) {
                                self.widened = Some(cfg.stripe);
                                eprintln!(
                                    "laserline: --floor: the floor may take rows {}..{}: stripe rows {}..{} widened to {}..{}",
                                    need.start, need.end, s.start, s.end, cfg.stripe.start, cfg.stripe.end
                                );
                            }
                        }
                    }
                    Some(band)
                }
                None => None,
            };
            let d = build(cfg)?;
            if let Some((w, h)) = self.size {
                if (w, h) != (width, height) {
                    bail!("frame is {width}x{height}, the frames before it are {w}x{h}");
                }
            }
            if self.size.is_none() {
                if let (Some(f), Some(band)) = (&self.floor, floor_band) {
                    if self.args.floor_tilt.is_some() {
                        eprintln!(
                            "laserline: --floor-tilt: the floor may move {:.1} rows in the middle, {:.1} at the ends",
                            band.middle, band.ends
                        );
                    }
                    if let Some(note) = f.set_on(&mut self.steering, &cfg, band)? {
                        eprintln!("laserline: {note}");
                    }
                }
            }
            self.size = Some((width, height));
            self.det = Some((d, key));
        }
        Ok(self.det.as_ref().map(|d| &*d.0).expect("just built"))
    }

    /// Runs one frame. `dark` is the laser-off frame of a strobed pair, at
    /// the frame's layout (only its stripe rows are read); without it the
    /// `--laser-off` frame, if any, is subtracted. `prime` derives the
    /// automatic threshold from this frame itself (independent frames); a
    /// stream passes `false` after its first frame and uses the previous
    /// frame's statistics.
    pub fn process(
        &mut self,
        name: &str,
        f: &FrameRef,
        dark: Option<&[u8]>,
        prime: bool,
    ) -> Result<Outcome> {
        self.prepare(f.width, f.height, f.format)?;
        let key = (f.width, f.height, f.format);
        if dark.is_none() {
            self.check_laser_off(key)?;
        }
        let off: Option<&[u8]> = match (dark, self.laser_off.as_mut()) {
            (Some(d), _) => Some(d),
            (None, Some(o)) => Some(o.bytes(f.stride)),
            (None, None) => None,
        };
        let Some((d, _)) = self.det.as_mut() else {
            unreachable!("prepared above")
        };
        let t0 = Instant::now();
        let summary = match off {
            Some(o) => d.process_frame_minus(f.data, o, f.stride, prime),
            None => d.process_frame(f.data, f.stride, prime),
        }
        .map_err(|e| anyhow!("{e}"))?;
        let kernel_us = t0.elapsed().as_secs_f64() * 1e6;
        let cfg = *d.config();
        let mut verdict = self.steering.decide(d.profile(), &summary, &cfg);
        if self.args.rule == "thesis" {
            verdict.decision = match summary.flags.overflow() {
                true => Decision::Stop,
                false => decide::thesis(d.blobs(), cfg.width).0,
            };
        }
        let ranges = self
            .ranger
            .as_ref()
            .map(|r| r.frame(d.profile(), cfg.height));
        let gap_distance = |row: Option<f32>| {
            let r = ranges.as_ref()?;
            r.model.distance(row?).map(|v| (v * 10.0).round() / 10.0)
        };
        let line = FrameLine {
            frame: name.to_string(),
            decision: verdict.decision.as_str(),
            reason: verdict.reason.as_str(),
            corridor_blocked: verdict.corridor_blocked,
            stripe: [cfg.stripe.start, cfg.stripe.end],
            corridor: [cfg.corridor.start, cfg.corridor.end],
            threshold: summary.threshold,
            line_coverage: verdict.line_coverage,
            floor_row: verdict
                .floor
                .map(|fl| [fl.row(0.0), fl.row(cfg.width as f32 - 1.0)]),
            gaps: verdict
                .gaps
                .iter()
                .map(|g| GapJson {
                    left: g.left,
                    right: g.right,
                    kind: g.kind.as_str(),
                    row: g.row,
                    distance_mm: gap_distance(g.row),
                })
                .collect(),
            ranges_mm: ranges.as_ref().map(|r| r.ranges_mm.clone()),
            scan: ranges.as_ref().and_then(|r| r.scan.clone()),
            blobs: self
                .args
                .blobs
                .then(|| d.blobs().iter().map(BlobJson::from).collect()),
            blob_count: summary.blobs_kept,
            runs: summary.runs,
            overflow: summary.flags.overflow(),
            kernel_us,
            ..FrameLine::default()
        };
        Ok(Outcome { line, verdict })
    }

    /// Σ laser score over the stripe: how much laser light a frame holds
    /// (strobe pairing). One extra scoring pass over the stripe rows.
    pub fn stripe_energy(&mut self, f: &FrameRef) -> Result<u64> {
        let cfg = *self.prepare(f.width, f.height, f.format)?.config();
        let w = cfg.width as usize;
        let mut scores = vec![0u8; w];
        let mut total = 0u64;
        for y in cfg.stripe.start..cfg.stripe.end {
            let row = f.data.get(y as usize * f.stride..).unwrap_or(&[]);
            laserline_kernel::pixel::score_row(cfg.format, cfg.channel, row, &mut scores)
                .map_err(|e| anyhow!("row {y}: {e}"))?;
            total += scores.iter().map(|&s| s as u64).sum::<u64>();
        }
        Ok(total)
    }

    /// The stripe rows `[top, bottom)` of the frame's configuration.
    pub fn stripe(&mut self, f: &FrameRef) -> Result<(u16, u16)> {
        let s = self.prepare(f.width, f.height, f.format)?.config().stripe;
        Ok((s.start, s.end))
    }
}

/// Builds the detector on a thread with a large stack: it is a few
/// megabytes by value (every buffer inline, no allocation in the kernel),
/// more than a test thread's or a small main thread's stack holds while
/// it is moved into its box.
fn build(cfg: laserline_kernel::Config) -> Result<Box<AppDetector>> {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || AppDetector::new(cfg).map(Box::new))
        .map_err(|e| anyhow!("cannot start the detector thread: {e}"))?
        .join()
        .map_err(|_| anyhow!("building the detector panicked"))?
        .map_err(|e| anyhow!("{e}"))
}

/// Frames looked at to find the band for `--stripe auto`.
pub const BAND_FRAMES: usize = 30;
/// Rows added above and below the band the line was seen in, as a fraction
/// of the height: room for the line to jump onto obstacles and into holes.
const BAND_MARGIN: f32 = 0.06;

/// `--stripe auto`: collects the first frames (of the first frame's size)
/// and asks the kernel's band finder where the line is.
pub struct BandSearch {
    channel: laserline_kernel::Channel,
    finder: Option<(Box<AppBandFinder>, (u32, u32))>,
    /// The finder could not be made for these frames: nothing more to do.
    given_up: bool,
}

impl BandSearch {
    pub fn new(args: &DetectArgs) -> Result<BandSearch> {
        Ok(BandSearch {
            channel: options::parse_channel(&args.channel)?,
            finder: None,
            given_up: false,
        })
    }

    /// Frames added so far.
    pub fn frames(&self) -> u32 {
        self.finder.as_ref().map_or(0, |f| f.0.frames())
    }

    /// Whether enough frames were seen (or the search gave up).
    pub fn done(&self) -> bool {
        self.given_up || self.frames() as usize >= BAND_FRAMES
    }

    /// Adds a frame; frames of another size than the first are skipped.
    /// A frame the finder cannot take is said on stderr, naming `name`.
    pub fn add(&mut self, f: &FrameRef, name: &str) {
        if self.given_up {
            return;
        }
        let size = (f.width, f.height);
        if self.finder.is_none() {
            let (w, h) = match (u16::try_from(f.width), u16::try_from(f.height)) {
                (Ok(w), Ok(h)) => (w, h),
                _ => (u16::MAX, u16::MAX), // rejected by the finder below
            };
            match AppBandFinder::new(w, h, f.format, self.channel) {
                Ok(b) => self.finder = Some((Box::new(b), size)),
                Err(e) => {
                    eprintln!("laserline: --stripe auto: {name}: {e}");
                    self.given_up = true;
                    return;
                }
            }
        }
        if let Some((b, s)) = self.finder.as_mut() {
            if *s == size {
                let _ = b.add_frame(f.data, f.stride);
            }
        }
    }

    /// The band found, for frames of the returned size. On failure it says
    /// why on stderr and the caller keeps the whole height.
    pub fn finish(&self) -> Option<((u32, u32), Span)> {
        let (f, size) = self.finder.as_ref()?;
        match f.band(BAND_MARGIN) {
            Ok(b) => Some((*size, b)),
            Err(e) => {
                eprintln!(
                    "laserline: --stripe auto: {e} in the first {} frames; using the whole height",
                    f.frames()
                );
                None
            }
        }
    }
}

/// Where the line is against a fixed stripe, from one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StripeCheck {
    /// The band finder saw no line in the frame (laser off, too faint).
    NoLine,
    /// At least half of the line's rows are inside the stripe.
    Holds,
    /// Less than half are: the stripe misses the line, and every verdict
    /// would be on the floor's texture. The line's rows (the band finder's
    /// band, no margin) and the stripe's.
    Misses { line: Span, stripe: Span },
}

/// Checks the fixed stripe `args` gives against the line in `f`. With
/// `--floor` the stripe is widened to every row the calibrated floor may
/// take (see [`Pipeline::prepare`]), which holds the line: `Holds`.
pub fn check_stripe(args: &DetectArgs, f: &FrameRef) -> StripeCheck {
    if args.floor.is_some() {
        return StripeCheck::Holds;
    }
    let band = || -> Option<(Span, Span)> {
        let (w, h) = (u16::try_from(f.width).ok()?, u16::try_from(f.height).ok()?);
        let stripe = args.config(f.width, f.height, f.format, None).ok()?.stripe;
        let channel = options::parse_channel(&args.channel).ok()?;
        let mut finder = Box::new(AppBandFinder::new(w, h, f.format, channel).ok()?);
        finder.add_frame(f.data, f.stride).ok()?;
        Some((finder.band(0.0).ok()?, stripe))
    };
    let Some((line, stripe)) = band() else {
        return StripeCheck::NoLine;
    };
    let inside = line
        .end
        .min(stripe.end)
        .saturating_sub(line.start.max(stripe.start));
    if 2 * inside < line.len() {
        StripeCheck::Misses { line, stripe }
    } else {
        StripeCheck::Holds
    }
}

/// What stderr says when the stripe misses the line in frame `name`.
pub fn stripe_hint(args: &DetectArgs, name: &str, height: u32, line: Span, stripe: Span) -> String {
    let h = height as f32;
    format!(
        "laserline: the laser line in {name} lies in rows {}..{} ({:.2}:{:.2} of the height), \
         outside the stripe --stripe {} (rows {}..{}); `--stripe auto` finds it, or \
         `laserline calibrate stripe` on clear-floor frames prints the stripe to use",
        line.start,
        line.end,
        line.start as f32 / h,
        line.end as f32 / h,
        args.stripe,
        stripe.start,
        stripe.end
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(extra: &[&str]) -> DetectArgs {
        let mut v = vec!["--channel", "luma", "--threshold", "100"];
        v.extend_from_slice(extra);
        options::test_args(&v)
    }

    /// `run --auto-exposure` frees the exposure for the brightness rule
    /// and keeps every other steering option.
    #[test]
    fn auto_exposure_keeps_the_other_steering_options() {
        let mut a = args(&["--hysteresis", "3", "--nearer", "down"]);
        assert!(
            Pipeline::new(a.clone())
                .unwrap()
                .steering
                .params()
                .locked_exposure
        );
        a.auto_exposure = true;
        let p = Pipeline::new(a).unwrap();
        let q = p.steering.params();
        assert!(!q.locked_exposure);
        assert_eq!(q.hysteresis.map(|h| h.to_forward), Some(3));
        assert!(!q.nearer_is_up);
    }

    /// A stream whose rows are padded (a driver's stride) subtracts the
    /// packed `--laser-off` frame row for row, as a packed frame does.
    #[test]
    fn laser_off_fits_a_padded_stride() {
        let (w, h, pad) = (64usize, 40usize, 8usize);
        let dir = tempfile::tempdir().unwrap();
        let off = dir.path().join("off.png");
        image::GrayImage::from_fn(w as u32, h as u32, |x, _| {
            image::Luma([100 + (x % 20) as u8])
        })
        .save(&off)
        .unwrap();
        let off_s = off.to_str().unwrap();
        let mut packed = vec![0u8; w * h];
        for (i, p) in packed.iter_mut().enumerate() {
            *p = 100 + (i % w % 20) as u8 + if i / w == 32 { 120 } else { 0 };
        }
        let mut padded = vec![7u8; (w + pad) * h];
        for y in 0..h {
            padded[y * (w + pad)..y * (w + pad) + w].copy_from_slice(&packed[y * w..(y + 1) * w]);
        }
        let frame = |data: &[u8], stride| {
            let f = FrameRef {
                data,
                stride,
                width: w as u32,
                height: h as u32,
                format: PixelFormat::Gray8,
            };
            let mut p = Pipeline::new(args(&[
                "--laser-off",
                off_s,
                "--stripe",
                "0.5:1",
                "--ridge",
                "0",
                "--smooth",
                "1",
            ]))
            .unwrap();
            let o = p.process("t", &f, None, true).unwrap();
            (
                o.line.runs,
                o.line.blob_count,
                o.line.floor_row,
                o.line.decision,
            )
        };
        let a = frame(&packed, w);
        assert_eq!((a.0, a.1, a.3), (1, 1, "forward"));
        assert_eq!(a, frame(&padded, w + pad));
    }

    #[test]
    fn a_frame_of_another_size_is_an_error_naming_both_sizes() {
        let mut p = Pipeline::new(args(&[])).unwrap();
        let data = vec![0u8; 64 * 48];
        let f = |w: u32, h: u32| FrameRef {
            data: &data,
            stride: w as usize,
            width: w,
            height: h,
            format: PixelFormat::Gray8,
        };
        p.process("a", &f(64, 48), None, true).unwrap();
        let e = p.process("b", &f(32, 24), None, true).err().unwrap();
        assert!(
            e.to_string().contains("32x24") && e.to_string().contains("64x48"),
            "{e}"
        );
        // Another format of the same size is a new detector, not an error.
        let rgb = vec![0u8; 64 * 48 * 3];
        let g = FrameRef {
            data: &rgb,
            stride: 64 * 3,
            width: 64,
            height: 48,
            format: PixelFormat::Rgb24,
        };
        p.process("c", &g, None, true).unwrap();
    }
}
