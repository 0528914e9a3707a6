//! The real drive: 85 photographs of a robot driving through wooden blocks
//! (`../shared/data/real/floor-blocks/`, see its README). Never copied into
//! the repository; read from the shared folder beside the checkout.
//!
//! Expectations were written down by looking at every frame (the line band,
//! rows ~190..300, with the corridor 0.30..0.70 of the width marked), by the
//! rule: the line broken or displaced inside the corridor → not forward; the
//! corridor's line whole and on the floor → forward.
//!
//! * blocked: 3–23 (blocks across the corridor, line jumps onto their faces),
//!   28–37, 40–54;
//! * clear: 57–86 (the end of the drive; a block far behind the line in 57);
//! * not asserted, reported: 2, 24–27, 38, 39, 55, 56 — a block stands
//!   exactly where the laser meets the floor, so the line is neither broken
//!   nor displaced by more than a pixel or two; no line laser can tell these
//!   from a clear floor, and a careful person could call them either way.

use std::path::{Path, PathBuf};
use std::process::Command;

fn shared() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let beside = root.join("../shared");
    if beside.join("data/real").is_dir() {
        return beside;
    }
    if let Ok(p) = std::env::var("LASERLINE_SHARED") {
        return PathBuf::from(p);
    }
    panic!(
        "the real photographs are missing: expected {} (or set LASERLINE_SHARED)",
        beside.display()
    );
}

fn expected(n: u32) -> Option<bool> {
    let blocked = (3..=23).contains(&n) || (28..=37).contains(&n) || (40..=54).contains(&n);
    let clear = (57..=86).contains(&n);
    match (blocked, clear) {
        (true, _) => Some(false),
        (_, true) => Some(true),
        _ => None,
    }
}

/// Runs replay and returns (frame number, decision) per line.
fn replay(args: &[&str]) -> Vec<(u32, String)> {
    replay_in(&shared().join("data/real/floor-blocks"), args)
}

/// As [`replay`], on the frames in `dir` (named as the drive's).
fn replay_in(dir: &Path, args: &[&str]) -> Vec<(u32, String)> {
    decisions(&replay_json(args, dir))
}

/// (frame number, decision) of each of replay's JSON lines, one per frame.
fn decisions(lines: &[serde_json::Value]) -> Vec<(u32, String)> {
    let v: Vec<(u32, String)> = lines
        .iter()
        .map(|j| {
            let frame = j["frame"].as_str().unwrap();
            let n: u32 = frame[3..7].parse().unwrap();
            (n, j["decision"].as_str().unwrap().to_string())
        })
        .collect();
    assert_eq!(v.len(), 85, "one line per frame");
    v
}

fn check(args: &[&str]) {
    check_in(&shared().join("data/real/floor-blocks"), args)
}

/// As [`check`], on the frames in `dir`.
fn check_in(dir: &Path, args: &[&str]) {
    labels_hold(
        &replay_in(dir, args),
        &format!("{} {args:?}", dir.display()),
    );
}

/// Every judged frame of `verdicts` has its label; `what` names the run.
fn labels_hold(verdicts: &[(u32, String)], what: &str) {
    let mut misses = Vec::new();
    let mut unjudged = Vec::new();
    for (n, d) in verdicts {
        let n = *n;
        match expected(n) {
            Some(true) if d != "forward" => {
                misses.push(format!("img{n:04}: {d}, expected forward"))
            }
            Some(false) if d == "forward" => {
                misses.push(format!("img{n:04}: forward, expected not forward"))
            }
            None => unjudged.push(format!("{n}:{d}")),
            _ => {}
        }
    }
    eprintln!("{what}: not judged: {}", unjudged.join(" "));
    assert!(
        misses.is_empty(),
        "{what}: {} misses:\n{}",
        misses.len(),
        misses.join("\n")
    );
}

/// The drive's verdicts must not hang on its exact pixels: every
/// photograph 0.7 and 1.3 times as bright (a camera's exposure from frame
/// to frame), with sensor noise (uniform within ±8 levels), out of focus
/// (a Gaussian blur of 0.8 pixels), recompressed at JPEG quality 50, and
/// moved 8 rows down (a camera mounted a little lower), written to a
/// temporary folder and never kept; with `--stripe auto` every judged
/// frame keeps its label. Measured when written (with OpenCV's versions
/// of the same changes, and with the band given by hand too): none
/// changed a label, nor did a warmer white balance or 8 rows up.
#[test]
fn the_drive_keeps_its_verdicts_through_exposure_noise_blur_and_recompression() {
    let frames = drive_images();
    // Each change a table or a pass over the bytes: this test code is not
    // optimised.
    let scale = |k: f32| {
        let table: Vec<u8> = (0..=255u16)
            .map(|c| (c as f32 * k).round().min(255.0) as u8)
            .collect();
        move |img: &image::RgbImage| {
            let mut o = img.clone();
            for c in o.iter_mut() {
                *c = table[*c as usize];
            }
            o
        }
    };
    // Noise uniform within ±8 levels (a deviation of 4.6), from a fixed
    // generator.
    let noise = |img: &image::RgbImage| {
        let mut o = img.clone();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for c in o.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let n = (state >> 60) as i16 - 8;
            *c = (*c as i16 + n).clamp(0, 255) as u8;
        }
        o
    };
    // Out of focus. `DynamicImage::blur` is not generic, so it runs as
    // the `image` crate was built (optimised), not as this test is.
    let blur = |img: &image::RgbImage| {
        image::DynamicImage::ImageRgb8(img.clone())
            .blur(0.8)
            .to_rgb8()
    };
    let down = |img: &image::RgbImage| {
        let row = img.width() as usize * 3;
        let b: &[u8] = img.as_raw();
        let bytes = [&b[..8 * row], &b[..b.len() - 8 * row]].concat();
        image::RgbImage::from_raw(img.width(), img.height(), bytes).unwrap()
    };
    type Change<'a> = Box<dyn Fn(&image::RgbImage) -> image::RgbImage + 'a>;
    let changes: [(&str, Change); 5] = [
        ("darker", Box::new(scale(0.7))),
        ("brighter", Box::new(scale(1.3))),
        ("noise", Box::new(noise)),
        ("blur", Box::new(blur)),
        ("down", Box::new(down)),
    ];
    for (name, change) in &changes {
        let dir = write_ppm(&frames, change);
        eprintln!("{name}");
        check_in(dir.path(), &["--stripe", "auto"]);
    }
    // Recompressed.
    eprintln!("JPEG quality 50");
    let dir = tempfile::tempdir().unwrap();
    for (stem, img) in &frames {
        let file = std::fs::File::create(dir.path().join(format!("{stem}.jpg"))).unwrap();
        image::codecs::jpeg::JpegEncoder::new_with_quality(std::io::BufWriter::new(file), 50)
            .encode_image(img)
            .unwrap();
    }
    check_in(dir.path(), &["--stripe", "auto"]);
}

#[test]
fn real_drive_with_stripe_auto() {
    check(&["--stripe", "auto"]);
}

#[test]
fn real_drive_with_the_band_given_by_hand() {
    check(&["--stripe", "0.45:0.65"]);
}

#[test]
fn real_drive_at_four_connectivity() {
    check(&["--stripe", "auto", "--connectivity", "4"]);
}

/// The thesis's fixed red threshold on this lit beige floor: the whole floor
/// passes R > 80, the line is lost, and it turns on clear frames. Kept as a
/// measured fact of the baseline, not as a goal.
#[test]
fn thesis_baseline_loses_the_line_on_the_lit_floor() {
    let v = replay(&[
        "--rule",
        "thesis",
        "--channel",
        "red",
        "--threshold",
        "80",
        "--stripe",
        "0.45:0.65",
        "--min-area",
        "101",
        "--max-area",
        "0.0999",
    ]);
    let false_turns = v
        .iter()
        .filter(|(n, d)| expected(*n) == Some(true) && d != "forward")
        .count();
    eprintln!("thesis: {false_turns} of 30 clear frames turned");
    assert!(false_turns > 15);
}

/// As a robot builder deploys it: `calibrate stripe` on the first half of
/// the clear frames (img0057..img0071), then every frame replayed with the
/// stripe it found and `--floor`. The other clear frames (img0072..) and
/// every blocked one were not seen by the calibration.
#[test]
fn real_drive_calibrated_on_half_the_clear_frames() {
    let dir = shared().join("data/real/floor-blocks");
    let frames: Vec<PathBuf> = (57..=71)
        .map(|n| dir.join(format!("img{n:04}.jpg")))
        .collect();
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["calibrate", "stripe"])
        .args(&frames)
        .output()
        .expect("run laserline");
    assert!(
        out.status.success(),
        "calibrate stripe failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tmp = tempfile::tempdir().unwrap();
    let floor = tmp.path().join("floor.json");
    std::fs::write(&floor, &out.stdout).unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stripe = j["stripe_fractions"].as_str().unwrap().to_string();
    check(&["--stripe", &stripe, "--floor", floor.to_str().unwrap()]);
    // With the band found from the frames instead: once found, it is
    // widened to every row the floor band allows, said once on stderr.
    check(&["--stripe", "auto", "--floor", floor.to_str().unwrap()]);
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["replay", "--stripe", "auto", "--floor"])
        .arg(&floor)
        .arg(&dir)
        .output()
        .expect("run laserline");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("widened to").count(), 1, "{err}");
}

/// With the default stripe (70–90 % of the height) the drive's line lies
/// above it, and the verdicts are about the floor's texture: `replay` says
/// so once, naming the rows and the flag, and is silent when the stripe
/// holds the line.
#[test]
fn a_stripe_that_misses_the_line_is_named() {
    let dir = shared().join("data/real/floor-blocks");
    let stderr = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
            .arg("replay")
            .args(args)
            .arg(dir.join("img0070.jpg"))
            .arg(dir.join("img0071.jpg"))
            .output()
            .expect("run laserline");
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = stderr(&[]);
    assert_eq!(err.matches("lies in rows").count(), 1, "{err}");
    assert!(err.contains("img0070.jpg"), "{err}");
    assert!(err.contains("--stripe 0.70:0.90 (rows 336..432)"), "{err}");
    assert!(err.contains("`--stripe auto`"), "{err}");
    for ok in [&["--stripe", "0.45:0.65"][..], &["--stripe", "auto"]] {
        let err = stderr(ok);
        assert!(!err.contains("lies in rows"), "{ok:?}: {err}");
    }
    // With a calibrated floor the stripe is widened to where the floor may
    // be, which holds the line: nothing to say about the default stripe.
    let cal = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["calibrate", "stripe"])
        .args((57..=61).map(|n| dir.join(format!("img{n:04}.jpg"))))
        .output()
        .expect("run laserline");
    assert!(cal.status.success());
    let tmp = tempfile::tempdir().unwrap();
    let floor = tmp.path().join("floor.json");
    std::fs::write(&floor, &cal.stdout).unwrap();
    let err = stderr(&["--floor", floor.to_str().unwrap()]);
    assert!(!err.contains("lies in rows"), "{err}");
    assert!(err.contains("widened to"), "{err}");
}

/// The drive's photographs, in order.
fn drive_frames(src: &Path) -> Vec<PathBuf> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(src)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    names.sort();
    names
}

/// A camera's colour balance and tone curve must not move `--stripe auto`
/// off the line. A cooler white balance (red × 0.8, blue × 1.2) or a
/// gamma of 0.7 lets a red thing far above the line (rows 0–20, the line
/// at 245–280) pass the band finder's tests in a few columns of some
/// frames; its 2nd percentile then took the stripe to row 0, every
/// frame's stripe held the upper image as well, and the kernel took twice
/// as long (OpenCV's versions of the two: 397 and 497 µs a frame against
/// 200). Before the fences this failed on the first frame of the cooler
/// drive (stripe rows 0–310). Now the band leaves out
/// peaks far from the quartiles of all of them
/// (`laserline_kernel::band::FENCE_IQR`): the stripe keeps to the line,
/// and every judged frame keeps its label.
#[test]
fn the_auto_stripe_stays_on_the_line_through_white_balance_and_gamma() {
    let frames = drive_images();
    let gamma: Vec<u8> = (0..=255u16)
        .map(|c| (255.0 * (c as f32 / 255.0).powf(0.7)).round() as u8)
        .collect();
    // Each pixel changed in place.
    fn per_pixel(f: impl Fn(&mut image::Rgb<u8>)) -> impl Fn(&image::RgbImage) -> image::RgbImage {
        move |img| {
            let mut o = img.clone();
            o.pixels_mut().for_each(&f);
            o
        }
    }
    type Change<'a> = Box<dyn Fn(&image::RgbImage) -> image::RgbImage + 'a>;
    let changes: [(&str, Change); 2] = [
        (
            "cooler",
            Box::new(per_pixel(|p| {
                p[0] = (p[0] as f32 * 0.8).round() as u8;
                p[2] = (p[2] as f32 * 1.2).round().min(255.0) as u8;
            })),
        ),
        (
            "gamma 0.7",
            Box::new(per_pixel(|p| {
                p.0.iter_mut().for_each(|c| *c = gamma[*c as usize])
            })),
        ),
    ];
    for (name, change) in &changes {
        let dir = write_ppm(&frames, change);
        let lines = replay_json(&["--stripe", "auto"], dir.path());
        let verdicts = decisions(&lines);
        for j in &lines {
            let top = j["stripe"][0].as_u64().unwrap();
            assert!(
                (150..230).contains(&top),
                "{name}: {}: stripe {} does not keep to the line",
                j["frame"],
                j["stripe"]
            );
        }
        labels_hold(&verdicts, &format!("{name} --stripe auto"));
    }
}

/// The drive's photographs, decoded, with their file stems.
fn drive_images() -> Vec<(String, image::RgbImage)> {
    drive_frames(&shared().join("data/real/floor-blocks"))
        .iter()
        .map(|p| {
            let stem = p.file_stem().unwrap().to_str().unwrap().to_string();
            (stem, image::open(p).unwrap().to_rgb8())
        })
        .collect()
}

/// `frames` changed by `change`, written as PPM (nothing to compress,
/// quick to write) to a temporary folder under their stems.
fn write_ppm(
    frames: &[(String, image::RgbImage)],
    change: impl Fn(&image::RgbImage) -> image::RgbImage,
) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (stem, img) in frames {
        change(img)
            .save(dir.path().join(format!("{stem}.ppm")))
            .unwrap();
    }
    dir
}

/// `replay ARGS DIR`, the JSON line of each frame.
fn replay_json(args: &[&str], dir: &Path) -> Vec<serde_json::Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["replay", "--quiet"])
        .args(args)
        .arg(dir)
        .output()
        .expect("run laserline");
    assert!(
        out.status.success(),
        "replay {}: {}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Every frame of the drive mirrored left to right (written to a
/// temporary folder, never kept) must get the mirrored verdict: the other
/// turn, the gaps at the mirrored columns, the same coverage, threshold
/// and stripe. Nothing in the physics prefers a side. The floor's
/// candidate lines were drawn from the left only, and a frame with the
/// floor in two short stretches either side of a block (img0048) found
/// a steep line through the block in one orientation and the floor in
/// the other.
#[test]
fn a_mirrored_drive_gets_mirrored_verdicts() {
    let src = shared().join("data/real/floor-blocks");
    let dir = tempfile::tempdir().unwrap();
    let names = drive_frames(&src);
    for p in &names {
        let img = image::open(p).unwrap().to_rgb8();
        let m = image::imageops::flip_horizontal(&img);
        let stem = p.file_stem().unwrap().to_str().unwrap();
        m.save(dir.path().join(format!("{stem}.png"))).unwrap();
    }
    let args = ["--stripe", "auto"];
    let a = replay_json(&args, &src);
    let b = replay_json(&args, dir.path());
    assert_eq!(a.len(), 85);
    assert_eq!(b.len(), 85);
    let mut misses = Vec::new();
    for (x, y) in a.iter().zip(&b) {
        let w = 640;
        let turn = |d: &str| match d {
            "left" => "right".to_string(),
            "right" => "left".to_string(),
            d => d.to_string(),
        };
        let gaps = |v: &serde_json::Value, mirror: bool| -> Vec<(i64, i64, String)> {
            let mut g: Vec<_> = v["gaps"]
                .as_array()
                .unwrap()
                .iter()
                .map(|g| {
                    let (l, r) = (g["left"].as_i64().unwrap(), g["right"].as_i64().unwrap());
                    let (l, r) = if mirror { (w - r, w - l) } else { (l, r) };
                    (l, r, g["kind"].as_str().unwrap().to_string())
                })
                .collect();
            g.sort();
            g
        };
        let same = turn(x["decision"].as_str().unwrap()) == y["decision"].as_str().unwrap()
            && gaps(x, true) == gaps(y, false)
            && x["threshold"] == y["threshold"]
            && x["stripe"] == y["stripe"]
            && (x["line_coverage"].as_f64().unwrap() - y["line_coverage"].as_f64().unwrap()).abs()
                < 1e-6;
        if !same {
            misses.push(format!(
                "{}: {} {:?} against mirrored {} {:?}",
                x["frame"],
                x["decision"],
                gaps(x, true),
                y["decision"],
                gaps(y, false)
            ));
        }
    }
    assert!(
        misses.is_empty(),
        "{args:?}: {} frames not mirrored:\n{}",
        misses.len(),
        misses.join("\n")
    );
}

/// `replay --stripe auto` on one file: (decision, stripe rows).
fn replay_one(path: &Path) -> (String, [f64; 2]) {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["replay", "--stripe", "auto"])
        .arg(path)
        .output()
        .expect("run laserline");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "replay {}: {stderr}", path.display());
    assert!(
        !stderr.contains("no thin laser line"),
        "{}: {stderr}",
        path.display()
    );
    let j: serde_json::Value =
        serde_json::from_str(String::from_utf8(out.stdout).unwrap().trim()).unwrap();
    let s = &j["stripe"];
    (
        j["decision"].as_str().unwrap().to_string(),
        [s[0].as_f64().unwrap(), s[1].as_f64().unwrap()],
    )
}

/// The real drive's photographs scaled up to the sizes a Pi camera gives
/// (1640×1232 binned, 2592×1944 and 3280×2464 at full size), written to a
/// temporary folder and never kept: `--stripe auto` must find the same band,
/// scaled, and `replay` say the same as at 640×480.
///
/// A line is as thick in the image as the optics make it, so it has more
/// rows across it on a sensor with more rows; the band finder's tests are
/// angles for that reason (`laserline_kernel::band`). With them in pixels
/// the 2592×1944 frames showed no line and the stripe fell back to the
/// whole height.
#[test]
fn the_band_and_the_decision_scale_with_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    // A blocked frame (the line on a block's face in the corridor) and a
    // clear one.
    for name in ["img0010", "img0070"] {
        let src = shared().join(format!("data/real/floor-blocks/{name}.jpg"));
        let (want, band) = replay_one(&src);
        let img = image::open(&src).unwrap().to_rgb8();
        for (w, h) in [(1640u32, 1232u32), (2592, 1944), (3280, 2464)] {
            let big = image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle);
            let path = dir.path().join(format!("{name}_{w}x{h}.png"));
            big.save(&path).unwrap();
            let (got, stripe) = replay_one(&path);
            assert_eq!(got, want, "{name} at {w}x{h}");
            // The band's rows scale with the height, within 5 % of it (the
            // margin the band adds for obstacles). Measured: within 0.3 %
            // for img0010; img0070's top 2.1–3.5 % lower, its 2nd percentile
            // set by the few columns where the line climbs a block at the
            // frame's left edge. With the tests in pixels the 1640×1232
            // bands reached 10 % and 43 % of the height higher, and the
            // larger frames' fell back to the whole height.
            let k = h as f64 / img.height() as f64;
            let slack = 0.05 * h as f64;
            for (a, b) in stripe.iter().zip(band) {
                assert!(
                    (a - b * k).abs() <= slack,
                    "{name} at {w}x{h}: stripe {stripe:?}, {band:?} at 640x480 scaled {:?}",
                    band.map(|r| r * k)
                );
            }
        }
    }
}
