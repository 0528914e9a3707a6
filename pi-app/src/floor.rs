//! `--floor FILE`: the calibrated floor, as `laserline calibrate stripe`
//! writes it (its JSON object: `width`, `height`, `floor_rows`, one row or
//! `null` per column).

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The parts of `calibrate stripe`'s output the steering needs.
#[derive(Deserialize, Debug, Clone)]
pub struct FloorFile {
    pub width: u32,
    pub height: u32,
    pub floor_rows: Vec<Option<f32>>,
}

/// A loaded calibration and the file it came from.
#[derive(Debug, Clone)]
pub struct Floor {
    pub path: PathBuf,
    pub file: FloorFile,
}

impl Floor {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> Result<Floor> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("--floor {}: cannot read", path.display()))?;
        Floor::parse(path, &text)
    }

    /// Parses the text of `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Floor> {
        let file: FloorFile = serde_json::from_str(text).with_context(|| {
            format!(
                "--floor {}: not the JSON of `laserline calibrate stripe`",
                path.display()
            )
        })?;
        if file.floor_rows.len() != file.width as usize {
            bail!(
                "--floor {}: floor_rows has {} entries for width {}",
                path.display(),
                file.floor_rows.len(),
                file.width
            );
        }
        if let Some((x, r)) = file.floor_rows.iter().enumerate().find_map(|(x, r)| {
            r.filter(|r| !(r.is_finite() && *r >= 0.0 && *r < file.height as f32))
                .map(|r| (x, r))
        }) {
            bail!(
                "--floor {}: floor_rows[{x}] = {r} is not a row of a {}-row frame",
                path.display(),
                file.height
            );
        }
        Ok(Floor {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Checks that the calibration is for frames of this size.
    pub fn check_size(&self, width: u32, height: u32) -> Result<()> {
        if (self.file.width, self.file.height) != (width, height) {
            bail!(
                "--floor {}: calibrated on {}x{} frames, these are {width}x{height}",
                self.path.display(),
                self.file.width,
                self.file.height
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_bad_and_mismatched_files() {
        let p = Path::new("floor.json");
        let f = Floor::parse(
            p,
            r#"{"width":3,"height":10,"floor_rows":[5.0,null,5.5],"x":1}"#,
        )
        .unwrap();
        assert_eq!(f.file.floor_rows, [Some(5.0), None, Some(5.5)]);
        assert!(f.check_size(3, 10).is_ok());
        let e = f.check_size(4, 10).unwrap_err().to_string();
        assert!(
            e.contains("floor.json") && e.contains("3x10") && e.contains("4x10"),
            "{e}"
        );
        let e = Floor::parse(p, r#"{"width":2,"height":10,"floor_rows":[5.0]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("floor_rows has 1 entries for width 2"), "{e}");
        let e = Floor::parse(p, r#"{"width":1,"height":10,"floor_rows":[12.0]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("floor_rows[0] = 12"), "{e}");
        let e = format!("{:#}", Floor::parse(p, "{}").unwrap_err());
        assert!(
            e.contains("floor.json") && e.contains("calibrate stripe"),
            "{e}"
        );
    }
}
