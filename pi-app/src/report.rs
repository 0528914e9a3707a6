//! The JSON line per frame (`../shared/DESIGN.md` §4).

use laserline_kernel::Blob;
use serde::Serialize;

#[derive(Serialize, Debug, Clone)]
pub struct BlobJson {
    pub area: u32,
    pub left: u16,
    pub top: u16,
    pub width: u16,
    pub height: u16,
    pub cx: f64,
    pub cy: f64,
}

impl From<&Blob> for BlobJson {
    fn from(b: &Blob) -> Self {
        BlobJson {
            area: b.area,
            left: b.left,
            top: b.top,
            width: b.width(),
            height: b.height(),
            cx: b.cx(),
            cy: b.cy(),
        }
    }
}

#[derive(Serialize, Debug, Clone)]
pub struct GapJson {
    pub left: u16,
    pub right: u16,
    pub kind: &'static str,
    pub row: Option<f32>,
    pub distance_mm: Option<f32>,
}

#[derive(Serialize, Debug, Clone, Default)]
pub struct FrameLine {
    pub frame: String,
    /// `run` only: the driver's sequence number.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seq: Option<u32>,
    /// `run` only: the driver's timestamp, milliseconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_ms: Option<f64>,
    pub decision: &'static str,
    pub reason: &'static str,
    pub corridor_blocked: bool,
    pub stripe: [u16; 2],
    pub corridor: [u16; 2],
    pub threshold: u8,
    pub line_coverage: f32,
    pub floor_row: Option<[f32; 2]>,
    pub gaps: Vec<GapJson>,
    /// With `--range`: distance per column, mm, `null` = no reading.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ranges_mm: Option<Vec<Option<f32>>>,
    /// With `--range --scan`: a ROS LaserScan-like block.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scan: Option<crate::ranges::ScanJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blobs: Option<Vec<BlobJson>>,
    pub blob_count: u32,
    pub runs: u32,
    pub overflow: bool,
    /// `run --strobe` only: frame pairs discarded so far because the laser
    /// switched during an exposure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strobe_discarded: Option<u64>,
    /// Set when this frame was not scored normally (e.g. `bad_frame`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<String>,
    pub kernel_us: f64,
}

/// A line that is not about a frame: watchdog, device lost or back,
/// shutdown, end of stream.
#[derive(Serialize, Debug, Clone, Default)]
pub struct EventLine {
    pub decision: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub event: Option<&'static str>,
    pub detail: String,
    /// Frames seen so far.
    pub frames: u64,
}
