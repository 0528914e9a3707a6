//! Prints the kernel state size of a few detector instances.
use laserline_kernel::{Detector, Labeler, LineProfile};
use std::mem::size_of;

fn main() {
    println!("LineProfile<640> {}", size_of::<LineProfile<640>>());
    println!("LineProfile<1640> {}", size_of::<LineProfile<1640>>());
    println!("Labeler<64,128,32> {}", size_of::<Labeler<64, 128, 32>>());
    println!("Labeler<320,640,64> {}", size_of::<Labeler<320, 640, 64>>());
    println!(
        "Detector<640,64,128,32> {}",
        size_of::<Detector<640, 64, 128, 32>>()
    );
    println!(
        "Detector<640,80,160,32> {}",
        size_of::<Detector<640, 80, 160, 32>>()
    );
    println!(
        "Detector<640,320,640,64> {}",
        size_of::<Detector<640, 320, 640, 64>>()
    );
    println!(
        "Detector<1640,164,328,32> {}",
        size_of::<Detector<1640, 164, 328, 32>>()
    );
    println!(
        "Detector<1640,820,1640,64> {}",
        size_of::<Detector<1640, 820, 1640, 64>>()
    );
    println!(
        "Detector<4096,2048,4096,1024> {}",
        size_of::<Detector<4096, 2048, 4096, 1024>>()
    );
}
