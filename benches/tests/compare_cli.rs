//! `laserline-compare` through the binary: its JSON rows (one per size ×
//! format × scene, every timing present and positive, never a timed
//! assertion) and its argument errors. The OpenCV peer is left out here
//! (`--no-opencv`): `ci/extra.d/bench_smoke.sh` runs it with OpenCV, where
//! CI has installed it, on this same binary.

use std::process::Command;

/// The binary's exit code, stdout and stderr.
fn compare(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_laserline-compare"))
        .args(args)
        .output()
        .expect("run laserline-compare");
    let text = |b: Vec<u8>| String::from_utf8_lossy(&b).into_owned();
    (out.status.code(), text(out.stdout), text(out.stderr))
}

#[test]
fn one_json_row_per_format_and_scene_with_every_timing() {
    let json = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_rows.json");
    let _ = std::fs::remove_file(&json);
    let (code, out, err) = compare(&[
        "--sizes",
        "96x64",
        "--frames",
        "1",
        "--passes",
        "1",
        "--no-opencv",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "stderr: {err}");
    // The Markdown table: a header, its rule, and four rows.
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("| 96x64 |")).collect();
    assert_eq!(rows.len(), 4, "{out}");
    let text = std::fs::read_to_string(&json).expect("--json file written");
    let mut seen = Vec::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object per line");
        assert_eq!(
            (v["width"].as_u64(), v["height"].as_u64()),
            (Some(96), Some(64)),
            "{line}"
        );
        let (a, b) = (
            v["stripe"][0].as_u64().unwrap(),
            v["stripe"][1].as_u64().unwrap(),
        );
        assert!(a < b && b <= 64, "{line}");
        for field in [
            "memscan_ns",
            "kernel_ns",
            "kernel_defaults_ns",
            "score_ns",
            "imageproc_ns",
        ] {
            let t = v[field]
                .as_f64()
                .unwrap_or_else(|| panic!("{field} missing: {line}"));
            assert!(t > 0.0 && t.is_finite(), "{field} = {t}: {line}");
        }
        assert!(v["opencv_threshold_cc_ns"].is_null(), "{line}");
        assert_eq!(v["overflow"], false, "{line}");
        assert!(
            v["blobs"].as_array().is_some_and(|b| b.len() == 1),
            "{line}"
        );
        seen.push(format!(
            "{} {}",
            v["format"].as_str().unwrap(),
            v["scene"].as_str().unwrap()
        ));
    }
    seen.sort();
    assert_eq!(
        seen,
        ["rgb24 line", "rgb24 noise", "yuyv line", "yuyv noise"]
    );
}

#[test]
fn a_bad_argument_is_named_and_exits_2() {
    for (args, named) in [
        (&["--sizes", "4096x10"][..], "--sizes"),
        (&["--frames", "0"][..], "--frames"),
        (&["--formats", "nv12"][..], "--formats"),
        (&["--bogus"][..], "--bogus"),
    ] {
        let (code, out, err) = compare(args);
        assert_eq!(code, Some(2), "{args:?}: stdout {out} stderr {err}");
        assert!(err.contains(named), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: {out}");
    }
}
