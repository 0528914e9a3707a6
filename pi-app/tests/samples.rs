//! The README's first command on the shipped sample frames (`samples/`,
//! rendered by the simulator with `truth.json`): every frame gets the
//! decision its ground truth expects, except the dark pipe, which the
//! flat-floor calibration in `samples/floor.json` does not fit: there the
//! product must at least not drive on (`stop`), and that miss is in the
//! README.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn the_readme_command_on_the_samples() {
    check(&[]);
}

/// The same with the floor band from the robot's tilt limits in rows of
/// its build (the simulator's default rig: camera 140 mm, laser 45 mm,
/// meeting the floor 400 mm ahead) instead of a fixed fraction.
#[test]
fn the_samples_with_the_band_from_the_rig() {
    check(&["--rig", "140:45:400", "--floor-tilt", "1.15:1.72"]);
}

fn samples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("samples")
}

/// `replay` on the samples as the README runs it, with `stripe` and
/// `extra` options: its stderr and its JSON lines.
fn replay(stripe: &str, extra: &[&str]) -> (String, Vec<serde_json::Value>) {
    let samples = samples();
    let out = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(["replay", "--nearer", "down", "--stripe", stripe, "--floor"])
        .arg(samples.join("floor.json"))
        .args(extra)
        .arg(&samples)
        .output()
        .expect("run laserline");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (String::from_utf8(out.stderr).unwrap(), lines)
}

fn check(extra: &[&str]) {
    let (_, lines) = replay("0.74:0.86", extra);
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(samples().join("truth.json")).unwrap())
            .unwrap();
    let frames = truth["frames"].as_array().unwrap();
    assert_eq!(lines.len(), frames.len(), "one line per sample frame");
    for (l, t) in lines.iter().zip(frames) {
        let file = t["file"].as_str().unwrap();
        assert_eq!(l["frame"], file);
        let got = l["decision"].as_str().unwrap();
        if file == "07-dark-pipe.png" {
            assert_eq!(got, "stop", "{file}");
        } else {
            assert_eq!(got, t["expected"].as_str().unwrap(), "{file}: {l}");
        }
    }
}

/// A stripe too narrow for the calibrated floor's band (rows 192..197 of
/// these 240) is widened to every row the band lets the floor take, and
/// says so: the floor rows 191.1..192.1, moved by up to 4 % of the height
/// in the middle and 4 % more at the ends (19.2 rows), with 2 % of the
/// height either side. The frames then get what the README's stripe gives.
#[test]
fn a_stripe_too_narrow_for_the_floor_band_is_widened() {
    let (err, narrow) = replay("0.80:0.82", &[]);
    assert!(
        err.contains("stripe rows 192..197 widened to 167..217"),
        "{err}"
    );
    let (_, readme) = replay("0.74:0.86", &[]);
    assert_eq!(narrow.len(), readme.len());
    for (n, r) in narrow.iter().zip(&readme) {
        assert_eq!(n["stripe"], serde_json::json!([167, 217]), "{n}");
        assert_eq!(n["decision"], r["decision"], "{n}");
    }
}
