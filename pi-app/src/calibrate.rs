//! `laserline calibrate range` and `laserline calibrate stripe`.
//!
//! `range` fits the paper's rangefinder model to a calibration record (the
//! YAML format of `../shared/data/real/on-off-pairs/calibrate.yml`) and
//! prints the fit with every residual. `stripe` finds the laser's band and
//! the per-column floor row on clear-floor frames.

use crate::frames;
use crate::options::{parse_channel, parse_fractions, parse_threshold};
use crate::pipeline::AppDetector;
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use laserline::record::{load_record, Calibration};
use laserline_kernel::range::{self, LaserSide, RangeFit};
use laserline_kernel::{Config, Span};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

/// Fits of the range model and the stripe, from recorded data.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    pub what: CalibrateCommand,
}

#[derive(Subcommand, Debug)]
pub enum CalibrateCommand {
    /// Fit rpc and ro of D = h / tan(pfc·rpc + ro) to a calibration record
    /// (YAML: per-column `readings`, `distances` by column, `h`,
    /// `image_width`, `image_height`) and print the fit as JSON.
    Range(RangeArgs),
    /// Find the laser's row band and the per-column floor row on clear-floor
    /// frames, and print the stripe to use as JSON.
    Stripe(StripeArgs),
}

/// How `calibrate range` fits the two parameters.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Minimise the worst relative distance error.
    Minimax,
    /// The paper's least squares on the angle atan(h/D).
    Angle,
}

impl Method {
    fn as_str(self) -> &'static str {
        match self {
            Method::Minimax => "minimax",
            Method::Angle => "angle",
        }
    }
}

/// Which side of the camera the laser is on.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideArg {
    /// From the record: the side of the centre row the measured readings are on.
    Auto,
    /// Laser above the camera: pfc = centre row − reading.
    Above,
    /// Laser below the camera: pfc = reading − centre row.
    Below,
}

#[derive(Args, Debug)]
pub struct RangeArgs {
    /// The calibration record (YAML).
    #[arg(long)]
    pub readings: PathBuf,
    /// Fit: `minimax` (worst relative distance error) or `angle` (the
    /// paper's least squares on the angle).
    #[arg(long, value_enum, default_value = "minimax")]
    pub method: Method,
    /// Which side of the camera the laser is on.
    #[arg(long, value_enum, default_value = "auto")]
    pub side: SideArg,
}

#[derive(Serialize, Debug)]
pub struct ResidualJson {
    pub column: u32,
    pub distance: f64,
    pub predicted: Option<f64>,
    pub rel_error: Option<f64>,
}

#[derive(Serialize, Debug)]
pub struct RangeJson {
    pub rpc: f64,
    pub ro: f64,
    pub h: f64,
    pub method: &'static str,
    pub residuals: Vec<ResidualJson>,
    pub max_rel_error: Option<f64>,
}

/// Fits a checked record.
pub fn fit(cal: &Calibration, method: Method) -> Result<RangeJson> {
    let f: RangeFit = match method {
        Method::Minimax => range::fit_minimax(cal.h, &cal.samples),
        Method::Angle => range::fit_angle(cal.h, &cal.samples),
    }
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let residuals: Vec<ResidualJson> = cal
        .columns
        .iter()
        .zip(&cal.samples)
        .map(|(&column, s)| {
            let r = f.residual(cal.h, s);
            ResidualJson {
                column,
                distance: s.distance,
                predicted: r.predicted,
                rel_error: r.rel_error,
            }
        })
        .collect();
    let max = f.max_rel_error(cal.h, &cal.samples);
    Ok(RangeJson {
        rpc: f.rpc,
        ro: f.ro,
        h: cal.h,
        method: method.as_str(),
        residuals,
        max_rel_error: max.is_finite().then_some(max),
    })
}

fn run_range(a: RangeArgs) -> Result<ExitCode> {
    let side = match a.side {
        SideArg::Auto => None,
        SideArg::Above => Some(LaserSide::Above),
        SideArg::Below => Some(LaserSide::Below),
    };
    let cal = load_record(&a.readings, side)?;
    let out = fit(&cal, a.method).with_context(|| format!("{}", a.readings.display()))?;
    println!("{}", serde_json::to_string(&out)?);
    Ok(ExitCode::SUCCESS)
}

#[derive(Args, Debug)]
pub struct StripeArgs {
    /// Clear-floor frames (files or folders).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Rows searched for the line, as fractions of the height `A:B`.
    #[arg(long, default_value = "0:1")]
    pub search: String,
    /// Rows added above and below the line's band, as a fraction of the
    /// height, so that obstacles and holes that move the line stay inside.
    #[arg(long, default_value_t = 0.05)]
    pub margin: f64,
    /// Laser score: red, redness, luma or cr.
    #[arg(long, default_value = "redness")]
    pub channel: String,
    /// Score threshold (a pixel is laser when its score is greater), or `auto`.
    #[arg(long, default_value = "auto")]
    pub threshold: String,
    /// Ambient (laser-off) frame subtracted before scoring.
    #[arg(long)]
    pub laser_off: Option<PathBuf>,
}

#[derive(Serialize, Debug)]
pub struct StripeJson {
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    /// Rows `[top, bottom)` to use.
    pub stripe: [u32; 2],
    /// The same as the `--stripe A:B` flag wants.
    pub stripe_fractions: String,
    /// Median floor row over the columns that have one.
    pub floor_row: f32,
    /// Per-column floor row (median over frames), `null` where the line was
    /// seen in fewer than half of the frames.
    pub floor_rows: Vec<Option<f32>>,
    /// Per-column peak score of the line (median over frames), `null`
    /// where there is no floor row: what the steering compares a frame's
    /// line with to tell a surface square to the laser from a tilted floor
    /// (the kernel's `SteeringParams::face_brightness`).
    pub floor_peaks: Vec<Option<u8>>,
    /// The scores those peaks are in: `--floor` uses them only for frames
    /// scored alike.
    pub scores: laserline::floor::Scores,
    /// Fraction of columns with a floor row.
    pub coverage: f32,
    /// How far the line's points scatter about their own course, rows (the
    /// kernel's `floor_scatter`; more than `MAX_SCATTER` of the height is
    /// refused as no clear line).
    pub scatter: f32,
}

fn median(v: &mut [f32]) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Drops the columns whose floor row is not on the floor line (something
/// else red that was the strongest in its column): the kernel's robust
/// quadratic, [`laserline_kernel::decide::reject_off_floor`], which the
/// steering's own calibration uses too; with the points' spread about that
/// line, rows (`None`: no points).
fn reject_outliers(rows: Vec<Option<f32>>, height: u32) -> (Vec<Option<f32>>, Option<f32>) {
    let mut r: Vec<f32> = rows.iter().map(|r| r.unwrap_or(f32::NAN)).collect();
    let mut scratch = vec![0.0f32; r.len()];
    let h = u16::try_from(height).unwrap_or(u16::MAX);
    let spread = laserline_kernel::decide::reject_off_floor(&mut r, &mut scratch, h);
    let kept = r.into_iter().map(|r| r.is_finite().then_some(r)).collect();
    (kept, spread)
}

/// Finds the stripe and floor rows on clear-floor frames.
pub fn stripe(a: &StripeArgs) -> Result<StripeJson> {
    let (s0, s1) = parse_fractions("search", &a.search)?;
    let channel = parse_channel(&a.channel)?;
    let threshold = parse_threshold(&a.threshold)?;
    if !(a.margin.is_finite() && (0.0..=1.0).contains(&a.margin)) {
        bail!("--margin {}: must be a fraction in [0, 1]", a.margin);
    }
    let files = frames::expand(&a.paths)?;
    if files.is_empty() {
        bail!("no image files in {:?}", a.paths);
    }
    let off = a
        .laser_off
        .as_deref()
        .map(frames::load)
        .transpose()
        .context("--laser-off")?;
    let mut size: Option<(u32, u32, laserline_kernel::PixelFormat)> = None;
    let mut det: Option<Box<AppDetector>> = None;
    let mut rows: Vec<Vec<f32>> = Vec::new();
    let mut peaks: Vec<Vec<u8>> = Vec::new();
    let mut scores = None;
    for path in &files {
        let p = path.display();
        let frame = frames::load(path)?;
        let key = (frame.width, frame.height, frame.format);
        match size {
            None => {
                let w = u16::try_from(frame.width).context("width too large")?;
                let h = u16::try_from(frame.height).context("height too large")?;
                let mut cfg = Config::new(w, h, frame.format);
                cfg.stripe = Span::from_fractions(s0, s1, h).context("--search: empty")?;
                cfg.corridor = Span::new(0, w);
                cfg.channel = channel;
                cfg.threshold = threshold;
                det = Some(Box::new(
                    AppDetector::new(cfg).map_err(|e| anyhow::anyhow!("{p}: {e}"))?,
                ));
                size = Some(key);
                rows = vec![Vec::new(); frame.width as usize];
                peaks = vec![Vec::new(); frame.width as usize];
                scores = Some(laserline::floor::Scores::of(&cfg));
            }
            Some(k) if k != key => bail!(
                "{p}: {}x{} {:?}, but the first frame is {}x{} {:?}",
                frame.width,
                frame.height,
                frame.format,
                k.0,
                k.1,
                k.2
            ),
            _ => {}
        }
        let d = det.as_mut().expect("detector made with the first frame");
        match &off {
            Some(o) => {
                if (o.width, o.height, o.format) != key {
                    bail!(
                        "--laser-off: {}x{} {:?} does not match {p} ({}x{} {:?})",
                        o.width,
                        o.height,
                        o.format,
                        key.0,
                        key.1,
                        key.2
                    );
                }
                d.process_frame_minus(&frame.data, &o.data, frame.stride(), true)
            }
            None => d.process_frame(&frame.data, frame.stride(), true),
        }
        .map_err(|e| anyhow::anyhow!("{p}: {e}"))?;
        for (x, pt) in d.profile().iter() {
            if let Some(pt) = pt {
                rows[x as usize].push(pt.row);
                peaks[x as usize].push(pt.peak);
            }
        }
    }
    let (width, height, _) = size.expect("at least one frame");
    let n = files.len();
    let floor_rows: Vec<Option<f32>> = rows
        .iter_mut()
        .map(|v| if v.len() * 2 >= n { median(v) } else { None })
        .collect();
    if floor_rows.iter().all(|r| r.is_none()) {
        bail!("no laser line found in any column of {n} frame(s)");
    }
    // A line, or points strewn over the search band (the laser hidden by a
    // bright room, or off)? The kernel's steering refuses the same.
    let raw: Vec<f32> = floor_rows.iter().map(|r| r.unwrap_or(f32::NAN)).collect();
    let scatter = laserline_kernel::decide::floor_scatter(&raw, &mut vec![0.0; raw.len()]);
    let most = laserline_kernel::decide::MAX_SCATTER * height as f32;
    if let Some(s) = scatter.filter(|&s| s > most) {
        bail!(
            "no clear laser line in {n} frame(s): its points scatter by {s:.1} rows about \
             their course (a line scatters by under {most:.1}); darken the room or check the laser"
        );
    }
    let (floor_rows, spread) = reject_outliers(floor_rows, height);
    // Red things at several rows, each agreeing with its neighbours (decals
    // in a bright room that hides the line), pass the scatter test but lie
    // on no floor line: the kernel's steering refuses them too.
    let most = laserline_kernel::decide::MAX_OFF_LINE * height as f32;
    if let Some(s) = spread.filter(|&s| s > most) {
        bail!(
            "no clear laser line in {n} frame(s): its points spread by {s:.1} rows about any \
             smooth floor line (a line is within {most:.1}): red things at several rows; \
             darken the room or check the laser"
        );
    }
    let mut present: Vec<f32> = floor_rows.iter().flatten().copied().collect();
    if present.is_empty() {
        bail!("no consistent laser line across the columns of {n} frame(s)");
    }
    let coverage = present.len() as f32 / width as f32;
    let floor_row = median(&mut present.clone()).unwrap_or(0.0);
    present.sort_by(f32::total_cmp);
    // The band of the line, robust to a few stray columns: 2nd to 98th
    // percentile of the floor rows, widened by the margin.
    let h16 =
        u16::try_from(height).map_err(|_| anyhow!("{height} rows: more than the kernel takes"))?;
    let band = laserline_kernel::band::stripe_around(&present, h16, a.margin)
        .ok_or_else(|| anyhow!("no consistent laser line across the columns of {n} frame(s)"))?;
    let (top, bottom) = (band.start as u32, band.end as u32);
    let frac = |r: u32| r as f64 / height as f64;
    Ok(StripeJson {
        frames: n,
        width,
        height,
        stripe: [top, bottom],
        stripe_fractions: format!("{:.4}:{:.4}", frac(top), frac(bottom)),
        floor_row,
        floor_peaks: floor_rows
            .iter()
            .zip(&mut peaks)
            .map(|(r, p)| {
                r.and_then(|_| {
                    p.sort_unstable();
                    p.get(p.len() / 2).copied()
                })
            })
            .collect(),
        floor_rows,
        scores: scores.expect("at least one frame"),
        coverage,
        scatter: scatter.unwrap_or(0.0),
    })
}

/// Whether the steering can tell a face square to the laser from a pitched
/// floor by its brightness with this calibration: a face must reach
/// `face_brightness` times the floor line's peak, and clipped lines are not
/// compared. `Some(note)` when the floor line is already too bright for
/// that (in a dark room, most lit ones), saying so.
fn face_note(out: &StripeJson, channel: laserline_kernel::Channel) -> Option<String> {
    let mut peaks: Vec<u8> = out.floor_peaks.iter().flatten().copied().collect();
    if peaks.is_empty() {
        return None;
    }
    peaks.sort_unstable();
    let median = peaks[peaks.len() / 2];
    let ratio = laserline_kernel::decide::SteeringParams::default().face_brightness;
    let clip = laserline_kernel::decide::clip_score(channel);
    (ratio > 0.0 && median as f32 * ratio >= clip as f32).then(|| {
        format!(
            "the floor line peaks at {median} (median over columns): a wall or box face would \
             have to reach {:.0} to be told from a pitched floor by its brightness, and lines \
             clip from {clip}, so in this light only the line's rows tell them apart",
            median as f32 * ratio
        )
    })
}

pub fn run(a: CalibrateArgs) -> Result<ExitCode> {
    match a.what {
        CalibrateCommand::Range(r) => run_range(r),
        CalibrateCommand::Stripe(s) => {
            let out = stripe(&s)?;
            println!("{}", serde_json::to_string(&out)?);
            if let Some(note) = face_note(&out, parse_channel(&s.channel)?) {
                eprintln!("laserline: {note}");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_red_thing_off_the_floor_line_is_dropped() {
        // A tilted floor line with a 60-column cluster high in the frame.
        let mut rows: Vec<Option<f32>> = (0..640).map(|x| Some(255.0 + x as f32 * 0.04)).collect();
        for r in &mut rows[500..560] {
            *r = Some(20.0);
        }
        rows[10] = None;
        let (out, spread) = reject_outliers(rows.clone(), 480);
        assert!(spread.is_some_and(|s| s < 1.0), "{spread:?}");
        assert!(out[500..560].iter().all(|r| r.is_none()));
        assert_eq!(out[10], None);
        let kept = out.iter().flatten().count();
        assert_eq!(kept, 640 - 60 - 1);
        assert_eq!(out[300], rows[300]);
    }

    #[test]
    fn red_things_at_several_rows_are_no_floor_line() {
        // Eight decals of 80 columns each at their own rows: `stripe`
        // refuses a spread like this one.
        let at = [300.0, 20.0, 410.0, 150.0, 60.0, 380.0, 230.0, 100.0];
        let rows: Vec<Option<f32>> = (0..640).map(|x| Some(at[x / 80])).collect();
        let (_, spread) = reject_outliers(rows, 480);
        let most = laserline_kernel::decide::MAX_OFF_LINE * 480.0;
        assert!(
            spread.is_some_and(|s| s > most),
            "{spread:?} against {most}"
        );
    }

    #[test]
    fn a_floor_line_too_bright_to_compare_is_said() {
        let out = |peaks: Vec<Option<u8>>| StripeJson {
            frames: 1,
            width: peaks.len() as u32,
            height: 480,
            stripe: [200, 300],
            stripe_fractions: String::new(),
            floor_row: 250.0,
            floor_rows: vec![Some(250.0); peaks.len()],
            floor_peaks: peaks,
            scores: laserline::floor::Scores {
                channel: "redness".into(),
                smooth: 11,
                ridge: 12,
            },
            coverage: 1.0,
            scatter: 0.0,
        };
        let redness = laserline_kernel::Channel::Redness;
        // The real drive's line peaks near 80: a face would need 160, and
        // redness clips from 96.
        let note = face_note(&out(vec![Some(78), None, Some(80), Some(83)]), redness).unwrap();
        assert!(
            note.contains("peaks at 80") && note.contains("160") && note.contains("96"),
            "{note}"
        );
        // A faint line (a bright room) leaves room for a face.
        assert_eq!(face_note(&out(vec![Some(30); 4]), redness), None);
        assert_eq!(face_note(&out(vec![None; 4]), redness), None);
        // In luma a line clips from 240: 80 leaves room.
        let luma = laserline_kernel::Channel::Luma;
        assert_eq!(face_note(&out(vec![Some(80); 4]), luma), None);
    }
}
