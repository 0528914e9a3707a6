//! Audit (debugging aid): forward verdicts beside a *seen* farther segment
//! that is itself within the tilt band of the calibrated floor, i.e. where
//! the fitted floor could be a wide face and the farther segment the floor.
use laserline_kernel::decide::{Decision, GapKind};
use laserline_tests::pipeline::{product_decision, tilt_band, Product};
use laserline_tests::sim::{random_scene, shoot};

fn main() {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let mut rows = Vec::new();
    for &seed in &seeds {
        for i in 0..600u64 {
            let scene = random_scene(seed, i, 640, 480);
            let shot = shoot(&scene);
            let Some(mut p) = Product::calibrated_for_scene(&scene) else {
                continue;
            };
            let v = product_decision(&shot.frame, &mut p);
            if v.decision != Decision::Forward {
                continue;
            }
            let t = &shot.truth;
            let Some(floor) = v.floor else { continue };
            let mut best: Option<(u16, f32, f32, f32)> = None;
            for g in &v.gaps {
                if g.kind != GapKind::Hole {
                    continue;
                }
                let w = g.right - g.left;
                let (Some(row), true) = (g.row, g.seen as u32 * 10 >= w as u32 * 9) else {
                    continue;
                };
                let mid = (g.left + g.right) / 2;
                let (Some(prior), Some(band)) = (
                    p.prior_row(mid),
                    p.prior_row(mid).and_then(|r| tilt_band(&scene, r)),
                ) else {
                    continue;
                };
                let from_prior = (row - prior) / band.middle;
                let from_fit = row - floor.row(mid as f32);
                if best.is_none_or(|b| w > b.0) {
                    best = Some((w, from_prior, from_fit, band.middle));
                }
            }
            if let Some((w, fp, ff, bm)) = best {
                rows.push((seed, i, t.expected, w, fp, ff, bm, t.label.clone()));
            }
        }
    }
    for r in &rows {
        println!(
            "{}/{} expected {:?} width {} from_prior {:.2} bands from_fit {:.1} rows (band {:.1}) {}",
            r.0, r.1, r.2, r.3, r.4, r.5, r.6, r.7
        );
    }
}
