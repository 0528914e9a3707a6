//! Options shared by `run`, `replay` and `bench`, and their translation into
//! a kernel [`Config`].

use anyhow::{bail, Context, Result};
use clap::Args;
use laserline_kernel::decide::{Hysteresis, SteeringParams};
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
    /// The calibrated floor: the JSON `laserline calibrate stripe` prints
    /// for clear-floor frames of this camera. With it the floor of each
    /// frame is that line moved by a small straight correction, which tells
    /// a box wider than the view from the floor; without it the floor is
    /// found in each frame alone.
    #[arg(long)]
    pub floor: Option<std::path::PathBuf>,
    /// How far a frame's floor may be from the calibrated one (pitch in the
    /// middle, roll at the ends), as a fraction of the height.
    #[arg(long, default_value_t = 0.04)]
    pub floor_band: f32,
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

pub fn parse_channel(s: &str) -> Result<Channel> {
    Ok(match s {
        "red" => Channel::Red,
        "redness" => Channel::Redness,
        "luma" => Channel::Luma,
        "cr" => Channel::Cr,
        _ => bail!("--channel {s:?}: expected red, redness, luma or cr"),
    })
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
        Ok(())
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
