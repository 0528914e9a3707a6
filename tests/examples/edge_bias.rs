//! Where the calibrated product puts gap edges against the truth's
//! (debugging aid): `cargo run --release -p laserline-tests --example
//! edge_bias -- SEED N [WIDTH HEIGHT]` (640 480 unless given). For every
//! truth run of blocking columns, the
//! nearest reported gap's left and right edges minus the truth's, and the
//! free columns per side minus the truth's.
use laserline_tests::pipeline::{product_decision, Product};
use laserline_tests::sim::{random_scene, shoot};
use std::collections::BTreeMap;

fn main() {
    let a: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (seed, n) = (
        a.first().copied().unwrap_or(1),
        a.get(1).copied().unwrap_or(200),
    );
    let (width, height) = (
        a.get(2).copied().unwrap_or(640) as u32,
        a.get(3).copied().unwrap_or(480) as u32,
    );
    let half = width / 2;
    let mut hist: [BTreeMap<i32, u32>; 2] = Default::default();
    let (mut side_err, mut sides) = (0i64, 0i64);
    for i in 0..n {
        let scene = random_scene(seed, i, width, height);
        let shot = shoot(&scene);
        let Some(mut p) = Product::calibrated_for_scene(&scene) else {
            continue;
        };
        let v = product_decision(&shot.frame, &mut p);
        let t = &shot.truth;
        if !t.blocked {
            continue;
        }
        let w = t.columns.len();
        let mut x = 0;
        while x < w {
            if !t.columns[x].kind.blocks() {
                x += 1;
                continue;
            }
            let s = x;
            while x < w && t.columns[x].kind.blocks() {
                x += 1;
            }
            if x - s < 12 {
                continue;
            }
            for (k, edge) in [(0usize, s), (1, x)] {
                if edge == 0 || edge == w {
                    continue;
                }
                let best = v
                    .gaps
                    .iter()
                    .map(|g| if k == 0 { g.left as i32 } else { g.right as i32 } - edge as i32)
                    .min_by_key(|d| d.abs());
                if let Some(d) = best.filter(|d| d.abs() <= 12) {
                    *hist[k].entry(d).or_default() += 1;
                }
            }
        }
        let ours = [v.free_left * half as f32, v.free_right * half as f32];
        for (o, tr) in ours.iter().zip([t.free_left, t.free_right]) {
            if tr < half {
                side_err += (o.round() as i64) - tr as i64;
                sides += 1;
            }
        }
    }
    for (k, name) in [
        (0, "left edges (ours - truth)"),
        (1, "right edges (ours - truth)"),
    ] {
        let tot: u32 = hist[k].values().sum();
        let mean: f64 = hist[k]
            .iter()
            .map(|(d, c)| *d as f64 * *c as f64)
            .sum::<f64>()
            / tot.max(1) as f64;
        println!("{name}: n {tot} mean {mean:.2}: {:?}", hist[k]);
    }
    println!(
        "free columns ours - truth on sides with blocking: mean {:.2} over {sides}",
        side_err as f64 / sides.max(1) as f64
    );
}
