//! Prints a simulated scene's line profile every 20 columns (debugging aid).
use laserline_tests::pipeline::{Product, SimDetector};
use laserline_tests::sim::{random_scene, shoot};

fn main() {
    let i: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0);
    let scene = random_scene(1, i, 640, 480);
    let shot = shoot(&scene);
    let f = &shot.frame;
    let c = Product::for_scene(&scene).config(f).unwrap();
    let mut d = Box::new(SimDetector::new(c).unwrap());
    let s = d.process_frame(&f.data, f.stride(), true).unwrap();
    println!(
        "threshold {} line_columns {} runs {}",
        s.threshold, s.line_columns, s.runs
    );
    for x in (0..640).step_by(20) {
        let p = d.profile().at(x);
        println!("{x}: {:?} peak {:?}", p, d.profile().peak(x));
    }
}
