//! Line-row error on clear floor columns over many simulated scenes
//! (debugging aid): percentiles of |profile row − true row|, by light.
use laserline_tests::pipeline::{Product, SimDetector};
use laserline_tests::sim::{random_scene, shoot, HitKind};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(120);
    let mut errs: Vec<Vec<f32>> = vec![Vec::new(); 4];
    let mut missing = [0usize; 4];
    let mut total = [0usize; 4];
    for i in 0..n {
        let scene = random_scene(1, i, 640, 480);
        let shot = shoot(&scene);
        let f = &shot.frame;
        let mut c = Product::for_scene(&scene).config(f).unwrap();
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u16>().ok());
        if let Some(v) = env("LG") {
            c.line_gap = v;
        }
        if let Some(v) = env("RIDGE") {
            c.ridge = v as u8;
        }
        if let Some(v) = env("SMOOTH") {
            c.smooth = v as u8;
        }
        let mut d = Box::new(SimDetector::new(c).unwrap());
        d.process_frame(&f.data, f.stride(), true).unwrap();
        let li = (i % 4) as usize;
        for (x, col) in shot.truth.columns.iter().enumerate() {
            if col.kind != HitKind::Floor {
                continue;
            }
            let Some(tr) = col.row else { continue };
            if !(c.stripe.start as f32..c.stripe.end as f32).contains(&tr) {
                continue;
            }
            total[li] += 1;
            match d.profile().at(x as u16) {
                Some(p) => errs[li].push((p.row - tr).abs()),
                None => missing[li] += 1,
            }
        }
    }
    for (li, e) in errs.iter_mut().enumerate() {
        e.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let q = |p: f32| {
            e.get(((e.len() as f32 - 1.0) * p) as usize)
                .copied()
                .unwrap_or(f32::NAN)
        };
        println!(
            "light {li}: {} cols, missing {:.1}%, |err| p50 {:.2} p90 {:.2} p95 {:.2} p99 {:.2}, >3: {:.1}%",
            total[li],
            100.0 * missing[li] as f32 / total[li].max(1) as f32,
            q(0.5), q(0.9), q(0.95), q(0.99),
            100.0 * e.iter().filter(|&&v| v > 3.0).count() as f32 / total[li].max(1) as f32
        );
    }
}
