//! The real laser-off / laser-on pairs and calibration record of
//! `../shared/data/real/on-off-pairs/` (chrisspen/laser-range-finder, MIT).
//!
//! * `calibrate.yml`: the paper's angle fit must reproduce the source
//!   project's rpc and ro to 6 significant digits; the minimax fit must keep
//!   every point within 2.5 %.
//! * `sampleN-a.jpg` (laser off) / `sampleN-b.jpg` (laser on): with the off
//!   frame subtracted the line must be found in every pair, and the
//!   per-column distances are compared with the source project's own
//!   estimates in `samples.csv` (10 column bins, −1 = none). The agreement
//!   is printed (`cargo test --test real_pairs -- --nocapture`), not
//!   asserted: theirs is an estimate too, not ground truth.

use laserline_kernel::range::{self, LaserSide, RangeFit, RangeModel, RangeSample, Ranging};
use laserline_kernel::{Channel, Config, Detector, PixelFormat, Span, Threshold};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The source project's fit (samples.csv, every row).
const SRC_RPC: f64 = 0.0032974349;
const SRC_RO: f64 = -0.0049493038;

fn shared() -> PathBuf {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let beside = repo.join("../shared");
    if beside.join("data/real").is_dir() {
        return beside;
    }
    match std::env::var_os("LASERLINE_SHARED") {
        Some(p) => PathBuf::from(p),
        None => panic!(
            "shared data not found at {} and LASERLINE_SHARED is not set",
            beside.display()
        ),
    }
}

fn pairs_dir() -> PathBuf {
    shared().join("data/real/on-off-pairs")
}

#[derive(serde::Deserialize)]
struct Record {
    readings: Vec<f64>,
    distances: BTreeMap<u32, f64>,
    h: f64,
    image_width: u32,
    image_height: u32,
}

fn record() -> (Record, Vec<RangeSample>) {
    let path = pairs_dir().join("calibrate.yml");
    let text = std::fs::read_to_string(&path).unwrap();
    let r: Record = serde_yaml_ng::from_str(&text).unwrap();
    assert_eq!(r.readings.len(), r.image_width as usize);
    let centre = r.image_height as f64 / 2.0;
    let samples = r
        .distances
        .iter()
        .map(|(&c, &d)| RangeSample {
            pfc: centre - r.readings[c as usize],
            distance: d,
        })
        .collect();
    (r, samples)
}

fn sig6(a: f64, b: f64) -> bool {
    (a - b).abs() <= 5e-7 * b.abs()
}

#[test]
fn calibration_record_fits() {
    let (r, s) = record();
    let angle = range::fit_angle(r.h, &s).unwrap();
    let minimax = range::fit_minimax(r.h, &s).unwrap();
    let (ea, em) = (angle.max_rel_error(r.h, &s), minimax.max_rel_error(r.h, &s));
    println!("\ncalibrate.yml ({} points, h = {} mm)", s.len(), r.h);
    println!("| fit | rpc | ro | max rel error |");
    println!("| --- | --- | --- | --- |");
    println!(
        "| source project | {SRC_RPC:.10} | {SRC_RO:.10} | {:.4} |",
        {
            RangeFit {
                rpc: SRC_RPC,
                ro: SRC_RO,
            }
            .max_rel_error(r.h, &s)
        }
    );
    println!(
        "| angle (paper) | {:.10} | {:.10} | {ea:.4} |",
        angle.rpc, angle.ro
    );
    println!(
        "| minimax | {:.10} | {:.10} | {em:.4} |",
        minimax.rpc, minimax.ro
    );
    assert!(sig6(angle.rpc, SRC_RPC), "rpc {}", angle.rpc);
    assert!(sig6(angle.ro, SRC_RO), "ro {}", angle.ro);
    assert!(em <= 0.025, "minimax worst relative error {em}");
    assert!(
        ea > 0.10 && ea < 0.12,
        "angle fit worst relative error {ea}"
    );
}

struct Sample {
    n: u32,
    theirs: [Option<f64>; 10],
    side: LaserSide,
}

fn samples_csv() -> Vec<Sample> {
    let text = std::fs::read_to_string(pairs_dir().join("samples.csv")).unwrap();
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        // cnt,rpc,ro,blur,filter,threshold,normalize,"d0, .., d9","top|bottom"
        let (head, rest) = line.split_once(",\"").unwrap();
        let (dists, tail) = rest.split_once('"').unwrap();
        let n: u32 = head.split(',').next().unwrap().parse().unwrap();
        let mut theirs = [None; 10];
        for (i, d) in dists.split(',').enumerate() {
            let v: f64 = d.trim().parse().unwrap();
            theirs[i] = (v >= 0.0).then_some(v);
        }
        let side = if tail.contains("bottom") {
            LaserSide::Below
        } else {
            LaserSide::Above
        };
        out.push(Sample { n, theirs, side });
    }
    out
}

fn load_rgb(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgb8();
    (img.width(), img.height(), img.into_raw())
}

type Det = Detector<320, 160, 320, 64>;

/// The line profile of one pair as per-column rows (`None` = no line).
fn detect_pair(n: u32, side: LaserSide, subtract: bool) -> (u32, u32, Vec<Option<f32>>) {
    let dir = pairs_dir();
    let (w, h, on) = load_rgb(&dir.join(format!("sample{n}-b.jpg")));
    let (w2, h2, off) = load_rgb(&dir.join(format!("sample{n}-a.jpg")));
    assert_eq!((w, h), (w2, h2));
    let mut cfg = Config::new(w as u16, h as u16, PixelFormat::Rgb24);
    // The NoIR camera makes everything pink: redness is weak, the red
    // channel minus the off frame is the laser.
    cfg.channel = Channel::Red;
    cfg.threshold = Threshold::Auto;
    // The laser's half of the frame (the centre row itself has no range).
    let half = h as u16 / 2;
    cfg.stripe = match side {
        LaserSide::Above => Span::new(0, half),
        LaserSide::Below => Span::new(half + 1, h as u16),
    };
    cfg.corridor = Span::new(0, w as u16);
    let mut d = Det::new(cfg).unwrap();
    let stride = 3 * w as usize;
    if subtract {
        d.process_frame_minus(&on, &off, stride, true).unwrap();
    } else {
        d.process_frame(&on, stride, true).unwrap();
    }
    let rows = d.profile().iter().map(|(_, p)| p.map(|p| p.row)).collect();
    (w, h, rows)
}

fn bins(dist: &[Option<f32>]) -> [Option<f64>; 10] {
    // As the source project's compress_list: 10 equal chunks of columns;
    // ours is the mean over the columns that have a reading.
    let chunk = dist.len() / 10;
    let mut out = [None; 10];
    for (i, o) in out.iter_mut().enumerate() {
        let v: Vec<f64> = dist[i * chunk..(i + 1) * chunk]
            .iter()
            .flatten()
            .map(|&d| d as f64)
            .collect();
        if !v.is_empty() {
            *o = Some(v.iter().sum::<f64>() / v.len() as f64);
        }
    }
    out
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("—".to_string(), |v| format!("{v:.0}"))
}

#[test]
fn line_found_in_every_pair_and_agreement_with_source_estimates() {
    let samples = samples_csv();
    assert_eq!(samples.len(), 10);
    println!("\nsamples.csv agreement (source rpc/ro; ours: red minus laser-off, per-bin mean of columns with a line)");
    println!("| pair | side | line cols (minus off) | line cols (on only) | bins both | within 10 % | within 25 % | ours only | theirs only | per bin ours/theirs (mm) |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let (mut both, mut w10, mut w25, mut ours_only, mut theirs_only) = (0, 0, 0, 0, 0);
    for s in &samples {
        let (w, h, rows) = detect_pair(s.n, s.side, true);
        let (_, _, rows_on) = detect_pair(s.n, s.side, false);
        let model = RangeModel {
            side: s.side,
            ..RangeModel::new(22.5, SRC_RPC as f32, SRC_RO as f32, h as f32 / 2.0)
        };
        let dist: Vec<Option<f32>> = rows
            .iter()
            .map(|r| r.and_then(|r| model.distance(r)))
            .collect();
        let found = dist.iter().flatten().count();
        let found_on = rows_on.iter().flatten().count();
        // The line must be found in every pair: a third of the columns at
        // least (the source project itself has readings in 5 to 10 bins).
        assert!(
            found * 3 >= w as usize,
            "sample{}: line in {found} of {w} columns",
            s.n
        );
        let ours = bins(&dist);
        let (mut b, mut a10, mut a25, mut oo, mut to) = (0, 0, 0, 0, 0);
        let mut cells = Vec::new();
        for (o, t) in ours.iter().zip(&s.theirs) {
            match (o, t) {
                (Some(o), Some(t)) => {
                    b += 1;
                    let rel = (o - t).abs() / t;
                    a10 += (rel <= 0.10) as u32;
                    a25 += (rel <= 0.25) as u32;
                }
                (Some(_), None) => oo += 1,
                (None, Some(_)) => to += 1,
                _ => {}
            }
            cells.push(format!("{}/{}", fmt(*o), fmt(*t)));
        }
        println!(
            "| sample{} | {:?} | {found} | {found_on} | {b} | {a10} | {a25} | {oo} | {to} | {} |",
            s.n,
            s.side,
            cells.join(" ")
        );
        both += b;
        w10 += a10;
        w25 += a25;
        ours_only += oo;
        theirs_only += to;
    }
    println!(
        "| all | | | | {both} | {w10} ({:.0} %) | {w25} ({:.0} %) | {ours_only} | {theirs_only} | |",
        100.0 * w10 as f64 / both.max(1) as f64,
        100.0 * w25 as f64 / both.max(1) as f64
    );
}
