//! `laserline-clock`: the core's clock as it runs now, in GHz, for turning a
//! model's cycles into time on a machine whose counters a virtual machine
//! hides (`perf stat` counts nothing here) and whose turbo is unknown.
//!
//! It times a chain of dependent `xor` and `rotate` operations, one cycle
//! each on every x86-64 and aarch64 core in use, 400 million pairs, best of
//! seven, and prints `GHZ` (two cycles a pair). `benches/model_check.sh`
//! uses it.

use std::hint::black_box;
use std::time::Instant;

fn main() {
    let k = black_box(0x9e37_79b9_7f4a_7c15u64);
    let n: u64 = 400_000_000;
    let mut best = f64::MAX;
    for _ in 0..7 {
        let mut x = black_box(1u64);
        let t = Instant::now();
        for _ in 0..n {
            x = (x ^ k).rotate_left(7);
        }
        black_box(x);
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!("{:.3}", 2.0 * n as f64 / best / 1e9);
}
