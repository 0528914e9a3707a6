//! Why the calibrated product decides what it does on one simulated scene:
//! its verdict and gaps, and for each gap the frame's pixels at the truth's
//! laser row (debugging aid): `cargo run --release -p laserline-tests
//! --example why -- SEED INDEX`. `TRUTH=1` adds the truth across the
//! corridor, `PRIOR=1` the rig, band and prior, `COLS=A:B:STEP` the line
//! profile of every STEP-th column in `A..B` beside the truth and the
//! calibration (row / peak), `SIZE=WxH`
//! the scene at another size than 640x480.
use laserline_tests::pipeline::{product_decision, Product, SimDetector};
use laserline_tests::sim::{random_scene, shoot};

fn main() {
    let a: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (seed, i) = (
        a.first().copied().unwrap_or(1),
        a.get(1).copied().unwrap_or(0),
    );
    // `SIZE=WxH`: the scene rendered at another size (default 640x480).
    let (ww, hh): (u32, u32) = std::env::var("SIZE")
        .ok()
        .and_then(|s| {
            let (a, b) = s.split_once('x')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .unwrap_or((640, 480));
    let scene = random_scene(seed, i, ww, hh);
    let shot = shoot(&scene);
    let f = &shot.frame;
    let mut p = Product::calibrated_for_scene(&scene).expect("calibration");
    let v = product_decision(f, &mut p);
    let t = &shot.truth;
    println!(
        "scene {seed}/{i} {} lux {:.0}: expected {:?}, got {:?} ({:?}) free {:.2}/{:.2} coverage {:.2}",
        t.label, t.lux, t.expected, v.decision, v.reason, v.free_left, v.free_right, v.line_coverage
    );
    println!(
        "truth corridor {:?} blocked cols {}",
        t.corridor, t.blocked_columns
    );
    if std::env::var("TRUTH").is_ok() {
        for x in (t.corridor[0]..t.corridor[1]).step_by(8) {
            let ct = &t.columns[x as usize];
            println!(
                "  x {x}: truth {:?} row {:?} floor {:?} dist {:?}; ours {:?} floor {:?}",
                ct.kind,
                ct.row.map(|r| r.round()),
                ct.floor_row.map(|r| r.round()),
                ct.distance_mm.map(|d| d.round()),
                p.prior_row(x).map(|r| r.round()),
                v.floor.map(|f| f.row(x as f32).round()),
            );
        }
    }
    if std::env::var("PRIOR").is_ok() {
        let mid = p.prior_row(ww as u16 / 2).unwrap_or(f32::NAN);
        println!(
            "rig {:?}; band {:?}",
            scene.rig,
            laserline_tests::pipeline::tilt_band(&scene, mid)
        );
        for x in (0..ww as u16).step_by((ww as usize / 40).max(1)) {
            let ct = &t.columns[x as usize];
            print!(
                "{x}:{:?}/{:?} ",
                p.prior_row(x).map(|r| r.round()),
                ct.floor_row.map(|r| r.round())
            );
        }
        println!();
    }
    if let Ok(cols) = std::env::var("COLS") {
        let n: Vec<u16> = cols.split(':').filter_map(|a| a.parse().ok()).collect();
        let (a, b, step) = (n[0], n[1], n.get(2).copied().unwrap_or(1).max(1));
        let cfg = p.config(f).expect("config");
        let mut d = Box::new(SimDetector::new(cfg).expect("detector"));
        let s = d.process_frame(&f.data, f.stride(), true).expect("frame");
        println!("threshold {} stripe {:?}", s.threshold, cfg.stripe);
        let floor = v.floor;
        for x in (a..b).step_by(step as usize) {
            let ct = &t.columns[x as usize];
            let pr = d.profile();
            let pt = |q: Option<laserline_kernel::LinePoint>| {
                q.map(|q| format!("{:.1}/{}/{}", q.row, q.peak, q.thickness))
                    .unwrap_or("-".into())
            };
            println!(
                "  x {x}: truth {:?} {:?} | floor {:?} | best {} second {} peak {:?} | calibrated {:?}/{:?}",
                ct.kind,
                ct.row.map(|r| r.round()),
                floor.map(|fl| fl.row(x as f32).round()),
                pt(pr.at(x)),
                pt(pr.second(x)),
                pr.peak(x).map(|k| (k.row, k.score)),
                p.prior_row(x).map(|r| r.round()),
                p.prior_peak(x),
            );
        }
    }
    for g in &v.gaps {
        println!(
            "gap {}..{} {:?} row {:?} seen {}",
            g.left, g.right, g.kind, g.row, g.seen
        );
        for x in (g.left..g.right).step_by(((g.right - g.left) / 6).max(1) as usize) {
            let ct = &t.columns[x as usize];
            let r = ct.row.or(ct.floor_row).unwrap_or(0.0).round() as usize;
            // Rows past the frame (a truth row at its edge) print as None.
            let px = |y: usize| {
                let o = y * f.stride() + x as usize * 3;
                f.data.get(o..o + 3).map(|p| (p[0], p[1], p[2]))
            };
            println!(
                "  x {x}: truth {:?} row {:?} prior {:?}; pixels at row-3 {:?} row {:?} row+3 {:?}",
                ct.kind,
                ct.row.map(|r| r.round()),
                p.prior_row(x).map(|r| r.round()),
                px(r.saturating_sub(3)),
                px(r),
                px(r + 3)
            );
        }
    }
}
