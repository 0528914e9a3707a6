//! `laserline-frames`: writes simulated frames to a folder, so that
//! `laserline bench`, the OpenCV script and the A72 probe time the very
//! frames the criterion benches use.
//!
//! ```text
//! laserline-frames --out DIR [--size 640x480] [--count 8] [--scene line|noise]
//!                  [--stripe 0.70:0.90] [--seed 1] [--raw]
//! ```
//! Writes `frame_NNN.ppm` (RGB24), and with `--raw` also `frame_NNN.rgb`
//! and `frame_NNN.yuyv` (headerless bytes).

use laserline_benches::{render, rgb_to_yuyv, stripe_rows, Scene};
use laserline_kernel::PixelFormat;
use std::path::PathBuf;
use std::process::ExitCode;

fn parse_pair(flag: &str, s: &str, sep: char) -> Result<(String, String), String> {
    s.split_once(sep)
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .ok_or_else(|| format!("{flag} {s:?}: expected A{sep}B"))
}

fn run() -> Result<(), String> {
    let mut out: Option<PathBuf> = None;
    let (mut w, mut h, mut count, mut seed) = (640usize, 480usize, 8usize, 1u64);
    let mut scene = Scene::Line;
    let (mut a, mut b) = (0.7f32, 0.9f32);
    let mut raw = false;
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{flag}: missing value"));
        match flag.as_str() {
            "--out" => out = Some(PathBuf::from(value()?)),
            "--size" => {
                let (x, y) = parse_pair("--size", &value()?, 'x')?;
                w = x.parse().map_err(|_| format!("--size: bad width {x:?}"))?;
                h = y.parse().map_err(|_| format!("--size: bad height {y:?}"))?;
                if w == 0 || h == 0 || w > 4096 || h > 4096 {
                    return Err(format!("--size {w}x{h}: must be in 1..=4096"));
                }
            }
            "--count" => {
                let v = value()?;
                count = v
                    .parse()
                    .map_err(|_| format!("--count: bad number {v:?}"))?;
            }
            "--seed" => {
                let v = value()?;
                seed = v.parse().map_err(|_| format!("--seed: bad number {v:?}"))?;
            }
            "--scene" => {
                scene = match value()?.as_str() {
                    "line" => Scene::Line,
                    "noise" => Scene::Noise,
                    s => return Err(format!("--scene {s:?}: expected line or noise")),
                }
            }
            "--stripe" => {
                let (x, y) = parse_pair("--stripe", &value()?, ':')?;
                a = x
                    .parse()
                    .map_err(|_| format!("--stripe: bad fraction {x:?}"))?;
                b = y
                    .parse()
                    .map_err(|_| format!("--stripe: bad fraction {y:?}"))?;
                if !(0.0 <= a && a < b && b <= 1.0) {
                    return Err(format!("--stripe {a}:{b}: need 0 <= A < B <= 1"));
                }
            }
            "--raw" => raw = true,
            "-h" | "--help" => {
                println!("laserline-frames --out DIR [--size WxH] [--count N] [--scene line|noise] [--stripe A:B] [--seed S] [--raw]");
                return Ok(());
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let out = out.ok_or("--out DIR is required")?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stripe = stripe_rows(h, a, b);
    for i in 0..count {
        let f = render(w, h, PixelFormat::Rgb24, stripe, scene, seed + i as u64);
        let base = out.join(format!("frame_{i:03}"));
        let ppm = base.with_extension("ppm");
        laserline_benches::write_ppm(&ppm, &f).map_err(|e| format!("{}: {e}", ppm.display()))?;
        if raw {
            let p = base.with_extension("rgb");
            std::fs::write(&p, &f.data).map_err(|e| format!("{}: {e}", p.display()))?;
            let p = base.with_extension("yuyv");
            std::fs::write(&p, rgb_to_yuyv(&f.data, w, h))
                .map_err(|e| format!("{}: {e}", p.display()))?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("laserline-frames: {e}");
            ExitCode::from(2)
        }
    }
}
