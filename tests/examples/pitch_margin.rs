//! Whether a wall square across the view can be told from a pitched floor
//! by where the fitted floor sits in the tilt band: over simulated suites,
//! the calibrated product's floor line in the middle column, as a fraction
//! of the band ([`tilt_band`]) from the calibrated row (positive: nearer),
//! and for each cut what treating a fit beyond it (on the near side) as an
//! obstacle would fix (false forwards) and break (free scenes it drives
//! through now). `cargo run --release -p laserline-tests --example
//! pitch_margin -- SEED... [--list]` (600 scenes a seed).
//!
//! A line on a wall and a line on a floor pitched towards it are both
//! straight and, per column, as bright (a Lambertian surface returns the
//! same light whatever the incidence, only spread over more or fewer
//! rows): one frame cannot tell them apart, and this measures how often a
//! band narrower on the near side would be right.
use laserline_kernel::decide::Decision;
use laserline_tests::pipeline::{calibrated_runs, seed_args, tilt_band};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let list = args.iter().any(|a| a == "--list");
    // (blocked scene driven into, free scene driven through, fit in bands)
    let mut seen: Vec<(bool, bool, f32)> = Vec::new();
    for run in calibrated_runs(seed_args(), 600) {
        let (Some(p), Some(v)) = (&run.product, &run.verdict) else {
            continue;
        };
        let (scene, t) = (&run.scene, &run.shot.truth);
        let mid = scene.width as u16 / 2;
        let (Some(prior), Some(floor)) = (p.prior_row(mid), v.floor) else {
            continue;
        };
        let Some(band) = tilt_band(scene, prior) else {
            continue;
        };
        // Nearer is lower in the image when the camera is above the
        // laser, higher when below.
        let nearer = if scene.rig.camera_height > scene.rig.laser_height {
            1.0
        } else {
            -1.0
        };
        let fit = nearer * (floor.row(mid as f32) - prior) / band.middle;
        let forward = v.decision == Decision::Forward;
        let free = t.expected == Decision::Forward;
        if list && forward {
            println!(
                "{} {} {} fit {fit:.2} of {:.1} rows",
                run.seed, run.index, t.label, band.middle
            );
        }
        seen.push((forward && !free, forward && free, fit));
    }
    println!("| cut (of the band, near side) | false forwards fixed | free scenes stopped |");
    println!("| ---: | ---: | ---: |");
    for cut in [0.5f32, 0.6, 0.7, 0.8, 0.9, 1.0] {
        let fixed = seen.iter().filter(|s| s.0 && s.2 > cut).count();
        let broken = seen.iter().filter(|s| s.1 && s.2 > cut).count();
        println!("| {cut:.1} | {fixed} | {broken} |");
    }
    let ff = seen.iter().filter(|s| s.0).count();
    let fw = seen.iter().filter(|s| s.1).count();
    println!("of {ff} false forwards and {fw} free scenes driven through");
}
