//! `laserline calibrate range|stripe` and `replay --laser-off` through the
//! binary: the real calibration record read as is, the JSON contract of
//! `../shared/DESIGN.md` §4, and errors that name the file and field.

use std::path::PathBuf;
use std::process::{Command, Output};

fn shared() -> PathBuf {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let beside = repo.join("../shared");
    if beside.join("data/real").is_dir() {
        return beside;
    }
    PathBuf::from(std::env::var_os("LASERLINE_SHARED").unwrap_or_else(|| {
        panic!(
            "shared data not found at {} and LASERLINE_SHARED is not set",
            beside.display()
        )
    }))
}

fn pairs() -> PathBuf {
    shared().join("data/real/on-off-pairs")
}

fn laserline(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_laserline"))
        .args(args)
        .output()
        .expect("run laserline")
}

fn json(o: &Output) -> serde_json::Value {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

fn record() -> String {
    pairs().join("calibrate.yml").display().to_string()
}

#[test]
fn angle_method_reproduces_the_source_fit() {
    let v = json(&laserline(&[
        "calibrate",
        "range",
        "--readings",
        &record(),
        "--method",
        "angle",
    ]));
    let (rpc, ro) = (v["rpc"].as_f64().unwrap(), v["ro"].as_f64().unwrap());
    assert!((rpc - 0.0032974349).abs() <= 5e-7 * 0.0032974349, "{rpc}");
    assert!((ro + 0.0049493038).abs() <= 5e-7 * 0.0049493038, "{ro}");
    assert_eq!(v["method"], "angle");
    assert_eq!(v["h"], 22.5);
    let max = v["max_rel_error"].as_f64().unwrap();
    assert!(max > 0.10 && max < 0.12, "{max}");
}

#[test]
fn default_method_is_minimax_and_reports_every_residual() {
    let v = json(&laserline(&["calibrate", "range", "--readings", &record()]));
    assert_eq!(v["method"], "minimax");
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    let mut want = vec!["h", "max_rel_error", "method", "residuals", "ro", "rpc"];
    want.sort();
    let mut got = keys.clone();
    got.sort();
    assert_eq!(got, want);
    let res = v["residuals"].as_array().unwrap();
    let cols: Vec<u64> = res.iter().map(|r| r["column"].as_u64().unwrap()).collect();
    assert_eq!(cols, [14, 66, 179, 249, 313, 319]);
    let mut worst: f64 = 0.0;
    for r in res {
        let (d, p, e) = (
            r["distance"].as_f64().unwrap(),
            r["predicted"].as_f64().unwrap(),
            r["rel_error"].as_f64().unwrap(),
        );
        assert!(((p - d) / d - e).abs() < 1e-9);
        worst = worst.max(e.abs());
    }
    let max = v["max_rel_error"].as_f64().unwrap();
    assert!((worst - max).abs() < 1e-12);
    assert!(max <= 0.025, "{max}");
}

fn fails_naming(args: &[&str], words: &[&str]) {
    let o = laserline(args);
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    for w in words {
        assert!(err.contains(w), "{args:?}: {err:?} does not name {w:?}");
    }
    assert!(o.stdout.is_empty(), "no JSON on failure");
}

#[test]
fn bad_records_are_refused_with_file_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let missing = dir.join("nope.yml").display().to_string();
    fails_naming(
        &["calibrate", "range", "--readings", &missing],
        &["nope.yml"],
    );
    let bad = write("bad.yml", "readings: [1, 2\n");
    fails_naming(&["calibrate", "range", "--readings", &bad], &["bad.yml"]);
    let few = write(
        "few.yml",
        "readings: [10, 20, 30]\ndistances: {0: 100, 1: 200}\nh: 22.5\nimage_width: 3\nimage_height: 100\n",
    );
    fails_naming(
        &["calibrate", "range", "--readings", &few],
        &["few.yml", "distances", "at least 3"],
    );
    let sizes = write(
        "sizes.yml",
        "readings: [10, 20, 30]\ndistances: {0: 100, 1: 200, 2: 300}\nh: 22.5\nimage_width: 4\nimage_height: 100\n",
    );
    fails_naming(
        &["calibrate", "range", "--readings", &sizes],
        &["sizes.yml", "readings", "image_width"],
    );
    let outside = write(
        "outside.yml",
        "readings: [10, 20, 30]\ndistances: {0: 100, 1: 200, 7: 300}\nh: 22.5\nimage_width: 3\nimage_height: 100\n",
    );
    fails_naming(
        &["calibrate", "range", "--readings", &outside],
        &["outside.yml", "distances", "column 7"],
    );
    let none = write(
        "none.yml",
        "readings: [10, -1, 30]\ndistances: {0: 100, 1: 200, 2: 300}\nh: 22.5\nimage_width: 3\nimage_height: 100\n",
    );
    fails_naming(
        &["calibrate", "range", "--readings", &none],
        &["none.yml", "readings[1]"],
    );
    let noh = write(
        "noh.yml",
        "readings: [10, 20, 30]\ndistances: {0: 100, 1: 200, 2: 300}\nimage_width: 3\nimage_height: 100\n",
    );
    fails_naming(
        &["calibrate", "range", "--readings", &noh],
        &["noh.yml", "h"],
    );
}

#[test]
fn replay_with_laser_off_finds_the_line_in_a_pair() {
    let d = pairs();
    let (on, off) = (d.join("sample4-b.jpg"), d.join("sample4-a.jpg"));
    let args = [
        "replay",
        "--channel",
        "red",
        "--stripe",
        "0.0:0.5",
        "--laser-off",
        off.to_str().unwrap(),
        on.to_str().unwrap(),
    ];
    let v = json(&laserline(&args));
    assert!(v["line_coverage"].as_f64().unwrap() > 0.5, "{v}");
    // A laser-off frame of another size is an error naming the frame.
    let wrong = shared().join("data/real/floor-blocks/img0002.jpg");
    let o = laserline(&[
        "replay",
        "--laser-off",
        wrong.to_str().unwrap(),
        on.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("sample4-b.jpg"));
}

#[test]
fn stripe_on_clear_floor_frames() {
    // The last frames of the floor-blocks drive show a clear floor with the
    // line near rows 255-285.
    let dir = shared().join("data/real/floor-blocks");
    let files: Vec<String> = (80..=86)
        .map(|i| dir.join(format!("img{i:04}.jpg")).display().to_string())
        .collect();
    let mut args = vec!["calibrate", "stripe"];
    args.extend(files.iter().map(|s| s.as_str()));
    let o = laserline(&args);
    let v = json(&o);
    assert_eq!(v["frames"], 7);
    // Its line is bright (redness peaks near 80, clipping from 96): no
    // face can be twice as bright unclipped, and stderr says so.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("only the line's rows"), "{err}");
    let floor = v["floor_row"].as_f64().unwrap();
    assert!((245.0..=295.0).contains(&floor), "floor row {floor}");
    let [top, bottom] = [
        v["stripe"][0].as_u64().unwrap(),
        v["stripe"][1].as_u64().unwrap(),
    ];
    assert!(top as f64 <= floor && floor < bottom as f64);
    assert!(bottom - top < 160, "band {top}..{bottom} is not a band");
    assert_eq!(v["floor_rows"].as_array().unwrap().len(), 640);
    assert!(v["coverage"].as_f64().unwrap() > 0.5, "{v}");
    // The line is smooth: its points sit on their course.
    assert!(v["scatter"].as_f64().unwrap() < 1.0, "{v}");
}

/// A frame where no line can be seen (a room too bright for the laser):
/// each column's strongest red lands anywhere, in little clusters. Refused,
/// saying why, rather than written as a floor.
#[test]
fn stripe_without_a_clear_line_is_refused() {
    let (w, h) = (320u32, 240u32);
    let mut seed = 5u32;
    let rows: Vec<u32> = (0..w / 3 + 1)
        .map(|_| {
            seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
            130 + (seed >> 16) % 100
        })
        .collect();
    let img = red_marks(w, h, |x| rows[(x / 3) as usize]);
    stripe_fails_naming(&img, &["no clear laser line", "scatter", "darken the room"]);
}

/// A dark `w` × `h` frame with a red mark three rows tall in every column,
/// from row `row(x)`.
fn red_marks(w: u32, h: u32, row: impl Fn(u32) -> u32) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |x, y| {
        let r = row(x);
        if (r..r + 3).contains(&y) {
            image::Rgb([230, 40, 40])
        } else {
            image::Rgb([60, 55, 50])
        }
    })
}

/// `calibrate stripe` on the one frame `img` fails, naming `words`.
fn stripe_fails_naming(img: &image::RgbImage, words: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("frame.png");
    img.save(&f).unwrap();
    fails_naming(&["calibrate", "stripe", f.to_str().unwrap()], words);
}

/// Red decals 40 columns wide, each at its own row, and no laser line (a
/// bright room hides it): each decal agrees with its neighbours, so the
/// scatter test passes, but no floor line runs through them. Refused,
/// saying why.
#[test]
fn stripe_on_red_things_at_several_rows_is_refused() {
    let (w, h) = (320u32, 240u32);
    let rows = [140u32, 200, 150, 225, 170, 135, 215, 185];
    let img = red_marks(w, h, |x| rows[(x / 40) as usize]);
    stripe_fails_naming(
        &img,
        &[
            "no clear laser line",
            "smooth floor line",
            "darken the room",
        ],
    );
}

#[test]
fn replay_with_a_range_model_prints_millimetres_and_nulls() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let fit = laserline(&["calibrate", "range", "--readings", &record()]);
    assert!(fit.status.success());
    let model = dir.join("fit.json");
    std::fs::write(&model, &fit.stdout).unwrap();
    let d = pairs();
    let (on, off) = (d.join("sample4-b.jpg"), d.join("sample4-a.jpg"));
    let v = json(&laserline(&[
        "replay",
        "--channel",
        "red",
        "--stripe",
        "0.0:0.5",
        "--laser-off",
        off.to_str().unwrap(),
        "--range",
        model.to_str().unwrap(),
        "--scan",
        on.to_str().unwrap(),
    ]));
    let r = v["ranges_mm"].as_array().unwrap();
    assert_eq!(r.len(), 320);
    let readings: Vec<f64> = r.iter().filter_map(|x| x.as_f64()).collect();
    assert!(readings.len() > 160, "{} readings", readings.len());
    assert!(
        r.iter().any(|x| x.is_null()),
        "columns without a line are null"
    );
    // No fake readings: every number is a plausible distance (the source
    // project measured this scene at about 370 mm).
    assert!(readings.iter().all(|&x| x > 50.0 && x < 10_000.0));
    let mid = readings[readings.len() / 2];
    assert!((300.0..450.0).contains(&mid), "{mid}");
    let s = &v["scan"];
    assert_eq!(s["ranges"].as_array().unwrap().len(), 320);
    assert!(s["angle_min"].as_f64().unwrap() < 0.0);
    assert!(s["angle_increment"].as_f64().unwrap() > 0.0);
    // Without --range there is no range output.
    let plain = json(&laserline(&["replay", on.to_str().unwrap()]));
    assert!(plain.get("ranges_mm").is_none() && plain.get("scan").is_none());
    // A bad model file names itself.
    std::fs::write(dir.join("bad.json"), "{\"rpc\": 1}").unwrap();
    let o = laserline(&[
        "replay",
        "--range",
        dir.join("bad.json").to_str().unwrap(),
        on.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.json"));
}

/// A dark `w` × `h` frame with a line three rows tall of `colour` from row
/// `row` across the whole width.
fn line_frame(w: u32, h: u32, row: u32, colour: [u8; 3]) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |_, y| {
        if (row..row + 3).contains(&y) {
            image::Rgb(colour)
        } else {
            image::Rgb([60, 55, 50])
        }
    })
}

/// The calibration keeps each column's peak, and `replay --floor` compares
/// with it: a line 6 rows nearer than the calibrated floor (within the
/// band, as a pitch would move it) more than twice as bright (and not
/// clipped) is a wall square to the laser, not a tilted floor; without the
/// peaks, or scored otherwise, the steering cannot tell.
#[test]
fn a_bright_wall_within_the_floor_band_stops_with_the_calibrated_peaks() {
    let (w, h) = (320u32, 240u32);
    let dir = tempfile::tempdir().unwrap();
    let save = |name: &str, img: image::RgbImage| {
        let p = dir.path().join(name);
        img.save(&p).unwrap();
        p.to_str().unwrap().to_string()
    };
    let floor_png = save("floor.png", line_frame(w, h, 150, [100, 60, 60]));
    let o = laserline(&["calibrate", "stripe", &floor_png]);
    let cal = json(&o);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let peaks = cal["floor_peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), w as usize, "{cal}");
    let mid = peaks[160].as_u64().unwrap();
    assert!((20..48).contains(&mid), "{cal}");
    assert_eq!(cal["scores"]["channel"], "redness", "{cal}");
    let with = dir.path().join("with.json");
    std::fs::write(&with, cal.to_string()).unwrap();
    let mut old = cal.clone();
    old.as_object_mut().unwrap().remove("floor_peaks");
    old.as_object_mut().unwrap().remove("scores");
    let without = dir.path().join("without.json");
    std::fs::write(&without, old.to_string()).unwrap();
    let stripe = cal["stripe_fractions"].as_str().unwrap().to_string();
    let wall = save("wall.png", line_frame(w, h, 144, [140, 50, 50]));
    let pitched = save("pitched.png", line_frame(w, h, 144, [100, 60, 60]));
    let verdict = |floor: &std::path::Path, frame: &str, extra: &[&str]| {
        let mut args = vec!["replay", "--stripe", &stripe, "--floor"];
        args.push(floor.to_str().unwrap());
        args.extend_from_slice(extra);
        args.push(frame);
        let o = laserline(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (
            v["decision"].as_str().unwrap().to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    assert_eq!(verdict(&with, &wall, &[]).0, "stop");
    assert_eq!(verdict(&with, &pitched, &[]).0, "forward");
    assert_eq!(verdict(&without, &wall, &[]).0, "forward");
    let (d, err) = verdict(&with, &wall, &["--smooth", "3"]);
    assert_eq!(d, "forward");
    assert!(
        err.contains("smooth 3") && err.contains("calibrate again"),
        "{err}"
    );
}
