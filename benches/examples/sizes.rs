//! Prints the kernel's state size (`core::mem::size_of`) for the detector
//! types the app and the benches use and for 640- and 1640-wide frames,
//! with worst-case capacities (`R = W/2` runs, `L = 2R` slots: never
//! overflows) and with smaller ones (an overflow is flagged and the
//! decision is `Stop`), and with the ridge ring sized for the
//! configuration (the fifth parameter: `2 · ridge + 1` rows; 31 by
//! default). `cargo run -p laserline-benches --example sizes`
use laserline_kernel::decide::Steering;
use laserline_kernel::{Detector, Labeler, LineProfile};
use std::mem::size_of;

macro_rules! row {
    ($what:literal, $t:ty) => {
        println!(
            "| {} | `{}` | {} | {:.1} |",
            $what,
            stringify!($t),
            size_of::<$t>(),
            size_of::<$t>() as f64 / 1024.0
        );
    };
}

fn main() {
    println!("| what | type | bytes | KiB |");
    println!("|---|---|---:|---:|");
    row!("app (`laserline`, up to 4096 wide, every ridge)", Detector<4096, 2048, 4096, 1024>);
    row!("640 wide, worst case, every ridge", Detector<640, 320, 640, 256>);
    row!("640 wide, 64 runs/row, 128 slots, every ridge (ring 31 rows)", Detector<640, 64, 128, 64>);
    row!("640x480 defaults (ridge 12: ring 25 rows), 64 runs/row, 128 slots", Detector<640, 64, 128, 64, 25>);
    row!("640x480 defaults, 32 runs/row, 64 slots", Detector<640, 32, 64, 32, 25>);
    row!("640 wide, plain (ridge 0: ring 1 row), 64 runs/row, 128 slots", Detector<640, 64, 128, 64, 1>);
    row!("1640 wide, worst case, every ridge", Detector<1640, 820, 1640, 256>);
    row!("1640x1232 defaults (ridge 15: ring 31 rows), 64 runs/row, 128 slots", Detector<1640, 64, 128, 64, 31>);
    row!("1640 wide, plain, 64 runs/row, 128 slots", Detector<1640, 64, 128, 64, 1>);
    row!("line profile, 640 columns", LineProfile<640>);
    row!("line profile, 1640 columns", LineProfile<1640>);
    row!("labeller, 320 runs, 640 slots, 256 blobs", Labeler<320, 640, 256>);
    row!("labeller, 64 runs, 128 slots, 64 blobs", Labeler<64, 128, 64>);
    row!("steering, 640 columns", Steering<640>);
    row!("steering, 1640 columns", Steering<1640>);
}
