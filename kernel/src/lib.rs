//! # laserline-kernel
//!
//! A `no_std`, allocation-free detector for a line laser seen by a camera.
//! One frame in, one verdict out: rows of the camera's own bytes stream
//! through five small stages, each in its own module.
//!
//! ```text
//! row bytes ─► pixel::score_row ─► smooth ─► ridge ─► runs::extract ─► label::Labeler ─► blobs
//!                (laser-ness)      (along   (minus the   ([start,end))    (union-find,      (OpenCV
//!                                   the row) rows ±d)          │           stats per run)    stats)
//!                                                              └────────► line::LineProfile ─► decide
//! ```
//!
//! * [`pixel`] turns a row (grey, RGB/BGR, RGBA/BGRA, YUYV/UYVY) into one
//!   score byte per pixel: red, redness (R − max(G, B)), luma, or Cr.
//! * [`smooth`] averages each score along its row (the line is horizontal,
//!   noise is not); [`ridge`] subtracts the higher of the scores `d` rows
//!   above and below (a thin line stays, a red surface or a step goes),
//!   streamed through a ring of rows, each row emitted `d` rows late.
//! * [`runs`] cuts the scores above the threshold into `[start, end)` runs.
//! * [`label`] joins runs with the row above in a single pass (4- or
//!   8-connected) and keeps area, bounding box and centroid sums per blob;
//!   no label image is written and finished blobs leave at once.
//! * [`line`](mod@line) keeps, per column, the sub-pixel row and strength of
//!   the line (the brightest segment, and the runner-up).
//! * [`threshold`] picks the threshold from the stripe's own statistics.
//! * [`band`] finds the rows the line occupies on clear-floor frames, to
//!   choose the stripe.
//! * [`range`] turns line rows into distances (the 2010 paper's
//!   `D = h / tan(pfc·rpc + ro)`, or a laser pitched at the floor), fits the
//!   model to measured points, and tells obstacles (nearer) from holes.
//! * [`decide`] turns it into forward / left / right / stop.
//! * [`drive`] puts the decision on pins (`embedded-hal` 1.0): steering
//!   and the laser, with one safe state.
//! * [`strobe`] pairs lit and dark frames when the laser is strobed for
//!   ambient rejection, and drops pairs the switch spoiled.
//!
//! * [`memscan`] is no stage: the plain read of the stripe's bytes that
//!   every speed figure (`laserline bench`, the benches) is a ratio to.
//!
//! [`Detector`] ties them together and owns every buffer.
//!
//! ## Bounds
//! Capacities are const generics: `W` columns, `R` runs per row, `L`
//! labeller slots, `B` blobs kept per frame. A row of `w` pixels has at most
//! ⌈w/2⌉ runs, so `R = ⌈W/2⌉` never overflows; the labeller needs at most
//! `2R` slots; `B` is a choice. When a frame exceeds a capacity the result is
//! flagged ([`FrameFlags`]) and the decision is `Stop` — never a panic, never
//! a silently truncated "clean" frame.
//!
//! ## Panics
//! None. Inputs are checked at the entry points ([`Config::validate`],
//! [`Detector::push_row`], [`label::Labeler::push_row`]) and reported as
//! `Result`s; the per-row hot path after those checks indexes only inside
//! buffers whose lengths were checked, and checks only with `debug_assert!`.
//!
//! ## Example
//! ```
//! use laserline_kernel::{Config, Detector, PixelFormat, Span, Threshold};
//!
//! // A 32×8 grey frame with a bright line on row 5.
//! let mut frame = [10u8; 32 * 8];
//! frame[5 * 32..6 * 32].fill(200);
//! let mut cfg = Config::new(32, 8, PixelFormat::Gray8);
//! cfg.stripe = Span::new(2, 8);
//! cfg.threshold = Threshold::Fixed(80);
//! let mut det: Detector<32, 16, 32, 8> = Detector::new(cfg).unwrap();
//! let summary = det.process_frame(&frame, 32, false).unwrap();
//! assert_eq!(summary.blobs_kept, 1);
//! let blob = det.blobs()[0];
//! assert_eq!((blob.area, blob.top, blob.width()), (32, 5, 32));
//! assert_eq!(det.profile().at(7).unwrap().row, 5.0);
//! ```
#![no_std]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod band;
pub mod config;
pub mod decide;
pub mod detector;
pub mod drive;
pub mod label;
mod lanes;
pub mod line;
pub mod memscan;
pub mod pixel;
pub mod range;
pub mod ridge;
pub mod runs;
pub mod smooth;
pub mod strobe;
pub mod threshold;

pub use config::{Config, ConfigError, Span, Threshold};
pub use decide::Decision;
pub use detector::{Detector, FrameError, FrameFlags, FrameSummary};
pub use label::{AreaFilter, Blob, Connectivity, Labeler};
pub use line::{ColumnPeak, LinePoint, LineProfile};
pub use pixel::{Channel, PixelFormat};
pub use runs::Run;
