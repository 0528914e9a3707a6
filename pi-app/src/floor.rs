//! `--floor FILE`: the calibrated floor, as `laserline calibrate stripe`
//! writes it (its JSON object: `width`, `height`, `floor_rows`, one row or
//! `null` per column; and, from it, `floor_peaks`, one peak score or `null`
//! per column, with the `scores` they were measured in).

use crate::options::DetectArgs;
use anyhow::{anyhow, bail, Context, Result};
use laserline_kernel::decide::{PriorBand, Steering};
use laserline_kernel::{Config, Span};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The parts of `calibrate stripe`'s output the steering needs.
#[derive(Deserialize, Debug, Clone)]
pub struct FloorFile {
    pub width: u32,
    pub height: u32,
    pub floor_rows: Vec<Option<f32>>,
    /// Absent in calibrations made before the peaks were kept: the
    /// steering then cannot tell a bright face from a tilted floor.
    #[serde(default)]
    pub floor_peaks: Option<Vec<Option<u8>>>,
    #[serde(default)]
    pub scores: Option<Scores>,
}

/// How a calibration's peaks were scored: a frame scored otherwise has
/// peaks of another scale.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct Scores {
    /// `red`, `redness`, `luma` or `cr`, as `--channel` takes it.
    pub channel: String,
    /// The smoothing window along the row, columns.
    pub smooth: u8,
    /// The ridge's rows (0: none).
    pub ridge: u8,
}

impl Scores {
    /// The scores `cfg` makes.
    pub fn of(cfg: &Config) -> Scores {
        Scores {
            channel: crate::options::channel_name(cfg.channel).to_string(),
            smooth: cfg.smooth,
            ridge: cfg.ridge,
        }
    }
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
        if let Some(p) = &file.floor_peaks {
            if p.len() != file.width as usize {
                bail!(
                    "--floor {}: floor_peaks has {} entries for width {}",
                    path.display(),
                    p.len(),
                    file.width
                );
            }
            if file.scores.is_none() {
                bail!(
                    "--floor {}: floor_peaks without the scores they were measured in",
                    path.display()
                );
            }
        }
        Ok(Floor {
            path: path.to_path_buf(),
            file,
        })
    }

    /// The calibration's peak score of each column, when it has them and
    /// they were scored as `cfg` scores; otherwise what differs (for a
    /// note on stderr), or `Ok(None)` when it has none.
    pub fn peaks_for(&self, cfg: &Config) -> Result<Option<&[Option<u8>]>, String> {
        let (Some(p), Some(s)) = (&self.file.floor_peaks, &self.file.scores) else {
            return Ok(None);
        };
        let now = Scores::of(cfg);
        if *s != now {
            return Err(format!(
                "--floor {}: its peaks were scored with channel {} smooth {} ridge {}, these \
                 frames with channel {} smooth {} ridge {}: the steering does not compare \
                 brightness (calibrate again with the same options)",
                self.path.display(),
                s.channel,
                s.smooth,
                s.ridge,
                now.channel,
                now.smooth,
                now.ridge
            ));
        }
        Ok(Some(p))
    }

    /// The calibrated floor's row in column `x`, `None` where it has none.
    pub fn row(&self, x: u16) -> Option<f32> {
        self.file.floor_rows.get(x as usize).copied().flatten()
    }

    /// For frames `cfg` is for: the band a frame's floor may move within
    /// (`--floor-band`, or `--floor-tilt` with `--rig`), and the rows
    /// every floor line it allows can take, with their margin: the stripe
    /// must hold them, or a tilt the band accepts moves the floor's line
    /// out of view, where it reads as a hole (`None` when no column has a
    /// row). An error for frames of another size or a band the options
    /// cannot make.
    pub fn band(&self, args: &DetectArgs, cfg: &Config) -> Result<(PriorBand, Option<Span>)> {
        self.check_size(cfg.width as u32, cfg.height as u32)?;
        let band = args.floor_band(&self.file.floor_rows, cfg.width, cfg.height)?;
        let margin = PriorBand::MARGIN_FRACTION * cfg.height as f32;
        let rows = band.floor_rows(cfg.width, cfg.height, |x| self.row(x), margin);
        Ok((band, rows))
    }

    /// Gives `steering` the calibrated floor within `band`, and its peaks
    /// when they were scored as `cfg` scores; `Ok(Some(note))` when they
    /// were scored otherwise (for stderr: the steering then does not
    /// compare brightness). Errors name the file.
    pub fn set_on<const W: usize>(
        &self,
        steering: &mut Steering<W>,
        cfg: &Config,
        band: PriorBand,
    ) -> Result<Option<String>> {
        let named = |e: &dyn std::fmt::Display| anyhow!("--floor {}: {e}", self.path.display());
        steering
            .set_prior(cfg.width, |x| self.row(x), band)
            .map_err(|e| named(&e))?;
        match self.peaks_for(cfg) {
            Ok(Some(peaks)) => {
                steering
                    .set_prior_peaks(cfg.width, |x| peaks.get(x as usize).copied().flatten())
                    .map_err(|e| named(&e))?;
                Ok(None)
            }
            Ok(None) => Ok(None),
            Err(note) => Ok(Some(note)),
        }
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
        let e = Floor::parse(
            p,
            r#"{"width":2,"height":10,"floor_rows":[5.0,5.0],"floor_peaks":[9],
                "scores":{"channel":"redness","smooth":11,"ridge":12}}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("floor_peaks has 1 entries for width 2"), "{e}");
        let e = Floor::parse(
            p,
            r#"{"width":1,"height":10,"floor_rows":[5.0],"floor_peaks":[9]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("floor_peaks without the scores"), "{e}");
        let e = format!("{:#}", Floor::parse(p, "{}").unwrap_err());
        assert!(
            e.contains("floor.json") && e.contains("calibrate stripe"),
            "{e}"
        );
    }

    #[test]
    fn peaks_only_for_frames_scored_alike() {
        let p = Path::new("floor.json");
        let f = Floor::parse(
            p,
            r#"{"width":2,"height":10,"floor_rows":[5.0,5.0],"floor_peaks":[90,null],
                "scores":{"channel":"redness","smooth":11,"ridge":12}}"#,
        )
        .unwrap();
        let mut cfg = Config::new(640, 480, laserline_kernel::PixelFormat::Rgb24);
        cfg.smooth = 11;
        cfg.ridge = 12;
        assert_eq!(f.peaks_for(&cfg).unwrap(), Some(&[Some(90), None][..]));
        cfg.channel = laserline_kernel::Channel::Red;
        let e = f.peaks_for(&cfg).unwrap_err();
        assert!(e.contains("floor.json") && e.contains("channel red"), "{e}");
        let old = Floor::parse(p, r#"{"width":1,"height":10,"floor_rows":[5.0]}"#).unwrap();
        assert_eq!(old.peaks_for(&cfg).unwrap(), None);
    }

    /// What the app does with a floor file, for frames of its size: the
    /// band, the rows a floor may take, and the steering's prior; a floor
    /// for another size, too few known columns, and peaks scored otherwise
    /// each say so, naming the file.
    #[test]
    fn band_and_prior_as_the_app_applies_them() {
        let p = Path::new("floor.json");
        let rows = vec!["30.0"; 64].join(",");
        let f = Floor::parse(
            p,
            &format!(
                r#"{{"width":64,"height":48,"floor_rows":[{rows}],"floor_peaks":[{}],
                "scores":{{"channel":"red","smooth":1,"ridge":0}}}}"#,
                vec!["90"; 64].join(",")
            ),
        )
        .unwrap();
        let args = crate::options::test_args(&["--floor-band", "0.1"]);
        let cfg = Config::new(64, 48, laserline_kernel::PixelFormat::Rgb24);
        let (band, need) = f.band(&args, &cfg).unwrap();
        assert!(
            (band.middle - 4.8).abs() < 1e-4 && (band.ends - 4.8).abs() < 1e-4,
            "{band:?}"
        );
        // At the end columns 30 ± (4.8 + 4.8) rows (the middle's move and
        // the ends' own), and the margin of 2 % of 48 either side:
        // floor(19.44) ..= ceil(41.56) − 1.
        assert_eq!(need, Some(Span::new(19, 42)));
        let mut steering = Steering::<64>::new(Default::default());
        // The app scores redness, smoothed: the peaks are not compared.
        let note = f.set_on(&mut steering, &cfg, band).unwrap();
        assert!(note.is_some_and(|n| n.contains("floor.json")));
        assert_eq!(steering.prior_row(10), Some(30.0));
        let other = Config::new(32, 48, laserline_kernel::PixelFormat::Rgb24);
        let e = f.band(&args, &other).unwrap_err().to_string();
        assert!(e.contains("floor.json") && e.contains("64x48"), "{e}");
        let sparse =
            Floor::parse(p, r#"{"width":3,"height":10,"floor_rows":[null,5.0,null]}"#).unwrap();
        let e = sparse
            .set_on(
                &mut steering,
                &Config::new(3, 10, laserline_kernel::PixelFormat::Rgb24),
                band,
            )
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--floor floor.json: "), "{e}");
    }
}
