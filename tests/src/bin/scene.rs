//! Renders one random scene of a suite and explains both pipelines' calls.
//!
//! `cargo run --release -p laserline-tests --bin scene -- --index I [--seed S]
//! [--size WxH] [--out FILE.png]`

use laserline_tests::pipeline::{product_decision, thesis_decision, Product};
use laserline_tests::sim::{random_scene, shoot, HitKind};
use std::process::ExitCode;

fn main() -> ExitCode {
    let (mut seed, mut index, mut w, mut h) = (1u64, 0u64, 640u32, 480u32);
    let mut out: Option<String> = None;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let v = it.next();
        let ok = match (a.as_str(), v) {
            ("--seed", Some(v)) => v.parse().map(|x| seed = x).is_ok(),
            ("--index", Some(v)) => v.parse().map(|x| index = x).is_ok(),
            ("--out", Some(v)) => {
                out = Some(v);
                true
            }
            ("--size", Some(v)) => v
                .split_once('x')
                .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
                .map(|(a, b)| (w, h) = (a, b))
                .is_some(),
            _ => false,
        };
        if !ok {
            eprintln!("scene: bad argument {a:?}; usage: scene --index I [--seed S] [--size WxH] [--out FILE.png]");
            return ExitCode::from(2);
        }
    }
    let t0 = std::time::Instant::now();
    let scene = random_scene(seed, index, w, h);
    let shot = shoot(&scene);
    eprintln!("rendered in {:.0} ms", t0.elapsed().as_secs_f64() * 1e3);
    let t = &shot.truth;
    println!("scene {index} (seed {seed}): {}", t.label);
    println!(
        "  rig: camera {:.3} m, laser {:.3} m, line at {:.3} m, row {:.2}, roll {:.3}, pitch {:.3}; lux {:.1}",
        scene.rig.camera_height,
        scene.rig.laser_height,
        scene.rig.nominal_distance,
        scene.rig.line_row,
        scene.rig.roll,
        scene.rig.pitch,
        scene.lux
    );
    println!(
        "  truth: expected {}, blocked {} ({} cols > {}), free L/R {}/{}, clearly freer {}",
        t.expected.as_str(),
        t.blocked,
        t.blocked_columns,
        t.min_block,
        t.free_left,
        t.free_right,
        t.clearly_freer
    );
    // Truth runs of the same kind.
    let mut x = 0;
    while x < t.columns.len() {
        let k = t.columns[x].kind;
        let s = x;
        while x < t.columns.len() && t.columns[x].kind == k {
            x += 1;
        }
        let mid = &t.columns[(s + x) / 2];
        if k != HitKind::Floor || x - s == t.columns.len() {
            println!(
                "    truth [{s}, {x}) {:?} row {:?} floor row {:?} dist {:?} mm",
                k, mid.row, mid.floor_row, mid.distance_mm
            );
        }
    }
    let step = (t.columns.len() / 8).max(1);
    let probe: Vec<String> = (0..t.columns.len())
        .step_by(step)
        .map(|x| {
            let c = &t.columns[x];
            format!(
                "{x}:{:.1}/{:.1}",
                c.row.unwrap_or(f32::NAN),
                c.floor_row.unwrap_or(f32::NAN)
            )
        })
        .collect();
    println!("    truth rows (column:row/floor row) {}", probe.join(" "));
    let v = product_decision(&shot.frame, &mut Product::for_scene(&scene));
    explain("ours", &v, w);
    match Product::calibrated_for_scene(&scene) {
        Some(mut p) => {
            let probe: Vec<String> = (0..w as u16)
                .step_by((w as usize / 8).max(1))
                .map(|x| format!("{x}:{:.1}", p.prior_row(x).unwrap_or(f32::NAN)))
                .collect();
            println!("  calibration floor rows {}", probe.join(" "));
            explain("ours calibrated", &product_decision(&shot.frame, &mut p), w);
        }
        None => println!("  ours calibrated: no floor line on the calibration frame"),
    }
    println!("  thesis: {}", thesis_decision(&shot.frame).as_str());
    if let Some(path) = out {
        let img = image::RgbImage::from_raw(w, h, shot.frame.data.clone());
        match img.map(|i| i.save(&path)) {
            Some(Ok(())) => {}
            Some(Err(e)) => {
                eprintln!("scene: {path}: {e}");
                return ExitCode::from(1);
            }
            None => return ExitCode::from(1),
        }
    }
    ExitCode::SUCCESS
}

fn explain(name: &str, v: &laserline_kernel::decide::Verdict, w: u32) {
    println!(
        "  {name}: {} ({}), blocked {}, coverage {:.2}, free L/R {:.2}/{:.2}, floor {:?}",
        v.decision.as_str(),
        v.reason.as_str(),
        v.corridor_blocked,
        v.line_coverage,
        v.free_left,
        v.free_right,
        v.floor.map(|f| (f.row(0.0), f.row(w as f32 - 1.0)))
    );
    for g in &v.gaps {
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
