//! `laserline bench`: the kernel alone against a plain read of the same
//! stripe bytes (`../shared/DESIGN.md` §4).
//!
//! Frames are decoded to memory first. Then, `--passes` times each, the
//! kernel runs over every frame (as a stream: each frame's automatic
//! threshold comes from the frame before, as in `run`; `--prime` makes each
//! frame choose its own first, as `replay` does), and a plain read sums
//! every stripe byte of the same frames. The best pass of each is kept; the
//! ratio is kernel / read.

use crate::frames;
use crate::options::DetectArgs;
use crate::pipeline::{AppDetector, BandSearch, FrameRef, BAND_FRAMES};
use anyhow::{bail, Result};
use clap::Args;
use laserline_kernel::memscan::memscan;
use laserline_kernel::pixel::score_row;
use laserline_kernel::PixelFormat;
use serde::Serialize;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    pub detect: DetectArgs,
    /// Timed passes over all frames; the best is reported.
    #[arg(long, default_value_t = 20)]
    pub passes: u32,
    /// Let every frame prime its own automatic threshold (an extra scoring
    /// pass, what `replay` does with independent files).
    #[arg(long)]
    pub prime: bool,
    /// Convert the decoded RGB frames to this layout in memory before timing
    /// (`yuyv`: what a V4L2 webcam delivers; BT.601, chroma averaged per
    /// pixel pair). Default: as decoded (RGB24 or grey).
    #[arg(long = "as", value_parser = ["decoded", "yuyv"], default_value = "decoded")]
    pub as_format: String,
    /// Hold every decoded frame this many times, each copy its own memory,
    /// and time passes over all of them: with enough copies the frames no
    /// longer fit any cache and are read from DRAM, as a frame the camera
    /// just wrote by DMA is (on a Pi 4 the 85 floor-blocks photographs
    /// already are; on a desktop with a large L3, 12 copies of them are
    /// 940 MB).
    #[arg(long, default_value_t = 1)]
    pub copies: u32,
    /// Image files or folders, all of one size.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

#[derive(Serialize, Debug)]
struct BenchLine {
    frames: usize,
    /// Copies of each frame timed (`--copies`); the per-frame times are
    /// per frame processed, copies included.
    copies: u32,
    width: u32,
    stripe_rows: u16,
    kernel_ns_per_frame: f64,
    memscan_ns_per_frame: f64,
    ratio: f64,
    /// The first stage alone: the stripe's rows scored into one row
    /// buffer, the least any per-pixel detector does.
    score_ns_per_frame: f64,
    format: &'static str,
    stripe_bytes: usize,
    passes: u32,
    prime: bool,
    kernel_state_bytes: usize,
}

pub fn run(a: BenchArgs) -> Result<ExitCode> {
    a.detect.validate()?;
    if a.passes == 0 {
        bail!("--passes 0: need at least one pass");
    }
    if a.copies == 0 {
        bail!("--copies 0: need at least one copy of each frame");
    }
    let files = frames::expand(&a.paths)?;
    if files.is_empty() {
        bail!("no image files in the given paths");
    }
    let mut decoded = Vec::with_capacity(files.len());
    for p in &files {
        let mut f = frames::load(p)?;
        if a.as_format == "yuyv" {
            if f.format != PixelFormat::Rgb24 {
                bail!("{}: --as yuyv needs colour frames", p.display());
            }
            f = to_yuyv(&f);
        }
        decoded.push(f);
    }
    let key = (decoded[0].width, decoded[0].height, decoded[0].format);
    for (f, p) in decoded.iter().zip(&files) {
        if (f.width, f.height, f.format) != key {
            bail!(
                "{}: {}x{} {:?}, but {} is {}x{} {:?}; bench frames must share one size and format",
                p.display(),
                f.width,
                f.height,
                f.format,
                files[0].display(),
                key.0,
                key.1,
                key.2
            );
        }
    }
    let files_n = decoded.len();
    // Each copy its own allocation, after the originals (checked above): a
    // pass reads every copy once.
    for _ in 1..a.copies {
        decoded.extend_from_within(..files_n);
    }
    if a.copies > 1 {
        let bytes: usize = decoded.iter().map(|f| f.data.len()).sum();
        eprintln!(
            "laserline bench: {files_n} frames x {} copies, {:.0} MB of frames",
            a.copies,
            bytes as f64 / 1e6
        );
    }
    let band = if a.detect.stripe_is_auto() {
        // As `replay` does: the band of the first frames.
        let mut search = BandSearch::new(&a.detect)?;
        for (f, p) in decoded.iter().zip(&files).take(BAND_FRAMES) {
            search.add(&FrameRef::of(f), &p.display().to_string());
        }
        search.finish()
    } else {
        None
    };
    let cfg = a.detect.config(key.0, key.1, key.2, band.map(|b| b.1))?;
    let mut det = build(cfg).map_err(|e| anyhow::anyhow!("{}: {e}", files[0].display()))?;
    let stride = decoded[0].stride();
    let (top, bottom) = (cfg.stripe.start as usize, cfg.stripe.end as usize);
    let stripes: Vec<&[u8]> = decoded
        .iter()
        .map(|f| &f.data[top * stride..bottom * stride])
        .collect();

    // Warm-up: primes the stream's threshold, faults the pages in.
    for f in &decoded {
        det.process_frame(&f.data, stride, a.prime)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let mut best_kernel = f64::INFINITY;
    let mut best_scan = f64::INFINITY;
    let mut best_score = f64::INFINITY;
    let row_bytes = cfg.format.row_bytes(cfg.width as usize);
    let mut row = vec![0u8; cfg.width as usize];
    for _ in 0..a.passes {
        let t0 = Instant::now();
        for f in &decoded {
            let s = det
                .process_frame(black_box(&f.data), stride, a.prime)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            black_box(s);
        }
        best_kernel = best_kernel.min(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let mut sum = 0u64;
        for s in &stripes {
            sum = sum.wrapping_add(memscan(black_box(s)));
        }
        black_box(sum);
        best_scan = best_scan.min(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        for s in &stripes {
            for r in s.chunks_exact(stride) {
                let r = black_box(&r[..row_bytes]);
                black_box(score_row(cfg.format, cfg.channel, r, &mut row).ok());
            }
        }
        best_score = best_score.min(t0.elapsed().as_secs_f64());
    }
    let n = decoded.len() as f64;
    let kernel_ns = best_kernel * 1e9 / n;
    let scan_ns = best_scan * 1e9 / n;
    let line = BenchLine {
        frames: files_n,
        copies: a.copies,
        width: key.0,
        stripe_rows: cfg.stripe.len(),
        kernel_ns_per_frame: kernel_ns,
        memscan_ns_per_frame: scan_ns,
        ratio: kernel_ns / scan_ns,
        score_ns_per_frame: best_score * 1e9 / n,
        format: match key.2 {
            PixelFormat::Gray8 => "gray8",
            PixelFormat::Yuyv => "yuyv",
            _ => "rgb24",
        },
        stripe_bytes: stripes[0].len(),
        passes: a.passes,
        prime: a.prime,
        kernel_state_bytes: core::mem::size_of::<AppDetector>(),
    };
    println!("{}", serde_json::to_string(&line)?);
    Ok(ExitCode::SUCCESS)
}

/// Builds the detector on a thread with a large stack (it is large by
/// value, and unoptimised builds construct it on the stack before boxing).
fn build(cfg: laserline_kernel::Config) -> Result<Box<AppDetector>> {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || AppDetector::new(cfg).map(Box::new))?
        .join()
        .map_err(|_| anyhow::anyhow!("building the detector panicked"))?
        .map_err(|e| anyhow::anyhow!("{e}"))
}

/// RGB24 to packed YUYV, BT.601 full range, chroma averaged over each pixel
/// pair (an odd width repeats its last pixel).
fn to_yuyv(f: &frames::Frame) -> frames::Frame {
    let (w, h) = (f.width as usize, f.height as usize);
    let stride = PixelFormat::Yuyv.row_bytes(w);
    let mut data = vec![0u8; stride * h];
    let c = |v: i32| v.clamp(0, 255) as u8;
    for y in 0..h {
        for p in 0..w.div_ceil(2) {
            let (mut us, mut vs) = (0i32, 0i32);
            let mut ys = [0i32; 2];
            for (k, yk) in ys.iter_mut().enumerate() {
                let i = (y * w + (2 * p + k).min(w - 1)) * 3;
                let (r, g, b) = (f.data[i] as i32, f.data[i + 1] as i32, f.data[i + 2] as i32);
                let l = (77 * r + 150 * g + 29 * b) >> 8;
                *yk = l;
                us += ((b - l) * 144) >> 8;
                vs += ((r - l) * 183) >> 8;
            }
            let o = y * stride + 4 * p;
            data[o..o + 4].copy_from_slice(&[c(ys[0]), c(128 + us / 2), c(ys[1]), c(128 + vs / 2)]);
        }
    }
    frames::Frame {
        width: f.width,
        height: f.height,
        format: PixelFormat::Yuyv,
        data,
    }
}
