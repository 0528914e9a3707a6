//! `laserline bench` through the binary: the JSON object of
//! `../shared/DESIGN.md` §4 (field names and sanity of the numbers, never
//! a timed assertion), `--as yuyv`, `--stripe auto`, and its errors.

use image::{Rgb, RgbImage};
use std::path::Path;
use std::process::Command;

/// A 64x48 frame with a red line on rows 30-31 (a gap at columns 20-27).
fn frame(dir: &Path, name: &str) {
    let mut img = RgbImage::from_pixel(64, 48, Rgb([120, 110, 100]));
    for x in (0..64).filter(|x| !(20..28).contains(x)) {
        for y in 30..32 {
            img.put_pixel(x, y, Rgb([250, 60, 50]));
        }
    }
    img.save(dir.join(name)).expect("write frame");
}

/// A folder with two such frames.
fn two_frames() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    frame(dir.path(), "a.png");
    frame(dir.path(), "b.png");
    dir
}

fn bench(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .arg("bench")
        .args(args)
        .output()
        .expect("run laserline");
    (
        out.status.code().expect("exit code"),
        String::from_utf8(out.stdout).expect("utf-8"),
        String::from_utf8(out.stderr).expect("utf-8"),
    )
}

#[test]
fn prints_the_design_fields_for_rgb_and_yuyv() {
    let dir = two_frames();
    let d = dir.path().to_str().unwrap();
    for (extra, format, bytes_per_px) in [(None, "rgb24", 3), (Some("yuyv"), "yuyv", 2)] {
        let mut args = vec!["--stripe", "0.50:0.75", "--passes", "2", d];
        if let Some(f) = extra {
            args.splice(0..0, ["--as", f]);
        }
        let (code, out, err) = bench(&args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out.lines().count(), 1, "one JSON object: {out}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
        assert_eq!(v["frames"], 2);
        assert_eq!(v["width"], 64);
        assert_eq!(v["stripe_rows"], 12);
        assert_eq!(v["format"], format);
        assert_eq!(v["stripe_bytes"], 12 * 64 * bytes_per_px);
        let (k, m) = (
            v["kernel_ns_per_frame"].as_f64().unwrap(),
            v["memscan_ns_per_frame"].as_f64().unwrap(),
        );
        assert!(k > 0.0 && m > 0.0, "{v}");
        // The score stage alone is part of the kernel's work.
        assert!(v["score_ns_per_frame"].as_f64().unwrap() > 0.0, "{v}");
        let ratio = v["ratio"].as_f64().unwrap();
        assert!((ratio - k / m).abs() <= 1e-9 * ratio, "{v}");
        assert!(v["kernel_state_bytes"].as_u64().unwrap() > 0);
    }
}

/// `--copies`: each frame held several times; `frames` still counts the
/// files, `copies` says how many of each were timed, and stderr says how
/// much memory that is.
#[test]
fn copies_multiply_the_frames_timed_not_the_files() {
    let dir = two_frames();
    let d = dir.path().to_str().unwrap();
    let (code, out, err) = bench(&["--stripe", "0.50:0.75", "--passes", "2", "--copies", "3", d]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(
        (v["frames"].as_u64(), v["copies"].as_u64()),
        (Some(2), Some(3)),
        "{v}"
    );
    assert!(v["kernel_ns_per_frame"].as_f64().unwrap() > 0.0, "{v}");
    assert!(err.contains("2 frames x 3 copies"), "{err}");
    // One copy (the default) says so too, and prints nothing on stderr.
    let (code, out, err) = bench(&["--stripe", "0.50:0.75", "--passes", "1", d]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(v["copies"], 1);
    assert!(err.is_empty(), "{err}");
}

#[test]
fn stripe_auto_finds_the_line_band() {
    let dir = tempfile::tempdir().unwrap();
    frame(dir.path(), "a.png");
    let (code, out, err) = bench(&[
        "--stripe",
        "auto",
        "--passes",
        "1",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let rows = v["stripe_rows"].as_u64().unwrap();
    // The band around rows 30-31 plus its margin, not the whole height.
    assert!((2..48).contains(&rows), "{v}");
}

#[test]
fn mixed_sizes_and_no_frames_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    frame(dir.path(), "a.png");
    RgbImage::new(32, 24)
        .save(dir.path().join("small.png"))
        .unwrap();
    let (code, out, err) = bench(&["--passes", "1", dir.path().to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(out.is_empty());
    assert!(
        err.contains("small.png") && err.contains("one size"),
        "{err}"
    );
    let empty = tempfile::tempdir().unwrap();
    let (code, _, err) = bench(&[empty.path().to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("no image files"), "{err}");
    let (code, _, err) = bench(&["--passes", "0", dir.path().join("a.png").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--passes"), "{err}");
    let (code, _, err) = bench(&["--copies", "0", dir.path().join("a.png").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--copies"), "{err}");
}
