//! The calibrated product when the floor was calibrated in other light than
//! the frame's (debugging aid for `SteeringParams::face_brightness`): over
//! scenes `FROM..TO` of `SEED`, each calibrated at `LUX` instead of its own
//! light, the false turns and false forwards with the brightness rule on and
//! off, and each clear scene where the rule changes the decision: `cargo run
//! --release -p laserline-tests --example light_change -- SEED FROM TO LUX`.
//! Each frame is auto-exposed for its own light (`run --auto-exposure`);
//! with `LOCK=1` its exposure and gain are the calibration's (`run`'s
//! default). A calibration refused at `LUX` (a room too bright for the
//! laser) is taken at 10 lux, as the suites take it; the lock stays at
//! `LUX`.
use laserline_kernel::decide::SteeringParams;
use laserline_kernel::Decision;
use laserline_tests::pipeline::{product_decision, scene_params, Product};
use laserline_tests::sim::{random_scene, shoot};

fn main() {
    let a: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let [seed, from, to, lux] = a[..] else {
        eprintln!("usage: light_change SEED FROM TO LUX");
        std::process::exit(2);
    };
    let cal_lux = lux as f64;
    // `LOCK=1`: exposure and gain locked at the calibration's (as `run`
    // locks them by default); otherwise each frame is auto-exposed for its
    // own light (`run --auto-exposure`).
    let locked = std::env::var_os("LOCK").is_some();
    let (mut n_free, mut ft_on, mut ft_off, mut n_bl, mut ff_on, mut ff_off) = (0, 0, 0, 0, 0, 0);
    for i in from..to {
        let mut scene = random_scene(seed, i, 640, 480);
        if locked {
            scene.sensor.locked_at = Some(cal_lux);
        }
        let shot = shoot(&scene);
        let t = &shot.truth;
        let mut cs = scene.clone();
        cs.lux = cal_lux;
        cs.sensor.locked_at = None;
        let params = |face_brightness: f32| SteeringParams {
            face_brightness,
            ..scene_params(&scene)
        };
        let (Some(mut on), Some(mut off)) = (
            Product::calibrated_with(&cs, params(SteeringParams::default().face_brightness)),
            Product::calibrated_with(&cs, params(0.0)),
        ) else {
            continue;
        };
        let von = product_decision(&shot.frame, &mut on).decision;
        let voff = product_decision(&shot.frame, &mut off).decision;
        if t.blocked {
            n_bl += 1;
            ff_on += (von == Decision::Forward) as u32;
            ff_off += (voff == Decision::Forward) as u32;
        } else {
            n_free += 1;
            ft_on += (von != Decision::Forward) as u32;
            ft_off += (voff != Decision::Forward) as u32;
            if von != voff {
                println!("flip {seed}/{i} {:?} lux {:.0}", t.light, t.lux);
            }
        }
    }
    println!("cal lux {cal_lux}: free {n_free} false turns on {ft_on} off {ft_off}; blocked {n_bl} false fwd on {ff_on} off {ff_off}");
}
