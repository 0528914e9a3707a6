//! `laserline replay`: files in, JSON lines out.

use crate::frames;
use crate::options::DetectArgs;
use crate::report::{BlobJson, FrameLine, GapJson};
use anyhow::{Context, Result};
use clap::Args;
use laserline_kernel::decide::{Steering, SteeringParams};
use laserline_kernel::Detector;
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
    let mut steering = Box::new(AppSteering::new(SteeringParams::default()));
    for path in &files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        let extra = (off.as_ref(), ranger.as_ref());
        match process(&a, path, &name, extra, &mut det, &mut steering) {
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
) -> Result<FrameLine> {
    let frame = frames::load(path)?;
    let key = (frame.width, frame.height, frame.format);
    if det.as_ref().map(|d| d.1) != Some(key) {
        let cfg = a
            .detect
            .config(frame.width, frame.height, frame.format)
            .map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
        let d = AppDetector::new(cfg).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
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
    let decision = verdict.decision;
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
