//! One frame through the detector to a verdict and its JSON line, shared by
//! `replay` and `run` so both say exactly the same thing about a frame.
//!
//! The decision rule lives in [`decide`]; it is the one place to change
//! when the kernel's `Steering` replaces the thesis rule.

use crate::options::DetectArgs;
use crate::report::{BlobJson, FrameLine, GapJson};
use anyhow::{anyhow, Result};
use laserline_kernel::decide::{self, Decision, Reason, Verdict};
use laserline_kernel::{Detector, FrameSummary, PixelFormat};
use std::time::Instant;

/// The detector the app uses: up to 4096 columns, every capacity at its
/// worst case so that only a pathological frame can overflow.
pub type AppDetector = Detector<4096, 2048, 4096, 1024>;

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

/// What to subtract before scoring (ambient rejection).
#[derive(Clone, Copy)]
pub enum Ambient<'a> {
    /// Nothing.
    None,
    /// Only the stripe rows of a laser-off frame, packed at the frame's
    /// stride, the first row being the stripe's top row.
    Stripe(&'a [u8]),
}

/// Everything known about one processed frame.
pub struct Outcome {
    pub line: FrameLine,
    pub verdict: Verdict,
}

type Key = (u32, u32, PixelFormat);

/// A detector kept across frames, rebuilt when the frame size or format
/// changes.
pub struct Pipeline {
    args: DetectArgs,
    det: Option<(Box<AppDetector>, Key)>,
}

impl Pipeline {
    pub fn new(args: DetectArgs) -> Result<Pipeline> {
        args.validate()?;
        Ok(Pipeline { args, det: None })
    }

    /// The detector of the last frame, for drawing it.
    pub fn detector(&self) -> Option<&AppDetector> {
        self.det.as_ref().map(|d| &*d.0)
    }

    /// Builds (or keeps) the detector for this frame's geometry.
    pub fn prepare(
        &mut self,
        width: u32,
        height: u32,
        format: PixelFormat,
    ) -> Result<&AppDetector> {
        let key = (width, height, format);
        if self.det.as_ref().map(|d| d.1) != Some(key) {
            let cfg = self.args.config(width, height, format)?;
            self.det = Some((build(cfg)?, key));
        }
        Ok(self.det.as_ref().map(|d| &*d.0).expect("just built"))
    }

    /// Runs one frame. `prime` re-derives the automatic threshold from this
    /// frame itself (independent frames); a stream passes `false` and uses
    /// the previous frame's statistics.
    pub fn process(
        &mut self,
        name: &str,
        f: &FrameRef,
        ambient: Ambient,
        prime: bool,
    ) -> Result<Outcome> {
        self.prepare(f.width, f.height, f.format)?;
        let Some((d, _)) = self.det.as_mut() else {
            unreachable!("prepared above")
        };
        let t0 = Instant::now();
        let summary = match ambient {
            Ambient::None => d.process_frame(f.data, f.stride, prime),
            Ambient::Stripe(off) => stripe_minus(d, f, off),
        }
        .map_err(|e| anyhow!("{e}"))?;
        let kernel_us = t0.elapsed().as_secs_f64() * 1e6;
        let verdict = decide(d, &summary);
        let cfg = *d.config();
        let line = FrameLine {
            frame: name.to_string(),
            decision: verdict.decision.as_str(),
            reason: verdict.reason.as_str(),
            corridor_blocked: verdict.corridor_blocked,
            stripe: [cfg.stripe.start, cfg.stripe.end],
            corridor: [cfg.corridor.start, cfg.corridor.end],
            threshold: summary.threshold,
            line_coverage: verdict.line_coverage,
            gaps: verdict
                .gaps
                .iter()
                .map(|g| GapJson {
                    left: g.left,
                    right: g.right,
                    kind: g.kind.as_str(),
                    distance_mm: None,
                })
                .collect(),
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

/// Scores the stripe rows minus the packed stripe rows of a dark frame.
fn stripe_minus(
    d: &mut AppDetector,
    f: &FrameRef,
    off: &[u8],
) -> Result<FrameSummary, laserline_kernel::FrameError> {
    let s = d.config().stripe;
    for y in s.start..s.end {
        let at = y as usize * f.stride;
        let off_at = (y - s.start) as usize * f.stride;
        let row = f.data.get(at..).unwrap_or(&[]);
        let off_row = off.get(off_at..).unwrap_or(&[]);
        d.push_row_minus(y, row, off_row)?;
    }
    d.finish()
}

/// The per-frame decision: the thesis rule, with the product's safety
/// stops (overflow, no line at all) on top.
fn decide(d: &AppDetector, s: &FrameSummary) -> Verdict {
    let cfg = d.config();
    let (thesis, _) = decide::thesis(d.blobs(), cfg.width);
    let (decision, reason) = if s.flags.overflow() {
        (Decision::Stop, Reason::Overflow)
    } else if s.line_columns == 0 {
        (Decision::Stop, Reason::NoLine)
    } else if thesis == Decision::Forward {
        (thesis, Reason::Clear)
    } else {
        (thesis, Reason::Blocked)
    };
    Verdict {
        decision,
        reason,
        corridor_blocked: decision != Decision::Forward,
        line_coverage: s.line_columns as f32 / cfg.width as f32,
        gaps: Default::default(),
    }
}

impl Pipeline {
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
