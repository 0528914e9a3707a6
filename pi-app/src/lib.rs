//! The parsers and file readers of the `laserline` app, as a library so that
//! the fuzz targets (`fuzz/`) and tests can call them directly. The binary
//! (`main.rs`) uses these modules through `laserline::...`.
//!
//! This is not a published API: the items are the app's own internals.
#![allow(missing_docs)]

pub mod config_file;
pub mod cpu;
pub mod floor;
pub mod frames;
pub mod options;
pub mod ranges;
pub mod record;
