//! Frame configuration, validated once at construction.
//!
//! Everything that can be wrong with a configuration is found by
//! [`Config::validate`] (called by [`crate::Detector::new`]) and reported as
//! a [`ConfigError`] naming the field, so nothing on the per-row path has to
//! check it again.

use crate::label::{AreaFilter, Connectivity};
use crate::pixel::{Channel, PixelFormat};

/// A half-open interval `[start, end)` of rows or columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Span {
    /// First index inside.
    pub start: u16,
    /// One past the last index inside.
    pub end: u16,
}

impl Span {
    /// `[start, end)`.
    pub const fn new(start: u16, end: u16) -> Span {
        Span { start, end }
    }

    /// Number of indices inside.
    pub const fn len(&self) -> u16 {
        self.end.saturating_sub(self.start)
    }

    /// True when nothing is inside.
    pub const fn is_empty(&self) -> bool {
        self.end <= self.start
    }

    /// Whether `i` is inside.
    pub const fn contains(&self, i: u16) -> bool {
        self.start <= i && i < self.end
    }

    /// The span `[a·n, b·n)` for fractions `0 <= a < b <= 1` of a length `n`,
    /// rounded to the nearest index; `None` for fractions out of range.
    pub fn from_fractions(a: f32, b: f32, n: u16) -> Option<Span> {
        if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= 1.0) {
            return None;
        }
        if n == 0 {
            return None;
        }
        let s = (libm::roundf(a * n as f32) as u16).min(n - 1);
        let e = libm::roundf(b * n as f32) as u16;
        Some(Span::new(s, e.clamp(s + 1, n)))
    }
}

/// How the laser threshold is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Threshold {
    /// A pixel is laser when its score is strictly greater than this.
    Fixed(u8),
    /// Chosen per frame from the stripe's own scores (see
    /// [`crate::threshold`]).
    #[default]
    Auto,
}

/// Everything the detector needs to know about the frames it will see.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Frame width in pixels.
    pub width: u16,
    /// Frame height in pixels.
    pub height: u16,
    /// Layout of each row's bytes.
    pub format: PixelFormat,
    /// Laser score.
    pub channel: Channel,
    /// Laser threshold.
    pub threshold: Threshold,
    /// Rows that are read, `[top, bottom)`; all others are skipped.
    pub stripe: Span,
    /// Columns the robot drives through, `[left, right)`.
    pub corridor: Span,
    /// 4- or 8-connectivity.
    pub connectivity: Connectivity,
    /// Smallest blob kept, in pixels (inclusive).
    pub min_area: u32,
    /// Largest blob kept, as a fraction of the stripe area (inclusive).
    pub max_area_fraction: f32,
    /// Rows without laser the line may skip within one column and still be
    /// one line (see [`crate::line`]): a laser that clips the sensor is
    /// white in its core and scores no redness there.
    pub line_gap: u16,
    /// Scores are averaged over this many columns of their row before
    /// thresholding (odd, `1..=31`; 1 = off): see [`crate::smooth`].
    pub smooth: u8,
    /// Rows between a pixel and the neighbours it is compared with for the
    /// ridge score (`0..=15`; 0 = off): see [`crate::ridge`].
    pub ridge: u8,
}

impl Config {
    /// A configuration for `width × height` frames of `format` with the
    /// defaults: redness, automatic threshold, stripe rows 70 %..90 %,
    /// corridor columns 30 %..70 %, 8-connectivity, every blob of at least
    /// 3 pixels kept.
    pub fn new(width: u16, height: u16, format: PixelFormat) -> Config {
        let h = height.max(1);
        let w = width.max(1);
        let stripe = Span::from_fractions(0.7, 0.9, h).unwrap_or(Span::new(0, h));
        Config {
            width,
            height,
            format,
            channel: if format.has_colour() {
                Channel::Redness
            } else {
                Channel::Luma
            },
            threshold: Threshold::Auto,
            stripe,
            corridor: Span::from_fractions(0.3, 0.7, w).unwrap_or(Span::new(0, w)),
            connectivity: Connectivity::Eight,
            min_area: 3.min(w as u32 * stripe.len() as u32),
            max_area_fraction: 1.0,
            line_gap: default_line_gap(h),
            smooth: default_smooth(w),
            ridge: default_ridge(h),
        }
    }

    /// Pixels in the stripe.
    pub fn stripe_area(&self) -> u32 {
        self.stripe.len() as u32 * self.width as u32
    }

    /// The area filter in pixels: `min_area <= area <= ⌊F · stripe area⌋`.
    pub fn area_filter(&self) -> AreaFilter {
        let max = libm::floor(self.max_area_fraction as f64 * self.stripe_area() as f64);
        AreaFilter {
            min_area: self.min_area,
            max_area: max as u32,
        }
    }

    /// Checks every field against the frame and a width capacity.
    pub fn validate(&self, max_width: usize) -> Result<(), ConfigError> {
        if self.width == 0 || self.width as usize > max_width {
            return Err(ConfigError::Width {
                width: self.width,
                max: max_width.min(u16::MAX as usize) as u16,
            });
        }
        if self.height == 0 || self.height == u16::MAX {
            return Err(ConfigError::Height);
        }
        // The line profile's 32-bit sums hold `MAX_ROWS` rows (see
        // `crate::line`).
        if self.stripe.is_empty()
            || self.stripe.end > self.height
            || self.stripe.len() > crate::line::MAX_ROWS
        {
            return Err(ConfigError::Stripe);
        }
        if self.corridor.is_empty() || self.corridor.end > self.width {
            return Err(ConfigError::Corridor);
        }
        if !self.format.supports(self.channel) {
            return Err(ConfigError::Channel);
        }
        let f = self.max_area_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(ConfigError::MaxArea);
        }
        if self.min_area > self.area_filter().max_area {
            return Err(ConfigError::MinArea);
        }
        if self.smooth == 0
            || self.smooth > crate::smooth::MAX_WINDOW
            || self.smooth.is_multiple_of(2)
        {
            return Err(ConfigError::Smooth);
        }
        if self.ridge > crate::ridge::MAX_DISTANCE {
            return Err(ConfigError::Ridge);
        }
        Ok(())
    }
}

/// The default [`Config::line_gap`] for frames `height` rows tall: 1/40 of
/// the height, at least 2 rows (12 rows at 480, 30 at 1232): a clipped core
/// is a few rows wide where the line is a dozen thick.
pub const fn default_line_gap(height: u16) -> u16 {
    let g = height / 40;
    if g < 2 {
        2
    } else {
        g
    }
}

/// The default [`Config::smooth`] for frames `width` columns wide: about
/// 1/64 of the width, odd, in `1..=31` (11 at 640, 5 at 320, 25 at 1640),
/// so that the smoothing spans the same stretch of floor at any resolution.
pub const fn default_smooth(width: u16) -> u8 {
    let k = width / 64;
    let k = if k > crate::smooth::MAX_WINDOW as u16 {
        crate::smooth::MAX_WINDOW as u16
    } else {
        k
    };
    (k | 1) as u8
}

/// The default [`Config::ridge`] for frames `height` rows tall: 1/40 of the
/// height, in `2..=15` (12 at 480, 6 at 240): a line, even bloomed, is
/// thinner than twice that.
pub const fn default_ridge(height: u16) -> u8 {
    let d = height / 40;
    if d < 2 {
        2
    } else if d > crate::ridge::MAX_DISTANCE as u16 {
        crate::ridge::MAX_DISTANCE
    } else {
        d as u8
    }
}

/// A configuration field that cannot work; each variant names the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ConfigError {
    /// `width` is zero or larger than the detector's capacity.
    Width {
        /// The width asked for.
        width: u16,
        /// The capacity.
        max: u16,
    },
    /// `height` is zero or too large.
    Height,
    /// `stripe` is empty, reaches below the frame, or is taller than
    /// [`crate::line::MAX_ROWS`] rows.
    Stripe,
    /// `corridor` is empty or reaches beyond the frame.
    Corridor,
    /// `channel` cannot be computed from `format` (e.g. `cr` from RGB).
    Channel,
    /// `min_area` is larger than the largest area kept.
    MinArea,
    /// `max_area_fraction` is not in (0, 1].
    MaxArea,
    /// `smooth` is not an odd window in `1..=31`.
    Smooth,
    /// `ridge` is larger than 15 rows.
    Ridge,
    /// `ridge` needs more rows of scores than the detector's ring holds
    /// (`2 · ridge + 1`; see [`crate::Detector`]'s `RING`).
    RidgeRing {
        /// The ridge distance asked for.
        ridge: u8,
        /// The largest this detector serves.
        max: u8,
    },
}

impl ConfigError {
    /// The name of the offending field, as the command line spells it.
    pub const fn field(&self) -> &'static str {
        match self {
            ConfigError::Width { .. } => "width",
            ConfigError::Height => "height",
            ConfigError::Stripe => "stripe",
            ConfigError::Corridor => "corridor",
            ConfigError::Channel => "channel",
            ConfigError::MinArea => "min-area",
            ConfigError::MaxArea => "max-area",
            ConfigError::Smooth => "smooth",
            ConfigError::Ridge | ConfigError::RidgeRing { .. } => "ridge",
        }
    }
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Width { width, max } => {
                write!(f, "width: {width} pixels is not in 1..={max}")
            }
            ConfigError::Height => f.write_str("height: must be in 1..65535"),
            ConfigError::Stripe => {
                f.write_str("stripe: rows [top, bottom) must be non-empty, inside the frame and at most 4096 rows")
            }
            ConfigError::Corridor => f.write_str(
                "corridor: columns [left, right) must be non-empty and inside the frame",
            ),
            ConfigError::Channel => {
                f.write_str("channel: not available in this pixel format (cr needs YUV, red and redness need colour)")
            }
            ConfigError::MinArea => {
                f.write_str("min-area: larger than the largest blob the max-area fraction keeps")
            }
            ConfigError::MaxArea => f.write_str("max-area: must be a fraction in (0, 1]"),
            ConfigError::Smooth => f.write_str("smooth: must be an odd number of columns in 1..=31"),
            ConfigError::Ridge => f.write_str("ridge: must be a number of rows in 0..=15"),
            ConfigError::RidgeRing { ridge, max } => write!(
                f,
                "ridge: {ridge} rows needs a detector ring of {} rows; this detector serves up to {max}",
                2 * *ridge as u16 + 1
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        let c = Config::new(640, 480, PixelFormat::Rgb24);
        assert_eq!(c.stripe, Span::new(336, 432));
        assert_eq!(c.corridor, Span::new(192, 448));
        assert_eq!(c.validate(640), Ok(()));
        assert_eq!(Config::new(1, 1, PixelFormat::Gray8).validate(1), Ok(()));
    }

    #[test]
    fn each_bad_field_is_named() {
        let ok = Config::new(64, 48, PixelFormat::Rgb24);
        let mut c = ok;
        c.width = 65;
        assert_eq!(c.validate(64).unwrap_err().field(), "width");
        c = ok;
        c.stripe = Span::new(40, 40);
        assert_eq!(c.validate(64), Err(ConfigError::Stripe));
        c.stripe = Span::new(40, 49);
        assert_eq!(c.validate(64), Err(ConfigError::Stripe));
        // The line profile's sums hold 4096 rows, not one more.
        let mut tall = Config::new(64, 5000, PixelFormat::Gray8);
        tall.stripe = Span::new(100, 100 + crate::line::MAX_ROWS);
        assert_eq!(tall.validate(64), Ok(()));
        tall.stripe.end += 1;
        assert_eq!(tall.validate(64), Err(ConfigError::Stripe));
        c = ok;
        c.corridor = Span::new(10, 65);
        assert_eq!(c.validate(64), Err(ConfigError::Corridor));
        c = ok;
        c.channel = Channel::Cr;
        assert_eq!(c.validate(64), Err(ConfigError::Channel));
        c = ok;
        c.max_area_fraction = 0.0;
        assert_eq!(c.validate(64), Err(ConfigError::MaxArea));
        c.max_area_fraction = f32::NAN;
        assert_eq!(c.validate(64), Err(ConfigError::MaxArea));
        c = ok;
        c.min_area = 100_000;
        assert_eq!(c.validate(64), Err(ConfigError::MinArea));
    }

    #[test]
    fn fractions() {
        assert_eq!(Span::from_fractions(0.0, 1.0, 480), Some(Span::new(0, 480)));
        assert_eq!(Span::from_fractions(0.5, 0.5, 480), None);
        assert_eq!(Span::from_fractions(-0.1, 0.5, 480), None);
        assert_eq!(Span::from_fractions(0.999, 1.0, 10), Some(Span::new(9, 10)));
        assert_eq!(Span::from_fractions(0.0, 0.001, 10), Some(Span::new(0, 1)));
    }
}
