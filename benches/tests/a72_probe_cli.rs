//! `laserline-a72-probe` through the binary, on frames `laserline-frames`
//! writes: the checksum `benches/a72_estimate.sh` compares between the
//! native and the emulated run is deterministic, and `--decide` runs the
//! steering decision too (its checksum folds in every decision).

use std::path::PathBuf;
use std::process::{Command, Output};

/// The stdout of a run that must have succeeded (its stderr otherwise).
fn succeeded(out: std::io::Result<Output>, what: &str) -> Vec<u8> {
    let out = out.unwrap_or_else(|e| panic!("run {what}: {e}"));
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Two raw 160x120 RGB24 line frames in a fresh folder.
fn frames(name: &str) -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    succeeded(
        Command::new(env!("CARGO_BIN_EXE_laserline-frames"))
            .args(["--out", dir.to_str().unwrap(), "--size", "160x120"])
            .args([
                "--count", "2", "--scene", "line", "--stripe", "0.7:0.9", "--raw",
            ])
            .output(),
        "laserline-frames",
    );
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "rgb"))
        .collect();
    v.sort();
    assert_eq!(v.len(), 2, "two .rgb frames in {}", dir.display());
    v
}

/// The probe's checksum for `flags`, K passes.
fn probe(flags: &[&str], k: u32, files: &[PathBuf]) -> String {
    let out = succeeded(
        Command::new(env!("CARGO_BIN_EXE_laserline-a72-probe"))
            .args(flags)
            .args([&k.to_string(), "160", "120", "rgb24", "0.7", "0.9"])
            .args(files)
            .output(),
        "laserline-a72-probe",
    );
    let s = String::from_utf8(out).unwrap().trim().to_string();
    assert!(s.parse::<u64>().is_ok(), "a checksum, got {s:?}");
    s
}

#[test]
fn the_probe_with_the_decision_is_deterministic_and_does_more_than_the_kernel() {
    let f = frames("a72_probe_frames");
    let kernel = probe(&[], 2, &f);
    assert_eq!(probe(&[], 2, &f), kernel, "the same checksum twice");
    let decide = probe(&["--decide"], 2, &f);
    assert_eq!(probe(&["--decide"], 2, &f), decide);
    assert_ne!(
        decide, kernel,
        "--decide folds the decisions into the checksum"
    );
    assert_ne!(probe(&["--decide"], 1, &f), decide, "K passes are K passes");
}

#[test]
fn a_bad_argument_is_named() {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline-a72-probe"))
        .args(["--decide", "2", "160", "120", "bgr", "0.7", "0.9", "x"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("\"bgr\""), "{err}");
}
