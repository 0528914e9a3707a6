//! The calibration record of `laserline calibrate range`: the YAML format
//! of `../shared/data/real/on-off-pairs/calibrate.yml` (the source
//! project's calibration tool), read and checked into range samples.

use anyhow::{bail, Context, Result};
use laserline_kernel::range::{self, LaserSide, RangeSample};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The record as written by the source project's calibration tool.
#[derive(Deserialize, Debug)]
struct Record {
    /// Laser row in each column, −1 (any negative) = none.
    readings: Vec<f64>,
    /// Measured distance (mm) by column.
    distances: BTreeMap<i64, f64>,
    /// Laser–camera baseline (mm).
    h: f64,
    image_width: u32,
    image_height: u32,
}

/// A record checked and turned into samples.
#[derive(Debug)]
pub struct Calibration {
    /// Laser–camera baseline (mm).
    pub h: f64,
    /// The measured columns, in increasing order.
    pub columns: Vec<u32>,
    /// One sample per measured column: pixels from the centre row toward
    /// the laser's side, and the measured distance.
    pub samples: Vec<RangeSample>,
}

/// Reads and checks a calibration record; every error names the file and
/// the field.
pub fn load_record(path: &Path, side: Option<LaserSide>) -> Result<Calibration> {
    let p = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("{p}: cannot read"))?;
    parse_record(&text, &p.to_string(), side)
}

/// Parses and checks a calibration record's text; every error starts with
/// `name` (the file) and names the field. What it accepts has a positive
/// finite baseline and at least [`range::MIN_SAMPLES`] samples, each from a
/// column inside the image with a reading and a positive finite distance.
/// `side`: where the laser is; `None` takes it from the record (the side
/// of the centre row the measured readings are on).
pub fn parse_record(text: &str, name: &str, side: Option<LaserSide>) -> Result<Calibration> {
    let p = name;
    let r: Record = serde_yaml_ng::from_str(text).with_context(|| format!("{p}: bad record"))?;
    if !(r.h.is_finite() && r.h > 0.0) {
        bail!("{p}: h: {} is not a positive baseline in mm", r.h);
    }
    if r.image_width == 0 || r.image_height == 0 {
        bail!(
            "{p}: image_width/image_height: {}x{} has no pixels",
            r.image_width,
            r.image_height
        );
    }
    if r.readings.len() != r.image_width as usize {
        bail!(
            "{p}: readings: {} values, but image_width is {} (one reading per column)",
            r.readings.len(),
            r.image_width
        );
    }
    if let Some((i, v)) = r
        .readings
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite() || **v >= r.image_height as f64)
    {
        bail!(
            "{p}: readings[{i}]: {v} is not a row of a {}-row image (or -1 for none)",
            r.image_height
        );
    }
    if r.distances.len() < range::MIN_SAMPLES {
        bail!(
            "{p}: distances: {} measured columns, at least {} needed",
            r.distances.len(),
            range::MIN_SAMPLES
        );
    }
    let centre_row = r.image_height as f64 / 2.0;
    let mut columns = Vec::new();
    let mut rows = Vec::new();
    let mut dists = Vec::new();
    for (&col, &d) in &r.distances {
        if col < 0 || col >= r.image_width as i64 {
            bail!(
                "{p}: distances: column {col} is outside the image (image_width {})",
                r.image_width
            );
        }
        if !(d.is_finite() && d > 0.0) {
            bail!("{p}: distances[{col}]: {d} is not a positive distance in mm");
        }
        let row = r.readings[col as usize];
        if row < 0.0 {
            bail!(
                "{p}: distances[{col}]: the column has no laser reading (readings[{col}] = {row})"
            );
        }
        columns.push(col as u32);
        rows.push(row);
        dists.push(d);
    }
    let side = match side {
        Some(side) => side,
        None => {
            if rows.iter().all(|&r| r < centre_row) {
                LaserSide::Above
            } else if rows.iter().all(|&r| r > centre_row) {
                LaserSide::Below
            } else {
                bail!(
                    "{p}: readings: the measured columns' rows lie on both sides of (or on) the centre row {centre_row}; pass --side above|below"
                );
            }
        }
    };
    let samples = rows
        .iter()
        .zip(&dists)
        .map(|(&row, &distance)| RangeSample {
            pfc: match side {
                LaserSide::Above => centre_row - row,
                LaserSide::Below => row - centre_row,
            },
            distance,
        })
        .collect();
    Ok(Calibration {
        h: r.h,
        columns,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record of `n` columns with the laser at `row` in all of them and
    /// `measured` (column, distance) pairs.
    fn record(n: usize, row: f64, measured: &[(i64, f64)]) -> String {
        let readings: Vec<String> = (0..n).map(|_| row.to_string()).collect();
        let distances: Vec<String> = measured.iter().map(|(c, d)| format!("{c}: {d}")).collect();
        format!(
            "readings: [{}]\ndistances: {{{}}}\nh: 22.5\nimage_width: {n}\nimage_height: 240\n",
            readings.join(", "),
            distances.join(", ")
        )
    }

    #[test]
    fn a_record_becomes_samples_on_the_laser_side() {
        let m = [(1, 100.0), (3, 200.0), (5, 300.0), (7, 400.0)];
        let c = parse_record(&record(8, 150.0, &m), "r.yml", None).unwrap();
        assert_eq!(c.columns, [1, 3, 5, 7]);
        assert_eq!(c.h, 22.5);
        // Row 150 of 240 is below the centre: the laser is below.
        assert!(c.samples.iter().all(|s| s.pfc == 30.0));
        assert_eq!(c.samples[2].distance, 300.0);
        let above = parse_record(&record(8, 150.0, &m), "r.yml", Some(LaserSide::Above)).unwrap();
        assert!(above.samples.iter().all(|s| s.pfc == -30.0));
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let m = [(1, 100.0), (3, 200.0), (5, 300.0), (7, 400.0)];
        let cases = [
            ("h: 22.5\n".to_string(), "bad record"),
            (record(8, 150.0, &m).replace("h: 22.5", "h: -1"), "h:"),
            (
                record(8, 150.0, &m).replace("image_width: 8", "image_width: 9"),
                "readings:",
            ),
            (record(8, 300.0, &m), "readings[0]"),
            (record(8, 150.0, &m[..1]), "distances:"),
            (
                record(8, 150.0, &[(1, 1.0), (3, 2.0), (9, 3.0)]),
                "column 9",
            ),
            (
                record(8, 150.0, &[(1, 1.0), (3, 0.0), (5, 3.0)]),
                "distances[3]",
            ),
            (record(8, -1.0, &m), "no laser reading"),
            (record(8, 120.0, &m), "centre row"),
        ];
        for (text, field) in cases {
            let e = format!("{:#}", parse_record(&text, "r.yml", None).unwrap_err());
            assert!(e.starts_with("r.yml: "), "{e}");
            assert!(e.contains(field), "{field}: {e}");
        }
    }
}
