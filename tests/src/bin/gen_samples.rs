//! Renders the sample frames the README runs on: `samples/*.png` at the
//! repository root and `samples/truth.json` with each frame's expected
//! decision.
//!
//! `cargo run --release -p laserline-tests --bin gen_samples [-- --out DIR] [--size WxH]`
//!
//! The committed samples are 320×240: a noisy 640×480 frame does not
//! compress below ~750 KB as PNG (sensor noise is incompressible), and the
//! repository keeps each sample under 200 KB. `--size 640x480` renders the
//! same scenes at full size.

use laserline_tests::pipeline::{product_decision, thesis_decision, Product};
use laserline_tests::sim::{sample_scenes, shoot};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Serialize)]
struct Entry {
    file: String,
    expected: &'static str,
    blocked: bool,
    clearly_freer: bool,
    light: &'static str,
    lux: f32,
    corridor: [u16; 2],
    nominal_distance_mm: f32,
    description: String,
    product: &'static str,
    thesis: &'static str,
}

fn main() -> ExitCode {
    let mut out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../samples");
    let (mut width, mut height) = (320u32, 240u32);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => match args.next() {
                Some(d) => out = PathBuf::from(d),
                None => {
                    eprintln!("gen_samples: --out needs a folder");
                    return ExitCode::from(2);
                }
            },
            "--size" => {
                let parsed = args.next().and_then(|v| {
                    let (w, h) = v.split_once('x')?;
                    Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?))
                });
                match parsed {
                    Some((w, h)) if (16..=1024).contains(&w) && (16..=4096).contains(&h) => {
                        (width, height) = (w, h)
                    }
                    _ => {
                        eprintln!(
                            "gen_samples: --size needs WxH with 16 <= W <= 1024, e.g. 640x480"
                        );
                        return ExitCode::from(2);
                    }
                }
            }
            _ => {
                eprintln!("gen_samples: unknown argument {a:?} (usage: gen_samples [--out DIR] [--size WxH])");
                return ExitCode::from(2);
            }
        }
    }
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("gen_samples: {}: cannot create folder: {e}", out.display());
        return ExitCode::from(1);
    }
    let mut entries = Vec::new();
    for (name, scene) in sample_scenes(width, height) {
        let shot = shoot(&scene);
        let file = format!("{name}.png");
        let path = out.join(&file);
        let img =
            image::RgbImage::from_raw(shot.frame.width, shot.frame.height, shot.frame.data.clone());
        let Some(img) = img else {
            eprintln!("gen_samples: {name}: frame size mismatch");
            return ExitCode::from(1);
        };
        if let Err(e) = write_png(&path, &img) {
            eprintln!("gen_samples: {}: cannot write: {e}", path.display());
            return ExitCode::from(1);
        }
        let ours = product_decision(&shot.frame, &mut Product::for_scene(&scene));
        let t = &shot.truth;
        entries.push(Entry {
            file,
            expected: t.expected.as_str(),
            blocked: t.blocked,
            clearly_freer: t.clearly_freer,
            light: t.light,
            lux: t.lux,
            corridor: t.corridor,
            nominal_distance_mm: t.nominal_distance_mm,
            description: t.label.clone(),
            product: ours.decision.as_str(),
            thesis: thesis_decision(&shot.frame).as_str(),
        });
        let e = entries.last().expect("just pushed");
        println!(
            "{:<20} expected {:<8} ours {:<8} ({}) thesis {:<8} {}",
            e.file,
            e.expected,
            e.product,
            ours.reason.as_str(),
            e.thesis,
            e.description
        );
        for g in &ours.gaps {
            println!(
                "    gap [{}, {}) {} row {:?} seen {}",
                g.left,
                g.right,
                g.kind.as_str(),
                g.row,
                g.seen
            );
        }
    }
    let json = serde_json::json!({
        "generator": "cargo run --release -p laserline-tests --bin gen_samples",
        "frames": entries,
    });
    let path = out.join("truth.json");
    let text = serde_json::to_string_pretty(&json).expect("serialisable") + "\n";
    if let Err(e) = std::fs::write(&path, text) {
        eprintln!("gen_samples: {}: cannot write: {e}", path.display());
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

fn write_png(path: &std::path::Path, img: &image::RgbImage) -> image::ImageResult<()> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    PngEncoder::new_with_quality(file, CompressionType::Best, FilterType::Adaptive).write_image(
        img.as_raw(),
        img.width(),
        img.height(),
        image::ExtendedColorType::Rgb8,
    )
}
