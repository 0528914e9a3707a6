//! Test support for laserline: a reference labeller to check the kernel
//! against, the scene simulator that renders frames with ground truth, and
//! the pipelines (the thesis baseline and ours) the accuracy suites compare.

pub mod accuracy;
pub mod pipeline;
pub mod reference;
pub mod sim;
