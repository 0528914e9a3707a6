//! Options shared by `run`, `replay` and `bench`, and their translation into
//! a kernel [`Config`].

use anyhow::{bail, Context, Result};
use clap::Args;
use laserline_kernel::decide::{Hysteresis, PriorBand, SteeringParams};
use laserline_kernel::range::FloorGeometry;
use laserline_kernel::{Channel, Config, Connectivity, PixelFormat, Span, Threshold};

/// The detector options of `../shared/DESIGN.md` §4.
#[derive(Args, Debug, Clone)]
pub struct DetectArgs {
    /// Stripe rows as fractions of the height, `A:B` (e.g. `0.70:0.90`), or
    /// `auto` to find the laser's band from the frames themselves.
    #[arg(long, default_value = "0.70:0.90", allow_hyphen_values = true)]
    pub stripe: String,
    /// Corridor columns as fractions of the width, `A:B`.
    #[arg(long, default_value = "0.30:0.70", allow_hyphen_values = true)]
    pub corridor: String,
    /// Laser score: red, redness, luma or cr.
    #[arg(long, default_value = "redness")]
    pub channel: String,
    /// Score threshold (a pixel is laser when its score is greater), or `auto`.
    #[arg(long, default_value = "auto")]
    pub threshold: String,
    /// Smallest blob kept, pixels (inclusive).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub min_area: i64,
    /// Largest blob kept, as a fraction of the stripe area (inclusive).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub max_area: f64,
    /// Pixel connectivity, 4 or 8.
    #[arg(long, default_value_t = 8)]
    pub connectivity: u8,
    /// Scores averaged over this many columns of their row before the
    /// threshold (odd, 1..=31; 1 = off), or `auto` (about 1/64 of the width).
    #[arg(long, default_value = "auto")]
    pub smooth: String,
    /// Ridge score: each score minus the higher of the scores this many rows
    /// above and below it (0..=15; 0 = off), or `auto` (1/40 of the height).
    /// Takes away surfaces as bright as the laser; the line stays.
    #[arg(long, default_value = "auto")]
    pub ridge: String,
    /// Decision rule: `steering` (the product) or `thesis` (the 2022
    /// baseline: width of line left and right of the centre).
    #[arg(long, default_value = "steering", value_parser = ["steering", "thesis"])]
    pub rule: String,
    /// Hysteresis for a sequence of frames: clear frames needed to return to
    /// forward (and frames of the other turn to swap sides). 0 = off, for
    /// independent frames.
    #[arg(long, default_value_t = 0)]
    pub hysteresis: u8,
    /// Which way an obstacle moves the line in the image: `up` when the
    /// laser is mounted above the camera, `down` when below.
    #[arg(long, default_value = "up", value_parser = ["up", "down"])]
    pub nearer: String,
    /// Frames whose exposure and gain follow the light: set by `run
    /// --auto-exposure`, not a flag of its own (other frames are taken as
    /// exposed as the calibration was; `SteeringParams::locked_exposure`).
    #[arg(skip)]
    pub auto_exposure: bool,
    /// The calibrated floor: the JSON `laserline calibrate stripe` prints
    /// for clear-floor frames of this camera. With it the floor of each
    /// frame is that line moved by a small straight correction, which tells
    /// a box wider than the view from the floor; without it the floor is
    /// found in each frame alone.
    #[arg(long)]
    pub floor: Option<std::path::PathBuf>,
    /// How far a frame's floor may be from the calibrated one (pitch in the
    /// middle, roll at the ends), as a fraction of the height. Replaced by
    /// `--floor-tilt` when that is given.
    #[arg(long, default_value_t = 0.04)]
    pub floor_band: f32,
    /// The robot's largest pitch and roll on uneven ground, `PITCH:ROLL` in
    /// degrees (e.g. `1.1:1.7`): with `--floor` and `--rig`, the floor band
    /// is these tilts in rows of this build. A pitch moves the line just as
    /// a wall across the view does, so keep it to what the robot really
    /// pitches.
    #[arg(long, requires_all = ["floor", "rig"])]
    pub floor_tilt: Option<String>,
    /// The robot's build, `CAMERA:LASER:FLOOR` in millimetres: camera and
    /// laser heights above the floor, and how far ahead the laser meets a
    /// level floor (for `--floor-tilt`).
    #[arg(long)]
    pub rig: Option<String>,
    /// The camera's horizontal field of view, degrees (for `--floor-tilt`;
    /// the Pi camera v2's is 62.2).
    #[arg(long, default_value_t = 62.2)]
    pub hfov: f32,
    /// Include the blob list in each JSON line.
    #[arg(long)]
    pub blobs: bool,
    /// Ambient (laser-off) reference frame subtracted before scoring; it
    /// must have the size and format of every frame.
    #[arg(long)]
    pub laser_off: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub range: crate::ranges::RangeArgs,
}

/// A fraction pair `A:B` with `0 <= A < B <= 1`.
pub fn parse_fractions(flag: &str, s: &str) -> Result<(f32, f32)> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("--{flag} {s:?}: expected A:B with fractions, e.g. 0.70:0.90"))?;
    let a: f32 = a
        .trim()
        .parse()
        .with_context(|| format!("--{flag} {s:?}: {a:?} is not a number"))?;
    let b: f32 = b
        .trim()
        .parse()
        .with_context(|| format!("--{flag} {s:?}: {b:?} is not a number"))?;
    if !(a.is_finite() && b.is_finite() && (0.0..1.0).contains(&a) && a < b && b <= 1.0) {
        bail!("--{flag} {s:?}: need 0 <= A < B <= 1");
    }
    Ok((a, b))
}

/// A frame size `WxH` (`--size`), each side 1..=4096.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size {s:?}: expected WxH, e.g. 640x480"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--size {s:?}: width {w:?} is not a number"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--size {s:?}: height {h:?} is not a number"))?;
    if w == 0 || h == 0 || w > 4096 || h > 4096 {
        bail!("--size {s:?}: width and height must be in 1..=4096");
    }
    Ok((w, h))
}

/// `--floor-tilt PITCH:ROLL` in degrees, each in (0, 30): radians.
pub fn parse_tilt(s: &str) -> Result<(f32, f32)> {
    let (p, r) = s.split_once(':').with_context(|| {
        format!("--floor-tilt {s:?}: expected PITCH:ROLL in degrees, e.g. 1.1:1.7")
    })?;
    let deg = |name: &str, v: &str| -> Result<f32> {
        let d: f32 = v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--floor-tilt {s:?}: {name} {v:?} is not a number"))?;
        if !(d > 0.0 && d < 30.0) {
            bail!("--floor-tilt {s:?}: {name} must be in (0, 30) degrees");
        }
        Ok(d.to_radians())
    };
    Ok((deg("pitch", p)?, deg("roll", r)?))
}

/// `--rig CAMERA:LASER:FLOOR` in millimetres, each positive, camera and
/// laser at different heights.
pub fn parse_rig(s: &str) -> Result<(f32, f32, f32)> {
    let parts: Vec<&str> = s.split(':').collect();
    let [c, l, f] = parts[..] else {
        bail!("--rig {s:?}: expected CAMERA:LASER:FLOOR in millimetres, e.g. 140:45:400");
    };
    let mm = |name: &str, v: &str| -> Result<f32> {
        let x: f32 = v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--rig {s:?}: {name} {v:?} is not a number"))?;
        if !(x.is_finite() && x > 0.0) {
            bail!("--rig {s:?}: {name} must be a positive number of millimetres");
        }
        Ok(x)
    };
    let (c, l, f) = (
        mm("camera height", c)?,
        mm("laser height", l)?,
        mm("floor distance", f)?,
    );
    if c == l {
        bail!("--rig {s:?}: camera and laser at the same height: the line never moves");
    }
    Ok((c, l, f))
}

/// `--channel`'s names.
const CHANNELS: [(&str, Channel); 4] = [
    ("red", Channel::Red),
    ("redness", Channel::Redness),
    ("luma", Channel::Luma),
    ("cr", Channel::Cr),
];

pub fn parse_channel(s: &str) -> Result<Channel> {
    match CHANNELS.iter().find(|(name, _)| *name == s) {
        Some(&(_, c)) => Ok(c),
        None => bail!("--channel {s:?}: expected red, redness, luma or cr"),
    }
}

/// The `--channel` name of `c` (`other` for a channel it has none for).
pub fn channel_name(c: Channel) -> &'static str {
    CHANNELS
        .iter()
        .find(|(_, k)| *k == c)
        .map_or("other", |(name, _)| name)
}

pub fn parse_threshold(s: &str) -> Result<Threshold> {
    if s == "auto" {
        return Ok(Threshold::Auto);
    }
    let n: u8 = s
        .parse()
        .map_err(|_| anyhow::anyhow!("--threshold {s:?}: expected 0..=255 or auto"))?;
    Ok(Threshold::Fixed(n))
}

impl DetectArgs {
    /// Checks the options that do not depend on the frame size.
    pub fn validate(&self) -> Result<()> {
        if !self.stripe_is_auto() {
            parse_fractions("stripe", &self.stripe)?;
        }
        parse_fractions("corridor", &self.corridor)?;
        parse_channel(&self.channel)?;
        parse_threshold(&self.threshold)?;
        if self.min_area < 0 {
            bail!("--min-area {}: must be >= 0", self.min_area);
        }
        // Judged as the kernel will see it: a tiny fraction is 0 in f32.
        let max_area = self.max_area as f32;
        if !(max_area > 0.0 && max_area <= 1.0) {
            bail!("--max-area {}: must be a fraction in (0, 1]", self.max_area);
        }
        if self.connectivity != 4 && self.connectivity != 8 {
            bail!("--connectivity {}: expected 4 or 8", self.connectivity);
        }
        parse_auto_u8(
            "smooth",
            &self.smooth,
            |k| k % 2 == 1 && k <= 31,
            "an odd number in 1..=31",
        )?;
        parse_auto_u8("ridge", &self.ridge, |d| d <= 15, "0..=15")?;
        if !(self.floor_band.is_finite() && self.floor_band > 0.0 && self.floor_band < 1.0) {
            bail!(
                "--floor-band {}: must be a fraction in (0, 1)",
                self.floor_band
            );
        }
        if let Some(t) = &self.floor_tilt {
            parse_tilt(t)?;
        }
        if let Some(r) = &self.rig {
            let (camera, laser, _) = parse_rig(r)?;
            // The build fixes which way a nearer surface moves the line.
            let nearer = if laser > camera { "up" } else { "down" };
            if self.nearer != nearer {
                bail!(
                    "--rig {r:?}: the laser is {} the camera, so an obstacle moves the line {nearer}, but --nearer is {}",
                    if laser > camera { "above" } else { "below" },
                    self.nearer
                );
            }
        }
        if !(self.hfov.is_finite() && self.hfov > 0.0 && self.hfov < 180.0) {
            bail!("--hfov {}: must be in (0, 180) degrees", self.hfov);
        }
        Ok(())
    }

    /// The calibrated floor's band for frames `width` × `height` whose
    /// calibration puts the floor at `floor_rows`: `--floor-tilt` in rows of
    /// the `--rig` build (through the kernel's geometry), else
    /// `--floor-band` of the height at the middle and the ends.
    pub fn floor_band(
        &self,
        floor_rows: &[Option<f32>],
        width: u16,
        height: u16,
    ) -> Result<PriorBand> {
        self.validate()?;
        let (Some(tilt), Some(rig)) = (&self.floor_tilt, &self.rig) else {
            return Ok(PriorBand::uniform(self.floor_band * height as f32));
        };
        let (pitch, roll) = parse_tilt(tilt)?;
        let (camera, laser, floor) = parse_rig(rig)?;
        // The row in the middle column, or the known one nearest to it.
        let mid = width as usize / 2;
        let row = floor_rows
            .iter()
            .enumerate()
            .filter_map(|(x, r)| r.map(|r| (x.abs_diff(mid), r)))
            .min_by_key(|&(d, _)| d)
            .map(|(_, r)| r)
            .context("--floor: no floor row in any column")?;
        let focal = width as f32 / 2.0 / (self.hfov.to_radians() / 2.0).tan();
        let g =
            FloorGeometry::from_floor_row(camera, laser, floor, focal, height as f32 / 2.0, row)
                .map_err(|e| anyhow::anyhow!("--rig {rig:?}: {e}"))?;
        let band = PriorBand::for_geometry(&g, width, height, pitch, roll);
        if !(band.middle.is_finite() && band.ends.is_finite()) {
            bail!("--rig {rig:?}: the line on this build does not move with a tilt");
        }
        Ok(band)
    }

    /// Whether `--stripe auto` was asked for.
    pub fn stripe_is_auto(&self) -> bool {
        self.stripe == "auto"
    }

    /// The kernel configuration for frames of this size and format. With
    /// `--stripe auto` the caller passes the band it found as `stripe`.
    pub fn config(
        &self,
        width: u32,
        height: u32,
        format: PixelFormat,
        stripe: Option<Span>,
    ) -> Result<Config> {
        self.validate()?;
        let (w, h) = (to_u16("width", width)?, to_u16("height", height)?);
        let mut c = Config::new(w, h, format);
        // The kernel takes at most `MAX_ROWS` stripe rows (its line
        // profile's 32-bit sums): more is an error naming the flag; the
        // whole-frame stripe that stands in before `auto` has found the
        // band stops there.
        let max_rows = laserline_kernel::line::MAX_ROWS;
        c.stripe = match stripe {
            Some(s) => s,
            None if self.stripe_is_auto() => Span::new(0, h.min(max_rows)),
            None => {
                let (a, b) = parse_fractions("stripe", &self.stripe)?;
                Span::from_fractions(a, b, h).context("--stripe: empty for this frame")?
            }
        };
        if c.stripe.len() > max_rows {
            bail!(
                "--stripe: {} rows of this {h}-row frame; the kernel takes at most {max_rows}",
                c.stripe.len()
            );
        }
        let (a, b) = parse_fractions("corridor", &self.corridor)?;
        c.corridor = Span::from_fractions(a, b, w).context("--corridor: empty for this frame")?;
        c.channel = parse_channel(&self.channel)?;
        c.threshold = parse_threshold(&self.threshold)?;
        c.min_area = self.min_area.min(u32::MAX as i64) as u32;
        c.max_area_fraction = self.max_area as f32;
        c.connectivity = if self.connectivity == 4 {
            Connectivity::Four
        } else {
            Connectivity::Eight
        };
        let odd = |k: u8| k % 2 == 1 && k <= 31;
        if let Some(k) = parse_auto_u8("smooth", &self.smooth, odd, "an odd number in 1..=31")? {
            c.smooth = k;
        }
        if let Some(d) = parse_auto_u8("ridge", &self.ridge, |d| d <= 15, "0..=15")? {
            c.ridge = d;
        }
        Ok(c)
    }
}

impl DetectArgs {
    /// The steering rule's parameters from the options.
    pub fn steering(&self) -> SteeringParams {
        SteeringParams {
            hysteresis: (self.hysteresis > 0).then_some(Hysteresis {
                to_forward: self.hysteresis,
                swap_turn: self.hysteresis,
            }),
            nearer_is_up: self.nearer == "up",
            locked_exposure: !self.auto_exposure,
            ..SteeringParams::default()
        }
    }
}

/// `auto` (`None`: the kernel's default for the frame size) or a number
/// that `ok` accepts.
pub fn parse_auto_u8(
    flag: &str,
    s: &str,
    ok: impl Fn(u8) -> bool,
    want: &str,
) -> Result<Option<u8>> {
    if s == "auto" {
        return Ok(None);
    }
    match s.parse::<u8>() {
        Ok(v) if ok(v) => Ok(Some(v)),
        _ => bail!("--{flag} {s:?}: expected {want} or auto"),
    }
}

fn to_u16(what: &str, v: u32) -> Result<u16> {
    u16::try_from(v).map_err(|_| anyhow::anyhow!("{what} {v} is too large (at most 65535)"))
}

/// The detector options that `flags` alone give (no command, no paths),
/// or clap's refusal: for tests and the fuzz targets.
pub fn parse_flags(flags: &[&str]) -> Result<DetectArgs, clap::Error> {
    use clap::Parser;
    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        d: DetectArgs,
    }
    let argv = std::iter::once("laserline").chain(flags.iter().copied());
    Flags::try_parse_from(argv).map(|f| f.d)
}

/// [`parse_flags`] of flags a test knows to be good.
pub fn test_args(flags: &[&str]) -> DetectArgs {
    parse_flags(flags).expect("test flags parse")
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_args as args;

    #[test]
    fn channel_names_go_both_ways() {
        for name in ["red", "redness", "luma", "cr"] {
            assert_eq!(channel_name(parse_channel(name).unwrap()), name);
        }
        let e = parse_channel("blue").unwrap_err().to_string();
        assert!(e.contains("\"blue\"") && e.contains("redness"), "{e}");
    }

    #[test]
    fn the_floor_band_from_the_tilt_limits_of_the_build() {
        let rows = vec![Some(384.0f32); 640];
        // Without --floor-tilt: the fraction of the height, both ways.
        let b = args(&[]).floor_band(&rows, 640, 480).unwrap();
        assert_eq!(b, PriorBand::uniform(0.04 * 480.0));
        let tilt = [
            "--floor",
            "f.json",
            "--rig",
            "140:45:400",
            "--nearer",
            "down",
        ];
        let band = |t: &str| {
            let mut v = tilt.to_vec();
            v.extend(["--floor-tilt", t]);
            args(&v).floor_band(&rows, 640, 480).unwrap()
        };
        let b = band("1.15:1.72");
        // Twice the tilt, about twice the band (above the floor of 1 % of
        // the height), a little more: the line moves faster as the sheet
        // meets the floor nearer. The ends from the roll alone.
        let b2 = band("2.3:3.44");
        let twice = |one: f32, two: f32| two >= 2.0 * one - 1e-3 && two < 2.1 * one;
        assert!(twice(b.middle, b2.middle), "{b:?} {b2:?}");
        assert!(twice(b.ends, b2.ends), "{b:?} {b2:?}");
        assert!(b.middle > 4.8 && b.ends > 4.8, "{b:?}");
        let b3 = band("1.15:3.44");
        assert!(
            (b3.middle - b.middle).abs() < 1e-4 && b3.ends > 1.9 * b.ends,
            "{b3:?}"
        );
    }

    #[test]
    fn bad_tilts_and_rigs_name_the_flag_and_the_value() {
        for (t, want) in [
            ("1.1", "--floor-tilt \"1.1\": expected PITCH:ROLL"),
            ("x:1", "--floor-tilt \"x:1\": pitch \"x\" is not a number"),
            (
                "1:0",
                "--floor-tilt \"1:0\": roll must be in (0, 30) degrees",
            ),
            ("1:45", "roll must be in (0, 30)"),
        ] {
            let e = parse_tilt(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t}: {e}");
        }
        for (r, want) in [
            ("140:45", "expected CAMERA:LASER:FLOOR"),
            ("140:-45:400", "laser height must be a positive"),
            ("140:45:far", "floor distance \"far\" is not a number"),
            ("140:140:400", "the same height"),
        ] {
            let e = parse_rig(r).unwrap_err().to_string();
            assert!(e.contains(want), "{r}: {e}");
        }
        // Checked with the other options, before any frame.
        let e = args(&["--floor", "f", "--rig", "1:1:1", "--floor-tilt", "1:1"])
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--rig \"1:1:1\""), "{e}");
        // A rig and --nearer that disagree about the build.
        let e = args(&["--rig", "140:45:400"])
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("obstacle moves the line down, but --nearer is up"),
            "{e}"
        );
        let e = args(&["--floor-band", "0"])
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--floor-band 0"), "{e}");
        // --floor-tilt needs the calibrated floor and the build.
        assert!(parse_flags(&["--floor-tilt", "1:1"]).is_err());
    }
}
