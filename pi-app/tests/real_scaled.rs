//! The real drive's photographs scaled up to the sizes a Pi camera gives
//! (1640×1232 binned, 2592×1944 and 3280×2464 at full size), written to a
//! temporary folder and never kept: `--stripe auto` must find the same band,
//! scaled, and `replay` say the same as at 640×480.
//!
//! A line is as thick in the image as the optics make it, so it has more
//! rows across it on a sensor with more rows; the band finder's tests are
//! angles for that reason (`laserline_kernel::band`). With them in pixels
//! the 2592×1944 frames showed no line and the stripe fell back to the
//! whole height.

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

/// `replay --stripe auto` on one file: (decision, stripe rows).
fn replay(path: &Path) -> (String, [f64; 2]) {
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

#[test]
fn the_band_and_the_decision_scale_with_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    // A blocked frame (the line on a block's face in the corridor) and a
    // clear one.
    for name in ["img0010", "img0070"] {
        let src = shared().join(format!("data/real/floor-blocks/{name}.jpg"));
        let (want, band) = replay(&src);
        let img = image::open(&src).unwrap().to_rgb8();
        for (w, h) in [(1640u32, 1232u32), (2592, 1944), (3280, 2464)] {
            let big = image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle);
            let path = dir.path().join(format!("{name}_{w}x{h}.png"));
            big.save(&path).unwrap();
            let (got, stripe) = replay(&path);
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
