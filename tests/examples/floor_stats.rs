//! How far each scene's floor sits from its calibration, and how thick the
//! line is on the floor and on obstacles relative to the calibrated floor
//! (debugging aid): `cargo run --release -p laserline-tests --example
//! floor_stats -- [SCENES]`.
use laserline_tests::pipeline::{Product, SimDetector};
use laserline_tests::sim::{random_scene, render, shoot, HitKind, Scene};

fn profile_of(
    frame: &laserline_tests::sim::Frame,
    scene: &Scene,
) -> Vec<Option<(f32, u16, u8, f32)>> {
    let c = Product::for_scene(scene).config(frame).unwrap();
    let w = c.width;
    let mut d = Box::new(SimDetector::new(c).unwrap());
    let s = d.process_frame(&frame.data, frame.stride(), true).unwrap();
    let t = s.threshold as f32;
    (0..w)
        .map(|x| {
            d.profile().at(x).map(|p| {
                // Equivalent width: total excess over the peak's excess.
                let eq = p.strength as f32 / (p.peak as f32 - t).max(1.0);
                (p.row, p.thickness, p.peak, eq)
            })
        })
        .collect()
}

fn pct(v: &mut [f32], p: f32) -> f32 {
    if v.is_empty() {
        return f32::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f32 * p) as usize]
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let (mut mids, mut ends) = (Vec::new(), Vec::new());
    let mut walls = Vec::new();
    let (mut th_floor, mut th_obst) = (Vec::new(), Vec::new());
    let (mut eq_floor, mut eq_obst, mut eq_wall) = (Vec::new(), Vec::new(), Vec::new());
    let mut eq_scene: Vec<(u64, f32, String)> = Vec::new();
    for i in 0..n {
        let scene = random_scene(1, i, 640, 480);
        let shot = shoot(&scene);
        let mut cal = scene.clone();
        cal.world = cal.world.floor_only();
        cal.rig.roll = 0.0;
        cal.rig.pitch = 0.0;
        let cframe = render(&cal);
        let cp = profile_of(&cframe, &scene);
        let fp = profile_of(&shot.frame, &scene);
        let t = &shot.truth;
        let w = t.columns.len();
        let d = |x: usize| -> Option<f32> { Some(t.columns[x].floor_row? - cp[x]?.0) };
        if let (Some(a), Some(m), Some(b)) = (d(5), d(w / 2), d(w - 6)) {
            mids.push(m);
            ends.push((a - m).abs().max((b - m).abs()));
            if m.abs() > 8.0 {
                println!(
                    "scene {i}: floor {m:+.1} rows from calibration ({})",
                    t.label
                );
            }
        }
        let tag = if t.label.contains("near-wall") {
            "wall"
        } else {
            ""
        };
        let mut mine: Vec<f32> = Vec::new();
        for x in 0..w {
            let (Some(c), Some(f)) = (cp[x], fp[x]) else {
                continue;
            };
            let ratio = f.1 as f32 / c.1.max(1) as f32;
            let eq = f.3 / c.3.max(0.1);
            if tag.is_empty() == (t.columns[x].kind == HitKind::Floor) {
                mine.push(eq);
            }
            match t.columns[x].kind {
                HitKind::Floor => {
                    th_floor.push(ratio);
                    eq_floor.push(eq);
                }
                HitKind::Obstacle => {
                    th_obst.push(ratio);
                    eq_obst.push(eq);
                    if !tag.is_empty() {
                        eq_wall.push(eq);
                    }
                    if let (Some(r), Some(m)) = (t.columns[x].row, d(w / 2)) {
                        if !tag.is_empty() && x == w / 2 {
                            walls.push((i, r - cp[x].unwrap().0, m));
                        }
                    }
                }
                _ => {}
            }
        }
        if mine.len() > 20 {
            let m = pct(&mut mine, 0.5);
            eq_scene.push((i, m, t.label.clone()));
        }
    }
    for (name, v) in [
        ("floor", &mut eq_floor),
        ("obstacle", &mut eq_obst),
        ("near wall", &mut eq_wall),
    ] {
        println!(
            "equivalent width / calibrated on {name}: p10 {:.2} p25 {:.2} p50 {:.2} p75 {:.2} p90 {:.2} (n {})",
            pct(v, 0.1),
            pct(v, 0.25),
            pct(v, 0.5),
            pct(v, 0.75),
            pct(v, 0.9),
            v.len()
        );
    }
    let (walls_eq, floors_eq): (Vec<_>, Vec<_>) =
        eq_scene.iter().partition(|e| e.2.contains("near-wall"));
    let mut f: Vec<f32> = floors_eq.iter().map(|e| e.1).collect();
    println!(
        "per-scene median equivalent-width ratio, floor columns of other scenes: p1 {:.2} p5 {:.2} p50 {:.2} p95 {:.2} p99 {:.2}",
        pct(&mut f, 0.01), pct(&mut f, 0.05), pct(&mut f, 0.5), pct(&mut f, 0.95), pct(&mut f, 0.99)
    );
    for e in walls_eq {
        println!("  near-wall scene {}: median ratio {:.2}", e.0, e.1);
    }
    println!(
        "floor offset from calibration, middle: p1 {:.1} p50 {:.1} p99 {:.1} max|.| {:.1} rows",
        pct(&mut mids.clone(), 0.01),
        pct(&mut mids.clone(), 0.5),
        pct(&mut mids.clone(), 0.99),
        mids.iter().fold(0f32, |a, b| a.max(b.abs())),
    );
    println!(
        "roll at the ends: p50 {:.1} p99 {:.1} max {:.1}",
        pct(&mut ends.clone(), 0.5),
        pct(&mut ends.clone(), 0.99),
        pct(&mut ends.clone(), 1.0)
    );
    for (i, off, m) in walls {
        println!(
            "near wall scene {i}: line {off:+.1} rows from calibration, floor would be {m:+.1}"
        );
    }
    for (name, v) in [("floor", &mut th_floor), ("obstacle", &mut th_obst)] {
        println!(
            "thickness / calibrated thickness on {name}: p10 {:.2} p50 {:.2} p90 {:.2} (n {})",
            pct(v, 0.1),
            pct(v, 0.5),
            pct(v, 0.9),
            v.len()
        );
    }
}
