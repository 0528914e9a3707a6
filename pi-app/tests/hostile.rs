//! Hostile input to the `laserline` binary, end to end (project issue 7).
//!
//! These live in the `laserline` package (not in `tests/`) because only
//! there Cargo builds the binary for the test and hands its path over in
//! `CARGO_BIN_EXE_laserline`. Every hostile file is made in a temporary
//! folder at test time; nothing binary is checked in.
//!
//! The contract checked for each: one clear error that names the file or
//! field, the other frames still processed where that makes sense, no
//! decision line for a frame that could not be read, and a non-zero exit
//! status at the end when anything failed.

use image::{ImageFormat, Rgb, RgbImage};
use std::path::{Path, PathBuf};
use std::process::Command;

struct Out {
    code: i32,
    /// The `frame` field of each JSON line on stdout.
    frames: Vec<String>,
    stderr: String,
}

fn laserline(args: &[&str]) -> Out {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(args)
        .output()
        .expect("run laserline");
    let stdout = String::from_utf8(out.stdout).expect("utf-8 stdout");
    let frames = stdout
        .lines()
        .map(|l| {
            let v: serde_json::Value =
                serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l:?}: {e}"));
            assert!(v["decision"].is_string(), "no decision in {l}");
            v["frame"].as_str().expect("frame name").to_string()
        })
        .collect();
    Out {
        code: out.status.code().expect("exit code"),
        frames,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

/// A 64x48 floor with a red line across the default stripe.
fn good_image(w: u32, h: u32) -> RgbImage {
    let line = h * 8 / 10;
    RgbImage::from_fn(w, h, |x, y| {
        if y == line || y == line + 1 {
            Rgb([250, 60, 70])
        } else {
            let n = ((x * 37 + y * 91) % 23) as u8;
            Rgb([150 + n, 130 + n, 105 + n])
        }
    })
}

fn write_image(dir: &Path, name: &str, img: &RgbImage, fmt: ImageFormat) -> PathBuf {
    let path = dir.join(name);
    img.save_with_format(&path, fmt).expect("write image");
    path
}

fn encoded(img: &RgbImage, fmt: ImageFormat) -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, fmt).expect("encode");
    buf.into_inner()
}

/// Replays `good1.png`, the hostile file, `good2.png`, in that order, and
/// checks the contract for a file that cannot be read.
fn bad_file_between_good_ones(name: &str, bytes: &[u8]) -> Out {
    let dir = tempfile::tempdir().unwrap();
    let g1 = write_image(
        dir.path(),
        "good1.png",
        &good_image(64, 48),
        ImageFormat::Png,
    );
    let g2 = write_image(
        dir.path(),
        "good2.png",
        &good_image(64, 48),
        ImageFormat::Png,
    );
    let bad = dir.path().join(name);
    std::fs::write(&bad, bytes).unwrap();
    let out = laserline(&["replay", p(&g1), p(&bad), p(&g2)]);
    assert_eq!(out.code, 1, "exit status; stderr: {}", out.stderr);
    assert_eq!(out.frames, ["good1.png", "good2.png"], "{}", out.stderr);
    assert_eq!(
        out.stderr.lines().filter(|l| l.contains(name)).count(),
        1,
        "one error naming {name}: {}",
        out.stderr
    );
    out
}

#[test]
fn good_frames_give_decisions_and_exit_zero() {
    let dir = tempfile::tempdir().unwrap();
    let g = write_image(dir.path(), "a.png", &good_image(64, 48), ImageFormat::Png);
    let j = write_image(dir.path(), "b.jpg", &good_image(64, 48), ImageFormat::Jpeg);
    let out = laserline(&["replay", p(&g), p(&j)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.frames, ["a.png", "b.jpg"]);
}

#[test]
fn empty_file() {
    let out = bad_file_between_good_ones("empty.png", &[]);
    assert!(out.stderr.contains("empty"), "{}", out.stderr);
}

#[test]
fn truncated_png() {
    let png = encoded(&good_image(64, 48), ImageFormat::Png);
    bad_file_between_good_ones("cut.png", &png[..png.len() / 2]);
}

#[test]
fn jpeg_with_a_corrupt_body() {
    let mut jpg = encoded(&good_image(64, 48), ImageFormat::Jpeg);
    let n = jpg.len();
    // Keep the headers, scramble the entropy-coded body (not the EOI).
    for (i, b) in jpg[n / 2..n - 2].iter_mut().enumerate() {
        *b = (i * 151 + 7) as u8;
    }
    bad_file_between_good_ones("corrupt.jpg", &jpg);
}

#[test]
fn truncated_jpeg() {
    let jpg = encoded(&good_image(64, 48), ImageFormat::Jpeg);
    bad_file_between_good_ones("cut.jpg", &jpg[..jpg.len() * 2 / 3]);
}

#[test]
fn one_by_one_image() {
    // A single pixel cannot hold a blob of the default minimum area (3): the
    // error names the file and the field.
    let one = encoded(&good_image(1, 1), ImageFormat::Png);
    let out = bad_file_between_good_ones("one.png", &one);
    assert!(out.stderr.contains("min-area"), "{}", out.stderr);
}

#[test]
fn image_100000_by_1() {
    let wide = encoded(&good_image(100_000, 1), ImageFormat::Png);
    let out = bad_file_between_good_ones("wide.png", &wide);
    assert!(out.stderr.contains("width"), "{}", out.stderr);
}

#[test]
fn image_whose_size_differs_from_the_previous_frame() {
    let dir = tempfile::tempdir().unwrap();
    write_image(dir.path(), "a.png", &good_image(64, 48), ImageFormat::Png);
    write_image(dir.path(), "b.png", &good_image(32, 24), ImageFormat::Png);
    write_image(dir.path(), "c.png", &good_image(64, 48), ImageFormat::Png);
    let out = laserline(&["replay", p(dir.path())]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert_eq!(out.frames, ["a.png", "c.png"], "{}", out.stderr);
    let errs: Vec<&str> = out.stderr.lines().filter(|l| l.contains("b.png")).collect();
    assert_eq!(errs.len(), 1, "{}", out.stderr);
    assert!(
        errs[0].contains("32x24") && errs[0].contains("64x48"),
        "{}",
        errs[0]
    );
}

#[test]
fn directory_with_non_images_mixed_in() {
    let dir = tempfile::tempdir().unwrap();
    write_image(dir.path(), "a.png", &good_image(64, 48), ImageFormat::Png);
    write_image(dir.path(), "c.jpg", &good_image(64, 48), ImageFormat::Jpeg);
    std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
    std::fs::write(dir.path().join("calibrate.yml"), "h: 22.5\n").unwrap();
    std::fs::create_dir(dir.path().join("sub.png")).unwrap();
    // Files without an image extension are skipped, as in the real data
    // folders (README, calibration record): not a failure.
    let out = laserline(&["replay", p(dir.path())]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.frames, ["a.png", "c.jpg"]);
    // A non-image with an image extension is a frame that cannot be read.
    std::fs::write(dir.path().join("b.png"), "text, not a PNG\n").unwrap();
    let out = laserline(&["replay", p(dir.path())]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert_eq!(out.frames, ["a.png", "c.jpg"]);
    assert_eq!(
        out.stderr.lines().filter(|l| l.contains("b.png")).count(),
        1,
        "{}",
        out.stderr
    );
}

/// A bad option: one error naming the flag, no frame processed, non-zero.
fn bad_option(args: &[&str], field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let g = write_image(dir.path(), "a.png", &good_image(64, 48), ImageFormat::Png);
    let mut all = vec!["replay"];
    all.extend_from_slice(args);
    all.push(p(&g));
    let out = laserline(&all);
    assert_ne!(out.code, 0, "{args:?}");
    assert!(out.frames.is_empty(), "{args:?}: {:?}", out.frames);
    assert!(out.stderr.contains(field), "{args:?}: {}", out.stderr);
}

#[test]
fn negative_area() {
    bad_option(&["--min-area", "-5"], "--min-area");
    bad_option(&["--max-area", "-0.1"], "--max-area");
    // Positive, but 0 once it is the kernel's f32 (found by fuzzing).
    bad_option(&["--max-area", "4e-130"], "--max-area");
}

#[test]
fn stripe_with_top_not_above_bottom() {
    bad_option(&["--stripe", "0.9:0.7"], "--stripe");
    bad_option(&["--stripe", "0.5:0.5"], "--stripe");
}

/// The kernel's line profile takes at most 4096 stripe rows (its sums are
/// 32-bit): a taller stripe is an error naming the flag, not a kernel
/// refusal or an overflow; 4096 rows of the same frame work.
#[test]
fn stripe_taller_than_the_kernel_takes() {
    let dir = tempfile::tempdir().unwrap();
    let tall = write_image(
        dir.path(),
        "tall.png",
        &good_image(4, 5000),
        ImageFormat::Png,
    );
    let out = laserline(&["replay", "--stripe", "0:1", p(&tall)]);
    assert_ne!(out.code, 0);
    assert!(out.frames.is_empty(), "{:?}", out.frames);
    assert!(
        out.stderr.contains("--stripe") && out.stderr.contains("4096"),
        "{}",
        out.stderr
    );
    let out = laserline(&["replay", "--stripe", "0.1808:1", p(&tall)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.frames.len(), 1);
}

#[test]
fn corridor_outside_the_frame() {
    bad_option(&["--corridor", "0.5:1.5"], "--corridor");
    bad_option(&["--corridor", "-0.2:0.5"], "--corridor");
}

#[test]
fn config_file_with_an_unknown_key() {
    let dir = tempfile::tempdir().unwrap();
    let g = write_image(dir.path(), "a.png", &good_image(64, 48), ImageFormat::Png);
    let cfg = dir.path().join("robot.toml");
    std::fs::write(&cfg, "stripe = \"0.70:0.90\"\nstrip = \"0.5:0.6\"\n").unwrap();
    let out = laserline(&["replay", "--config", p(&cfg), p(&g)]);
    assert_ne!(out.code, 0);
    assert!(out.frames.is_empty(), "{:?}", out.frames);
    assert!(
        out.stderr.contains("robot.toml") && out.stderr.contains("strip"),
        "{}",
        out.stderr
    );
}

#[test]
fn calibration_record_with_two_points() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("two.yml");
    let readings: Vec<String> = (0..32).map(|c| (100 - c / 4).to_string()).collect();
    std::fs::write(
        &rec,
        format!(
            "readings: [{}]\ndistances:\n    4: 350\n    20: 650\nh: 22.5\nimage_width: 32\nimage_height: 240\n",
            readings.join(", ")
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["calibrate", "range", "--readings", p(&rec)])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "two points accepted: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        stderr.contains("two.yml") && stderr.contains("distances"),
        "{stderr}"
    );
}
