//! `laserline-a72-probe`: the kernel alone, K times over raw frames, for
//! counting aarch64 instructions under `qemu-aarch64` (see
//! `benches/a72_estimate.sh`). Start-up and file reading are the same for K
//! and 2K, so the difference of two counts is K kernel passes.
//!
//! ```text
//! laserline-a72-probe [--threshold N] [--plain] [--decide] K WIDTH HEIGHT rgb24|yuyv STRIPE_A STRIPE_B FILE...
//! ```
//! The threshold is automatic unless `--threshold` fixes it (the noise worst
//! case needs a fixed one: the automatic rule rises above the noise). The
//! configuration is the kernel's default (smoothing and ridge scores on, as
//! the app runs) unless `--plain` turns those filters off. `--decide` adds
//! the product's steering decision on each frame's line profile (without a
//! calibrated floor, as `replay` without `--floor`), so that the difference
//! of the two estimates is the decision's.
//! Prints a checksum of the results so the work cannot be optimised away and
//! so the native and emulated runs can be compared.

use laserline_kernel::decide::{Steering, SteeringParams};
use laserline_kernel::{Config, Detector, PixelFormat, Span, Threshold};
use std::process::ExitCode;

type Probe = Detector<2048, 1024, 2048, 1024>;

fn run() -> Result<u64, String> {
    let mut a: Vec<String> = std::env::args().skip(1).collect();
    let mut threshold = Threshold::Auto;
    let mut plain = false;
    let mut decide = false;
    loop {
        match a.first().map(String::as_str) {
            Some("--threshold") => {
                let t = a.get(1).ok_or("--threshold: missing value")?;
                threshold = Threshold::Fixed(
                    t.parse()
                        .map_err(|_| format!("--threshold {t:?}: expected 0..=255"))?,
                );
                a.drain(..2);
            }
            Some("--plain") => {
                plain = true;
                a.remove(0);
            }
            Some("--decide") => {
                decide = true;
                a.remove(0);
            }
            _ => break,
        }
    }
    if a.len() < 7 {
        return Err("usage: laserline-a72-probe K WIDTH HEIGHT rgb24|yuyv A B FILE...".into());
    }
    let num = |i: usize| -> Result<usize, String> {
        a[i].parse()
            .map_err(|_| format!("argument {}: bad number {:?}", i + 1, a[i]))
    };
    let (k, w, h) = (num(0)?, num(1)?, num(2)?);
    let format = match a[3].as_str() {
        "rgb24" => PixelFormat::Rgb24,
        "yuyv" => PixelFormat::Yuyv,
        f => return Err(format!("format {f:?}: expected rgb24 or yuyv")),
    };
    let frac = |i: usize| -> Result<f32, String> {
        a[i].parse()
            .map_err(|_| format!("argument {}: bad fraction {:?}", i + 1, a[i]))
    };
    let (sa, sb) = (frac(4)?, frac(5)?);
    let mut frames = Vec::new();
    for p in &a[6..] {
        let d = std::fs::read(p).map_err(|e| format!("{p}: {e}"))?;
        if d.len() != format.row_bytes(w) * h {
            return Err(format!(
                "{p}: {} bytes, {w}x{h} {format:?} needs {}",
                d.len(),
                format.row_bytes(w) * h
            ));
        }
        frames.push(d);
    }
    let mut c = Config::new(w as u16, h as u16, format);
    c.stripe = Span::from_fractions(sa, sb, h as u16).ok_or("bad stripe fractions")?;
    c.threshold = threshold;
    if plain {
        c = laserline_benches::plain(c);
    }
    let mut det = Box::new(Probe::new(c).map_err(|e| e.to_string())?);
    // Prime the automatic threshold (same for K and 2K).
    det.process_frame(&frames[0], format.row_bytes(w), true)
        .map_err(|e| e.to_string())?;
    let mut steering: Box<Steering<2048>> = Box::new(Steering::new(SteeringParams::default()));
    let mut sum = 0u64;
    for _ in 0..k {
        for f in &frames {
            let s = det
                .process_frame(std::hint::black_box(f), format.row_bytes(w), false)
                .map_err(|e| e.to_string())?;
            sum = sum
                .wrapping_mul(31)
                .wrapping_add(s.runs as u64 + s.blobs_kept as u64 * 7);
            if decide {
                let v = steering.decide(det.profile(), &s, &c);
                sum = sum
                    .wrapping_mul(31)
                    .wrapping_add(v.decision as u64 + 5 * v.gaps.len() as u64);
            }
        }
    }
    Ok(sum)
}

fn main() -> ExitCode {
    match run() {
        Ok(sum) => {
            println!("{sum}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("laserline-a72-probe: {e}");
            ExitCode::from(2)
        }
    }
}
