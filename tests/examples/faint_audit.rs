//! Which columns the faint-floor rule ([`SteeringParams::faint_floor`]:
//! the line's peaks where it has no segment, its runner-up segments under
//! a brighter strip) takes for floor, by their true kind, over a simulated
//! suite: every calibrated scene judged with the rule and without it.
//! Prints the scenes where it took a column that is not floor, then the
//! totals. `cargo run --release -p laserline-tests --example faint_audit
//! -- SEED [SCENES]`.
//!
//! [`SteeringParams::faint_floor`]: laserline_kernel::decide::SteeringParams::faint_floor
use laserline_kernel::decide::Verdict;
use laserline_tests::pipeline::{product_decision, Product};
use laserline_tests::sim::{random_scene, shoot};
use std::collections::BTreeMap;

/// Whether each column is in one of the verdict's gaps.
fn in_gaps(v: &Verdict, width: usize) -> Vec<bool> {
    let mut g = vec![false; width];
    for gap in &v.gaps {
        g[gap.left as usize..gap.right as usize].fill(true);
    }
    g
}

fn main() {
    let arg = |i: usize, d: u64| {
        std::env::args()
            .nth(i)
            .map_or(d, |a| a.parse().expect("a number"))
    };
    let (seed, scenes) = (arg(1, 1), arg(2, 600));
    let mut total: BTreeMap<String, u32> = BTreeMap::new();
    for i in 0..scenes {
        let scene = random_scene(seed, i, 640, 480);
        let shot = shoot(&scene);
        let with = |faint_floor| {
            let mut p = *Product::for_scene(&scene).params();
            p.faint_floor = faint_floor;
            Product::calibrated_with(&scene, p)
        };
        let (Some(mut off), Some(mut on)) = (with(false), with(true)) else {
            continue;
        };
        let (v0, v1) = (
            product_decision(&shot.frame, &mut off),
            product_decision(&shot.frame, &mut on),
        );
        let (g0, g1) = (in_gaps(&v0, 640), in_gaps(&v1, 640));
        let mut here: BTreeMap<String, u32> = BTreeMap::new();
        for x in (0..640).filter(|&x| g0[x] && !g1[x]) {
            *here
                .entry(format!("{:?}", shot.truth.columns[x].kind))
                .or_default() += 1;
        }
        if here.keys().any(|k| k != "Floor") {
            println!(
                "{seed}/{i} {}: {:?} -> {:?}, taken for floor: {here:?}",
                shot.truth.label, v0.decision, v1.decision
            );
        }
        for (k, n) in here {
            *total.entry(k).or_default() += n;
        }
    }
    println!("seed {seed}, {scenes} scenes: columns taken for floor by true kind {total:?}");
}
