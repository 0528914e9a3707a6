//! Test support for laserline: a reference labeller to check the kernel
//! against, and the scene simulator that renders frames with ground truth.

pub mod reference;
