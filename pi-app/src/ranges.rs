//! Range output: per-column distances in millimetres (`null` where there is
//! no reading, never a fake 0 or −1) and an optional ROS
//! `sensor_msgs/LaserScan`-like block, from a range model fitted by
//! `laserline calibrate range`.

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use laserline_kernel::range::{self, LaserSide, RangeModel, Ranging};
use laserline_kernel::LineProfile;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Which side of the camera the laser is on.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Above the camera: the line climbs as surfaces come nearer.
    Above,
    /// Below the camera.
    Below,
}

/// Range options shared by the commands that see frames.
#[derive(Args, Debug, Clone)]
pub struct RangeArgs {
    /// Range model: the JSON printed by `laserline calibrate range` (its
    /// `rpc`, `ro` and `h`). Adds `ranges_mm` (one per column, `null` = no
    /// reading) and each gap's `distance_mm` to every JSON line.
    #[arg(long)]
    pub range: Option<PathBuf>,
    /// Which side of the camera the laser is on (for `--range`).
    #[arg(long, value_enum, default_value = "above")]
    pub laser_side: Side,
    /// With `--range`, also add a `scan` block shaped like ROS LaserScan
    /// (metres, radians, counter-clockwise from straight ahead).
    #[arg(long, requires = "range")]
    pub scan: bool,
}

#[derive(Deserialize)]
struct ModelFile {
    rpc: f64,
    ro: f64,
    h: f64,
}

/// The loaded range model, independent of the frame size.
#[derive(Clone, Copy, Debug)]
pub struct Ranger {
    rpc: f32,
    ro: f32,
    h: f32,
    side: LaserSide,
    scan: bool,
}

impl RangeArgs {
    /// Loads the model named by `--range`, if any.
    pub fn load(&self) -> Result<Option<Ranger>> {
        let Some(path) = &self.range else {
            return Ok(None);
        };
        let p = path.display();
        let text =
            std::fs::read_to_string(path).with_context(|| format!("--range {p}: cannot read"))?;
        self.parse(&p.to_string(), &text).map(Some)
    }

    /// Parses and checks a range model's text, `name` being its file: every
    /// error starts with `--range NAME: ` and names the field. The model
    /// is kept in `f32`, the kernel's type, so each field must be finite
    /// there too (1e300 is a finite `f64` and an infinite `f32`), and `h`
    /// and `rpc` positive there (1e-50 is a positive `f64` and 0 in `f32`).
    pub fn parse(&self, name: &str, text: &str) -> Result<Ranger> {
        let p = name;
        let m: ModelFile = serde_json::from_str(text)
            .with_context(|| format!("--range {p}: not a `calibrate range` result"))?;
        let [rpc, ro, h] = [("rpc", m.rpc), ("ro", m.ro), ("h", m.h)].map(|(name, v)| {
            let f = v as f32;
            if f.is_finite() {
                Ok(f)
            } else if v.is_finite() {
                Err(anyhow::anyhow!(
                    "--range {p}: {name}: {v:e} is too large (the kernel keeps it as an f32)"
                ))
            } else {
                Err(anyhow::anyhow!("--range {p}: {name}: {v} is not a number"))
            }
        });
        let (rpc, ro, h) = (rpc?, ro?, h?);
        if !(h > 0.0 && rpc > 0.0) {
            bail!(
                "--range {p}: h and rpc must be positive (h {}, rpc {})",
                m.h,
                m.rpc
            );
        }
        Ok(Ranger {
            rpc,
            ro,
            h,
            side: match self.laser_side {
                Side::Above => LaserSide::Above,
                Side::Below => LaserSide::Below,
            },
            scan: self.scan,
        })
    }
}

/// `sensor_msgs/LaserScan`'s fields that a frame can fill. Ranges are in
/// metres, ordered by increasing angle (right-most column first); a column
/// without a reading is `null`.
#[derive(Serialize, Debug, Clone)]
pub struct ScanJson {
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<Option<f32>>,
}

/// What the range model adds to one frame's JSON line.
pub struct FrameRanges {
    pub model: RangeModel,
    pub ranges_mm: Vec<Option<f32>>,
    pub scan: Option<ScanJson>,
}

fn round1(v: f32) -> f32 {
    (v * 10.0).round() / 10.0
}

impl Ranger {
    /// The model for frames `height` rows tall (pfc counts from row
    /// `height / 2`, as in the calibration record).
    pub fn model(&self, height: u16) -> RangeModel {
        RangeModel {
            h: self.h,
            rpc: self.rpc,
            ro: self.ro,
            centre_row: height as f32 / 2.0,
            side: self.side,
        }
    }

    /// Per-column distances of a finished profile, and the scan block.
    pub fn frame<const W: usize>(&self, profile: &LineProfile<W>, height: u16) -> FrameRanges {
        let model = self.model(height);
        let w = profile.width() as usize;
        let mut d = vec![None; w];
        range::column_distances(profile, &model, &mut d);
        let ranges_mm: Vec<Option<f32>> = d.iter().map(|v| v.map(round1)).collect();
        let scan = self.scan.then(|| {
            // The paper's model is linear in pixels: every column is rpc
            // radians from the next, the image centre column straight ahead.
            // Columns to the right are clockwise (negative in ROS).
            let cx = (w as f32 - 1.0) / 2.0;
            let angle = |x: usize| (cx - x as f32) * self.rpc;
            let ranges = (0..w)
                .rev()
                .map(|x| d[x].map(|depth| depth / angle(x).cos() / 1000.0))
                .collect();
            // The nearest and farthest distances the model can give inside
            // the frame: pfc from the frame edge to one pixel off the centre.
            let near = model
                .distance(match self.side {
                    LaserSide::Above => 0.0,
                    LaserSide::Below => height as f32 - 1.0,
                })
                .unwrap_or(0.0);
            let far = (1..height / 2)
                .filter_map(|k| {
                    model.distance(match self.side {
                        LaserSide::Above => model.centre_row - k as f32,
                        LaserSide::Below => model.centre_row + k as f32,
                    })
                })
                .next()
                .unwrap_or(f32::MAX);
            ScanJson {
                angle_min: angle(w.saturating_sub(1)),
                angle_max: angle(0),
                angle_increment: self.rpc,
                range_min: near / 1000.0,
                range_max: far / 1000.0,
                ranges,
            }
        });
        FrameRanges {
            model,
            ranges_mm,
            scan,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use laserline_kernel::runs::Run;

    #[test]
    fn a_model_must_fit_the_kernels_f32_and_errors_name_the_field() {
        let a = RangeArgs {
            range: None,
            laser_side: Side::Below,
            scan: false,
        };
        let r = a
            .parse("m.json", r#"{"rpc":0.0033,"ro":-0.005,"h":22.5,"x":1}"#)
            .unwrap();
        assert_eq!(
            (r.rpc, r.ro, r.h, r.side),
            (0.0033, -0.005, 22.5, LaserSide::Below)
        );
        for (text, says) in [
            (
                r#"{"rpc":1e300,"ro":0,"h":22.5}"#,
                "rpc: 1e300 is too large",
            ),
            (
                r#"{"rpc":0.003,"ro":-1e40,"h":22.5}"#,
                "ro: -1e40 is too large",
            ),
            (r#"{"rpc":1e-50,"ro":0,"h":22.5}"#, "must be positive"),
            (r#"{"rpc":0.003,"ro":0,"h":-1}"#, "must be positive"),
            (r#"{"rpc":0.003,"ro":0}"#, "not a `calibrate range` result"),
        ] {
            let e = format!("{:#}", a.parse("m.json", text).unwrap_err());
            assert!(
                e.starts_with("--range m.json: ") && e.contains(says),
                "{says}: {e}"
            );
        }
    }

    #[test]
    fn ranges_are_null_where_there_is_no_line_and_scan_is_ordered_by_angle() {
        let r = Ranger {
            rpc: 0.003_297_435,
            ro: -0.0049493,
            h: 22.5,
            side: LaserSide::Above,
            scan: true,
        };
        let mut p: LineProfile<3> = LineProfile::new();
        p.reset(3, 60, 0);
        // Column 0 on row 81 (pfc 39 for a 240-row frame), column 2 none.
        p.push_row(81, &[200, 0, 0], &[Run { start: 0, end: 1 }], 10);
        p.push_row(130, &[0, 200, 0], &[Run { start: 1, end: 2 }], 10);
        p.finish();
        let f = r.frame(&p, 240);
        assert_eq!(f.ranges_mm.len(), 3);
        let d0 = f.ranges_mm[0].unwrap();
        assert!((d0 - 181.0).abs() < 0.2, "{d0}");
        assert_eq!(f.ranges_mm[1], None, "below the centre: no reading");
        assert_eq!(f.ranges_mm[2], None);
        let s = f.scan.unwrap();
        assert!(s.angle_min < 0.0 && s.angle_max > 0.0);
        assert!((s.angle_max - s.angle_min - 2.0 * s.angle_increment).abs() < 1e-6);
        // Right-most column first: column 0 is last.
        assert_eq!(s.ranges[0], None);
        let m = s.ranges[2].unwrap();
        assert!((m - d0 / 1000.0 / s.angle_max.cos()).abs() < 1e-3);
        assert!(s.range_min > 0.0 && s.range_min < s.range_max);
        assert!(f.model.distance(81.0).is_some());
        let json = serde_json::to_string(&f.ranges_mm).unwrap();
        assert!(json.ends_with(",null,null]"), "{json}");
    }
}
