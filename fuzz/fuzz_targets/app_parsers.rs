//! Target 3: the app's parsers, through the `laserline` library target.
//!
//! The first byte picks the parser, the rest is its input:
//! * 0 — the option value parsers (`A:B` fractions, channel, threshold,
//!   tilt, rig) and `Span::from_fractions` on what they accept;
//! * 1 — a whole command line of detector flags (clap, `DetectArgs`), turned
//!   into a kernel configuration for an arbitrary frame size: whatever the
//!   options layer accepts must give a stripe and corridor inside the frame,
//!   and a positive floor band (or an error naming its flag);
//! * 2 — image file bytes (PNG, JPEG, PPM/PGM headers and bodies) through
//!   `frames::decode`, the path `replay` reads files with, then the kernel on
//!   the decoded frame as `replay` runs it;
//! * 3 — a `--config` file's bytes through `config_file::merge` for a
//!   `replay` with the detector flags: an error names `--config` and the
//!   file; what it accepts comes only from known keys, keeps the command
//!   line's own arguments, and parses or fails like the same flags typed;
//! * 4 — a calibration record's text (YAML) through `record::parse_record`
//!   (`calibrate range`): an error starts with the file's name; a record it
//!   accepts has a positive baseline and enough samples, each finite, from
//!   measured columns inside the image in order; and both range fits run on
//!   it without a panic, a fit they return being finite;
//! * 5 — a `--floor` file's text (`calibrate stripe`'s JSON) through
//!   `Floor::parse`, then as the app applies it: the band (plain, or from
//!   `--floor-tilt` and `--rig`), the rows it widens the stripe to, the
//!   steering's prior and peaks (`Floor::band` and `Floor::set_on`, which
//!   the app calls; refusals are errors naming the file), and a
//!   frame judged against it: a blank frame stops, having no line;
//! * 6 — a `--range` model's text (`calibrate range`'s JSON) through
//!   `RangeArgs::parse`: an error starts with `--range` and the file; a
//!   model it accepts gives, on any row of a frame, no distance or a
//!   finite positive one, and its per-column ranges and scan block for a
//!   line profile are finite.
#![no_main]

use clap::Parser;
use laserline::frames;
use laserline::options::{self, DetectArgs};
use laserline::record;
use laserline_fuzz::Bytes;
use laserline_kernel::{ConfigError, Detector, PixelFormat, Span};
use libfuzzer_sys::fuzz_target;

/// The app's detector capacities (`replay::AppDetector`).
type AppDetector = Detector<4096, 2048, 4096, 1024>;

/// `laserline replay` as far as `--config` sees it: the detector flags.
#[derive(Parser, Debug)]
struct Top {
    #[command(subcommand)]
    cmd: Sub,
}

#[derive(clap::Subcommand, Debug)]
enum Sub {
    Replay {
        #[command(flatten)]
        detect: DetectArgs,
        #[arg(long)]
        config: Option<String>,
        paths: Vec<String>,
    },
}

const FLAGS: [&str; 13] = [
    "--stripe",
    "--corridor",
    "--channel",
    "--threshold",
    "--min-area",
    "--max-area",
    "--connectivity",
    "--blobs",
    "--floor-band",
    "--floor-tilt",
    "--rig",
    "--hfov",
    "--floor",
];

fn value_parsers(data: &[u8]) {
    let s = String::from_utf8_lossy(data);
    let mut parts = s.splitn(2, '\0');
    let v = parts.next().unwrap_or("");
    let n = parts.next().map_or(0, |r| r.len() as u16);
    if let Ok((a, b)) = options::parse_fractions("stripe", v) {
        assert!(
            a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= 1.0,
            "{v:?}"
        );
        if n > 0 {
            let sp = Span::from_fractions(a, b, n).expect("accepted fractions give a span");
            assert!(sp.start < sp.end && sp.end <= n, "{v:?} of {n}: {sp:?}");
        }
    } else if let Err(e) = options::parse_fractions("corridor", v) {
        assert!(e.to_string().contains("--corridor"), "{e}");
    }
    if let Err(e) = options::parse_channel(v) {
        assert!(e.to_string().contains("--channel"), "{e}");
    }
    if let Err(e) = options::parse_threshold(v) {
        assert!(e.to_string().contains("--threshold"), "{e}");
    }
    match options::parse_tilt(v) {
        Ok((p, r)) => assert!(p > 0.0 && p < 0.53 && r > 0.0 && r < 0.53, "{v:?}"),
        Err(e) => assert!(e.to_string().contains("--floor-tilt"), "{e}"),
    }
    match options::parse_rig(v) {
        Ok((c, l, f)) => assert!(c > 0.0 && l > 0.0 && f > 0.0 && c != l, "{v:?}"),
        Err(e) => assert!(e.to_string().contains("--rig"), "{e}"),
    }
}

fn command_line(data: &[u8]) {
    let mut b = Bytes::new(data);
    let (w, h) = (b.u16() as u32 * 3, b.u16() as u32);
    let format = if b.u8() & 1 == 0 {
        PixelFormat::Rgb24
    } else {
        PixelFormat::Gray8
    };
    let rest = String::from_utf8_lossy(b.rest()).into_owned();
    let mut argv: Vec<String> = Vec::new();
    for (i, tok) in rest.split('\0').enumerate() {
        if i % 2 == 0 {
            let k = tok.bytes().next().unwrap_or(0) as usize;
            argv.push(FLAGS[k % FLAGS.len()].to_string());
        } else {
            argv.push(tok.to_string());
        }
    }
    let flags: Vec<&str> = argv.iter().map(String::as_str).collect();
    let Ok(d) = options::parse_flags(&flags) else {
        return;
    };
    if d.validate().is_err() {
        assert!(
            d.config(w.max(1), h.max(1), format, None).is_err(),
            "config after failed validate"
        );
        return;
    }
    let Ok(cfg) = d.config(w, h, format, None) else {
        return;
    };
    // The floor band, for a calibration with the line across the middle:
    // a positive finite band, or an error naming the flag at fault.
    let rows = vec![Some(h as f32 / 2.0); cfg.width as usize];
    match d.floor_band(&rows, cfg.width, cfg.height) {
        Ok(band) => assert!(
            band.middle.is_finite()
                && band.middle > 0.0
                && band.ends.is_finite()
                && band.ends > 0.0,
            "{argv:?}: {band:?}"
        ),
        Err(e) => assert!(
            ["--rig", "--floor-tilt", "--floor-band", "--hfov", "--floor"]
                .iter()
                .any(|f| e.to_string().contains(f)),
            "{argv:?}: {e}"
        ),
    }
    // What the options layer accepts fits the frame.
    assert!(
        cfg.stripe.start < cfg.stripe.end && cfg.stripe.end as u32 <= h,
        "{argv:?}: {cfg:?}"
    );
    assert!(
        cfg.corridor.start < cfg.corridor.end && cfg.corridor.end as u32 <= w,
        "{argv:?}: {cfg:?}"
    );
    if w as usize * h as usize > 1 << 20 {
        return;
    }
    match AppDetector::new(cfg) {
        Ok(mut det) => {
            let frame = vec![77u8; format.row_bytes(w as usize) * h as usize];
            det.process_frame(&frame, format.row_bytes(w as usize), true)
                .expect("a whole frame of the configured size");
        }
        Err(e) => assert!(
            matches!(
                e,
                ConfigError::Width { .. }
                    | ConfigError::Height
                    | ConfigError::Channel
                    | ConfigError::MinArea
            ),
            "{argv:?}: options gave a config the kernel refuses: {e}"
        ),
    }
}

fn config_file(data: &[u8]) {
    use clap::CommandFactory;
    use std::ffi::OsString;
    let path = std::env::temp_dir().join(format!("laserline-fuzz-{}.toml", std::process::id()));
    std::fs::write(&path, data).expect("temp file");
    let p = path.to_string_lossy().into_owned();
    let args: Vec<OsString> = ["laserline", "replay", "--config", &p, "frame.png"]
        .iter()
        .map(OsString::from)
        .collect();
    let cmd = Top::command();
    let merged = laserline::config_file::merge(&cmd, args.clone());
    // `merge` has read the file; leave nothing behind in the temp dir.
    let _ = std::fs::remove_file(&path);
    let (out, from) = match merged {
        Ok(v) => v,
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("--config") && m.contains(&p), "{m}");
            return;
        }
    };
    // The command line's own arguments, in order, after the subcommand.
    assert_eq!(&out[..2], &args[..2]);
    assert_eq!(&out[out.len() - 3..], &args[2..]);
    let sub = cmd.find_subcommand("replay").expect("replay");
    for k in &from.keys {
        assert!(
            sub.get_arguments()
                .any(|a| a.get_long() == Some(k.as_str())),
            "{k}: not a flag of replay"
        );
    }
    // The merged flags parse (or fail) as typed flags would; a failure's
    // message, explained, points at the key and the file.
    match Top::try_parse_from(&out) {
        Ok(Top {
            cmd: Sub::Replay { detect, paths, .. },
        }) => {
            assert_eq!(paths, ["frame.png"]);
            if let Err(e) = detect.validate() {
                let msg = e.to_string();
                let m = from.explain(&msg);
                // `--k` as a whole flag, not the start of a longer one.
                let names = |k: &str| {
                    let f = format!("--{k}");
                    msg.match_indices(&f).any(|(i, _)| {
                        !msg[i + f.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '-')
                    })
                };
                assert!(m.starts_with(&msg), "{m}");
                if from.keys.iter().any(|k| names(k)) {
                    assert!(m.contains(&p), "{m}");
                }
            }
        }
        Err(_) => {}
    }
}

fn calibration_record(data: &[u8]) {
    use laserline_kernel::range::{self, LaserSide};
    // The first byte picks `--side`: auto, above or below.
    let Some((&side, text)) = data.split_first() else {
        return;
    };
    let side = match side % 3 {
        0 => None,
        1 => Some(LaserSide::Above),
        _ => Some(LaserSide::Below),
    };
    let text = String::from_utf8_lossy(text);
    let cal = match record::parse_record(&text, "rec.yml", side) {
        Ok(cal) => cal,
        Err(e) => {
            let m = format!("{e:#}");
            assert!(m.starts_with("rec.yml: "), "{m}");
            return;
        }
    };
    assert!(cal.h.is_finite() && cal.h > 0.0, "h {}", cal.h);
    assert!(cal.samples.len() >= range::MIN_SAMPLES);
    assert_eq!(cal.columns.len(), cal.samples.len());
    assert!(
        cal.columns.windows(2).all(|w| w[0] < w[1]),
        "{:?}",
        cal.columns
    );
    for s in &cal.samples {
        assert!(
            s.pfc.is_finite() && s.distance.is_finite() && s.distance > 0.0,
            "{s:?}"
        );
    }
    for fit in [range::fit_minimax, range::fit_angle] {
        if let Ok(f) = fit(cal.h, &cal.samples) {
            assert!(f.rpc.is_finite() && f.ro.is_finite(), "{f:?}");
            for s in &cal.samples {
                let _ = f.residual(cal.h, s);
            }
            let _ = f.max_rel_error(cal.h, &cal.samples);
        }
    }
}

fn floor_file(data: &[u8]) {
    use laserline::floor::Floor;
    use laserline_kernel::decide::{Decision, Steering, SteeringParams};
    // The first byte picks the band's flags.
    let Some((&flags, text)) = data.split_first() else {
        return;
    };
    let path = std::path::Path::new("floor.json");
    let f = match Floor::parse(path, &String::from_utf8_lossy(text)) {
        Ok(f) => f,
        Err(e) => {
            let m = format!("{e:#}");
            assert!(m.starts_with("--floor floor.json: "), "{m}");
            return;
        }
    };
    let (width, height) = (f.file.width, f.file.height);
    // Degrees and millimetres: the simulator's usual build.
    let tilt = [
        "--floor",
        "floor.json",
        "--floor-tilt",
        "1.2:1.2",
        "--rig",
        "90:40:420",
        "--nearer",
        "down",
    ];
    let d = options::test_args(if flags & 1 != 0 { &tilt } else { &[] });
    // The blank frame below is allocated: keep one run small.
    if width as u64 * height as u64 > 1 << 20 {
        return;
    }
    let Ok(cfg) = d.config(width, height, PixelFormat::Rgb24, None) else {
        return; // a frame size the kernel refuses, for any floor
    };
    // As the app applies it (`Pipeline::prepare`): the band and the rows
    // it widens the stripe to, then the steering's prior and peaks.
    let (band, need) = match f.band(&d, &cfg) {
        Ok(b) => b,
        Err(e) => {
            let m = e.to_string();
            assert!(m.starts_with("--floor") || m.starts_with("--rig"), "{m}");
            return;
        }
    };
    if let Some(s) = need {
        assert!(s.start < s.end && s.end <= cfg.height, "{s:?}");
    }
    let mut steering = Steering::<4096>::new(SteeringParams::default());
    if let Err(e) = f.set_on(&mut steering, &cfg, band) {
        let m = e.to_string();
        assert!(m.starts_with("--floor floor.json: "), "{m}");
        return;
    }
    // A blank frame has no line: whatever the floor, it stops.
    let Ok(mut det) = AppDetector::new(cfg) else {
        return;
    };
    let stride = PixelFormat::Rgb24.row_bytes(cfg.width as usize);
    let frame = vec![0u8; stride * cfg.height as usize];
    let s = det
        .process_frame(&frame, stride, true)
        .expect("a frame of the configured size");
    let v = steering.decide(det.profile(), &s, &cfg);
    assert_eq!(v.decision, Decision::Stop, "{v:?}");
    // The line drawn on the calibrated rows: whatever is decided, the
    // verdict's numbers are fractions.
    let mut frame = frame;
    for x in 0..cfg.width as usize {
        if let Some(r) = f.row(x as u16) {
            let o = r as usize * stride + 3 * x;
            frame[o..o + 3].copy_from_slice(&[255, 40, 40]);
        }
    }
    let s = det
        .process_frame(&frame, stride, true)
        .expect("a frame of the configured size");
    let v = steering.decide(det.profile(), &s, &cfg);
    for f in [v.line_coverage, v.free_left, v.free_right] {
        assert!((0.0..=1.0).contains(&f), "{v:?}");
    }
}

fn range_model(data: &[u8]) {
    use laserline::ranges::{RangeArgs, Side};
    use laserline_kernel::range::Ranging;
    use laserline_kernel::runs::Run;
    use laserline_kernel::LineProfile;
    // The first byte picks the laser's side and the scan block.
    let Some((&flags, text)) = data.split_first() else {
        return;
    };
    let a = RangeArgs {
        range: Some("range.json".into()),
        laser_side: if flags & 1 != 0 {
            Side::Below
        } else {
            Side::Above
        },
        scan: flags & 2 != 0,
    };
    let r = match a.parse("range.json", &String::from_utf8_lossy(text)) {
        Ok(r) => r,
        Err(e) => {
            let m = format!("{e:#}");
            assert!(m.starts_with("--range range.json: "), "{m}");
            return;
        }
    };
    for height in [2u16, 240, 1232] {
        let m = r.model(height);
        for k in 0..=64 {
            let row = k as f32 * (height - 1) as f32 / 64.0;
            if let Some(d) = m.distance(row) {
                assert!(d.is_finite() && d > 0.0, "{m:?} row {row}: {d}");
            }
        }
    }
    // A line on a different row in each of 16 columns of a 240-row frame.
    let mut p: LineProfile<16> = LineProfile::new();
    p.reset(16, 0, 0);
    for y in 0..240u16 {
        let x = (y / 15) as usize;
        let mut scores = [0u8; 16];
        scores[x] = 200;
        let run = [Run {
            start: x as u16,
            end: x as u16 + 1,
        }];
        p.push_row(y, &scores, &run, 10);
    }
    p.finish();
    let f = r.frame(&p, 240);
    assert_eq!(f.ranges_mm.len(), 16);
    for d in f.ranges_mm.iter().flatten() {
        assert!(d.is_finite() && *d > 0.0, "{d}");
    }
    if let Some(s) = f.scan {
        assert!(s.angle_min <= s.angle_max && s.ranges.len() == 16, "{s:?}");
        for d in s.ranges.iter().flatten() {
            assert!(d.is_finite() && *d > 0.0, "{d}");
        }
    }
}

fn image_bytes(data: &[u8]) {
    let Ok(frame) = frames::decode(data) else {
        return;
    };
    assert!(frame.width > 0 && frame.height > 0);
    assert_eq!(
        frame.data.len(),
        frame.stride() * frame.height as usize,
        "decoded size"
    );
    let d = options::test_args(&["--min-area", "1"]);
    let cfg = match d.config(frame.width, frame.height, frame.format, None) {
        Ok(cfg) => cfg,
        Err(e) => {
            // Refused only when the frame is too large for the kernel: a
            // side over 65535, or the default stripe (20 % of the height)
            // over the line profile's 4096 rows, an error naming --stripe.
            let e = e.to_string();
            assert!(
                frame.width > u16::MAX as u32
                    || frame.height > u16::MAX as u32
                    || (e.starts_with("--stripe")
                        && frame.height as usize * 2
                            >= 10 * (laserline_kernel::line::MAX_ROWS as usize - 1)),
                "{}x{}: options refused a decoded frame: {e}",
                frame.width,
                frame.height
            );
            return;
        }
    };
    let Ok(mut det) = AppDetector::new(cfg) else {
        return;
    };
    det.process_frame(&frame.data, frame.stride(), true)
        .expect("a decoded frame is processable");
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    match sel % 7 {
        0 => value_parsers(rest),
        1 => command_line(rest),
        2 => image_bytes(rest),
        3 => config_file(rest),
        4 => calibration_record(rest),
        5 => floor_file(rest),
        _ => range_model(rest),
    }
});
