//! `laserline replay`: files in, JSON lines out.

use crate::frames;
use crate::options::DetectArgs;
use crate::report::{BlobJson, FrameLine, GapJson};
use anyhow::{Context, Result};
use clap::Args;
use laserline_kernel::band::BandFinder;
use laserline_kernel::decide::Steering;
use laserline_kernel::{Detector, Span};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The detector the app uses: up to 4096 columns, every capacity at its
/// worst case so that only a pathological frame can overflow.
pub type AppDetector = Detector<4096, 2048, 4096, 1024>;
/// The steering rule for the app's detector width.
pub type AppSteering = Steering<4096>;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub detect: DetectArgs,
    /// Image files or folders, processed in order (folders sorted by name).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

pub fn run(a: ReplayArgs) -> Result<ExitCode> {
    a.detect.validate()?;
    let files = frames::expand(&a.paths)?;
    let band = if a.detect.stripe_is_auto() {
        auto_band(&a.detect, &files)
    } else {
        None
    };
    let off = a
        .detect
        .laser_off
        .as_deref()
        .map(frames::load)
        .transpose()
        .context("--laser-off")?;
    let ranger = a.detect.range.load()?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut failed = 0usize;
    let mut det: Slot = None;
    let mut steering = Box::new(AppSteering::new(a.detect.steering()));
    for path in &files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        let extra = (off.as_ref(), ranger.as_ref());
        match process(&a, path, &name, extra, &mut det, &mut steering, band) {
            Ok(line) => {
                serde_json::to_writer(&mut out, &line)?;
                out.write_all(b"\n")?;
                out.flush()?;
            }
            Err(e) => {
                failed += 1;
                eprintln!("laserline: {e:#}");
            }
        }
    }
    if failed > 0 {
        eprintln!("laserline: {failed} of {} frames failed", files.len());
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

type Slot = Option<(Box<AppDetector>, (u32, u32, laserline_kernel::PixelFormat))>;

fn process(
    a: &ReplayArgs,
    path: &std::path::Path,
    name: &str,
    (off, ranger): (Option<&frames::Frame>, Option<&crate::ranges::Ranger>),
    det: &mut Slot,
    steering: &mut AppSteering,
    band: Option<((u32, u32), Span)>,
) -> Result<FrameLine> {
    let frame = frames::load(path)?;
    let key = (frame.width, frame.height, frame.format);
    if det.as_ref().map(|d| d.1) != Some(key) {
        let cfg = a
            .detect
            .config(
                frame.width,
                frame.height,
                frame.format,
                band.filter(|b| b.0 == (frame.width, frame.height))
                    .map(|b| b.1),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
        let d = AppDetector::new(cfg).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        // The stripe, corridor and range calibration are for one frame size: a
        // frame of another size is an error, not a verdict on stale settings.
        if let Some((_, (w, h, _))) = det.as_ref() {
            if (*w, *h) != (frame.width, frame.height) {
                anyhow::bail!(
                    "{}: frame is {}x{}, the frames before it are {w}x{h}",
                    path.display(),
                    frame.width,
                    frame.height
                );
            }
        }
        *det = Some((Box::new(d), key));
    }
    let Some((d, _)) = det.as_mut() else {
        unreachable!()
    };
    let t0 = Instant::now();
    let summary = match off {
        Some(o) if (o.width, o.height, o.format) != key => anyhow::bail!(
            "{}: {}x{} {:?}, but the --laser-off frame is {}x{} {:?}",
            path.display(),
            key.0,
            key.1,
            key.2,
            o.width,
            o.height,
            o.format
        ),
        Some(o) => d.process_frame_minus(&frame.data, &o.data, frame.stride(), true),
        None => d.process_frame(&frame.data, frame.stride(), true),
    }
    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let kernel_us = t0.elapsed().as_secs_f64() * 1e6;
    let cfg = *d.config();
    let verdict = steering.decide(d.profile(), &summary, &cfg);
    let decision = if a.detect.rule == "thesis" {
        match summary.flags.overflow() {
            true => laserline_kernel::Decision::Stop,
            false => laserline_kernel::decide::thesis(d.blobs(), cfg.width).0,
        }
    } else {
        verdict.decision
    };
    let ranges = ranger.map(|r| r.frame(d.profile(), cfg.height));
    let gap_distance = |row: Option<f32>| {
        use laserline_kernel::range::Ranging;
        let r = ranges.as_ref()?;
        r.model.distance(row?).map(|v| (v * 10.0).round() / 10.0)
    };
    Ok(FrameLine {
        frame: name.to_string(),
        decision: decision.as_str(),
        reason: verdict.reason.as_str(),
        corridor_blocked: verdict.corridor_blocked,
        stripe: [cfg.stripe.start, cfg.stripe.end],
        corridor: [cfg.corridor.start, cfg.corridor.end],
        threshold: summary.threshold,
        line_coverage: verdict.line_coverage,
        floor_row: verdict
            .floor
            .map(|f| [f.row(0.0), f.row(cfg.width as f32 - 1.0)]),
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
        blobs: a
            .detect
            .blobs
            .then(|| d.blobs().iter().map(BlobJson::from).collect()),
        blob_count: summary.blobs_kept,
        runs: summary.runs,
        overflow: summary.flags.overflow(),
        kernel_us,
    })
}

/// Frames looked at to find the band for `--stripe auto`.
const BAND_FRAMES: usize = 30;
/// Rows added above and below the band the line was seen in, as a fraction
/// of the height: room for the line to jump onto obstacles and into holes.
const BAND_MARGIN: f32 = 0.06;

/// Finds the laser's band from the first frames (of the first frame's size).
/// On failure it says why on stderr and the whole height is used.
pub(crate) fn auto_band(args: &DetectArgs, files: &[PathBuf]) -> Option<((u32, u32), Span)> {
    let channel = crate::options::parse_channel(&args.channel).ok()?;
    let mut finder: Option<(Box<BandFinder<4096, 4096>>, (u32, u32))> = None;
    for path in files.iter().take(BAND_FRAMES) {
        let Ok(frame) = frames::load(path) else {
            continue; // reported when the frame itself is processed
        };
        let size = (frame.width, frame.height);
        if finder.is_none() {
            match BandFinder::new(
                frame.width as u16,
                frame.height as u16,
                frame.format,
                channel,
            ) {
                Ok(f) => finder = Some((Box::new(f), size)),
                Err(e) => {
                    eprintln!("laserline: --stripe auto: {}: {e}", path.display());
                    return None;
                }
            }
        }
        if let Some((f, s)) = finder.as_mut() {
            if *s == size {
                let _ = f.add_frame(&frame.data, frame.stride());
            }
        }
    }
    let (f, size) = finder?;
    match f.band(BAND_MARGIN) {
        Ok(b) => Some((size, b)),
        Err(e) => {
            eprintln!(
                "laserline: --stripe auto: {e} in the first {} frames; using the whole height",
                f.frames()
            );
            None
        }
    }
}
