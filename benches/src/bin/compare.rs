//! `laserline-compare`: the kernel and its peers side by side, in one run,
//! on the same simulated frames (the generator of the criterion benches).
//!
//! ```text
//! laserline-compare [--sizes 640x480,1640x1232] [--formats rgb24,yuyv]
//!                   [--scenes line,noise] [--stripe 0.70:0.90] [--frames 4]
//!                   [--passes 15] [--opencv benches/opencv_bench.py | --no-opencv]
//!                   [--json FILE]
//! ```
//!
//! For every size × format × scene, each timed the best of `--passes`
//! passes over the same `--frames` frames, passes of the peers interleaved
//! so that a noisy neighbour slows them alike:
//! * `memscan`: a plain read of every stripe byte (the memory floor);
//! * `kernel`: `Detector::process_frame` as a stream (threshold `auto` on
//!   line frames, fixed 60 on the noise worst case so the noise is labelled),
//!   with plain redness scores (`smooth = 1`, `ridge = 0`): the same mask the
//!   peers label, so the same work;
//! * `kernel with defaults`: the same with the configuration's default
//!   smoothing along the row and ridge across rows (what the app runs);
//! * `score only`: `score_row` over the stripe's rows into one row buffer,
//!   the first stage alone: the least any per-pixel detector does;
//! * `imageproc`: scores, threshold image, `connected_components` (8-conn.)
//!   and a stats pass ([`laserline_benches::imageproc_peer`]);
//! * OpenCV (`benches/opencv_bench.py`, one thread), on the same frames
//!   written to a temporary folder: `threshold` + `connectedComponentsWithStats`
//!   on the kernel's own score image of the stripe (so both label the same
//!   mask; its component count is checked against the kernel's), and the
//!   full pipeline from the camera bytes (colour conversion for YUYV,
//!   R − max(G, B), threshold, components).
//!
//! Prints a Markdown table (µs per frame and ratios) and, with `--json`,
//! one JSON object per row to FILE.
//!
//! Four frames stay in cache, so the read is a cache read. A camera's frame
//! is not in any cache when the kernel first reads it: `--frames 96`
//! (88 MB of 640x480 RGB24) makes every pass read its frames from memory
//! (here from L3) instead.

use laserline_benches::{imageproc_peer, memscan, plain, render, stripe_rows, Frame, Scene};
use laserline_kernel::pixel::score_row;
use laserline_kernel::{Channel, Config, Detector, PixelFormat, Span, Threshold};
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// Wide enough for 1640 columns with worst-case runs and slots; enough
/// blob outputs that the noise frames never overflow.
type Kernel = Detector<2048, 1024, 2048, 65535>;

struct Args {
    sizes: Vec<(usize, usize)>,
    formats: Vec<PixelFormat>,
    scenes: Vec<Scene>,
    stripe: (f32, f32),
    frames: usize,
    passes: usize,
    opencv: Option<PathBuf>,
    json: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        sizes: vec![(640, 480), (1640, 1232)],
        formats: vec![PixelFormat::Rgb24, PixelFormat::Yuyv],
        scenes: vec![Scene::Line, Scene::Noise],
        stripe: (0.7, 0.9),
        frames: 4,
        passes: 15,
        opencv: Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("opencv_bench.py")),
        json: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag}: missing value"));
        match flag.as_str() {
            "--sizes" => {
                a.sizes = value()?
                    .split(',')
                    .map(|s| {
                        let (w, h) = s.split_once('x').ok_or(format!("--sizes {s:?}"))?;
                        match (w.parse(), h.parse()) {
                            (Ok(w), Ok(h)) if (1..=2048).contains(&w) && h > 0 => Ok((w, h)),
                            _ => Err(format!("--sizes {s:?}: WxH, width at most 2048")),
                        }
                    })
                    .collect::<Result<_, _>>()?
            }
            "--formats" => {
                a.formats = value()?
                    .split(',')
                    .map(|s| match s {
                        "rgb24" => Ok(PixelFormat::Rgb24),
                        "yuyv" => Ok(PixelFormat::Yuyv),
                        _ => Err(format!("--formats {s:?}: rgb24 or yuyv")),
                    })
                    .collect::<Result<_, _>>()?
            }
            "--scenes" => {
                a.scenes = value()?
                    .split(',')
                    .map(|s| match s {
                        "line" => Ok(Scene::Line),
                        "noise" => Ok(Scene::Noise),
                        _ => Err(format!("--scenes {s:?}: line or noise")),
                    })
                    .collect::<Result<_, _>>()?
            }
            "--stripe" => {
                let v = value()?;
                let (x, y) = v.split_once(':').ok_or(format!("--stripe {v:?}: A:B"))?;
                match (x.parse::<f32>(), y.parse::<f32>()) {
                    (Ok(x), Ok(y)) if 0.0 <= x && x < y && y <= 1.0 => a.stripe = (x, y),
                    _ => return Err(format!("--stripe {v:?}: need 0 <= A < B <= 1")),
                }
            }
            "--frames" => {
                a.frames = value()?
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or("--frames: a number > 0")?
            }
            "--passes" => {
                a.passes = value()?
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or("--passes: a number > 0")?
            }
            "--opencv" => a.opencv = Some(PathBuf::from(value()?)),
            "--no-opencv" => a.opencv = None,
            "--json" => a.json = Some(PathBuf::from(value()?)),
            "-h" | "--help" => {
                println!("see the doc comment of benches/src/bin/compare.rs");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(a)
}

/// Best time of one pass over `frames` for each peer, in ns per frame.
#[derive(Default)]
struct Times {
    memscan: f64,
    kernel: f64,
    kernel_defaults: f64,
    imageproc: f64,
    score: f64,
}

fn name(f: PixelFormat) -> &'static str {
    match f {
        PixelFormat::Yuyv => "yuyv",
        _ => "rgb24",
    }
}

fn run_opencv(
    script: &Path,
    dir: &Path,
    frames: &[Frame],
    stripe: (usize, usize),
    thresholds: &[u8],
    blobs: &[u32],
    passes: usize,
) -> Result<serde_json::Value, String> {
    let w = frames[0].width;
    let mut items = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let mut scores = vec![0u8; w * (stripe.1 - stripe.0)];
        for (y, out) in (stripe.0..stripe.1).zip(scores.chunks_exact_mut(w)) {
            score_row(f.format, Channel::Redness, f.rows(y, y + 1), out)
                .map_err(|e| e.to_string())?;
        }
        let sp = dir.join(format!("scores_{i}.raw"));
        let bp = dir.join(format!("stripe_{i}.raw"));
        std::fs::write(&sp, &scores).map_err(|e| e.to_string())?;
        std::fs::write(&bp, f.rows(stripe.0, stripe.1)).map_err(|e| e.to_string())?;
        items.push(format!(
            "{{\"scores\":{:?},\"stripe\":{:?},\"threshold\":{},\"blobs\":{}}}",
            sp.display().to_string(),
            bp.display().to_string(),
            thresholds[i],
            blobs[i]
        ));
    }
    let manifest = dir.join("manifest.json");
    std::fs::write(
        &manifest,
        format!(
            "{{\"width\":{w},\"rows\":{},\"format\":\"{}\",\"items\":[{}]}}",
            stripe.1 - stripe.0,
            name(frames[0].format),
            items.join(",")
        ),
    )
    .map_err(|e| e.to_string())?;
    let out = Command::new("python3")
        .arg(script)
        .arg("--manifest")
        .arg(&manifest)
        .arg("--passes")
        .arg(passes.to_string())
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("OpenCV script output: {e}"))
}

fn main() -> ExitCode {
    // The detector is a few MB (65535 blob outputs); unoptimised builds
    // (the CI smoke run) build it on the stack before boxing it.
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(run)
        .expect("spawn")
        .join()
        .unwrap_or(ExitCode::FAILURE)
}

fn run() -> ExitCode {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("laserline-compare: {e}");
            return ExitCode::from(2);
        }
    };
    let tmp = std::env::temp_dir().join(format!("laserline-compare-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&tmp) {
        eprintln!("laserline-compare: {}: {e}", tmp.display());
        return ExitCode::from(2);
    }
    let mut json = a.json.as_ref().map(|p| {
        std::fs::File::create(p).unwrap_or_else(|e| {
            eprintln!("laserline-compare: {}: {e}", p.display());
            std::process::exit(2)
        })
    });
    println!(
        "| frame | format | scene | stripe bytes | memscan µs | kernel µs | imageproc µs | OpenCV thr+CC µs | OpenCV full µs | kernel / memscan | imageproc / kernel | OpenCV thr+CC / kernel | OpenCV full / kernel | kernel with defaults µs | defaults / memscan | score only µs | score / memscan |"
    );
    println!("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut failed = false;
    for &(w, h) in &a.sizes {
        let stripe = stripe_rows(h, a.stripe.0, a.stripe.1);
        for &format in &a.formats {
            for &scene in &a.scenes {
                let frames: Vec<Frame> = (0..a.frames)
                    .map(|i| render(w, h, format, stripe, scene, i as u64))
                    .collect();
                let stride = frames[0].stride();
                let mut cfg = Config::new(w as u16, h as u16, format);
                cfg.stripe = Span::new(stripe.0 as u16, stripe.1 as u16);
                cfg.threshold = match scene {
                    Scene::Line => Threshold::Auto,
                    Scene::Noise => Threshold::Fixed(60),
                };
                cfg.min_area = 1;
                // `kernel`: the same work as the peers (plain redness, so all
                // label the same mask); `kernel_defaults`: as the app runs,
                // with its smoothing along the row and ridge across rows.
                let mut full = Box::new(Kernel::new(cfg).expect("valid config"));
                full.process_frame(&frames[0].data, stride, false)
                    .expect("frame");
                let mut det = Box::new(Kernel::new(plain(cfg)).expect("valid config"));
                // Warm-up, and the threshold and blob count of each frame
                // (as in the timed passes: a stream, primed once).
                let mut thresholds = Vec::new();
                let mut blobs = Vec::new();
                let mut overflow = false;
                for _ in 0..2 {
                    thresholds.clear();
                    blobs.clear();
                    for f in &frames {
                        let s = det.process_frame(&f.data, stride, false).expect("frame");
                        thresholds.push(s.threshold);
                        blobs.push(s.blobs_total);
                        overflow |= s.flags.overflow();
                    }
                }
                let mut t = Times {
                    memscan: f64::INFINITY,
                    kernel: f64::INFINITY,
                    kernel_defaults: f64::INFINITY,
                    imageproc: f64::INFINITY,
                    score: f64::INFINITY,
                };
                let mut row = vec![0u8; w];
                let mut scratch = Vec::new();
                let ns = |t0: Instant| t0.elapsed().as_secs_f64() * 1e9 / frames.len() as f64;
                for pass in 0..a.passes {
                    let t0 = Instant::now();
                    let mut sum = 0u64;
                    for f in &frames {
                        sum = sum.wrapping_add(memscan(black_box(f.rows(stripe.0, stripe.1))));
                    }
                    black_box(sum);
                    t.memscan = t.memscan.min(ns(t0));
                    let t0 = Instant::now();
                    for f in &frames {
                        black_box(det.process_frame(black_box(&f.data), stride, false).ok());
                    }
                    t.kernel = t.kernel.min(ns(t0));
                    let t0 = Instant::now();
                    for f in &frames {
                        black_box(full.process_frame(black_box(&f.data), stride, false).ok());
                    }
                    t.kernel_defaults = t.kernel_defaults.min(ns(t0));
                    let t0 = Instant::now();
                    for f in &frames {
                        for y in stripe.0..stripe.1 {
                            let r = black_box(f.rows(y, y + 1));
                            black_box(score_row(format, Channel::Redness, r, &mut row).ok());
                        }
                    }
                    t.score = t.score.min(ns(t0));
                    // imageproc is slow: a third of the passes.
                    if pass % 3 == 0 {
                        let t0 = Instant::now();
                        for (f, &th) in frames.iter().zip(&thresholds) {
                            black_box(imageproc_peer(f, stripe, th, &mut scratch).len());
                        }
                        t.imageproc = t.imageproc.min(ns(t0));
                    }
                }
                let cv = a.opencv.as_ref().map(|script| {
                    run_opencv(script, &tmp, &frames, stripe, &thresholds, &blobs, a.passes)
                });
                let (cv_cc, cv_full, cv_note) = match &cv {
                    Some(Ok(o)) => {
                        if o["blobs_match"] != serde_json::Value::Bool(true) {
                            eprintln!(
                                "laserline-compare: OpenCV's component count differs from the kernel's ({w}x{h} {} {scene:?})",
                                name(format)
                            );
                            failed = true;
                        }
                        (
                            o["threshold_cc_ns_per_frame"].as_f64(),
                            o["full_ns_per_frame"].as_f64(),
                            o["version"].as_str().unwrap_or("?").to_string(),
                        )
                    }
                    Some(Err(e)) => {
                        eprintln!("laserline-compare: OpenCV peer skipped: {e}");
                        (None, None, String::new())
                    }
                    None => (None, None, String::new()),
                };
                let us = |v: f64| format!("{:.1}", v / 1e3);
                let opt = |v: Option<f64>| v.map_or("–".to_string(), us);
                let ratio =
                    |a: Option<f64>, b: f64| a.map_or("–".into(), |a| format!("{:.1}", a / b));
                let bytes = (stripe.1 - stripe.0) * stride;
                let scene_name = match scene {
                    Scene::Line => "line",
                    Scene::Noise => "noise",
                };
                println!(
                    "| {w}x{h} | {} | {scene_name} | {bytes} | {} | {} | {} | {} | {} | {:.2} | {:.1} | {} | {} | {} | {:.2} | {} | {:.2} |",
                    name(format),
                    us(t.memscan),
                    us(t.kernel),
                    us(t.imageproc),
                    opt(cv_cc),
                    opt(cv_full),
                    t.kernel / t.memscan,
                    t.imageproc / t.kernel,
                    ratio(cv_cc, t.kernel),
                    ratio(cv_full, t.kernel),
                    us(t.kernel_defaults),
                    t.kernel_defaults / t.memscan,
                    us(t.score),
                    t.score / t.memscan,
                );
                if let Some(j) = json.as_mut() {
                    let num = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.1}"));
                    let _ = writeln!(
                        j,
                        "{{\"width\":{w},\"height\":{h},\"format\":\"{}\",\"scene\":\"{scene_name}\",\"stripe\":[{},{}],\"stripe_bytes\":{bytes},\"frames\":{},\"passes\":{},\"threshold\":{:?},\"blobs\":{:?},\"overflow\":{overflow},\"memscan_ns\":{:.1},\"kernel_ns\":{:.1},\"kernel_defaults_ns\":{:.1},\"score_ns\":{:.1},\"smooth\":{},\"ridge\":{},\"imageproc_ns\":{:.1},\"opencv_threshold_cc_ns\":{},\"opencv_full_ns\":{},\"opencv\":\"{cv_note}\"}}",
                        name(format),
                        stripe.0,
                        stripe.1,
                        a.frames,
                        a.passes,
                        thresholds,
                        blobs,
                        t.memscan,
                        t.kernel,
                        t.kernel_defaults,
                        t.score,
                        cfg.smooth,
                        cfg.ridge,
                        t.imageproc,
                        num(cv_cc),
                        num(cv_full),
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
