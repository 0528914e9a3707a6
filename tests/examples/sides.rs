//! How well the calibrated product measures each side's free floor, the
//! quantity its turn rule compares ([`SteeringParams::side_margin`]), over
//! simulated suites: the error of our left-minus-right free fraction
//! against the truth's, by line coverage, on the blocked scenes near the
//! truth's own boundary (a difference of 0.1–0.35 of a half), and what
//! other margins would give. `cargo run --release -p laserline-tests
//! --example sides -- SEED... [--scenes N]` (600 scenes a seed).
//!
//! Only the side rule is replayed at other margins: the corridor's test,
//! and so every forward decision, is the product's own.
//!
//! [`SteeringParams::side_margin`]: laserline_kernel::decide::SteeringParams::side_margin
use laserline_kernel::decide::Decision;
use laserline_tests::pipeline::{product_decision, Product};
use laserline_tests::sim::{random_scene, shoot};

/// One blocked scene, as the side rule sees it.
struct Seen {
    expected: Decision,
    clearly_freer: bool,
    corridor_blocked: bool,
    decision: Decision,
    ours: (f32, f32),
    truth: (f32, f32),
    coverage: f32,
}

fn main() {
    let mut seeds = Vec::new();
    let mut scenes = 600u64;
    let mut a = std::env::args().skip(1);
    while let Some(s) = a.next() {
        if s == "--scenes" {
            scenes = a.next().and_then(|n| n.parse().ok()).expect("--scenes N");
        } else {
            seeds.push(s.parse::<u64>().expect("a seed is a number"));
        }
    }
    if seeds.is_empty() {
        seeds.push(1);
    }
    let mut seen = Vec::new();
    for &seed in &seeds {
        for i in 0..scenes {
            let scene = random_scene(seed, i, 640, 480);
            let shot = shoot(&scene);
            let t = &shot.truth;
            if !t.blocked {
                continue;
            }
            let mut p = Product::calibrated_for_scene(&scene).expect("calibration");
            let v = product_decision(&shot.frame, &mut p);
            let half = (t.columns.len() / 2) as f32;
            seen.push(Seen {
                expected: t.expected,
                clearly_freer: t.clearly_freer,
                corridor_blocked: v.corridor_blocked,
                decision: v.decision,
                ours: (v.free_left, v.free_right),
                truth: (t.free_left as f32 / half, t.free_right as f32 / half),
                coverage: v.line_coverage,
            });
        }
    }
    println!(
        "seeds {seeds:?}, {scenes} scenes each: {} blocked",
        seen.len()
    );
    println!("error of |left − right| toward the truth's freer side (truth 0.1–0.35):");
    println!("| coverage | scenes | mean | median | spread |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for (lo, hi) in [(0.0, 0.3), (0.3, 0.6), (0.6, 0.9), (0.9, 1.01)] {
        let mut e: Vec<f32> = seen
            .iter()
            .filter(|s| s.corridor_blocked && s.coverage >= lo && s.coverage < hi)
            .filter_map(|s| {
                let td = s.truth.0 - s.truth.1;
                let od = s.ours.0 - s.ours.1;
                (0.1..=0.35)
                    .contains(&td.abs())
                    .then(|| (od - td) * td.signum())
            })
            .collect();
        if e.is_empty() {
            continue;
        }
        e.sort_by(f32::total_cmp);
        let n = e.len() as f32;
        let mean = e.iter().sum::<f32>() / n;
        let sd = (e.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n).sqrt();
        println!(
            "| {lo:.1}–{hi:.1} | {} | {mean:+.3} | {:+.3} | {sd:.3} |",
            e.len(),
            e[e.len() / 2]
        );
    }
    println!(
        "the side rule at other margins (direction: clearly freer side; stop right: neither):"
    );
    println!("| margin | direction | stop right |");
    println!("| ---: | ---: | ---: |");
    let (dn, sn) = (
        seen.iter().filter(|s| s.clearly_freer).count(),
        seen.iter().filter(|s| !s.clearly_freer).count(),
    );
    for m in [0.1f32, 0.15, 0.18, 0.2, 0.22, 0.25] {
        let (mut d, mut st) = (0, 0);
        for s in &seen {
            let dec = if !s.corridor_blocked {
                s.decision
            } else if s.ours.0 > s.ours.1 + m {
                Decision::Left
            } else if s.ours.1 > s.ours.0 + m {
                Decision::Right
            } else {
                Decision::Stop
            };
            if s.clearly_freer {
                d += (dec == s.expected) as u32;
            } else {
                st += (dec == Decision::Stop) as u32;
            }
        }
        println!("| {m:.2} | {d}/{dn} | {st}/{sn} |");
    }
}
