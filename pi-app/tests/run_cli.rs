//! `laserline run` end to end, without a camera: raw frames on standard
//! input (as `rpicam-vid ... -o - |` feeds it on a Pi) and the pins as files
//! (`--gpio-mock`). The V4L2 path itself is tested in the vivid VM
//! (`tests/vm/run.sh`, docs/VM_TESTS.md).

use image::{ImageFormat, Rgb, RgbImage};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const W: u32 = 160;
const H: u32 = 120;

struct Out {
    code: i32,
    lines: Vec<serde_json::Value>,
    stderr: String,
}

/// Runs `laserline ARGS` with `input` on standard input.
fn laserline(args: &[&str], input: &[u8]) -> Out {
    let mut child = Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start laserline");
    let mut stdin = child.stdin.take().unwrap();
    let data = input.to_vec();
    // Write from a thread: laserline may exit (bad option) before reading.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&data);
    });
    let out = child.wait_with_output().expect("wait for laserline");
    writer.join().unwrap();
    let stdout = String::from_utf8(out.stdout).expect("utf-8 stdout");
    let lines = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l:?}: {e}")))
        .collect();
    Out {
        code: out.status.code().expect("exit code"),
        lines,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A textured floor with the laser line on row 90; `blocked` lifts the
/// middle of the line onto an obstacle's face 20 rows higher.
fn frame(n: u32, blocked: bool) -> RgbImage {
    RgbImage::from_fn(W, H, |x, y| {
        let line = if blocked && (60..100).contains(&x) {
            70
        } else {
            90
        };
        if y == line || y == line + 1 {
            Rgb([240, 50, 60])
        } else {
            let t = ((x * 37 + y * 91 + n * 13) % 23) as u8;
            Rgb([120 + t, 110 + t, 95 + t])
        }
    })
}

fn field<'a>(v: &'a serde_json::Value, k: &str) -> &'a str {
    v.get(k).and_then(|x| x.as_str()).unwrap_or("")
}

fn pin(dir: &Path, n: u8) -> String {
    std::fs::read_to_string(dir.join(n.to_string())).unwrap_or_else(|_| "untouched".into())
}

const PINS: &[&str] = &[
    "--laser-pin",
    "17",
    "--forward-pin",
    "5",
    "--left-pin",
    "6",
    "--right-pin",
    "13",
];

#[test]
fn stdin_frames_give_a_line_each_and_the_pins_end_safe() {
    let dir = tempfile::tempdir().unwrap();
    let mock = dir.path().to_str().unwrap();
    let frames: Vec<u8> = (0..3).flat_map(|n| frame(n, false).into_raw()).collect();
    let mut args = vec![
        "run",
        "--stdin",
        "--size",
        "160x120",
        "--format",
        "rgb3",
        "--gpio-mock",
        mock,
    ];
    args.extend_from_slice(PINS);
    let out = laserline(&args, &frames);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.lines.len(), 4, "{:?}", out.lines);
    for (i, l) in out.lines[..3].iter().enumerate() {
        assert_eq!(l["seq"], i as u64, "{l}");
        assert_eq!(field(l, "decision"), "forward", "{l}");
        assert!(l["t_ms"].is_number());
    }
    let end = &out.lines[3];
    assert_eq!(field(end, "event"), "end_of_stream", "{end}");
    assert_eq!(field(end, "decision"), "stop");
    assert!(end.get("seq").is_none());
    // Laser off and every direction pin low once it is over.
    assert_eq!(
        [pin(dir.path(), 17), pin(dir.path(), 5), pin(dir.path(), 6)],
        ["0", "0", "0"]
    );
}

#[test]
fn a_short_last_frame_is_an_error_not_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let mock = dir.path().to_str().unwrap();
    let mut frames: Vec<u8> = (0..2).flat_map(|n| frame(n, false).into_raw()).collect();
    frames.extend_from_slice(&frame(2, false).into_raw()[..1000]);
    let mut args = vec![
        "run",
        "--stdin",
        "--size",
        "160x120",
        "--format",
        "rgb3",
        "--gpio-mock",
        mock,
    ];
    args.extend_from_slice(PINS);
    let out = laserline(&args, &frames);
    assert_eq!(out.code, 1, "{}", out.stderr);
    let seqs = out.lines.iter().filter(|l| l.get("seq").is_some()).count();
    assert_eq!(seqs, 2, "{:?}", out.lines);
    let last = out.lines.last().unwrap();
    assert_eq!(field(last, "fault"), "capture_error", "{last}");
    assert_eq!(field(last, "decision"), "stop");
    assert!(field(last, "detail").contains("short last frame"), "{last}");
    assert_eq!(pin(dir.path(), 17), "0");
}

/// `run` and `replay` share one pipeline: the same frames give the same
/// verdicts, field for field (with a fixed threshold: a stream takes its
/// automatic threshold from the previous frame, files each from their own).
#[test]
fn run_on_raw_frames_says_what_replay_says_on_the_same_frames() {
    let dir = tempfile::tempdir().unwrap();
    let kinds = [false, true, true, false, false];
    let mut raw = Vec::new();
    let mut files = Vec::new();
    for (n, &b) in kinds.iter().enumerate() {
        let img = frame(n as u32, b);
        let p = dir.path().join(format!("f{n}.png"));
        img.save_with_format(&p, ImageFormat::Png).unwrap();
        files.push(p.to_str().unwrap().to_string());
        raw.extend_from_slice(&img.into_raw());
    }
    let detect = [
        "--threshold",
        "60",
        "--stripe",
        "0.4:1",
        "--hysteresis",
        "2",
        "--blobs",
    ];
    let mut run = vec!["run", "--stdin", "--size", "160x120", "--format", "rgb3"];
    run.extend_from_slice(&detect);
    let live = laserline(&run, &raw);
    assert_eq!(live.code, 0, "{}", live.stderr);
    let mut replay = vec!["replay", "--quiet"];
    replay.extend_from_slice(&detect);
    replay.extend(files.iter().map(String::as_str));
    let files_out = laserline(&replay, &[]);
    assert_eq!(files_out.code, 0, "{}", files_out.stderr);
    let strip = |v: &serde_json::Value| {
        let mut v = v.clone();
        for k in ["frame", "seq", "t_ms", "kernel_us"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    let live_frames: Vec<_> = live
        .lines
        .iter()
        .filter(|l| l.get("seq").is_some())
        .map(strip)
        .collect();
    let replayed: Vec<_> = files_out.lines.iter().map(strip).collect();
    assert_eq!(live_frames.len(), kinds.len());
    assert_eq!(live_frames, replayed);
    // And the frames mean what they were drawn to mean.
    let d: Vec<&str> = replayed.iter().map(|l| field(l, "decision")).collect();
    assert_eq!(d[0], "forward");
    assert!(d[1] != "forward" && d[2] != "forward", "{d:?}");
    assert_eq!(field(&replayed[3], "reason"), "holding", "{d:?}");
    assert_eq!(d[4], "forward", "{d:?}");
}

#[test]
fn stripe_auto_in_run_waits_for_the_band() {
    let frames: Vec<u8> = (0..32).flat_map(|n| frame(n, false).into_raw()).collect();
    let out = laserline(
        &[
            "run", "--stdin", "--size", "160x120", "--format", "rgb3", "--stripe", "auto",
        ],
        &frames,
    );
    assert_eq!(out.code, 0, "{}", out.stderr);
    let f: Vec<&serde_json::Value> = out
        .lines
        .iter()
        .filter(|l| l.get("seq").is_some())
        .collect();
    assert_eq!(f.len(), 32);
    assert!(f[..30]
        .iter()
        .all(|l| field(l, "reason") == "finding_stripe" && field(l, "decision") == "stop"));
    assert_eq!(field(f[30], "decision"), "forward", "{}", f[30]);
    let (top, bottom) = (
        f[30]["stripe"][0].as_u64().unwrap(),
        f[30]["stripe"][1].as_u64().unwrap(),
    );
    assert!(
        top <= 90 && bottom > 91 && bottom - top < H as u64 / 2,
        "{}",
        f[30]
    );
    assert!(out.stderr.contains("--stripe auto: rows"), "{}", out.stderr);
}

/// Bad input: one error naming the thing, exit 2, no output touched.
fn bad(args: &[&str], names: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let mock = dir.path().to_str().unwrap().to_string();
    let mut all: Vec<&str> = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--gpio-mock", &mock]);
    all.extend_from_slice(PINS);
    let out = laserline(&all, &frame(0, false).into_raw());
    assert_eq!(out.code, 2, "{args:?}: {}", out.stderr);
    assert!(out.lines.is_empty(), "{args:?}: {:?}", out.lines);
    for n in names {
        assert!(
            out.stderr.contains(n),
            "{args:?}: {n:?} not in {}",
            out.stderr
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "{args:?}: a pin was touched"
    );
}

#[test]
fn bad_options_are_named_before_any_pin_or_camera_is_touched() {
    bad(
        &["--device", "/nonexistent/video9"],
        &["/nonexistent/video9", "laserline devices"],
    );
    bad(&["--stdin", "--format", "rgb3"], &["--size"]);
    bad(
        &["--stdin", "--size", "160x0", "--format", "rgb3"],
        &["--size", "160x0"],
    );
    bad(
        &["--stdin", "--size", "160x120", "--format", "nv21"],
        &["--format", "nv21"],
    );
    bad(
        &["--stdin", "--size", "160x120", "--format", "i420"],
        &["--channel luma"],
    );
    bad(
        &[
            "--stdin",
            "--size",
            "160x120",
            "--format",
            "rgb3",
            "--corridor",
            "0.7:0.3",
        ],
        &["--corridor"],
    );
    bad(
        &[
            "--stdin",
            "--size",
            "160x120",
            "--format",
            "rgb3",
            "--laser-off",
            "/nonexistent/off.png",
        ],
        &["--laser-off", "/nonexistent/off.png"],
    );
    bad(
        &[
            "--stdin",
            "--size",
            "160x120",
            "--format",
            "rgb3",
            "--strobe",
            "--laser-off",
            "x.png",
        ],
        &["--strobe", "--laser-off"],
    );
    bad(
        &[
            "--stdin",
            "--size",
            "160x120",
            "--format",
            "rgb3",
            "--stop-pin",
            "5",
        ],
        &["--stop-pin 5", "--forward-pin"],
    );
}

#[test]
fn a_laser_off_frame_of_another_size_is_named_before_streaming() {
    let dir = tempfile::tempdir().unwrap();
    let off = dir.path().join("off.png");
    RgbImage::from_pixel(80, 60, Rgb([100, 90, 80]))
        .save(&off)
        .unwrap();
    bad(
        &[
            "--stdin",
            "--size",
            "160x120",
            "--format",
            "rgb3",
            "--laser-off",
            off.to_str().unwrap(),
        ],
        &["stdin", "160x120", "80x60"],
    );
}

#[test]
fn a_config_file_for_run_with_an_unknown_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("robot.toml");
    std::fs::write(
        &cfg,
        "stdin = true\nsize = \"160x120\"\n[gpio]\nlazer-pin = 17\n",
    )
    .unwrap();
    bad(
        &["--config", cfg.to_str().unwrap(), "--format", "rgb3"],
        &["robot.toml", "gpio.lazer-pin"],
    );
    // The same file without the typo runs, its keys taken as flags.
    std::fs::write(
        &cfg,
        "stdin = true\nsize = \"160x120\"\nformat = \"rgb3\"\nframes = 2\n",
    )
    .unwrap();
    let frames: Vec<u8> = (0..3).flat_map(|n| frame(n, false).into_raw()).collect();
    let out = laserline(&["run", "--config", cfg.to_str().unwrap()], &frames);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let seqs = out.lines.iter().filter(|l| l.get("seq").is_some()).count();
    assert_eq!(seqs, 2, "{:?}", out.lines);
    assert_eq!(field(out.lines.last().unwrap(), "event"), "done");
}

/// The line at row 40 of 120, above the default stripe (70–90 % of the
/// height): `run` says once on stderr where the line is and which flag
/// finds it, and keeps going (stop, as on a frame with no line). With the
/// line inside the stripe it says nothing.
#[test]
fn a_stripe_that_misses_the_line_is_named_once() {
    let at = |row: u32| {
        RgbImage::from_fn(W, H, |x, y| {
            if y == row || y == row + 1 {
                Rgb([240, 50, 60])
            } else {
                let t = ((x * 37 + y * 91) % 23) as u8;
                Rgb([120 + t, 110 + t, 95 + t])
            }
        })
        .into_raw()
    };
    let args = ["run", "--stdin", "--size", "160x120", "--format", "rgb3"];
    let high: Vec<u8> = (0..3).flat_map(|_| at(40)).collect();
    let out = laserline(&args, &high);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(
        out.stderr.matches("lies in rows").count(),
        1,
        "{}",
        out.stderr
    );
    assert!(out.stderr.contains("rows 40..41"), "{}", out.stderr);
    assert!(
        out.stderr.contains("--stripe 0.70:0.90 (rows 84..108)"),
        "{}",
        out.stderr
    );
    assert!(out.lines.iter().all(|l| field(l, "decision") == "stop"));
    let low: Vec<u8> = (0..3).flat_map(|_| at(90)).collect();
    let out = laserline(&args, &low);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(!out.stderr.contains("lies in rows"), "{}", out.stderr);
}
