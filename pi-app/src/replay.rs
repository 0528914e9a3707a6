//! `laserline replay`: files in, JSON lines out.

use crate::annotate;
use crate::frames;
use crate::options::DetectArgs;
use crate::pipeline::{
    self, check_stripe, BandSearch, FrameRef, Pipeline, StripeCheck, BAND_FRAMES,
};
use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub detect: DetectArgs,
    /// Write an annotated PNG per frame into this folder (created if needed).
    #[arg(long, value_name = "DIR")]
    pub annotate: Option<PathBuf>,
    /// No progress bar on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// TOML file whose keys mirror these flags (flags given here win).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Image files or folders, processed in order (folders sorted by name).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

/// A progress bar on stderr when a person is watching (stderr is a
/// terminal and not `--quiet`); hidden otherwise.
fn progress(n: usize, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() || n < 2 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames  {per_sec}  eta {eta}  {msg}")
    {
        pb.set_style(style);
    }
    pb
}

pub fn run(a: ReplayArgs) -> Result<ExitCode> {
    a.detect.validate()?;
    let files = frames::expand(&a.paths)?;
    let mut pipe = Pipeline::new(a.detect.clone())?;
    if a.detect.stripe_is_auto() {
        if let Some((size, band)) = auto_band(&a.detect, &files)? {
            pipe.set_band(size, band);
        }
    }
    // With a fixed stripe, the first frame that loads is checked against it.
    let mut check = !a.detect.stripe_is_auto();
    if let Some(dir) = &a.annotate {
        annotate::ensure_dir(dir)?;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut failed = 0usize;
    let pb = progress(files.len(), a.quiet);
    for path in &files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        pb.set_message(name.clone());
        match process(&a, &mut pipe, path, &name, &mut check) {
            Ok((line, hint)) => {
                if let Some(h) = hint {
                    pb.suspend(|| eprintln!("{h}"));
                }
                let mut buf = serde_json::to_vec(&line)?;
                buf.push(b'\n');
                pb.suspend(|| -> std::io::Result<()> {
                    out.write_all(&buf)?;
                    out.flush()
                })?;
            }
            Err(e) => {
                failed += 1;
                pb.suspend(|| eprintln!("laserline: {e:#}"));
            }
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    if failed > 0 {
        eprintln!("laserline: {failed} of {} frames failed", files.len());
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// One file's JSON line, and on the first frame that loads while `check`
/// is set, what to say when the fixed stripe misses the line (the default
/// 70–90 % of the height, on a robot whose line sits higher: the verdicts
/// are then about the floor's texture, and the fix is one flag).
fn process(
    a: &ReplayArgs,
    pipe: &mut Pipeline,
    path: &Path,
    name: &str,
    check: &mut bool,
) -> Result<(crate::report::FrameLine, Option<String>)> {
    let frame = frames::load(path)?;
    let f = FrameRef::of(&frame);
    let hint = match std::mem::take(check).then(|| check_stripe(&a.detect, &f)) {
        Some(StripeCheck::Misses { line, stripe }) => Some(pipeline::stripe_hint(
            &a.detect,
            &path.display().to_string(),
            f.height,
            line,
            stripe,
        )),
        _ => None,
    };
    // Files are independent frames: each primes its own threshold.
    let outcome = pipe
        .process(name, &f, None, true)
        .map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
    if let (Some(dir), Some(det)) = (&a.annotate, pipe.detector()) {
        let img = annotate::render(&f, det, &outcome.verdict, name);
        annotate::save(dir, name, &img)?;
    }
    Ok((outcome.line, hint))
}

/// Finds the laser's band from the first frames (of the first frame's
/// size). On failure it says why on stderr and the whole height is used.
fn auto_band(
    args: &DetectArgs,
    files: &[PathBuf],
) -> Result<Option<((u32, u32), laserline_kernel::Span)>> {
    let mut search = BandSearch::new(args)?;
    for path in files.iter().take(BAND_FRAMES) {
        let Ok(frame) = frames::load(path) else {
            continue; // reported when the frame itself is processed
        };
        search.add(&FrameRef::of(&frame), &path.display().to_string());
    }
    Ok(search.finish())
}
